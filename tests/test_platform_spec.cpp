// The platform loader refuses bad files with one message naming the file,
// the line where it can, and what is wrong. (Exit status 2 is checked
// end to end in test_cli.cpp.)
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "errors.hpp"
#include "platform_spec.hpp"

using namespace pwsim;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string base_platform() { return slurp(std::string(PWSIM_SOURCE_DIR) + "/platforms/mp1-1024.xml"); }

// Writes text to a temporary file and returns the loader's error message
// ("" when it loads).
std::string load_error(const std::string& text, std::string* path_out = nullptr) {
  const auto dir = std::filesystem::temp_directory_path() / "pwsim-spec-test";
  std::filesystem::create_directories(dir);
  const auto path = (dir / (std::to_string(std::hash<std::string>{}(text)) + ".xml")).string();
  std::ofstream(path) << text;
  if (path_out)
    *path_out = path;
  try {
    PlatformSpec::load(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string replace_once(std::string s, const std::string& from, const std::string& to) {
  const auto i = s.find(from);
  EXPECT_NE(i, std::string::npos) << from;
  if (i != std::string::npos)
    s.replace(i, from.size(), to);
  return s;
}

} // namespace

TEST(PlatformSpec, CommittedPlatformsLoad) {
  for (const char* f : {"mp2-4096", "mp2-16384", "mp1-1024", "mp1-4096", "mp1-16384"}) {
    const auto s = PlatformSpec::load(std::string(PWSIM_SOURCE_DIR) + "/platforms/" + f + ".xml");
    EXPECT_EQ(s.topology().pe_count(), static_cast<uint32_t>(s.integer("pe_count"))) << f;
    EXPECT_EQ(s.xnet().count, s.topology().pe_count());
    EXPECT_EQ(s.router().count, s.topology().channel_count());
  }
}

TEST(PlatformSpec, MissingFileNamesIt) {
  try {
    PlatformSpec::load("/no/such/platform.xml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/platform.xml"), std::string::npos);
  }
}

TEST(PlatformSpec, DirectoryIsNotAPlatform) {
  try {
    PlatformSpec::load(std::filesystem::temp_directory_path().string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot read"), std::string::npos) << e.what();
  }
}

TEST(PlatformSpec, MalformedXmlGivesFileAndLine) {
  std::string path;
  const auto text = replace_once(base_platform(), "<prop id=\"pe_rows\" value=\"32\"/>", "<prop id=\"pe_rows\" value=\"32\">");
  const auto err = load_error(text, &path);
  EXPECT_NE(err.find(path + ":"), std::string::npos) << err;
  EXPECT_NE(err.find("malformed XML"), std::string::npos) << err;
  EXPECT_TRUE(std::regex_search(err, std::regex(":[0-9]+: malformed XML"))) << err;
}

TEST(PlatformSpec, MissingPropertyIsNamed) {
  const auto text = replace_once(base_platform(), "<prop id=\"router_setup_cycles\" value=\"7\"/>", "");
  const auto err = load_error(text);
  EXPECT_NE(err.find("lacks the property 'router_setup_cycles'"), std::string::npos) << err;
}

TEST(PlatformSpec, BadPropertyValueIsNamedWithItsLine) {
  std::string path;
  const auto text = replace_once(base_platform(), "<prop id=\"clock_hz\" value=\"", "<prop id=\"clock_hz\" value=\"fast");
  const auto err = load_error(text, &path);
  EXPECT_NE(err.find("property 'clock_hz'"), std::string::npos) << err;
  EXPECT_TRUE(std::regex_search(err, std::regex(":[0-9]+: property 'clock_hz'"))) << err;
}

TEST(PlatformSpec, InconsistentGridIsRefused) {
  const auto err = load_error(replace_once(base_platform(), "<prop id=\"pe_count\" value=\"1024\"/>",
                                           "<prop id=\"pe_count\" value=\"1000\"/>"));
  EXPECT_NE(err.find("pe_count"), std::string::npos) << err;
}

TEST(PlatformSpec, MissingClusterIsNamed) {
  auto text = base_platform();
  const auto a = text.find("<cluster id=\"router\"");
  const auto b = text.find("/>", a);
  text.erase(a, b + 2 - a);
  const auto err = load_error(text);
  EXPECT_NE(err.find("<cluster id=\"router\">"), std::string::npos) << err;
}

TEST(PlatformSpec, BadUnitIsNamed) {
  const auto text = replace_once(base_platform(), "bps\" lat=", "furlongs\" lat=");
  const auto err = load_error(text);
  EXPECT_NE(err.find("cluster 'xnet': bw="), std::string::npos) << err;
}

TEST(PlatformSpec, NotAPlatform) {
  EXPECT_NE(load_error("<html/>").find("no <platform>"), std::string::npos);
  EXPECT_NE(load_error("").find("malformed XML"), std::string::npos);
}

TEST(Units, SimGridSyntax) {
  EXPECT_DOUBLE_EQ(parse_time_s("80ns"), 80e-9);
  EXPECT_DOUBLE_EQ(parse_time_s("1.2e-07s"), 1.2e-7);
  EXPECT_DOUBLE_EQ(parse_bandwidth_Bps("12.5Mbps"), 12.5e6 / 8);
  EXPECT_DOUBLE_EQ(parse_bandwidth_Bps("1GBps"), 1e9);
  EXPECT_DOUBLE_EQ(parse_speed_flops("12.5Mf"), 12.5e6);
  EXPECT_THROW(parse_time_s("80"), std::invalid_argument);
  EXPECT_THROW(parse_time_s("-1s"), std::invalid_argument);
  EXPECT_THROW(parse_bandwidth_Bps("x"), std::invalid_argument);
}
