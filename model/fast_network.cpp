#include "fast_network.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pwsim {

uint32_t FastNetwork::add_link(double capacity) {
  if (!(capacity > 0))
    throw std::invalid_argument("FastNetwork: a link's capacity must be above 0");
  if (links_.size() >= single_)
    throw std::length_error("FastNetwork: too many links");
  links_.emplace_back();
  links_.back().capacity = capacity;
  return static_cast<uint32_t>(links_.size() - 1);
}

uint32_t FastNetwork::add_flow(double join_s, const std::vector<uint32_t>& route, double penalty, double bound,
                               double bytes) {
  if (!(penalty > 0) || !(bound > 0) || !(bytes >= 0))
    throw std::invalid_argument("FastNetwork: a flow needs a penalty and a bound above 0 and bytes at least 0");
  Flow f;
  Hot h;
  f.remaining = bytes;
  h.penalty = penalty;
  f.bound = bound;
  f.join = std::max(join_s, clock_);
  f.first = static_cast<uint32_t>(route_.size());
  f.count = static_cast<uint32_t>(route.size());
  for (const uint32_t l : route) {
    if (l >= links_.size())
      throw std::out_of_range("FastNetwork: no such link");
    route_.push_back(l);
    route_pos_.push_back(0);
  }
  if (flows_.size() >= single_)
    throw std::length_error("FastNetwork: too many flows");
  const auto id = static_cast<uint32_t>(flows_.size());
  flows_.push_back(f);
  hot_.push_back(h);
  joins_.emplace(f.join, id);
  return id;
}

double FastNetwork::next_event() {
  while (!ends_.empty()) { // drop ends a later solve replaced
    const auto [at, f] = ends_.top();
    if (flows_[f].state == State::active && flows_[f].end == at)
      break;
    ends_.pop();
  }
  const double e = ends_.empty() ? never : ends_.top().first;
  const double j = joins_.empty() ? never : joins_.top().first;
  return std::min(e, j);
}

void FastNetwork::bring(uint32_t id) {
  Flow& f = flows_[id];
  const Hot& h = hot_[id];
  if (f.since < clock_ && h.rate > 0) {
    f.remaining = std::max(0.0, f.remaining - h.rate * (clock_ - f.since));
    f.since = clock_;
  }
}

void FastNetwork::activate(uint32_t id) {
  Flow& f = flows_[id];
  Hot& h = hot_[id];
  f.state = State::active;
  f.since = clock_;
  f.active_at = static_cast<uint32_t>(active_.size());
  active_.push_back(id);
  for (uint32_t k = f.first; k < f.first + f.count; ++k) {
    Link& l = links_[route_[k]];
    route_pos_[k] = static_cast<uint32_t>(l.flows.size());
    l.flows.push_back(id);
    l.slot.push_back(k);
    l.bounds += f.bound;
    l.all_weights += 1.0 / h.penalty;
  }
  h.rate = -1; // not solved yet: never frozen
  if (f.count == 0) { // no shared link: its bound alone
    h.rate = f.bound;
    f.end = clock_ + f.remaining / h.rate;
    ends_.emplace(f.end, id);
  }
}

void FastNetwork::finish(uint32_t id, double at) {
  Flow& f = flows_[id];
  Hot& h = hot_[id];
  f.state = State::ended;
  f.end = at;
  f.remaining = 0;
  for (uint32_t k = f.first; k < f.first + f.count; ++k) {
    Link& l = links_[route_[k]];
    const uint32_t pos = route_pos_[k];
    const uint32_t last_flow = l.flows.back(), last_slot = l.slot.back();
    l.flows[pos] = last_flow;
    l.slot[pos] = last_slot;
    route_pos_[last_slot] = pos;
    l.flows.pop_back();
    l.slot.pop_back();
    l.bounds = l.flows.empty() ? 0 : l.bounds - f.bound;
    l.all_weights = l.flows.empty() ? 0 : l.all_weights - 1.0 / h.penalty;
    l.used = l.flows.empty() ? 0 : l.used - std::max(0.0, h.rate);
  }
  if (h.by != no_link)
    --links_[h.by].fixing;
  const uint32_t moved = active_.back();
  active_[f.active_at] = moved;
  flows_[moved].active_at = f.active_at;
  active_.pop_back();
}

void FastNetwork::advance_to(double t, const std::function<void(uint32_t, double)>& ended) {
  std::vector<uint32_t> seeds, joined;
  for (;;) {
    const double next = next_event();
    if (next > t)
      break;
    clock_ = std::max(clock_, next);
    const double upto = next + merge_s_;
    seeds.clear();
    joined.clear();
    double below = never; // the flows of lower levels keep their rates (solve)
    // The flows due within merge_s end now, in the order they were due.
    while (!ends_.empty() && ends_.top().first <= upto) {
      const auto [at, id] = ends_.top();
      ends_.pop();
      const Flow& f = flows_[id];
      const Hot& h = hot_[id];
      if (f.state != State::active || f.end != at)
        continue; // replaced by a later solve
      for (uint32_t k = f.first; k < f.first + f.count; ++k)
        seeds.push_back(route_[k]);
      below = std::min({below, h.rate * h.penalty, h.level}); // its level
      finish(id, clock_);
      ended(id, clock_);
    }
    while (!joins_.empty() && joins_.top().first <= upto) {
      const uint32_t id = joins_.top().second;
      joins_.pop();
      activate(id);
      joined.push_back(id);
      const Flow& f = flows_[id];
      const Hot& h = hot_[id];
      double lowest = f.bound * h.penalty; // no lower than its level will be
      for (uint32_t k = f.first; k < f.first + f.count; ++k) {
        seeds.push_back(route_[k]);
        const Link& l = links_[route_[k]];
        // The level at which it fills if no flow on it were fixed before:
        // its weights kept as sums carry rounding, and 1e-9 more of them
        // only lowers the level (a flow followed more, none less).
        if (contended(l))
          lowest = std::min(lowest, l.capacity / (l.all_weights * (1 + 1e-9)));
      }
      below = std::min(below, lowest);
    }
    solve(seeds, joined, below);
    if (check_)
      check_rates();
  }
  clock_ = std::max(clock_, t);
  // Keep the heap of ends near the active flows' number.
  if (ends_.size() > 2 * active_.size() + 1024) {
    std::vector<Due> live;
    live.reserve(active_.size());
    for (const uint32_t id : active_)
      if (flows_[id].end < never)
        live.emplace_back(flows_[id].end, id);
    ends_ = decltype(ends_)(std::greater<>(), std::move(live));
  }
}

void FastNetwork::track(uint32_t id) {
  Flow& f = flows_[id];
  Hot& h = hot_[id];
  h.mark = mark_;
  bring(id);
  f.was = h.rate;
  h.rate = -1; // unfixed
  tracked_.push_back(id);
  bool limited = false; // by a contended link
  for (uint32_t k = f.first; k < f.first + f.count && !limited; ++k)
    limited = contended(links_[route_[k]]);
  if (!limited) { // no link can fill before its bound
    fix(id, f.bound, f.bound * h.penalty, no_link);
    return;
  }
  // A flow the last solve fixed by a link is fixed there again, or from
  // its old level on it is followed as a new one (solve): its bound, no
  // lower than that level, counts from then.
  if (f.was >= 0 && h.by != no_link)
    add_old(id);
  else
    bind(id);
}

void FastNetwork::add_old(uint32_t id) {
  // The flows a link fixed are fixed together at its level: one entry for
  // the link's group, one for a flow whose level differs (rounding).
  Flow& f = flows_[id];
  Hot& h = hot_[id];
  Link& by = links_[h.by];
  if (by.group_mark != mark_) {
    by.group_mark = mark_;
    by.group_level = h.level;
    by.group_head = no_flow;
    olds_.emplace_back(h.level, h.by);
    std::push_heap(olds_.begin(), olds_.end(), std::greater<>());
  }
  if (h.level == by.group_level) {
    f.next_old = by.group_head;
    by.group_head = id;
  } else {
    olds_.emplace_back(h.level, id | single_);
    std::push_heap(olds_.begin(), olds_.end(), std::greater<>());
  }
}

void FastNetwork::refix(uint32_t id) {
  Flow& f = flows_[id];
  Hot& h = hot_[id];
  const Link& was_by = links_[h.by];
  if (was_by.mark != mark_ && contended(was_by)) { // its link fills as before
    fix(id, f.was, h.level, h.by);
    return;
  }
  // Its link fills elsewhere: its rate may differ, and so may its links'.
  release(id);
  cover(id);
  bool limited = false;
  for (uint32_t k = f.first; k < f.first + f.count && !limited; ++k)
    limited = contended(links_[route_[k]]);
  if (!limited)
    fix(id, f.bound, f.bound * h.penalty, no_link);
  else
    bind(id);
}

void FastNetwork::bind(uint32_t id) {
  const Flow& f = flows_[id];
  const Hot& h = hot_[id];
  if (f.bound < never) {
    bounded_.emplace_back(f.bound * h.penalty, id);
    std::push_heap(bounded_.begin(), bounded_.end(), std::greater<>());
  }
}

void FastNetwork::make_dirty(uint32_t li) {
  Link& l = links_[li];
  if (l.mark == mark_)
    return;
  l.mark = mark_;
  const double at = std::max(lambda_, floor_);
  const bool fills = contended(l);
  // Summed in locals: track() changes no link of l's state (a flow it
  // fixes at once has no contended link, and fix() leaves others alone).
  double left = l.capacity, weights = 0;
  uint32_t unfixed = 0;
  for (const uint32_t id : l.flows) { // track() leaves l.flows as it is
    const Hot& h = hot_[id];
    // A flow not followed yet is fixed at its rate if the last solve fixed
    // it below the current level; otherwise it is followed from now on.
    if (h.mark != mark_ && !(h.level < at))
      track(id);
    if (h.rate >= 0) {
      left -= h.rate; // fixed below the level: it keeps its share of the link
    } else {
      weights += 1.0 / h.penalty;
      ++unfixed;
    }
  }
  l.left = left;
  l.weights = weights;
  l.unfixed = unfixed;
  if (fills && l.unfixed > 0) {
    ++l.version;
    full_.emplace(std::max(0.0, l.left) / l.weights, uint64_t{li} << 32 | l.version);
  }
}

void FastNetwork::fix(uint32_t id, double rate, double level, uint32_t by) {
  Flow& f = flows_[id];
  Hot& h = hot_[id];
  // A rate as it was (to rounding) is kept as it was: its links fill as before.
  const bool same = f.was >= 0 && std::abs(rate - f.was) <= f.was * 1e-12;
  const double before = std::max(0.0, f.was); // as its links count it in `used`
  h.rate = same ? f.was : rate;
  h.level = level;
  if (h.by != by) {
    if (h.by != no_link)
      --links_[h.by].fixing;
    if (by != no_link)
      ++links_[by].fixing;
    h.by = by;
  }
  const double w = 1.0 / h.penalty, rise = h.rate - before;
  const bool was_released = f.released == mark_;
  f.released = 0;
  for (uint32_t k = f.first; k < f.first + f.count; ++k) {
    const uint32_t li = route_[k];
    Link& l = links_[li];
    l.used += rise;
    if (was_released) {
      --l.rising;
      l.rising_weights -= w;
      l.rising_rates -= before;
    }
    if (l.mark == mark_) {
      if (!contended(l))
        continue; // it never fills
      l.left -= h.rate;
      l.weights -= w;
      --l.unfixed;
      ++l.version; // its entry in full_ stays a lower bound (solve)
    } else if (!same && contended(l) && (l.fixing > 0 || rise > 0)) {
      touch(li); // it counts f at its new rate (a slack link: lower, it stays slack)
    }
  }
}

double FastNetwork::touch(uint32_t li) {
  Link& l = links_[li];
  if (l.mark == mark_)
    return never;
  if (l.fixing > 0) { // (one no longer contended frees the flows it fixed)
    make_dirty(li);
    return never;
  }
  if (!contended(l))
    return never;
  // Slack: its flows' rates sum to `used` (to rounding, hence the margin).
  const bool rising = l.rising_mark == mark_ && l.rising > 0;
  const double room = l.capacity * (1 - 1e-9) - l.used + (rising ? l.rising_rates : 0);
  if (!rising) {
    if (!(room > 0))
      make_dirty(li);
    return never; // its load rises no more in this solve
  }
  const double level = room / l.rising_weights;
  if (!(level > lambda_ && l.rising_weights > 0)) {
    make_dirty(li);
    return never;
  }
  return level;
}

void FastNetwork::cover(uint32_t id) {
  const Flow& f = flows_[id];
  double lowest = never;
  for (uint32_t k = f.first; k < f.first + f.count; ++k)
    lowest = std::min(lowest, touch(route_[k]));
  if (lowest < never) {
    watch_.emplace_back(lowest, id);
    std::push_heap(watch_.begin(), watch_.end(), std::greater<>());
  }
}

void FastNetwork::release(uint32_t id) {
  Flow& f = flows_[id];
  f.released = mark_;
  const double w = 1.0 / hot_[id].penalty, was = std::max(0.0, f.was);
  for (uint32_t k = f.first; k < f.first + f.count; ++k) {
    Link& l = links_[route_[k]];
    if (l.rising_mark != mark_) {
      l.rising_mark = mark_;
      l.rising = 0;
      l.rising_weights = l.rising_rates = 0;
    }
    ++l.rising;
    l.rising_weights += w;
    l.rising_rates += was;
  }
}

double FastNetwork::lowest_link() {
  // A link's level only rises as its flows are fixed at lambda (at most its
  // level): its entry stays a lower bound, brought up to date when it comes
  // to the top.
  while (!full_.empty()) {
    const uint64_t key = full_.top().second;
    Link& l = links_[key >> 32];
    if (l.unfixed == 0) {
      full_.pop();
      continue;
    }
    if (l.version == static_cast<uint32_t>(key))
      return full_.top().first;
    full_.pop();
    if (!(l.weights > 0)) { // rounding: sum the unfixed again
      l.weights = 0;
      for (const uint32_t o : l.flows)
        if (hot_[o].rate < 0)
          l.weights += 1.0 / hot_[o].penalty;
    }
    full_.emplace(std::max(0.0, l.left) / l.weights, (key >> 32) << 32 | l.version);
  }
  return never;
}

void FastNetwork::refix_old(uint32_t key) {
  if (key & single_) {
    if (hot_[key & ~single_].rate < 0)
      refix(key & ~single_);
    return;
  }
  // A link's group; flows followed from now on at this link form a new one.
  Link& l = links_[key];
  l.group_mark = 0;
  for (uint32_t id = l.group_head; id != no_flow; id = flows_[id].next_old)
    if (hot_[id].rate < 0) // not fixed since it was followed
      refix(id);
}

void FastNetwork::fill(uint32_t li) {
  Link& l = links_[li];
  for (size_t i = 0; i < l.flows.size() && l.unfixed > 0; ++i) { // fix() leaves l.flows as it is
    const uint32_t id = l.flows[i];
    if (hot_[id].rate < 0)
      fix(id, std::min(flows_[id].bound, lambda_ / hot_[id].penalty), lambda_, li);
  }
}

void FastNetwork::solve(const std::vector<uint32_t>& seed_links, const std::vector<uint32_t>& joined,
                        double below) {
  ++mark_;
  tracked_.clear();
  bounded_.clear();
  olds_.clear();
  watch_.clear();
  full_ = {};
  lambda_ = 0;
  // The flows fixed below `below` (by more than rounding) keep their rates.
  floor_ = below < never ? below * (1 - 1e-12) : std::numeric_limits<double>::max();
  // The flows that joined are followed from the start, and rise from 0;
  // the links of those that joined or ended are dirty if they fixed any.
  // All are released before any link is made dirty (which follows the
  // flows on it, those that joined among them).
  for (const uint32_t id : joined)
    if (hot_[id].rate < 0)
      release(id);
  for (const uint32_t id : joined)
    if (hot_[id].mark != mark_ && hot_[id].rate < 0)
      track(id);
  for (const uint32_t id : joined)
    cover(id);
  for (const uint32_t li : seed_links)
    touch(li);
  // Progressive filling over the dirty links: lambda grows; flow f runs at
  // lambda / penalty_f. The next event is the lowest of a dirty link's
  // level (kept up to date in full_ by its version), a followed flow's
  // bound, and a followed flow's old level (where the last solve fixed it).
  const auto pop = [](std::vector<Due>& heap) {
    const Due top = heap.front();
    std::pop_heap(heap.begin(), heap.end(), std::greater<>());
    heap.pop_back();
    return top;
  };
  for (;;) {
    const double by_link = lowest_link();
    while (!bounded_.empty() && hot_[bounded_.front().second].rate >= 0)
      pop(bounded_);
    const double by_bound = bounded_.empty() ? never : bounded_.front().first;
    const double by_old = olds_.empty() ? never : olds_.front().first;
    if (full_.empty() && bounded_.empty() && olds_.empty())
      break; // every flow followed is fixed: the watched links stay slack
    const double by_watch = watch_.empty() ? never : watch_.front().first;
    if (!watch_.empty() && by_watch <= std::min({by_link, by_bound, by_old})) {
      const uint32_t id = pop(watch_).second;
      lambda_ = std::max(lambda_, by_watch);
      cover(id); // its links that can fill now dirty, the others watched on
    } else if (!bounded_.empty() && by_bound <= by_link && by_bound <= by_old) {
      const uint32_t id = pop(bounded_).second;
      lambda_ = std::max(lambda_, by_bound);
      fix(id, flows_[id].bound, by_bound, no_link);
    } else if (!olds_.empty() && by_old <= by_link) {
      const uint32_t key = pop(olds_).second;
      lambda_ = std::max(lambda_, by_old);
      refix_old(key);
    } else {
      const uint32_t li = static_cast<uint32_t>(full_.top().second >> 32);
      full_.pop();
      lambda_ = std::max(lambda_, by_link); // rounding never lowers the level
      fill(li);
    }
  }
  if (tracked_.empty())
    return;
  ++solves_;
  flows_solved_ += tracked_.size();
  for (const uint32_t id : tracked_) {
    Flow& f = flows_[id];
    const Hot& h = hot_[id];
    f.since = clock_;
    // A rate the solve left as it was keeps its end, and the end's entry in
    // ends_ stays good.
    if (f.was > 0 && f.end < never && h.rate == f.was)
      continue;
    f.end = h.rate > 0 ? clock_ + f.remaining / h.rate : never;
    if (f.end < never)
      ends_.emplace(f.end, id);
  }
}

void FastNetwork::check_rates() const {
  // Plain progressive filling: lambda rises to the lowest of every link's
  // level and every unfixed flow's bound level; those flows are fixed.
  std::vector<double> rate(flows_.size(), -1), left(links_.size()), weights(links_.size(), 0);
  std::vector<uint32_t> version(links_.size(), 0);
  using Event = std::pair<double, uint64_t>; // a link's level (link << 32 | version), a flow's bound (flow | 1 << 63)
  std::priority_queue<Event, std::vector<Event>, std::greater<>> events;
  constexpr uint64_t bound_event = uint64_t{1} << 63;
  for (size_t l = 0; l < links_.size(); ++l)
    left[l] = links_[l].capacity;
  for (const uint32_t id : active_) {
    const Flow& f = flows_[id];
    for (uint32_t k = f.first; k < f.first + f.count; ++k)
      weights[route_[k]] += 1.0 / hot_[id].penalty;
    if (f.count == 0)
      rate[id] = f.bound;
    else if (f.bound < never)
      events.emplace(f.bound * hot_[id].penalty, bound_event | id);
  }
  for (size_t l = 0; l < links_.size(); ++l)
    if (weights[l] > 0)
      events.emplace(left[l] / weights[l], uint64_t{l} << 32);
  const auto fix_at = [&](uint32_t id, double r) {
    rate[id] = r;
    const Flow& f = flows_[id];
    for (uint32_t k = f.first; k < f.first + f.count; ++k) {
      const uint32_t l = route_[k];
      left[l] -= r;
      weights[l] -= 1.0 / hot_[id].penalty;
      if (weights[l] > 1e-300)
        events.emplace(std::max(0.0, left[l]) / weights[l], uint64_t{l} << 32 | ++version[l]);
    }
  };
  double lambda = 0;
  while (!events.empty()) {
    const auto [level, key] = events.top();
    events.pop();
    if (key & bound_event) {
      const auto id = static_cast<uint32_t>(key & ~bound_event);
      if (rate[id] < 0)
        fix_at(id, flows_[id].bound);
      continue;
    }
    const auto l = static_cast<uint32_t>(key >> 32);
    if (static_cast<uint32_t>(key) != version[l])
      continue;
    lambda = std::max(lambda, level);
    for (const uint32_t id : links_[l].flows)
      if (rate[id] < 0)
        fix_at(id, std::min(flows_[id].bound, lambda / hot_[id].penalty));
  }
  for (const uint32_t id : active_) {
    const double got = std::max(0.0, hot_[id].rate), want = std::max(0.0, rate[id]);
    if (std::abs(got - want) > 1e-9 * want)
      throw std::logic_error("FastNetwork self-check: flow " + std::to_string(id) + " at " + std::to_string(clock_) +
                             " s runs at " + std::to_string(got) + " bytes/s, a whole solve gives " +
                             std::to_string(want));
  }
}

void FastNetwork::clear_flows() {
  for (Link& l : links_) {
    l.flows.clear();
    l.slot.clear();
    l.bounds = l.all_weights = l.used = 0;
    l.fixing = 0;
  }
  flows_.clear();
  hot_.clear();
  route_.clear();
  route_pos_.clear();
  active_.clear();
  joins_ = {};
  ends_ = {};
  clock_ = 0;
}

} // namespace pwsim
