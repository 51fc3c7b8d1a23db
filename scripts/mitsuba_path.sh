#!/usr/bin/env bash
# glint's path tracer against Mitsuba 3 on two course scenes exported by `glint export --to
# mitsuba`: the hw6 Cornell box (cornellbox_jaroslav_path_diffuse, glint with NextEventEstimation
# ImportanceSampling) and veach-ajar's path-traced camera (its own RendererParams, which are
# those two as well).
#
# 1. Equal samples: whole-process wall time of each, RUNS runs alternating, best of each.
# 2. Equal time: glint at the sample count that fits Mitsuba's best time: glint's time is fitted
#    as a fixed part plus a part per sample from its runs at the full and at half the samples
#    (best of RUNS each), since scaling the equal-sample time alone counts glint's fixed cost
#    (reading, building) once per sample and so gives glint less time than Mitsuba; the fit is
#    then checked, best of RUNS, one sample more or less at a time, to the most samples whose
#    best time is within Mitsuba's;
#    then each image's error (relative RMSE, mean luminance ratio, block PSNR: `glint compare`)
#    against its own renderer's converged render (REF_X times the samples), and the two
#    converged renders against each other (how far the export is from glint's scene: see the
#    export's warnings). One image's relative RMSE is decided by its few brightest outliers, so
#    each renderer also renders SEEDS more images at its equal-time count (seeds 1..SEEDS; the
#    converged renders are seed 0), and a second table gives their MSE of the RGB mean per pixel
#    and the same without the largest 0.1% of squared errors (median and range over the seeds),
#    each less the share its converged render's own noise adds (times REF / (REF + spp)), and
#    the MSE relative to the converged render's mean squared, since the two scenes need not be
#    equally bright (an export leaves out what Mitsuba cannot express).
# Every image is kept (EXR) under OUT (default target/mitsuba_path).
#   scripts/mitsuba_path.sh [RUNS] [CORNELL_SPP] [VEACH_SPP]      (defaults: 3, 64, 16)
# Env: VARIANT (default: llvm_ad_rgb when it renders here, else scalar_rgb), REF_X (default 16),
#      EQUAL_TIME=0 (stop after the equal-sample times), GLINT_PARAMS (glint's RendererParams,
#      default "NextEventEstimation ImportanceSampling MIS": Mitsuba's path integrator always
#      weighs light and BSDF samples by MIS, the power heuristic; add SampleOneLight for
#      Mitsuba's estimator exactly, one emitter sampled per vertex: glint's default samples every
#      light, which gave the lower error at equal time in BENCH.md),
#      SEEDS (default 4; 0 skips the second table),
#      WORKDIR (the venv's parent, default target/raybench), SCENES (default ../shared/scenes).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
spp_cb=${2:-64}
spp_va=${3:-16}
ref_x=${REF_X:-16}
seeds=${SEEDS:-4}
GLINT_PARAMS=${GLINT_PARAMS:-NextEventEstimation ImportanceSampling MIS}
W=${WORKDIR:-target/raybench}
S=${SCENES:-../shared/scenes}
OUT=${OUT:-target/mitsuba_path}
PY=$W/venv/bin/python
[ -x "$PY" ] || python3 -m venv "$W/venv"
"$PY" -c "import mitsuba" 2>/dev/null || "$W/venv/bin/pip" install -q mitsuba numpy
MI=$W/venv/bin/mitsuba
# llvm_ad_rgb needs an LLVM newer than Debian 12's default 15 (../shared/bench/README.md).
if [ -z "${DRJIT_LIBLLVM_PATH:-}" ]; then
    for v in 20 19 18 17 16; do
        f=/usr/lib/x86_64-linux-gnu/libLLVM-$v.so
        if [ -e "$f" ]; then export DRJIT_LIBLLVM_PATH=$f; break; fi
    done
fi
cargo build -q --release
G=./target/release/glint
mkdir -p "$OUT"
rm -rf "$OUT/export" "$OUT/veach"
# veach-ajar without its first (ray-traced) camera, so that glint renders only the path-traced
# one; its meshes and textures are found through links.
mkdir -p "$OUT/veach"
for d in models textures; do ln -s "$(realpath "$S/hw6/inputs/veach-ajar/$d")" "$OUT/veach/$d"; done
"$PY" - "$S/hw6/inputs/veach-ajar/scene.xml" "$OUT/veach/veach_ajar_path.xml" <<'PYEOF'
import re, sys
text = open(sys.argv[1]).read()
text, n = re.subn(r'<Camera id="1".*?</Camera>\s*', '', text, count=1, flags=re.S)
assert n == 1, "veach-ajar's first camera not found"
open(sys.argv[2], 'w').write(text)
PYEOF
cb=$S/hw6/inputs/pathTracing/cornellbox_jaroslav_path_diffuse.xml
va=$OUT/veach/veach_ajar_path.xml
$G export --to mitsuba "$cb" "$va" -o "$OUT/export" 2>"$OUT/export_warnings.txt" >/dev/null
echo "export warnings: $(wc -l <"$OUT/export_warnings.txt") (in $OUT/export_warnings.txt)" >&2
variant=${VARIANT:-}
if [ -z "$variant" ]; then
    if "$MI" -m llvm_ad_rgb -D spp=1 -o "$OUT/probe.exr" "$OUT/export/cornellbox_jaroslav_path_diffuse/scene.xml" >/dev/null 2>&1; then
        variant=llvm_ad_rgb
    else
        variant=scalar_rgb
    fi
fi
[ "$variant" = llvm_ad_rgb ] || echo "note: llvm_ad_rgb did not render here; it needs an LLVM newer than 15 (apt-get install libllvm19, or DRJIT_LIBLLVM_PATH)" >&2
echo "mitsuba variant: $variant; DRJIT_LIBLLVM_PATH=${DRJIT_LIBLLVM_PATH:-}; uptime: $(uptime)" >&2

# name glint-scene glint-image mitsuba-xml spp
scenes=("cornell $cb diffuse.exr $OUT/export/cornellbox_jaroslav_path_diffuse/scene.xml $spp_cb"
        "veach $va VeachAjar_path.exr $OUT/export/veach_ajar_path/scene.xml $spp_va")
glint_render() { # scene image spp out.exr
    local d; d=$(mktemp -d)
    /usr/bin/time -f "%e" -o "$d/t" $G render --quiet --renderer-params "$GLINT_PARAMS" \
        --spp "$3" -o "$d" "$1" 2>/dev/null
    mv "$d/$2" "$4"; cat "$d/t"; rm -rf "$d"
}
# Mitsuba's converged render, kept between runs, is named after the exported scene it rendered
# (its XML and texture files), so that a changed export is rendered again.
mitsuba_ref() { # name spp xml
    local key
    key=$(cat "$3" "$(dirname "$3")"/textures/* 2>/dev/null | md5sum | cut -c1-8)
    echo "$OUT/$1_mitsuba_ref_$2spp_$key.exr"
}
mitsuba_render() { # xml spp out.exr
    local d; d=$(mktemp -d)
    /usr/bin/time -f "%e" -o "$d/t" "$MI" -m "$variant" -D spp="$2" -o "$3" "$1" >/dev/null 2>&1
    cat "$d/t"; rm -rf "$d"
}
# A row of the seeds' table: name renderer spp reference reference-spp images...
mse_row() {
    "$PY" - "$@" <<'PYEOF'
import sys
import numpy as np
import mitsuba as mi
mi.set_variant("scalar_rgb")
name, who, spp, ref, ref_spp, *imgs = sys.argv[1:]
load = lambda p: np.array(mi.Bitmap(p), dtype=np.float64)[..., :3].mean(axis=2)
r = load(ref)
# The reference's own noise adds spp / ref_spp of the image's to the measured error.
keep = float(ref_spp) / (float(ref_spp) + float(spp))
full, trimmed = [], []
for p in imgs:
    e = np.sort(((load(p) - r) ** 2).ravel())
    full.append(e.mean() * keep)
    trimmed.append(e[: int(len(e) * 0.999)].mean() * keep)
fmt = lambda v: f"{np.median(v):.4f} ({min(v):.4f}-{max(v):.4f})"
relative = [v / r.mean() ** 2 for v in full]
print(f"| {name} | {who} | {spp} | {fmt(full)} | {fmt(trimmed)} | {fmt(relative)} | {r.mean():.4f} |")
PYEOF
}
seedrows=()
all=$OUT/times.txt
: >"$all"
for _ in $(seq "$runs"); do
    for s in "${scenes[@]}"; do
        read -r name gscene gimage mxml spp <<<"$s"
        echo "$name glint $spp $(glint_render "$gscene" "$gimage" "$spp" "$OUT/${name}_glint_${spp}spp.exr")" >>"$all"
        echo "$name mitsuba-$variant $spp $(mitsuba_render "$mxml" "$spp" "$OUT/${name}_mitsuba_${spp}spp.exr")" >>"$all"
    done
done
best() { awk -v n="$1" -v r="$2" '$1 == n && $2 == r {print $4}' "$all" | sort -n | head -1; }
echo "## equal samples (whole-process wall s, best of $runs; uptime: $(uptime | sed 's/.*load/load/'))"
echo "| scene | spp | glint s | mitsuba $variant s | glint / mitsuba |"
echo "|---|---|---|---|---|"
declare -A tg tm
for s in "${scenes[@]}"; do
    read -r name _ _ _ spp <<<"$s"
    tg[$name]=$(best "$name" glint); tm[$name]=$(best "$name" "mitsuba-$variant")
    echo "| $name | $spp | ${tg[$name]} | ${tm[$name]} | $(awk -v a="${tg[$name]}" -v b="${tm[$name]}" 'BEGIN{printf "%.2f", a/b}') |"
done
[ "${EQUAL_TIME:-1}" = 0 ] && exit 0
echo
echo "## equal time (glint at the most spp whose best time fits Mitsuba's best); error against each renderer's own converged render ($ref_x x spp)"
echo "| scene | renderer | spp | wall s | rel. RMSE | mean lum. ratio | 16x16 block PSNR dB |"
echo "|---|---|---|---|---|---|---|"
for s in "${scenes[@]}"; do
    read -r name gscene gimage mxml spp <<<"$s"
    ref=$((spp * ref_x))
    # glint's converged render, kept between runs, is named after the RendererParams it used.
    gref=$OUT/${name}_glint_ref_${ref}spp_${GLINT_PARAMS// /-}.exr
    [ -e "$gref" ] || glint_render "$gscene" "$gimage" "$ref" "$gref" >/dev/null
    mref=$(mitsuba_ref "$name" "$ref" "$mxml")
    [ -e "$mref" ] || mitsuba_render "$mxml" "$ref" "$mref" >/dev/null
    half=$((spp / 2))
    if [ "$half" -ge 1 ]; then
        th=$(for _ in $(seq "$runs"); do glint_render "$gscene" "$gimage" "$half" "$OUT/${name}_glint_${half}spp.exr"; done | sort -n | head -1)
        # t(n) = fixed + per * n through (half, th) and (spp, tg); the most samples within Mitsuba's time.
        gspp=$(awk -v n="$spp" -v h="$half" -v th="$th" -v tf="${tg[$name]}" -v tm="${tm[$name]}" 'BEGIN{
            per = (tf - th) / (n - h); fixed = tf - per * n
            v = per > 0 ? int((tm - fixed) / per) : int(n * tm / tf); print (v < 1 ? 1 : v)}')
        echo "($name: glint ${half} spp ${th} s and ${spp} spp ${tg[$name]} s, so ${gspp} spp fit Mitsuba's ${tm[$name]} s)" >&2
    else
        gspp=$(awk -v n="$spp" -v a="${tg[$name]}" -v b="${tm[$name]}" 'BEGIN{v = int(n * b / a); print (v < 1 ? 1 : v)}')
    fi
    # The fit is a guess (one slow run of either count moves it): check it, best of RUNS at each
    # count as Mitsuba's time is, and step to the most samples whose best time fits Mitsuba's.
    best_at() { for _ in $(seq "$runs"); do glint_render "$gscene" "$gimage" "$1" "$OUT/${name}_glint_${1}spp_eqtime.exr"; done | sort -n | head -1; }
    le() { awk -v a="$1" -v b="$2" 'BEGIN{exit !(a <= b)}'; }
    t=$(best_at "$gspp")
    if le "$t" "${tm[$name]}"; then
        while next=$(best_at $((gspp + 1))) && le "$next" "${tm[$name]}"; do gspp=$((gspp + 1)); t=$next; done
    else
        while [ "$gspp" -gt 1 ] && ! le "$t" "${tm[$name]}"; do gspp=$((gspp - 1)); t=$(best_at "$gspp"); done
    fi
    echo "($name: checked, best of $runs: glint ${gspp} spp ${t} s against Mitsuba's ${tm[$name]} s)" >&2
    glint_render "$gscene" "$gimage" "$gspp" "$OUT/${name}_glint_${gspp}spp_eqtime.exr" >/dev/null
    for r in "glint $gspp $t $OUT/${name}_glint_${gspp}spp_eqtime.exr $gref" \
             "mitsuba-$variant $spp ${tm[$name]} $OUT/${name}_mitsuba_${spp}spp.exr $mref"; do
        read -r who n wall img refimg <<<"$r"
        c=$($G compare "$img" "$refimg" 2>&1 || true)
        rmse=$(grep -oiE 'relative RMSE[^0-9]*[0-9.e+-]+' <<<"$c" | grep -oE '[0-9.e+-]+$' || echo "?")
        lum=$(grep -oiE 'luminance ratio[^0-9]*[0-9.e+-]+' <<<"$c" | grep -oE '[0-9.e+-]+$' || echo "?")
        psnr=$(grep -oE '[0-9.]+ dB \(16x16\)' <<<"$c" | grep -oE '^[0-9.]+' || echo "?")
        echo "| $name | $who | $n | $wall | $rmse | $lum | $psnr |"
        echo "$c" >"$img.compare.txt"
    done
    $G compare "$gref" "$mref" >"$OUT/${name}_refs.compare.txt" 2>&1 || true
    [ "$seeds" -gt 0 ] || continue
    # The export with its sampler's seed as a parameter.
    sx=${mxml%.xml}_seed.xml
    sed -e 's|<default name="spp" value="[0-9]*"/>|&\n    <default name="seed" value="0"/>|' \
        -e 's|<integer name="sample_count" value="$spp"/>|&\n            <integer name="seed" value="$seed"/>|' "$mxml" >"$sx"
    grep -q 'name="seed" value="$seed"' "$sx" || { echo "cannot add a seed to $mxml" >&2; exit 1; }
    gimgs=() mimgs=()
    for k in $(seq "$seeds"); do
        d=$(mktemp -d)
        $G render --quiet --seed "$k" --renderer-params "$GLINT_PARAMS" --spp "$gspp" -o "$d" "$gscene" 2>/dev/null
        mv "$d/$gimage" "$OUT/${name}_glint_${gspp}spp_seed$k.exr"; rm -rf "$d"
        gimgs+=("$OUT/${name}_glint_${gspp}spp_seed$k.exr")
        "$MI" -m "$variant" -D spp="$spp" -D seed="$k" -o "$OUT/${name}_mitsuba_${spp}spp_seed$k.exr" "$sx" >/dev/null 2>&1
        mimgs+=("$OUT/${name}_mitsuba_${spp}spp_seed$k.exr")
    done
    seedrows+=("$(mse_row "$name" glint "$gspp" "$gref" "$ref" "${gimgs[@]}")")
    seedrows+=("$(mse_row "$name" "mitsuba-$variant" "$spp" "$mref" "$ref" "${mimgs[@]}")")
done
if [ "${#seedrows[@]}" -gt 0 ]; then
    echo
    echo "## equal time over $seeds seeds: MSE of the RGB mean per pixel against the renderer's own converged render, less that render's noise"
    echo "| scene | renderer | spp | MSE median (range) | without the largest 0.1%: median (range) | MSE / mean^2 of the converged render: median (range) | that mean |"
    echo "|---|---|---|---|---|---|---|"
    printf '%s\n' "${seedrows[@]}"
fi
echo
echo "converged glint against converged Mitsuba (the export's fidelity): $OUT/*_refs.compare.txt; all times: $all"
