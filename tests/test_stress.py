"""Numerical stability: extreme materials, awkward lights and views, far and odd-scale
geometry. GL against the float64 reference with the core's 1/255 bound, unchanged."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import BOUND_LSB, MATERIAL, check_against_reference, interior, max_error, scene

import phongview
from phongview.geometry import shapes
from phongview.geometry.mesh import Mesh, Surface
from phongview.model.reference import render_reference

PLANE = shapes.plane(size=20.0, divisions=16, material=MATERIAL)
SPHERE = shapes.icosphere(5, material=MATERIAL)
SIZE = (160, 120)


def compare(gl, s, mesh, name, full=False):
    """GL against the reference, and no NaN or Inf in the unclamped float sum."""
    return check_against_reference(gl, s, mesh, name, full, background=False, finite=True)


def with_material(**changes) -> phongview.Material:
    return dataclasses.replace(MATERIAL, **changes)


@pytest.mark.parametrize("shininess", [0.0, 0.5, 1.0, 128.0, 5000.0, 1e6])
@pytest.mark.parametrize("mesh_name", ["plane", "sphere"])
def test_shininess(gl, shininess, mesh_name):
    material = with_material(shininess=shininess)
    s = scene("srgb", material=material, size=SIZE)
    mesh = PLANE if mesh_name == "plane" else SPHERE
    compare(gl, s, mesh, f"shininess-{shininess}-{mesh_name}", full=mesh_name == "plane")


def _lights(*lights):
    return scene("srgb", lights=lights, size=SIZE)


LIGHT_CASES = {
    "grazing": (phongview.DirectionalLight(direction=(-1.0, 0.0, -0.002)),),
    "hair-above": (phongview.PointLight(position=(0.1, 0.05, 1e-4)),),
    "on-vertex": (phongview.PointLight(position=(1.25, 1.25, 0.0)),),  # a plane vertex
    "at-camera": (phongview.PointLight(position=(0.3, 0.2, 3.0)),),
    "behind": (phongview.DirectionalLight(direction=(0.2, 0.1, 1.0)),),
    "none": (),
    "hdr-5": (phongview.DirectionalLight(direction=(0.2, 0.1, -1.0), diffuse=(5, 5, 5),
                                         specular=(5, 5, 5)),),
    "hdr-100": (phongview.PointLight(position=(0.5, 0.3, 1.0), diffuse=(100, 50, 1),
                                     specular=(100, 100, 100)),),
}


@pytest.mark.parametrize("case", sorted(LIGHT_CASES))
def test_awkward_lights(gl, case):
    s = _lights(*LIGHT_CASES[case])
    s = dataclasses.replace(s, render=dataclasses.replace(s.render, two_sided=False))
    image, ref = compare(gl, s, PLANE, f"light-{case}", full=True)
    if case in ("behind", "none"):  # ambient only: k_a * i_a everywhere
        assert np.allclose(ref.linear, 0.1 * 0.2)


def test_hdr_clamps_after_the_sum():
    # Two lights that each overshoot on one channel only: the clamp must not come per light.
    s = _lights(phongview.DirectionalLight(direction=(0, 0, -1), diffuse=(3.0, 0.1, 0.0),
                                           specular=(0, 0, 0)),
                phongview.DirectionalLight(direction=(0, 0, -1), diffuse=(-0.0, 0.1, 0.0),
                                           specular=(0, 0, 0)))
    ref = render_reference(s, PLANE)
    assert ref.rgba[..., 0].min() == 255 and 0 < ref.rgba[..., 1].max() < 255


def test_64_lights(gl):
    rng = np.random.default_rng(1)
    lights = tuple(phongview.PointLight(position=tuple(rng.uniform(-2, 2, 3) + (0, 0, 1.5)),
                                        diffuse=(0.02,) * 3, specular=(0.03,) * 3)
                   for _ in range(64))
    compare(gl, _lights(*lights), SPHERE, "lights-64")


VIEW_CASES = {
    "grazing-view": phongview.Camera(position=(0.0, -9.0, 0.05), target=(0.0, 0.0, 0.0)),
    "inside-sphere": phongview.Camera(position=(0.1, 0.0, 0.2), target=(0.0, 0.0, -1.0)),
}


@pytest.mark.parametrize("case", sorted(VIEW_CASES))
@pytest.mark.parametrize("two_sided", [True, False])
def test_awkward_views(gl, case, two_sided):
    mesh = PLANE if case == "grazing-view" else SPHERE
    s = scene("srgb", camera=VIEW_CASES[case], size=SIZE, two_sided=two_sided,
              lights=(phongview.DirectionalLight(direction=(0.3, 0.5, -1.0)),
                      phongview.PointLight(position=(0.0, 0.2, 0.3))))
    compare(gl, s, mesh, f"view-{case}-{two_sided}")


@pytest.mark.parametrize("position,target,up,needle", [
    ((1, 2, 3), (1, 2, 3), (0, 1, 0), "camera.target"),
    ((0, 0, 3), (0, 0, 0), (0, 0, 1), "camera.up"),
    ((0, 0, 3), (0, 0, 0), (0, 0, 0), "camera.up"),
])
def test_degenerate_cameras_are_errors(position, target, up, needle):
    with pytest.raises(phongview.SceneError, match=needle):
        phongview.Camera(position=position, target=target, up=up)


def _moved(mesh: Mesh, offset, scale) -> Mesh:
    return Mesh(tuple(dataclasses.replace(s, positions=s.positions * scale + offset)
                      for s in mesh.surfaces))


def _moved_scene(s: phongview.Scene, offset, scale) -> phongview.Scene:
    off = np.asarray(offset, dtype=np.float64)

    def move(p):
        return tuple(np.asarray(p) * scale + off)

    lights = tuple(dataclasses.replace(li, position=move(li.position))
                   if isinstance(li, phongview.PointLight) else li for li in s.lights)
    camera = dataclasses.replace(s.camera, position=move(s.camera.position),
                                 target=move(s.camera.target))
    return dataclasses.replace(s, lights=lights, camera=camera)


@pytest.mark.parametrize("offset,scale", [
    ((1e5, 0, 0), 1.0), ((0, 1e6, 0), 1.0), ((0, 0, 1e7), 1.0), ((1e7, -1e7, 1e7), 1.0),
    ((0, 0, 0), 1e-6), ((0, 0, 0), 1e6), ((3e5, 0, -2e5), 1e-4), ((0, 5e5, 0), 1e4),
])
def test_far_and_scaled_geometry_gives_the_same_image(gl, offset, scale):
    s = scene("srgb", size=SIZE)
    base = gl.render(s, SPHERE)
    moved_scene = _moved_scene(s, offset, scale)
    moved = _moved(SPHERE, offset, scale)
    image = gl.render(moved_scene, moved)
    ref = render_reference(moved_scene, moved)
    mask = interior(ref.covered)
    assert max_error(image, ref.rgba, mask) <= BOUND_LSB
    assert max_error(image, base, interior(render_reference(s, SPHERE).covered)) <= BOUND_LSB


def test_degenerate_triangles_are_harmless(gl):
    s = PLANE.surfaces[0]
    extra = np.array([[0, 0, 0], [1, 1, 1], [5, 5, 6]], dtype=np.uint32)  # zero-area faces
    mesh = Mesh((dataclasses.replace(s, indices=np.concatenate([s.indices, extra])),))
    sc = scene("srgb", size=SIZE)
    compare(gl, sc, mesh, "degenerate", full=True)


def test_one_triangle(gl):
    tri = Surface(np.array([[-1.0, -1, 0], [1, -1, 0], [0, 1, 0]]), np.tile([0.0, 0, 1], (3, 1)),
                  np.array([[0, 1, 2]], dtype=np.uint32), MATERIAL)
    compare(gl, scene("srgb", size=SIZE), Mesh((tri,)), "one-triangle")


def test_millions_of_triangles(gl):
    big = shapes.plane(size=20.0, divisions=1100, material=MATERIAL)  # 2.42M triangles
    assert big.triangle_count > 2_000_000
    compare(gl, scene("srgb", size=(96, 72)), big, "millions", full=True)


@pytest.mark.parametrize("scale", [(2.0, 1.0, 0.5), (-1.5, 1.0, 1.0)])
def test_node_transforms_use_the_inverse_transpose(tmp_path, scale):
    """A unit sphere under a non-uniform (or mirroring) node scale is an ellipsoid: its
    normals are normalize(p / s^2) and its winding stays outward."""
    import trimesh

    from phongview.io.loading import load_mesh

    sphere = trimesh.creation.icosphere(3)
    assert sphere.vertex_normals.shape == sphere.vertices.shape  # exported: the loader reads them
    node = np.diag([*scale, 1.0])
    scene_ = trimesh.Scene()
    scene_.add_geometry(sphere, node_name="n", transform=node)
    path = tmp_path / "ellipsoid.glb"
    path.write_bytes(scene_.export(file_type="glb"))
    s = load_mesh(phongview.MeshSource(path)).surfaces[0]
    expected = s.positions / np.square(scale)
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    assert np.abs(np.einsum("ij,ij->i", s.normals, expected)).min() > 0.99
    assert np.einsum("ij,ij->i", s.normals, expected).min() > 0.99  # outward, not flipped
    p = s.positions[s.indices]
    face_n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert (np.einsum("ij,ij->i", face_n, p.mean(axis=1)) > 0).all()  # CCW seen from outside
