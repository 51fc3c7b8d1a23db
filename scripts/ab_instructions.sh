#!/usr/bin/env bash
# Compares two glint binaries by the instructions they execute (valgrind's callgrind, one render
# thread), scene by scene: a count that, unlike a time, does not depend on what else the machine
# runs, so it shows a hot-path change on a loaded machine. (It does not see cache misses or
# stalls: confirm a real difference with ab_render.sh or ab_scenes.sh when the machine is quiet.)
# Extra render flags for a scene follow it after a colon, comma-separated (`scene.json:--spp,4`).
#   scripts/ab_instructions.sh BINARY_A BINARY_B SCENE[:FLAGS]...
# Prints a Markdown table: scene, A and B instructions (millions, whole process), B / A.
set -euo pipefail
a=$1 b=$2
shift 2
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
count() {
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null | awk '/Collected :/ {print $NF}'
}
echo "| scene | A Minstr | B Minstr | B / A |"
echo "|---|---|---|---|"
for spec in "$@"; do
    scene=${spec%%:*}
    flags=()
    if [[ $spec == *:* ]]; then IFS=, read -r -a flags <<<"${spec#*:}"; fi
    ia=$(count "$a" render --quiet --threads 1 -o "$out/a" "$scene" "${flags[@]}")
    ib=$(count "$b" render --quiet --threads 1 -o "$out/b" "$scene" "${flags[@]}")
    echo "| $(basename "$scene" .json)${flags:+ ${flags[*]}} | $((ia / 1000000)) | $((ib / 1000000)) | $(awk "BEGIN{printf \"%.3f\", $ib / $ia}") |"
done
