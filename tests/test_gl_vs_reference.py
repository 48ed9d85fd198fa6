"""GL against the float64 reference: every plane pixel, every sphere pixel off the silhouette."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import BOUND_LSB, MATERIAL, check_against_reference, interior, max_error, scene

import phongview
from phongview.bench.renderer import BenchRenderer
from phongview.geometry import shapes
from phongview.geometry.mesh import Mesh
from phongview.model.reference import render_reference

PLANE = shapes.plane(size=20.0, divisions=16, material=MATERIAL)  # fills the whole view
SPHERE = shapes.icosphere(6, material=MATERIAL)                   # 81,920 faces


@pytest.mark.parametrize("color_space", ["linear", "srgb"])
def test_plane_matches_reference(gl, color_space):
    s = scene(color_space)
    ref = render_reference(s, PLANE)
    # The scene is meant to show a highlight: a specular peak is in view.
    assert ref.linear.max() > 0.9
    check_against_reference(gl, s, PLANE, f"plane-{color_space}", full=True)


@pytest.mark.parametrize("color_space", ["linear", "srgb"])
def test_sphere_matches_reference(gl, color_space):
    s = scene(color_space, size=(240, 180))
    check_against_reference(gl, s, SPHERE, f"sphere-{color_space}", full=False)


@pytest.mark.parametrize("shading", ["gouraud", "flat"])
def test_other_shading_modes_match_reference(gl, shading):
    s = scene("srgb", size=(160, 120), shading=shading)
    sphere = shapes.icosphere(3, material=MATERIAL)
    check_against_reference(gl, s, sphere, f"sphere-{shading}", full=False)


@pytest.mark.parametrize("two_sided", [True, False])
def test_back_side_matches_reference(gl, two_sided):
    # The plane seen from behind (camera at -Z): lit with the flipped normal only if two-sided.
    cam = phongview.Camera(position=(0.2, 0.1, -3.0))
    lights = (phongview.DirectionalLight(direction=(0.1, 0.2, 1.0)),)
    s = scene("srgb", lights=lights, camera=cam, two_sided=two_sided)
    check_against_reference(gl, s, PLANE, f"back-{two_sided}", full=True)


def test_many_lights_match_reference(gl):
    rng = np.random.default_rng(7)
    lights = tuple(phongview.PointLight(position=tuple(rng.uniform(-3, 3, 3) + (0, 0, 2)),
                                        diffuse=(0.03, 0.02, 0.025), specular=(0.05,) * 3)
                   for _ in range(32)) + tuple(
        phongview.DirectionalLight(direction=tuple(rng.normal(size=3)), diffuse=(0.02,) * 3)
        for _ in range(32))
    s = scene("srgb", lights=lights, size=(120, 90))
    check_against_reference(gl, s, PLANE, "lights64", full=True)


@pytest.mark.parametrize("color_space", ["linear", "srgb"])
@pytest.mark.parametrize("mesh_name", ["plane", "sphere"])
def test_msaa_is_within_the_bound_inside(gl, color_space, mesh_name):
    """With 4x MSAA, pixels away from the silhouette are shaded once at their centre and the
    GL encodes sRGB on write: still within the core's bound of the (non-MSAA) reference."""
    mesh, full = (PLANE, True) if mesh_name == "plane" else (SPHERE, False)
    s = scene(color_space, size=(240, 180), msaa=4)
    image = gl.render(s, mesh)
    ref = render_reference(dataclasses.replace(s, render=dataclasses.replace(s.render, msaa=0)),
                           mesh)
    mask = np.ones(ref.covered.shape, bool) if full else interior(ref.covered)
    assert max_error(image, ref.rgba, mask) <= BOUND_LSB


def test_msaa_resolves_in_linear_light(gl):
    """Edge pixels of a white square on black take encode(k/4), not k/4 in encoded values."""
    white = phongview.Material((1.0, 1.0, 1.0), (0, 0, 0), (0, 0, 0), 1.0)
    square = shapes.plane(size=1.0, divisions=1, material=white)
    s = phongview.Scene(material=white, ambient=phongview.AmbientLight((1.0, 1.0, 1.0)),
                        camera=phongview.Camera(position=(0.13, 0.07, 3.0), target=(0.13, 0.07, 0)),
                        render=phongview.RenderSettings(width=64, height=64, msaa=4,
                                                        color_space="srgb"))
    values = np.unique(gl.render(s, square)[..., 0])
    linear_light = {0, 137, 188, 225, 255}  # round(255 * srgb(k / 4)), k = 0..4
    encoded_space = {64, 128, 191}
    near = {v for v in values for t in linear_light if abs(int(v) - t) <= 1}
    assert set(values) == near, values
    assert not (set(values) & encoded_space)
    assert len(values) > 2  # there are partly covered pixels


@pytest.mark.parametrize("camera", [(0.3, 0.2, 3.0), (0.05, 0.0, 0.3)], ids=["outside", "inside"])
def test_back_face_culling_changes_no_pixel(gl, camera):
    """A closed mesh seen from outside is culled (from its first frame): the same pixels as
    unculled, except where a back face owned a silhouette pixel by the rasterisation rules."""
    mesh = shapes.icosphere(4, material=MATERIAL)
    s = scene("srgb", size=(160, 120), camera=phongview.Camera(position=camera,
                                                               target=(0.0, 0.0, -1.0)))
    with gl.ctx:  # the bench's switch, in the fixture's context
        unculled = BenchRenderer(gl.ctx)
    unculled.cull = False
    try:
        first = unculled.render(s, mesh)
    finally:
        unculled.release()
    second = gl.render(s, mesh)  # culls when the camera is outside
    assert mesh.closed
    ref = render_reference(s, mesh)
    away = interior(ref.covered) | interior(~ref.covered)
    assert np.array_equal(first[away], second[away])
    assert max_error(second, ref.rgba, interior(ref.covered)) <= BOUND_LSB


def test_inward_wound_closed_mesh_is_not_culled(gl):
    """A closed mesh wound inside out shows its near side as back faces: culling would show
    its far inside instead, so it is not culled and every frame is the same."""
    sphere = SPHERE.surfaces[0]
    inside_out = Mesh((dataclasses.replace(
        sphere, indices=np.ascontiguousarray(sphere.indices[:, ::-1]), normals=-sphere.normals),))
    assert not inside_out.closed and SPHERE.closed
    s = scene("srgb", size=(96, 72))
    first = gl.render(s, inside_out)
    assert np.array_equal(first, gl.render(s, inside_out))
    assert max_error(first, gl.render(s, SPHERE), np.ones(first.shape[:2], bool)) <= BOUND_LSB


def test_srgb_encoding_rounds_like_the_reference(gl):
    """The shader's sRGB encoding (a polynomial above the linear toe) against the exact curve
    on 2,049 linear values: never a level off by more than 1, and rarely off at all."""
    from phongview.model.color import linear_to_srgb

    flat = phongview.Material(ambient=(1.0, 1.0, 1.0), diffuse=(0, 0, 0), specular=(0, 0, 0),
                              shininess=1.0)
    square = shapes.plane(size=20.0, divisions=1, material=flat)
    values = np.linspace(0.0, 1.0, 2049)
    got = []
    for start in range(0, len(values), 3):
        rgb = tuple(values[start:start + 3]) + (0.0,) * (3 - len(values[start:start + 3]))
        s = dataclasses.replace(scene("srgb", size=(4, 4), lights=()), material=flat,
                                ambient=phongview.AmbientLight(rgb))
        got.extend(gl.render(s, square)[2, 2, :3])
    got = np.array(got[:len(values)], dtype=int)
    exact = np.round(linear_to_srgb(values) * 255.0).astype(int)
    off = np.abs(got - exact)
    assert off.max() <= 1
    assert np.count_nonzero(off) <= len(values) // 100, np.flatnonzero(off)


def test_batched_draws_give_the_same_image(gl):
    """Big surfaces drawn in batches finished one by one (what the CLI does on a software
    rasteriser, to bound its memory) give the same pixels as one draw, with and without MSAA."""
    before = gl.batch_triangles
    try:
        for msaa in (0, 4):
            s = scene("srgb", size=(120, 90), msaa=msaa)
            gl.batch_triangles = 0
            whole = gl.render(s, SPHERE)
            gl.batch_triangles = 7_001  # SPHERE has 81,920 triangles: 12 batches, one partial
            assert np.array_equal(gl.render(s, SPHERE), whole)
    finally:
        gl.batch_triangles = before


def test_a_long_mesh_cut_open_by_the_near_plane_is_not_culled(gl):
    """From the third hardening pass: near is kept at no less than far/10,000, and a closed
    box 20,000 long seen from 0.5 before its near end is cut open by it. Culled, the inner
    walls behind the cut (back faces) had vanished; the reference shows them."""
    lo, hi = np.array([-1.0, -1.0, -20000.0]), np.array([1.0, 1.0, 0.0])
    import trimesh

    from phongview.io.objects import mesh_from_memory

    t = trimesh.creation.box(bounds=np.array([lo, hi]))
    box = mesh_from_memory(phongview.MeshSource("box", data=phongview.InMemoryMesh(
        (t.vertices, t.faces))))
    assert box.closed
    s = scene("srgb", size=(96, 72), camera=phongview.Camera(position=(0.2, 0.1, 0.5),
                                                              target=(0.0, 0.0, -10.0)))
    ref = render_reference(s, box)
    image = gl.render(s, box)
    assert ref.covered.mean() > 0.5  # the inner walls, seen through the cut
    assert max_error(image, ref.rgba, interior(ref.covered)) <= BOUND_LSB
