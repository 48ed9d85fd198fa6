"""The first image of anyone's file looks right with no flags: lights that face the camera,
hard edges kept, tight framing, textures in shadow, tiny and degenerate meshes."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import BOUND_LSB, interior, max_error

import phongview
from phongview.geometry import shapes
from phongview.geometry.mesh import Mesh, Surface, Texture
from phongview.io.loading import load_mesh
from phongview.model.framing import FILL
from phongview.model.reference import render_reference
from phongview.resources import asset_dir
from phongview.scene.data import CAMERA_RIG, VIEW_NAMES
from phongview.scene.file import default_scene, parse_scene

SHARED = Path(__file__).resolve().parents[2] / "shared" / "models"
BACKGROUND = (0.0, 0.0, 0.0)
#: The silhouette must fill at least this share of the image's width or height (the issue's
#: bound; the framing aims at FILL).
MIN_COVERAGE = 0.7


def _as_cli(path: Path, size=(160, 120), view="iso", msaa=0) -> phongview.Scene:
    """``phongview render PATH --size WxH --view VIEW`` as a scene, on a black background."""
    scene = default_scene(path)
    render = dataclasses.replace(scene.render, width=size[0], height=size[1], msaa=msaa,
                                 background=BACKGROUND)
    return dataclasses.replace(scene, render=render, framing=phongview.Framing(view=view))


def _covered(image: np.ndarray) -> np.ndarray:
    return np.any(image[..., :3] != 0, axis=-1)


# -- 1. lights that face the camera -------------------------------------------------------

def test_a_mesh_alone_gets_the_camera_rig():
    assert default_scene(asset_dir() / "cow.obj").lights == CAMERA_RIG
    assert phongview.Scene().lights == CAMERA_RIG
    only_mesh = parse_scene({"mesh": {"path": "x.obj"}}, Path("/tmp"))
    assert only_mesh.lights == CAMERA_RIG
    assert all(light.space == "camera" for light in CAMERA_RIG)


def test_stated_lights_are_kept_exactly_and_the_rig_is_asked_for_by_key():
    light = {"type": "point", "position": [1.0, 2.0, 3.0]}
    own = parse_scene({"light": [light]}, Path("/tmp"))
    assert own.lights == (phongview.PointLight(position=(1.0, 2.0, 3.0)),)
    both = parse_scene({"light_rig": True, "light": [light]}, Path("/tmp"))
    assert both.lights == own.lights + CAMERA_RIG
    assert parse_scene({"light": []}, Path("/tmp")).lights == ()
    assert parse_scene({"light_rig": False}, Path("/tmp")).lights == ()
    cow = phongview.load_scene(asset_dir() / "default.toml")
    assert len(cow.lights) == 2 and all(li.space == "world" for li in cow.lights)


def test_an_unlit_scene_stays_unlit_when_saved(tmp_path):
    scene = phongview.Scene(lights=())
    phongview.save_scene(scene, tmp_path / "s.toml")
    assert phongview.load_scene(tmp_path / "s.toml").lights == ()
    phongview.save_scene(phongview.Scene(), tmp_path / "r.toml")
    assert phongview.load_scene(tmp_path / "r.toml").lights == CAMERA_RIG


@pytest.mark.parametrize("view", VIEW_NAMES)
def test_the_sphere_facing_the_camera_is_lit_from_every_view(gl, view):
    """The centre of the silhouette gets light from the rig, not the ambient term alone."""
    sphere = shapes.icosphere(3)
    lit = phongview.Scene(framing=phongview.Framing(view=view),
                          render=phongview.RenderSettings(width=120, height=90, msaa=0,
                                                          background=BACKGROUND))
    unlit = dataclasses.replace(lit, lights=())
    image, ambient = gl.render(lit, sphere), gl.render(unlit, sphere)
    rows, cols = np.nonzero(_covered(ambient))
    y, x = int(rows.mean()), int(cols.mean())
    assert int(image[y, x, :3].max()) > int(ambient[y, x, :3].max()) + 40, view


def test_camera_space_lights_follow_the_camera(gl):
    """A head light (camera space, shining along the view) puts the sphere's brightest point
    at the silhouette's centre whichever way the camera looks."""
    head = phongview.DirectionalLight(direction=(0.0, 0.0, -1.0), specular=(0.2, 0.2, 0.2),
                                      space="camera")
    sphere = shapes.icosphere(4)
    for position in ((0.0, 0.0, 4.0), (4.0, 0.0, 0.0), (2.0, 3.0, -1.0)):
        scene = phongview.Scene(lights=(head,), camera=phongview.Camera(position=position),
                                render=phongview.RenderSettings(width=81, height=81, msaa=0))
        image = gl.render(scene, sphere)
        ref = render_reference(scene, sphere)
        assert max_error(image, ref.rgba, interior(ref.covered)) <= BOUND_LSB
        y, x = np.unravel_index(np.argmax(ref.linear[..., 0]), ref.linear.shape[:2])
        assert abs(x - 40) <= 2 and abs(y - 40) <= 2, (position, x, y)


# -- 2. hard edges kept -------------------------------------------------------------------

def test_auto_normals_keep_a_cube_stl_hard(gl, tmp_path):
    import trimesh

    path = tmp_path / "cube.stl"
    trimesh.creation.box().export(path)
    auto = load_mesh(phongview.MeshSource(path))
    flat = load_mesh(phongview.MeshSource(path, normals="flat"))
    scene = _as_cli(path)
    a, f = gl.render(scene, auto), gl.render(scene, flat)
    diff = np.abs(a[..., :3].astype(int) - f[..., :3].astype(int)).max(-1)
    assert (diff <= 1).mean() >= 0.99
    smooth = gl.render(scene, load_mesh(phongview.MeshSource(path, normals="smooth")))
    assert (np.abs(smooth[..., :3].astype(int) - f[..., :3].astype(int)).max(-1) > 8).mean() > 0.1


def test_crease_angle_flag_and_smooth_override(tmp_path, capsys):
    from phongview.cli.flags import resolve_scene
    from phongview.cli.main import build_parser

    args = build_parser().parse_args(["render", str(tmp_path / "m.stl"), "--crease-angle", "60"])
    assert resolve_scene(args).mesh.crease_angle == 60.0
    with pytest.raises(SystemExit):
        build_parser().parse_args(["render", "m.stl", "--crease-angle", "200"])
    assert "degrees" in capsys.readouterr().err


# -- 3. textures reach the shadows ---------------------------------------------------------

def test_the_texture_modulates_the_ambient_term(gl):
    """Lit by the ambient term alone, a textured quad shows its texture (k_a times the
    texture), in the GL as in the reference."""
    rng = np.random.default_rng(3)
    texels = np.repeat(np.repeat(rng.integers(0, 256, (4, 4, 4), dtype=np.uint8), 1, 0), 1, 1)
    texels[..., 3] = 255
    plane = shapes.plane(2.0, 4)
    s = plane.surfaces[0]
    material = phongview.Material((0.8, 0.8, 0.8), (0.5, 0.5, 0.5), (0.0, 0.0, 0.0), 1.0)
    textured = Mesh((Surface(s.positions, s.normals, s.indices, material,
                             uvs=(s.positions[:, :2] + 1.0) / 2.0, texture=Texture(texels)),))
    scene = phongview.Scene(lights=(), ambient=phongview.AmbientLight((1.0, 1.0, 1.0)),
                            camera=phongview.Camera(position=(0.0, 0.0, 2.6)),
                            render=phongview.RenderSettings(width=96, height=96, msaa=0))
    image, ref = gl.render(scene, textured), render_reference(scene, textured)
    inside = interior(ref.covered, margin=2)
    assert max_error(image, ref.rgba, inside) <= BOUND_LSB
    assert image[inside][:, :3].std() > 20  # the texture, not one flat grey


# -- 4. tight framing -----------------------------------------------------------------------

def _rod(tmp_path: Path) -> Path:
    import trimesh

    path = tmp_path / "rod.stl"
    trimesh.creation.cylinder(radius=0.02, height=3.0, sections=24).export(path)
    return path


FRAMED = {
    "cow": lambda tmp: asset_dir() / "cow.obj",
    "rod": _rod,
    "bunny": lambda tmp: SHARED / "common3d" / "stanford-bunny.obj",
}


@pytest.mark.parametrize("size", [(160, 120), (90, 160)], ids=["landscape", "portrait"])
@pytest.mark.parametrize("name", sorted(FRAMED))
def test_the_silhouette_fills_the_frame_from_every_view(gl, tmp_path, name, size):
    path = FRAMED[name](tmp_path)
    if not path.exists():
        pytest.skip(f"{path} is not here (../shared/models is not beside this checkout)")
    mesh = load_mesh(phongview.MeshSource(path))
    for view in VIEW_NAMES:
        covered = _covered(gl.render(_as_cli(path, size, view), mesh))
        rows, cols = np.nonzero(covered)
        fill = max((np.ptp(cols) + 1) / size[0], (np.ptp(rows) + 1) / size[1])
        assert fill >= MIN_COVERAGE, (view, fill)
        border = np.r_[covered[0], covered[-1], covered[:, 0], covered[:, -1]]
        assert not border.any(), f"{view}: the model touches the border"


def test_the_viewer_and_render_share_one_framing():
    """The viewer fits the part of the window beside its panel with the same maths."""
    from phongview.model.framing import frame_points, view_axes

    points = np.random.default_rng(0).normal(size=(500, 3)) * (3.0, 1.0, 0.5)
    full = frame_points(points, *view_axes("iso"), aspect=1.5)
    beside = frame_points(points, *view_axes("iso"), aspect=1.5, region=(-0.2, 1.0))
    assert full != beside and beside.fov_y == full.fov_y
    for camera, (low, high) in ((full, (-FILL, FILL)), (beside, (-0.2 * FILL, FILL))):
        from phongview.model.transforms import clip_from_world

        bounds = np.array([points.min(0), points.max(0)])
        clip = np.c_[points, np.ones(len(points))] @ clip_from_world(camera, bounds, 150, 100).T
        x = clip[:, 0] / clip[:, 3]
        assert x.min() >= low - 1e-9 and x.max() <= high + 1e-9


# -- 5. tiny, shifted, scaled and flat meshes ------------------------------------------------

TINY = {
    "triangle": ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[1, 2, 3]]),
    "quad": ([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[1, 2, 3], [1, 3, 4]]),
    "tetrahedron": ([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
                    [[1, 3, 2], [1, 2, 4], [1, 4, 3], [2, 3, 4]]),
}


def _obj(path: Path, vertices, faces) -> Path:
    lines = [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in vertices]
    lines += [f"f {a} {b} {c}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("name", sorted(TINY))
@pytest.mark.parametrize("shift,scale", [(0.0, 1.0), (100.0, 1.0), (1e6, 1.0), (0.0, 1e-6),
                                         (0.0, 1e6), (1e6, 1e-3)])
def test_tiny_meshes_render_anywhere_at_any_scale(gl, tmp_path, name, shift, scale):
    vertices, faces = TINY[name]
    v = np.asarray(vertices, dtype=np.float64) * scale + shift
    path = _obj(tmp_path / f"{name}.obj", v, faces)
    covered = _covered(gl.render(_as_cli(path), load_mesh(phongview.MeshSource(path))))
    rows, cols = np.nonzero(covered)
    assert len(rows) > 0, "nothing drawn"
    assert max((np.ptp(cols) + 1) / 160, (np.ptp(rows) + 1) / 120) >= MIN_COVERAGE
    assert not np.r_[covered[0], covered[-1], covered[:, 0], covered[:, -1]].any()


@pytest.mark.parametrize("view", ["iso", "front", "side"])
def test_a_flat_mesh_frames(gl, tmp_path, view):
    """Zero extent on one axis (a plane in z = 0): framed from a view that sees its face,
    and not collapsed from one that sees it edge on."""
    plane = shapes.plane(2.0, 4).surfaces[0]
    path = _obj(tmp_path / "plane.obj", plane.positions, plane.indices + 1)
    covered = _covered(gl.render(_as_cli(path, view=view), load_mesh(phongview.MeshSource(path))))
    rows, cols = np.nonzero(covered)
    if view == "side":  # edge on: a line, or nothing, but never an error
        return
    assert max((np.ptp(cols) + 1) / 160, (np.ptp(rows) + 1) / 120) >= MIN_COVERAGE


def test_a_shifted_triangle_renders_from_the_cli(needs_gl, tmp_path):
    path = _obj(tmp_path / "t.obj", np.asarray(TINY["triangle"][0], float) + 100.0,
                TINY["triangle"][1])
    out = tmp_path / "t.png"
    proc = subprocess.run([sys.executable, "-m", "phongview", "render", str(path), "-o",
                           str(out), "--size", "64x48"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    from PIL import Image

    assert _covered(np.asarray(Image.open(out).convert("RGBA"))[..., :3] - 13).any()


# -- 6. degenerate meshes -------------------------------------------------------------------

def _cli(args, tmp_path):
    env = {**os.environ, "PHONGVIEW_DEBUG": ""}
    return subprocess.run([sys.executable, "-m", "phongview", *args], capture_output=True,
                          text=True, timeout=120, env=env, cwd=tmp_path)


def test_collinear_faces_are_one_line_and_no_file(tmp_path):
    # On one line, up to rounding: the cross products are tiny but not zero.
    points = [np.array([0.1, 0.7, 0.3]) * k for k in (1.0, 2.3, 3.7, 5.1)]
    path = _obj(tmp_path / "line.obj", points, [[1, 2, 3], [2, 3, 4]])
    out = tmp_path / "line.png"
    proc = _cli(["render", str(path), "-o", str(out)], tmp_path)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode != 0 and len(lines) == 1, proc.stderr
    assert "no face with non-zero area" in lines[0]
    assert not out.exists() and list(tmp_path.iterdir()) == [path]


def test_some_zero_area_faces_render_the_rest_and_warn(needs_gl, tmp_path):
    path = _obj(tmp_path / "mixed.obj", [[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]],
                [[1, 2, 3], [1, 2, 4]])  # the second face lies on the x axis
    out = tmp_path / "mixed.png"
    proc = _cli(["render", str(path), "-o", str(out), "--size", "64x48"], tmp_path)
    assert proc.returncode == 0 and out.exists(), proc.stderr
    assert "1 of 2 faces have zero area" in proc.stderr


def test_view_and_up_flags_apply_to_the_default_scene():
    """--view and --up are not silently ignored where the scene has a camera: they frame it."""
    from phongview.cli.flags import resolve_scene
    from phongview.cli.main import build_parser

    plain = resolve_scene(build_parser().parse_args(["render"]))
    assert plain.camera is not None  # the cow's own camera
    top = resolve_scene(build_parser().parse_args(["render", "--view", "top", "--up", "+Z"]))
    assert top.camera is None and (top.framing.view, top.framing.up) == ("top", "+Z")
