#!/usr/bin/env bash
# Quick start, command 2: set up, build everything (Release) and pass the tests.
#   tools/test.sh [PRESET] [CTEST ARGS...]   e.g. tools/test.sh asan-ubsan -LE slow
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
shift || true
bash tools/setup.sh
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset"
ctest --preset "$preset" -j "$(nproc)" "$@"
