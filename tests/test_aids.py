"""The viewer aids (#27): edges, the ground grid, the axis triad and the section plane, each
against the float64 reference or an exact construction, and each costing nothing when off."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import BOUND_LSB, MATERIAL, interior, max_error, save_failure, scene, sphere_arrays

import phongview
from phongview.geometry import shapes
from phongview.geometry.edges import feature_edges
from phongview.io.objects import mesh_from_memory
from phongview.model.aids import axis_triad, clip_plane, grid_plane, grid_spacing
from phongview.model.framing import scene_camera
from phongview.model.reference import render_reference
from phongview.model.transforms import clip_from_world, view_from_world
from phongview.model.variant import Variant
from phongview.scene.data import Aids

SPHERE = shapes.icosphere(3, material=MATERIAL)


def _box(lo=(-0.5, -0.5, -0.5), hi=(0.5, 0.5, 0.5)):
    import trimesh

    t = trimesh.creation.box(bounds=np.array([lo, hi], dtype=float))
    return mesh_from_memory(phongview.MeshSource("box", data=phongview.InMemoryMesh(
        (t.vertices, t.faces))))


def _with_aids(s: phongview.Scene, **aids) -> phongview.Scene:
    return dataclasses.replace(s, aids=Aids(**aids))


# -- edges -----------------------------------------------------------------------------------

@pytest.mark.parametrize("width", [1.0, 2.5])
def test_edges_match_the_reference(gl, width):
    s = _with_aids(scene("srgb", size=(160, 120)), edges="all", edge_width=width,
                   edge_color=(0.9, 0.1, 0.05))
    image = gl.render(s, SPHERE)
    ref = render_reference(s, SPHERE)
    mask = interior(ref.covered)
    plain = render_reference(dataclasses.replace(s, aids=Aids()), SPHERE)
    assert (ref.rgba[mask] != plain.rgba[mask]).any(axis=-1).mean() > 0.2  # edges are there
    error = max_error(image, ref.rgba, mask)
    if error > BOUND_LSB:
        save_failure(f"edges-{width}", image, ref.rgba)
    assert error <= BOUND_LSB


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return np.asarray(np.linalg.norm(p - (a + t[:, None] * ab), axis=1))


def _visible_cube_edges(camera: phongview.Camera, width: int, height: int, lo: float, hi: float
                        ) -> list[tuple[np.ndarray, np.ndarray]]:
    """The cube's edges with a face towards the camera, projected to window pixels (row 0 at
    the top): the lines a feature-edge image must show, and nothing else."""
    bounds = np.array([[lo] * 3, [hi] * 3])
    clip_from = clip_from_world(camera, bounds, width, height)
    eye = np.asarray(camera.position)
    corners = np.array([[x, y, z] for x in (lo, hi) for y in (lo, hi) for z in (lo, hi)])
    edges = set()
    for axis in range(3):
        for side, value in ((-1, lo), (1, hi)):
            normal = np.zeros(3)
            normal[axis] = side
            if normal @ (eye - np.where(normal != 0, value, 0)) <= 0:
                continue  # faces away
            face = [i for i, c in enumerate(corners) if c[axis] == value]
            for i in face:
                for j in face:
                    if i < j and np.sum(corners[i] != corners[j]) == 1:
                        edges.add((i, j))
    out = []
    for i, j in sorted(edges):
        ends = []
        for c in (corners[i], corners[j]):
            x, y, _, w = clip_from @ np.r_[c, 1.0]
            ends.append(np.array([(x / w + 1) / 2 * width, (1 - y / w) / 2 * height]))
        out.append((ends[0], ends[1]))
    return out


def test_feature_edges_of_a_cube_cover_its_projected_edges_and_nothing_else(gl):
    w, h, edge_width = 200, 150, 3.0
    camera = phongview.Camera(position=(1.6, 1.3, 2.2), target=(0.0, 0.0, 0.0))
    cube = _box()
    base = scene("srgb", size=(w, h), camera=camera)
    red = _with_aids(base, edges="feature", edge_width=edge_width, edge_color=(1.0, 0.0, 0.0))
    plain, edged = gl.render(base, cube), gl.render(red, cube)
    covered = render_reference(base, cube).covered
    ys, xs = np.mgrid[0:h, 0:w]
    centres = np.stack([xs.ravel() + 0.5, ys.ravel() + 0.5], axis=1)
    segments = _visible_cube_edges(camera, w, h, -0.5, 0.5)
    assert len(segments) == 9  # three faces in view
    distance = np.min([_segment_distance(centres, a, b) for a, b in segments], axis=0)
    distance = distance.reshape(h, w)
    inside = interior(covered, 2)
    on_line = inside & (distance <= edge_width / 2 - 0.5)
    off_line = covered & (distance >= edge_width / 2 + 1.5)
    assert on_line.sum() > 200 and off_line.sum() > 3000
    assert (edged[on_line][:, :3] == (255, 0, 0)).all()
    assert max_error(edged, plain, off_line) == 0  # the face diagonals are not feature edges


def test_all_edges_add_the_face_diagonals(gl):
    camera = phongview.Camera(position=(1.6, 1.3, 2.2), target=(0.0, 0.0, 0.0))
    base = scene("srgb", size=(200, 150), camera=camera)
    cube = _box()
    feature = gl.render(_with_aids(base, edges="feature", edge_color=(1.0, 0.0, 0.0)), cube)
    every = gl.render(_with_aids(base, edges="all", edge_color=(1.0, 0.0, 0.0)), cube)
    more = (every[..., :3] != feature[..., :3]).any(axis=-1)
    assert more.sum() > 100  # three diagonals, one a face in view
    assert (every[more][:, 0] >= feature[more][:, 0]).all()  # only redder


def test_feature_edges_by_position_crease_and_boundary():
    # Two triangles folded at 90 degrees along a shared edge, with split vertices there.
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0],
                          [0, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    faces = np.array([[0, 1, 2], [3, 4, 5]])
    folded = feature_edges(positions, faces, 30.0)
    assert folded.all()  # the fold is sharper than 30 degrees; the rest is boundary
    assert not feature_edges(positions, faces, 100.0)[0, 2]  # edge 2 -> 0 is the fold
    assert feature_edges(positions, faces, 100.0)[0, :2].all()


# -- section plane ---------------------------------------------------------------------------

def test_clipped_sphere_matches_the_reference_away_from_the_cut(gl):
    s = _with_aids(scene("srgb", size=(200, 150)), clip=(-0.4, 0.3, -1.0, -0.1),
                   cap_color=(0.1, 0.6, 0.9))
    sphere = shapes.icosphere(4, material=MATERIAL)
    image = gl.render(s, sphere)
    ref = render_reference(s, sphere)
    other = render_reference(_with_aids(s, clip=s.aids.clip, cap_color=(0.9, 0.6, 0.1)),
                             sphere)
    cap = (ref.linear != other.linear).any(axis=-1)  # what the cap colour changes
    assert cap.sum() > 2000  # the cut shows the inside
    shades = np.unique(np.round(ref.linear[cap], 4), axis=0)
    assert len(shades) > 10  # lit, not flat
    mask = interior(ref.covered) & (interior(cap) | interior(ref.covered & ~cap))
    error = max_error(image, ref.rgba, mask)
    if error > BOUND_LSB:
        save_failure("clip-sphere", image, ref.rgba)
    assert error <= BOUND_LSB
    whole = render_reference(dataclasses.replace(s, aids=Aids()), sphere)
    assert (ref.covered & ~whole.covered).sum() == 0


def test_clip_axis_names_are_planes_through_the_centre():
    bounds = np.array([[0.0, 2.0, -4.0], [2.0, 6.0, 0.0]])
    assert np.allclose(clip_plane(Aids(clip="x"), bounds), [-1, 0, 0, 1])  # keeps x <= 1
    assert np.allclose(clip_plane(Aids(clip="-y"), bounds), [0, 1, 0, -4])  # keeps y >= 4
    assert np.allclose(clip_plane(Aids(clip=(0, 0, 2, 1)), bounds), [0, 0, 1, 0.5])
    assert clip_plane(Aids(), bounds) is None


def test_clip_and_edges_on_the_aov_and_depth(gl):
    s = _with_aids(scene("srgb", size=(120, 90)), clip="z")
    from phongview.model.reference import render_reference_aovs

    depth, _ = gl.render_aovs(s, SPHERE)
    ref_depth, _ = render_reference_aovs(s, SPHERE)
    both = np.isfinite(depth) & np.isfinite(ref_depth)
    assert (np.isfinite(depth) == np.isfinite(ref_depth)).mean() > 0.99
    assert np.abs(depth[both] - ref_depth[both]).max() < 1e-4


# -- grid ------------------------------------------------------------------------------------

def test_grid_spacing_is_a_power_of_ten_from_the_size():
    assert grid_spacing(2.0) == pytest.approx(0.1)
    assert grid_spacing(4.0) == pytest.approx(1.0)
    assert grid_spacing(3999.0) == pytest.approx(100.0)
    axis, sign, height, _ = grid_plane(np.array([[0, -2, 0], [1, 3, 1]]), "+Y")
    assert (axis, sign, height) == (1, 1.0, -2.0)
    assert grid_plane(np.array([[0, -2, 0], [1, 3, 1]]), "-Z")[:3] == (2, -1.0, 1.0)


def _plane_cells(camera, bounds, w, h, height, spacing):
    """Each pixel centre's ray on the plane y = height, in grid cells (x, z), and the
    cells a pixel spans (as the shader's fwidth)."""
    world_from_clip = np.linalg.inv(clip_from_world(camera, bounds, w, h))
    ys, xs = np.mgrid[0:h + 1, 0:w + 1]
    ndc = np.stack([(xs + 0.5) / w * 2 - 1, 1 - (ys + 0.5) / h * 2,
                    np.ones_like(xs, float), np.ones_like(xs, float)], axis=-1)
    far = ndc @ world_from_clip.T
    eye = np.asarray(camera.position)
    d = far[..., :3] / far[..., 3:] - eye
    t = (height - eye[1]) / d[..., 1]
    hit = eye + t[..., None] * d
    cells = hit[..., [0, 2]] / spacing
    span = np.abs(cells[1:, :-1] - cells[:-1, :-1]) + np.abs(cells[:-1, 1:] - cells[:-1, :-1])
    return cells[:-1, :-1], span, t[:-1, :-1] > 0


def test_grid_lies_on_the_plane_at_the_models_lowest_point(gl):
    w, h = 200, 150
    cube = _box(lo=(-0.5, 0.3, -0.5), hi=(0.5, 1.3, 0.5))
    camera = phongview.Camera(position=(1.5, 2.8, 3.0), target=(0.0, 0.5, 0.0))
    s = _with_aids(scene("srgb", size=(w, h), camera=camera, background=(0.0, 0.0, 0.0)),
                   grid=True)
    image = gl.render(s, cube)
    covered = render_reference(s, cube).covered
    _, _, height, spacing = grid_plane(cube.view_bounds, "+Y")
    assert height == pytest.approx(0.3)
    lit = ~covered & (image[..., :3].max(axis=-1) > 0)
    assert lit.sum() > 1000

    def off_lines(plane_height):
        cells, span, ahead = _plane_cells(camera, cube.view_bounds, w, h, plane_height, spacing)
        to_line = np.abs(cells - np.round(cells))
        near = (to_line <= span * 1.05 + 1e-6).any(axis=-1) & ahead
        return (lit & ~near).sum()

    assert off_lines(height) == 0
    assert off_lines(height + 0.45 * spacing) > 100  # a plane a little off is caught


def test_the_model_occludes_the_grid(gl):
    s = scene("srgb", size=(160, 120), background=(0.0, 0.0, 0.0))
    plain = gl.render(s, SPHERE)
    grid = gl.render(_with_aids(s, grid=True), SPHERE)
    covered = interior(render_reference(s, SPHERE).covered)
    assert max_error(grid, plain, covered) == 0
    assert max_error(grid, plain, ~covered) > 0


# -- axes ------------------------------------------------------------------------------------

def _arm_direction(image: np.ndarray, color: tuple[float, float, float], origin: np.ndarray
                   ) -> np.ndarray:
    from phongview.model.color import linear_to_srgb

    want = np.round(linear_to_srgb(np.asarray(color)) * 255)
    ys, xs = np.nonzero(np.abs(image[..., :3].astype(int) - want).max(axis=-1) <= 2)
    v = np.array([xs.mean() + 0.5 - origin[0], ys.mean() + 0.5 - origin[1]])
    return v / np.linalg.norm(v)


@pytest.mark.parametrize("position", [(0.3, 0.2, 3.0), (2.5, 1.0, -1.0), (-1.0, 2.5, 1.5)])
def test_the_axes_turn_with_the_camera(gl, position):
    w, h = 300, 300
    camera = phongview.Camera(position=position)
    s = _with_aids(scene("srgb", size=(w, h), camera=camera, background=(0.0, 0.0, 0.0)),
                   axes=True)
    image = gl.render(s, SPHERE)
    arms = {label: seg for label, seg, _ in axis_triad(camera, w, h)}
    rotation = view_from_world(camera)[:3, :3]
    from phongview.model.aids import TRIAD_COLORS

    for k, label in enumerate("XYZ"):
        screen = rotation[:, k][:2] * (1, -1)  # camera x right, y up; image rows go down
        if np.linalg.norm(screen) < 0.4:
            continue  # nearly along the view: too short to measure
        origin_ndc = arms[label][0, 0]
        origin = np.array([(origin_ndc[0] + 1) / 2 * w, (1 - origin_ndc[1]) / 2 * h])
        seen = _arm_direction(image, TRIAD_COLORS[k], origin)
        assert seen @ (screen / np.linalg.norm(screen)) > 0.97, label


# -- off costs nothing -----------------------------------------------------------------------

def test_aids_off_compile_nothing_in(gl):
    off, on = Variant(), dataclasses.replace(Variant(), edges=True, clip_plane=True)
    with gl.ctx:
        assert "u_corners" not in gl.program(off) and "u_clip_plane" not in gl.program(off)
        assert "u_corners" in gl.program(on) and "u_clip_plane" in gl.program(on)
    s = scene("srgb", size=(64, 48))
    count = gl.program_count
    gl.render(s, SPHERE)
    gl.render(s, SPHERE)
    assert gl.program_count <= count + 1
    camera = scene_camera(s, SPHERE.view_bounds)
    assert camera == s.camera


# -- settings --------------------------------------------------------------------------------

def test_aids_from_python_and_scene_files(tmp_path):
    from phongview.scene.file import load_scene, scene_to_toml

    s = phongview.Scene().with_settings(edges="feature", grid=True, clip=(1, 0, 0, 0.5),
                                        edge_color=(1, 0, 0))
    assert s.aids == Aids(edges="feature", grid=True, clip=(1.0, 0.0, 0.0, 0.5),
                          edge_color=(1.0, 0.0, 0.0))
    text = scene_to_toml(dataclasses.replace(s, mesh=phongview.MeshSource("m.obj")), tmp_path)
    assert "[aids]" in text
    (tmp_path / "s.toml").write_text(text)
    assert load_scene(tmp_path / "s.toml").aids == s.aids
    plain = scene_to_toml(phongview.Scene(mesh=phongview.MeshSource("m.obj")), tmp_path)
    assert "[aids]" not in plain


@pytest.mark.parametrize(("settings", "message"), [
    ({"edges": "some"}, "aids.edges"),
    ({"edge_width": 0}, "aids.edge_width"),
    ({"clip": (0, 0, 0, 1)}, "must not be zero"),
    ({"clip": "w"}, "aids.clip"),
    ({"clip": (1, 2)}, "aids.clip"),
])
def test_bad_aids_get_one_line(settings, message):
    with pytest.raises(phongview.SceneError, match=message) as info:
        phongview.Scene().with_settings(**settings)
    assert "\n" not in str(info.value)


# -- picking ---------------------------------------------------------------------------------

def _ray_cast(eye, direction, mesh):
    """The nearest hit over every triangle, by the plane and its barycentric solve (not the
    picker's Moller-Trumbore): (t, global triangle)."""
    corners = np.concatenate([s.positions[s.indices] for s in mesh.surfaces])
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    n = np.cross(b - a, c - a)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.einsum("ij,ij->i", a - eye, n) / (n @ direction)
    p = eye + t[:, None] * direction
    inside = np.ones(len(t), bool)
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", np.cross(v - u, p - u), n) >= -1e-12 * (n * n).sum(1)
    t = np.where(inside & (t > 0), t, np.inf)
    return float(t.min()), int(np.argmin(t))


@pytest.mark.parametrize("clip", [None, "x"])
def test_picks_agree_with_a_ray_cast(needs_gl, clip):
    from phongview.model.pick import pixel_ray

    sphere = shapes.icosphere(3, material=MATERIAL)
    s = scene("srgb", size=(160, 120))
    if clip:
        s = _with_aids(s, clip=clip)
    depth, _ = needs_gl.render_aovs(s, sphere)
    from phongview.model.pick import pick_at

    extent = float(np.linalg.norm(np.subtract(*sphere.view_bounds)))
    picked = caps = 0
    for x, y in [(80, 60), (60, 40), (100, 75), (70, 90), (95, 50), (120, 60)]:
        found = pick_at(s, sphere, x, y, float(depth[y, x]))
        if not np.isfinite(depth[y, x]):
            assert found is None
            continue
        assert found is not None
        eye, direction = pixel_ray(s, sphere, x, y)
        t, triangle = _ray_cast(eye, direction, sphere)
        if clip is None:
            assert found.triangle == triangle
            assert np.linalg.norm(np.subtract(found.point, eye + t * direction)) <= 1e-9 * extent
        surface = sphere.surfaces[found.surface]
        a, b, c = surface.positions[surface.indices[found.triangle]]
        n = np.cross(b - a, c - a)
        if found.on_cap:  # seen through the cut: on the section plane
            plane = clip_plane(s.aids, sphere.view_bounds)
            assert abs(np.asarray(found.point) @ plane[:3] + plane[3]) <= 1e-9 * extent
            caps += 1
            continue
        assert abs((np.asarray(found.point) - a) @ n) / np.linalg.norm(n) <= 1e-9 * extent
        gaps = np.linalg.norm(surface.positions[surface.indices[found.triangle]]
                              - found.point, axis=1)
        assert found.vertex_distance == pytest.approx(gaps.min())
        picked += 1
    assert picked >= (4 if clip is None else 2)
    assert caps == 0 if clip is None else caps >= 1


def test_pick_from_python_and_its_measure(needs_gl):
    from phongview.model.pick import distance

    a = phongview.pick(SPHERE_FILE_FREE, 80, 60, width=160, height=120)
    b = phongview.pick(SPHERE_FILE_FREE, 60, 40, width=160, height=120)
    assert np.linalg.norm(a.point) == pytest.approx(1.0, abs=0.02)  # on the unit sphere
    assert distance(a, b) == pytest.approx(np.linalg.norm(np.subtract(a.point, b.point)))
    assert "nearest vertex" in a.lines()[1]
    with pytest.raises(phongview.PhongviewError, match="no surface at pixel 0,0"):
        phongview.pick(SPHERE_FILE_FREE, 0, 0, width=160, height=120)
    with pytest.raises(phongview.PhongviewError, match="outside"):
        phongview.pick(SPHERE_FILE_FREE, 500, 0, width=160, height=120)


SPHERE_FILE_FREE = sphere_arrays()


def test_the_aids_flags(needs_gl, tmp_path):
    from phongview.cli.flags import scene_options
    from phongview.cli.main import build_parser

    args = build_parser().parse_args(["render", "m.obj", "--edges", "--edge-width", "2",
                                      "--edge-color", "1,0,0", "--grid", "--axes",
                                      "--clip", "0,0,1,-0.5"])
    options = scene_options(args)
    assert (options.edges, options.edge_width, options.edge_color, options.grid,
            options.axes, options.clip) == ("all", 2.0, (1.0, 0.0, 0.0), True, True,
                                            (0.0, 0.0, 1.0, -0.5))
    assert scene_options(build_parser().parse_args(["render", "--edges", "feature", "--clip",
                                                    "-y"])).clip == "-y"
    import subprocess
    import sys

    for bad, said in ((["--clip", "0,0,0,1"], "must not be zero"), (["--clip", "w"], "--clip"),
                      (["--edges", "some"], "--edges"), (["--edge-width", "0"], "width")):
        proc = subprocess.run([sys.executable, "-m", "phongview", "render", *bad, "-o",
                               str(tmp_path / "x.png")], capture_output=True, text=True,
                              timeout=60)
        assert proc.returncode != 0 and said in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    out = tmp_path / "aids.png"
    proc = subprocess.run([sys.executable, "-m", "phongview", "render", "--edges", "feature",
                           "--grid", "--axes", "--clip", "x", "--size", "160x120", "-o",
                           str(out)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and out.is_file(), proc.stderr


def test_a_probe_names_the_nearest_vertex_as_a_pick_does(needs_gl):
    from phongview.model.pick import pick_at
    from phongview.model.probe import probe_reference

    s = scene("srgb", size=(160, 120))
    depth, _ = needs_gl.render_aovs(s, SPHERE)
    found = pick_at(s, SPHERE, 80, 60, float(depth[60, 80]))
    probed = probe_reference(s, SPHERE, 80, 60)
    assert found is not None and probed.vertex == found.vertex
    assert probed.triangle == found.triangle
    assert "nearest vertex" in probed.lines()[1]
