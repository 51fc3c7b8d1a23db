#!/usr/bin/env bash
# Compares two glint binaries on the same scenes in one run: for each scene, RUNS whole-process
# renders per binary, alternating A and B so that both see the same machine load, and the best
# wall time of each. Extra render flags for a scene follow it after a colon, comma-separated
# (`scene.json:--spp,16`).
#   scripts/ab_scenes.sh BINARY_A BINARY_B RUNS SCENE[:FLAGS]...
# Prints a Markdown table: scene, A s, B s, A/B.
set -euo pipefail
a=$1 b=$2 runs=$3
shift 3
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
best() { sort -n "$1" | head -1; }
echo "| scene | A s | B s | A / B |"
echo "|---|---|---|---|"
for spec in "$@"; do
    scene=${spec%%:*}
    flags=()
    if [[ $spec == *:* ]]; then IFS=, read -r -a flags <<<"${spec#*:}"; fi
    : >"$out/a" && : >"$out/b"
    for _ in $(seq "$runs"); do
        for side in a b; do
            bin=$a && [ $side = b ] && bin=$b
            /usr/bin/time -f "%e" -o "$out/t" "$bin" render --quiet -o "$out/img" "$scene" "${flags[@]}" >/dev/null 2>&1
            cat "$out/t" >>"$out/$side"
        done
    done
    ta=$(best "$out/a") tb=$(best "$out/b")
    echo "| $(basename "$scene" .json)${flags:+ ${flags[*]}} | $ta | $tb | $(awk "BEGIN{printf \"%.2f\", $ta / $tb}") |"
done
