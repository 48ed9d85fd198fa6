"""``phongview batch``: outputs per item and view, cameras other tools read, resume, bad
items, and workers that die or hang."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import phongview
from phongview.model.views import fibonacci_views, parse_views

ROOT = Path(__file__).resolve().parent.parent
MODELS = Path(__file__).parent / "models"
SIZE = "96x72"


def batch(*args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """``phongview batch ARGS`` in a session of its own, small, without MSAA and on two
    workers unless ARGS say otherwise (they come last: the last of a flag wins). Past
    ``timeout`` the whole session is killed and the test fails: ``subprocess.run`` kills
    only the child and then waits with no limit for its pipes, which a process left behind
    would hold open for ever (a suite run hung so once, in this file)."""
    command = [sys.executable, "-m", "phongview", "batch", "--size", SIZE, "--msaa", "0",
               "--workers", "2", *args]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate(timeout=30)
        raise AssertionError(f"batch {' '.join(args)} ran past {timeout} s: {err}") from None
    return subprocess.CompletedProcess(command, proc.returncode, out, err)


def _index(out: Path) -> dict[str, dict]:
    return {r["id"]: r for r in map(json.loads, (out / "index.jsonl").read_text().splitlines())}


def test_each_view_is_its_cameras_render(needs_gl, gl, tmp_path):
    out = tmp_path / "out"
    began = time.time()
    proc = batch(str(MODELS / "featuretype.STL"), str(MODELS / "sphere.obj"), "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    index = _index(out)
    assert set(index) == {"featuretype.STL", "sphere.obj"}
    assert all(r["status"] == "ok" and r["views"] == 4 and r["worker"] for r in index.values())
    assert all(began <= r["finished"] <= time.time() for r in index.values())  # Unix time
    records = json.loads((out / "featuretype.STL" / "cameras.json").read_text())
    scene = phongview.Scene.from_mesh(MODELS / "featuretype.STL", width=96, height=72, msaa=0)
    distances = set()
    for record in records:
        image = np.asarray(Image.open(out / "featuretype.STL" / f"{record['view']}.png")
                           .convert("RGBA"))
        camera = phongview.Camera(**record["phongview"])
        assert np.array_equal(image, gl.render(scene, camera=camera)), record["view"]
        distances.add(round(float(np.linalg.norm(np.subtract(camera.position,
                                                            camera.target))), 9))
    assert len(distances) == 1  # one distance for all views: depths compare
    nerf = json.loads((out / "featuretype.STL" / "transforms.json").read_text())
    assert len(nerf["frames"]) == 4 and nerf["frames"][0]["file_path"] == "front.png"


def test_the_camera_conventions_agree(tmp_path, needs_gl):
    """OpenCV K and world_from_camera, and the OpenGL matrix, put a world point on the same
    pixel as phongview's own projection."""
    from phongview.model.cameras import camera_record
    from phongview.model.transforms import clip_from_world

    camera = phongview.Camera(position=(2.0, 1.0, 3.0), target=(0.1, -0.2, 0.0))
    bounds = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]])
    record = camera_record(camera, bounds, 160, 120)
    point = np.array([0.3, 0.4, -0.2, 1.0])
    clip = clip_from_world(camera, bounds, 160, 120) @ point
    col, row_up = (clip[:2] / clip[3] + 1.0) / 2.0 * (160, 120)  # edge-based, row 0 at bottom
    in_cv = np.linalg.inv(np.array(record["world_from_camera_opencv"])) @ point
    u, v, w = np.array(record["K"]) @ in_cv[:3]
    assert in_cv[2] > 0 and np.allclose((u / w + 0.5, v / w + 0.5), (col, 120 - row_up))
    in_gl = np.linalg.inv(np.array(record["world_from_camera_opengl"])) @ point
    assert in_gl[2] < 0 and np.allclose(in_gl[:3] * (1, -1, -1), in_cv[:3])


def test_resume_skips_finished_items_and_overwrite_redoes_them(needs_gl, tmp_path):
    out = tmp_path / "out"
    assert batch(str(MODELS / "featuretype.STL"), "-o", str(out)).returncode == 0
    marker = out / "featuretype.STL" / "cameras.json"
    first = marker.stat().st_mtime_ns
    (out / "fuze.obj").mkdir()  # a half-done item: images, but no cameras.json
    Image.new("RGB", (4, 4)).save(out / "fuze.obj" / "front.png")
    proc = batch(str(MODELS / "featuretype.STL"), str(MODELS / "fuze.obj"), "-o", str(out))
    assert proc.returncode == 0 and "1 skipped" in proc.stderr
    assert marker.stat().st_mtime_ns == first and _index(out)["featuretype.STL"]["skipped"]
    assert Image.open(out / "fuze.obj" / "front.png").size == (96, 72)  # rendered again
    assert batch(str(MODELS / "featuretype.STL"), "-o", str(out), "--overwrite").returncode == 0
    assert marker.stat().st_mtime_ns != first
    # Other settings into the same folder: the item is made again, with a warning, and a
    # rerun with those settings skips it.
    second = marker.stat().st_mtime_ns
    proc = batch(str(MODELS / "featuretype.STL"), "-o", str(out), "--views", "front,top")
    assert proc.returncode == 0
    assert "1 item was made with other settings: rendering it again" in proc.stderr
    assert marker.stat().st_mtime_ns != second
    assert not (out / "featuretype.STL" / "front.png").stat().st_mtime_ns < second
    proc = batch(str(MODELS / "featuretype.STL"), "-o", str(out), "--views", "front,top")
    assert "1 skipped" in proc.stderr and "other settings" not in proc.stderr


def test_a_bad_item_does_not_stop_the_batch(needs_gl, tmp_path):
    bad = tmp_path / "in" / "bad.obj"
    bad.parent.mkdir()
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    (tmp_path / "in" / "good.stl").write_bytes((MODELS / "featuretype.STL").read_bytes())
    out = tmp_path / "out"
    proc = batch(str(tmp_path / "in"), "-o", str(out))
    assert proc.returncode == 1
    index = _index(out)
    assert index["good.stl"]["status"] == "ok" and index["bad.obj"]["status"] == "error"
    assert "\n" not in index["bad.obj"]["error"] and "bad.obj" in proc.stderr
    warned = [line for line in proc.stderr.splitlines() if "bad.obj" in line]
    assert len(warned) == 1 and warned[0].count("bad.obj") == 1, warned  # named once


def test_a_failed_items_line_names_it_once():
    from phongview.batch.run import item_error as _item_error

    assert _item_error("sub/empty.stl", "empty.stl holds nothing") == "sub/empty.stl holds nothing"
    assert _item_error("a/fuze.obj", "cannot read fuze.obj (.obj file): bad face") == \
        "cannot read a/fuze.obj (.obj file): bad face"
    assert _item_error("x.ply", "timed out after 5 s") == "x.ply: timed out after 5 s"
    # An error that names the file by its path keeps it: a manifest's absolute path, whose
    # id is that path inside OUT_DIR, is not written twice.
    assert _item_error("data/nope.obj", "mesh file not found: /data/nope.obj") == \
        "mesh file not found: /data/nope.obj"
    # A name inside another word is not the file's, and a manifest's own id is no file name.
    assert _item_error("obj", "cannot read fuze.obj") == "obj: cannot read fuze.obj"
    assert _item_error("m/a.obj", "cannot read data.obj") == "m/a.obj: cannot read data.obj"
    assert _item_error("m/c.obj", "texture 'c.obj.png' not found") == \
        "m/c.obj: texture 'c.obj.png' not found"
    assert _item_error("1", "index 1 of 2") == "1: index 1 of 2"


def test_a_folder_search_finds_compressed_meshes_not_archives(tmp_path):
    """rock.obj.bz2 says what it holds and is found; a .zip may hold anything and is taken
    only when named."""
    import bz2
    import zipfile

    from phongview.io.loading import mesh_files_in

    data = (MODELS / "sphere.obj").read_bytes()
    (tmp_path / "a.obj.bz2").write_bytes(bz2.compress(data))
    (tmp_path / "notes.txt.bz2").write_bytes(bz2.compress(b"hello"))
    with zipfile.ZipFile(tmp_path / "b.zip", "w") as z:
        z.writestr("b.obj", data)
    assert [p.name for p in mesh_files_in(tmp_path)] == ["a.obj.bz2"]
    out = tmp_path / "o"
    proc = batch(str(tmp_path), str(tmp_path / "b.zip"), "-o", str(out), "--views", "front",
                 "--size", "32x24")
    assert proc.returncode == 0, proc.stderr
    assert {r["status"] for r in _index(out).values()} == {"ok"} and len(_index(out)) == 2
    again = batch(str(tmp_path / "a.obj.bz2"), "-o", str(out), "--views", "front", "--size",
                  "32x24", "-v")
    assert "0 items rendered, 0 failed, 1 skipped" in again.stderr, again.stderr


def test_manifest_ids_stay_inside_the_output_folder(tmp_path):
    """An absolute or ``..`` manifest path gives an id under OUT_DIR (it had made the input
    file itself the item's folder, or a folder beside OUT_DIR); an id of the manifest's own
    that leaves OUT_DIR is one line."""
    from phongview.batch.inputs import collect
    from phongview.errors import PhongviewError

    sphere = (MODELS / "sphere.obj").resolve()
    (tmp_path / "m").mkdir()
    listing = tmp_path / "m" / "items.txt"
    listing.write_text(f"{sphere}\n../m2/a.obj\n./b.obj\nx/../c.obj\n")
    assert [i.id for i in collect([str(listing)])] == [
        sphere.as_posix().lstrip("/"), "m2/a.obj", "b.obj", "c.obj"]
    assert collect([str(listing)])[0].path == sphere
    for nothing in ("..", "/"):  # found by a review: OUT_DIR/.. and OUT_DIR itself
        listing.write_text(f"{nothing}\n")
        with pytest.raises(PhongviewError, match="names no file"):
            collect([str(listing)])
    for bad in ("../escape", "/tmp/abs", ".", "a/../../b"):
        jsonl = tmp_path / "m" / "items.jsonl"
        jsonl.write_text(json.dumps({"path": str(sphere), "id": bad}) + "\n")
        with pytest.raises(PhongviewError, match="must be a relative path inside"):
            collect([str(jsonl)])
    jsonl.write_text(json.dumps({"path": str(sphere), "id": "shapes/ball"}) + "\n")
    assert [i.id for i in collect([str(jsonl)])] == ["shapes/ball"]


def test_an_absolute_manifest_path_renders(needs_gl, tmp_path):
    listing = tmp_path / "items.txt"
    listing.write_text(f"{(MODELS / 'sphere.obj').resolve()}\n")
    out = tmp_path / "o"
    proc = batch(str(listing), "-o", str(out), "--views", "front", "--size", "32x24")
    assert proc.returncode == 0, proc.stderr
    (record,) = _index(out).values()
    assert record["status"] == "ok" and (out / record["id"] / "front.png").is_file()
    assert "1 item rendered, 0 failed" in proc.stderr  # not "1 items"
    assert out.resolve() in (out / record["id"]).resolve().parents


def test_an_empty_folder_is_a_warning(tmp_path):
    (tmp_path / "empty").mkdir()
    proc = batch(str(tmp_path / "empty"), "-o", str(tmp_path / "o"))
    assert proc.returncode == 0
    assert f"phongview: warning: no mesh files in {tmp_path / 'empty'}" in proc.stderr


def test_usage_errors_exit_2(tmp_path):
    assert batch(str(tmp_path / "missing.obj"), "-o", str(tmp_path / "o")).returncode == 2
    proc = batch(str(MODELS / "sphere.obj"), "-o", str(tmp_path / "o"), "--views", "sideways")
    assert proc.returncode == 2 and "--views" in proc.stderr
    proc = batch(str(MODELS / "sphere.obj"), "-o", str(MODELS / "sphere.obj"))
    assert proc.returncode == 2 and proc.stderr.strip().splitlines() == [
        f"phongview: error: the output is a file, not a folder: {MODELS / 'sphere.obj'}"]
    (tmp_path / "afile").write_text("x")  # below a file: was an internal error
    proc = batch(str(MODELS / "sphere.obj"), "-o", str(tmp_path / "afile" / "sub"))
    assert proc.returncode == 2 and proc.stderr.strip().splitlines() == [
        f"phongview: error: cannot make the output folder {tmp_path / 'afile' / 'sub'}: "
        "Not a directory"]


def _workers(pid: int) -> list[int]:
    """The batch's spawned workers (not multiprocessing's resource tracker)."""
    children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    out = []
    for child in map(int, children):
        try:
            cmdline = Path(f"/proc/{child}/cmdline").read_bytes()
        except OSError:
            continue
        if b"spawn_main" in cmdline:
            out.append(child)
    return out


def _thirty_items_with_one_worker_killed(tmp_path: Path, flags: list[str],
                                        processes: Callable[[int], list[int]]) -> Path:
    """A batch of 30 items run with ``flags``; one of ``processes(batch pid)`` SIGKILLed once
    two items are done. Every item must still complete, with nothing half-written left."""
    manifest = tmp_path / "items.jsonl"
    manifest.write_text("".join(json.dumps({"path": str(MODELS / "featuretype.STL"),
                                            "id": f"item{i:02d}"}) + "\n" for i in range(30)))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "phongview", "batch", str(manifest), "-o",
                             str(out), "--size", SIZE, "--msaa", "0", *flags],
                            stderr=subprocess.PIPE, text=True)
    killed = None
    deadline = time.time() + 180
    while time.time() < deadline and killed is None and proc.poll() is None:
        done = len(list(out.glob("*/cameras.json"))) if out.exists() else 0
        found = processes(proc.pid) if done >= 2 else []
        if found:
            killed = found[0]
            os.kill(killed, signal.SIGKILL)
        time.sleep(0.05)
    _, err = proc.communicate(timeout=300)
    assert killed is not None, "the batch ended before a worker could be killed"
    assert proc.returncode == 0, err
    index = _index(out)
    assert len(index) == 30 and all(r["status"] == "ok" for r in index.values())
    for i in range(30):
        assert (out / f"item{i:02d}" / "cameras.json").is_file()
    assert not list(out.rglob("*.tmp"))
    return out


def test_a_killed_worker_is_replaced_and_every_item_completes(needs_gl, tmp_path):
    _thirty_items_with_one_worker_killed(tmp_path, ["--workers", "2"], _workers)


def test_an_item_past_the_timeout_is_tried_again_then_failed(needs_gl, tmp_path):
    out = tmp_path / "out"
    proc = batch(str(MODELS / "featuretype.STL"), "-o", str(out), "--timeout", "0.001")
    assert proc.returncode == 1
    record = _index(out)["featuretype.STL"]
    assert record["status"] == "error" and "timed out" in record["error"]


def test_view_sets_are_deterministic():
    a, b = fibonacci_views(20), fibonacci_views(20)
    assert all(np.array_equal(x[1], y[1]) for x, y in zip(a, b, strict=True))
    dots = np.array([d for _, d in a]) @ np.array([d for _, d in a]).T
    np.fill_diagonal(dots, -1)
    assert dots.max() < np.cos(3.0 / np.sqrt(20))  # evenly spread: no two views close
    r1, r2 = parse_views("random:5", seed=3), parse_views("random:5", seed=3)
    assert all(np.array_equal(x[1], y[1]) for x, y in zip(r1, r2, strict=True))
    assert not np.array_equal(parse_views("random:5", seed=4)[0][1], r1[0][1])
    assert [n for n, _ in parse_views("front,top")] == ["front", "top"]
    with pytest.raises(phongview.PhongviewError, match="a count N >= 1"):
        parse_views("0")
    with pytest.raises(phongview.PhongviewError, match="front is named twice"):
        parse_views("front,top,front")  # both would write front.png
    assert [n for n, _ in parse_views("front, top")] == ["front", "top"]


#: AOV bounds: depth within 1e-4 of the sphere's radius (float32 on the GPU, and the
#: tessellation of a 5-times subdivided icosphere against the exact sphere: sagitta ~3e-5);
#: normals within one 8-bit level of (n + 1) / 2.
DEPTH_TOLERANCE = 1e-4
NORMAL_LEVELS = 1


def _exact_sphere_aovs(scene: phongview.Scene, bounds: np.ndarray):
    """Ray-cast depth and normal of the unit sphere at the origin, per pixel centre."""
    from phongview.model.framing import scene_camera
    from phongview.model.transforms import clip_from_world

    w, h = scene.render.width, scene.render.height
    camera = scene_camera(scene, bounds)
    world_from_clip = np.linalg.inv(clip_from_world(camera, bounds, w, h))
    ys, xs = np.mgrid[0:h, 0:w]
    ndc = np.stack([(xs + 0.5) / w * 2 - 1, 1 - (ys + 0.5) / h * 2, np.ones((h, w)),
                    np.ones((h, w))], -1) @ world_from_clip.T
    eye = np.asarray(camera.position)
    d = ndc[..., :3] / ndc[..., 3:] - eye
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    b = d @ eye
    disc = b * b - (eye @ eye - 1.0)
    t = -b - np.sqrt(np.where(disc >= 0, disc, np.nan))
    point = eye + t[..., None] * d
    forward = -eye / np.linalg.norm(eye)
    return (point - eye) @ forward, point


@pytest.mark.parametrize("draws", ["an AOV pass", "one draw with the colour"])
def test_depth_and_normals_against_the_reference_and_the_exact_sphere(gl, draws):
    from helpers import interior

    from phongview.geometry import shapes
    from phongview.model.reference import render_reference_aovs

    sphere = shapes.icosphere(6)
    scene = phongview.Scene(camera=phongview.Camera(position=(0.3, 0.2, 3.0)),
                            render=phongview.RenderSettings(width=120, height=90, msaa=0))
    depth, normal = gl.render_aovs(scene, sphere) if draws == "an AOV pass" else \
        gl.render_with_aovs(scene, sphere)[1:]
    ref_depth, ref_normal = render_reference_aovs(scene, sphere)
    inside = interior(np.isfinite(ref_depth), margin=1)
    assert inside.sum() > 2000 and np.isinf(depth[~np.isfinite(ref_depth)]).mean() > 0.99
    assert np.abs(depth[inside] - ref_depth[inside]).max() <= DEPTH_TOLERANCE

    def levels(n):
        return np.round((n + 1.0) * 127.5)

    assert np.abs(levels(normal[inside]) - levels(ref_normal[inside])).max() <= NORMAL_LEVELS
    exact_depth, exact_point = _exact_sphere_aovs(scene, sphere.view_bounds)
    # Against the exact sphere where it faces the camera (cos > 0.7 to the eye's direction,
    # so > 0.5 to every pixel's ray): at grazing angles a ray's distance to the flat
    # triangles grows as 1 / cos, and that is the tessellation's, not the sphere's.
    facing = (exact_point @ np.array([0.3, 0.2, 3.0]) / np.linalg.norm([0.3, 0.2, 3.0])) > 0.7
    hit = inside & np.isfinite(exact_depth) & facing
    # The tessellation's own error: a face's plane lies up to `sagitta` inside the sphere, so
    # a ray at cos > 0.5 to the normal meets it at most 2 sagitta later.
    s = sphere.surfaces[0]
    corners = s.positions[s.indices]
    plane_normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    plane_normal /= np.linalg.norm(plane_normal, axis=1, keepdims=True)
    sagitta = 1.0 - np.einsum("ij,ij->i", plane_normal, corners[:, 0]).min()
    for measured in (depth, ref_depth):
        assert np.abs(measured[hit] - exact_depth[hit]).max() <= 2 * sagitta + DEPTH_TOLERANCE
    assert np.abs(levels(ref_normal[hit]) - levels(exact_point[hit])).max() <= NORMAL_LEVELS


@pytest.mark.parametrize("name", ["sphere.obj", "featuretype.STL", "fuze.obj", "cow"])
@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
def test_one_draw_gives_the_image_and_the_aov_pass(gl, name, shading):
    """render_with_aovs (colour and AOVs from one draw without MSAA) equals render and
    render_aovs: the same image, the same coverage, the same normals and depths to float32
    rounding (the pass interpolates depth per vertex, the draw computes it per fragment)."""
    path = ROOT / "assets" / "cow.obj" if name == "cow" else MODELS / name
    for msaa in (0, 4):
        scene = phongview.Scene.from_mesh(path, width=80, height=60, msaa=msaa, shading=shading,
                                          view="iso")
        image, depth, normal = gl.render_with_aovs(scene)
        assert np.array_equal(image, gl.render(scene))
        pass_depth, pass_normal = gl.render_aovs(scene)
        covered = np.isfinite(pass_depth)
        assert covered.sum() > 500 and np.array_equal(np.isfinite(depth), covered)
        assert np.allclose(depth[covered], pass_depth[covered], rtol=1e-5)
        assert np.abs(normal - pass_normal).max() < 1e-5


def test_batch_writes_the_aovs(needs_gl, tmp_path):
    out = tmp_path / "out"
    proc = batch(str(MODELS / "featuretype.STL"), "-o", str(out), "--aov",
                 "depth,normal,mask,normal.npy", "--views", "front")
    assert proc.returncode == 0, proc.stderr
    folder = out / "featuretype.STL"
    depth = np.load(folder / "front.depth.npy")
    normal = np.load(folder / "front.normal.npy")
    assert Image.open(folder / "front.mask.png").mode == "L"  # 8-bit coverage, one channel
    assert Image.open(folder / "front.normal.png").mode == "RGB"
    mask = np.asarray(Image.open(folder / "front.mask.png"))
    assert depth.dtype == np.float32 and depth.shape == (72, 96)
    assert np.array_equal(mask == 255, np.isfinite(depth)) and 0.05 < (mask == 255).mean()
    covered = np.isfinite(depth)
    assert np.allclose(np.linalg.norm(normal[covered], axis=-1), 1.0, atol=1e-4)
    png = np.asarray(Image.open(folder / "front.normal.png").convert("RGB")).astype(float)
    assert np.abs(png[covered] / 127.5 - 1.0 - normal[covered]).max() <= 1 / 127.5 + 1e-6
    assert batch(str(MODELS / "featuretype.STL"), "-o", str(out), "--aov", "albedo"
                 ).returncode == 2


def test_one_worker_writing_behind_writes_the_bytes_two_workers_do(needs_gl, tmp_path):
    """One worker on two cores writes each view's files on a second thread while the next
    view renders, and llvmpipe rasterises on two threads; each of two workers writes in
    turn and rasterises on its own thread (``pool.worker_threads``). The files are the
    same, byte for byte, MSAA and transparency included."""
    models = [str(MODELS / "sphere.obj"), str(MODELS / "fuze.obj"),
              str(MODELS / "test_pos_color_ascii.ply")]
    glass = tmp_path / "glass.toml"  # the transparent path too: depth peeling
    glass.write_text("[material]\nopacity = 0.6\n")
    for workers in ("1", "2"):
        proc = batch(*models, "-o", str(tmp_path / workers), "--views", "4", "--aov",
                     "depth,normal,mask", "--msaa", "4", "--scene", str(glass), "--workers",
                     workers)
        assert proc.returncode == 0, proc.stderr
    one = tmp_path / "1"
    files = sorted(p.relative_to(one) for p in one.rglob("*") if p.is_file()
                   and p.name not in ("index.jsonl", ".phongview-settings"))
    assert len(files) == 3 * (4 * 4 + 2)  # each view's 4 files, transforms and cameras
    for name in files:
        assert (one / name).read_bytes() == (tmp_path / "2" / name).read_bytes(), name


def test_writing_behind_writes_the_bytes_writing_in_turn_does(gl, tmp_path):
    """``Job.write_behind`` on one renderer, whatever the machine's cores: each view's
    files written on a second thread give the same files as written in turn."""
    import dataclasses

    from phongview.batch.job import render_item
    from phongview.batch.run import BatchOptions, plan
    from phongview.scene.options import SceneOptions

    for behind in (False, True):
        options = BatchOptions(inputs=(str(MODELS / "fuze.obj"),), output=str(tmp_path / str(
            behind)), scene=SceneOptions(size=(64, 48)), views="3", aov="depth,normal,mask")
        job, items = plan(options)
        record = render_item(gl, dataclasses.replace(job, write_behind=behind), items[0])
        assert record["status"] == "ok" and record["views"] == 3
    off, on = tmp_path / "False" / "fuze.obj", tmp_path / "True" / "fuze.obj"
    names = sorted(p.name for p in off.iterdir() if p.name != ".phongview-settings")
    assert len(names) == 3 * 4 + 2
    for name in names:
        assert (off / name).read_bytes() == (on / name).read_bytes(), name


def test_a_worker_starts_with_its_share_of_the_threads(monkeypatch):
    """llvmpipe's threads are the worker's share of the cores, none of its own (0: on the
    worker's thread) where that share is one; one BLAS thread; the user's settings win."""
    from phongview.batch.pool import worker_threads

    for name in ("LP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        monkeypatch.delenv(name, raising=False)
    assert worker_threads(1) == {"LP_NUM_THREADS": "0", "OPENBLAS_NUM_THREADS": "1"}
    assert worker_threads(2)["LP_NUM_THREADS"] == "2"
    monkeypatch.setenv("LP_NUM_THREADS", "3")
    assert worker_threads(1) == {"LP_NUM_THREADS": "3", "OPENBLAS_NUM_THREADS": "1"}


def test_batch_transparent_background(needs_gl, tmp_path):
    out = tmp_path / "out"
    proc = batch(str(MODELS / "sphere.obj"), "-o", str(out), "--views", "front",
                 "--background", "transparent")
    assert proc.returncode == 0, proc.stderr
    rgba = np.asarray(Image.open(out / "sphere.obj" / "front.png"))
    assert rgba.shape[2] == 4 and rgba[0, 0, 3] == 0 and rgba[36, 48, 3] == 255


def test_render_many_yields_arrays(gl, needs_gl):
    import trimesh

    out = list(phongview.render_many([MODELS / "sphere.obj", trimesh.creation.box()],
                                     views="front,iso", aovs=("depth", "mask"), width=48,
                                     height=36))
    assert [view for _, view, _ in out] == ["front", "iso", "front", "iso"]
    images = out[0][2]
    assert images["color"].shape == (36, 48, 4) and images["depth"].dtype == np.float32
    assert np.array_equal(images["mask"], np.isfinite(images["depth"]))
    with pytest.raises(phongview.PhongviewError):
        list(phongview.render_many([MODELS / "sphere.obj"], aovs=("albedo",)))


def test_render_many_on_workers_yields_what_one_process_does(needs_gl, tmp_path):
    """workers=2: spawned processes, the same arrays in input order as in this process; a
    bad item raises its error at its turn, after the items before it."""
    import trimesh

    items = [MODELS / "sphere.obj", trimesh.creation.box(), MODELS / "featuretype.STL"]
    settings = {"views": "front,iso", "aovs": ("depth", "normal"), "width": 40, "height": 30}
    here = list(phongview.render_many(items, **settings))
    pooled = list(phongview.render_many(items, workers=2, **settings))
    assert [v for _, v, _ in pooled] == [v for _, v, _ in here]
    for (_, _, a), (_, _, b) in zip(here, pooled, strict=True):
        assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    seen = []
    with pytest.raises(phongview.PhongviewError, match="missing.obj"):
        for item, _, _ in phongview.render_many([MODELS / "sphere.obj", tmp_path / "missing.obj"],
                                                workers=2, views="front"):
            seen.append(item)
    assert seen == [MODELS / "sphere.obj"]
    with pytest.raises(phongview.PhongviewError, match="cannot be sent"):
        next(phongview.render_many([lambda: None], workers=2))


def test_a_slow_consumer_does_not_time_items_out(needs_gl):
    """The time the caller spends between results is not the workers': items that finished
    meanwhile are not late, and no worker is replaced (each item counted from its
    hand-out, every waiting result read before anything is judged late)."""
    from phongview.batch.many import ArraysJob
    from phongview.batch.pool import pool_results

    items = [MODELS / "sphere.obj", MODELS / "featuretype.STL", MODELS / "sphere.obj",
             MODELS / "featuretype.STL"]
    job = ArraysJob("front", (), {"width": 24, "height": 18})
    records = []
    for _, record in pool_results(job, items, 3, 1, 100, 6.0):
        records.append(record)
        if len(records) == 1:
            time.sleep(7.0)  # past the timeout, while the two others finish
    assert [r["status"] for r in records] == ["ok"] * 4
    assert len({r["worker"] for r in records}) <= 3  # nobody was killed and replaced


def test_egl_devices_are_listed_and_a_bad_one_is_one_line(needs_gl, tmp_path):
    from phongview.gl.devices import list_devices

    devices = list_devices()
    assert devices and devices[0].index == 0
    proc = batch(str(MODELS / "sphere.obj"), "-o", str(tmp_path / "o"), "--device", "99")
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1
    assert f"found {len(devices)}" in lines[0] and devices[0].describe() in lines[0]


def test_cuda_visible_devices_maps_through_egl_nv_device_cuda(monkeypatch):
    from phongview.gl import devices as module

    fake = [module.Device(0, "EGL_NV_device_cuda", None, 1),
            module.Device(1, "EGL_NV_device_cuda", None, 0),
            module.Device(2, "EGL_MESA_device_software", None, None)]
    monkeypatch.setattr(module, "list_devices", lambda: fake)
    monkeypatch.setenv("CUDA_VISIBLE_DEVICES", "0,1")
    assert module.choose_device() == 1  # CUDA 0 is EGL device 1
    monkeypatch.setenv("CUDA_VISIBLE_DEVICES", "1")
    assert module.choose_device() == 0
    assert module.choose_device(2) == 2  # an explicit device wins over the environment
    monkeypatch.setattr(module, "list_devices", lambda: fake[2:])  # no NV extension
    monkeypatch.setenv("CUDA_VISIBLE_DEVICES", "0")
    assert module.choose_device() == 0  # the ordinal as the index
    monkeypatch.delenv("CUDA_VISIBLE_DEVICES")
    assert module.choose_device() is None  # glcontext's default


def test_ray_gives_the_local_pools_outputs(needs_gl, tmp_path):
    """On a local Ray instance (2 CPUs): every output file the same, byte for byte."""
    pytest.importorskip("ray", reason="Ray is not installed (pip install '.[ray]')")
    inputs = [str(MODELS / "featuretype.STL"), str(MODELS / "sphere.obj")]
    local, remote = tmp_path / "local", tmp_path / "ray"
    assert batch(*inputs, "-o", str(local), "--aov", "depth,mask").returncode == 0
    proc = batch(*inputs, "-o", str(remote), "--aov", "depth,mask", "--ray", timeout=600)
    assert proc.returncode == 0, proc.stderr
    files = sorted(p.relative_to(local) for p in local.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(remote) for p in remote.rglob("*") if p.is_file())
    for name in files:
        if name.name != "index.jsonl":  # seconds and workers differ
            assert (local / name).read_bytes() == (remote / name).read_bytes(), name
    assert all(r["worker"].startswith("ray:") for r in _index(remote).values())


def _ray_actors() -> list[int]:
    """Pids of Ray actor processes running phongview's Renderer (by their process title)."""
    out = []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and (entry / "cmdline").read_bytes().startswith(
                    b"ray::Renderer"):
                out.append(int(entry.name))
        except OSError:
            continue
    return out


def test_a_killed_ray_actor_is_replaced_and_every_item_completes(needs_gl, tmp_path):
    """As on the local pool (found missing by a review: a dead actor had ended the batch)."""
    pytest.importorskip("ray", reason="Ray is not installed (pip install '.[ray]')")
    _thirty_items_with_one_worker_killed(tmp_path, ["--ray"], lambda _pid: _ray_actors())


def test_a_ray_item_past_the_timeout_is_tried_again_then_failed(needs_gl, tmp_path):
    pytest.importorskip("ray", reason="Ray is not installed (pip install '.[ray]')")
    out = tmp_path / "out"
    proc = batch(str(MODELS / "featuretype.STL"), "-o", str(out), "--ray", "--views", "64",
                 "--timeout", "0.001", timeout=300)
    assert proc.returncode == 1, proc.stderr
    record = _index(out)["featuretype.STL"]
    assert record["status"] == "error" and "timed out" in record["error"]


def _wait_for_a_file(folder: Path, proc: subprocess.Popen[str], limit: float = 120) -> None:
    end = time.monotonic() + limit
    while not any(p.is_file() for p in folder.rglob("*")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, "no output appeared"
        time.sleep(0.05)


def test_ctrl_c_to_the_process_group_stops_the_batch_in_one_line(needs_gl, tmp_path):
    """Ctrl+C goes to every process of the group, workers included: the batch says one
    line and exits 130, with no worker's traceback."""
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "phongview", "batch", str(MODELS), "-o",
                             str(out), "--views", "64", "--size", SIZE, "--msaa", "0",
                             "--workers", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    _wait_for_a_file(out, proc)
    os.killpg(proc.pid, signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    assert stderr.strip().splitlines()[-1] == "phongview: error: interrupted"


def test_sigterm_to_the_process_group_leaves_no_temporary_file(needs_gl, tmp_path):
    """``timeout -s TERM`` signals the whole group: the workers die mid-write (SIGTERM is
    not blocked in them, so that they can always be ended), and the batch removes what
    their atomic writes left (found by a new-user trial: 0-byte .tmp files, 2 runs in 4)."""
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "phongview", "batch", str(MODELS), "-o",
                             str(out), "--views", "64", "--size", SIZE, "--msaa", "0",
                             "--aov", "depth,normal", "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    _wait_for_a_file(out, proc)
    os.killpg(proc.pid, signal.SIGTERM)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    assert stderr.strip().splitlines()[-1] == "phongview: error: stopped by SIGTERM"
    assert "Traceback" not in stderr, stderr
    assert not list(out.rglob("*.tmp")), list(out.rglob("*.tmp"))


def test_the_pool_cleans_up_after_a_worker_that_dies_mid_write(needs_gl, tmp_path):
    """Deterministic: the worker dies inside every try; the pool removes its .tmp each time
    and reports the item failed."""
    from helpers import DyingJob

    from phongview.batch.inputs import Item
    from phongview.batch.pool import pool_results

    job = DyingJob(tmp_path / "out")
    results = list(pool_results(job, [Item("a", MODELS / "sphere.obj")], 1, 1, 10, None))
    assert [r["status"] for _, r in results] == ["error"]
    assert "worker died" in results[0][1]["error"]
    assert (tmp_path / "out" / "a").is_dir() and not list((tmp_path / "out").rglob("*.tmp"))


def test_an_abandoned_item_loses_its_temporary_files_only(tmp_path):
    from phongview.batch.inputs import Item
    from phongview.batch.job import Job
    from phongview.scene.data import Scene

    folder = tmp_path / "out" / "a"
    folder.mkdir(parents=True)
    (folder / "front.png").write_bytes(b"done")
    (folder / ".side.png.x1y2z3.tmp").write_bytes(b"")
    Job(Scene(), [], tmp_path / "out").abandoned(Item("a", tmp_path / "a.obj"))
    assert [p.name for p in folder.iterdir()] == ["front.png"]


def test_a_rerun_with_other_settings_leaves_no_earlier_view_beside_the_new(needs_gl, tmp_path):
    """Found by a new-user trial: 4 views with AOVs, then 2 views with depth only, left the
    first run's third and fourth views and masks beside the new ones."""
    out = tmp_path / "out"
    assert batch(str(MODELS / "sphere.obj"), "-o", str(out), "--views", "4",
                 "--aov", "depth,normal,mask").returncode == 0
    first = {p.name for p in (out / "sphere.obj").iterdir()}
    assert len(first) == 4 * 4 + 3  # 4 views x (image, depth, normal, mask) + 3 files
    proc = batch(str(MODELS / "sphere.obj"), "-o", str(out), "--views", "2", "--aov", "depth")
    assert proc.returncode == 0, proc.stderr
    records = json.loads((out / "sphere.obj" / "cameras.json").read_text())
    views = [r["view"] for r in records]
    assert len(views) == 2
    assert {p.name for p in (out / "sphere.obj").iterdir()} == {
        *(f"{v}{s}" for v in views for s in (".png", ".depth.npy")),
        "cameras.json", "transforms.json", ".phongview-settings"}


def test_a_batch_view_set_plays_as_a_clip_at_its_own_size(needs_gl, tmp_path):
    """``render --path cameras.json`` of a batch's item: the frames are its views, pixel for
    pixel, at the size they were made (found by a new-user trial: they came out 800x600)."""
    out = tmp_path / "out"
    assert batch(str(MODELS / "featuretype.STL"), "-o", str(out), "--views", "3").returncode == 0
    item = out / "featuretype.STL"
    proc = subprocess.run([sys.executable, "-m", "phongview", "render",
                           str(MODELS / "featuretype.STL"), "--msaa", "0", "--path",
                           str(item / "cameras.json"), "-o", str(tmp_path / "f" / "%d.png"),
                           "-q"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    views = [r["view"] for r in json.loads((item / "cameras.json").read_text())]
    for k, view in enumerate(views):
        frame = np.asarray(Image.open(tmp_path / "f" / f"{k}.png").convert("RGBA"))
        assert np.array_equal(frame, np.asarray(Image.open(item / f"{view}.png")
                                                .convert("RGBA"))), view


def test_malformed_manifests_and_flags_are_one_line(tmp_path):
    """Found by a fuzz run: each had been an internal error, per item or for the batch."""
    from phongview.batch.inputs import collect
    from phongview.errors import PhongviewError

    sphere = str((MODELS / "sphere.obj").resolve())
    jsonl = tmp_path / "m.jsonl"
    for content, message in (
            (b'{"path": "a.obj"}\n\xff\n', "is not UTF-8 text"),
            (json.dumps({"path": sphere, "scene": 5}).encode(), '"scene" must be an object'),
            (json.dumps({"path": sphere + "\0"}).encode(), "NUL character"),
            (json.dumps({"path": sphere, "id": "index.jsonl"}).encode(), "not index.jsonl"),
            (b"[" * 100_000 + b"\n", "not valid JSON (too deeply nested)"),
            (b'{"path": "a.obj", "id": "x\n', "not valid JSON (Unterminated string"),
            (b'["a.obj"]\n', 'expected a JSON object with a "path"'),
            (b'{"n": 1' + b"0" * 5000 + b"}\n", "not valid JSON (Exceeds the limit"),
            (json.dumps({"path": sphere, "secne": {}}).encode(),
             "m.jsonl:1: unknown key 'secne' (did you mean 'scene'?)"),
            (json.dumps({"pth": sphere}).encode(),
             "m.jsonl:1: unknown key 'pth' (did you mean 'path'?)"),
            (json.dumps({"path": sphere, "scene": {"mesh": {"path": "b.obj"}}}).encode(),
             "the item's mesh is its \"path\""),
            ((json.dumps({"path": sphere, "id": "x"}) + "\n" + json.dumps(
                {"path": sphere, "id": "x/view000.png"})).encode(),
             "the id 'x/view000.png' lies inside the folder of the item 'x'")):
        jsonl.write_bytes(content)
        with pytest.raises(PhongviewError, match=re.escape(message)):
            collect([str(jsonl)])
    with pytest.raises(PhongviewError, match="not a regular file"):
        collect([os.devnull])
    for flags, name in ((["--views", "10000000"], "at most 10,000 views"),
                        (["--timeout", "-1"], "--timeout"), (["--timeout", "nan"], "--timeout"),
                        (["--orbit", "4", "--elevation", "90"], "--elevation")):
        proc = batch(sphere, "-o", str(tmp_path / "o"), *flags)
        assert proc.returncode == 2 and name in proc.stderr, proc.stderr
        assert len(proc.stderr.splitlines()) == 1


def test_a_manifest_lights_override_replaces_the_list(needs_gl, tmp_path):
    """A table given for [[light]] had been merged into the template's list (TypeError)."""
    jsonl = tmp_path / "m.jsonl"
    jsonl.write_text(json.dumps({"path": str((MODELS / "sphere.obj").resolve()), "id": "s",
                                 "scene": {"light": {"type": "point"}}}) + "\n")
    proc = batch(str(jsonl), "-o", str(tmp_path / "o"), "--views", "front", "--size", "32x24")
    assert proc.returncode == 1
    record = _index(tmp_path / "o")["s"]
    assert "internal error" not in record["error"] and "light" in record["error"]


def test_a_folder_that_cannot_be_written_is_one_line_before_any_item(tmp_path, capsys,
                                                                      monkeypatch):
    """A read-only OUT_DIR (a mount) is said once, as a usage error, not once an item."""
    import errno
    import tempfile

    from phongview.cli.main import main

    def read_only(*args: object, **kwargs: object) -> None:
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(tempfile, "TemporaryFile", read_only)
    out = tmp_path / "out"
    code = main(["batch", str(MODELS / "Duck.glb"), str(MODELS / "sphere.obj"), "-o", str(out),
                 "--views", "front", "--size", "16x16"])
    err = capsys.readouterr().err
    assert code == 2 and err.strip() == f"phongview: error: cannot write to {out}: " \
                                        "Read-only file system"
    assert list(out.iterdir()) == []


def test_a_rerun_removes_the_views_an_interrupted_run_left(needs_gl, tmp_path):
    """An interrupted run lists its views before its first file (the pending list); the
    next run of the item removes them, so no stale view stays beside the new ones."""
    from phongview.batch.job import PENDING_FILE

    folder = tmp_path / "out" / "featuretype.STL"
    folder.mkdir(parents=True)
    (folder / PENDING_FILE).write_text(json.dumps(["view000", "view001"]))
    for name in ("view000.png", "view000.depth.npy", "view001.png"):
        (folder / name).write_bytes(b"left by an interrupted run")
    (folder / "mine.txt").write_text("not phongview's")
    proc = batch(str(MODELS / "featuretype.STL"), "-o", str(tmp_path / "out"), "--views",
                 "front")
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in folder.iterdir()) == [
        ".phongview-settings", "cameras.json", "front.png", "mine.txt", "transforms.json"]


def test_an_items_own_up_axis_and_the_templates_field_of_view_make_its_views(needs_gl,
                                                                              tmp_path):
    """A manifest item's [framing] up turns the views as a template's does (its "front"
    looks along the item's own horizon, not down its up axis), and a template camera's
    fov_y is the views' (its position and target are the views', with a warning)."""
    def cameras(folder: Path) -> list[dict]:
        return [r["phongview"] for r in json.loads((folder / "cameras.json").read_text())]

    manifest = tmp_path / "items.jsonl"
    manifest.write_text(json.dumps({"path": str(MODELS / "featuretype.STL"), "id": "own",
                                    "scene": {"framing": {"up": "+Z"}}}) + "\n")
    template = tmp_path / "z.toml"
    template.write_text('[framing]\nup = "+Z"\n')
    assert batch(str(manifest), "-o", str(tmp_path / "a"), "--views", "front,iso").returncode == 0
    assert batch(str(MODELS / "featuretype.STL"), "-o", str(tmp_path / "b"), "--scene",
                 str(template), "--views", "front,iso").returncode == 0
    own, templated = cameras(tmp_path / "a" / "own"), cameras(tmp_path / "b" / "featuretype.STL")
    assert own == templated and own[0]["up"] == [0.0, 0.0, 1.0]
    narrow = tmp_path / "narrow.toml"
    narrow.write_text("[camera]\nposition = [1, 1, 1]\ntarget = [0, 0, 0]\nfov_y = 30\n")
    proc = batch(str(MODELS / "featuretype.STL"), "-o", str(tmp_path / "c"), "--scene",
                 str(narrow), "--views", "front")
    assert proc.returncode == 0 and "its fov_y (30) is kept" in proc.stderr
    assert cameras(tmp_path / "c" / "featuretype.STL")[0]["fov_y"] == 30.0


def test_an_items_own_camera_is_said_to_keep_only_its_field_of_view(needs_gl, tmp_path):
    """Found by a fuzz run: a manifest item's own [camera] changed its views' fov_y without
    the warning a template's camera gets. One line names the items."""
    manifest = tmp_path / "items.jsonl"
    manifest.write_text("".join(json.dumps(
        {"path": str(MODELS / "featuretype.STL"), "id": name,
         "scene": {"camera": {"position": [1, 1, 1], "target": [0, 0, 0], "fov_y": fov}}}) + "\n"
        for name, fov in (("narrow", 30), ("wide", 60))) + json.dumps(
        {"path": str(MODELS / "featuretype.STL"), "id": "fov only",  # nothing to warn of
         "scene": {"camera": {"fov_y": 50}}}) + "\n")
    proc = batch(str(manifest), "-o", str(tmp_path / "o"), "--views", "front")
    warned = [line for line in proc.stderr.splitlines() if "camera position and target" in line]
    assert proc.returncode == 0 and len(warned) == 1, proc.stderr
    assert "2 items (narrow, wide)" in warned[0] and "their fov_y is kept" in warned[0]
    fovs = [json.loads((tmp_path / "o" / name / "cameras.json").read_text())[0]["phongview"]
            ["fov_y"] for name in ("narrow", "wide", "fov only")]
    assert fovs == [30.0, 60.0, 50.0]


def _cow_folder(tmp_path: Path) -> Path:
    """The bundled cow (OBJ, MTL, PNG texture) in a folder of its own, to be edited."""
    import shutil

    folder = tmp_path / "cow"
    folder.mkdir()
    for name in ("cow.obj", "cow.mtl", "cow_texture.png"):
        shutil.copy(ROOT / "assets" / name, folder / name)
    return folder


def _touched(path: Path, append: bytes = b"") -> None:
    """``path`` changed: ``append`` added, and its modification time moved on a second."""
    if append:
        with open(path, "ab") as f:
            f.write(append)
    stat = path.stat()
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000_000))


def test_resume_renders_again_an_item_whose_input_files_changed(needs_gl, tmp_path):
    """The done check names every file an item read: the mesh, its MTL and its texture.
    Each edited in turn is rendered again (with a warning); untouched, it is skipped."""
    folder = _cow_folder(tmp_path)
    out = tmp_path / "out"
    args = (str(folder / "cow.obj"), "-o", str(out), "--views", "front")
    assert batch(*args).returncode == 0
    marker = out / "cow.obj" / "cameras.json"
    for name, extra in (("cow.obj", b"\n# edited\n"), ("cow.mtl", b"\n# edited\n"),
                        ("cow_texture.png", b"")):
        before = marker.stat().st_mtime_ns
        proc = batch(*args)
        assert proc.returncode == 0 and "1 skipped" in proc.stderr, proc.stderr
        assert marker.stat().st_mtime_ns == before
        _touched(folder / name, extra)
        proc = batch(*args)
        assert proc.returncode == 0 and "0 skipped" in proc.stderr, (name, proc.stderr)
        assert "made from inputs that have changed" in proc.stderr
        assert marker.stat().st_mtime_ns != before, name
    settings = json.loads((out / "cow.obj" / ".phongview-settings").read_text())
    assert {Path(p).name for p in settings["inputs"]} == {"cow.obj", "cow.mtl",
                                                           "cow_texture.png"}


def test_resume_renders_again_a_manifest_id_pointed_at_another_file(needs_gl, tmp_path):
    manifest = tmp_path / "items.jsonl"
    out = tmp_path / "out"

    def run_with(mesh: Path) -> subprocess.CompletedProcess[str]:
        manifest.write_text(json.dumps({"path": str(mesh), "id": "thing"}) + "\n")
        return batch(str(manifest), "-o", str(out), "--views", "front")

    assert run_with(MODELS / "sphere.obj").returncode == 0
    first = np.asarray(Image.open(out / "thing" / "front.png"))
    assert "1 skipped" in run_with(MODELS / "sphere.obj").stderr
    proc = run_with(MODELS / "featuretype.STL")
    assert proc.returncode == 0 and "0 skipped" in proc.stderr, proc.stderr
    assert _index(out)["thing"]["input"].endswith("featuretype.STL")
    assert not np.array_equal(first, np.asarray(Image.open(out / "thing" / "front.png")))


def test_sigterm_on_ray_cleans_up_the_items_in_flight(needs_gl, tmp_path):
    """As on the pool: the busy actors are killed, and once Ray reports them gone, what their
    atomic writes left is removed; one line, exit 143."""
    pytest.importorskip("ray", reason="Ray is not installed (pip install '.[ray]')")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "phongview", "batch", str(MODELS), "-o",
                             str(out), "--views", "64", "--size", SIZE, "--msaa", "0",
                             "--aov", "depth,normal", "--ray"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for_a_file(out, proc, limit=240)
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=180)
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    assert stderr.strip().splitlines()[-1] == "phongview: error: stopped by SIGTERM", stderr
    assert "Traceback" not in stderr, stderr
    time.sleep(1.0)  # nothing is written after the exit either: the actors were gone first
    assert not list(out.rglob("*.tmp")), list(out.rglob("*.tmp"))


def test_an_items_mesh_warnings_are_said_once_and_kept_in_the_index(needs_gl, tmp_path):
    """Batch had hidden every mesh warning, even with -v: each item's go on stderr once each
    (not with --quiet) and into its index record, as a single render says them."""
    bad = tmp_path / "nan.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nf 1 2 3\nf 1 2 4\n")
    out = tmp_path / "out"
    proc = batch(str(bad), "-o", str(out), "--views", "front")
    assert proc.returncode == 0, proc.stderr
    said = [line for line in proc.stderr.splitlines() if "skipped 1 face" in line]
    assert len(said) == 1 and said[0].startswith("phongview: warning: ") and "nan.obj" in said[0]
    record = _index(out)["nan.obj"]
    assert record["faces"] == 1 and any("skipped 1 face" in w for w in record["warnings"])
    quiet = batch(str(bad), "-o", str(tmp_path / "q"), "--views", "front", "--quiet")
    assert "skipped" not in quiet.stderr


def test_the_normal_aov_is_the_one_flat_shading_lights_with(gl):
    """It had written the smooth normal beside a faceted image."""
    from helpers import interior, same_triangle_interior

    from phongview.geometry import shapes
    from phongview.model.reference import render_reference, render_reference_aovs

    sphere = shapes.icosphere(2)  # big facets
    scene = phongview.Scene(camera=phongview.Camera(position=(0.3, 0.2, 3.0)),
                            render=phongview.RenderSettings(width=120, height=90, msaa=0,
                                                            shading="flat"))
    _, normal = gl.render_with_aovs(scene, sphere)[1:]
    ref_depth, ref_normal = render_reference_aovs(scene, sphere)
    # away from the facets' edges too: a pixel there may be the neighbour facet's in the GL
    inside = interior(np.isfinite(ref_depth), margin=1) & same_triangle_interior(
        render_reference(scene, sphere).triangle)
    assert np.abs(np.round((normal[inside] + 1) * 127.5)
                  - np.round((ref_normal[inside] + 1) * 127.5)).max() <= NORMAL_LEVELS
    smooth = render_reference_aovs(dataclasses_replace_render(scene, shading="phong"),
                                   sphere)[1]
    assert np.abs(ref_normal[inside] - smooth[inside]).max() > 0.05  # facets, not smooth


def dataclasses_replace_render(scene, **changes):
    import dataclasses

    return dataclasses.replace(scene, render=dataclasses.replace(scene.render, **changes))
