"""The package's API: loading, rendering to numpy, developing, writing as `glint render` does."""

from __future__ import annotations

import subprocess
import sys
import threading

import numpy as np
import pytest
from conftest import SHOWCASE, cli_render, make_frames, same_files

import glint


def test_load_describes_the_scene():
    s = glint.load(SHOWCASE)
    assert s.file == str(SHOWCASE)
    assert [c.image_name for c in s.cameras] == ["showcase.png"] == s.image_names
    cam = s.cameras[0]
    assert (cam.index, cam.width, cam.height, cam.spp, cam.output) == (0, 640, 400, 1, "showcase.png")
    assert s.contents["lights"] == 2 and s.contents["materials"] >= 2
    assert s.expected_outputs("out") == ["out/showcase.png"]
    assert s.warnings == []
    assert s.build() > 0


def test_render_is_linear_float32_of_the_camera_size():
    a = glint.render(str(SHOWCASE))
    assert a.shape == (400, 640, 3) and a.dtype == np.float32
    assert a.max() > 0 and np.isfinite(a).all()
    # The same with the scene loaded once, by ImageName, and with a given thread count.
    s = glint.load(SHOWCASE)
    assert np.array_equal(glint.render(s, "showcase.png", threads=1), a)


def test_options_change_the_render_and_bad_ones_are_refused():
    s = glint.load(SHOWCASE)
    one = glint.render(s)
    four = glint.render(s, spp=4, sampler="jittered", filter="gaussian", seed=3)
    assert four.shape == one.shape and not np.array_equal(four, one)
    with pytest.raises(ValueError, match="sampler"):
        glint.render(s, sampler="nope")
    with pytest.raises(IndexError):
        glint.render(s, camera=1)
    with pytest.raises(KeyError):
        glint.render(s, camera="other.png")
    with pytest.raises(TypeError):
        glint.render(s, unheard=1)


def test_develop_clamps_and_truncates_like_the_png():
    a = np.array([[[-1.0, 0.99, 254.9], [1e9, np.nan, 17.5]]], dtype=np.float32)
    assert glint.develop(a).tolist() == [[[0, 0, 254], [255, 0, 17]]]
    assert glint.develop(a, quantize="round").tolist() == [[[0, 1, 255], [255, 0, 18]]]
    hdr = glint.develop(np.full((4, 4, 3), 0.5, dtype=np.float32), "photographic")
    assert hdr.dtype == np.uint8 and hdr.shape == (4, 4, 3)
    with pytest.raises(ValueError, match="tonemap"):
        glint.develop(a, "sepia")


def test_written_images_are_those_of_glint_render(tmp_path, glint_bin):
    frames = make_frames(tmp_path / "scenes", 2)
    cli_render(glint_bin, frames, tmp_path / "cli")
    for f in frames:
        s = glint.load(f)
        written = glint.write_images(s, 0, glint.render(s), tmp_path / "py")
        assert written == [str(tmp_path / "py" / s.cameras[0].output)]
    assert same_files(tmp_path / "py", tmp_path / "cli") == []


def test_render_images_writes_what_glint_render_does_without_numpy(tmp_path, glint_bin):
    frames = make_frames(tmp_path / "scenes", 2)
    cli_render(glint_bin, frames, tmp_path / "cli")
    # A fresh process, as a Ray worker is: rendering and writing frames never imports numpy.
    code = (
        "import sys, glint\n"
        "for f in sys.argv[2:]:\n"
        "    print(glint.render_images(glint.load(f, threads=1), sys.argv[1], threads=1))\n"
        "assert 'numpy' not in sys.modules, 'numpy was imported'\n"
    )
    run = subprocess.run([sys.executable, "-c", code, str(tmp_path / "py"), *map(str, frames)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert same_files(tmp_path / "py", tmp_path / "cli") == []
    # An output directory that cannot be made is the scene's error, and nothing is written.
    (tmp_path / "a-file").write_text("")
    with pytest.raises(glint.SceneError, match="cannot create the output directory"):
        glint.render_images(glint.load(frames[0]), tmp_path / "a-file" / "out")


def test_rendering_releases_the_gil():
    s = glint.load(SHOWCASE)
    s.build()
    t = threading.Thread(target=glint.render, args=(s,), kwargs={"spp": 16, "threads": 1})
    spins = 0
    t.start()
    while t.is_alive():
        spins += 1
    t.join()
    # Holding the GIL, the render would have kept this loop from running until it ended.
    assert spins > 1000
