"""Type stubs of the package glint (the Rust renderer from Python)."""

import os
from typing import Any, Optional, Union

import numpy as np
import numpy.typing as npt

from ._glint import Camera as Camera
from ._glint import Scene as Scene
from ._glint import SceneError as SceneError
from ._glint import __version__ as __version__
from ._glint import develop as develop
from ._glint import load as load
from ._glint import render_images as render_images
from ._glint import split as split
from ._glint import write_images as write_images

def render(
    scene: Union[Scene, str, os.PathLike[str]],
    camera: Union[int, str, None] = None,
    spp: Optional[int] = None,
    **options: Any,
) -> npt.NDArray[np.float32]: ...
