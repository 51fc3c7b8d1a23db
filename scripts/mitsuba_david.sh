#!/usr/bin/env bash
# glint against Mitsuba 3 on the David scene (bench/david/david_point.json and its Mitsuba twin
# bench/david/mitsuba_david.py): whole-process wall time, RUNS runs of each, alternating, best of
# each printed. Mitsuba comes from the venv that ../shared/bench/setup.sh makes (pip install
# mitsuba into it when missing).
#   scripts/mitsuba_david.sh [RUNS] [VARIANT...]      (defaults: 3, llvm_ad_rgb scalar_rgb)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
shift $(( $# > 0 ? 1 : 0 ))
variants=${*:-llvm_ad_rgb scalar_rgb}
W=${WORKDIR:-target/raybench}
PY=$W/venv/bin/python
[ -x "$PY" ] || python3 -m venv "$W/venv"
"$PY" -c "import mitsuba" 2>/dev/null || "$W/venv/bin/pip" install -q mitsuba
cargo build -q --release
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for _ in $(seq "$runs"); do
    /usr/bin/time -f "%e" -o "$out/t" ./target/release/glint render --quiet -o "$out" bench/david/david_point.json
    echo "glint $(cat "$out/t")" >>"$out/all"
    for v in $variants; do
        /usr/bin/time -f "%e" -o "$out/t" "$PY" bench/david/mitsuba_david.py "$v" >"$out/mi.json"
        echo "mitsuba-$v $(cat "$out/t") $(cat "$out/mi.json")" >>"$out/all"
    done
done
cat "$out/all" >&2
echo "| renderer | best whole-process wall s of $runs |"
echo "|---|---|"
sort -k1,1 -k2,2n "$out/all" | awk '!seen[$1]++ {print "| " $1 " | " $2 " |"}'
