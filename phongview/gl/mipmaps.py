"""Mipmap levels of an sRGB texture, filtered on the CPU and given to the GL level by level.

glGenerateMipmap would do the same, but on llvmpipe its first call in a process costs 80-100 ms
(it builds the blitter's shaders) whatever the texture's size, about a fifth of a one-shot
render of the default scene; the box filter below takes about 25 ms for 1024x1024.
Levels are averaged in linear light, as the GL does for sRGB textures.
"""

from __future__ import annotations

import ctypes
import functools
from typing import TYPE_CHECKING

import numpy as np

from phongview.gl.context import gl_function
from phongview.model.color import linear_to_srgb, srgb_to_linear

if TYPE_CHECKING:
    import moderngl

GL_TEXTURE_2D = 0x0DE1
GL_SRGB8_ALPHA8 = 0x8C43
GL_RGBA = 0x1908
GL_UNSIGNED_BYTE = 0x1401

_DECODE = srgb_to_linear(np.arange(256) / 255.0).astype(np.float32)  # 8-bit sRGB -> linear
_ENCODE_STEPS = 1 << 16  # linear quantised to 16 bits: at most 0.025 of a level off the curve

_TexImage2D = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_int, ctypes.c_int, ctypes.c_int,
                               ctypes.c_int, ctypes.c_int, ctypes.c_uint, ctypes.c_uint,
                               ctypes.c_void_p)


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


def upload_mipmaps(ctx: moderngl.Context, texture: moderngl.Texture, image: np.ndarray) -> bool:
    """Give ``texture`` (moderngl, SRGB8_ALPHA8, level 0 = ``image`` in GL row order) its
    levels 1.. . moderngl can only write levels that exist, so glTexImage2D is called through
    moderngl's own GL loader. False (nothing changed) where that loader is not there."""
    tex_image = gl_function(ctx, "glTexImage2D", _TexImage2D)
    if tex_image is None:
        return False
    texture.use(0)  # binds it to unit 0; the renderer binds before every draw anyway
    for level, data in enumerate(mip_levels(image), start=1):
        data = np.ascontiguousarray(data)
        tex_image(GL_TEXTURE_2D, level, GL_SRGB8_ALPHA8, data.shape[1], data.shape[0], 0,
                  GL_RGBA, GL_UNSIGNED_BYTE, data.ctypes.data)
    return bool(ctx.error == "GL_NO_ERROR")
