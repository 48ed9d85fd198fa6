"""The mip chain of an sRGB texture on the CPU: each level the 2x2 box filter of the one
above in linear light, as the GL filters sRGB textures. The GL uploads these levels
(``phongview.gl.mipmaps``) and the reference samples them, so both minify from the same chain.

glGenerateMipmap would do the same, but on llvmpipe its first call in a process costs 80-100 ms
(it builds the blitter's shaders) whatever the texture's size.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import numpy as np

from phongview.model.color import linear_to_srgb, srgb_to_linear

if TYPE_CHECKING:
    from PIL.Image import Image

#: 8-bit sRGB -> linear, as Pillow's point table for an "L" band to an "F" one
_DECODE_LUT = [float(v) for v in srgb_to_linear(np.arange(256) / 255.0).astype(np.float32)]
_ENCODE_STEPS = 1 << 16  # linear quantised to 16 bits: at most 0.025 of a level off the curve

@functools.cache
def _encode_table() -> np.ndarray:
    steps = np.arange(_ENCODE_STEPS) / (_ENCODE_STEPS - 1)
    return np.round(linear_to_srgb(steps) * 255.0).astype(np.uint8)


def _encoded(linear: list[Image], alpha: Image | None) -> np.ndarray:
    """One level as 8-bit sRGB: three linear float bands (Pillow "F") and alpha (0-255, "F")
    or None for an opaque image. The bands need no clip to [0, 1] before the table: each
    texel is a mean of decoded texels, and a mean of values in [0, 1] stays there."""
    width, height = linear[0].size
    level = np.empty((height, width, 4), dtype=np.uint8)
    table = _encode_table()
    for channel, band in enumerate(linear):
        level[..., channel] = table[(np.asarray(band) * (_ENCODE_STEPS - 1) + 0.5)
                                    .astype(np.uint16)]
    level[..., 3] = 255 if alpha is None else np.round(np.asarray(alpha))
    return level


def mip_levels(image: np.ndarray) -> list[np.ndarray]:
    """Levels 1.. (down to 1x1) of an (H, W, 4) uint8 sRGB image (alpha linear), as uint8.

    Each level is the 2x2 box filter of the one above (1x2 or 2x1 at a 1-wide edge; an odd
    last row or column is left out, as the GL's level sizes are floor(size / 2)). Pillow's
    ``reduce`` filters float bands in C: 18 ms for 1024x1024, against 47 ms in numpy."""
    from PIL import Image

    height, width = image.shape[:2]
    if height == width == 1:
        return []
    bands = Image.fromarray(np.ascontiguousarray(image), "RGBA").split()
    linear = [band.point(_DECODE_LUT, "F") for band in bands[:3]]
    alpha = None if bands[3].getextrema() == (255, 255) else bands[3].convert("F")
    levels = []
    while width > 1 or height > 1:
        step = (2 if width > 1 else 1, 2 if height > 1 else 1)
        box = (0, 0, width // step[0] * step[0], height // step[1] * step[1])
        linear = [band.reduce(step, box) for band in linear]
        alpha = None if alpha is None else alpha.reduce(step, box)
        width, height = linear[0].size
        levels.append(_encoded(linear, alpha))
    return levels
