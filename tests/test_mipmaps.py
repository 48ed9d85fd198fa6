"""The CPU mip chain given to the GL level by level, against glGenerateMipmap's."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from phongview.gl.gpu import GL_SRGB8_ALPHA8
from phongview.gl.mipmaps import upload_mipmaps
from phongview.model.mipchain import mip_levels


def test_level_sizes_halve_down_to_one_texel():
    sizes = [level.shape[:2] for level in mip_levels(np.zeros((6, 17, 4), np.uint8))]
    assert sizes == [(3, 8), (1, 4), (1, 2), (1, 1)]


def test_levels_average_in_linear_light():
    checker = np.zeros((8, 8, 4), np.uint8)
    checker[::2, ::2] = checker[1::2, 1::2] = 255
    checker[..., 3] = 255
    first = mip_levels(checker)[0]
    # Half white in linear light is sRGB 188, not the 128 of averaging encoded values.
    assert np.all(first[..., :3] == 188) and np.all(first[..., 3] == 255)
    flat = np.full((4, 4, 4), 77, np.uint8)
    assert all(np.all(level == 77) for level in mip_levels(flat))


def read_level(ctx, texture, level: int, shape: tuple[int, ...]) -> np.ndarray:
    """A level as the GL holds it (moderngl reads only the levels it generated itself)."""
    get = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_int, ctypes.c_uint, ctypes.c_uint,
                           ctypes.c_void_p)(ctx.mglo._context.load("glGetTexImage"))
    out = np.zeros(shape, np.uint8)
    texture.use(0)
    get(0x0DE1, level, 0x1908, 0x1401, out.ctypes.data)  # GL_TEXTURE_2D, RGBA, UNSIGNED_BYTE
    return out


@pytest.mark.parametrize("size", [(64, 64), (100, 37)])
def test_uploaded_levels_match_the_gl_generated_ones(gl, size):
    image = np.random.default_rng(0).integers(0, 256, (size[1], size[0], 4), dtype=np.uint8)
    ctx = gl.ctx
    with ctx:
        ours = ctx.texture(size, 4, image, internal_format=GL_SRGB8_ALPHA8)
        assert upload_mipmaps(ctx, ours, image)
        theirs = ctx.texture(size, 4, image, internal_format=GL_SRGB8_ALPHA8)
        theirs.build_mipmaps()
        levels = mip_levels(image)
        for level, expected in enumerate(levels, start=1):
            a = read_level(ctx, ours, level, expected.shape)
            b = read_level(ctx, theirs, level, expected.shape)
            assert np.array_equal(a, expected)
            if all(s % (2 ** level) == 0 for s in size):  # the GL filters odd sizes its own way
                assert np.abs(a.astype(int) - b).max() <= 1, level
        ours.release()
        theirs.release()


def test_without_the_loader_nothing_is_uploaded(gl):
    """No GL loader, or one without glTexImage2D: False (the caller generates mipmaps)."""

    class NoLoader:
        mglo = object()

    class NullLoader:
        class mglo:  # noqa: N801 - stands in for moderngl's object
            class _context:  # noqa: N801
                @staticmethod
                def load(name: str) -> int:
                    return 0

    image = np.zeros((4, 4, 4), np.uint8)
    assert not upload_mipmaps(NoLoader(), None, image)
    assert not upload_mipmaps(NullLoader(), None, image)


def _reference_levels(image: np.ndarray) -> list[np.ndarray]:
    """The chain's definition in float64, written plainly: decode, 2x2 box (1x2 or 2x1 at a
    1-wide edge, an odd last row or column left out), encode each level."""
    from phongview.model.color import linear_to_srgb, srgb_to_linear

    linear = np.concatenate([srgb_to_linear(image[..., :3] / 255.0), image[..., 3:] / 255.0],
                            axis=2)
    levels = []
    while linear.shape[0] > 1 or linear.shape[1] > 1:
        h, w = linear.shape[:2]
        if h > 1:
            linear = (linear[0:h // 2 * 2:2] + linear[1:h // 2 * 2:2]) / 2
        if w > 1:
            linear = (linear[:, 0:w // 2 * 2:2] + linear[:, 1:w // 2 * 2:2]) / 2
        rgb = np.round(linear_to_srgb(linear[..., :3]) * 255)
        levels.append(np.concatenate([rgb, np.round(linear[..., 3:] * 255)], axis=2))
    return levels


@pytest.mark.parametrize("shape", [(1, 1), (1, 9), (7, 1), (2, 2), (3, 5), (6, 17), (64, 33)])
@pytest.mark.parametrize("alpha", ["opaque", "random"])
def test_levels_match_a_plain_float64_box_filter(shape, alpha):
    """Against an independent definition (not the code under test): within one 8-bit level
    (the chain rounds linear light to 16 bits), the same level sizes, odd and 1-wide ones
    included, with and without alpha."""
    rng = np.random.default_rng(sum(shape))
    image = rng.integers(0, 256, (*shape, 4), dtype=np.uint8)
    if alpha == "opaque":
        image[..., 3] = 255
    ours, reference = mip_levels(image), _reference_levels(image)
    assert [level.shape for level in ours] == [level.shape for level in reference]
    for level, expected in zip(ours, reference, strict=True):
        assert np.abs(level.astype(int) - expected).max() <= 1
