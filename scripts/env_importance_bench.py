#!/usr/bin/env python3
"""Environment-light sampling: error against samples per pixel, cosine against importance sampling.

A white-ish diffuse sphere fills a 64 x 64 view under a generated high-dynamic-range latlong map
(a dim blue sky, a dark ground and a small sun of radiance 2000, 2.4 degrees across, which gives
most of the light on the side of the sphere the camera sees). Each sampler renders the scene at 1 to 256 samples per pixel; the error is the relative
RMSE (RMS of the pixel differences over the mean of the reference) against a converged render
(importance sampling at REF_SPP, default 16384, another seed). Python 3 standard library only.

    scripts/env_importance_bench.py [GLINT] [REF_SPP]

Prints a Markdown table: spp N, the relative RMSE of each sampler at N, of cosine sampling at 4N,
and how many samples cosine sampling needs to reach importance sampling's error at N (from its
measured curve up to 16384 spp, interpolated in log-log; a bound when it does not get there).
"""
import math
import os
import struct
import subprocess
import sys
import tempfile

GLINT = sys.argv[1] if len(sys.argv) > 1 else "target/release/glint"
REF_SPP = int(sys.argv[2]) if len(sys.argv) > 2 else 16384
W, H = 256, 128
SPPS = [1, 2, 4, 8, 16, 32, 64, 128, 256]
# Cosine sampling also at 4x and up to 64x those counts.
COSINE_SPPS = SPPS + [512, 1024, 4096, 16384]


def write_map(path):
    """A latlong PFM (rows bottom to top): sky gradient, ground, a sun about 37 degrees up."""
    # Up, to the left and behind the camera: it lights most of the sphere the camera sees.
    sun = (-0.5, 0.6, 0.62)
    norm = math.sqrt(sum(c * c for c in sun))
    sun_dir = tuple(c / norm for c in sun)
    rows = []
    for y in range(H):
        row = []
        for x in range(W):
            u, v = (x + 0.5) / W, (y + 0.5) / H
            theta, phi = math.pi * v, math.pi * (2 * u - 1)
            d = (math.sin(theta) * math.sin(phi), math.cos(theta), -math.sin(theta) * math.cos(phi))
            cos_sun = sum(a * b for a, b in zip(d, sun_dir))
            if cos_sun > math.cos(math.radians(1.2)):
                c = (2000.0, 1900.0, 1700.0)
            elif d[1] > 0:
                c = (0.25 + 0.2 * d[1], 0.35 + 0.3 * d[1], 0.6 + 0.3 * d[1])
            else:
                c = (0.08, 0.06, 0.05)
            row.append(c)
        rows.append(row)
    with open(path, "wb") as f:
        f.write(f"PF\n{W} {H}\n-1.0\n".encode())
        for row in reversed(rows):
            for c in row:
                f.write(struct.pack("<3f", *c))


def read_pfm(path):
    with open(path, "rb") as f:
        data = f.read()
    parts = data.split(b"\n", 3)
    w, h = map(int, parts[1].split())
    scale = float(parts[2])
    fmt = "<" if scale < 0 else ">"
    vals = struct.unpack(f"{fmt}{w * h * 3}f", parts[3][: w * h * 12])
    return vals


def scene(path, sampler, image):
    text = f"""{{"Scene": {{
  "Cameras": {{"Camera": {{"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
     "NearPlane": "-0.2 0.2 -0.2 0.2", "NearDistance": "1", "ImageResolution": "64 64", "ImageName": "{image}"}}}},
  "Textures": {{"Images": {{"Image": {{"_id": "1", "_data": "sun.pfm"}}}}}},
  "Lights": {{"SphericalDirectionalLight": {{"_id": "1", "ImageId": "1", "Sampler": "{sampler}"}}}},
  "Materials": {{"Material": {{"_id": "1", "AmbientReflectance": "0 0 0", "DiffuseReflectance": "0.8 0.8 0.8",
     "SpecularReflectance": "0 0 0"}}}},
  "Objects": {{"Sphere": {{"_id": "1", "Material": "1", "Center": "1", "Radius": "1"}}}},
  "VertexData": {{"_data": "0 0 -3"}}
}}}}"""
    with open(path, "w") as f:
        f.write(text)


def render(scene_path, out_dir, spp, seed):
    subprocess.run([GLINT, "render", "--quiet", "--strict", "--spp", str(spp), "--seed", str(seed), "-o", out_dir,
                    scene_path], check=True)


def rel_rmse(a, ref):
    mse = sum((x - y) ** 2 for x, y in zip(a, ref)) / len(ref)
    return math.sqrt(mse) / (sum(ref) / len(ref))


def samples_for(error, curve):
    """The spp at which `curve` ([(spp, error)], falling) first reaches `error`, log-log
    interpolated; None when it does not within the counts measured."""
    for (s0, e0), (s1, e1) in zip(curve, curve[1:]):
        if e0 <= error:
            return s0
        if e1 <= error:
            t = (math.log(error) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(s0) + t * (math.log(s1) - math.log(s0)))
    return None


def main():
    with tempfile.TemporaryDirectory() as tmp:
        write_map(os.path.join(tmp, "sun.pfm"))
        for s in ("cosine", "importance"):
            scene(os.path.join(tmp, f"{s}.json"), s, f"{s}.pfm")
        render(os.path.join(tmp, "importance.json"), os.path.join(tmp, "ref"), REF_SPP, 1)
        ref = read_pfm(os.path.join(tmp, "ref", "importance.pfm"))
        errors = {}
        for s, spps in (("cosine", COSINE_SPPS), ("importance", SPPS)):
            for spp in spps:
                out = os.path.join(tmp, f"{s}{spp}")
                render(os.path.join(tmp, f"{s}.json"), out, spp, 0)
                errors[(s, spp)] = rel_rmse(read_pfm(os.path.join(out, f"{s}.pfm")), ref)
    cosine = [(spp, errors[("cosine", spp)]) for spp in COSINE_SPPS]
    print(f"reference: importance sampling at {REF_SPP} spp (seed 1); 64 x 64, every pixel on the sphere")
    print()
    print("| spp N | importance | cosine | cosine at 4N | cosine spp for importance's error at N |")
    print("|---:|---:|---:|---:|---:|")
    for spp in SPPS:
        ei = errors[("importance", spp)]
        need = samples_for(ei, cosine)
        need = f"{need:.0f} ({need / spp:.0f} N)" if need else f"> {COSINE_SPPS[-1]} (> {COSINE_SPPS[-1] // spp} N)"
        print(f"| {spp} | {ei:.4f} | {errors[('cosine', spp)]:.4f} | {errors[('cosine', 4 * spp)]:.4f} | {need} |")
    print()
    print("cosine at " + ", ".join(f"{spp}: {errors[('cosine', spp)]:.4f}" for spp in COSINE_SPPS[len(SPPS):]))


if __name__ == "__main__":
    main()
