#!/usr/bin/env bash
# Sets up (packages + build) and runs the whole test suite with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
ctest --test-dir "${TISTSL_BUILD_DIR:-build}" --output-on-failure -j "${TISTSL_JOBS:-2}"
