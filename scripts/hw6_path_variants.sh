#!/usr/bin/env bash
# Renders the 16 path-tracing variants of the course's hw6 Cornell boxes, named by their flags
# ({diffuse,glass}[_next][_importance][_russian]: NextEventEstimation, ImportanceSampling,
# RussianRoulette), at the references' 100 samples per pixel, and compares each with its
# reference EXR: mean luminance ratio and block PSNR (8x8 and 16x16 pixels; `glint compare`).
# Both scene files are a student's edited copies: each gets back what its references show, the
# diffuse file its left sphere's material, both their camera's Gaze (see tests/expectation.tsv).
#   scripts/hw6_path_variants.sh [OUT_DIR] [SPP] [VARIANT...]     (defaults: target/hw6-path, 100, all)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/hw6-path}
spp=${2:-100}
shift $(( $# > 2 ? 2 : $# ))
S=${GLINT_SCENES:-../shared/scenes}/hw6
variants=${*:-$(cd "$S/reference/pathTracing" && ls *.exr | sed 's/\.exr$//')}
mkdir -p "$out"
cargo build -q --release
echo "| variant | RendererParams | render s | mean ratio | block PSNR 8x8 | 16x16 |"
echo "|---|---|---|---|---|---|"
for v in $variants; do
    kind=${v%%_*}
    flags=""
    [[ $v == *_next* ]] && flags+="NextEventEstimation "
    [[ $v == *_importance* ]] && flags+="ImportanceSampling "
    [[ $v == *_russian* ]] && flags+="RussianRoulette "
    flags=${flags% }
    dir="$out/$v"
    mkdir -p "$dir"
    start=$(date +%s.%N)
    scene="$S/inputs/pathTracing/cornellbox_jaroslav_path_$kind.xml"
    # The files' GazePoint holds the unit direction that their references looked along (the
    # course's original Gaze; glint warns about it). The diffuse file is a student's copy whose
    # left sphere is glass; its references show the yellow material 5 (as tests/expectation.tsv
    # restores both).
    python3 - "$scene" "$dir/scene.xml" "$kind" <<'PY'
import sys
s = open(sys.argv[1]).read()
edits = [("<GazePoint>0.00688625 0.998505 -0.0542161</GazePoint>", "<Gaze>0.00688625 0.998505 -0.0542161</Gaze>")]
if sys.argv[3] == "diffuse":
    edits.append(("<Material>7</Material>\n            <Center>9</Center>", "<Material>5</Material>\n            <Center>9</Center>"))
for old, new in edits:
    assert s.count(old) == 1, old
    s = s.replace(old, new)
open(sys.argv[2], "w").write(s)
PY
    scene="$dir/scene.xml"
    ./target/release/glint render --quiet --spp "$spp" --renderer path --renderer-params "$flags" \
        --output-dir "$dir" "$scene" 2>/dev/null
    secs=$(echo "$(date +%s.%N) - $start" | bc)
    image=$(ls "$dir"/*.exr | head -1)
    line=$(./target/release/glint compare "$image" "$S/reference/pathTracing/$v.exr" | grep "mean luminance ratio")
    ratio=$(echo "$line" | sed -E 's/.*ratio ([0-9.]+).*/\1/')
    b8=$(echo "$line" | sed -E 's/.*PSNR ([0-9.inf]+) dB \(8x8\).*/\1/')
    b16=$(echo "$line" | sed -E 's/.*, ([0-9.inf]+) dB \(16x16\).*/\1/')
    printf "| %s | %s | %.1f | %s | %s | %s |\n" "$v" "${flags:-(none)}" "$secs" "$ratio" "$b8" "$b16"
done
