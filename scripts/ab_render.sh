#!/usr/bin/env bash
# Compares two glint binaries' render time (the summary line's `render` seconds, summed over a
# scene's cameras: no parse, build or process start) on one thread, alternating A and B RUNS
# times per scene, and prints the best of each. On one thread the figure is less sensitive to
# other work on a shared machine than wall time on all cores (use ab_scenes.sh for that).
# Extra render flags for a scene follow it after a colon, comma-separated (`scene.json:--spp,16`).
#   scripts/ab_render.sh BINARY_A BINARY_B RUNS SCENE[:FLAGS]...
# Prints a Markdown table: scene, A s, B s, B / A.
set -euo pipefail
a=$1 b=$2 runs=$3
shift 3
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
render_s() { awk '{for (i = 1; i < NF; i++) if ($i == "render") s += $(i + 1)} END {print s}' "$1"; }
echo "| scene | A s | B s | B / A |"
echo "|---|---|---|---|"
for spec in "$@"; do
    scene=${spec%%:*}
    flags=()
    if [[ $spec == *:* ]]; then IFS=, read -r -a flags <<<"${spec#*:}"; fi
    : >"$out/a" && : >"$out/b"
    for _ in $(seq "$runs"); do
        for side in a b; do
            bin=$a && [ $side = b ] && bin=$b
            "$bin" render --threads 1 -o "$out/img" "$scene" "${flags[@]}" >"$out/log" 2>/dev/null
            render_s "$out/log" >>"$out/$side"
        done
    done
    ta=$(sort -g "$out/a" | head -1) tb=$(sort -g "$out/b" | head -1)
    echo "| $(basename "$scene" .json)${flags:+ ${flags[*]}} | $ta | $tb | $(awk "BEGIN{printf \"%.3f\", $tb / $ta}") |"
done
