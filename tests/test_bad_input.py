"""Bad input of every kind: one documented error type, nothing half-written, nothing read
outside the model's directory, and GL resources that stay flat."""

from __future__ import annotations

import dataclasses
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import phongview
from phongview.cli.main import main
from phongview.errors import MeshError, PhongviewError, SceneError
from phongview.io.loading import load_mesh
from phongview.scene import MeshSource
from phongview.scene.file import parse_scene

MODELS = Path(__file__).parent / "models"
FORMATS = ["featuretype.STL", "fuze.obj", "Duck.glb", "test_pos_color_ascii.ply",
           "multinode.glb", "sphere.obj"]
FUZZ = settings(max_examples=60, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


def _load_or_error(path: Path) -> None:
    """Loading either works or raises MeshError with one line: nothing else escapes."""
    try:
        load_mesh(MeshSource(path))
    except MeshError as exc:
        assert "\n" not in str(exc)


@pytest.mark.parametrize("name", FORMATS)
@pytest.mark.parametrize("fraction", [0.0, 0.1, 0.5, 0.97])
def test_truncated_files(tmp_path, name, fraction):
    data = (MODELS / name).read_bytes()
    path = tmp_path / name
    path.write_bytes(data[:int(len(data) * fraction)])
    if fraction == 0.0:
        with pytest.raises(MeshError, match="empty"):
            load_mesh(MeshSource(path))
    else:
        _load_or_error(path)


@pytest.mark.parametrize("suffix", [".obj", ".stl", ".ply", ".off", ".glb", ".gltf", ".3mf",
                                    ".dae", ".zip", ".xyz"])
def test_garbage_files(tmp_path, suffix):
    rng = np.random.default_rng(len(suffix))
    path = tmp_path / f"garbage{suffix}"
    path.write_bytes(rng.integers(0, 256, 4096, dtype=np.uint8).tobytes())
    _load_or_error(path)


@FUZZ
@given(data=st.binary(min_size=1, max_size=600), suffix=st.sampled_from(
    [".obj", ".stl", ".ply", ".off", ".glb"]))
def test_fuzz_mesh_loading(tmp_path_factory, data, suffix):
    path = tmp_path_factory.mktemp("fuzz") / f"f{suffix}"
    prefix = {".ply": b"ply\nformat ascii 1.0\n", ".off": b"OFF\n", ".glb": b"glTF\x02\0\0\0",
              ".stl": b"solid x\n", ".obj": b"v 0 0 0\n"}[suffix]
    path.write_bytes(prefix + data)
    _load_or_error(path)


_value = st.recursive(
    st.none() | st.booleans() | st.integers(-10, 10**6) | st.floats(allow_nan=True)
    | st.text(max_size=8),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(
        st.sampled_from(["path", "diffuse", "type", "position", "width", "msaa", "x"]),
        children, max_size=4),
    max_leaves=12)
_tables = st.dictionaries(
    st.sampled_from(["mesh", "material", "ambient", "light", "camera", "render", "framing",
                     "bogus"]),
    _value | st.dictionaries(st.sampled_from(
        ["path", "normals", "ambient", "diffuse", "specular", "shininess", "color", "position",
         "target", "up", "fov_y", "width", "height", "msaa", "color_space", "two_sided",
         "direction", "type", "view"]), _value, max_size=6)
    | st.lists(st.dictionaries(st.sampled_from(["type", "direction", "position", "diffuse"]),
                               _value, max_size=4), max_size=3),
    max_size=5)


@FUZZ
@given(doc=_tables)
def test_fuzz_scene_parser(doc):
    try:
        scene = parse_scene(doc, Path("/tmp"))
    except SceneError as exc:
        assert "\n" not in str(exc)
    else:
        assert isinstance(scene, phongview.Scene)


def test_invalid_toml_gives_line_and_column(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[render]\nwidth = 800\nheight = = 3\n')
    with pytest.raises(SceneError, match=r"line 3, column"):
        phongview.load_scene(path)


def test_output_is_written_atomically(tmp_path, capsys, monkeypatch, renderer):
    out = tmp_path / "out.png"
    out.write_bytes(b"previous")
    from PIL import Image

    def broken_save(self, fp, *args, **kwargs):
        if isinstance(fp, (str, os.PathLike)):
            with open(fp, "wb") as f:
                f.write(b"partial")
        else:
            fp.write(b"partial")
        raise OSError("disk full")

    monkeypatch.setattr(Image.Image, "save", broken_save)
    code = main(["render", str(MODELS / "featuretype.STL"), "--size", "32x24", "-o", str(out)])
    assert code != 0 and "disk full" in capsys.readouterr().err
    assert out.read_bytes() == b"previous"  # the old file intact, no partial one
    assert os.listdir(tmp_path) == ["out.png"]  # and no temporary left behind


def test_output_into_a_directory_or_missing_one(tmp_path, capsys):
    for target in (tmp_path, tmp_path / "missing" / "x.png"):
        assert main(["render", "--size", "32x24", "-o", str(target)]) != 0
        assert capsys.readouterr().err.startswith("phongview: error: ")


def test_msaa_above_the_limit_is_clamped(gl):
    import logging

    seen: list[str] = []
    handler = logging.Handler()
    handler.emit = lambda record: seen.append(record.getMessage())  # type: ignore[method-assign]
    logging.getLogger("phongview").addHandler(handler)
    try:
        s = phongview.Scene(mesh=MeshSource(MODELS / "featuretype.STL"),
                            render=phongview.RenderSettings(width=32, height=24, msaa=64))
        assert gl.render(s).shape == (24, 32, 4)
    finally:
        logging.getLogger("phongview").removeHandler(handler)
    assert any("msaa 64" in m for m in seen)


# ---- security -------------------------------------------------------------------------------

def _secret(tmp_path: Path) -> Path:
    outside = tmp_path / "outside"
    outside.mkdir()
    shutil.copy(MODELS / "fuze uv.jpg", outside / "secret.jpg")
    (outside / "secret.mtl").write_text("newmtl m\nKd 0.1 0.9 0.1\n")
    return outside


def test_obj_references_outside_are_not_followed(tmp_path):
    _secret(tmp_path)
    model = tmp_path / "model"
    model.mkdir()
    (model / "local.mtl").write_text("newmtl m\nKd 0.5 0.5 0.5\nmap_Kd ../outside/secret.jpg\n")
    for name, mtllib in [("up.obj", "../outside/secret.mtl"),
                         ("abs.obj", str(tmp_path / "outside" / "secret.mtl")),
                         ("tex.obj", "local.mtl")]:
        (model / name).write_text(f"mtllib {mtllib}\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                  "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
        s = load_mesh(MeshSource(model / name)).surfaces[0]
        assert s.material.diffuse != (0.1, 0.9, 0.1)  # the outside MTL was not read
        assert s.texture is None                      # nor the outside texture


def test_gltf_references_outside_or_remote_are_refused(tmp_path):
    outside = _secret(tmp_path)
    src = (MODELS / "multinode.glb")
    import trimesh

    scene = trimesh.load(src)
    model = tmp_path / "model"
    model.mkdir()
    files = scene.export(file_type="gltf")
    doc = __import__("json").loads(files["model.gltf"])
    buffer_name = doc["buffers"][0]["uri"]
    (outside / buffer_name).write_bytes(files[buffer_name])
    for uri in (f"../outside/{buffer_name}", str(outside / buffer_name),
                f"http://127.0.0.1:9/{buffer_name}"):
        doc["buffers"][0]["uri"] = uri
        path = model / "m.gltf"
        path.write_text(__import__("json").dumps(doc))
        with pytest.raises(MeshError):
            load_mesh(MeshSource(path))


def test_decompression_bomb_texture_is_a_clear_error(tmp_path):
    from PIL import Image

    big = Image.new("L", (20000, 10000))
    big.save(tmp_path / "bomb.png", optimize=False)
    (tmp_path / "b.mtl").write_text("newmtl m\nmap_Kd bomb.png\n")
    (tmp_path / "b.obj").write_text("mtllib b.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                    "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    try:
        mesh = load_mesh(MeshSource(tmp_path / "b.obj"))
    except MeshError as exc:
        assert "\n" not in str(exc)
    else:  # or loaded without the texture, with a warning that says why
        assert mesh.surfaces[0].texture is None and mesh.warnings


# ---- resources ------------------------------------------------------------------------------

def _rss_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def test_frames_and_meshes_keep_memory_flat(gl):
    from phongview.geometry import shapes

    s = phongview.Scene(lights=(phongview.DirectionalLight(),),
                        render=phongview.RenderSettings(width=64, height=48, msaa=0))
    mesh = shapes.icosphere(3)
    for _ in range(50):
        gl.render(s, mesh)
    start = _rss_mib()
    for _ in range(1000):
        gl.render(s, mesh)
    for i in range(100):  # 100 distinct meshes through one renderer
        gl.render(s, shapes.icosphere(2, radius=1.0 + i / 100))
    grown = _rss_mib() - start
    assert grown < 40, f"memory grew by {grown:.1f} MiB"
    assert gl.upload_count <= 4


def test_failed_render_leaves_the_renderer_usable(gl, tmp_path):
    bad = phongview.Scene(mesh=MeshSource(tmp_path / "missing.obj"))
    with pytest.raises(PhongviewError):
        gl.render(bad)
    good = dataclasses.replace(bad, mesh=MeshSource(MODELS / "featuretype.STL"),
                               render=phongview.RenderSettings(width=32, height=24))
    assert gl.render(good)[..., :3].std() > 0


def test_mesh_too_big_for_memory_is_refused(monkeypatch):
    import phongview.io.surfaces as geometry

    monkeypatch.setattr(geometry, "_available_memory", lambda: 2**20)  # 1 MiB free
    with pytest.raises(MeshError, match="GiB of memory is free"):
        load_mesh(MeshSource(MODELS / "featuretype.STL"))  # needs about 2.5 MB


def test_unwritable_output_is_one_line(needs_gl, tmp_path, capsys):
    code = main(["render", str(MODELS / "featuretype.STL"), "--size", "16x12", "-o",
                 "/proc/phongview-test.png"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code != 0 and len(err) == 1 and err[0].startswith("phongview: error: cannot write")


def test_far_outlier_vertices_do_not_blank_the_image(gl, tmp_path):
    """A corrupt vertex at 1e30 must not frame the mesh down to nothing."""
    from phongview.geometry import shapes

    s = shapes.icosphere(3).surfaces[0]
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in s.positions] + ["v 1e30 0 0"]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in s.indices]
    n = len(s.positions)
    lines.append(f"f 1 2 {n + 1}")  # one face reaching the outlier
    path = tmp_path / "outlier.obj"
    path.write_text("\n".join(lines) + "\n")
    scene = phongview.Scene(mesh=MeshSource(path),
                            lights=(phongview.DirectionalLight(direction=(-1, -1, -1)),),
                            render=phongview.RenderSettings(width=64, height=48, msaa=0))
    image = gl.render(scene)
    background = image[0, 0, :3]
    assert (image[..., :3] != background).any(axis=-1).mean() > 0.1


def test_library_errors_are_cut_to_one_line():
    from phongview.errors import first_line

    assert first_line(ValueError("bad header\n  at byte 12")) == "bad header"
    assert first_line(OSError()) == "OSError"  # no message: its type, never an IndexError
