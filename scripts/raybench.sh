#!/bin/bash
# glint against Embree on the same rays (../shared/bench/README.md): runs Embree's C++ bench and
# glint's (examples/bench_rays, the library side of `glint bench-rays`) on each dump, one after the
# other in one run, and prints the JSON lines of both plus a Markdown table of the ratios.
# Usage: scripts/raybench.sh [THREADS] [REPS] [DUMP...]   (defaults: 2, 5, david icosphere david16)
# WORKDIR (default target/raybench) holds the venv, the Embree bench and the dumps; setup.sh makes
# them when missing. GLINT_ALT=/path/to/another/bench_rays adds a second glint build (say, a
# prototype) to the same run and the table. BENCH (default ../shared/bench) is where setup.sh and embree3_bench.cpp are. Hit counts: Embree's bench sums its hits but does not print them, so a copy
# patched to print them (embree3_hits, same loop) is built beside it and run once per dump.
set -eu
cd "$(dirname "$0")/.."
THREADS=${1:-2}; REPS=${2:-5}; shift $(( $# > 2 ? 2 : $# ))
DUMPS=${*:-david icosphere david16}
W=${WORKDIR:-target/raybench}
BENCH=${BENCH:-../shared/bench}
[ -x "$W/embree3_bench" ] && [ -d "$W/dump_david16" ] || bash "$BENCH/setup.sh" "$W" >&2
if ! [ -x "$W/embree3_hits" ]; then
  sed -e 's/double best = 1e30;/long h0 = g_sink.load(); double best = 1e30;/' \
      -e 's/\\"Mrays_per_s\\": %.2f}\\n",/\\"Mrays_per_s\\": %.2f, \\"hits\\": %ld}\\n",/' \
      -e 's|s.n, best, s.n / best / 1e6);|s.n, best, s.n / best / 1e6, (g_sink.load() - h0) / reps);|' \
      "$BENCH/embree3_bench.cpp" > "$W/embree3_hits.cpp"
  grep -q '"hits' "$W/embree3_hits.cpp" || { echo "could not patch embree3_bench.cpp for hit counts" >&2; exit 1; }
  g++ -O3 -march=native -std=c++17 "$W/embree3_hits.cpp" -lembree3 -lpthread -o "$W/embree3_hits"
fi
cargo build -q --release --example bench_rays
GLINT=${CARGO_TARGET_DIR:-target}/release/examples/bench_rays
OUT=$W/raybench-$(date +%Y%m%d-%H%M%S).jsonl
REV=$(git rev-parse --short HEAD 2>/dev/null || echo "${GLINT_REV:-unknown}")
git diff --quiet HEAD -- src 2>/dev/null || REV="$REV (src modified or not a checkout)"
echo "glint $REV, threads $THREADS, best of $REPS" >&2
for m in $DUMPS; do
  d=$W/dump_$m
  echo "{\"dump\": \"$m\", \"uptime\": \"$(uptime | sed 's/.*load average: //')\"}"
  "$W/embree3_hits" "$d" "$THREADS" 1 medium | sed 's/^{/{"side": "embree_hits", /'
  "$W/embree3_bench" "$d" "$THREADS" "$REPS" medium | sed 's/^{/{"side": "embree", /'
  "$GLINT" "$d" "$THREADS" "$REPS" | sed 's/^{/{"side": "glint", /'
  [ -z "${GLINT_ALT:-}" ] || "$GLINT_ALT" "$d" "$THREADS" "$REPS" | sed 's/^{/{"side": "glint_alt", /'
  echo "{\"dump\": \"$m\", \"uptime_after\": \"$(uptime | sed 's/.*load average: //')\"}"
done | tee "$OUT"
python3 "$(dirname "$0")/raybench_table.py" "$OUT"
