#!/usr/bin/env bash
# Sets up (packages + the binary), builds the tests and runs the whole suite with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
cmake --build "${TISTSL_BUILD_DIR:-build}" -j "${TISTSL_JOBS:-2}"
ctest --test-dir "${TISTSL_BUILD_DIR:-build}" --output-on-failure -j "${TISTSL_JOBS:-2}"
