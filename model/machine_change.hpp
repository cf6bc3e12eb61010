// `--machine NAME=VALUE` (render, tables, netbench): one platform property
// or cluster attribute changed for one run, without editing the file.
//
// NAME is a top-zone property the file's model reads (`pwsim platform
// --list-params`), or CLUSTER.ATTRIBUTE for a <cluster>'s bw, lat or speed
// (`router.bw=50000000bps`). A property that cluster attributes follow
// carries them along, by the rules the generator writes them with
// (cluster_rules(), platform_params.hpp: clock_hz every cluster's speed,
// and on SIMD files the bit-serial links' bw and the latencies; the hop
// latency and router set-up cycles their clusters' lat; a MIMD file's link
// bandwidth its network's bw), so the changed file passes the same
// validation as a shipped one. The changed file is written to a temporary
// file, validated by PlatformSpec::load (an error names the original file
// and the --machine change, not the temporary path), loaded by SimGrid and
// removed; the spec keeps the original file's name and the changes, for
// the report (rerun.machine).
#pragma once

#include <string>
#include <vector>

#include "platform_spec.hpp"

namespace pwsim {

// Loads `path` with `changes` ("NAME=VALUE" each) applied; with none, as
// PlatformSpec::load. InputError (exit 2) on a bad change: not NAME=VALUE,
// a name the file's model does not read (with the nearest known name), a
// value the validation refuses.
PlatformSpec load_platform(const std::string& path, const std::vector<std::string>& changes);

} // namespace pwsim
