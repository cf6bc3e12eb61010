// The MIMD machine model: independent PEs on a 3-D torus or a fat tree
// (docs/model.md, "MIMD"), for platforms with machine_model = "mimd" (the
// Cray T3D-like and Meiko CS-2-like files).
//
// Unlike the SIMD model there is no controller and no lock-step: each PE is
// a SimGrid actor on its node's host (one core each) that computes and
// communicates at its own pace; Simulation::run_mimd starts them. The
// operations below are called by PE `pe`'s own actor. Messages are real
// SimGrid communications routed over the network's links (a torus's in
// dimension order, a fat tree's up to the nearest common switch and down),
// sharing link bandwidth with whatever else is in flight: contention is
// SimGrid's max-min sharing, not a pass schedule.
//
// The program names the mailboxes every PE has (set_mailboxes) and refers
// to them by index. A put is eager (the receiver is a permanent receiver of
// its mailboxes, as a one-sided put into remote memory): it starts flowing
// at once and the receiver finds it in its mailbox. A remote round trip (a
// get, or an atomic fetch-and-increment on another PE's memory) runs
// `at_target` when the request arrives, which makes the atomics ordered by
// simulated time.
//
// Two fidelities (docs/model.md, "MIMD fidelities"): the reference times
// every message as its own SimGrid communication, shared by max-min with
// whatever else is in flight; the fast one times it without SimGrid
// communications, by the same weighted max-min sharing solved in our own
// code (fast_network.hpp; MimdMachine::set_fidelity). Computing, barriers
// and the counts are the same in both.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <initializer_list>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "attribution.hpp"
#include "machine.hpp" // Fidelity
#include "platform_spec.hpp"
#include "stats.hpp"
#include "timeline.hpp"

namespace pwsim {

// What travels in a put: the sender and the payload (the bytes on the wire
// are given apart: the in-memory form may be wider than the wire form).
struct Packet {
  uint32_t src = 0;
  uint32_t tag = 0;
  std::vector<std::byte> data;
  uint64_t timeline_flow = 0; // its arrow in the timeline, if one is kept (MimdMachine::set_timeline)
};

// Per-PE totals of one run (simulated seconds).
struct MimdPeStats {
  double compute_s = 0;    // in compute()
  double barrier_wait_s = 0;
  double round_trip_s = 0; // blocked in remote gets and atomics
  double send_wait_s = 0;  // blocked waiting for its puts to complete
  uint64_t messages = 0, bytes = 0, round_trips = 0;
  double finish_s = 0;     // when the PE's program returned
};

// One PE's time in the phases it named (MimdMachine::set_phase), by what it
// did (attribution.hpp): working; communicating (message start-up, waiting
// for its puts, for a message, for a remote access); at a barrier. Its
// contention is the message time beyond each message's time alone on its
// route, as far as the PE waited for it; barrier_s the barrier network's
// own cycles within `barrier`.
struct MimdPeTime {
  double work = 0, communication = 0, barrier = 0, barrier_s = 0, contention = 0;
};

// The puts one PE has in flight, waited for together (MimdMachine::wait_sends).
// Opaque: it holds the SimGrid communications. A moved-from one is empty.
class PendingSends {
public:
  PendingSends();
  ~PendingSends();
  PendingSends(PendingSends&&) noexcept;
  PendingSends& operator=(PendingSends&&) noexcept;
  PendingSends(const PendingSends&) = delete;
  PendingSends& operator=(const PendingSends&) = delete;

  size_t size() const;
  bool empty() const { return size() == 0; }

private:
  friend class MimdMachine;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class MimdMachine {
public:
  // A PE program: run by PE pe's actor (Simulation::run_mimd).
  using Program = std::function<void(MimdMachine&, uint32_t pe)>;

  // The platform must be loaded into SimGrid's engine (Simulation does so).
  explicit MimdMachine(const PlatformSpec& spec);
  ~MimdMachine();
  MimdMachine(const MimdMachine&) = delete;
  MimdMachine& operator=(const MimdMachine&) = delete;

  const PlatformSpec& spec() const { return spec_; }
  uint32_t pe_count() const { return pes_; }
  uint32_t pes_per_node() const { return per_node_; }
  uint32_t node_of(uint32_t pe) const { return pe / per_node_; }
  std::array<uint32_t, 3> node_coords(uint32_t node) const;
  // Network links a message from a to b crosses (0 within a node).
  uint32_t hops(uint32_t pe_a, uint32_t pe_b) const;
  double clock_hz() const { return clock_hz_; }
  // The simulated time; from a PE's actor, that PE's (with the fast
  // fidelity, its computing not yet handed to SimGrid included: settle()).
  double now_s() const;

  // The mailboxes every PE has, replacing any earlier set; box i of the
  // operations below is names[i]. Call it outside a run (before run_mimd).
  void set_mailboxes(const std::vector<std::string>& names);
  const std::vector<std::string>& mailboxes() const { return box_names_; }
  // The index of the mailbox `name` (std::invalid_argument if there is none).
  uint32_t mailbox(std::string_view name) const;

  // Called by PE pe's actor.
  void compute(uint32_t pe, uint64_t cycles, std::string_view label);
  // Sends `packet` to dst's mailbox `box` (the sender pays the message
  // start-up first); `wire_bytes` cross the network. The put joins `sends`:
  // wait on them (wait_sends) before the data may be assumed delivered.
  void put(uint32_t pe, uint32_t dst, uint32_t box, std::unique_ptr<Packet> packet, uint64_t wire_bytes,
           std::string_view label, PendingSends& sends);
  // Waits for every put in `sends` (in the order they were made); empties it.
  void wait_sends(uint32_t pe, PendingSends& sends);
  // The next packet in PE pe's mailbox `box` (blocks until one arrives).
  std::unique_ptr<Packet> get(uint32_t pe, uint32_t box);
  // Whether a delivered packet waits in PE pe's mailbox `box`.
  bool ready(uint32_t pe, uint32_t box);
  // A request of remote_request_bytes to dst, `at_target` there, then
  // `reply_bytes` back.
  void round_trip(uint32_t pe, uint32_t dst, uint64_t reply_bytes, const std::function<void()>& at_target,
                  std::string_view label);
  // All PEs meet; then the barrier network's barrier_cycles.
  void barrier(uint32_t pe);
  // With the fast fidelity a program may let PE pe's compute() calls be
  // handed to SimGrid in one piece a run (defer_compute(pe, true)): its
  // time is then SimGrid's clock plus the work it has done since it last
  // dealt with another PE (now_s(pe)), and every operation here that
  // another PE or the network sees first sleeps that off (settle). The PE's
  // times are the same to rounding; what may change is the order of PEs
  // that act at the same instant, so a program defers only where that
  // order changes nothing it counts (and never where it touches, without a
  // message, state other PEs' remote accesses touch). Off, and under the
  // reference fidelity, every compute() is its own SimGrid execution.
  void defer_compute(uint32_t pe, bool on);
  double now_s(uint32_t pe) const;
  void settle(uint32_t pe);
  // The phase PE pe's time goes to from now on (pe_time).
  void set_phase(uint32_t pe, std::string_view phase);
  // PE pe's time in `phases` together, by kind.
  MimdPeTime pe_time(uint32_t pe, std::initializer_list<std::string_view> phases) const;

  // Makes parts of the machine free (attribution.hpp): network, the links
  // (bandwidth 1e15 B/s, no latency) and the message start-up; compute,
  // the PEs' work; sync, the barrier network's cycles (the PEs still meet).
  // Call it outside a run; IdealParts{} puts the links back.
  void set_ideal(IdealParts parts);
  const IdealParts& ideal() const { return ideal_; }

  // How messages are timed: reference, one SimGrid communication a message
  // (max-min sharing); fast, the same sharing solved by FastNetwork, no
  // SimGrid communication (docs/model.md). Call it outside a run.
  void set_fidelity(Fidelity f);
  Fidelity fidelity() const { return fidelity_; }
  // Tests: the fast fidelity's network checks its rates after every
  // re-solve (FastNetwork::set_check); a failed check fails the run.
  void set_fast_network_check(bool on) { fast_check_ = on; }

  // Creates one actor per PE, each on its node's host, running `program`;
  // the caller then runs the engine (Simulation::run_mimd). Each actor first
  // becomes the receiver of its PE's mailboxes. The first exception a PE
  // throws is stored in `failure` and kills every actor.
  void start_pes(const Program& program, std::exception_ptr& failure);

  // Records every PE's compute, send, receive and wait from now on in `t`
  // (nullptr: none); the machine does not own it.
  void set_timeline(Timeline* t) { timeline_ = t; }

  Stats& stats() { return stats_; }
  const Stats& stats() const { return stats_; }
  const std::vector<MimdPeStats>& pe_stats() const { return pe_; }
  void clear_stats();

private:
  struct Impl; // SimGrid's hosts, mailboxes and barrier
  void become_receiver(uint32_t pe);
  void finished(uint32_t pe);
  // compute(), shown in the timeline as `as`, named `shown` (default: label).
  void execute(uint32_t pe, uint64_t cycles, std::string_view label, PeActivity as, std::string_view shown = {});
  // PE pe's current phase's sums.
  struct PeKinds {
    ExactSum work, communication, barrier, barrier_s, contention;
  };
  PeKinds& kinds(uint32_t pe);
  // The time a message of `bytes` from a to b takes alone on its route.
  double alone_s(uint32_t a, uint32_t b, uint64_t bytes);
  void note(uint32_t pe, PeActivity what, std::string_view label, double t0) {
    if (timeline_)
      timeline_->pe_slice(pe, what, label, t0, now_s(pe));
  }


  // The fast fidelity: a message of `bytes` put now from a to b (its id),
  // and its time alone on its route, a packet put in b's mailbox `box`; PE
  // pe waiting until it has arrived.
  uint32_t fast_message(uint32_t a, uint32_t b, uint64_t bytes, Packet* packet, double* alone, uint32_t box = 0);
  void fast_wait(uint32_t pe, uint32_t message);
  // The fast fidelity's receive: the earliest packet in (pe, box), waiting for one.
  std::unique_ptr<Packet> fast_get(uint32_t pe, uint32_t box);

  const PlatformSpec& spec_;
  Fidelity fidelity_ = Fidelity::reference;
  uint32_t pes_ = 0, per_node_ = 1;
  std::array<uint32_t, 3> dims_{};
  double clock_hz_ = 0;
  uint64_t overhead_cycles_ = 0, request_bytes_ = 0, barrier_cycles_ = 0;
  std::vector<std::string> box_names_;
  std::unique_ptr<Impl> impl_;
  Stats stats_;
  std::vector<MimdPeStats> pe_;
  Timeline* timeline_ = nullptr;
  std::vector<std::string> phase_names_;           // interned: a PE's phase is an index
  std::vector<uint32_t> pe_phase_;                 // [pe]
  std::vector<std::vector<PeKinds>> pe_kinds_;     // [pe][phase]
  std::map<uint64_t, std::pair<double, double>> routes_; // alone_s's (latency, narrowest bandwidth) by node pair
  IdealParts ideal_;
  std::vector<std::pair<double, double>> kept_links_; // set_ideal: the links' (bandwidth, latency)
  bool defer_ = false;          // this run may defer compute (the fast fidelity)
  bool fast_check_ = false;     // set_fast_network_check's
  std::vector<uint8_t> deferring_; // [pe]: defer_compute's
  std::vector<double> lag_;     // [pe]: seconds of compute not yet handed to SimGrid
  std::vector<double> speed_;   // [pe]: its core's flops a second
  std::vector<uint32_t> pe_of_pid_; // [SimGrid pid]: the PE + 1 (0: no PE)
};

} // namespace pwsim
