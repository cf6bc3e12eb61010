#!/usr/bin/env bash
# The main job: set up, build, and run every experiment (the paper's tables
# and figures, the sweeps, the predictions against published figures) into
# results/, ending with results/report.md. `tools/main.sh --quick` runs the
# same scripts on reduced sizes (a few minutes).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$ROOT/tools/setup.sh"
# The plots need Debian's matplotlib (for /usr/bin/python3); the tests do not.
if ! { dpkg-query -W -f="\${Status}" python3-matplotlib 2>/dev/null | grep -q "install ok installed" && command -v snakemake >/dev/null; }; then
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends python3-matplotlib time snakemake
fi
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
exec "$PY" "$ROOT/experiments/run_all.py" "$@"
