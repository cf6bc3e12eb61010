// The order in which each PE visits its virtual processors (VPs).
//
// In a VP step every PE sends one sample. The messages of a frame form a
// bipartite multigraph (source PE -> destination PE) in which every PE
// sends V and receives V messages (the assignment is a permutation and
// every PE owns V screen-space points). Edge-colouring it with V colours
// (Konig: a regular bipartite multigraph decomposes into perfect matchings)
// gives each PE one message per step, each PE receiving one: every step is
// a permutation of the PEs, free of destination-PE conflicts. For V a
// power of two the colouring is the Euler split (Gabow 1976): alternate the
// edges of closed walks into two halves, each V/2-regular, and recurse.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <stop_token>
#include <vector>

namespace pwsim {

// Thrown by host work that was asked to stop (a std::stop_token) before
// it was done: its caller no longer wants the result.
struct Stopped : std::runtime_error {
  Stopped() : std::runtime_error("stopped: the result is no longer wanted") {}
};

// The threads that colour the halves of a colouring's splits. The two
// halves of a split share no edge: each is a graph of its own, and its
// colours are the same whichever thread makes them. A colouring offers
// each split's first half here and goes on with the second; a thread that
// helps takes the newest half on offer; the colouring takes back what no
// one has taken. So a thread that is busy elsewhere when the colouring
// starts (the one loading SimGrid's platform, render_cmd) can join it
// part-way, and none of the host's cores is asked for two threads' work.
class ColouringTeam {
public:
  // One half on offer: run once, by whichever thread takes it.
  struct Half {
    std::function<void()> colour;
    enum { offered, taken, done } state = offered;
    std::exception_ptr failed; // what colour() threw, for the colouring that offered it
  };

  // Helps until close(), or, with `over`, until it is set (under end()).
  void help(const bool* over = nullptr);
  // No more halves will be offered: every helper leaves.
  void close();
  // Sets *over and wakes the helpers that wait for it.
  void end(bool& over);

  void offer(Half& h);
  // Returns once `h` is done (colouring it here if no one has taken it,
  // helping with others while another thread colours it); rethrows what
  // its colouring threw.
  void finish(Half& h);
  // For a colouring that is failing: takes `h` back if it is still on
  // offer, else waits until it is done (it uses the colouring's memory).
  void withdraw(Half& h) noexcept;

  // part(lo, hi) over [0, n) in ranges of at least `least` (one range for
  // a smaller n), the first here and the others on offer; returns when all
  // are done, rethrowing the first failure. For the colouring's set-up
  // (its edges, lists, message graph), whose parts write apart.
  void for_parts(size_t n, size_t least, const std::function<void(size_t lo, size_t hi)>& part);

private:
  // Colours the newest half on offer (the lock released meanwhile); false
  // when none is.
  bool colour_one(std::unique_lock<std::mutex>& lock);
  void run(Half& h, std::unique_lock<std::mutex>& lock);

  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<Half*> offered_; // newest last
  bool closed_ = false;
};

// ColouringTeam::for_parts on `team`, or part(0, n) here when it is nullptr.
void for_parts(ColouringTeam* team, size_t n, size_t least, const std::function<void(size_t lo, size_t hi)>& part);

// The multigraph's edge e runs from left vertex e / degree to right vertex
// sinks[e] (left * degree edges, each left vertex's together). Returns
// colour[e] in [0, degree) for every edge; empty when the multigraph is not
// `degree`-regular or degree is not a power of two. `sinks` is taken by
// value: a caller done with it moves it in, and its memory holds the
// colours. `threads` threads colour it (this one and threads - 1 of its
// own); with a `team`, its halves are offered there, so that other
// threads may help too. The colours are the same for any number of
// threads. Throws Stopped, at the next split, once `stop` is requested.
std::vector<uint32_t> edge_colour_regular_bipartite(uint32_t left, uint32_t right, std::vector<uint32_t> sinks,
                                                    uint32_t degree, unsigned threads = 1,
                                                    std::stop_token stop = {}, ColouringTeam* team = nullptr);

} // namespace pwsim
