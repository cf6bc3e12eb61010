// The subcommands of `pwsim`. Each registers its options on the CLI11 app
// and returns the function that runs it (returning the exit status).
#pragma once

#include <functional>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "attribution.hpp"

namespace pwsim::cli {

using Runner = std::function<int()>;

Runner add_diff(CLI::App& app);
Runner add_netbench(CLI::App& app);
Runner add_platform(CLI::App& app);
Runner add_render(CLI::App& app);
Runner add_tables(CLI::App& app);
Runner add_variants(CLI::App& app);
Runner add_settings(CLI::App& app);
Runner add_shear_warp(CLI::App& app);

// Writes `text` to `path` atomically (a temporary file, then rename), so an
// interrupted run never leaves a half-written file. InputError on failure.
void write_file_atomically(const std::string& path, const std::string& text);
void write_stream_atomically(const std::string& path, const std::function<void(std::ostream&)>& write);
// InputError (naming the path and why) unless a file can be written there:
// checked before a long run, so the run is not lost for a bad path. An
// empty path (the output was not asked for) passes.
void check_writable(const std::string& path);

// --host-threads N (default 0: every core the machine reports), and the
// count it names.
void add_host_threads_option(CLI::App& app, unsigned& threads);
unsigned host_threads(unsigned asked);

// --ideal PART (repeatable: network, compute, sync): that part of the
// machine is free for the run (attribution.hpp), and the parts it names.
void add_ideal_option(CLI::App& app, std::vector<std::string>& parts);
IdealParts ideal_parts(const std::vector<std::string>& parts);

// --machine NAME=VALUE (repeatable): one platform property or cluster
// attribute changed for this run (model/machine_change.hpp).
void add_machine_option(CLI::App& app, std::vector<std::string>& changes);

// A CLI11 check: the option's value is a finite number (no nan, inf or
// overflow) in [lo, hi] ((lo, hi] when lo_open), named in the error.
CLI::Validator finite_number(double lo = -std::numeric_limits<double>::infinity(), bool lo_open = false,
                             double hi = std::numeric_limits<double>::infinity());

// A CLI11 check for a seed: a whole number that fits 64 bits (CLI11 alone
// clamps -1 and 2^64 to 2^64 - 1).
CLI::Validator seed_number();

// Called as `return exit_after_outputs(status);` once a command's outputs
// are written and closed: flushes stdio and ends the process with `status`
// without the destructors (SimGrid's teardown of a platform's thousands of
// hosts and links was 8 % of a 64^3 frame's whole process: 13 ms of 180,
// hyperfine). Builds with sanitizers return `status` instead, so their
// leak checks still run.
int exit_after_outputs(int status);

// Peak resident memory of this process, in bytes.
long peak_rss_bytes();

const char* version();

// The program's arguments as main() received them (for the run report's
// rerun.command_line).
void set_command_line(int argc, char** argv);
const std::vector<std::string>& command_line();

} // namespace pwsim::cli
