#!/usr/bin/env bash
# Installs every Debian package tistsl needs and builds what `tistsl infer` runs: the tistsl binary
# and the example plugin (Release, into build/). tools/run_tests.sh builds the tests on top.
# Usage: tools/setup.sh            (as root, or with sudo available)
# Env:   TISTSL_BUILD_DIR (default build), TISTSL_JOBS (default 2), TISTSL_SKIP_APT=1
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config
  libtorch-dev            # LibTorch 1.13, CPU, with oneDNN and the Gloo backend
  libdnnl-dev             # oneDNN's headers: its Winograd convolutions (model/conv2d.h)
  libopenblas0-openmp     # without it LibTorch falls back to the reference BLAS (~28x slower)
  libgloo-dev             # headers the c10d Gloo backend needs
  libopencv-dev libtbb-dev libeigen3-dev libcli11-dev nlohmann-json3-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libboost-math-dev       # Boost.Math distributions for the significance tests (tistsl eval)
  python3-torch           # tools/convert_igev_checkpoint.py and its test
  python3-pil             # tools/probe_teacher_crop.py and its test (PNG tiles)
)

if [[ "${TISTSL_SKIP_APT:-0}" != 1 ]]; then
  missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    sudo=""; [[ $(id -u) -ne 0 ]] && sudo="sudo"
    echo "setup: installing ${missing[*]}"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}"
  fi
fi

build_dir="${TISTSL_BUILD_DIR:-build}"
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release
# Only the binary and the plugin: the test binaries are half of the build and a first run needs none.
cmake --build "$build_dir" -j "${TISTSL_JOBS:-2}" --target tistsl tistsl_temporal_median
