// The threads that share a frame's host work: the halves of the VP-order
// colouring's splits (step_schedule.hpp), and the parts of the passes that
// make the host inputs (classification, assignment, the colouring's edges
// and lists). Each task writes what no other task writes, so its results
// are the same whichever thread runs it.
//
// A thread with work offers tasks here and goes on with its own share; a
// thread that helps takes the newest task on offer; the offering thread
// takes back what no one has taken. So a thread that is busy elsewhere when
// the work starts (the one loading SimGrid's platform: HostInputsAhead,
// run/render.hpp) can join it part-way, and none of the host's cores is
// asked for two threads' work.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <vector>

namespace pwsim {

class HostTeam {
public:
  // One task on offer: run once, by whichever thread takes it.
  struct Task {
    std::function<void()> run;
    enum { offered, taken, done } state = offered;
    std::exception_ptr failed; // what run() threw, for the thread that offered it
  };

  // Helps until close(), or, with `over`, until it is set (under end()).
  void help(const bool* over = nullptr);
  // No more tasks will be offered: every helper leaves.
  void close();
  // Sets *over and wakes the helpers that wait for it.
  void end(bool& over);

  void offer(Task& t);
  // Returns once `t` is done (running it here if no one has taken it,
  // helping with others while another thread runs it); rethrows what it
  // threw.
  void finish(Task& t);
  // For work that is failing: takes `t` back if it is still on offer, else
  // waits until it is done (it uses the offering thread's memory).
  void withdraw(Task& t) noexcept;

  // part(lo, hi) over [0, n) in ranges of at least `least` (one range for
  // a smaller n), the first here and the others on offer; returns when all
  // are done, rethrowing the first failure. The parts must write apart.
  void for_parts(size_t n, size_t least, const std::function<void(size_t lo, size_t hi)>& part);

private:
  // Runs the newest task on offer (the lock released meanwhile); false
  // when none is.
  bool run_one(std::unique_lock<std::mutex>& lock);
  void run(Task& t, std::unique_lock<std::mutex>& lock);

  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<Task*> offered_; // newest last
  bool closed_ = false;
};

// HostTeam::for_parts on `team`, or part(0, n) here when it is nullptr.
void for_parts(HostTeam* team, size_t n, size_t least, const std::function<void(size_t lo, size_t hi)>& part);

// A part's least elements in the host inputs' passes: below a million, one
// thread does the whole pass (a 64^3 frame's are all below).
constexpr size_t kHostPartLeast = size_t{1} << 20;

// part(z0, z1) over `slabs` slabs of `per_slab` elements each (a volume's
// z-slabs), in parts of at least kHostPartLeast elements, on `team` (may
// be nullptr).
void for_slabs(HostTeam* team, size_t slabs, size_t per_slab, const std::function<void(size_t z0, size_t z1)>& part);

} // namespace pwsim
