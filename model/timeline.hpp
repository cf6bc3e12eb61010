// A timeline of one run: every machine operation as it happened in
// simulated time, written as a Chrome Trace Event file (JSON) that Perfetto
// (ui.perfetto.dev) and chrome://tracing open (docs/conventions.md,
// "Timeline file").
//
// The machine models fill it when one is attached (Machine::set_timeline,
// MimdMachine::set_timeline); it holds no SimGrid state. SIMD runs give one
// track per machine unit (PE array, ACU, X-net, router) and a track of the
// program's phases; MIMD runs one track per traced PE with compute, send,
// receive and wait slices. Messages of the operations whose label starts
// with one of `flow_labels` (SIMD) and every traced put (MIMD) become flow
// arrows between PE tracks. Times are simulated microseconds.
#pragma once

#include <cstdint>
#include <map>
#include <ostream>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "router_schedule.hpp"
#include "stats.hpp"

namespace pwsim {

enum class PeActivity : uint8_t { compute, send, receive, wait };

struct TimelineOptions {
  // PEs that get tracks (MIMD) or flow arrows (SIMD, both ends traced).
  // Empty: every PE up to `trace_up_to`; above, one PE per group (PE 0, g,
  // 2g, ... with g = ceil(PEs / trace_up_to)).
  std::vector<uint32_t> pes;
  uint32_t trace_up_to = 256;
  // SIMD: data operations whose messages become flow arrows, by label prefix.
  std::vector<std::string> flow_labels{"lb_"};
  // Facts written into the file's "otherData" (platform, variant, ...).
  std::map<std::string, std::string> about;
};

class Timeline {
public:
  Timeline(uint32_t pe_count, TimelineOptions options);

  // SIMD. The phase that operations from now on belong to (the report's
  // time_s keys: preprocessing, load_balancing, rotation, compositing).
  void set_phase(std::string_view phase);
  // One lock-step operation from t0_s to t1_s.
  void operation(MachineUnit unit, std::string_view label, double t0_s, double t1_s, const OpCounters& c,
                 uint32_t active_pes);
  bool wants_flows(std::string_view label) const;
  // The messages of the operation just recorded, if wants_flows(label).
  void messages(std::span<const RouterRequest> moves, uint64_t bytes_each);

  // MIMD.
  bool traced(uint32_t pe) const { return pe < traced_.size() && traced_[pe]; }
  void pe_slice(uint32_t pe, PeActivity what, std::string_view label, double t0_s, double t1_s);
  // A put of `bytes` leaving `src` at t_s (inside its send slice): returns
  // its flow id (0 when either end is not traced), which the receiver
  // hands to delivered() with a time inside its receive slice.
  uint64_t put(uint32_t src, uint32_t dst, std::string_view label, double t_s, uint64_t bytes);
  void delivered(uint64_t flow, uint32_t dst, double t_s);

  // The Chrome Trace Event file.
  void write(std::ostream& out) const;
  size_t event_count() const { return ops_.size() + slices_.size() + 2 * flows_.size(); }

private:
  struct Op {
    MachineUnit unit;
    uint32_t label, phase;
    double t0, t1;
    OpCounters c;
    uint32_t active;
  };
  struct Slice {
    uint32_t pe;
    PeActivity what;
    uint32_t label;
    double t0, t1;
  };
  struct Flow {
    uint32_t src, dst, label;
    double t_send, t_recv; // where the arrow leaves and lands; t_recv < 0: not delivered
    uint64_t bytes;
  };
  uint32_t intern(std::vector<std::string>& names, std::string_view s);
  void write_units(std::ostream& out, bool& first) const;
  void write_phases(std::ostream& out, bool& first) const;
  void write_pes(std::ostream& out, bool& first) const;

  uint32_t pe_count_;
  TimelineOptions opt_;
  std::vector<uint8_t> traced_;
  std::vector<std::string> labels_, phases_{"unphased"};
  uint32_t phase_ = 0;
  std::vector<Op> ops_;
  std::vector<Slice> slices_;
  std::vector<size_t> last_slice_; // per PE: 1 + index of its latest slice, 0: none
  std::vector<Flow> flows_;
};

// "0-15,64,100-103" -> those PEs (InputError naming the value if malformed
// or outside 0..pe_count-1).
std::vector<uint32_t> parse_pe_list(std::string_view text, uint32_t pe_count);

} // namespace pwsim
