"""Type stubs of glint._glint, the compiled half of the package (see glint/__init__.py)."""

import os
from typing import Any, Optional, Union

import numpy as np
import numpy.typing as npt

__version__: str

class SceneError(Exception):
    """A scene could not be loaded, built or rendered (the CLI's located diagnostics)."""

    file: str
    line: Optional[int]
    column: Optional[int]
    path: str
    message: str
    errors: list[dict[str, Any]]
    warnings: list[dict[str, Any]]

class Camera:
    index: int
    image_name: str
    output: Optional[str]
    width: int
    height: int
    spp: int

class Scene:
    @property
    def file(self) -> str: ...
    @property
    def cameras(self) -> list[Camera]: ...
    @property
    def image_names(self) -> list[str]: ...
    @property
    def outputs(self) -> list[Optional[str]]: ...
    @property
    def contents(self) -> dict[str, int]: ...
    @property
    def warnings(self) -> list[dict[str, Any]]: ...
    def expected_outputs(self, output_dir: Union[str, os.PathLike[str], None] = None) -> list[str]: ...
    def build(self) -> int: ...

def load(
    path: Union[str, os.PathLike[str]],
    *,
    strict: bool = False,
    aperture: Optional[str] = None,
    threads: Optional[int] = None,
) -> Scene: ...
def render(
    scene: Scene,
    camera: Union[int, str, None] = None,
    spp: Optional[int] = None,
    *,
    seed: Optional[int] = None,
    sampler: Optional[str] = None,
    filter: Optional[str] = None,
    renderer: Optional[str] = None,
    cull_backfaces: bool = False,
    strict: bool = False,
    threads: Optional[int] = None,
    region: Optional[tuple[int, int, int, int]] = None,
) -> npt.NDArray[np.float32]: ...
def develop(
    array: npt.NDArray[np.float32],
    tonemap: str = "clamp",
    quantize: str = "truncate",
    *,
    key: float = 0.18,
    burn: float = 1.0,
    saturation: float = 1.0,
    gamma: float = 2.2,
) -> npt.NDArray[np.uint8]: ...
def write_images(
    scene: Scene,
    camera: Union[int, str],
    film: npt.NDArray[np.float32],
    output_dir: Union[str, os.PathLike[str]],
    *,
    quantize: str = "truncate",
) -> list[str]: ...
def render_images(
    scene: Scene, output_dir: Union[str, os.PathLike[str]], *, threads: Optional[int] = None
) -> list[str]: ...
def split(width: int, height: int, n: int) -> list[tuple[int, int, int, int]]: ...
def remove_stale_temp_files(dir: Union[str, os.PathLike[str]]) -> list[str]: ...
def clear_cache() -> None: ...
