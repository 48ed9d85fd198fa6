"""Material presets: the classic OpenGL table's numbers exactly, by name everywhere (Python,
scene files, the CLI, the widget), an unknown name answered with the nearest."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import BOUND_LSB, interior, max_error, scene

import phongview
from phongview.geometry import shapes
from phongview.model.reference import render_reference

SPHERE_FILE = str(Path(__file__).parent / "models" / "sphere.obj")


def test_the_presets_are_the_tables_numbers():
    table = phongview.materials()
    assert len(table) == 26 and all(None not in (m.ambient, m.diffuse, m.specular, m.shininess)
                                    for m in table.values())
    assert table["gold"] == phongview.Material((0.24725, 0.1995, 0.0745),
                                               (0.75164, 0.60648, 0.22648),
                                               (0.628281, 0.555802, 0.366065), 51.2)
    assert table["ruby"].shininess == 76.8 and table["pearl"].shininess == 11.264
    assert table["pewter"].shininess == pytest.approx(9.84615, abs=1e-4)
    assert table["black rubber"].shininess == 10.0 and table["red plastic"].shininess == 32.0
    assert table["blue plastic"].diffuse == (0.0, 0.0, 0.5)  # red's, R and B exchanged
    assert table["metal"].shininess == 100.0 and table["plastic"].shininess == 10.0
    for name in ("brass", "bronze", "chrome", "copper", "silver", "jade", "obsidian",
                 "emerald", "white plastic", "yellow rubber", "green rubber"):
        assert name in table


def test_a_preset_by_name_in_python_and_in_scene_files(tmp_path):
    gold = phongview.materials()["gold"]
    assert phongview.Scene().with_settings(material="Gold").material == gold
    path = tmp_path / "a.toml"
    path.write_text(f'material = "gold"\n[mesh]\npath = "{SPHERE_FILE}"\n')
    assert phongview.load_scene(path).material == gold
    path.write_text(f'[mesh]\npath = "{SPHERE_FILE}"\n[material]\npreset = "gold"\n'
                    'shininess = 5.0\n')
    assert phongview.load_scene(path).material == phongview.Material(
        gold.ambient, gold.diffuse, gold.specular, 5.0)
    with pytest.raises(phongview.SceneError, match=r"material.preset: no material preset "
                                                   r"'goold' \(did you mean 'gold'"):
        path.write_text(f'[mesh]\npath = "{SPHERE_FILE}"\n[material]\npreset = "goold"\n')
        phongview.load_scene(path)


def test_a_preset_is_lit_as_the_reference_lights_it(gl):
    mesh = shapes.icosphere(5, material=phongview.materials()["emerald"])
    s = scene("srgb", size=(120, 90))
    image = gl.render(s, mesh)
    ref = render_reference(s, mesh)
    assert max_error(image, ref.rgba, interior(ref.covered)) <= BOUND_LSB


def test_the_cli_takes_a_preset_and_names_the_nearest_for_a_mistake(needs_gl, gl, tmp_path):
    out = tmp_path / "g.png"
    proc = subprocess.run([sys.executable, "-m", "phongview", "render", SPHERE_FILE, "--size",
                           "80x60", "--material", "gold", "-o", str(out)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    from PIL import Image

    expected = gl.render(phongview.Scene.from_mesh(SPHERE_FILE, width=80, height=60,
                                                   material="gold"))
    assert np.array_equal(np.asarray(Image.open(out).convert("RGBA")), expected)
    proc = subprocess.run([sys.executable, "-m", "phongview", "render", SPHERE_FILE,
                           "--material", "rubyy", "-o", str(out)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 2 and "did you mean 'ruby'" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_the_widget_lists_the_presets(needs_gl):
    pytest.importorskip("jupyter_rfb", reason="the notebook extra is not installed")
    view = phongview.show(SPHERE_FILE, width=60, height=45, msaa=0)
    try:
        preset = next(w for w in view.controls.children if w.description == "preset")
        assert "gold" in preset.options and preset.value == "-"
        preset.value = "copper"
        assert view.scene.material == phongview.materials()["copper"]
    finally:
        view.close()
