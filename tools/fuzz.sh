#!/usr/bin/env bash
# Builds the libFuzzer targets of the file readers (clang, -fsanitize=fuzzer,address,undefined,
# into build-fuzz/), generates their seed corpora and runs each target for a while; fails when any
# target reports a crash, a sanitizer finding, an undocumented exception or a timeout.
# Usage: tools/fuzz.sh [SECONDS_PER_TARGET (default 30)] [TARGET...]   (targets: fuzz_pfm, ...)
# Needs the packages tools/setup.sh installs (LibTorch, OpenCV, ...); installs clang and the
# libFuzzer runtime itself when they are missing.
# Env: TISTSL_FUZZ_BUILD_DIR (default build-fuzz), TISTSL_JOBS (build jobs, default 2),
#      TISTSL_SKIP_APT=1 (never install packages).
# Each target keeps its corpus in BUILD/corpus/TARGET between runs; crashes go to BUILD/artifacts/.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds="${1:-30}"
shift || true
targets=("$@")
((${#targets[@]})) || targets=(fuzz_pfm fuzz_flo fuzz_npy fuzz_safetensors fuzz_calibration)
build_dir="${TISTSL_FUZZ_BUILD_DIR:-build-fuzz}"

fuzzer_runtime_present() {
  command -v clang++ >/dev/null &&
    [[ -f "$(clang++ -print-resource-dir)/lib/linux/libclang_rt.fuzzer-x86_64.a" ]]
}

if ! fuzzer_runtime_present; then
  [[ "${TISTSL_SKIP_APT:-0}" == 1 ]] && { echo "fuzz: clang with libFuzzer is missing" >&2; exit 1; }
  sudo=""; [[ $(id -u) -ne 0 ]] && sudo="sudo"
  echo "fuzz: installing clang and the libFuzzer runtime"
  $sudo apt-get update -qq
  # Debian 12: clang is clang-14; its libFuzzer runtime is in libclang-rt-14-dev (a Recommends).
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq clang libclang-rt-14-dev
  fuzzer_runtime_present || { echo "fuzz: libclang_rt.fuzzer-x86_64.a not found" >&2; exit 1; }
fi

generator=(); command -v ninja >/dev/null && generator=(-G Ninja)
CC=clang CXX=clang++ cmake -S . -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DTISTSL_BUILD_FUZZERS=ON -DTISTSL_BUILD_TESTS=OFF >/dev/null
cmake --build "$build_dir" -j "${TISTSL_JOBS:-2}" --target "${targets[@]}"

seeds="$build_dir/seeds"
rm -rf "$seeds"
python3 tests/fuzz/make_seed_corpora.py "$seeds"
rm -rf "$build_dir/tmp"  # inputs a crashed run left behind
mkdir -p "$build_dir/artifacts" "$build_dir/tmp"

failed=()
summary=()
for target in "${targets[@]}"; do
  format="${target#fuzz_}"
  corpus="$build_dir/corpus/$target"
  log="$build_dir/$target.log"
  mkdir -p "$corpus"
  options=(-max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1
           -artifact_prefix="$build_dir/artifacts/$target-")
  [[ -f "tests/fuzz/$format.dict" ]] && options+=(-dict="tests/fuzz/$format.dict")
  echo "fuzz: $target for ${seconds}s"
  status=0
  TMPDIR="$build_dir/tmp" "$build_dir/fuzz/$target" "${options[@]}" "$corpus" "$seeds/$format" \
    >"$log" 2>&1 || status=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  summary+=("$(printf '%-18s %10s execs  cov %6s  corpus %5s files  %s' "$target" "${runs:-?}" \
    "${cov:-?}" "$(find "$corpus" -type f | wc -l)" "$([[ $status == 0 ]] && echo ok || echo FAILED)")")
  if [[ $status != 0 ]]; then
    failed+=("$target")
    grep -E 'ERROR|SUMMARY|FUZZ_CHECK|terminate called|what\(\)|Test unit written' "$log" >&2 || true
    echo "fuzz: $target failed (log $log); reproduce with $build_dir/fuzz/$target ARTIFACT" >&2
  fi
done

printf '%s\n' "${summary[@]}"
if ((${#failed[@]})); then
  echo "fuzz: crashes in ${failed[*]}" >&2
  exit 1
fi
