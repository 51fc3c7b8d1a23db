"""The David scene of david_point.json in Mitsuba 3, for issue 5's side-by-side timing.

Same mesh (flat), camera (36.87 degree field of view: NearPlane -1 1 -1 1 at NearDistance 3),
800x800, 16 samples per pixel, box filter, one point light, one diffuse material, direct lighting
with one light sample per camera sample and no BSDF samples (what glint's Whitted integrator
does for this scene: one shadow ray per hit). Run as a whole process:
    python mitsuba_david.py [VARIANT] [OUT.png]     (VARIANT default llvm_ad_rgb)
Prints one JSON line with the variant and the seconds spent in import, load and render.
"""
import json
import math
import os
import sys
import time

t0 = time.perf_counter()
import mitsuba as mi  # noqa: E402

variant = sys.argv[1] if len(sys.argv) > 1 else "llvm_ad_rgb"
out = sys.argv[2] if len(sys.argv) > 2 else None
mi.set_variant(variant)
t1 = time.perf_counter()
here = os.path.dirname(os.path.abspath(__file__))
ply = os.path.join(here, "../../../shared/scenes/hw2/inputs/raven/light_around_david/david_ply/mesh_4.ply")
eye = [0.13, -5.5, 3.4]
scene = mi.load_dict({
    "type": "scene",
    "integrator": {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0, "hide_emitters": True},
    "sensor": {
        "type": "perspective",
        "fov": math.degrees(2 * math.atan(1 / 3)),
        "to_world": mi.ScalarTransform4f().look_at(origin=eye, target=[eye[0], eye[1] + 1, eye[2]], up=[0, 0, 1]),
        "film": {"type": "hdrfilm", "width": 800, "height": 800, "rfilter": {"type": "box"}, "pixel_format": "rgb"},
        "sampler": {"type": "independent", "sample_count": 16},
    },
    # The course's diffuse term is kd * I * cos / d^2 on a 0-255 scale; Mitsuba's is
    # (kd / pi) * I * cos / d^2 on a 0-1 scale: this intensity gives the same linear image.
    "light": {"type": "point", "position": [2, -4, 5], "intensity": {"type": "rgb", "value": [5000 * math.pi / 255] * 3}},
    "david": {
        "type": "ply",
        "filename": ply,
        "face_normals": True,
        "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.8, 0.8, 0.8]}},
    },
})
t2 = time.perf_counter()
img = mi.render(scene)
# Force evaluation (the llvm variants are lazy) before stopping the clock.
import drjit as dr  # noqa: E402
dr.eval(img)
arr = mi.TensorXf(img).numpy()
t3 = time.perf_counter()
if out:
    mi.util.write_bitmap(out, img)
print(json.dumps({"variant": variant, "import_s": round(t1 - t0, 3), "load_s": round(t2 - t1, 3),
                  "render_s": round(t3 - t2, 3), "total_s": round(t3 - t0, 3), "mean": float(arr.mean())}))
