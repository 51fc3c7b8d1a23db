#!/usr/bin/env bash
# Renders the complete course scenes with the release build and prints the per-scene table of
# BENCH.md: wall time of the whole process (best of N runs), glint's own parse / build / render
# split, Mrays/s, and peak RSS. HW3 scenes render at their own sample counts (minutes in all);
# cornellbox_boxes_dynamic with back-face culling, as the corpus test renders it.
#   scripts/bench_corpus.sh [RUNS] [hw1|hw2|hw3|all]
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
set_name=${2:-hw1}
S=${GLINT_SCENES:-../shared/scenes}
cargo build --release --quiet
hw1=(simple spheres spheres_mirror spheres_with_plane two_spheres cornellbox cornellbox_recursive bunny
     bunny_with_plane scienceTree scienceTree_glass raven/rt_utahteapot_mug_ceng akif_uslu/berserker_smooth
     akif_uslu/car_smooth_fixed akif_uslu/low_poly_smooth akif_uslu/ton_Roosendaal_smooth akif_uslu/tower_smooth)
hw2=(ellipsoids grass/grass_desert metal_glass_plates simple_transform spheres)
# A scene's render flags follow it after a colon, comma-separated.
hw3=(cornellbox_area spheres_dof cornellbox_brushed_metal metal_glass_plates
     cornellbox_boxes_dynamic:--cull-backfaces tap_water/json/tap_0000)
scenes=()
if [ "$set_name" = hw1 ] || [ "$set_name" = all ]; then for s in "${hw1[@]}"; do scenes+=("$S/hw1/inputs/$s.json"); done; fi
if [ "$set_name" = hw2 ] || [ "$set_name" = all ]; then for s in "${hw2[@]}"; do scenes+=("$S/hw2/inputs/$s.json"); done; fi
if [ "$set_name" = hw3 ] || [ "$set_name" = all ]; then
    for s in "${hw3[@]}"; do
        name=${s%%:*}
        scenes+=("$S/hw3/inputs/$name.json${s#"$name"}")
    done
fi
out=$(mktemp -d)
echo "| scene | wall s (best of $runs) | parse s | build s | render s | Mrays/s | peak RSS MiB |"
echo "|---|---|---|---|---|---|---|"
total=0
for spec in "${scenes[@]}"; do
    f=${spec%%:*}
    flags=()
    if [[ $spec == *:* ]]; then IFS=, read -r -a flags <<<"${spec#*:}"; fi
    best=""
    for _ in $(seq "$runs"); do
        /usr/bin/time -f "%e %M" -o "$out/time" ./target/release/glint render -o "$out" "$f" "${flags[@]}" >"$out/log" 2>/dev/null
        read -r wall rss <"$out/time"
        if [ -z "$best" ] || awk "BEGIN{exit !($wall < $best)}"; then best=$wall; bestrss=$rss; cp "$out/log" "$out/bestlog"; fi
    done
    total=$(awk "BEGIN{print $total + $best}")
    # Sum the render columns over cameras.
    read -r parse build render mrays < <(awk '{for(i=1;i<=NF;i++){if($i=="parse")p=$(i+1);if($i=="build")b=$(i+1);if($i=="render"){r+=$(i+1)};if($i=="Mrays/s")m=$(i-1)}} END{print p, b, r, m}' "$out/bestlog")
    echo "| $(basename "$f" .json) | $best | $parse | $build | $render | $mrays | $((bestrss / 1024)) |"
done
echo "| **total** | **$total** | | | | | |"
rm -rf "$out"
