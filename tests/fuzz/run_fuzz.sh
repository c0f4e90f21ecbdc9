#!/usr/bin/env bash
# Builds the libFuzzer target for the BVH reader and runs it for SECONDS (default 60) with a
# seed corpus made from tests/data/bvh (valid fixtures and the invalid/ cases); then the
# target for level 1's deflate encoder for half as long (seeds: the same fixtures, whose
# text has runs and repeats), then the positions reader for a quarter (seeds:
# tests/data/positions).
# Exit status: 0 = no crash found; non-zero = libFuzzer found a crash (the reproducer is
# written to the build directory as crash-*; add it to tests/data/bvh/invalid/ or a unit test).
# Usage: tests/fuzz/run_fuzz.sh [SECONDS] [BUILD_DIR]
set -euo pipefail
seconds="${1:-60}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${2:-$root/build-bvhfuzz}"

mkdir -p "$build"
# -O1 -g1: enough speed for the fuzzer and line numbers in its reports, at about half the
# compile time of RelWithDebInfo's -O2 -g (this runs in CI on 2 cores).
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" \
      -DCMAKE_C_COMPILER=clang -DMOTIONMILL_BUILD_FUZZ=ON -DMOTIONMILL_BUILD_TESTS=OFF \
      -DMOTIONMILL_BUILD_BENCH=OFF -DMOTIONMILL_NATIVE=OFF > "$build/configure.log"
cmake --build "$build" --target bvh_fuzz deflate_fuzz positions_fuzz -j2

corpus="$(mktemp -d)"
trap 'rm -rf "$corpus"' EXIT
# Seeds: every fixture cut to 64 KB (libFuzzer's max_len below), plus the broken cases.
for f in "$root"/tests/data/bvh/*.bvh "$root"/tests/data/bvh/invalid/*.bvh; do
  head -c 65536 "$f" > "$corpus/$(basename "$f")"
done
cd "$build"
./tests/fuzz/bvh_fuzz -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
                      -print_final_stats=1 "$corpus"

deflate_corpus="$(mktemp -d)"
trap 'rm -rf "$corpus" "$deflate_corpus"' EXIT
cp "$corpus"/* "$deflate_corpus"/
./tests/fuzz/deflate_fuzz -max_total_time="$(( (seconds + 1) / 2 ))" -max_len=262144 -timeout=10 \
                          -rss_limit_mb=2048 -print_final_stats=1 "$deflate_corpus"

positions_corpus="$(mktemp -d)"
trap 'rm -rf "$corpus" "$deflate_corpus" "$positions_corpus"' EXIT
# The first byte picks the reader: even = CSV, odd = NPY.
{ printf '\0'; cat "$root"/tests/data/positions/chain5.csv; } > "$positions_corpus/chain5_csv"
{ printf '\1'; cat "$root"/tests/data/positions/chain5.npy; } > "$positions_corpus/chain5_npy"
./tests/fuzz/positions_fuzz -max_total_time="$(( (seconds + 3) / 4 ))" -max_len=65536 -timeout=10 \
                            -rss_limit_mb=2048 -print_final_stats=1 "$positions_corpus"
