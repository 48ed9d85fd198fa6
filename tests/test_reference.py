"""Analytic checks of the float64 reference itself (no GL)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import interior, scene

import phongview
from phongview.geometry import shapes
from phongview.model.reference import light_sums, render_reference

HEAD_ON = phongview.Camera(position=(0.0, 0.0, 3.0))
PLANE = shapes.plane(size=20.0, divisions=4)


def quad_scene(lights, material, camera=HEAD_ON, ambient=(0.0, 0.0, 0.0)):
    return phongview.Scene(material=material, ambient=phongview.AmbientLight(ambient),
                           lights=lights, camera=camera,
                           render=phongview.RenderSettings(width=40, height=30, msaa=0,
                                                           color_space="linear"))


def test_diffuse_quad_is_kd_id_cos_theta():
    theta = math.radians(50)
    light = phongview.DirectionalLight(direction=(-math.sin(theta), 0.0, -math.cos(theta)),
                                       diffuse=(0.9, 0.8, 0.7), specular=(0, 0, 0))
    material = phongview.Material((0, 0, 0), (0.5, 0.6, 0.7), (0, 0, 0), 1.0)
    ref = render_reference(quad_scene((light,), material), PLANE)
    expected = np.array([0.5 * 0.9, 0.6 * 0.8, 0.7 * 0.7]) * math.cos(theta)
    assert np.allclose(ref.linear, expected, atol=1e-12)


def test_no_lights_gives_the_ambient_colour():
    material = phongview.Material((0.3, 0.5, 0.7), (1, 1, 1), (1, 1, 1), 8.0)
    ref = render_reference(quad_scene((), material, ambient=(0.5, 0.4, 0.2)), PLANE)
    assert np.allclose(ref.linear, [0.15, 0.2, 0.14], atol=1e-15)


def test_light_behind_gives_ambient_only():
    light = phongview.DirectionalLight(direction=(0.1, 0.0, 1.0))  # travels away from +Z
    material = phongview.Material((0.2, 0.2, 0.2), (1, 1, 1), (1, 1, 1), 0.0)
    ref = render_reference(quad_scene((light,), material, ambient=(1, 1, 1)), PLANE)
    assert np.allclose(ref.linear, 0.2, atol=1e-15)  # not even the 0^0 = 1 highlight


def test_mirror_direction_gives_full_specular():
    P = np.zeros((1, 3))
    N = np.array([[0.0, 0.0, 1.0]])
    L = np.array([0.6, 0.0, 0.8])
    V = np.array([[-0.6, 0.0, 0.8]])  # exactly R
    light = phongview.DirectionalLight(direction=tuple(-L), diffuse=(0, 0, 0),
                                       specular=(0.25, 0.5, 1.0))
    _, specular = light_sums(P, N, V, (light,), 1000.0)
    assert np.allclose(specular, [[0.25, 0.5, 1.0]], atol=1e-12)


@pytest.mark.parametrize("shininess,expected", [(0.0, 1.0), (1.0, 0.0), (4.0, 0.0)])
def test_zero_power_zero_is_one(shininess, expected):
    P = np.zeros((1, 3))
    N = np.array([[0.0, 0.0, 1.0]])
    L = np.array([0.0, 0.6, 0.8])
    V = np.array([[0.0, 0.6, -0.8]])  # R.V = -0.28 -> clamped to 0
    light = phongview.DirectionalLight(direction=tuple(-L))
    _, specular = light_sums(P, N, V, (light,), shininess)
    assert np.allclose(specular, expected)


def test_specular_off_never_brightens():
    s = scene("srgb", size=(80, 60))
    mesh = shapes.icosphere(3)
    with_spec = render_reference(s, mesh)
    no_spec = render_reference(
        phongview.Scene(**{**{f: getattr(s, f) for f in ("ambient", "lights", "camera",
                                                          "render")},
                           "material": phongview.Material((0.1,) * 3, (0.6, 0.5, 0.4),
                                                          (0, 0, 0), 20.0)}), mesh)
    assert np.all(no_spec.rgba[..., :3] <= with_spec.rgba[..., :3])
    assert np.any(no_spec.rgba[..., :3] < with_spec.rgba[..., :3])


def test_white_light_on_grey_is_grey():
    grey = phongview.Material((0.2,) * 3, (0.5,) * 3, (0.3,) * 3, 16.0)
    lights = (phongview.DirectionalLight(direction=(0.2, 0.1, -1.0)),
              phongview.PointLight(position=(0.6, 0.8, 1.5), diffuse=(0.4,) * 3))
    s = scene("srgb", size=(80, 60), material=grey, lights=lights)
    ref = render_reference(s, shapes.icosphere(3, material=grey))
    rgb = ref.rgba[..., :3]
    assert np.all(rgb[..., 0] == rgb[..., 1]) and np.all(rgb[..., 1] == rgb[..., 2])


def test_sphere_coverage_matches_its_projection():
    # The exact sphere's silhouette: a disc of angular radius asin(r/d) around the view axis.
    s = scene("linear", size=(201, 201), camera=phongview.Camera(position=(0, 0, 4.0), fov_y=40))
    ref = render_reference(s, shapes.icosphere(5))
    half = math.radians(20)
    disc_px = math.tan(math.asin(1 / 4.0)) / math.tan(half) * 100.5
    assert abs(ref.covered.sum() / (math.pi * disc_px**2) - 1.0) < 0.01
    assert interior(ref.covered).sum() > 0.9 * ref.covered.sum()
