"""glint: a ray tracer for the scene format of METU's CENG795 Advanced Ray Tracing course.

The Rust renderer's pipeline from Python: ``load`` a scene file (JSON or XML), ``render`` one of
its cameras into linear radiance (a float32 numpy array of shape (height, width, 3)),
``develop`` that into 8-bit levels, ``write_images`` as ``glint render`` writes them, or all of
that for every camera of a scene in one call (``render_images``). Renders
run without the GIL. Every scene problem is a ``SceneError`` with file, line, column and message.

``python -m glint.ray render SCENES... --output-dir DIR`` renders many frames on a Ray cluster
(see ``glint.ray``).
"""

from __future__ import annotations

import os
from typing import Optional, Union

from ._glint import Camera, Scene, SceneError, __version__, develop, load, render_images, split, write_images
from ._glint import render as _render

__all__ = ["Camera", "Scene", "SceneError", "__version__", "develop", "load", "render", "render_images", "split", "write_images"]


def render(
    scene: Union[Scene, str, "os.PathLike[str]"],
    camera: Union[int, str, None] = None,
    spp: Optional[int] = None,
    **options,
):
    """Renders one camera of a scene (a ``Scene`` or a path to load) into linear radiance.

    ``camera`` is an index or an ImageName (the first camera by default); ``spp`` replaces the
    camera's NumSamples. Options, as the ``glint render`` flags: ``seed``, ``sampler``
    (uniform, random, jittered, n-rooks, multi-jittered, sobol), ``filter`` (box, gaussian,
    tent, mitchell), ``renderer`` (whitted, path), ``cull_backfaces``, ``strict``, ``threads``
    (render threads, which also read and build the scene; default all cores) and ``region=(x0,
    y0, x1, y1)`` for a part of the image, bit for bit those pixels of the whole render. Returns
    a float32 array (height, width, 3).
    """
    if not isinstance(scene, Scene):
        scene = load(os.fspath(scene), threads=options.get("threads"))
    return _render(scene, camera, spp, **options)
