"""The second hardening pass: MSAA counts, validators, surfaces with unset materials, and the
CLI behaving as people expect a Unix tool to."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import BOUND_LSB, interior, max_error
from PIL import Image

import phongview
from phongview.errors import SceneError
from phongview.geometry import shapes
from phongview.geometry.mesh import Mesh, Surface
from phongview.model.reference import render_reference

MODELS = Path(__file__).parent / "models"


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "phongview", *args], capture_output=True,
                          text=True, timeout=300, cwd=cwd,
                          env={**os.environ, "PHONGVIEW_DEBUG": ""})


# -- MSAA --------------------------------------------------------------------------------

@pytest.mark.parametrize("bad", ["3", "abc", "-1", "128", "6"])
def test_a_bad_msaa_count_is_one_consistent_line(bad, tmp_path):
    proc = cli("render", "--msaa", bad, "-o", str(tmp_path / "x.png"))
    last = proc.stderr.strip().splitlines()[-1]
    assert proc.returncode == 2 and "power of two" in last and "internal error" not in last


@pytest.mark.parametrize("value", [3, 5, -1, 128, 2.5])
def test_scene_and_api_refuse_the_same_counts(value):
    with pytest.raises(SceneError, match="power of two"):
        phongview.RenderSettings(msaa=value)
    with pytest.raises(SceneError, match="render.msaa"):
        phongview.scene.parse_scene({"render": {"msaa": value}}, Path("."))
    for good in (0, 1, 2, 4, 8, 64):
        assert phongview.RenderSettings(msaa=good).msaa == good


def test_the_resolve_averages_every_sample_the_gl_made(gl):
    """llvmpipe makes 4 samples when asked for 2: the resolve must average all 4."""
    from phongview.gl.gpu import real_samples

    with gl.ctx:
        target = gl.target(64, 48, 2, True)
        assert target.samples_texture is not None
        real = real_samples(gl.ctx, target.samples_texture, -1)
    assert target.samples == real > 1
    if real == 4:
        sphere = shapes.icosphere(3)
        two = phongview.Scene(camera=phongview.Camera(position=(0.3, 0.2, 3.0)),
                              render=phongview.RenderSettings(width=64, height=48, msaa=2))
        four = phongview.Scene(camera=two.camera, render=phongview.RenderSettings(
            width=64, height=48, msaa=4))
        assert np.array_equal(gl.render(two, sphere), gl.render(four, sphere))


# -- validators and surfaces -----------------------------------------------------------------

def test_numpy_scalars_are_numbers():
    assert phongview.Camera(fov_y=np.float32(40)).fov_y == 40.0
    assert phongview.RenderSettings(width=np.int64(64), msaa=np.int32(4)).width == 64
    assert phongview.Material(shininess=np.float64(8)).shininess == 8.0
    with pytest.raises(SceneError):
        phongview.RenderSettings(width=np.float64(6.5))
    with pytest.raises(SceneError):
        phongview.RenderSettings(two_sided=np.bool_(True))


def test_a_surface_with_an_unset_material_renders_as_the_reference(gl):
    s = shapes.icosphere(3).surfaces[0]
    mesh = Mesh((Surface(s.positions, s.normals, s.indices, phongview.Material()),))
    assert None not in (mesh.surfaces[0].material.ambient, mesh.surfaces[0].material.shininess)
    scene = phongview.Scene(camera=phongview.Camera(position=(0.3, 0.2, 3.0)),
                            render=phongview.RenderSettings(width=80, height=60, msaa=0))
    ref = render_reference(scene, mesh)
    assert max_error(gl.render(scene, mesh), ref.rgba, interior(ref.covered)) <= BOUND_LSB


# -- the CLI -------------------------------------------------------------------------------

def test_no_arguments_prints_the_help_and_exits_2():
    proc = cli()
    assert proc.returncode == 2 and "usage: phongview" in proc.stderr and "render" in proc.stderr
    assert "``" not in proc.stderr  # no reStructuredText markup


def test_version():
    proc = cli("--version")
    assert proc.returncode == 0 and proc.stdout.startswith("phongview ")


@pytest.mark.parametrize("args,near", [(["rendr"], "'render'"),
                                       (["render", "--sise", "8x8"], "'--size'"),
                                       (["view", "--hide-pannel"], "'--hide-panel'")])
def test_a_typo_suggests_the_nearest(args, near):
    proc = cli(*args)
    assert proc.returncode == 2 and f"did you mean {near}" in proc.stderr


def test_a_subcommands_unknown_flag_names_its_help_and_where_the_flag_lives():
    """Found by a new-user trial: render --background (then a batch flag) said "did you
    mean '--background'?" and pointed to the top-level help. --workers is batch's alone."""
    proc = cli("render", "--workers", "2")
    assert proc.returncode == 2
    assert "--workers is an option of phongview batch" in proc.stderr
    assert "did you mean '--workers'" not in proc.stderr
    assert proc.stderr.rstrip().endswith("(see phongview render --help)")
    proc = cli("batch", "x", "-o", "y", "--turntabel", "3")
    assert "(see phongview batch --help)" in proc.stderr
    assert "--turntabel is an option" not in proc.stderr and len(proc.stderr.splitlines()) == 1


def test_a_transparent_background_to_a_format_without_alpha_is_a_warning(needs_gl, tmp_path):
    scene = tmp_path / "t.toml"
    scene.write_text(f'[mesh]\npath = "{(MODELS / "sphere.obj").as_posix()}"\n[render]\n'
                     "transparent = true\nwidth = 32\nheight = 24\n")
    for name, warned, clip in (("t.jpg", True, False), ("t.png", False, False),
                               ("t.mp4", True, True), ("t.webp", False, False),
                               ("s.webp", True, True),  # animated WebP: RGB frames
                               ("f%02d.png", False, True)):
        clip = ["--turntable", "2"] if clip else []
        proc = cli("render", "--scene", str(scene), *clip, "-o", str(tmp_path / name))
        if proc.returncode != 0 and "PyAV" in proc.stderr:
            continue  # no [video] extra here
        assert proc.returncode == 0, proc.stderr
        assert (f"{name} keeps no transparency" in proc.stderr) == warned, proc.stderr
        assert not warned or ("frames/%04d.png" in proc.stderr) == bool(clip)


def test_a_scene_file_given_as_the_mesh_says_to_use_scene(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text('[mesh]\npath = "x.obj"\n')
    proc = cli("render", str(scene), "-o", str(tmp_path / "o.png"))
    assert proc.returncode == 1 and proc.stderr.strip().splitlines() == [
        f"phongview: error: s.toml is a scene file, not a mesh: give it as --scene {scene}"]


def test_a_reader_trimesh_lacks_a_module_for_names_the_extra(tmp_path, monkeypatch):
    from phongview.errors import MeshError
    from phongview.io import loading

    class Loader:
        @staticmethod
        def load(*args, **kwargs):
            raise ModuleNotFoundError("No module named 'networkx'", name="networkx")

    monkeypatch.setattr(loading, "trimesh_module", lambda: Loader)
    path = tmp_path / "a.3mf"
    path.write_bytes(b"PK")
    with pytest.raises(MeshError, match=r"reading a.3mf needs the module networkx \(pip "
                                        r"install 'phongview\[formats\]'\)"):
        loading._read(path)


def test_a_directory_or_a_mesh_as_scene_is_named(tmp_path):
    proc = cli("render", str(tmp_path))
    assert proc.returncode == 1 and "is a directory" in proc.stderr
    proc = cli("render", "--scene", str(MODELS / "sphere.obj"))
    assert proc.returncode == 1 and "looks like a mesh" in proc.stderr


def test_the_output_format_follows_the_extension(needs_gl, tmp_path):
    for ext, fmt in ((".jpg", "JPEG"), (".webp", "WEBP"), (".tiff", "TIFF"), (".png", "PNG")):
        out = tmp_path / f"cow{ext}"
        proc = cli("render", "--size", "64x48", "-o", str(out))
        assert proc.returncode == 0, proc.stderr
        assert Image.open(out).format == fmt and Image.open(out).size == (64, 48)
    proc = cli("render", "--size", "64x48", "-o", str(tmp_path / "cow.bmp"))
    assert proc.returncode == 1 and "unknown image extension" in proc.stderr
    assert not (tmp_path / "cow.bmp").exists()


def test_pngs_say_their_colour_space(needs_gl, tmp_path):
    cli("render", "--size", "32x24", "-o", str(tmp_path / "s.png"))
    cli("render", "--size", "32x24", "--color-space", "linear", "-o", str(tmp_path / "l.png"))
    srgb, linear = Image.open(tmp_path / "s.png").info, Image.open(tmp_path / "l.png").info
    assert srgb.get("srgb") == 0 and linear.get("gamma") == 1.0 and "srgb" not in linear


def test_success_prints_the_path_unless_quiet(needs_gl, tmp_path):
    out = tmp_path / "x.png"
    loud = cli("render", "--size", "32x24", "-o", str(out))
    assert loud.returncode == 0 and str(out) in loud.stderr
    quiet = cli("render", "--size", "32x24", "-q", "-o", str(out))
    assert quiet.returncode == 0 and quiet.stderr == ""
    verbose = cli("render", "--size", "32x24", "-v", "-o", str(out))
    assert "triangles" in verbose.stderr  # and each step's time (the help says so):
    for step in ("OpenGL context in", "drew 32x24 in", "encoded and wrote in"):
        assert step in verbose.stderr, verbose.stderr
    assert "OpenGL" not in loud.stderr


def test_a_bad_bench_destination_is_refused_before_the_run(tmp_path):
    start = time.perf_counter()
    proc = cli("bench", "--quick", "--json", str(tmp_path / "missing" / "b.json"))
    assert proc.returncode == 1 and "does not exist" in proc.stderr
    assert time.perf_counter() - start < 20  # a quick run takes longer than that


def test_a_transparent_background_matches_the_reference(gl):
    sphere = shapes.icosphere(3)
    scene = phongview.Scene(camera=phongview.Camera(position=(0.3, 0.2, 3.0)),
                            render=phongview.RenderSettings(width=80, height=60, msaa=0,
                                                            transparent=True))
    image, ref = gl.render(scene, sphere), render_reference(scene, sphere)
    inside, outside = interior(ref.covered), interior(~ref.covered)  # away from silhouettes
    assert (image[inside][:, 3] == 255).all() and (image[outside] == 0).all()
    assert max_error(image, ref.rgba, interior(ref.covered)) <= BOUND_LSB


def test_transparent_msaa_edges_keep_their_colour(gl):
    """Coverage goes to alpha and the colour stays the surface's (straight alpha, as PNG
    means it): a white unlit sphere's partly covered edge pixels are still white."""
    white = phongview.Material((1.0, 1.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0)
    scene = phongview.Scene(lights=(), ambient=phongview.AmbientLight((1.0, 1.0, 1.0)),
                            material=white, camera=phongview.Camera(position=(0.3, 0.2, 3.0)),
                            render=phongview.RenderSettings(width=80, height=60, msaa=4,
                                                            transparent=True))
    image = gl.render(scene, shapes.icosphere(3))
    edge = (image[..., 3] > 0) & (image[..., 3] < 255)
    assert edge.sum() > 20 and (image[..., 3] == 0).sum() > 100
    assert image[edge][:, :3].min() >= 254


# -- found by a fuzz run of malformed inputs (a helper) ------------------------------------
def test_gltf_roughness_tiny_or_nan_is_a_material_not_an_error():
    from phongview.io.materials import MAX_SHININESS, pbr_to_phong

    assert pbr_to_phong((1, 1, 1), 0.0, 1e-300).shininess == MAX_SHININESS  # was 1 / 0
    rough = pbr_to_phong((1, 1, 1), float("nan"), float("nan"))  # glTF's defaults: 1 and 1
    assert rough == pbr_to_phong((1, 1, 1), 1.0, 1.0)


def test_a_malformed_gltf_sampler_or_node_cycle_is_one_line(tmp_path):
    import json

    from helpers import gltf_with_image_files

    path = gltf_with_image_files(tmp_path)
    doc = json.loads(path.read_text())
    doc["samplers"], doc["textures"][0]["sampler"] = [5], 0  # not an object: repeat
    path.write_text(json.dumps(doc))
    proc = cli("render", str(path), "--size", "32x24", "-o", str(tmp_path / "a.png"))
    assert proc.returncode == 0, proc.stderr
    doc["nodes"] = [{"mesh": 0, "children": [1]}, {"mesh": 0, "children": [0]}]
    doc["scenes"] = [{"nodes": [0]}]
    path.write_text(json.dumps(doc))
    proc = cli("render", str(path), "--size", "32x24", "-o", str(tmp_path / "b.png"))
    assert proc.returncode == 1 and len(proc.stderr.splitlines()) == 1, proc.stderr
    assert "internal error" not in proc.stderr and "box.gltf" in proc.stderr


def test_too_long_a_file_name_is_one_line_not_an_internal_error(tmp_path):
    proc = cli("render", str(tmp_path / ("x" * 300 + ".stl")), "-o", str(tmp_path / "a.png"))
    assert proc.returncode == 1 and len(proc.stderr.splitlines()) == 1
    assert proc.stderr.startswith("phongview: error: File name too long: ")
    assert len(proc.stderr) < 200


def test_an_infinite_vertex_skips_its_face_and_numpy_says_nothing(needs_gl, tmp_path):
    """The zero-area bound had been taken from an extent with the infinite vertex in it, so
    every face counted as flat and the file was refused."""
    obj = tmp_path / "i.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv inf inf inf\nf 1 2 3\nf 1 2 4\n")
    proc = cli("render", str(obj), "--size", "32x24", "-o", str(tmp_path / "i.png"))
    assert proc.returncode == 0, proc.stderr
    assert all(line.startswith("phongview: ") for line in proc.stderr.splitlines()), proc.stderr
    assert "skipped 1 face with NaN or infinite vertices" in proc.stderr


def test_a_compression_bomb_is_refused_while_it_unpacks(tmp_path, monkeypatch):
    import bz2

    from phongview.errors import MeshError
    from phongview.io import loading

    bomb = tmp_path / "b.obj.bz2"
    bomb.write_bytes(bz2.compress(b"#" * (3 << 20) + b"\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"))
    monkeypatch.setattr(loading, "MAX_FILE_BYTES", 2 << 20)
    with pytest.raises(MeshError, match="b.obj.bz2 unpacks to over"):
        loading.load_mesh(phongview.MeshSource(bomb))


def test_a_newline_in_a_name_and_a_buffer_outside_the_folder_are_one_plain_line(tmp_path):
    folder = tmp_path / "a\nb"
    folder.mkdir()
    proc = cli("render", str(folder / "nope.obj"), "-o", str(tmp_path / "y.png"))
    assert proc.returncode == 1 and len(proc.stderr.splitlines()) == 1, proc.stderr
    import json

    from helpers import gltf_with_image_files

    inner = tmp_path / "in"
    inner.mkdir()
    path = gltf_with_image_files(inner)
    doc = json.loads(path.read_text())
    (tmp_path / "outside.bin").write_bytes((inner / doc["buffers"][0]["uri"]).read_bytes())
    doc["buffers"][0]["uri"] = "../outside.bin"
    path.write_text(json.dumps(doc))
    proc = cli("render", str(path), "-o", str(tmp_path / "z.png"))
    assert proc.returncode == 1 and "outside its folder" in proc.stderr, proc.stderr
    assert "allow_anywhere" not in proc.stderr


def test_unix_habits_and_python_take_what_the_cli_does(tmp_path, needs_gl):
    """From the third hardening pass: -V is --version, a TIFF carries 72 dpi (not 1), and
    Python's background="transparent" is the CLI's."""
    proc = subprocess.run([sys.executable, "-m", "phongview", "-V"], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.startswith("phongview ")
    sphere = str(Path(__file__).parent / "models" / "sphere.obj")
    out = tmp_path / "a.tif"
    proc = subprocess.run([sys.executable, "-m", "phongview", "render", sphere, "--size",
                           "40x30", "-o", str(out)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert tuple(round(v) for v in Image.open(out).info["dpi"]) == (72, 72)
    image = phongview.render(sphere, width=40, height=30, background="transparent")
    assert image.mode == "RGBA" and image.getpixel((0, 0))[3] == 0


def test_float_faces_say_that_the_dtype_is_the_problem():
    import numpy as np

    from phongview.io.loading import load_mesh

    scene = phongview.Scene.from_mesh((np.eye(3), np.array([[0.0, 1.0, 2.0]])))
    with pytest.raises(phongview.PhongviewError, match="faces: expected integer indices, got "
                                                       "float64"):
        load_mesh(scene.mesh)


def test_dash_output_writes_the_png_to_stdout(needs_gl, tmp_path):
    import io

    sphere = str(Path(__file__).parent / "models" / "sphere.obj")
    proc = subprocess.run([sys.executable, "-m", "phongview", "render", sphere, "--size",
                           "40x30", "-o", "-"], capture_output=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    image = Image.open(io.BytesIO(proc.stdout))
    assert image.format == "PNG" and image.size == (40, 30)
    assert not list(tmp_path.iterdir()) and not Path("-").exists()


def test_a_model_that_covers_no_pixel_is_said(needs_gl, tmp_path):
    """A scene's own camera looking away: the flat image is written, with a warning why."""
    sphere = str(Path(__file__).parent / "models" / "sphere.obj")
    scene_file = tmp_path / "away.toml"
    scene_file.write_text(f'[mesh]\npath = "{sphere}"\n[camera]\nposition = [0, 0, 5]\n'
                          'target = [0, 0, 10]\n')
    proc = subprocess.run([sys.executable, "-m", "phongview", "render", "--scene",
                           str(scene_file), "--size", "40x30", "-o", str(tmp_path / "a.png")],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "covers no pixel" in proc.stderr, proc.stderr
    proc = subprocess.run([sys.executable, "-m", "phongview", "render", sphere, "--size",
                           "40x30", "-o", str(tmp_path / "b.png")], capture_output=True,
                          text=True, timeout=60)
    assert "covers no pixel" not in proc.stderr


def test_the_roughness_mapping_is_continuous_and_monotone():
    """It had jumped at roughness 0.1, from 10,000 just below to 4,999 at it."""
    import numpy as np

    from phongview.io.materials import pbr_to_phong

    rough = np.linspace(0.0, 1.0, 20001)
    alpha = np.array([pbr_to_phong((0.5, 0.5, 0.5), 0.0, r).shininess for r in rough])
    assert (np.diff(alpha) <= 1e-9).all()  # smoother is never broader
    assert alpha[0] == 10000.0 and alpha[-1] >= 1.0
    # No jump: a step of 5e-5 in roughness changes the exponent by under 1% (the old cut
    # halved it; the steepest step now, at the cap near 0.084, is 0.24%).
    assert (np.abs(np.diff(alpha)) / alpha[1:]).max() < 0.01


def test_a_glcontext_device_index_that_is_not_there_is_named(needs_gl, tmp_path):
    """It had said "install Mesa's EGL"; as --device 5 does, it names the devices found."""
    sphere = str(Path(__file__).parent / "models" / "sphere.obj")
    for value, said in (("99", "no EGL device 99 (GLCONTEXT_DEVICE_INDEX): found"),
                        ("x", "GLCONTEXT_DEVICE_INDEX: expected an EGL device index")):
        proc = subprocess.run([sys.executable, "-m", "phongview", "render", sphere, "-o",
                               str(tmp_path / "a.png")], capture_output=True, text=True,
                              timeout=60, env={**os.environ, "GLCONTEXT_DEVICE_INDEX": value})
        assert proc.returncode == 1 and said in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1


def test_random_bytes_named_stl_are_not_a_valid_stl(tmp_path):
    """4 KiB of random bytes had said "needs the module charset_normalizer" (without the
    formats extra) or "holds nothing" (with it)."""
    import numpy as np

    from phongview.io.loading import load_mesh

    path = tmp_path / "garbage.stl"
    path.write_bytes(np.random.default_rng(4).integers(0, 256, 4096, np.uint8).tobytes())
    with pytest.raises(phongview.MeshError, match=r"^garbage.stl is not a valid STL file: "
                                                  r"neither binary.*nor ASCII"):
        load_mesh(phongview.MeshSource(path))


def test_a_lines_only_obj_is_lines_and_a_vertices_only_one_a_point_cloud(tmp_path):
    from phongview.io.loading import load_mesh

    path = tmp_path / "lines.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\n")
    assert load_mesh(phongview.MeshSource(path)).described() == "2 line segments (lines)"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    assert load_mesh(phongview.MeshSource(path)).described() == "3 points (a point cloud)"
    path.write_text("v 0 0 0\nv 1 0 0\nl 1 7\n")
    with pytest.raises(phongview.MeshError, match="refers to a vertex that does not exist"):
        load_mesh(phongview.MeshSource(path))


def test_a_crease_angle_over_a_files_own_normals_is_said_to_change_nothing(tmp_path):
    from phongview.io.loading import load_mesh

    sphere = Path(__file__).parent / "models" / "sphere.obj"  # it stores vn
    kept = load_mesh(phongview.MeshSource(sphere, "auto", 10.0))
    assert any("crease angle does not change" in note for note in kept.warnings)
    assert not any("crease" in note for note in load_mesh(phongview.MeshSource(sphere)).warnings)
    smooth = load_mesh(phongview.MeshSource(sphere, "smooth", 10.0))
    assert not any("crease" in note for note in smooth.warnings)


def test_an_obj_may_name_several_material_libraries_on_one_line(tmp_path):
    from phongview.io.materials import read_mtl_overrides

    (tmp_path / "a.mtl").write_text("newmtl red\nKd 1 0 0\n")
    (tmp_path / "b.mtl").write_text("newmtl blue\nKd 0 0 1\n")
    (tmp_path / "with space.mtl").write_text("newmtl green\nKd 0 1 0\n")
    obj = tmp_path / "m.obj"
    obj.write_text("mtllib a.mtl b.mtl\nmtllib with space.mtl\nv 0 0 0\n")
    found = read_mtl_overrides(obj)
    assert {"red", "blue", "green"} <= set(found)


def test_an_upload_that_fails_midway_releases_what_it_made(gl, monkeypatch):
    from phongview.gl import gpu

    glb = Path(__file__).parent / "models" / "multinode.glb"  # two surfaces
    from phongview.io.loading import load_mesh

    mesh = load_mesh(phongview.MeshSource(glb))
    assert len(mesh.surfaces) >= 2
    made, released = [], []
    real_surface, real_release = gpu._surface, gpu.GpuMesh.release

    def second_fails(*args, **kwargs):
        if made:
            raise MemoryError("the second surface")
        made.append(real_surface(*args, **kwargs))
        return made[-1]

    def release(self):
        released.extend(self.surfaces)
        real_release(self)

    monkeypatch.setattr(gpu, "_surface", second_fails)
    monkeypatch.setattr(gpu.GpuMesh, "release", release)
    with gl.ctx, pytest.raises(MemoryError):
        gpu.upload(gl.ctx, mesh)
    assert made and released == made


def test_a_rough_gltf_metal_is_not_black_where_no_highlight_falls(gl, tmp_path):
    """A material without metallicFactor is a metal by glTF's default: its k_d is 0, and
    with k_a = k_d its unlit sides had been black. k_a = k_d + metallic k_s: the colour it
    reflects, lit by the ambient light."""
    import numpy as np
    import trimesh

    from phongview.io.loading import load_mesh
    from phongview.io.materials import pbr_to_phong

    box = trimesh.creation.box()
    box.visual = trimesh.visual.TextureVisuals(material=trimesh.visual.material.PBRMaterial(
        baseColorFactor=[255, 0, 0, 255], roughnessFactor=1.0))  # metallic: glTF's 1
    path = tmp_path / "red.glb"
    box.export(path)
    mesh = load_mesh(phongview.MeshSource(path))
    material = mesh.surfaces[0].material
    assert material.diffuse == (0.0, 0.0, 0.0) and material.ambient[0] > 0.5  # a metal
    s = phongview.Scene.from_mesh(path, width=96, height=72, msaa=0)
    image = gl.render(s, mesh)
    covered = np.any(image[..., :3] != image[0, 0, :3], axis=-1)
    assert covered.sum() > 500 and image[..., 0][covered].min() > 20  # no black side
    dielectric = pbr_to_phong((0.5, 0.2, 0.1), 0.0, 0.5)
    assert dielectric.ambient == dielectric.diffuse  # as before for non-metals


@pytest.mark.parametrize("module, suffix", [("networkx", ".3mf"), ("lxml", ".xaml")])
def test_a_missing_formats_package_names_the_extra_when_the_reader_drops_its_name(
        tmp_path, module, suffix):
    """trimesh re-raises its optional readers' ImportError without ``name``: the message had
    been "No module named 'networkx'" alone."""
    from phongview.io import loading

    path = tmp_path / f"a{suffix}"
    path.write_bytes(b"PK\x03\x04" if suffix == ".3mf" else b"<xml/>")

    def reader(*args, **kwargs):
        raise ModuleNotFoundError(f"No module named '{module}'")  # no name=

    import trimesh

    monkeypatch = pytest.MonkeyPatch()
    monkeypatch.setattr(trimesh, "load", reader)
    monkeypatch.setattr(loading, "check_unpacked_size", lambda *a: None)
    said = rf"reading a{suffix} needs the module {module} \(pip install 'phongview\[formats\]'\)"
    try:
        with pytest.raises(phongview.MeshError, match=said):
            loading.load_mesh(phongview.MeshSource(path))
    finally:
        monkeypatch.undo()


def test_a_scene_file_of_only_a_mesh_gives_the_meshs_own_pixels(gl, tmp_path):
    """A [mesh]-only scene file had drawn a black background and a brighter ambient than
    ``phongview render MESH``: what a file leaves out is what a mesh alone gets, so a batch
    view's camera written into a file with its mesh gives the batch's image."""
    import numpy as np

    sphere = (Path(__file__).parent / "models" / "sphere.obj").as_posix()
    only = tmp_path / "only.toml"
    only.write_text(f'[mesh]\npath = "{sphere}"\n')
    alone = phongview.Scene.from_mesh(sphere)
    assert np.array_equal(gl.render(phongview.load_scene(only)), gl.render(alone))
    camera = phongview.Camera(position=(1.0, 2.0, 3.0), target=(0.0, 0.0, 0.0))
    with_camera = tmp_path / "cam.toml"
    with_camera.write_text(f'[mesh]\npath = "{sphere}"\n[camera]\nposition = [1.0, 2.0, 3.0]\n'
                           'target = [0.0, 0.0, 0.0]\n[render]\nwidth = 200\nheight = 150\n')
    assert np.array_equal(gl.render(phongview.load_scene(with_camera)),
                          gl.render(alone.with_settings(camera=camera, width=200, height=150)))
