#!/usr/bin/env bash
# Coverage-guided fuzzing of the loaders (libFuzzer, clang). Builds
# build-fuzz/ with -fsanitize=fuzzer,address,undefined and runs the target
# for SECONDS (default 60) from the malformed corpus in tests/corpus/.
# A crash leaves crash-* files in build-fuzz/findings/.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
SECONDS_TO_RUN=${1:-60}
"$ROOT/tools/setup.sh" >/dev/null
command -v clang++ >/dev/null || { echo "fuzz: needs clang++ (apt-get install clang)"; exit 1; }
cmake -S "$ROOT" -B "$ROOT/build-fuzz" -DCMAKE_CXX_COMPILER=clang++ -DPWSIM_FUZZ=ON -DBUILD_TESTING=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$ROOT/build-fuzz" --target fuzz_loaders -j"$(nproc)"
mkdir -p "$ROOT/build-fuzz/findings" "$ROOT/build-fuzz/corpus"
# Seed corpus: each malformed file with its loader's selector byte in front.
python3 - "$ROOT" <<'PY'
import os, sys
root = sys.argv[1]
src, dst = os.path.join(root, "tests", "corpus"), os.path.join(root, "build-fuzz", "corpus")
sel = {".toml": 0, ".xml": 1, ".nrrd": 2, ".nii": 3, ".den": 4, ".raw": 5}
for name in os.listdir(src):
    ext = os.path.splitext(name)[1]
    if ext in sel:
        data = open(os.path.join(src, name), "rb").read()
        open(os.path.join(dst, name), "wb").write(bytes([sel[ext]]) + data)
for p in ("platforms/mp1-1024.xml",):
    open(os.path.join(dst, "seed-platform.xml"), "wb").write(b"\x01" + open(os.path.join(root, p), "rb").read())
PY
cd "$ROOT/build-fuzz/findings"
# Full stacks (the slow unwinder): lsan.supp names a frame the fast one misses.
ASAN_OPTIONS=fast_unwind_on_malloc=0 LSAN_OPTIONS=suppressions="$ROOT/tests/fuzz/lsan.supp" "$ROOT/build-fuzz/tests/fuzz/fuzz_loaders" -max_total_time="$SECONDS_TO_RUN" -rss_limit_mb=2048 -timeout=10 \
  "$ROOT/build-fuzz/corpus"
