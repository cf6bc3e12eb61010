#include "simulation.hpp"

#include <exception>
#include <stdexcept>

#include <simgrid/Exception.hpp>
#include <simgrid/s4u.hpp>

#include "errors.hpp"

namespace sg4 = simgrid::s4u;

namespace pwsim {

Simulation::Simulation(const std::string& platform_file, const SimulationOptions& options)
    : spec_(std::make_unique<PlatformSpec>(PlatformSpec::load(platform_file))) {
  if (sg4::Engine::has_instance())
    throw std::logic_error("a process holds one pwsim::Simulation at a time (SimGrid's engine is a singleton)");
  std::vector<std::string> args{"pwsim", "--log=root.thres:" + options.log_threshold,
                                "--log=root.fmt:[%10.6r]%e[%c/%p]%e%m%n"};
  for (const auto& c : options.simgrid_cfg)
    args.push_back("--cfg=" + c);
  std::vector<char*> argv;
  for (auto& a : args)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  int argc = static_cast<int>(args.size());
  engine_ = std::make_unique<sg4::Engine>(&argc, argv.data());
  try {
    engine_->load_platform(platform_file);
  } catch (const simgrid::ParseError& e) {
    throw InputError(std::string("SimGrid refused the platform: ") + e.what());
  } catch (const std::invalid_argument& e) {
    throw InputError(platform_file + ": SimGrid refused the platform: " + e.what());
  }
  if (spec_->mimd())
    mimd_ = std::make_unique<MimdMachine>(*spec_);
  else
    machine_ = std::make_unique<Machine>(*spec_, *engine_);
}

Machine& Simulation::machine() {
  if (!machine_)
    throw std::logic_error(spec_->file() + " is a MIMD platform: it has no SIMD machine");
  return *machine_;
}

MimdMachine& Simulation::mimd_machine() {
  if (!mimd_)
    throw std::logic_error(spec_->file() + " is a SIMD platform: it has no MIMD machine");
  return *mimd_;
}

void Simulation::run_mimd(const std::function<void(MimdMachine&, uint32_t)>& program) {
  std::exception_ptr failure;
  mimd_machine().start_pes(program, failure);
  engine_->run();
  if (failure)
    std::rethrow_exception(failure);
}

Simulation::~Simulation() = default;

void Simulation::run(const std::function<void(Machine&)>& program) {
  machine();
  std::exception_ptr failure;
  sg4::Host* acu = engine_->host_by_name(spec_->acu().prefix + "0");
  sg4::Actor::create("acu-controller", acu, [this, &program, &failure] {
    try {
      program(*machine_);
    } catch (...) {
      failure = std::current_exception();
    }
  });
  engine_->run();
  if (failure)
    std::rethrow_exception(failure);
}

} // namespace pwsim
