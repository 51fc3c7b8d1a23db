"""Shared fixtures of the package's tests: the repository, the `glint` binary the package's
images are compared with, and small animations made from examples/showcase.json."""

from __future__ import annotations

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SHOWCASE = REPO / "examples" / "showcase.json"
SHARED_SCENES = REPO.parent / "shared" / "scenes"


@pytest.fixture(scope="session")
def glint_bin() -> pathlib.Path:
    """The `glint` command line: $GLINT_BIN, else the newest of target/{release,debug}/glint."""
    if os.environ.get("GLINT_BIN"):
        return pathlib.Path(os.environ["GLINT_BIN"])
    found = [p for p in (REPO / "target" / "release" / "glint", REPO / "target" / "debug" / "glint") if p.exists()]
    if not found:
        pytest.skip("no glint binary: build it with `cargo build` (or set GLINT_BIN) to compare with `glint render`")
    return max(found, key=lambda p: p.stat().st_mtime)


def cli_render(glint_bin: pathlib.Path, scenes, out: pathlib.Path) -> None:
    """Renders `scenes` with `glint render` into `out`."""
    subprocess.run([str(glint_bin), "render", *map(str, scenes), "--output-dir", str(out), "-q"], check=True)


def make_frames(dir: pathlib.Path, n: int, size: str = "96 60", spp: int = 1) -> list[pathlib.Path]:
    """`n` frames of the showcase scene, the camera moving from frame to frame."""
    text = SHOWCASE.read_text()
    dir.mkdir(parents=True, exist_ok=True)
    frames = []
    for i in range(n):
        t = (text.replace('"Position": "0 2.2 7.5"', f'"Position": "{-2 + 4 * i / max(n - 1, 1):.4f} 2.2 7.5"')
             .replace('"ImageResolution": "640 400"', f'"ImageResolution": "{size}", "NumSamples": "{spp}"')
             .replace('"ImageName": "showcase.png"', f'"ImageName": "frame_{i:03d}.png"'))
        f = dir / f"frame_{i:03d}.json"
        f.write_text(t)
        frames.append(f)
    return frames


def same_files(a: pathlib.Path, b: pathlib.Path) -> list[str]:
    """The names of the files of `b` that are missing from `a` or differ from it."""
    differ = lambda p: not (a / p.name).is_file() or (a / p.name).read_bytes() != p.read_bytes()  # noqa: E731
    return [p.name for p in sorted(b.iterdir()) if differ(p)]


def have_ray() -> str:
    """Why Ray cannot be used here, or '' when it can."""
    try:
        import ray  # noqa: F401
    except Exception as e:  # pragma: no cover - depends on the machine
        return f"ray is not installed ({e}); the glint.ray tests need `pip install ray`"
    return ""
