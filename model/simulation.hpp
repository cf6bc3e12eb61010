// A simulation: one platform loaded into SimGrid and its machine model.
//
// SimGrid's engine is a process-wide singleton, so a process holds at most
// one Simulation at a time (constructing a second throws std::logic_error).
// Everything else lives in this object: no global mutable state of ours.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "machine.hpp"
#include "mimd_machine.hpp"
#include "platform_spec.hpp"

namespace simgrid::s4u {
class Engine;
}

namespace pwsim {

struct SimulationOptions {
  // Extra SimGrid settings, "name:value" (as --cfg=name:value); they take
  // precedence over the platform file's <config>.
  std::vector<std::string> simgrid_cfg;
  // SimGrid's log threshold (critical, error, warning, info, ...).
  std::string log_threshold = "warning";
  // SIMD platforms, fast fidelity only: the X-net without a private link a
  // PE (lean_xnet.hpp); a million PEs load in half the time and memory.
  // Not with SimGrid's tracing (it draws every link); the machine then
  // refuses the reference fidelity.
  bool lean_xnet = false;
  // MIMD platforms: how messages are timed (MimdMachine::set_fidelity);
  // the reference, one SimGrid communication a message, unless asked.
  Fidelity mimd_fidelity = Fidelity::reference;
  // Tests: the fast MIMD network checks its rates after every re-solve
  // against a whole solve (MimdMachine::set_fast_network_check); slow.
  bool mimd_fast_network_check = false;
};

class Simulation {
public:
  // Validates the platform (InputError on any problem) and loads it.
  explicit Simulation(const std::string& platform_file, const SimulationOptions& options = {});
  // The platform read already (PlatformSpec::load).
  explicit Simulation(PlatformSpec spec, const SimulationOptions& options = {});
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  const PlatformSpec& spec() const { return *spec_; }
  bool mimd() const { return spec_->mimd(); }
  // The SIMD machine (std::logic_error on a MIMD platform) and the MIMD one
  // (std::logic_error on a SIMD platform).
  Machine& machine();
  MimdMachine& mimd_machine();

  // Runs `program` as the controller actor on the ACU host until it returns;
  // may be called again (simulated time goes on). An exception thrown by the
  // program is rethrown here.
  void run(const std::function<void(Machine&)>& program);
  // MIMD: runs `program(machine, pe)` as one actor per PE, each on its
  // node's host, until all return (MimdMachine::start_pes); the program's
  // mailboxes are named beforehand (MimdMachine::set_mailboxes). The first
  // exception thrown by any PE kills the others and is rethrown here.
  void run_mimd(const std::function<void(MimdMachine&, uint32_t)>& program);

private:
  static void seal_clusters_as_parsed(const PlatformSpec& spec);
  std::unique_ptr<PlatformSpec> spec_;
  std::unique_ptr<simgrid::s4u::Engine> engine_;
  std::unique_ptr<Machine> machine_;
  std::unique_ptr<MimdMachine> mimd_;
};

} // namespace pwsim
