#include "mimd_machine.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <queue>
#include <stdexcept>
#include <unordered_map>

#include <simgrid/s4u.hpp>
#include <xbt/config.hpp>

#include "errors.hpp"
#include "fast_network.hpp"
#include "tracing.hpp"

namespace sg4 = simgrid::s4u;

namespace pwsim {

struct PendingSends::Impl {
  std::vector<sg4::CommPtr> comms;
  std::vector<double> alone_s; // each put's time alone on its route
  // The fast fidelity's puts: their messages (FastNet), start and time alone.
  std::vector<uint32_t> fast;
  std::vector<double> start_s, fast_alone_s;
};

PendingSends::PendingSends() : impl_(std::make_unique<Impl>()) {}
PendingSends::~PendingSends() = default;
PendingSends::PendingSends(PendingSends&&) noexcept = default;
PendingSends& PendingSends::operator=(PendingSends&&) noexcept = default;
size_t PendingSends::size() const { return impl_ ? impl_->comms.size() + impl_->fast.size() : 0; }

namespace {

// The fast fidelity's network (MimdMachine::set_fidelity; FastNetwork):
// one flow a message over the shared links (all but FATPIPE ones) of the
// route SimGrid gives, shared by weighted max-min as CM02 shares them: the
// flow joins its links after its route's latency (times the latency
// factor), its sharing penalty is the route's latency (plus weight-S over
// each link's bandwidth; 1 on a route of no latency), its rate at most its
// narrowest link's bandwidth (FATPIPE links included) and TCP-gamma / (2 x
// latency). A timer actor runs the flows with the clock and wakes the PEs
// waiting for a message that has arrived; a put that makes something happen
// sooner wakes the timer.
struct FastRoute {
  double latency = 0, penalty = 1, bound = std::numeric_limits<double>::infinity();
  std::vector<uint32_t> shared; // FastNetwork's links
};

struct FastMessage {
  Packet* packet = nullptr; // nullptr: a round trip's request or reply
  uint32_t flow = 0;
  bool has_flow = false, arrived = false;
  double arrival = 0; // once arrived
};

struct FastNet {
  FastNetwork flows;
  std::unordered_map<const sg4::Link*, uint32_t> index;  // SimGrid's link -> flows' link
  std::unordered_map<uint64_t, FastRoute> routes;       // by node pair
  std::vector<FastMessage> messages;                     // this run's, by id
  std::vector<uint32_t> message_of;                      // [flow]
  std::unordered_multimap<uint32_t, uint32_t> waiters;  // message -> PEs suspended until it arrives
  std::vector<std::vector<std::deque<uint32_t>>> inbox; // [pe][box]: messages put, not yet taken, in put order
  std::vector<uint32_t> waiting;                         // [pe]: 1 + the box its actor is suspended on, 0 none
  std::vector<sg4::ActorPtr> actors;                     // [pe], during a run
  // The timer: it waits on `wake` until the flows' next event.
  sg4::MutexPtr mutex;
  sg4::ConditionVariablePtr wake;
  double armed = std::numeric_limits<double>::infinity(); // when the timer wakes next
  // CM02's settings as SimGrid read them (routes() fills them).
  double latency_factor = 1, weight_s = 0, tcp_gamma = 0;

  void forget_links() {
    index.clear();
    routes.clear();
    flows = FastNetwork();
  }
  void drop_packets() {
    for (auto& boxes : inbox)
      for (auto& q : boxes) {
        for (const uint32_t m : q)
          delete messages[m].packet;
        q.clear();
      }
  }
  ~FastNet() { drop_packets(); }

  // The flows run to now: the messages that arrived by then wake their PEs.
  // Waking one is a simcall, which lets other actors run (and sync): the
  // PEs are woken once the state is whole again.
  void sync(double now) {
    std::vector<sg4::ActorPtr> wake_up;
    flows.advance_to(now, [this, &wake_up](uint32_t flow, double at) {
      const uint32_t m = message_of[flow];
      messages[m].arrived = true;
      messages[m].arrival = at;
      const auto [from, to] = waiters.equal_range(m);
      for (auto it = from; it != to; ++it)
        if (actors[it->second])
          wake_up.push_back(actors[it->second]);
      waiters.erase(from, to);
    });
    for (const sg4::ActorPtr& a : wake_up)
      a->resume();
  }
  // After a put: the timer wakes sooner if something now happens sooner.
  void rearm() {
    if (wake && flows.next_event() < armed) {
      armed = flows.next_event();
      wake->notify_one();
    }
  }
};


} // namespace

struct MimdMachine::Impl {
  std::vector<sg4::Host*> hosts;                   // one a node
  std::vector<std::vector<sg4::Mailbox*>> boxes;   // [pe][box index]
  sg4::BarrierPtr barrier;
  TracingCategories tracing;
  FastNet fast;

  sg4::Host* host_of(const MimdMachine& m, uint32_t pe) const { return hosts[m.node_of(pe)]; }
};

MimdMachine::MimdMachine(const PlatformSpec& spec)
    : spec_(spec), pes_(static_cast<uint32_t>(spec.params().pe_count)),
      per_node_(static_cast<uint32_t>(spec.params().pes_per_node)), dims_(spec.torus_dims()),
      clock_hz_(spec.params().clock_hz),
      overhead_cycles_(static_cast<uint64_t>(std::llround(spec.params().message_overhead_cycles))),
      request_bytes_(static_cast<uint64_t>(spec.params().remote_request_bytes)),
      barrier_cycles_(static_cast<uint64_t>(std::llround(spec.params().barrier_cycles))),
      impl_(std::make_unique<Impl>()), pe_(pes_) {
  const sg4::Engine* engine = sg4::Engine::get_instance();
  const uint32_t nodes = pes_ / per_node_;
  for (uint32_t n = 0; n < nodes; ++n) {
    const std::string name = spec.network().prefix + std::to_string(n);
    sg4::Host* h = engine->host_by_name_or_null(name);
    if (!h)
      throw InputError(spec.file() + ": SimGrid loaded no host named '" + name + "'");
    if (h->get_core_count() != static_cast<int>(per_node_))
      throw InputError(spec.file() + ": host '" + name + "' has " + std::to_string(h->get_core_count()) +
                       " cores, not pes_per_node");
    impl_->hosts.push_back(h);
  }
  lag_.assign(pes_, 0);
  deferring_.assign(pes_, 0);
  for (uint32_t p = 0; p < pes_; ++p)
    speed_.push_back(impl_->host_of(*this, p)->get_speed());
  impl_->boxes.resize(pes_);
  impl_->fast.inbox.resize(pes_);
  impl_->fast.waiting.assign(pes_, 0);
  impl_->fast.actors.resize(pes_);
  impl_->barrier = sg4::Barrier::create(pes_);
  phase_names_ = {""};
  pe_phase_.assign(pes_, 0);
  pe_kinds_.resize(pes_);
}

void MimdMachine::set_phase(uint32_t pe, std::string_view phase) {
  auto it = std::find(phase_names_.begin(), phase_names_.end(), phase);
  if (it == phase_names_.end())
    it = phase_names_.insert(phase_names_.end(), std::string(phase));
  pe_phase_.at(pe) = static_cast<uint32_t>(it - phase_names_.begin());
}

MimdMachine::PeKinds& MimdMachine::kinds(uint32_t pe) {
  auto& k = pe_kinds_[pe];
  if (k.size() <= pe_phase_[pe])
    k.resize(pe_phase_[pe] + 1);
  return k[pe_phase_[pe]];
}

MimdPeTime MimdMachine::pe_time(uint32_t pe, std::initializer_list<std::string_view> phases) const {
  PeKinds sum;
  const auto& k = pe_kinds_.at(pe);
  for (size_t i = 0; i < k.size(); ++i)
    if (std::find(phases.begin(), phases.end(), std::string_view(phase_names_[i])) != phases.end()) {
      sum.work.add(k[i].work);
      sum.communication.add(k[i].communication);
      sum.barrier.add(k[i].barrier);
      sum.barrier_s.add(k[i].barrier_s);
      sum.contention.add(k[i].contention);
    }
  return {sum.work.value(), sum.communication.value(), sum.barrier.value(), sum.barrier_s.value(),
          sum.contention.value()};
}

double MimdMachine::alone_s(uint32_t a, uint32_t b, uint64_t bytes) {
  const uint64_t key = uint64_t{node_of(a)} << 32 | node_of(b);
  auto it = routes_.find(key);
  if (it == routes_.end()) {
    std::vector<sg4::Link*> links;
    double lat = 0;
    impl_->host_of(*this, a)->route_to(impl_->host_of(*this, b), links, &lat);
    double bw = std::numeric_limits<double>::infinity();
    for (const sg4::Link* l : links)
      bw = std::min(bw, l->get_bandwidth());
    it = routes_.emplace(key, std::pair{lat, bw}).first;
  }
  return it->second.first + static_cast<double>(bytes) / it->second.second;
}

void MimdMachine::set_ideal(IdealParts parts) {
  std::vector<sg4::Link*> links = sg4::Engine::get_instance()->get_all_links();
  if (parts.network && !ideal_.network) {
    kept_links_.clear();
    for (sg4::Link* l : links) {
      kept_links_.emplace_back(l->get_bandwidth(), l->get_latency());
      l->set_bandwidth(1e15);
      l->set_latency(0);
    }
  } else if (!parts.network && ideal_.network) {
    for (size_t i = 0; i < links.size() && i < kept_links_.size(); ++i) {
      links[i]->set_bandwidth(kept_links_[i].first);
      links[i]->set_latency(kept_links_[i].second);
    }
    kept_links_.clear();
  }
  routes_.clear();
  impl_->fast.forget_links();
  ideal_ = parts;
}

void MimdMachine::set_fidelity(Fidelity f) {
  fidelity_ = f;
  impl_->fast.forget_links();
}

uint32_t MimdMachine::fast_message(uint32_t a, uint32_t b, uint64_t bytes, Packet* packet, double* alone,
                                   uint32_t box) {
  FastNet& net = impl_->fast;
  const double now = sg4::Engine::get_clock(); // the sender has settled
  // Waking a PE is a simcall that lets the others run (and put): the flows
  // are brought to now first, and the message is then made whole (its id,
  // its flow, its place in the receiver's mailbox) before anything yields.
  net.sync(now);
  if (ideal_.network) { // free: arrived at once
    const auto id = static_cast<uint32_t>(net.messages.size());
    net.messages.push_back({packet, 0, false, true, now});
    if (packet)
      net.inbox[b][box].push_back(id);
    if (alone)
      *alone = 0;
    return id;
  }
  if (net.routes.empty()) { // CM02's settings, as SimGrid has read them
    if (simgrid::config::get_value<double>("network/bandwidth-factor") != 1.0 ||
        simgrid::config::get_value<bool>("network/crosstraffic") ||
        simgrid::config::get_value<std::string>("network/model") == "SMPI" ||
        simgrid::config::get_value<std::string>("network/model") == "IB")
      throw InputError(spec_.file() +
                       ": the fast MIMD fidelity models CM02 with network/bandwidth-factor 1 and "
                       "network/crosstraffic 0 (use --fidelity reference)");
    net.latency_factor = simgrid::config::get_value<double>("network/latency-factor");
    net.weight_s = simgrid::config::get_value<double>("network/weight-S");
    net.tcp_gamma = simgrid::config::get_value<double>("network/TCP-gamma");
    net.flows.set_merge(simgrid::config::get_value<double>("surf/precision")); // events as close are one
  }
  const uint64_t key = uint64_t{node_of(a)} << 32 | node_of(b);
  auto it = net.routes.find(key);
  if (it == net.routes.end()) {
    std::vector<sg4::Link*> links;
    FastRoute r;
    double latency = 0;
    impl_->host_of(*this, a)->route_to(impl_->host_of(*this, b), links, &latency);
    // CM02: the penalty is the route's latency (plus weight-S over each
    // link's bandwidth), the bound its narrowest link and TCP-gamma over
    // twice the latency, the latency paid times the latency factor.
    double penalty = latency;
    for (const sg4::Link* l : links) {
      r.bound = std::min(r.bound, l->get_bandwidth());
      if (net.weight_s > 0)
        penalty += net.weight_s / l->get_bandwidth();
      if (l->get_sharing_policy() == sg4::Link::SharingPolicy::FATPIPE)
        continue; // every flow gets its whole bandwidth
      const auto [at, fresh] = net.index.emplace(l, static_cast<uint32_t>(net.flows.link_count()));
      if (fresh)
        net.flows.add_link(l->get_bandwidth());
      r.shared.push_back(at->second);
    }
    if (latency > 0 && net.tcp_gamma > 0)
      r.bound = std::min(r.bound, net.tcp_gamma / (2 * latency));
    r.penalty = penalty > 0 ? penalty : 1.0;
    r.latency = latency * net.latency_factor;
    it = net.routes.emplace(key, std::move(r)).first;
  }
  const FastRoute& r = it->second;
  const double size = static_cast<double>(bytes);
  const auto id = static_cast<uint32_t>(net.messages.size());
  const uint32_t flow = net.flows.add_flow(now + r.latency, r.shared, r.penalty, r.bound, size);
  net.message_of.resize(std::max<size_t>(net.message_of.size(), flow + 1));
  net.message_of[flow] = id;
  net.messages.push_back({packet, flow, true, false, 0});
  if (packet)
    net.inbox[b][box].push_back(id);
  if (alone)
    *alone = r.latency + size / r.bound;
  if (r.latency <= 0)
    net.sync(now); // it joins now
  net.rearm();
  return id;
}

void MimdMachine::fast_wait(uint32_t pe, uint32_t m) {
  FastNet& net = impl_->fast;
  net.sync(sg4::Engine::get_clock());
  if (!net.messages[m].arrived) { // not by SimGrid's clock: perhaps by the PE's
    settle(pe);
    net.sync(sg4::Engine::get_clock());
  }
  while (!net.messages[m].arrived) { // the timer wakes it when it has
    net.waiters.emplace(m, pe);
    sg4::this_actor::suspend();
  }
}

std::unique_ptr<Packet> MimdMachine::fast_get(uint32_t pe, uint32_t box) {
  FastNet& net = impl_->fast;
  std::deque<uint32_t>& q = net.inbox[pe][box];
  if (q.empty())
    settle(pe); // a put made later than the PE's own time cannot be its
  while (q.empty()) { // until a put wakes it
    net.waiting[pe] = box + 1;
    sg4::this_actor::suspend();
  }
  // The first put, once it has arrived: a SimGrid mailbox with a permanent
  // receiver hands its communications over in the order they were put.
  const uint32_t m = q.front();
  fast_wait(pe, m);
  q.pop_front();
  std::unique_ptr<Packet> p(net.messages[m].packet);
  net.messages[m].packet = nullptr;
  return p;
}

MimdMachine::~MimdMachine() = default;

void MimdMachine::set_mailboxes(const std::vector<std::string>& names) {
  for (size_t i = 0; i < names.size(); ++i)
    if (std::find(names.begin(), names.begin() + static_cast<std::ptrdiff_t>(i), names[i]) !=
        names.begin() + static_cast<std::ptrdiff_t>(i))
      throw std::invalid_argument("MIMD model: mailbox '" + names[i] + "' named twice");
  box_names_ = names;
  for (uint32_t p = 0; p < pes_; ++p) {
    auto& boxes = impl_->boxes[p];
    boxes.clear();
    for (const auto& b : names)
      boxes.push_back(sg4::Mailbox::by_name("pe" + std::to_string(p) + "/" + b));
  }
  impl_->fast.drop_packets(); // the fast fidelity's: packets left from an earlier program go
  for (auto& boxes : impl_->fast.inbox)
    boxes.assign(names.size(), {});
}

uint32_t MimdMachine::mailbox(std::string_view name) const {
  const auto it = std::find(box_names_.begin(), box_names_.end(), name);
  if (it == box_names_.end())
    throw std::invalid_argument("MIMD model: no mailbox named '" + std::string(name) + "'");
  return static_cast<uint32_t>(it - box_names_.begin());
}

std::array<uint32_t, 3> MimdMachine::node_coords(uint32_t node) const {
  return {node % dims_[0], (node / dims_[0]) % dims_[1], node / (dims_[0] * dims_[1])};
}

uint32_t MimdMachine::hops(uint32_t a, uint32_t b) const {
  if (node_of(a) == node_of(b))
    return 0;
  if (!spec_.torus()) {
    // The links SimGrid routes: a fat tree's up to the nearest common switch
    // and down again, a dragonfly's minimal route between groups.
    std::vector<sg4::Link*> links;
    double lat = 0;
    impl_->host_of(*this, a)->route_to(impl_->host_of(*this, b), links, &lat);
    return static_cast<uint32_t>(links.size());
  }
  const auto ca = node_coords(node_of(a)), cb = node_coords(node_of(b));
  uint32_t h = 0;
  for (int i = 0; i < 3; ++i) {
    const uint32_t d = ca[i] > cb[i] ? ca[i] - cb[i] : cb[i] - ca[i];
    h += std::min(d, dims_[i] - d);
  }
  return h;
}

double MimdMachine::now_s() const {
  if (!defer_ || sg4::Actor::is_maestro())
    return sg4::Engine::get_clock();
  const auto pid = static_cast<size_t>(sg4::Actor::self()->get_pid());
  return pid < pe_of_pid_.size() && pe_of_pid_[pid] ? now_s(pe_of_pid_[pid] - 1) : sg4::Engine::get_clock();
}

double MimdMachine::now_s(uint32_t pe) const { return sg4::Engine::get_clock() + lag_[pe]; }

void MimdMachine::defer_compute(uint32_t pe, bool on) {
  if (!on)
    settle(pe);
  deferring_.at(pe) = on && defer_;
}

void MimdMachine::settle(uint32_t pe) {
  if (lag_[pe] > 0) {
    const double owed = lag_[pe];
    lag_[pe] = 0;
    sg4::this_actor::sleep_for(owed);
  }
}

void MimdMachine::compute(uint32_t pe, uint64_t cyc, std::string_view label) {
  execute(pe, cyc, label, PeActivity::compute);
}

void MimdMachine::execute(uint32_t pe, uint64_t cyc, std::string_view label, PeActivity as, std::string_view shown) {
  if (cyc == 0)
    return;
  const bool startup = as == PeActivity::send; // a message's start-up: communication
  const bool free = startup ? ideal_.network : ideal_.compute;
  const std::string* cat = free ? nullptr : &impl_->tracing.of(label);
  const bool traced = cat && !cat->empty();
  if (traced)
    settle(pe); // a traced execution is SimGrid's
  const double t0 = now_s(pe);
  if (free) {
    // counted, no time
  } else if (deferring_[pe] && !traced) {
    // Alone on its core: cycles over the core's speed, handed to SimGrid
    // with the PE's next work or exchange (settle).
    lag_[pe] += static_cast<double>(cyc) / speed_[pe];
  } else if (!traced) {
    sg4::this_actor::execute(static_cast<double>(cyc));
  } else {
    start_exec(impl_->host_of(*this, pe), static_cast<double>(cyc), *cat)->wait();
  }
  const double dt = now_s(pe) - t0;
  pe_[pe].compute_s += dt;
  (startup ? kinds(pe).communication : kinds(pe).work).add(dt);
  OpCounters c;
  c.ops = 1;
  c.simulated_s = dt;
  stats_.record(label, c);
  impl_->tracing.count(impl_->host_of(*this, pe)->get_name(), label, 1, t0, now_s(pe));
  note(pe, as, shown.empty() ? label : shown, t0);
}

void MimdMachine::put(uint32_t pe, uint32_t dst, uint32_t box, std::unique_ptr<Packet> packet, uint64_t wire_bytes,
                      std::string_view label, PendingSends& sends) {
  if (dst >= pes_)
    throw std::out_of_range("MIMD put: destination PE outside the machine");
  if (wire_bytes == 0)
    throw std::invalid_argument("MIMD put: a message carries at least 1 byte");
  if (box >= box_names_.size())
    throw std::out_of_range("MIMD put: no mailbox " + std::to_string(box));
  const double t0 = now_s(pe);
  execute(pe, overhead_cycles_, "message_overhead", PeActivity::send, label);
  settle(pe); // the put is seen by the receiver and the network
  packet->src = pe;
  if (timeline_)
    packet->timeline_flow = timeline_->put(pe, dst, label, 0.5 * (t0 + now_s(pe)), wire_bytes);
  Packet* raw = packet.release(); // the receiver's get() takes it back
  if (!sends.impl_) // moved from
    sends.impl_ = std::make_unique<PendingSends::Impl>();
  if (fidelity_ == Fidelity::fast) {
    double alone = 0;
    sends.impl_->start_s.push_back(now_s(pe));
    const uint32_t m = fast_message(pe, dst, wire_bytes, raw, &alone, box);
    FastNet& net = impl_->fast;
    sends.impl_->fast.push_back(m);
    sends.impl_->fast_alone_s.push_back(alone);
    if (net.waiting[dst] == box + 1) {
      net.waiting[dst] = 0;
      net.actors[dst]->resume();
    }
  } else if (const std::string& cat = impl_->tracing.of(label); cat.empty()) {
    sends.impl_->alone_s.push_back(alone_s(pe, dst, wire_bytes));
    sends.impl_->comms.push_back(impl_->boxes[dst][box]->put_async(raw, wire_bytes));
  } else {
    sends.impl_->alone_s.push_back(alone_s(pe, dst, wire_bytes));
    sg4::CommPtr c = impl_->boxes[dst][box]->put_init(raw, wire_bytes);
    c->set_tracing_category(cat);
    sends.impl_->comms.push_back(c->start());
  }
  pe_[pe].messages += 1;
  pe_[pe].bytes += wire_bytes;
  OpCounters oc;
  oc.unit = MachineUnit::network;
  oc.messages = 1;
  oc.bytes = wire_bytes;
  oc.hop_transfers = hops(pe, dst);
  stats_.record(label, oc);
}

void MimdMachine::wait_sends(uint32_t pe, PendingSends& sends) {
  const double t0 = now_s(pe);
  double beyond = 0; // the most any put took beyond its time alone on its route
  if (sends.impl_) {
    auto& comms = sends.impl_->comms;
    for (size_t i = 0; i < comms.size(); ++i) {
      comms[i]->wait();
      const double took = comms[i]->get_finish_time() - comms[i]->get_start_time();
      if (i < sends.impl_->alone_s.size())
        beyond = std::max(beyond, took - sends.impl_->alone_s[i]);
    }
    comms.clear();
    sends.impl_->alone_s.clear();
    auto& fast = sends.impl_->fast;
    for (size_t i = 0; i < fast.size(); ++i) {
      fast_wait(pe, fast[i]);
      const double took = impl_->fast.messages[fast[i]].arrival - sends.impl_->start_s[i];
      beyond = std::max(beyond, took - sends.impl_->fast_alone_s[i]);
    }
    fast.clear();
    sends.impl_->start_s.clear();
    sends.impl_->fast_alone_s.clear();
  }
  const double waited = now_s(pe) - t0;
  pe_[pe].send_wait_s += waited;
  kinds(pe).communication.add(waited);
  if (beyond > 0)
    kinds(pe).contention.add(std::min(waited, beyond));
  if (now_s(pe) > t0)
    note(pe, PeActivity::wait, "wait_sends", t0);
}

std::unique_ptr<Packet> MimdMachine::get(uint32_t pe, uint32_t box) {
  const double t0 = now_s(pe);
  std::unique_ptr<Packet> p = fidelity_ == Fidelity::fast
                                  ? fast_get(pe, box)
                                  : std::unique_ptr<Packet>(impl_->boxes.at(pe).at(box)->get<Packet>());
  kinds(pe).communication.add(now_s(pe) - t0);
  if (timeline_) {
    note(pe, PeActivity::receive, box_names_[box], t0);
    timeline_->delivered(p->timeline_flow, pe, 0.5 * (t0 + now_s(pe)));
  }
  return p;
}

bool MimdMachine::ready(uint32_t pe, uint32_t box) {
  if (fidelity_ == Fidelity::fast) {
    FastNet& net = impl_->fast;
    const std::deque<uint32_t>& q = net.inbox.at(pe).at(box);
    if (q.empty())
      settle(pe); // a put up to the PE's own time may come
    if (q.empty())
      return false;
    net.sync(sg4::Engine::get_clock());
    if (!net.messages[q.front()].arrived && lag_[pe] > 0) { // perhaps by the PE's time
      settle(pe);
      net.sync(sg4::Engine::get_clock());
    }
    return net.messages[q.front()].arrived; // as a mailbox's front
  }
  return impl_->boxes.at(pe).at(box)->ready();
}

void MimdMachine::round_trip(uint32_t pe, uint32_t dst, uint64_t reply_bytes, const std::function<void()>& at_target,
                             std::string_view label) {
  execute(pe, overhead_cycles_, "message_overhead", PeActivity::send, label);
  settle(pe); // the request is seen by the network and the target
  const double t0 = now_s(pe);
  sg4::Host* const here = impl_->host_of(*this, pe);
  sg4::Host* const there = impl_->host_of(*this, dst);
  const std::string& cat = impl_->tracing.of(label);
  const uint64_t reply = std::max<uint64_t>(reply_bytes, 1);
  const bool fast = fidelity_ == Fidelity::fast;
  if (!ideal_.network) {
    if (fast)
      fast_wait(pe, fast_message(pe, dst, request_bytes_, nullptr, nullptr));
    else
      start_sendto(here, there, request_bytes_, cat)->wait();
  }
  if (at_target)
    at_target();
  if (!ideal_.network) {
    if (fast)
      fast_wait(pe, fast_message(dst, pe, reply, nullptr, nullptr));
    else
      start_sendto(there, here, reply, cat)->wait();
  }
  const double took = now_s(pe) - t0;
  pe_[pe].round_trip_s += took;
  kinds(pe).communication.add(took);
  if (!ideal_.network) {
    const double beyond = took - alone_s(pe, dst, request_bytes_) - alone_s(dst, pe, reply);
    if (beyond > 0)
      kinds(pe).contention.add(beyond);
  }
  pe_[pe].round_trips += 1;
  pe_[pe].messages += 2;
  pe_[pe].bytes += request_bytes_ + reply_bytes;
  OpCounters oc;
  oc.unit = MachineUnit::network;
  oc.messages = 2;
  oc.bytes = request_bytes_ + reply_bytes;
  oc.hop_transfers = 2 * uint64_t{hops(pe, dst)};
  oc.simulated_s = now_s(pe) - t0;
  stats_.record(label, oc);
  note(pe, PeActivity::wait, label, t0);
}

void MimdMachine::barrier(uint32_t pe) {
  settle(pe);
  const double t0 = now_s(pe);
  impl_->barrier->wait();
  const double met = now_s(pe);
  if (ideal_.sync) {
    // free
  } else if (deferring_[pe]) {
    lag_[pe] += static_cast<double>(barrier_cycles_) / speed_[pe]; // the barrier network's, handed on with the next
  } else {
    sg4::this_actor::execute(static_cast<double>(barrier_cycles_));
  }
  pe_[pe].barrier_wait_s += now_s(pe) - t0;
  kinds(pe).barrier.add(now_s(pe) - t0);
  kinds(pe).barrier_s.add(now_s(pe) - met);
  note(pe, PeActivity::wait, "barrier", t0);
}

void MimdMachine::become_receiver(uint32_t pe) {
  for (auto* mb : impl_->boxes.at(pe))
    mb->set_receiver(sg4::Actor::self());
}

void MimdMachine::finished(uint32_t pe) {
  pe_[pe].finish_s = now_s(pe);
  impl_->fast.actors[pe] = nullptr;
  for (auto* mb : impl_->boxes.at(pe))
    mb->set_receiver(nullptr);
}

void MimdMachine::start_pes(const Program& program, std::exception_ptr& failure) {
  // The fast fidelity's messages are a run's: those of an earlier run have
  // arrived (its PEs waited for them) or were never taken.
  FastNet& net = impl_->fast;
  net.drop_packets();
  net.messages.clear();
  net.message_of.clear();
  net.waiters.clear();
  net.flows.clear_flows();
  net.flows.set_check(fast_check_);
  net.armed = FastNetwork::never;
  net.mutex = nullptr;
  net.wake = nullptr;
  defer_ = fidelity_ == Fidelity::fast;
  lag_.assign(pes_, 0);
  deferring_.assign(pes_, 0);
  pe_of_pid_.clear();
  if (fidelity_ == Fidelity::fast) {
    // The timer: runs the flows to their next event, when it wakes the PEs
    // whose messages arrived (FastNet::sync); a daemon, gone with the PEs.
    net.mutex = sg4::Mutex::create();
    net.wake = sg4::ConditionVariable::create();
    sg4::Actor::create("fast-network", impl_->hosts.front(), [this, &failure] {
      sg4::Actor::self()->daemonize();
      FastNet& n = impl_->fast;
      std::unique_lock<sg4::Mutex> lock(*n.mutex);
      try {
        for (;;) {
          n.sync(sg4::Engine::get_clock());
          n.armed = n.flows.next_event();
          if (n.armed == FastNetwork::never)
            n.wake->wait(lock);
          else
            n.wake->wait_until(lock, n.armed);
        }
      } catch (const std::logic_error&) { // the network's self-check (set_fast_network_check)
        if (!failure)
          failure = std::current_exception();
        sg4::Actor::kill_all();
      }
    });
  }
  for (uint32_t pe = 0; pe < pes_; ++pe)
    sg4::Actor::create("pe" + std::to_string(pe), impl_->host_of(*this, pe), [this, &program, &failure, pe] {
      become_receiver(pe);
      impl_->fast.actors[pe] = sg4::Actor::self();
      const auto pid = static_cast<size_t>(sg4::this_actor::get_pid());
      if (pe_of_pid_.size() <= pid)
        pe_of_pid_.resize(pid + 1, 0);
      pe_of_pid_[pid] = pe + 1;
      try {
        program(*this, pe);
        settle(pe); // its last work ends its time
      } catch (...) {
        if (!failure)
          failure = std::current_exception();
        finished(pe);
        sg4::Actor::kill_all(); // the others may wait for this one forever
        return;
      }
      finished(pe);
    });
}

void MimdMachine::clear_stats() {
  stats_.clear();
  std::fill(pe_.begin(), pe_.end(), MimdPeStats{});
  pe_phase_.assign(pes_, 0);
  pe_kinds_.assign(pes_, {});
}

} // namespace pwsim
