"""A frame split into regions is the whole render bit for bit: every sample depends only on the
scene, its pixel, its index and the seed (the samplers are deterministic per pixel), and each
pixel's sums are added in the same order however the frame is cut."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO, cli_render, have_ray, make_frames, same_files

import glint


@pytest.mark.parametrize("filter", ["box", "gaussian"])
@pytest.mark.parametrize("sampler", ["jittered", "sobol", "random"])
def test_regions_put_together_are_the_whole_render(tmp_path, sampler, filter):
    s = glint.load(make_frames(tmp_path, 1, size="200 120")[0])
    opts = dict(spp=4, sampler=sampler, filter=filter, seed=7)
    whole = glint.render(s, **opts)
    h, w, _ = whole.shape
    # The library's split on tile boundaries, and cuts through tiles at odd places.
    cuts = glint.split(w, h, 16) + [(0, 0, 111, 17), (111, 0, 200, 17), (0, 17, 200, 120)]
    for regions in (cuts[:16], cuts[16:]):
        joined = np.full_like(whole, np.nan)
        for x0, y0, x1, y1 in regions:
            joined[y0:y1, x0:x1] = glint.render(s, region=(x0, y0, x1, y1), threads=1, **opts)
        assert np.array_equal(joined.view(np.uint32), whole.view(np.uint32))


def test_glint_ray_tiles_are_byte_identical_to_glint_render(tmp_path, glint_bin):
    why = have_ray()
    if why:
        pytest.skip(why)
    frames = make_frames(tmp_path / "scenes", 2, size="200 120", spp=2)
    # The first frame has a second camera: a frame's cameras are tiled and put together apart.
    scene = json.loads(frames[0].read_text())
    cam = scene["Scene"]["Cameras"]["Camera"]
    other = dict(cam, _id="2", Position="1 3 6", ImageName="frame_000_b.png", ImageResolution="90 70")
    scene["Scene"]["Cameras"]["Camera"] = [cam, other]
    frames[0].write_text(json.dumps(scene))
    cli_render(glint_bin, frames, tmp_path / "cli")
    assert len(list((tmp_path / "cli").iterdir())) == 3
    cmd = [sys.executable, "-m", "glint.ray", "render", *map(str, frames), "--output-dir", str(tmp_path / "ray"),
           "--tiles", "16", "--num-cpus", "2", "--report", str(tmp_path / "report.json"), "-q"]
    subprocess.run(cmd, check=True, cwd=REPO, timeout=300)
    assert same_files(tmp_path / "ray", tmp_path / "cli") == []
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["rendered"] == 2 and report["failed"] == 0
    assert len(report["tasks"]) == 2 * 16 + 9  # 90 x 70 has only 3 x 3 tiles to split
    # Each worker read each frame's scene file once, for all the tiles it rendered of it.
    assert all(len(t["scenes"]) == 1 for t in report["tasks"])
    loads = [(t["scenes"][0], t["result"]["pid"]) for t in report["tasks"] if t["result"]["loaded"]]
    workers = {(t["scenes"][0], t["result"]["pid"]) for t in report["tasks"]}
    assert sorted(loads) == sorted(workers)
