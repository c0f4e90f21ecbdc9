#!/usr/bin/env bash
# Quick start, command 2: set up, build everything (Release) and pass the tests.
# `tools/test.sh asan-ubsan` does the same under the address and UB sanitizers.
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
bash tools/setup.sh
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset"
ctest --preset "$preset" -j "$(nproc)"
