#include "host_team.hpp"

#include <algorithm>

namespace pwsim {

void HostTeam::help(const bool* over) {
  std::unique_lock lock(mutex_);
  while (!closed_ && !(over && *over))
    if (!run_one(lock))
      changed_.wait(lock);
}

void HostTeam::close() {
  const std::lock_guard lock(mutex_);
  closed_ = true;
  changed_.notify_all();
}

void HostTeam::end(bool& over) {
  const std::lock_guard lock(mutex_);
  over = true;
  changed_.notify_all();
}

void HostTeam::offer(Task& t) {
  const std::lock_guard lock(mutex_);
  offered_.push_back(&t);
  changed_.notify_all();
}

void HostTeam::finish(Task& t) {
  std::unique_lock lock(mutex_);
  while (t.state != Task::done) {
    if (t.state == Task::offered) {
      std::erase(offered_, &t);
      run(t, lock);
    } else if (!run_one(lock)) {
      changed_.wait(lock);
    }
  }
  if (t.failed)
    std::rethrow_exception(t.failed);
}

void HostTeam::withdraw(Task& t) noexcept {
  std::unique_lock lock(mutex_);
  if (t.state == Task::offered) {
    std::erase(offered_, &t);
    t.state = Task::done;
    return;
  }
  changed_.wait(lock, [&t] { return t.state == Task::done; });
}

void HostTeam::for_parts(size_t n, size_t least, const std::function<void(size_t, size_t)>& part) {
  constexpr size_t most_parts = 8; // enough for a helper that comes late to find some left
  const size_t parts = std::clamp<size_t>(n / std::max<size_t>(least, 1), 1, most_parts);
  const auto lo = [&](size_t k) { return n * k / parts; };
  std::vector<Task> tasks(parts - 1); // not moved once offered
  size_t offered = 0;
  std::exception_ptr failed;
  try {
    for (; offered + 1 < parts; ++offered) {
      tasks[offered].run = [&part, a = lo(offered + 1), b = lo(offered + 2)] { part(a, b); };
      offer(tasks[offered]);
    }
    part(0, lo(1));
  } catch (...) {
    failed = std::current_exception();
  }
  for (size_t k = 0; k < offered; ++k) { // every offered part is done (or taken back) before `tasks` goes
    if (failed) {
      withdraw(tasks[k]);
      continue;
    }
    try {
      finish(tasks[k]);
    } catch (...) {
      failed = std::current_exception();
    }
  }
  if (failed)
    std::rethrow_exception(failed);
}

void for_parts(HostTeam* team, size_t n, size_t least, const std::function<void(size_t, size_t)>& part) {
  if (team)
    team->for_parts(n, least, part);
  else
    part(0, n);
}

void for_slabs(HostTeam* team, size_t slabs, size_t per_slab, const std::function<void(size_t, size_t)>& part) {
  for_parts(team, slabs, std::max<size_t>(1, kHostPartLeast / std::max<size_t>(per_slab, 1)), part);
}

bool HostTeam::run_one(std::unique_lock<std::mutex>& lock) {
  if (offered_.empty())
    return false;
  Task& t = *offered_.back();
  offered_.pop_back();
  run(t, lock);
  return true;
}

void HostTeam::run(Task& t, std::unique_lock<std::mutex>& lock) {
  t.state = Task::taken;
  lock.unlock();
  try {
    t.run();
  } catch (...) {
    t.failed = std::current_exception();
  }
  lock.lock();
  t.state = Task::done;
  changed_.notify_all();
}

} // namespace pwsim
