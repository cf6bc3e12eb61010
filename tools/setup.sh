#!/usr/bin/env bash
# Installs what pwsim needs (Debian packages, when missing), configures and
# builds it in build/. Called by tools/main.sh and tools/test.sh; safe to
# run again (it only installs what is missing and rebuilds what changed).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${PWSIM_BUILD_DIR:-$ROOT/build}

PKGS=(cmake g++ make pkg-config python3
      libsimgrid-dev libglm-dev libopenimageio-dev
      googletest libgtest-dev
      nlohmann-json3-dev libcli11-dev libtomlplusplus-dev libpugixml-dev libdivide-dev
      libnifti2-dev libniftiio-dev libteem-dev mricron-data libvolpack1-dev
      pajeng
      python3-numpy python3-matplotlib snakemake)  # the experiment checks of the quick suite (WhatifSweep, ...)

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release ${PWSIM_CMAKE_ARGS:-} >/dev/null
cmake --build "$BUILD" -j"$(nproc)"
