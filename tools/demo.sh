#!/usr/bin/env bash
# Quick start, command 1: set up, build (Release) and run the embedded default job.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release --target motionmill
./build/release/tools/motionmill demo "$@"
