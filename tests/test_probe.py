"""The probe: the Phong model at one pixel, from the float64 reference, agreeing with the
reference image and with the GL's pixel; its terms add up to its total."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import interior, scene

import phongview
from phongview.io.loading import load_mesh
from phongview.model.probe import NoSurface, probe_reference
from phongview.model.reference import render_reference

MODELS = Path(__file__).parent / "models"
#: Four untextured models (a texture's GL derivatives allow it 2 levels and more off the
#: reference: README, "Textures"): a smooth sphere, a CAD part with flat facets, vertex
#: colours, two materials.
FOUR = ["sphere.obj", "featuretype.STL", "test_pos_color_ascii.ply", "multinode.glb"]


@pytest.mark.parametrize("name", FOUR)
def test_250_random_pixels_of_each_model_agree_with_the_reference_and_the_gl(gl, name):
    """1,000 pixels over the four models: the probe's 8-bit value is the reference image's
    pixel exactly, and the GL's within one level (pixels away from silhouettes)."""
    s = phongview.Scene.from_mesh(MODELS / name, width=160, height=120, msaa=0)
    mesh = load_mesh(s.mesh)
    ref = render_reference(s, mesh)
    image = gl.render(s, mesh)
    ys, xs = np.nonzero(interior(ref.covered))
    pick = np.random.default_rng(7).choice(len(xs), size=250, replace=False)
    worst = 0
    for k in pick:
        x, y = int(xs[k]), int(ys[k])
        found = probe_reference(s, mesh, x, y)
        assert found.encoded == tuple(int(c) for c in ref.rgba[y, x, :3]), (x, y)
        assert found.triangle == ref.triangle[y, x]
        worst = max(worst, int(np.abs(np.array(found.encoded) - image[y, x, :3].astype(int)).max()))
    assert worst <= 1, worst


@pytest.mark.parametrize("shading", ["phong", "blinn", "flat"])
def test_the_probes_terms_add_up_to_its_total(shading):
    s = scene("srgb", size=(120, 90), shading=shading)
    from helpers import MATERIAL

    from phongview.geometry import shapes

    mesh = shapes.icosphere(4, material=MATERIAL)
    found = probe_reference(s, mesh, 60, 45)
    parts = np.array(found.ambient) + sum(np.array(light.diffuse) + np.array(light.specular)
                                          for light in found.lights)
    assert np.allclose(parts, found.total, atol=1e-12)
    assert np.isclose(np.linalg.norm(found.N), 1) and np.isclose(np.linalg.norm(found.V), 1)
    assert np.isclose(sum(found.barycentric), 1) and min(found.barycentric) >= 0
    for light in found.lights:
        if not light.gated:
            assert light.power == 0 and light.specular == (0, 0, 0)


def test_the_background_and_outside_are_one_line_errors():
    s = scene("srgb", size=(120, 90))
    from phongview.geometry import shapes

    mesh = shapes.icosphere(3)
    with pytest.raises(NoSurface, match="no surface at pixel 0,0"):
        probe_reference(s, mesh, 0, 0)
    with pytest.raises(ValueError, match="pixel 120,5 is outside the 120x90 image"):
        probe_reference(s, mesh, 120, 5)


def test_python_and_the_cli_probe(needs_gl, tmp_path):
    found = phongview.probe(MODELS / "sphere.obj", 80, 60, width=160, height=120, msaa=0)
    assert found.gl is not None and max(abs(a - b) for a, b in zip(found.gl, found.encoded,
                                                                    strict=True)) <= 1
    proc = subprocess.run([sys.executable, "-m", "phongview", "probe", str(MODELS / "sphere.obj"),
                           "--pixel", "80,60", "--size", "160x120", "--msaa", "0", "--json"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    record = json.loads(proc.stdout)
    assert record["encoded"] == list(found.encoded) and len(record["lights"]) == 3
    for args, said in ((["--pixel", "0,0"], "no surface at pixel 0,0"),
                       (["--pixel", "999,1"], "outside the 160x120 image"),
                       (["--pixel", "1"], "expected X,Y")):
        proc = subprocess.run([sys.executable, "-m", "phongview", "probe",
                               str(MODELS / "sphere.obj"), "--size", "160x120", *args],
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode != 0 and said in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1
