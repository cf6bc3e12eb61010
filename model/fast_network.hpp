// The MIMD fast fidelity's network (MimdMachine::set_fidelity; docs/model.md,
// "MIMD fidelities"): a fluid model of messages over shared links, without
// SimGrid, that shares bandwidth as SimGrid's CM02 model does.
//
// A flow joins its links at a given time (after its route's latency, as
// CM02 starts a flow's bytes after its latency) and ends when its bytes
// are through. While flows are on the links, the rates are the weighted
// max-min fair share with per-flow bounds (progressive filling): every
// unfixed flow f runs at lambda / penalty_f as lambda grows, a flow is fixed
// at its bound when lambda reaches bound_f x penalty_f, and the flows of a
// link are fixed when the link is full. The rates are solved again whenever
// a flow joins or ends, as SimGrid's solver does, and incrementally: the
// re-solve replays progressive filling from the lowest level the change can
// touch, and follows only the links whose filling can differ from the last
// solve's ("dirty": a link of a flow that joined or ended, or of a flow
// whose rate, or the level it is fixed at, turns out different). A flow
// whose links all stay as they were is fixed where it was, at its rate:
// the last solve's link that fixed it fills at the same level, since every
// flow on it was fixed before at the same rate. The rates are the whole
// re-solve's (to rounding; a rate within 1e-12 of its old one is kept). A
// link whose flows' bounds sum to no more than its capacity can limit none
// of them (each flow's bound is at most its narrowest link): it never fills.
// A link that fixed none of its flows (slack) is made dirty only when the
// flows that may now run faster than before could fill it (touch()).
//
// No SimGrid, no clock of its own beyond the times it is given: the caller
// (MimdMachine) runs it up to its simulation's clock and wakes whoever waits
// for a flow that has ended.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

namespace pwsim {

class FastNetwork {
public:
  static constexpr double never = std::numeric_limits<double>::infinity();

  // Events closer than this are one (SimGrid's surf/precision on the
  // platforms, 1e-9 s: it ends the actions due within it together).
  explicit FastNetwork(double merge_s = 1e-9) : merge_s_(merge_s) {}
  void set_merge(double merge_s) { merge_s_ = merge_s; }

  // A shared link of `capacity` bytes/s; its index.
  uint32_t add_link(double capacity);
  size_t link_count() const { return links_.size(); }

  // A flow of `bytes` over the shared links `route` joining them at
  // `join_s` (no earlier than the network's clock), shared with penalty
  // `penalty` (> 0: its rate is lambda / penalty), at most `bound` bytes/s.
  // A flow with no shared link runs at its bound. Its index.
  uint32_t add_flow(double join_s, const std::vector<uint32_t>& route, double penalty, double bound, double bytes);

  // When the next flow joins or ends (never: none will).
  double next_event();
  // Runs the flows to time `t`: every flow that ends by then (at most
  // merge_s after it) is reported to `ended(flow, at)` in the order they end.
  void advance_to(double t, const std::function<void(uint32_t, double)>& ended);

  bool ended(uint32_t flow) const { return flows_[flow].state == State::ended; }
  // A flow's rate in bytes/s since the last event (active flows; 0 before
  // it joins or after it ends).
  double rate(uint32_t flow) const {
    return flows_[flow].state == State::active ? std::max(0.0, hot_[flow].rate) : 0.0;
  }
  double end_s(uint32_t flow) const { return flows_[flow].end; }
  double clock() const { return clock_; }
  size_t flow_count() const { return flows_.size(); }
  // The number of times rates were solved, and flows solved over all of them.
  uint64_t solves() const { return solves_; }
  uint64_t flows_solved() const { return flows_solved_; }

  // Forgets every flow (the links stay) and sets the clock to 0.
  void clear_flows();

  // A self-check for tests: after every re-solve every active flow's rate
  // is compared with a whole progressive filling of the active flows, and
  // one more than 1e-9 (relative) off throws std::logic_error naming it.
  void set_check(bool on) { check_ = on; }

private:
  enum class State : uint8_t { waiting, active, ended };
  static constexpr uint32_t no_link = std::numeric_limits<uint32_t>::max();
  // What a solve reads of every flow on a dirty link, in 32 bytes (one
  // cache line), apart from the rest of the flow.
  struct alignas(32) Hot {
    double rate = 0;          // since Flow::since (-1: unfixed in a solve)
    double level = 0;         // the level it was fixed at (lambda, or bound x penalty)
    double penalty = 1;
    uint32_t mark = 0;        // solve(): the solve that follows it (its links differ)
    uint32_t by = no_link;    // the link that fixed it (no_link: its bound)
  };
  struct Flow {
    double was = -1;                       // solve(): its rate before (-1: none)
    double bound = never, remaining = 0, since = 0; // bytes left at `since`, at Hot::rate
    double end = never;                    // when it ends at its rate (ended: when it did)
    double join = 0;
    uint32_t first = 0, count = 0; // its links in route_ / slot_
    uint32_t active_at = 0;        // its place in active_
    uint32_t next_old = 0;         // solve(): the next flow of its fixing link's group (olds_)
    uint32_t released = 0;         // solve(): the solve in which it may rise above its rate (release)
    State state = State::waiting;
  };
  struct Link {
    double capacity = 0;
    std::vector<uint32_t> flows; // active flows on it
    std::vector<uint32_t> slot;  // their entry in route_
    double bounds = 0;           // the sum of their bounds: above the capacity, the link is contended
    double all_weights = 0;      // the sum of their weights (1 / penalty), kept as they join and end
    double used = 0;             // the sum of their rates as last fixed (a flow not solved yet: 0)
    uint32_t fixing = 0;         // how many of them it fixed (Hot::by): 0, it is slack
    // solve(): its released flows not fixed again (the solve, how many, the
    // sums of their weights and of their rates as last fixed)
    uint32_t rising_mark = 0, rising = 0;
    double rising_weights = 0, rising_rates = 0;
    // solve()'s scratch
    double left = 0, weights = 0;
    uint32_t unfixed = 0, mark = 0, version = 0; // mark: the solve it is dirty in
    // The followed flows it fixed at one level in the last solve, fixed
    // again there together (olds_): the solve that gathers them, the level,
    // the first of them (threaded through Flow::next_old).
    uint32_t group_mark = 0, group_head = 0;
    double group_level = 0;
  };

  void activate(uint32_t f);
  void finish(uint32_t f, double at);
  // Solves the rates again after the flows on `seed_links` changed (some
  // joined or ended), the flows of levels below `below` left as they are: a
  // flow that ends at level L, or joins where no link can fill below L,
  // changes nothing that progressive filling fixes below L.
  void solve(const std::vector<uint32_t>& seed_links, const std::vector<uint32_t>& joined, double below);
  // solve()'s steps: follow a flow (its links' filling may differ), make a
  // link dirty (its state recomputed from its flows at the current level),
  // fix a flow at a rate (at a level, by a link or its bound).
  void track(uint32_t id);
  void bind(uint32_t id); // its bound among the events
  void make_dirty(uint32_t li);
  void fix(uint32_t id, double rate, double level, uint32_t by);
  // A followed flow at the level the last solve fixed it by a link: fixed
  // there again if that link fills as before, followed on otherwise.
  void refix(uint32_t id);
  void add_old(uint32_t id);
  // solve()'s events: the lowest dirty link's level (never: none), an
  // entry of olds_ (a link's group or a flow) reached, a link filled.
  double lowest_link();
  // A link whose flows' rates change: made dirty if it fixed any of them.
  // If not (slack) only a released flow (one that joined, or whose fixing
  // link fills elsewhere, from the level it was fixed at) runs above its
  // rate as last fixed, at lambda / penalty: the link cannot fill below
  // (capacity - used + their rates) / their weights, the level touch()
  // returns (never: it cannot fill, or it was made dirty as it can now).
  double touch(uint32_t li);
  void release(uint32_t id);
  // A released flow's links: the lowest level at which one can fill goes
  // into watch_ with the flow; there they are touched again. Every slack
  // link with released flows has an entry no higher than its level (a
  // release lowers it, and comes with an entry; a fix only raises it).
  void cover(uint32_t id);
  void refix_old(uint32_t key);
  void fill(uint32_t li);
  void bring(uint32_t id); // a flow's remaining brought to clock_
  // A link whose flows' bounds fit in its capacity limits none of them and
  // couples none: the solve leaves it out.
  static bool contended(const Link& l) { return l.bounds > l.capacity * (1 + 1e-9); }

  void check_rates() const; // set_check()'s
  double merge_s_;
  bool check_ = false;
  double clock_ = 0;
  std::vector<Link> links_;
  std::vector<Flow> flows_;
  std::vector<Hot> hot_;            // each flow's, by its index
  std::vector<uint32_t> route_;     // flows' links, concatenated
  std::vector<uint32_t> route_pos_; // for each route_ entry: its place in that link's flows
  std::vector<uint32_t> active_;    // active flows
  using Due = std::pair<double, uint32_t>;
  std::priority_queue<Due, std::vector<Due>, std::greater<>> joins_; // waiting flows by join time
  std::priority_queue<Due, std::vector<Due>, std::greater<>> ends_;  // (end, flow), stale entries skipped
  uint32_t mark_ = 0;
  uint64_t solves_ = 0, flows_solved_ = 0;
  // solve()'s scratch
  using Level = std::pair<double, uint64_t>; // a dirty link's level, link << 32 | version
  std::priority_queue<Level, std::vector<Level>, std::greater<>> full_;
  std::vector<uint32_t> tracked_;                 // the flows followed
  // Heaps: followed flows' bound levels; old levels, each entry a link's
  // group (its index) or a flow on its own (its index | single_).
  std::vector<Due> bounded_, olds_, watch_; // watch_: released flows by their links' lowest level
  static constexpr uint32_t single_ = 1u << 31, no_flow = std::numeric_limits<uint32_t>::max();
  double lambda_ = 0, floor_ = 0;                 // the filling's level; no flow below floor_ changes
};

} // namespace pwsim
