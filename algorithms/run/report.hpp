// The JSON run report (the keys the conventions fix, and more), written
// from a RunResult, one function per section.
//
// SIMD and MIMD reports share the keys that mean the same on both. Figures
// of the MIMD network sit under "network" and "mimd"; on a MIMD platform
// "router" and "xnet" count nothing (there is no global router nor X-net:
// both are 0), since the registry and report-writer redesign (before it,
// "router" held the torus messages; docs/architecture.md, "Report keys").
#pragma once

#include <nlohmann/json.hpp>

#include "run_result.hpp"

namespace pwsim {

nlohmann::json report_json(const RunResult& r);

} // namespace pwsim
