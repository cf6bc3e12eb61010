#include "harness.hpp"

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <sys/wait.h>
#include <unistd.h>

namespace pwsim::test {

std::string run_isolated(const std::function<std::string()>& fn) {
  int fds[2];
  if (pipe(fds) != 0)
    throw std::runtime_error("pipe failed");
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0)
    throw std::runtime_error("fork failed");
  if (pid == 0) {
    close(fds[0]);
    std::string out;
    int status = 0;
    try {
      out = "OK" + fn();
    } catch (const std::exception& e) {
      out = std::string("EXCEPTION ") + e.what();
      status = 3;
    }
    size_t off = 0;
    while (off < out.size()) {
      const ssize_t n = write(fds[1], out.data() + off, out.size() - off);
      if (n <= 0)
        break;
      off += static_cast<size_t>(n);
    }
    close(fds[1]);
    _exit(status);
  }
  close(fds[1]);
  std::string got;
  std::array<char, 65536> buf{};
  ssize_t n;
  while ((n = read(fds[0], buf.data(), buf.size())) > 0)
    got.append(buf.data(), static_cast<size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status))
    throw std::runtime_error("simulation child died (signal " + std::to_string(WTERMSIG(status)) + ")");
  if (got.rfind("OK", 0) != 0)
    throw std::runtime_error("simulation child failed: " + got);
  return got.substr(2);
}

CommandResult run_command(const std::string& command) {
  const std::string err_file = temp_dir("cmd") + "/stderr";
  CommandResult r;
  FILE* p = popen((command + " 2>" + err_file).c_str(), "r");
  if (!p)
    throw std::runtime_error("popen failed");
  std::array<char, 65536> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0)
    r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = read_text(err_file);
  return r;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

std::string temp_dir(const std::string& name) {
  std::string tmpl = (std::filesystem::temp_directory_path() / ("pwsim-test-" + name + "-XXXXXX")).string();
  if (!mkdtemp(tmpl.data()))
    throw std::runtime_error("mkdtemp failed");
  return tmpl;
}

} // namespace pwsim::test
