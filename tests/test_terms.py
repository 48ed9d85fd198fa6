"""Term images (``render.show``): each term of the Phong model alone, in linear light, defined
by the float64 reference (``scene.terms``) and drawn by the GL within one level of it; the
terms add up to the total wherever the total is not clamped."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from helpers import BOUND_LSB, MATERIAL, interior, max_error, scene
from PIL import Image

import phongview
from phongview.geometry import shapes
from phongview.model.reference import render_reference
from phongview.scene.terms import TERMS, showing, term_scene

SPHERE = shapes.icosphere(5, material=MATERIAL)


def _lit(**render) -> phongview.Scene:
    """The helpers' two-light scene (a directional and a point light, both with a
    highlight), 160x120."""
    return scene("linear", size=(160, 120), **render)


def test_the_reference_terms_add_up_to_the_total_exactly():
    s = _lit()
    total = render_reference(s, SPHERE)
    parts = [render_reference(showing(s, t), SPHERE).linear for t in TERMS]
    lights = [render_reference(showing(s, f"light:{i}"), SPHERE).linear
              for i in range(len(s.lights))]
    covered = total.covered
    assert np.allclose(sum(parts)[covered], total.linear[covered], atol=1e-12)
    assert np.allclose((parts[0] + sum(lights))[covered], total.linear[covered], atol=1e-12)
    assert all(p[covered].max() > 0.01 for p in parts)  # every term is there (k_a i_a: 0.02)


@pytest.mark.parametrize("msaa", [0, 4])
@pytest.mark.parametrize("show", [*TERMS, "light:0", "light:1"])
def test_each_term_image_is_the_references_within_one_level(gl, show, msaa):
    s = showing(_lit(msaa=msaa), show)
    image = gl.render(s, SPHERE)
    ref = render_reference(s, SPHERE)
    assert max_error(image, ref.rgba, interior(ref.covered)) <= BOUND_LSB


@pytest.mark.parametrize("msaa", [0, 4])
def test_the_gl_term_images_add_up_to_the_gl_total(gl, msaa):
    """In 8 bits: within one level per term, wherever the total is not clamped."""
    s = _lit(msaa=msaa)
    total = gl.render(s, SPHERE)[..., :3].astype(int)
    parts = sum(gl.render(showing(s, t), SPHERE)[..., :3].astype(int) for t in TERMS)
    ref = render_reference(s, SPHERE)
    unclamped = interior(ref.covered) & (ref.linear.max(-1) < 0.99)
    assert unclamped.sum() > 2000
    assert np.abs(parts - total)[unclamped].max() <= len(TERMS) * BOUND_LSB


def test_a_term_is_drawn_in_linear_light_and_a_scene_that_is_already_total_is_itself():
    s = scene("srgb")
    assert term_scene(s) is s
    diffuse = term_scene(showing(s, "diffuse"))
    assert diffuse.render.color_space == "linear" and diffuse.ambient.color == (0, 0, 0)
    assert diffuse.material.specular == (0, 0, 0) and diffuse.lights == s.lights
    assert term_scene(showing(s, "ambient")).lights == ()
    assert term_scene(showing(s, "light:1")).lights == (s.lights[1],)


def test_a_light_the_scene_does_not_have_is_one_line():
    with pytest.raises(phongview.SceneError, match=r"render.show: light:7, but the scene has "
                                                   r"2 lights \(light:0 to light:1\)"):
        showing(scene(), "light:7")
    with pytest.raises(phongview.SceneError, match="expected one of total, ambient"):
        showing(scene(), "glossy")


def test_python_takes_show(gl):
    s = _lit()
    assert np.array_equal(gl.render(s, SPHERE, show="specular"),
                          gl.render(showing(s, "specular"), SPHERE))
    image = phongview.render(SPHERE_FILE, width=64, height=48, show="ambient", msaa=0)
    assert image.size == (64, 48)


SPHERE_FILE = str(__import__("pathlib").Path(__file__).parent / "models" / "sphere.obj")


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "phongview", *args], capture_output=True,
                          text=True, timeout=120)


def test_the_cli_writes_a_term_each_term_and_the_strip(needs_gl, tmp_path):
    out = tmp_path / "s.png"
    assert _cli("render", SPHERE_FILE, "--size", "120x90", "--show", "all", "-o",
                str(out)).returncode == 0
    total = np.asarray(Image.open(out))
    for term in TERMS:
        image = Image.open(tmp_path / f"s.{term}.png")
        assert image.size == (120, 90) and image.info.get("gamma") == 1.0  # linear light
    proc = _cli("render", SPHERE_FILE, "--size", "120x90", "--show", "diffuse", "-o",
                str(tmp_path / "d.png"))
    assert proc.returncode == 0
    assert np.array_equal(np.asarray(Image.open(tmp_path / "d.png")),
                          np.asarray(Image.open(tmp_path / "s.diffuse.png")))
    assert not np.array_equal(total, np.asarray(Image.open(tmp_path / "d.png")))
    strip = tmp_path / "strip.png"
    assert _cli("render", SPHERE_FILE, "--size", "800x600", "--terms", "-o",
                str(strip)).returncode == 0
    image = np.asarray(Image.open(strip))
    from phongview.io.strip import tile_size

    tile_w, tile_h, gap = tile_size(800, 600)
    assert image.shape[1] == 800 and image.shape[0] > tile_h  # the tiles and their labels
    label_band = image[tile_h:, :tile_w]
    assert (np.abs(label_band.astype(int) - label_band[0, 0]).max(-1) > 60).any()  # text
    for bad, said in (("light:9", "the scene has"), ("shiny", "expected one of")):
        proc = _cli("render", SPHERE_FILE, "--show", bad, "-o", str(tmp_path / "x.png"))
        assert proc.returncode != 0 and said in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    proc = _cli("batch", SPHERE_FILE, "-o", str(tmp_path / "b"), "--show", "all")
    assert proc.returncode == 2 and "for phongview render" in proc.stderr


def test_a_scene_file_shows_a_term_and_a_total_scene_writes_no_show_key(tmp_path):
    from phongview.scene.file import scene_to_toml

    path = tmp_path / "t.toml"
    path.write_text(f'[mesh]\npath = "{SPHERE_FILE}"\n[render]\nshow = "specular"\n')
    assert phongview.load_scene(path).render.show == "specular"
    assert "show" not in scene_to_toml(scene(), tmp_path)
    assert 'show = "light:1"' in scene_to_toml(showing(scene(), "light:1"), tmp_path)
