"""The mip chain of an sRGB texture on the CPU: each level the 2x2 box filter of the one
above in linear light, as the GL filters sRGB textures. The GL uploads these levels
(``phongview.gl.mipmaps``) and the reference samples them, so both minify from the same chain.

glGenerateMipmap would do the same, but on llvmpipe its first call in a process costs 80-100 ms
(it builds the blitter's shaders) whatever the texture's size; this takes about 25 ms for
1024x1024.
"""

from __future__ import annotations

import functools

import numpy as np

from phongview.model.color import linear_to_srgb, srgb_to_linear

_DECODE = srgb_to_linear(np.arange(256) / 255.0).astype(np.float32)  # 8-bit sRGB -> linear
_ENCODE_STEPS = 1 << 16  # linear quantised to 16 bits: at most 0.025 of a level off the curve

@functools.cache
def _encode_table() -> np.ndarray:
    steps = np.arange(_ENCODE_STEPS) / (_ENCODE_STEPS - 1)
    return np.round(linear_to_srgb(steps) * 255.0).astype(np.uint8)


def _encode(linear: np.ndarray) -> np.ndarray:
    """Linear [0, 1] float32 -> 8-bit sRGB through a table (a tenth of the cost of pow)."""
    index = (np.clip(linear, 0.0, 1.0) * (_ENCODE_STEPS - 1) + 0.5).astype(np.uint16)
    return np.asarray(_encode_table()[index])


def _halve(linear: np.ndarray) -> np.ndarray:
    """The next level: each texel the mean of a 2x2 block (1x2 or 2x1 at a 1-wide edge; an
    odd last row or column is left out, as the GL's level sizes are floor(size / 2))."""
    h, w = linear.shape[:2]
    if h > 1:
        linear = linear[:h // 2 * 2]
        linear = (linear[0::2] + linear[1::2]) * 0.5
    if w > 1:
        linear = linear[:, :w // 2 * 2]
        linear = (linear[:, 0::2] + linear[:, 1::2]) * 0.5
    return linear


def _first_level(image: np.ndarray) -> np.ndarray:
    """Level 1 in linear light, straight from the 8-bit image: four table look-ups per texel
    of level 1 instead of decoding all of level 0 first (a third of the time)."""
    h, w = image.shape[:2]
    if h < 2 or w < 2:
        linear = _DECODE[image]
        linear[..., 3] = image[..., 3] / np.float32(255.0)
        return _halve(linear)
    even = image[:h // 2 * 2, :w // 2 * 2]
    quarters = [even[dy::2, dx::2] for dy in (0, 1) for dx in (0, 1)]
    linear = sum(_DECODE[q] for q in quarters) * np.float32(0.25)
    linear[..., 3] = sum(q[..., 3].astype(np.float32) for q in quarters) * np.float32(0.25 / 255)
    return np.asarray(linear)


def _encoded(linear: np.ndarray) -> np.ndarray:
    level = np.empty(linear.shape, dtype=np.uint8)
    level[..., :3] = _encode(linear[..., :3])
    level[..., 3] = np.round(linear[..., 3] * 255.0)
    return level


def mip_levels(image: np.ndarray) -> list[np.ndarray]:
    """Levels 1.. (down to 1x1) of an (H, W, 4) uint8 sRGB image (alpha linear), as uint8."""
    if image.shape[0] == image.shape[1] == 1:
        return []
    linear = _first_level(image)
    levels = [_encoded(linear)]
    while linear.shape[0] > 1 or linear.shape[1] > 1:
        linear = _halve(linear)
        levels.append(_encoded(linear))
    return levels
