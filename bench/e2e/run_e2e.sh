#!/usr/bin/env bash
# End-to-end throughput bench (issue 7): builds a synthetic library from a shipped clip,
# runs motionmill on it in several configurations at 1 and 2 threads, times the numpy/scipy
# peer on the same files, and prints one table. Every figure is measured in this run, so
# the ratios hold on a loaded machine; absolute frames/s do not.
#
# Usage: bench/e2e/run_e2e.sh [--frames N] [--quick] [--clips C] [--threads "1 2"]
#                             [--repeat R] [--no-peer] [--peer-solve-limit N] [--keep DIR]
#   --frames N   library size in frames (default 1000000; --quick: 100000)
#   --clips C    number of clips (default 200), each N / C frames
#   --repeat R   R rounds of (a)-(e) at every thread count, interleaved; each figure is the
#                round with the most frames/s (a neighbour on this VM only ever slows a run
#                down, so the best of R is the least disturbed); default 1. With R > 1 each
#                round's own ratios and their median are printed as well
#   --no-peer    skip the Python peer (bench/peers/retarget_numpy.py)
#   --keep DIR   copy the run reports and the generated job files to DIR
# Binaries: $MOTIONMILL_BUILD (default <repo>/build/release): tools/motionmill and
# bench/bench_e2e_parse_only. Python: $PYTHON (default /usr/bin/python3, with numpy/scipy).
#
# Library: CMU 12_01 walk (cgspeed, 31 joints, 524 frames), its frames played forwards and
# backwards (no jump in the motion) from a different start per clip. One skeleton family.
# Runs (each `motionmill run JOB --threads T --report R.json --overwrite --quiet`):
#   (a) parse-only: bench_e2e_parse_only (io::read_bvh in a parallel_for over files)
#   (b) retarget unconstrained: legs x1.2, positions on, compression 0
#   (c) (b) + [contacts] feet = true (automatic plants, LM soft solve)
#   (d) (b) with compression = 1 (shuffle + gzip 1)
#   (e) (b) on one clip of N / 5 frames (frame sharding inside a clip)
# frames/s of (b)-(e) is the report's totals.frames_per_second, peak RSS its
# totals.peak_rss_bytes (the whole process). Every run starts after a `sync` (not timed).
# Determinism at scale: the runs have SOURCE_DATE_EPOCH set, so each of (b)-(e) must write
# the same archive bytes in every round and at every thread count; the script compares
# their SHA-256 and exits 1 after the tables if any differ.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${MOTIONMILL_BUILD:-$root/build/release}"
python="${PYTHON:-/usr/bin/python3}"
frames=1000000
clips=200
threads_list="1 2"
peer=1
peer_limit=2000
repeat=1
keep=""
quick=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --frames) frames="$2"; shift 2 ;;
    --quick) quick=1; shift ;;
    --clips) clips="$2"; shift 2 ;;
    --threads) threads_list="$2"; shift 2 ;;
    --repeat) repeat="$2"; shift 2 ;;
    --no-peer) peer=0; shift ;;
    --peer-solve-limit) peer_limit="$2"; shift 2 ;;
    --keep) keep="$2"; shift 2 ;;
    -h|--help) sed -n '2,25p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "run_e2e.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if [[ $quick -eq 1 && $frames -eq 1000000 ]]; then frames=100000; fi
if ! [[ "$frames" =~ ^[0-9]+$ && "$clips" =~ ^[0-9]+$ ]] || (( clips < 1 || frames < clips )); then
  echo "run_e2e.sh: --frames and --clips must be integers with frames >= clips >= 1" >&2; exit 2
fi
if ! [[ "$repeat" =~ ^[0-9]+$ ]] || (( repeat < 1 )); then
  echo "run_e2e.sh: --repeat must be an integer >= 1" >&2; exit 2
fi

mm="$build/tools/motionmill"
parse_only="$build/bench/bench_e2e_parse_only"
for b in "$mm" "$parse_only"; do
  [[ -x "$b" ]] || { echo "run_e2e.sh: $b not found: build it (cmake --build $build --target motionmill bench_e2e_parse_only) or set MOTIONMILL_BUILD" >&2; exit 2; }
done
if [[ $peer -eq 1 ]] && ! "$python" -c 'import numpy, scipy' 2>/dev/null; then
  echo "run_e2e.sh: $python lacks numpy/scipy (tools/setup.sh installs python3-numpy python3-scipy); skipping the peer" >&2
  peer=0
fi

tmp="$(mktemp -d "${TMPDIR:-/tmp}/motionmill_e2e.XXXXXX")"
cleanup() { rm -rf "$tmp"; }
trap cleanup EXIT INT TERM

src="$root/tests/data/bvh/cmu_12_01_walk_cgspeed.bvh"
rig="$root/configs/rigs/cmu.toml"
per_clip=$(( frames / clips ))
single=$(( frames / 5 ))

# make_library DIR COUNT FRAMES_PER_CLIP: ping-pong the source rows (0..n-1, n-2..1, ...)
# from start offset 37 * clip (mod the cycle).
make_library() {
  mkdir -p "$1"
  awk -v dir="$1" -v count="$2" -v per="$3" '
    body == 0 { header[++h] = $0; if ($0 ~ /^Frame Time:/) body = 1; next }
    NF > 0    { row[n++] = $0 }
    END {
      cycle = (n > 1) ? 2 * (n - 1) : 1
      for (c = 0; c < count; ++c) {
        file = sprintf("%s/walk_%04d.bvh", dir, c)
        for (i = 1; i <= h; ++i) {
          line = header[i]
          if (line ~ /^Frames:/) line = "Frames: " per
          print line > file
        }
        start = (37 * c) % cycle
        for (f = 0; f < per; ++f) {
          k = (start + f) % cycle
          if (k >= n) k = cycle - k
          print row[k] > file
        }
        close(file)
      }
    }' "$src"
}

echo "== machine"
lscpu | grep -E '^(Model name|CPU\(s\)|Thread|Core)' | sed 's/  */ /g'
echo "load: $(uptime | sed 's/.*load average/load average/')"
echo "== library: $clips clips x $per_clip frames = $(( clips * per_clip )) frames; single clip $single frames"
make_library "$tmp/lib" "$clips" "$per_clip"
make_library "$tmp/one" 1 "$single"
echo "bytes: $(du -sb "$tmp/lib" | cut -f1)"

# write_job FILE FILES_GLOB ARCHIVE COMPRESSION CONTACTS
write_job() {
  cat > "$1" <<TOML
[source]
files = ["$2"]
rig = "$rig"

[target.scale]
legs = 1.2

[output]
archive = "$3"
positions = true
compression = $4
TOML
  if [[ "$5" == 1 ]]; then printf '\n[contacts]\nfeet = true\n' >> "$1"; fi
}
write_job "$tmp/b.toml" "$tmp/lib/*.bvh" "$tmp/out/b.h5" 0 0
write_job "$tmp/c.toml" "$tmp/lib/*.bvh" "$tmp/out/c.h5" 0 1
write_job "$tmp/d.toml" "$tmp/lib/*.bvh" "$tmp/out/d.h5" 1 0
write_job "$tmp/e.toml" "$tmp/one/*.bvh" "$tmp/out/e.h5" 0 0
mkdir -p "$tmp/out" "$tmp/reports"

# json_get FILE KEY: totals.KEY of a run report.
json_get() {
  "$python" -c 'import json,sys; print(json.load(open(sys.argv[1]))["totals"][sys.argv[2]])' "$1" "$2" 2>/dev/null ||
    grep -o "\"$2\": *[0-9.e+-]*" "$1" | tail -1 | sed 's/.*: *//'
}
# kv LINE KEY: value of KEY=VALUE in a line.
kv() { tr ' ' '\n' <<< "$1" | sed -n "s/^$2=//p"; }

declare -A fps rss digests
export SOURCE_DATE_EPOCH=1700000000
# per_round[KEY] collects every round's frames/s, so that each round's own ratios can be
# printed too (adjacent runs see the same neighbours; the best rounds of two runs may not).
declare -A per_round
# keep_best KEY FPS RSS: keeps the round with the most frames/s, and the largest peak RSS.
keep_best() {
  per_round[$1]="${per_round[$1]:-} $2"
  if [[ -z "${fps[$1]:-}" ]] || awk -v a="$2" -v b="${fps[$1]}" 'BEGIN { exit !(a > b) }'; then fps[$1]="$2"; fi
  if [[ -z "${rss[$1]:-}" ]] || (( $3 > ${rss[$1]} )); then rss[$1]="$3"; fi
}
for round in $(seq 1 "$repeat"); do
  for t in $threads_list; do
    echo "== threads $t (round $round of $repeat)"
    sync
    line="$("$parse_only" --threads "$t" "$tmp/lib")"
    echo "(a) $line"
    keep_best "a$t" "$(kv "$line" frames_per_second)" "$(kv "$line" peak_rss_bytes)"
    for run in b c d e; do
      rc=0
      # Each run starts with the page cache written back: the archives before it (4 GB a
      # round) left the kernel throttling this run's writes (session 19: (b)'s write stage
      # 0.89 s at 1 thread against 0.33 s in interleaved runs of the same binary).
      sync
      "$mm" run "$tmp/$run.toml" --threads "$t" --report "$tmp/reports/$run$t.json" --overwrite --quiet || rc=$?
      if [[ $rc -ne 0 ]]; then echo "run_e2e.sh: motionmill run ($run, $t threads) exited with $rc" >&2; exit 1; fi
      f="$(json_get "$tmp/reports/$run$t.json" frames_per_second)"
      r="$(json_get "$tmp/reports/$run$t.json" peak_rss_bytes)"
      echo "($run) frames/s $f peak_rss $r ($(du -sb "$tmp/out/$run.h5" | cut -f1) bytes written)"
      keep_best "$run$t" "$f" "$r"
      digests[$run]="${digests[$run]:-} $(sha256sum < "$tmp/out/$run.h5" | cut -c1-16)"
      rm -f "$tmp/out/$run.h5"
    done
  done
done

peer_u=""; peer_c=""; peer_solve=""
if [[ $peer -eq 1 ]]; then
  echo "== peer: bench/peers/retarget_numpy.py (1 thread)"
  line="$("$python" "$root/bench/peers/retarget_numpy.py" "$tmp"/lib/*.bvh --out "$tmp/peer" --scale legs=1.2)"
  echo "(peer unconstrained) $line"; peer_u="$(kv "$line" frames_per_second)"
  rm -rf "$tmp/peer"
  line="$("$python" "$root/bench/peers/retarget_numpy.py" "$tmp"/lib/*.bvh --out "$tmp/peer" --scale legs=1.2 \
          --contacts feet --solve-limit "$peer_limit")"
  echo "(peer feet contacts, solve extrapolated after $peer_limit frames) $line"
  peer_c="$(kv "$line" extrapolated_frames_per_second)"; peer_solve="$(kv "$line" solved_per_second)"
  rm -rf "$tmp/peer"
fi

ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (b > 0 && a != "") printf "%.2f", a / b; else printf "-" }'; }
mb() { awk -v a="$1" 'BEGIN { if (a != "") printf "%.0f", a / 1048576; else printf "-" }'; }
first="${threads_list%% *}"; last="${threads_list##* }"
echo
[[ $repeat -gt 1 ]] && echo "(best of $repeat rounds)"
echo "| run | threads | frames/s | / parse-only (a) | / unconstrained (b) | speedup vs $first thread | peak RSS MiB |"
echo "|---|---|---|---|---|---|---|"
for run in a b c d e; do
  for t in $threads_list; do
    case $run in
      a) name="(a) parse-only" ;; b) name="(b) retarget, positions, no compression" ;;
      c) name="(c) + automatic foot contacts" ;; d) name="(d) (b) with gzip 1" ;;
      e) name="(e) (b) on one $single-frame clip" ;;
    esac
    printf '| %s | %s | %.0f | %s | %s | %s | %s |\n' "$name" "$t" "${fps[$run$t]}" \
      "$([[ $run == a ]] && echo 1.00 || ratio "${fps[$run$t]}" "${fps[a$t]}")" \
      "$([[ $run == [cd] ]] && ratio "${fps[$run$t]}" "${fps[b$t]}" || echo -)" \
      "$(ratio "${fps[$run$t]}" "${fps[$run$first]}")" "$(mb "${rss[$run$t]}")"
  done
done
if [[ -n "$peer_u" ]]; then
  echo
  echo "| peer (numpy/scipy, 1 thread) | frames/s | motionmill (1 thread) / peer | motionmill ($last threads) / peer |"
  echo "|---|---|---|---|"
  printf '| unconstrained | %.0f | %s | %s |\n' "$peer_u" "$(ratio "${fps[b$first]}" "$peer_u")" "$(ratio "${fps[b$last]}" "$peer_u")"
  printf '| feet contacts (solve %.1f frames/s, extrapolated) | %.0f | %s | %s |\n' "$peer_solve" "$peer_c" \
    "$(ratio "${fps[c$first]}" "$peer_c")" "$(ratio "${fps[c$last]}" "$peer_c")"
fi
if [[ $repeat -gt 1 ]]; then
  echo
  echo "== each round's own ratios (its (b) over its (a), its (c) and (d) over its (b)), and their median"
  for t in $threads_list; do
    for pair in "b a" "c b" "d b"; do
      read -r num den <<< "$pair"
      read -r -a rn <<< "${per_round[$num$t]}"
      read -r -a rd <<< "${per_round[$den$t]}"
      ratios=""
      for i in "${!rn[@]}"; do ratios="$ratios $(ratio "${rn[$i]}" "${rd[$i]}")"; done
      median="$(tr ' ' '\n' <<< "$ratios" | grep . | sort -g | awk '{ v[NR] = $1 } END { if (NR % 2) print v[(NR + 1) / 2]; else printf "%.2f", (v[NR / 2] + v[NR / 2 + 1]) / 2 }')"
      echo "($num)/($den) at $t thread(s): rounds$ratios; median $median"
    done
  done
fi
echo
echo "== determinism: each run's archive over rounds x thread counts (SOURCE_DATE_EPOCH set)"
same=1
for run in b c d e; do
  distinct="$(tr ' ' '\n' <<< "${digests[$run]}" | grep . | sort -u)"
  runs="$(tr ' ' '\n' <<< "${digests[$run]}" | grep -c .)"
  if [[ "$(grep -c . <<< "$distinct")" == 1 ]]; then
    echo "($run) identical in all $runs runs: sha256 $distinct..."
  else
    echo "($run) DIFFERENT archives over $runs runs:" $distinct; same=0
  fi
done
if [[ -n "$keep" ]]; then
  mkdir -p "$keep"
  cp "$tmp"/reports/*.json "$tmp"/*.toml "$keep"/
  echo "reports and jobs copied to $keep"
fi
[[ $same == 1 ]] || { echo "run_e2e.sh: a job wrote different archive bytes between runs" >&2; exit 1; }
