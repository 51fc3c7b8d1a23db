#!/usr/bin/env python3
"""The format page's Photographic pipeline (../shared/FORMAT-HW4-6.md section 2.2) written again
in numpy, outside glint, to ask whether another log-average offset (the delta in
exp(mean(ln(delta + Y)))) or key would reproduce a reference PNG from its EXR: for each
REFERENCE (a path without extension: REFERENCE.exr and REFERENCE.png), the largest and mean
level difference at each offset and key asked. tests/tonemap.tsv quotes its output.

    target/raybench/venv/bin/python scripts/tonemap_offsets.py [--keys 0.18,0.21] \
        [--deltas 5e-7,6e-7,1e-6] [--burn 1] ../shared/scenes/hw6/reference/pathTracing/glass_russian ...

Reads images with Mitsuba 3's Bitmap (the venv of scripts/mitsuba_path.sh; set
DRJIT_LIBLLVM_PATH if the import asks for it).
"""

import argparse

import mitsuba as mi
import numpy as np


def develop(rgb, key, burn, delta, gamma=2.2):
    """Steps 1-6 of the page, in float64: luminance, log average, key scaling, Reinhard with
    L_white at the burn percentile, colour by ratio, clamp, power-law gamma, truncation."""
    y = 0.2126 * rgb[..., 0] + 0.7152 * rgb[..., 1] + 0.0722 * rgb[..., 2]
    scale = key / np.exp(np.mean(np.log(delta + y)))
    lum = scale * y
    if burn > 0:
        ordered = np.sort(y.ravel())
        white = scale * ordered[min(ordered.size - 1, int(ordered.size * (100 - burn) / 100))]
        out = lum * (1 + lum / white**2) / (1 + lum)
    else:
        out = lum / (1 + lum)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(y[..., None] > 0, out[..., None] * rgb / y[..., None], 0)
    return np.floor(255 * np.clip(c, 0, 1) ** (1 / gamma))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("references", nargs="+")
    ap.add_argument("--keys", default="0.18")
    ap.add_argument("--deltas", default="5e-7,6e-7,7e-7,1e-6")
    ap.add_argument("--burn", type=float, default=1.0)
    a = ap.parse_args()
    mi.set_variant("scalar_rgb")
    for ref in a.references:
        rgb = np.array(mi.Bitmap(ref + ".exr")).astype(np.float64)[..., :3]
        png = np.array(mi.Bitmap(ref + ".png")).astype(np.float64)[..., :3]
        black = np.mean(rgb.sum(axis=2) == 0)
        cells = []
        for key in map(float, a.keys.split(",")):
            for delta in map(float, a.deltas.split(",")):
                d = np.abs(develop(rgb, key, a.burn, delta) - png)
                cells.append(f"key {key:g} delta {delta:g}: max {d.max():.0f} mean {d.mean():.3f}")
        print(f"{ref} ({black:.0%} black)\n  " + "\n  ".join(cells))


if __name__ == "__main__":
    main()
