"""Mipmap levels of an sRGB texture (``phongview.model.mipchain``, on the CPU) given to the
GL level by level: glGenerateMipmap would do the same, but on llvmpipe its first call in a
process costs 80-100 ms (it builds the blitter's shaders) whatever the texture's size, about a
fifth of a one-shot render of the default scene.
"""

from __future__ import annotations

import ctypes
from typing import TYPE_CHECKING

import numpy as np

from phongview.gl.context import gl_function
from phongview.model.mipchain import mip_levels

if TYPE_CHECKING:
    import moderngl

GL_TEXTURE_2D = 0x0DE1
GL_SRGB8_ALPHA8 = 0x8C43
GL_RGBA = 0x1908
GL_UNSIGNED_BYTE = 0x1401

_TexImage2D = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_int, ctypes.c_int, ctypes.c_int,
                               ctypes.c_int, ctypes.c_int, ctypes.c_uint, ctypes.c_uint,
                               ctypes.c_void_p)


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
