"""Point clouds and line sets (#27): PLY, XYZ and OBJ files without faces render as lit round
points, an OBJ's ``l`` elements and trimesh's Path3D as lines; framing, the mask and depth
AOVs and batch cover them; a cloud of one point, or of NaNs, gets one line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import interior

import phongview
from phongview.io.loading import load_mesh
from phongview.model.reference import render_reference

SHARED = Path(__file__).resolve().parents[2] / "shared" / "models" / "trimesh"


def _sphere():
    import trimesh

    return trimesh.creation.icosphere(3)


def _write_ply_points(path: Path, points: np.ndarray, colors: np.ndarray | None = None) -> Path:
    head = ["ply", "format ascii 1.0", f"element vertex {len(points)}",
            "property float x", "property float y", "property float z"]
    if colors is not None:
        head += ["property uchar red", "property uchar green", "property uchar blue"]
    rows = [" ".join(f"{v:.9g}" for v in p) + ("" if colors is None else " " + " ".join(
        str(int(c)) for c in colors[i])) for i, p in enumerate(points)]
    path.write_text("\n".join([*head, "end_header", *rows]) + "\n")
    return path


def test_a_cloud_of_a_spheres_vertices_fills_its_silhouette_within_the_point_radius(needs_gl):

    sphere = _sphere()
    settings = {"width": 240, "height": 180, "msaa": 0, "view": "front"}
    solid = phongview.as_scene((sphere.vertices, sphere.faces), **settings)
    cloud = phongview.as_scene(phongview.InMemoryMesh(
        __import__("trimesh").PointCloud(sphere.vertices)), **settings)
    cloud_mesh = needs_gl.meshes.get(cloud.mesh)
    solid_mesh = needs_gl.meshes.get(solid.mesh)
    assert cloud_mesh.described() == f"{len(sphere.vertices):,} points (a point cloud)"
    covered = render_reference(solid, solid_mesh).covered
    depth, normal = needs_gl.render_aovs(cloud, cloud_mesh)
    mask = np.isfinite(depth)
    assert mask[interior(covered, 2)].all()  # no hole inside the silhouette
    # Outside it by no more than a point's radius in pixels (and a pixel's rounding).
    from scipy.ndimage import distance_transform_edt

    outside = distance_transform_edt(~covered)
    camera = phongview.model.framing.scene_camera(cloud, cloud_mesh.view_bounds)
    distance = np.linalg.norm(camera.position)
    radius_px = cloud_mesh.surfaces[0].point_radius * 180 / (
        2 * np.tan(np.radians(camera.fov_y) / 2) * (distance - 1.0))
    assert outside[mask].max() <= radius_px + 1.5
    assert np.allclose(np.linalg.norm(normal[mask], axis=1), 1.0, atol=1e-3)
    image = needs_gl.render(cloud, cloud_mesh)
    background = needs_gl.render(cloud.with_settings(width=240), cloud_mesh)[0, 0]
    assert (image[mask][:, :3] != background[:3]).any(axis=1).mean() > 0.99  # lit


def test_point_clouds_from_ply_xyz_and_obj_files(needs_gl, tmp_path):
    rng = np.random.default_rng(3)
    points = rng.normal(size=(200, 3))
    colors = rng.integers(0, 255, size=(200, 3))
    ply = _write_ply_points(tmp_path / "cloud.ply", points, colors)
    xyz = tmp_path / "cloud.xyz"
    xyz.write_text("\n".join(" ".join(f"{v:.6f}" for v in p) for p in points) + "\n")
    obj = tmp_path / "cloud.obj"
    obj.write_text("\n".join("v " + " ".join(f"{v:.6f}" for v in p) for p in points) + "\n")
    for path in (ply, xyz, obj):
        mesh = load_mesh(phongview.MeshSource(path))
        assert mesh.described() == "200 points (a point cloud)", path
        image = np.asarray(phongview.render(path, width=160, height=120))
        assert (image[..., :3] != image[0, 0, :3]).any(axis=-1).sum() > 300, path
    colored = load_mesh(phongview.MeshSource(ply)).surfaces[0]
    assert colored.colors is not None  # vertex colours are kept


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/models is not beside the checkout")
@pytest.mark.parametrize("name", ["points_ascii.ply", "points_cloudcompare.xyz"])
def test_the_shared_point_clouds_render(needs_gl, name, tmp_path):
    out = tmp_path / "out.png"
    proc = subprocess.run([sys.executable, "-m", "phongview", "render", str(SHARED / name),
                           "-o", str(out), "--size", "200x150"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    image = np.asarray(__import__("PIL.Image").Image.open(out).convert("RGB"))
    assert (image != image[0, 0]).any(axis=-1).sum() > 20


def test_an_obj_of_l_lines_renders_as_lines_of_the_width_asked(needs_gl, tmp_path):
    obj = tmp_path / "square.obj"
    obj.write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nl 1 2 3 4 1\n")
    mesh = load_mesh(phongview.MeshSource(obj))
    assert mesh.described() == "4 line segments (lines)"
    camera = phongview.Camera(position=(0.0, 0.0, 4.0))
    widths = {}
    for width in (1.0, 5.0):
        image = np.asarray(phongview.render(obj, width=200, height=200, msaa=0, camera=camera,
                                            line_width=width, background=(0, 0, 0)))
        lit = image[..., :3].max(axis=-1) > 0
        column = lit[:, 100]  # crosses the top and bottom sides
        widths[width] = column.sum() / 2
        assert not lit[60:140, 60:140].any()  # nothing inside the square
    assert widths[1.0] == pytest.approx(1, abs=0.5)
    assert widths[5.0] == pytest.approx(5, abs=1)


def test_a_path3d_renders_as_lines(needs_gl):
    import trimesh

    box = trimesh.creation.box()
    path = trimesh.load_path(box.vertices[box.edges_unique])
    image = np.asarray(phongview.render(path, width=160, height=120, background=(0, 0, 0)))
    assert (image[..., :3].max(axis=-1) > 0).sum() > 300


def _render_cli(*args):
    return subprocess.run([sys.executable, "-m", "phongview", "render", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def test_a_cloud_of_one_point_or_of_nans_gets_one_line(needs_gl, tmp_path):
    one = _write_ply_points(tmp_path / "one.ply", np.array([[1.0, 2.0, 3.0]]))
    nans = tmp_path / "nans.xyz"
    nans.write_text("nan nan nan\nnan 1 2\n")
    for path, said in ((one, "a point cloud of one point"),
                       (nans, "a point cloud with no finite points")):
        proc = _render_cli(path, "-o", tmp_path / "x.png")
        assert proc.returncode != 0
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and said in lines[0], proc.stderr
        assert not (tmp_path / "x.png").exists()


def test_batch_renders_a_point_cloud_with_its_depth(needs_gl, tmp_path):
    sphere = _sphere()
    ply = _write_ply_points(tmp_path / "in" / "cloud.ply", sphere.vertices) if (
        tmp_path / "in").mkdir() is None else None
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "phongview", "batch", str(ply), "-o", str(out),
                           "--views", "front", "--size", "96x72", "--aov", "depth",
                           "--workers", "1"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    depth = np.load(next(out.rglob("*depth*.npy")))
    assert np.isfinite(depth).mean() > 0.2


def test_a_section_cuts_points_lines_and_their_depth(needs_gl, tmp_path):
    import trimesh

    cloud = trimesh.PointCloud(trimesh.creation.icosphere(3).vertices)
    whole = phongview.as_scene(phongview.InMemoryMesh(cloud), width=120, height=90, msaa=0,
                               view="front")
    cut = whole.with_settings(clip="x")  # the +X half cut away
    mesh = needs_gl.meshes.get(whole.mesh)
    depth_whole, _ = needs_gl.render_aovs(whole, mesh)
    depth_cut, _ = needs_gl.render_aovs(cut, mesh)
    assert np.isfinite(depth_whole[:, 70:]).sum() > 200
    assert np.isfinite(depth_cut[:, 75:]).sum() == 0  # the right half: gone in the mask too
    obj = tmp_path / "bar.obj"
    obj.write_text("v -1 0 0\nv 1 0 0\nl 1 2\n")
    lines = phongview.as_scene(obj, width=120, height=90, msaa=0, view="front",
                               background=(0, 0, 0), line_width=3)
    drawn = np.asarray(phongview.render(lines))[..., :3].max(axis=-1) > 0
    clipped = np.asarray(phongview.render(lines.with_settings(clip="x")))[..., :3].max(-1) > 0
    assert drawn[:, 80:].any() and not clipped[:, 70:].any() and clipped[:, :50].any()


def test_a_pick_on_a_point_in_front_of_a_triangle_is_no_triangle_behind(needs_gl):
    import trimesh

    from phongview.model.pick import pick_at

    quad = trimesh.Trimesh([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], [[0, 1, 2],
                                                                               [0, 2, 3]])
    points = trimesh.PointCloud([[0.0, 0.0, 0.5], [0.5, 0.5, 0.5]])
    scene = phongview.as_scene(trimesh.Scene([quad, points]), width=120, height=90, msaa=0,
                               view="front", point_size=20)
    mesh = needs_gl.meshes.get(scene.mesh)
    depth, _ = needs_gl.render_aovs(scene, mesh)
    y, x = np.unravel_index(np.argmin(np.where(np.isfinite(depth), depth, np.inf)),
                            depth.shape)
    assert pick_at(scene, mesh, int(x), int(y), float(depth[y, x])) is None  # a point there
    assert pick_at(scene, mesh, 5, 5, float(depth[5, 5])) is not None or not np.isfinite(
        depth[5, 5])


def test_the_widget_saves_a_point_cloud_as_one(needs_gl, tmp_path):
    import trimesh

    from phongview.io.loading import load_mesh

    view = phongview.show(trimesh.PointCloud(trimesh.creation.icosphere(2).vertices))
    try:
        view.save(tmp_path / "cloud.toml")
    finally:
        view.close()
    saved = phongview.load_scene(tmp_path / "cloud.toml")
    assert load_mesh(saved.mesh).described() == "162 points (a point cloud)"


def test_a_turntable_of_a_point_cloud_and_of_lines(needs_gl, tmp_path):
    import trimesh

    cloud = trimesh.PointCloud(trimesh.creation.icosphere(2).vertices)
    frames = phongview.turntable(cloud, frames=3, width=80, height=60, msaa=0)
    assert frames is not None and len(frames) == 3
    for frame in frames:
        assert (frame[..., :3] != frame[0, 0, :3]).any(axis=-1).sum() > 300
    obj = tmp_path / "square.obj"
    obj.write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nl 1 2 3 4 1\n")
    out = tmp_path / "turn.gif"
    assert phongview.turntable(obj, frames=3, width=80, height=60, output=out) is None
    assert out.stat().st_size > 0
