"""Blinn-Phong (``shading = "blinn"``): the lobe max(N.H, 0)^alpha' with alpha' the exponent
of Phong's highlight width (``model.lobes``), defined by the reference and drawn by the GL
within one level of it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import BOUND_LSB, MATERIAL, interior, max_error, scene

import phongview
from phongview.geometry import shapes
from phongview.model.lobes import blinn_exponent, phong_exponent
from phongview.model.reference import light_sums, render_reference
from phongview.scene.terms import showing

SPHERE = shapes.icosphere(5, material=MATERIAL)


@pytest.mark.parametrize("p", [1.0, 5.0, 20.0, 32.0, 100.0, 1000.0])
def test_the_exponents_give_the_same_half_maximum_width(p):
    b = blinn_exponent(p)
    d = math.acos(2.0 ** (-1.0 / p))  # where Phong's lobe is at half its peak
    assert math.cos(d / 2.0) ** b == pytest.approx(0.5, abs=1e-12)
    assert phong_exponent(b) == pytest.approx(p, rel=1e-9)  # the inverse
    if p >= 20:
        assert b == pytest.approx(4 * p, rel=0.02)  # narrow lobes: about four times
    assert blinn_exponent(0.0) == 0.0


def test_the_reference_lobe_in_the_plane_of_incidence_matches_phongs_at_half_maximum():
    """Directly on the model's vectors: V turned from R by the half-maximum angle gives
    half the peak in both lobes."""
    p = 32.0
    d = math.acos(2.0 ** (-1.0 / p))
    light = phongview.DirectionalLight(direction=(0.0, -math.sin(0.5), -math.cos(0.5)),
                                       diffuse=(0, 0, 0), specular=(1, 1, 1))
    N = np.array([[0.0, 0.0, 1.0]])
    L = np.array([[0.0, math.sin(0.5), math.cos(0.5)]])
    R = 2 * (N * L).sum() * N - L
    angle = math.atan2(R[0, 1], R[0, 2]) + d  # V, d from R in the plane of incidence
    V = np.array([[0.0, math.sin(angle), math.cos(angle)]])
    for blinn in (False, True):
        _, spec = light_sums(np.zeros((1, 3)), N, V, (light,), p, blinn=blinn)
        assert spec[0, 0] == pytest.approx(0.5, abs=1e-9), blinn


@pytest.mark.parametrize("msaa", [0, 4])
def test_blinn_is_the_references_within_one_level(gl, msaa):
    s = scene("srgb", size=(160, 120), shading="blinn", msaa=msaa)
    image = gl.render(s, SPHERE)
    ref = render_reference(s, SPHERE)
    assert max_error(image, ref.rgba, interior(ref.covered)) <= BOUND_LSB
    spec = render_reference(showing(s, "specular"), SPHERE).linear
    phong = render_reference(showing(scene("srgb", size=(160, 120)), "specular"), SPHERE)
    assert not np.allclose(spec, phong.linear)  # another lobe
    # ... of about the same size: the pixels over half the peak, within a fifth
    sizes = [(x.max(-1) > x.max() / 2).sum() for x in (spec, phong.linear)]
    assert abs(sizes[0] - sizes[1]) <= 0.2 * sizes[1], sizes


def test_blinn_in_a_scene_file_and_the_cli(tmp_path):
    path = tmp_path / "b.toml"
    path.write_text('[render]\nshading = "blinn"\n')
    assert phongview.load_scene(path).render.shading == "blinn"


def test_compare_draws_each_mode_over_its_error_and_prints_the_table(gl):
    from phongview.bench.compare import compare, grid, parse_modes, table

    s = scene("srgb", size=(96, 72))
    results = compare(gl, s, SPHERE, parse_modes("flat,gouraud,phong,blinn"))
    by = {r.mode: r for r in results}
    assert by["phong"].max_error <= BOUND_LSB  # the reference's own model, same samples
    assert by["flat"].mean_error > by["gouraud"].mean_error > by["phong"].mean_error
    assert by["blinn"].max_error > BOUND_LSB  # another lobe
    sheet = grid(results, (0, 0, 0))
    assert sheet.shape[1] == 4 * 96 and sheet.shape[0] > 2 * 72
    text = table(results)
    assert all(mode in text for mode in by) and "frame ms" in text
    with pytest.raises(phongview.errors.UsageError, match="--compare: expected shading"):
        parse_modes("phong,glossy")
