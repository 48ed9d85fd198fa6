"""The scene model and scene files (no GL)."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

import phongview
from phongview.io.output import save_scene
from phongview.scene.file import load_scene

CONTRACT = '''
[mesh]
path = "bunny.obj"
normals = "auto"

[material]
ambient = [0.1, 0.1, 0.1]
diffuse = [0.7, 0.7, 0.7]
specular = [0.3, 0.3, 0.3]
shininess = 32.0

[ambient]
color = [0.2, 0.2, 0.2]

[[light]]
type = "directional"
direction = [-1.0, -1.0, -1.0]
diffuse = [1.0, 1.0, 1.0]
specular = [1.0, 1.0, 1.0]

[[light]]
type = "point"
position = [1.0, 2.0, 3.0]
diffuse = [0.5, 0.5, 0.5]
specular = [0.0, 0.0, 0.0]

[camera]
position = [0.0, 0.0, 3.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov_y = 45.0

[render]
width = 800
height = 600
msaa = 4
background = [0.0, 0.0, 0.0]
color_space = "srgb"
two_sided = true
'''


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


def test_contract_example_parses(tmp_path):
    scene = load_scene(write(tmp_path, CONTRACT))
    assert scene.mesh.path == tmp_path / "bunny.obj"  # relative to the scene file
    assert scene.material.shininess == 32.0
    assert isinstance(scene.lights[0], phongview.DirectionalLight)
    assert scene.lights[1].position == (1.0, 2.0, 3.0)
    assert scene.camera.fov_y == 45.0
    assert scene.render.msaa == 4 and scene.render.two_sided is True


def test_replace_camera_with_the_api(tmp_path):
    scene = load_scene(write(tmp_path, CONTRACT))
    cam = phongview.Camera(position=(1, 2, 3), target=(0, 0, 0), up=(0, 1, 0), fov_y=30)
    moved = dataclasses.replace(scene, camera=cam)
    assert moved.camera.position == (1.0, 2.0, 3.0) and moved.lights == scene.lights


def test_save_and_load_round_trip(tmp_path):
    scene = load_scene(write(tmp_path, CONTRACT))
    out = tmp_path / "sub" / "saved.toml"
    out.parent.mkdir()
    save_scene(scene, out)
    assert 'path = "../bunny.obj"' in out.read_text()
    assert load_scene(out) == scene


@pytest.mark.parametrize("name", ["new\nline.obj", "tab\tand\x01control.obj", 'quote " and \\.obj',
                                  "ünïcode.obj"])
def test_saved_scene_reads_back_any_mesh_path(tmp_path, name):
    """The writer (tomli-w) escapes what TOML needs: the hand writer's output for a path with a
    newline or a control character was refused by load_scene."""
    scene = phongview.Scene(mesh=phongview.MeshSource(tmp_path / name))
    out = tmp_path / "saved.toml"
    save_scene(scene, out)
    assert load_scene(out).mesh.path == tmp_path / name


BAD = [
    ("[material]\nshininess = -1.0\n", "material.shininess"),
    ("[material]\ndiffuse = [0.5, 0.5]\n", "material.diffuse"),
    ("[material]\ndiffuse = [0.5, -0.5, 0.1]\n", "material.diffuse"),
    ("[materail]\n", "did you mean 'material'"),
    ("[material]\nshinyness = 3.0\n", "did you mean 'shininess'"),
    ("[render]\nwidth = 0\n", "render.width"),
    ("[render]\nwidth = \"800\"\n", "render.width"),
    ("[render]\ncolor_space = \"rgb\"\n", "render.color_space"),
    ("[[light]]\ntype = \"spot\"\n", "light[0].type"),
    ("[[light]]\ntype = \"point\"\n", "light[0].position"),
    ("[[light]]\ndirection = [0, 0, 0]\n", "light.direction"),
    ("[camera]\nposition = [1, 1, 1]\ntarget = [1, 1, 1]\n", "camera.target"),
    ("[camera]\nposition = [0, 0, 3]\nup = [0, 0, 1]\n", "camera.up"),
    ("[mesh]\nnormals = \"rough\"\npath = \"a.obj\"\n", "mesh.normals"),
    ("[render\nwidth = 3\n", "line 1"),
    ("light = 3\n", "light"),
]


@pytest.mark.parametrize("text,needle", BAD)
def test_bad_scene_files_name_the_problem(tmp_path, text, needle):
    with pytest.raises(phongview.SceneError) as info:
        load_scene(write(tmp_path, text))
    message = str(info.value)
    assert needle in message and "\n" not in message


def test_missing_scene_file():
    with pytest.raises(phongview.SceneError, match="not found"):
        load_scene("/nonexistent/scene.toml")


def test_scene_import_pulls_in_no_gl_or_trimesh():
    code = ("import sys, phongview.scene, phongview.scene.file; "
            "bad = [m for m in ('moderngl', 'trimesh', 'glfw', 'imgui_bundle') "
            "if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_a_camera_beyond_floating_point_is_refused_where_it_is_made():
    """Found by a fuzz run: a camera at 1e308 passed, then its view overflowed."""
    with pytest.raises(phongview.SceneError, match=r"camera.position: components must lie "
                                                   r"within \+-1e\+150"):
        phongview.Camera(position=(1e308, 1e308, 0.0), target=(-1e308, -1e308, 0.0))
    assert phongview.Camera(position=(1e100, 0.0, 0.0)).position[0] == 1e100


def test_an_up_axis_may_be_written_without_its_sign_or_in_lower_case():
    """``Z`` means +Z (a new user typed ``--up Z`` and was offered -Z)."""
    from phongview.scene.data import Framing

    assert [Framing(up=u).up for u in ("Z", "z", "+z", "-y", " x ")] == ["+Z", "+Z", "+Z", "-Y",
                                                                        "+X"]
    for bad in ("w", "++z", ""):
        with pytest.raises(phongview.SceneError, match="framing.up"):
            Framing(up=bad)
    from phongview.cli.main import build_parser

    assert build_parser().parse_args(["render", "--up", "z"]).up == "+Z"  # the flag too
