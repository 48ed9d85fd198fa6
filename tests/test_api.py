"""Python first: one call renders a mesh file, a scene, a trimesh object or arrays, with the
CLI's defaults; in-memory meshes are converted and uploaded once while unchanged."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import phongview
from phongview.resources import asset_dir

MODELS = Path(__file__).parent / "models"
TRIANGLE = (np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), np.array([[0, 1, 2]]))


def test_a_mesh_alone_has_the_bundled_scenes_settings():
    """Scene.from_mesh's ambient and render settings are the bundled scene's (what the CLI
    gave a mesh alone when it read them from there)."""
    cow = phongview.load_scene(asset_dir() / "default.toml")
    alone = phongview.Scene.from_mesh(MODELS / "sphere.obj")
    assert alone.ambient == cow.ambient and alone.render == cow.render
    assert alone.camera is None and alone.material == phongview.Material()


def test_python_and_cli_give_the_same_pixels(needs_gl, tmp_path):
    import trimesh

    path = tmp_path / "ico.ply"
    trimesh.creation.icosphere(subdivisions=3).export(path)
    out = tmp_path / "cli.png"
    subprocess.run([sys.executable, "-m", "phongview", "render", str(path), "--size",
                    "160x120", "-o", str(out), "-q"], check=True, timeout=120)
    cli = np.asarray(Image.open(out).convert("RGBA"))
    from_path = np.asarray(phongview.render(path, width=160, height=120))
    loaded = trimesh.load(path, process=False)
    from_object = np.asarray(phongview.render(loaded, width=160, height=120))
    assert np.array_equal(cli, from_path) and np.array_equal(cli, from_object)


def test_the_one_call_forms(needs_gl):
    import trimesh

    image = phongview.render(trimesh.creation.icosphere(), width=320, height=240)
    assert isinstance(image, Image.Image) and image.size == (320, 240)
    assert phongview.render(MODELS / "Duck.glb").size == (800, 600)
    assert phongview.render(asset_dir() / "default.toml", width=40, height=30).size == (40, 30)
    colours = [[255, 0, 0], [0, 255, 0], [0, 0, 255]]
    coloured = np.asarray(phongview.render(TRIANGLE, width=64, height=48, colors=colours,
                                           view="front"))
    assert coloured[..., 0].max() > 150 and coloured[..., 2].max() > 150
    texture = np.zeros((4, 4, 3), np.uint8)
    texture[:, :2] = 255
    textured = phongview.render(TRIANGLE, uvs=[[0, 0], [1, 0], [0, 1]], texture=texture,
                                width=64, height=48, view="front", material={"ambient": (1, 1, 1)})
    assert np.asarray(textured)[..., :3].std() > 10
    scene = phongview.Scene.from_mesh(trimesh.creation.box(), width=50, height=40,
                                      lights=(phongview.DirectionalLight(),))
    assert phongview.render(scene).size == (50, 40)


@pytest.mark.parametrize("bad,expected", [
    ((TRIANGLE[0][:, :2], TRIANGLE[1]), "(N, 3)"),
    ((TRIANGLE[0], TRIANGLE[1] + 5), "indices must be in 0..2"),
    ((np.array([[np.nan, 0, 0], [1, 0, 0], [0, 1, 0]]), TRIANGLE[1]), "NaN"),
    (42, "expected a mesh file's path"),
    ((TRIANGLE[0], TRIANGLE[1], "x"), "expected a mesh file's path"),
])
def test_bad_objects_are_one_line(needs_gl, bad, expected):
    with pytest.raises(phongview.PhongviewError) as info:
        phongview.render(bad, width=8, height=8)
    assert expected in str(info.value) and "\n" not in str(info.value)


def test_an_unknown_setting_suggests_the_nearest():
    with pytest.raises(phongview.SceneError, match="did you mean 'width'"):
        phongview.Scene.from_mesh(MODELS / "sphere.obj", widht=4)
    # ... and so does a mistyped key inside a material, camera or light given as a dict
    for settings, nearest in (({"material": {"shine": 3}}, "shininess"),
                              ({"camera": {"positon": (1, 1, 1)}}, "position"),
                              ({"lights": [{"type": "point", "positon": (1, 1, 1)}]},
                               "position")):
        with pytest.raises(phongview.SceneError, match=f"did you mean '{nearest}'"):
            phongview.Scene.from_mesh(MODELS / "sphere.obj", **settings)


def test_lights_may_be_dicts_as_materials_and_cameras_may():
    """``lights=`` takes the scene file's [[light]] tables as dicts, as ``material=`` and
    ``camera=`` take theirs."""
    table = {"type": "point", "position": (1.0, 2.0, 3.0), "diffuse": (0.5, 0.5, 0.5)}
    scene = phongview.Scene.from_mesh(MODELS / "sphere.obj", lights=[table])
    assert scene.lights == (phongview.PointLight(position=(1.0, 2.0, 3.0),
                                                 diffuse=(0.5, 0.5, 0.5)),)
    with pytest.raises(phongview.SceneError, match="expected a list of lights"):
        phongview.Scene.from_mesh(MODELS / "sphere.obj", lights=table)


def test_in_memory_meshes_upload_once_and_again_when_edited(gl):
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=2)
    settings = {"width": 48, "height": 36}
    first = gl.render(sphere, **settings)
    uploads = gl.upload_count
    mesh_before = gl.meshes.get(phongview.Scene.from_mesh(sphere).mesh)
    assert np.array_equal(gl.render(sphere, **settings), first)
    assert gl.meshes.get(phongview.Scene.from_mesh(sphere).mesh) is mesh_before  # no reconversion
    assert gl.upload_count == uploads
    sphere.vertices *= 0.5  # an edit: a new conversion and a new upload
    edited = gl.meshes.get(phongview.Scene.from_mesh(sphere).mesh)
    assert edited is not mesh_before
    arrays = (np.asarray(sphere.vertices), np.asarray(sphere.faces))
    a = gl.meshes.get(phongview.Scene.from_mesh(arrays).mesh)
    assert gl.meshes.get(phongview.Scene.from_mesh(arrays).mesh) is a
    arrays[0][0, 0] += 1.0
    assert gl.meshes.get(phongview.Scene.from_mesh(arrays).mesh) is not a


def test_a_width_or_height_alone_keeps_the_aspect_ratio():
    """Found by a new-user trial: render(mesh, width=640) made 640x600."""
    scene = phongview.default_scene()
    assert (scene.with_settings(width=640).render.height, scene.with_settings(
        height=np.int64(300)).render.width) == (480, 400)
    assert scene.with_settings(width=64, height=64).render.height == 64
    with pytest.raises(phongview.SceneError, match="render.width"):
        scene.with_settings(width=2.5)


@pytest.mark.parametrize("settings", [
    {"material": {"diffuse": np.ones((3, 1))}},
    {"material": {"diffuse": np.array(["a", "b", "c"])}},
    {"camera": {"position": [0, 0, 3], "target": np.zeros((3, 1))}},
    {"lights": [{"type": "directional", "direction": np.ones((3, 1))}]},
    {"material": {"diffuse": np.array(0.5)}},  # 0-d: a __len__ and no length
    {"background": ["1", "0", "0"]},  # strings that look like numbers are no numbers
    {"background": np.zeros(10**6)},  # and the message stays short
])
def test_arrays_of_the_wrong_shape_or_kind_are_one_line(settings):
    """Found by a fuzz run: a (3, 1) array or an array of strings raised numpy's TypeError
    or ValueError from inside the validator."""
    with pytest.raises(phongview.SceneError, match="expected a list of 3 numbers") as info:
        phongview.Scene.from_mesh(MODELS / "sphere.obj", **settings)
    assert "\n" not in str(info.value) and len(str(info.value)) < 200
    assert "got (1, 0, 0)" not in str(info.value)
