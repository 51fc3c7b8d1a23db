#!/usr/bin/env bash
# Compares bench-rays binaries (examples/bench_rays builds) on one ray dump in one run: RUNS
# rounds, each running every binary once in turn (`BIN DUMP THREADS REPS`, single rays and
# packets), then the median and best Mrays/s of the single-ray sets and the build seconds per
# binary. These machines drift by 10-20% within minutes: only binaries compared in one run
# compare.
#   scripts/ab_rays.sh RUNS DUMP BIN...      (env THREADS, default 2; REPS, default 3)
set -euo pipefail
runs=$1 dump=$2
shift 2
for _ in $(seq "$runs"); do
    for b in "$@"; do
        "$b" "$dump" "${THREADS:-2}" "${REPS:-3}" | grep -v packet8 | sed "s|^|$b |"
    done
done | python3 -c '
import collections, json, statistics, sys
vals = collections.defaultdict(lambda: collections.defaultdict(list))
for line in sys.stdin:
    b, j = line.split(" ", 1)
    d = json.loads(j)
    if "set" in d:
        vals[b][d["set"]].append(d["Mrays_per_s"])
    else:
        vals[b]["build_s"].append(d["bvh_build_s"])
for b, r in vals.items():
    cells = []
    for k, v in r.items():
        best = min(v) if k == "build_s" else max(v)
        cells.append("%s %.2f (%.2f)" % (k, statistics.median(v), best))
    print(b + ": " + ", ".join(cells))
'
