"""What runs on the Ray workers of ``glint.ray``: one task renders a batch of frames, one after
the other (every camera of each scene file, written into the output directory atomically by the
library), or one tile (a region of one camera, returned to the driver as a float32 array).

A worker reads each scene file once: the scene it last loaded is kept (so the tiles of one frame
build it once per worker), and meshes and textures stay in the library's per-process cache.
Every attempt of a task first says so to the ledger (``glint._ledger``), so that the driver can
tell which tasks Ray retried after a worker died. Frames are rendered and written by the
library in one call (``glint.render_images``), on the task's threads only, so a worker that
renders frames never imports numpy (a tenth of a second at its start).
"""

from __future__ import annotations

import os
import socket
import time
from collections import OrderedDict

import ray

import glint

# The scenes this worker loaded last, by path and modification time.
_SCENES: "OrderedDict[tuple[str, int], glint.Scene]" = OrderedDict()
_KEEP = 2


def scene(path: str, threads: int) -> tuple[glint.Scene, bool]:
    """The scene file at ``path``, loaded (with ``threads`` threads) once per worker (until two
    others were loaded since), and whether this call loaded it."""
    key = (path, os.stat(path).st_mtime_ns)
    s = _SCENES.get(key)
    loaded = s is None
    if s is None:
        s = glint.load(path, threads=threads)
        _SCENES[key] = s
        while len(_SCENES) > _KEEP:
            _SCENES.popitem(last=False)
    _SCENES.move_to_end(key)
    return s, loaded


def forget_scenes() -> None:
    """Drops the scenes kept here (a kept worker starting on another command's work)."""
    _SCENES.clear()


def error_record(e: glint.SceneError) -> dict:
    """A scene error as the report writes it."""
    return {"file": e.file, "line": e.line, "column": e.column, "path": e.path, "message": e.message, "text": str(e)}


def _started(ledger, task: int, key: str, title: str) -> dict:
    """Tells the ledger that an attempt of task ``task`` (``key``) starts here, then names the
    process after its work (``_title``); what the result says of where it ran."""
    where = {"pid": os.getpid(), "host": socket.gethostname()}
    ledger.started(task, key, where["pid"], where["host"])
    _title(title)
    return where


def _title(title: str) -> None:
    """Names the process after what it does now (``ray::render_frame windmill_003.json`` in ps;
    Ray names it back when the task ends)."""
    try:
        ray._raylet.setproctitle(title)  # Ray's own (private) call for the titles it sets
    except Exception:  # a cosmetic name: nothing depends on it but people watching ps
        pass


def render_frames(ledger, task: int, key: str, paths: list[str], output_dir: str, threads: int) -> dict:
    """Renders the scene files ``paths`` in turn, each one's cameras all before any of its images
    is written (as glint render does: a scene writes all its images or none), into
    ``output_dir``; one result per frame, in order."""
    where = _started(ledger, task, key, f"ray::render_frame {os.path.basename(paths[0])}")
    start = time.perf_counter()
    frames = []
    for i, path in enumerate(paths):
        if i:
            _title(f"ray::render_frame {os.path.basename(path)}")
        t = time.perf_counter()
        try:
            s, loaded = scene(path, threads)
            written = glint.render_images(s, output_dir, threads=threads)
        except glint.SceneError as e:
            frames.append({"scene": path, "ok": False, "error": error_record(e), "seconds": time.perf_counter() - t})
            continue
        frames.append({"scene": path, "ok": True, "outputs": written, "seconds": time.perf_counter() - t, "loaded": loaded})
    return {"key": key, "frames": frames, "seconds": time.perf_counter() - start, **where}


def render_tile(ledger, task: int, key: str, path: str, camera: int, region: tuple, threads: int) -> dict:
    """Renders ``region`` (x0, y0, x1, y1) of camera ``camera`` of the scene file ``path``."""
    where = _started(ledger, task, key, f"ray::render_tile {os.path.basename(path)} camera {camera} {tuple(region)}")
    t = time.perf_counter()
    try:
        s, where["loaded"] = scene(path, threads)
        film = glint.render(s, camera, threads=threads, region=tuple(region))
    except glint.SceneError as e:
        return {"key": key, "ok": False, "error": error_record(e), "seconds": time.perf_counter() - t, **where}
    return {"key": key, "ok": True, "film": film, "seconds": time.perf_counter() - t, **where}
