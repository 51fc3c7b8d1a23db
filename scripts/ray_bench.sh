#!/usr/bin/env bash
# glint.ray against glint render on this machine (BENCH.md, "Frames on a Ray cluster"):
#   1. the windmill's frames through glint.ray on a local cluster of two one-CPU workers (each task
#      one render thread) against one such worker, and byte-identical to glint render; also
#      glint render with one and with two threads;
#   2. the cost of the distribution: the same frames at a small size through glint.ray (two
#      one-CPU workers) against `glint render --threads 2` on the same two cores, first with the
#      local Ray instance that glint.ray starts and stops, then on a running one (`ray start
#      --head`, `--address`), where each command still starts its own workers (the cluster's
#      first job, whose workers Ray starts with the cluster, runs first and is shown apart), and
#      on the running one with --keep-workers (glint's kept workers: the first command starts
#      them, shown apart, and every later one finds them); each as best against best, median
#      against median and the median of the runs' ratios.
# SECTIONS (default "big small") picks the parts: big, small.
# Each configuration runs RUNS times, alternating; every line gives the load average.
# Usage: scripts/ray_bench.sh [FRAMES (default 360)] [RUNS (default 3)]
# Needs: target/release/glint and a Python with the package built in release (PY, default
# target/bench-venv/bin/python: maturin develop --release).
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-360}
runs=${2:-3}
py=${PY:-target/bench-venv/bin/python}
glint=target/release/glint
src=../shared/scenes/hw2/inputs/akif_uslu/windmill/input
work=${WORK:-/tmp/glint-ray-bench}
# Frame copies beside a link to the meshes (the frames name ../windmill_smooth_ply_ply/*.ply).
rm -rf "$work"
for size in big small; do
    mkdir -p "$work/$size/input"
    ln -s "$(realpath "$src/../windmill_smooth_ply_ply")" "$work/$size/windmill_smooth_ply_ply"
done
for f in $(ls "$src"/windmill_*.json | head -n "$frames"); do
    cp "$f" "$work/big/input/"
    sed 's/"ImageResolution": "800 800"/"ImageResolution": "200 200"/' "$f" > "$work/small/input/$(basename "$f")"
done
load() { cut -d' ' -f1-3 /proc/loadavg; }
t() { local s=$(date +%s.%N); "$@" >/dev/null 2>"$work/last.err" || { echo "FAILED: $* ($(tail -3 "$work/last.err"))" >&2; exit 1; }; echo "$(date +%s.%N) - $s" | bc; }
viaray() { "$py" -m glint.ray render "$1" --output-dir "$2" --num-cpus "$3" --threads 1 -q --report "$2.json"; }
onray() { "$py" -m glint.ray render "$1" --output-dir "$2" --address "$3" --threads 1 -q --report "$2.json"; }
kept() { "$py" -m glint.ray render "$1" --output-dir "$2" --address "$3" --threads 1 -q --report "$2.json" --keep-workers 600; }
sections=${SECTIONS:-big small}
report_s() { "$py" -c "import json,sys; r=json.load(open(sys.argv[1])); print(f\"{r['render_s']:.2f}\", r['rendered'], r['failed'], len(r['retried']), f\"(first task started after {r['first_task_started_s']:.2f} s)\")" "$1"; }

if [[ " $sections " == *" big "* ]]; then
echo "== $frames windmill frames, 800x800: glint.ray, 2 one-CPU workers vs 1 (wall s incl. Ray start; render s from first task; rendered failed retried)"
$glint render "$work/big/input" --output-dir "$work/cli-big" -q --threads 1
for i in $(seq "$runs"); do
    rm -rf "$work"/ray2 "$work"/ray1
    echo "two workers  run $i: wall $(t viaray "$work/big/input" "$work/ray2" 2) s, render $(report_s "$work/ray2.json"), load $(load)"
    echo "one worker   run $i: wall $(t viaray "$work/big/input" "$work/ray1" 1) s, render $(report_s "$work/ray1.json"), load $(load)"
    echo "glint render --threads 1 run $i: $(t $glint render "$work/big/input" --output-dir "$work/cli1" -q --threads 1) s, load $(load)"
    echo "glint render --threads 2 run $i: $(t $glint render "$work/big/input" --output-dir "$work/cli1" -q --threads 2) s, load $(load)"
done
echo "byte-identical to glint render: two workers $(diff -rq "$work/ray2" "$work/cli-big" >/dev/null && echo yes || echo NO), one worker $(diff -rq "$work/ray1" "$work/cli-big" >/dev/null && echo yes || echo NO)"
fi
[[ " $sections " == *" small "* ]] || exit 0

# The small frames through glint.ray (label $1, function $2 with its last argument $4, into
# $work/$3) against glint render --threads 2, alternating.
# Then the cost of the distribution three ways: best against best, median against median, and
# the median of each run's ratio to the glint render run after it (the machine's speed drifts
# over minutes, and a run's neighbour saw the same speed).
small_runs() {
    local a=() b=() ta tb
    for i in $(seq "$runs"); do
        rm -rf "${work:?}/$3"
        ta=$(t "$2" "$work/small/input" "$work/$3" "$4")
        echo "$1 run $i: wall $ta s, render $(report_s "$work/$3.json"), load $(load)"
        tb=$(t $glint render "$work/small/input" --output-dir "$work/cli2" -q --threads 2)
        echo "glint render run $i: $tb s, load $(load)"
        a+=("$ta") b+=("$tb")
    done
    echo "byte-identical to glint render: $(diff -rq "$work/$3" "$work/cli-small" >/dev/null && echo yes || echo NO)"
    "$py" - "${a[*]}" "${b[*]}" <<'PYEOF'
import statistics as st, sys
a, b = ([float(x) for x in v.split()] for v in sys.argv[1:3])
pct = lambda r: f"{(r - 1) * 100:+.0f}%"  # noqa: E731
print(f"cost: best {pct(min(a) / min(b))}, median {pct(st.median(a) / st.median(b))}, "
      f"median of the runs' ratios {pct(st.median(x / y for x, y in zip(a, b)))}")
PYEOF
}

echo "== $frames windmill frames, 200x200: glint.ray (2 one-CPU workers) vs glint render --threads 2"
$glint render "$work/small/input" --output-dir "$work/cli-small" -q --threads 2
small_runs "glint.ray" viaray rays 2

echo "== the same on a running local Ray (ray start --head --num-cpus 2): glint.ray --address vs glint render --threads 2"
ray=$(dirname "$py")/ray
# Ray 2.61 turns token authentication on by default: `ray start` needs a token (~/.ray/auth_token,
# which a local ray.init makes on its own).
"$ray" get-auth-token --generate >/dev/null
"$ray" start --head --num-cpus 2 --node-ip-address 127.0.0.1 --port 6391 --include-dashboard false >/dev/null
trap '"$ray" stop >/dev/null 2>&1 || true' EXIT
# The cluster's first job finds the workers Ray started with it; every later one starts its own,
# as each command does on a long-running cluster: that first job is run and shown apart.
echo "first job on the new cluster: $(t onray "$work/small/input" "$work/rayc" 127.0.0.1:6391) s, render $(report_s "$work/rayc.json")"
small_runs "glint.ray --address" onray rayc 127.0.0.1:6391
echo "first command with --keep-workers (starts the kept workers): $(t kept "$work/small/input" "$work/rayk" 127.0.0.1:6391) s, render $(report_s "$work/rayk.json")"
small_runs "glint.ray --address --keep-workers" kept rayk 127.0.0.1:6391
