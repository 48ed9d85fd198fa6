"""Textures, GL against the reference: each wrap mode on each axis, UVs from -0.5 to 1.5.

The reference's sampling is ``phongview.model.texturing``: sRGB decoded before filtering,
wrapped per axis, bilinear on level 0 when magnified, trilinear between levels of the same mip
chain the GL is given when minified, the level of detail from the exact UV derivatives.

Bounds: magnified, BOUND_LSB (the GL does just that). Minified face-on (the derivatives are
the same everywhere), MINIFIED_LSB. Minified at an angle the GL takes derivatives per 2x2 quad
and approximates their length (llvmpipe), so a few pixels pick another level blend:
OBLIQUE_P99_LSB on 99% of the pixels, OBLIQUE_MAX_LSB on all (measured: 2-4 and 6-8).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import BOUND_LSB, interior, max_error

import phongview
from phongview.geometry import shapes
from phongview.geometry.mesh import Mesh, Surface, Texture
from phongview.model.reference import render_reference

MINIFIED_LSB = 2  # measured 1-2: 8-bit filter weights on two levels
OBLIQUE_P99_LSB = 4
OBLIQUE_MAX_LSB = 8
WRAPS = ["repeat", "clamp", "mirror"]


def _quad(wrap: tuple[str, str], texels: np.ndarray) -> Mesh:
    plane = shapes.plane(2.0, 4).surfaces[0]
    uvs = plane.positions[:, :2] + 0.5  # -0.5 .. 1.5 on each axis
    material = phongview.Material((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.0, 0.0, 0.0), 1.0)
    return Mesh((Surface(plane.positions, plane.normals, plane.indices, material, uvs=uvs,
                         texture=Texture(texels, wrap)),))


def _scene(size: int) -> phongview.Scene:
    light = phongview.DirectionalLight(direction=(0.0, 0.0, -1.0), specular=(0.0, 0.0, 0.0))
    return phongview.Scene(lights=(light,), ambient=phongview.AmbientLight((0.0, 0.0, 0.0)),
                           camera=phongview.Camera(position=(0.0, 0.0, 2.45)),
                           render=phongview.RenderSettings(width=size, height=size, msaa=0))


def _texels(side: int, seed: int = 5) -> np.ndarray:
    """An asymmetric image: a gradient (which way the image lies shows) plus noise."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:side, 0:side] / max(side - 1, 1)
    rgba = np.stack([x * 200, y * 200, rng.integers(0, 256, (side, side)),
                     np.full((side, side), 255.0)], axis=-1)
    return rgba.astype(np.uint8)


@pytest.mark.parametrize("wrap_v", WRAPS)
@pytest.mark.parametrize("wrap_u", WRAPS)
def test_magnified_wrap_modes_match_the_reference(gl, wrap_u, wrap_v):
    mesh, scene = _quad((wrap_u, wrap_v), _texels(6)), _scene(120)
    image, ref = gl.render(scene, mesh), render_reference(scene, mesh)
    inside = interior(ref.covered, margin=2)
    assert inside.sum() > 5000
    assert max_error(image, ref.rgba, inside) <= BOUND_LSB


def test_the_wrap_modes_differ():
    """The test above could pass with every mode drawn alike: the references differ."""
    images = [render_reference(_scene(60), _quad((w, w), _texels(6))).rgba for w in WRAPS]
    for a in range(3):
        for b in range(a + 1, 3):
            assert np.abs(images[a].astype(int) - images[b].astype(int)).max() > 30


def _diff(gl, scene, mesh) -> np.ndarray:
    image, ref = gl.render(scene, mesh), render_reference(scene, mesh)
    inside = interior(ref.covered, margin=2)
    assert inside.sum() > 1000
    return np.abs(image[..., :3].astype(int) - ref.rgba[..., :3].astype(int)).max(-1)[inside]


@pytest.mark.parametrize("side", [16, 64, 256])
@pytest.mark.parametrize("wrap", WRAPS)
def test_minified_textures_match_the_reference(gl, wrap, side):
    diff = _diff(gl, _scene(48), _quad((wrap, wrap), _texels(side)))
    assert diff.max() <= MINIFIED_LSB


@pytest.mark.parametrize("side", [64, 256])
@pytest.mark.parametrize("wrap", WRAPS)
def test_obliquely_minified_textures_match_the_reference(gl, wrap, side):
    scene = dataclasses.replace(_scene(96), camera=phongview.Camera(position=(0.0, -2.2, 1.2),
                                                                    target=(0.0, 0.2, 0.0)))
    diff = _diff(gl, scene, _quad((wrap, wrap), _texels(side)))
    assert np.percentile(diff, 99) <= OBLIQUE_P99_LSB and diff.max() <= OBLIQUE_MAX_LSB


def test_minification_uses_the_mip_chain():
    """Without levels the reference would differ: minified, it must not sample level 0."""
    from phongview.model.texturing import sample_texture

    texels = _texels(256)
    uv = np.random.default_rng(1).random((500, 2))
    base = sample_texture(texels, uv)
    blurred = sample_texture(texels, uv, lod=np.full(500, 4.0))
    assert np.abs(base - blurred).max() > 0.1
    assert blurred[:, 2].std() < base[:, 2].std() / 3  # the noise averaged away


def _split_quad(textures: list[Texture]) -> Mesh:
    """The quad as one surface per triangle in turn, each with its own Texture object."""
    whole = _quad(("repeat", "repeat"), _texels(8)).surfaces[0]
    return Mesh(tuple(dataclasses.replace(whole, indices=whole.indices[k::len(textures)],
                                          texture=t) for k, t in enumerate(textures)))


def test_surfaces_with_the_same_texture_share_one_gl_texture(gl):
    """Equal pixels and wrap (separate arrays, as trimesh's shared images arrive) upload once,
    and draw as the one-surface quad does; other pixels or another wrap get their own."""
    texels = _texels(64)
    same = [Texture(texels.copy(), "repeat") for _ in range(2)]
    other_wrap = Texture(texels.copy(), "mirror")
    other_pixels = Texture(_texels(64, seed=6), "repeat")
    one_texel_off = texels.copy()
    one_texel_off[1, 2, 0] ^= 1  # outside the sparse sample compared first
    cases = ((same, 1), (same + [other_wrap], 2), (same + [other_pixels], 2),
             (same + [Texture(one_texel_off, "repeat")], 2))
    for textures, distinct in cases:
        with gl.ctx:
            uploaded = gl.upload(_split_quad(textures))
        assert len(uploaded.textures) == distinct
        assert len({id(s.texture) for s in uploaded.surfaces}) == distinct
        assert uploaded.surfaces[0].texture is uploaded.surfaces[1].texture
    whole = gl.render(_scene(48), _quad(("repeat", "repeat"), texels)).astype(int)
    split = gl.render(_scene(48), _split_quad(same)).astype(int)
    assert np.abs(whole - split).max() <= 1
