"""Files phongview writes for a user: images and scene files, each written atomically (a
complete file or none, see ``phongview.io.atomic``)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from phongview.io.atomic import write_atomic, write_atomic_with
from phongview.scene.data import Scene
from phongview.scene.file import scene_to_toml

#: zlib level for PNGs, by measurement on a 1080p RGBA render of the default scene (the frame:
#: 71 ms): level 1 takes 50 ms for 317 KiB, Pillow's default 6 takes 97 ms for 220 KiB,
#: 9 takes 449 ms. Level 1 keeps compression shorter than rendering.
PNG_COMPRESS_LEVEL = 1


def write_png(path: Path, rgba: np.ndarray) -> None:
    """Write an (H, W, 4) uint8 image as an RGBA PNG, atomically (what render() returns, as
    is: RGB would be 15% smaller and no faster to write)."""
    from PIL import Image

    image = Image.fromarray(np.ascontiguousarray(rgba), "RGBA")
    write_atomic_with(path, lambda f: image.save(f, format="PNG",
                                                 compress_level=PNG_COMPRESS_LEVEL))


def save_scene(scene: Scene, path: str | os.PathLike[str]) -> None:
    """Write ``scene`` to ``path`` atomically; its mesh path relative to the file's folder."""
    path = Path(path)
    write_atomic(path, scene_to_toml(scene, path.parent).encode("utf-8"))
