#!/usr/bin/env bash
# What textures cost (issue 20): each HW4 scene against the same scene with its objects' texture
# lists removed (every `<Textures>ids</Textures>` of an object; the texture definitions stay, so
# a `replace_background` image stays too, and images are still decoded). Whole-process wall time
# of `glint render` and the render stage's own time (its summary line's `render S s`: no parsing,
# building or image decoding), RUNS runs alternating the two files, best of each.
#   scripts/hw4_texture_cost.sh [RUNS] [SCENE.xml...]   (default: 3, every ../shared/scenes/hw4 scene)
# Env: GLINT (default target/release/glint, built when missing), SCENES (default ../shared/scenes).
# Prints a Markdown table: scene, then whole-process and render-stage seconds, textured and not,
# and their ratios (a scene's images' render stages summed).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
shift || true
S=${SCENES:-../shared/scenes}
G=${GLINT:-target/release/glint}
[ -x "$G" ] || cargo build -q --release
scenes=("$@")
if [ ${#scenes[@]} -eq 0 ]; then
    scenes=("$S"/hw4/inputs/*.xml "$S"/hw4/inputs/veach_ajar/scene.xml)
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
best() { sort -n "$1" | head -1; }
echo "| scene | textured s | untextured s | ratio | render stage: textured s | untextured s | ratio |"
echo "|---|---|---|---|---|---|---|"
for scene in "${scenes[@]}"; do
    dir=$(dirname "$scene")
    name=$(basename "$scene" .xml)
    [ "$name" = scene ] && name=$(basename "$dir")
    grep -q '<Textures>[0-9 ]*</Textures>' "$scene" || continue
    # The stripped copy sits among links to everything beside the scene (textures, PLY files).
    d="$work/$name"
    mkdir -p "$d"
    for f in "$dir"/*; do ln -sf "$(realpath "$f")" "$d/"; done
    rm -f "$d/$(basename "$scene")"
    sed -E 's#<Textures>[0-9 ]*</Textures>##g' "$scene" >"$d/$(basename "$scene")"
    : >"$work/a" && : >"$work/b" && : >"$work/ra" && : >"$work/rb"
    for _ in $(seq "$runs"); do
        for side in a b; do
            file=$scene && [ $side = b ] && file="$d/$(basename "$scene")"
            /usr/bin/time -f "%e" -o "$work/t" "$G" render -o "$work/img" "$file" >"$work/summary" 2>/dev/null
            cat "$work/t" >>"$work/$side"
            grep -o 'render [0-9.]* s' "$work/summary" | awk '{s += $2} END {print s}' >>"$work/r$side"
        done
    done
    ta=$(best "$work/a") tb=$(best "$work/b") ra=$(best "$work/ra") rb=$(best "$work/rb")
    ratio() { awk "BEGIN{printf \"%.2f\", $1 / $2}"; }
    echo "| $name | $ta | $tb | $(ratio "$ta" "$tb") | $ra | $rb | $(ratio "$ra" "$rb") |"
done
