#include "simulation.hpp"

#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <stdexcept>

#include <simgrid/Exception.hpp>
#include <simgrid/kernel/routing/NetPoint.hpp>
#include <simgrid/s4u.hpp>
#include <xbt/config.hpp>

#include "dragonfly_links.hpp"
#include "errors.hpp"
#include "lean_xnet.hpp"
#include "simgrid_settings.hpp"

namespace sg4 = simgrid::s4u;

namespace pwsim {

Simulation::Simulation(const std::string& platform_file, const SimulationOptions& options)
    : Simulation(PlatformSpec::load(platform_file), options) {}

namespace {

// SimGrid's engine with pwsim's logging and the --cfg settings; a setting
// SimGrid refuses is an InputError naming it.
std::unique_ptr<sg4::Engine> make_engine(const SimulationOptions& options) {
  std::vector<std::string> args{"pwsim", "--log=root.thres:" + options.log_threshold,
                                "--log=root.fmt:[%10.6r]%e[%c/%p]%e%m%n"};
  std::string given; // the settings as given, for SimGrid's own refusals
  for (const auto& c : options.simgrid_cfg) {
    check_simgrid_cfg(c, "--cfg " + c);
    args.push_back("--cfg=" + c);
    given += (given.empty() ? "--cfg " : " --cfg ") + c;
  }
  std::vector<char*> argv;
  for (auto& a : args)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  int argc = static_cast<int>(args.size());
  try {
    return std::make_unique<sg4::Engine>(&argc, argv.data());
  } catch (const std::exception& e) {
    // An unknown name, or a value of the wrong type: SimGrid's first line
    // (a list of every setting follows an unknown name).
    const std::string what = e.what();
    throw InputError((given.empty() ? std::string("SimGrid") : given + ": SimGrid") + " refused a setting: " +
                     what.substr(0, what.find('\n')));
  }
}

// SimGrid's tracing as far as SimGrid 3.32 can do it on this platform;
// true when the SIMD clusters are to be sealed as parsed (Simulation).
bool prepare_tracing(const PlatformSpec& spec, const SimulationOptions& options) {
  // SimGrid 3.32 records categorised utilisation under the uncategorised
  // variables, and dies when they are not declared (tracing.hpp).
  if (simgrid::config::get_value<bool>("tracing/categorized"))
    simgrid::config::set_value("tracing/uncategorized", true);
  if (!simgrid::config::get_value<bool>("tracing") || spec.mimd())
    return false;
  // SimGrid 3.32 cannot draw the topology graph of a flat <cluster>
  // (the SIMD platforms' X-net, router and ACU): it crashes.
  for (const auto& c : options.simgrid_cfg)
    if (c.starts_with("tracing/platform/topology:") && !c.ends_with(":no") && !c.ends_with(":0"))
      throw InputError("--cfg " + c + ": SimGrid 3.32 crashes drawing the topology of " + spec.file() +
                       "'s clusters; SIMD platforms trace with tracing/platform/topology:no (the default here)");
  simgrid::config::set_value("tracing/platform/topology", false);
  return true;
}

// SimGrid loads `path` (the file, its --machine copy or its lean copy
// `lean_file`); what it refuses is an InputError naming the user's file,
// as is what it refused making the lean X-net's hosts (`lean_failure`).
void load_into(sg4::Engine& engine, const std::string& path, const PlatformSpec& spec, const std::string& lean_file,
               const std::exception_ptr& lean_failure) {
  const std::string& platform_file = spec.file();
  try {
    engine.load_platform(path);
    if (lean_failure) // what SimGrid threw making the lean X-net's PE hosts (lean_xnet.hpp)
      std::rethrow_exception(lean_failure);
  } catch (const simgrid::ParseError& e) {
    std::string what = e.what(); // it names the file it parsed: the lean copy's name is not the user's
    for (size_t at; !lean_file.empty() && (at = what.find(lean_file)) != std::string::npos;)
      what.replace(at, lean_file.size(), spec.load_path());
    throw InputError("SimGrid refused the platform: " + what);
  } catch (const std::invalid_argument& e) {
    throw InputError(platform_file + ": SimGrid refused the platform: " + e.what());
  } catch (const std::out_of_range& e) { // e.g. an unknown <config> setting; a list of every setting follows
    const std::string what = e.what();
    throw InputError(platform_file + ": SimGrid refused the platform: " + what.substr(0, what.find('\n')));
  } catch (const simgrid::Exception& e) { // xbt_enforce: a name made twice, ...
    const std::string what = e.what();
    throw InputError(platform_file + ": SimGrid refused the platform: " + what.substr(0, what.find('\n')));
  }
}

} // namespace

Simulation::Simulation(PlatformSpec spec, const SimulationOptions& options)
    : spec_(std::make_unique<PlatformSpec>(std::move(spec))) {
  if (sg4::Engine::has_instance())
    throw std::logic_error("a process holds one pwsim::Simulation at a time (SimGrid's engine is a singleton)");
  // What throws from here on unwinds through the engine's destructor (and
  // SimGrid's exit handler would destroy a leaked engine the same way).
  // SimGrid 3.32 crashes there only when the root zone's constructor threw:
  // the engine keeps a pointer to that zone. pwsim's code that runs in that
  // constructor (the lean X-net's hosts, made as the root zone is created)
  // keeps what it throws for load_into (lean_xnet.hpp); SimGrid's own
  // refusals of a file (its syntax, a name made twice, a bad number) come
  // before the root zone or inside the zones under it.
  engine_ = make_engine(options);
  if (prepare_tracing(*spec_, options))
    seal_clusters_as_parsed(*spec_);
  struct RemoveCopy { // a --machine copy goes once SimGrid has read it, however that ends
    const PlatformSpec& s;
    ~RemoveCopy() {
      std::error_code ec;
      if (s.temporary_copy())
        std::filesystem::remove(s.load_path(), ec);
    }
  } remove_copy{*spec_};
  // The lean X-net: the file with the X-net reduced to its stand-ins, the
  // PE hosts made in C++ (lean_xnet.hpp); the whole file when it cannot be.
  std::string lean_file;
  if (options.lean_xnet && !spec_->mimd() && !simgrid::config::get_value<bool>("tracing"))
    lean_file = write_lean_platform(*spec_);
  struct Remove {
    const std::string& path;
    ~Remove() {
      if (!path.empty())
        std::remove(path.c_str());
    }
  } remove_lean{lean_file};
  std::shared_ptr<std::vector<sg4::Host*>> pe_hosts;
  const auto lean_failure = std::make_shared<std::exception_ptr>();
  if (!lean_file.empty())
    pe_hosts = add_pe_hosts_with_root(*spec_, lean_failure);
  load_into(*engine_, lean_file.empty() ? spec_->load_path() : lean_file, *spec_, lean_file, *lean_failure);
  if (spec_->dragonfly())
    charge_dragonfly_latency_per_router(*engine_, *spec_); // a route's latency: its routers (dragonfly_links.hpp)
  if (spec_->mimd()) {
    mimd_ = std::make_unique<MimdMachine>(*spec_);
    mimd_->set_fidelity(options.mimd_fidelity);
    mimd_->set_fast_network_check(options.mimd_fast_network_check);
  } else
    machine_ = std::make_unique<Machine>(*spec_, *engine_, !lean_file.empty(), pe_hosts.get());
  // SimGrid seals the platform (every host's and link's model) when it
  // first runs; here, that work is done while the caller's host work may
  // still be going on another thread (render_cmd: HostInputsAhead).
  engine_->seal_platform();
}

// SimGrid 3.32 leaves a flat <cluster>'s zone unsealed until the engine
// runs; its tracing then names the cluster's links in the wrong container
// and crashes (the SIMD platforms' X-net, router and ACU clusters;
// docs/simgrid-facts.md). A flat cluster's last element is its router:
// sealing the zone there, while it is parsed, gives tracing the order it
// expects. Only when tracing is on; the platform is the same either way.
void Simulation::seal_clusters_as_parsed(const PlatformSpec& spec) {
  if (spec.mimd())
    return; // its torus or fat tree is sealed as parsed
  std::map<std::string, std::string> zone_of_router; // SimGrid names a flat cluster's router <prefix><id>_router
  for (const ClusterSpec* c : {&spec.xnet(), &spec.router(), &spec.acu()})
    zone_of_router[c->prefix + c->id + "_router"] = c->id;
  simgrid::kernel::routing::NetPoint::on_creation.connect([zone_of_router](simgrid::kernel::routing::NetPoint& np) {
    const auto it = zone_of_router.find(np.get_name());
    if (it == zone_of_router.end())
      return;
    if (sg4::NetZone* zone = sg4::Engine::get_instance()->netzone_by_name_or_null(it->second))
      zone->seal();
  });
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
      machine_->settle(); // SimGrid's clock ends where the machine's does
    } catch (...) {
      failure = std::current_exception();
    }
  });
  engine_->run();
  if (failure)
    std::rethrow_exception(failure);
}

} // namespace pwsim
