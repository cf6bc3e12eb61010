#!/usr/bin/env bash
# The main job: set up, build, and run the network micro-benchmarks on the
# default MP-2 platform (4096 PEs). Writes results/netbench-mp2-4096.json.
# (Later issues make this the paper's reproduction.)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$ROOT/tools/setup.sh"
mkdir -p "$ROOT/results"
"$ROOT/build/cli/pwsim" netbench --platform "$ROOT/platforms/mp2-4096.xml" \
  --json "$ROOT/results/netbench-mp2-4096.json" "$@"
