"""Loading real and broken files: formats, scene graphs, materials, textures, normals."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from helpers import gltf_with_image_files

import phongview
from phongview.errors import MeshError
from phongview.io.loading import load_mesh
from phongview.io.materials import parse_mtl
from phongview.scene import MeshSource

MODELS = Path(__file__).parent / "models"
SHARED = Path(__file__).resolve().parents[2] / "shared" / "models"
RENDER = "render"

#: Every file in ../shared/models: renders, or the one-line error containing this text.
CORPUS = {
    "assimp/glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb": "finite",
    "assimp/invalid/malformed.obj": "cannot read malformed.obj",
    "common3d/stanford-bunny.obj": RENDER,
    "common3d/suzanne.obj": RENDER,
    "common3d/teapot.obj": RENDER,
    "draco/inf_nan.obj": "inf_nan.obj",
    "draco/test_pos_color_ascii.ply": RENDER,
    "numpy-stl/stl_ascii/HalfDonut.stl": RENDER,
    "pytorch3d/cow_mesh/cow.obj": RENDER,
    "tinygltf/Cube/Cube.gltf": RENDER,
    "trimesh/2D/wrench.dxf": "lines or 2D paths",
    "trimesh/CesiumMilkTruck.glb": RENDER,
    "trimesh/Duck.glb": RENDER,
    "trimesh/ballA.off": RENDER,
    "trimesh/blue_cube.dae": RENDER,
    "trimesh/cap.zip": RENDER,
    "trimesh/empty.stl": "empty.stl",
    "trimesh/emptyIO/obj_wireframe.obj": RENDER,  # its l elements, as lines
    "trimesh/featuretype.STL": RENDER,
    "trimesh/fuze.obj": RENDER,
    "trimesh/fuze.ply": RENDER,
    "trimesh/kinematic.tar.gz": RENDER,
    "trimesh/plane.xaml": RENDER,
    "trimesh/points_ascii.ply": RENDER,  # as round points
    "trimesh/points_cloudcompare.xyz": RENDER,
    "trimesh/pyramids.3mf": RENDER,
    "trimesh/reference.ply": RENDER,
    "trimesh/rgb_cube_with_primitives.gltf": RENDER,
    "trimesh/rock.obj.bz2": RENDER,
    "trimesh/rod.3DXML": RENDER,
    "trimesh/shoulder.zae": RENDER,
    "trimesh/soup.stl": RENDER,
    "trimesh/wallhole.obj": RENDER,
}
SIDECARS = {".mtl", ".png", ".jpg", ".bin", ".md"}
SMALL = phongview.RenderSettings(width=64, height=48, msaa=0)


def _scene(path: Path, **mesh) -> phongview.Scene:
    return phongview.Scene(mesh=MeshSource(path, **mesh),
                           lights=(phongview.DirectionalLight(direction=(-1, -1, -1)),),
                           render=SMALL)


@pytest.mark.skipif(not SHARED.is_dir(), reason="no ../shared/models beside this checkout")
def test_corpus_table_lists_every_file():
    files = {p.relative_to(SHARED).as_posix() for p in SHARED.rglob("*")
             if p.is_file() and p.suffix.lower() not in SIDECARS}
    assert files == set(CORPUS)


@pytest.mark.skipif(not SHARED.is_dir(), reason="no ../shared/models beside this checkout")
@pytest.mark.parametrize("name", sorted(CORPUS))
def test_corpus_file(gl, name):
    expected = CORPUS[name]
    scene = _scene(SHARED / name)
    if expected != RENDER:
        with pytest.raises(MeshError) as info:
            gl.render(scene)
        assert expected in str(info.value) and "\n" not in str(info.value)
        return
    image = gl.render(scene)
    background = image[0, 0, :3]
    assert (image[..., :3] != background).any(axis=-1).mean() > 0.01  # the model is drawn


def test_mtl_with_trailing_comments():
    parsed = parse_mtl("newmtl a\nKa 1.000 1.000 1.000  # white\nKd 0.5 0.25 0.125 # x\n"
                       "Ks 0 0 0\nNs 10.0\nmap_Kd -clamp on tex.png\n")
    assert parsed == {"a": {"ambient": (1.0, 1.0, 1.0), "diffuse": (0.5, 0.25, 0.125),
                            "specular": (0.0, 0.0, 0.0), "shininess": 10.0, "wrap": "clamp",
                            "map": "tex.png"}}


def test_mtl_values_past_floating_point_are_not_values():
    """Found by a fuzz run: Kd 1e999 (inf) failed the render as material.diffuse."""
    mtl = parse_mtl("newmtl m\nKd 1e999 0 0\nKs 0.5 0.5 0.5\nNs 1e400\n")["m"]
    assert "diffuse" not in mtl and "shininess" not in mtl and mtl["specular"] == (0.5,) * 3


def test_mtl_values_that_say_nothing_or_are_negative_are_notes(tmp_path):
    """Found by a fuzz run: they had been dropped or clamped without a word, and so had a
    usemtl name no library defines."""
    notes: list[str] = []
    mtl = parse_mtl("newmtl m\nKd -1 -1 -1\nKs nan nan nan\nKa 0.1 0.1\nNs 8\n"
                    "newmtl n\nKd -1 -1 -1\nNs x\n", notes, "m.mtl")
    assert mtl["m"] == {"diffuse": (0.0, 0.0, 0.0), "shininess": 8.0}
    assert notes == ["m.mtl: Kd -1 -1 -1: below 0, read as 0",  # once for both materials
                     "m.mtl: Ks nan nan nan: not a colour (3 numbers, or 1 for grey); the "
                     "default is used",
                     "m.mtl: Ka 0.1 0.1: not a colour (3 numbers, or 1 for grey); the default "
                     "is used",
                     "m.mtl: Ns x: not a number; the default is used"]
    (tmp_path / "m.mtl").write_text("newmtl m\nKd 1 0 0\n")
    (tmp_path / "t.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl gone\n"
                                    "f 1 2 3\nusemtl m\nf 1 3 2\n")
    warnings = load_mesh(MeshSource(tmp_path / "t.obj")).warnings
    assert warnings == ("t.obj: usemtl 'gone' is in no material library; the default is used",)


def test_mtl_tabs_and_ns_zero():
    # MeshLab writes tabs and "Ns 0" with "Ks 1": no exponent set, read as no highlight.
    parsed = parse_mtl("newmtl\tm\t\nKs 1.0 1.0 1.0\nNs 0.000000\n")
    assert parsed == {"m": {"specular": (0.0, 0.0, 0.0), "shininess": 0.0}}


def test_obj_mtl_values_reach_the_material():
    mesh = load_mesh(MeshSource(MODELS / "sphere.obj"))
    m = mesh.surfaces[0].material
    assert m.ambient == (0.2, 0.05, 0.05) and m.diffuse == (0.8, 0.1, 0.1)
    assert m.specular == (0.9, 0.9, 0.9) and m.shininess == 80.0


def test_cow_texture_and_white_material():
    mesh = load_mesh(MeshSource(Path(phongview.__file__).parent.parent / "assets" / "cow.obj"))
    s = mesh.surfaces[0]
    assert s.texture is not None and s.texture.image.shape == (1024, 1024, 4)
    assert s.material.diffuse == (1.0, 1.0, 1.0) and s.material.specular == (0.0, 0.0, 0.0)
    assert s.uvs is not None and s.uvs.shape == (len(s.positions), 2)


def test_placeholder_image_is_not_a_texture(tmp_path):
    obj = tmp_path / "uv.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    mesh = load_mesh(MeshSource(obj))
    assert mesh.surfaces[0].texture is None


def test_missing_texture_is_a_warning(tmp_path):
    (tmp_path / "m.mtl").write_text("newmtl m\nKd 0.2 0.4 0.6\nmap_Kd missing.png\n")
    obj = tmp_path / "t.obj"
    obj.write_text("mtllib m.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\n"
                   "vt 0 1\nf 1/1 2/2 3/3\n")
    mesh = load_mesh(MeshSource(obj))
    assert mesh.surfaces[0].texture is None
    assert mesh.surfaces[0].material.diffuse == (0.2, 0.4, 0.6)


def test_a_gltfs_missing_images_are_warnings_not_a_black_metal(tmp_path, gl):
    """Found by a new-user trial: Cube.gltf without its PNGs rendered black with no word
    (no metallic map: glTF's default metallic factor 1, so k_d = 0)."""
    path = gltf_with_image_files(tmp_path)
    whole = load_mesh(MeshSource(path))
    assert whole.warnings == () and whole.surfaces[0].texture is not None
    lit = gl.render(phongview.Scene(mesh=MeshSource(path), render=SMALL))
    (tmp_path / "base colour.png").unlink()
    (tmp_path / "mr.png").unlink()
    bare = load_mesh(MeshSource(path))
    assert bare.warnings == (
        "box.gltf: base colour texture 'base colour.png' not found; using the base colour "
        "factor", "box.gltf: metallic-roughness texture 'mr.png' not found; using metallic 0")
    assert bare.surfaces[0].texture is None and bare.surfaces[0].material.diffuse[0] > 0.5
    image = gl.render(phongview.Scene(mesh=MeshSource(path), render=SMALL))
    covered = image[..., :3].max(-1) > lit[0, 0, :3].max() + 10  # brighter than background
    assert covered.mean() > 0.1
    (tmp_path / "base colour.png").write_bytes(b"")  # there, but no image (a fuzz run)
    assert load_mesh(MeshSource(path)).warnings[0] == (
        "box.gltf: base colour texture 'base colour.png' unreadable; using the base colour "
        "factor")


def test_trimesh_placeholder_grey_colours_are_no_colours(tmp_path):
    """trimesh fills in (102, 102, 102, 255) where a reader found no colour it could use
    (plane.xaml's gradient brush rendered near-black, 40% grey in sRGB); a real colour stays."""
    import trimesh

    from phongview.io.objects import mesh_from_trimesh
    from phongview.scene.data import DEFAULT_MATERIAL

    for rgba, given in (((102, 102, 102, 255), False), ((103, 102, 102, 255), True)):
        box = trimesh.creation.box()
        box.visual.face_colors = rgba
        assert box.visual.kind == "face"
        path = tmp_path / "box.xaml"
        surface = mesh_from_trimesh(box, MeshSource(path), path).surfaces[0]
        assert (surface.colors is not None) == given
        if not given:
            assert surface.material.diffuse == DEFAULT_MATERIAL.diffuse


def test_vertex_colours_feed_kd():
    mesh = load_mesh(MeshSource(MODELS / "test_pos_color_ascii.ply"))
    s = mesh.surfaces[0]
    assert s.colors is not None and s.colors.shape == (len(s.positions), 3)
    assert s.material.diffuse == (1.0, 1.0, 1.0)
    assert s.colors.max() <= 1.0 and s.colors.std() > 0.05


def test_scene_graph_nested_instanced_mirrored():
    mesh = load_mesh(MeshSource(MODELS / "multinode.glb"))
    assert len(mesh.surfaces) == 3  # box twice (instanced) and the mirrored cone
    for s in mesh.surfaces:
        # Winding stays outward after every transform, the mirror included.
        p = s.positions[s.indices]
        n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        centroid = s.positions.mean(axis=0)
        outward = np.einsum("ij,ij->i", n, p.mean(axis=1) - centroid)
        assert (outward >= -1e-9).mean() > 0.95
        # Normals are unit and agree with the winding.
        assert np.allclose(np.linalg.norm(s.normals, axis=1), 1.0)
    colours = sorted(tuple(round(c, 2) for c in s.material.diffuse) for s in mesh.surfaces)
    assert colours[0][2] > colours[0][0]  # one blue (the cone), two red boxes
    sizes = sorted(float(np.ptp(s.positions[:, 1])) for s in mesh.surfaces)
    assert sizes[0] == pytest.approx(0.5, abs=1e-9) and sizes[-1] == pytest.approx(1.0)


@pytest.mark.parametrize("mode,crease", [("smooth", None), ("smooth", 30.0), ("flat", None)])
def test_normals_modes_are_unit_and_finite(mode, crease):
    mesh = load_mesh(MeshSource(MODELS / "featuretype.STL", normals=mode, crease_angle=crease))
    s = mesh.surfaces[0]
    assert np.all(np.isfinite(s.normals))
    assert np.allclose(np.linalg.norm(s.normals, axis=1), 1.0)
    if mode == "flat":
        assert len(s.positions) == 3 * len(s.indices)


def test_crease_angle_splits_sharp_edges():
    cube = MODELS / "featuretype.STL"
    smooth = load_mesh(MeshSource(cube, normals="smooth")).surfaces[0]
    creased = load_mesh(MeshSource(cube, normals="smooth", crease_angle=30)).surfaces[0]

    def corner_dots(s):  # each corner's normal against its own face's normal
        p = s.positions[s.indices]
        fn = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        fn /= np.linalg.norm(fn, axis=1, keepdims=True) + 1e-300
        return np.einsum("ij,ikj->ik", fn, s.normals[s.indices])

    # A CAD part is mostly flat faces meeting at right angles: smoothing bends the normals at
    # every edge corner, the 30-degree crease keeps each face's own normal there.
    assert (corner_dots(smooth) < 0.99).mean() > 0.3
    assert (corner_dots(creased) < 0.99).mean() < 0.1


def test_bad_file_normals_are_recomputed(tmp_path):
    obj = tmp_path / "n.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 0\nvn nan 0 1\nvn 0 0 5\n"
                   "vn 0 0 1\nf 1//1 2//2 3//3\nf 2//2 4//4 3//3\n")
    s = load_mesh(MeshSource(obj)).surfaces[0]
    assert np.all(np.isfinite(s.normals))
    assert np.allclose(s.normals, [0, 0, 1])


BROKEN = {
    "empty.obj": (b"", "empty"),
    "nan.obj": (b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "finite"),
    "inf.stl": (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex inf 0 0\nvertex 1 0 0\n"
                b"vertex 0 1 0\nendloop\nendfacet\nendsolid x\n", "finite"),
    "range.off": (b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "range"),
    "negative.off": (b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -9\n", "negative.off"),
    "garbage.ply": (b"ply\nformat ascii 1.0\nelement vertex 2\nend_header\nfoo bar\n", "garbage"),
    "garbage.glb": (b"glTF\x02\x00\x00\x00\xff\xff\x00\x00junk", "garbage.glb"),
    "point.obj": (b"v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n", "zero area"),
    "unknown.xyzzy": (b"hello", "xyzzy"),
}


@pytest.mark.parametrize("name", sorted(BROKEN))
def test_broken_files_give_one_line(tmp_path, name):
    data, needle = BROKEN[name]
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(MeshError) as info:
        load_mesh(MeshSource(path))
    message = str(info.value)
    assert needle in message and "\n" not in message, message


def test_partly_nan_mesh_renders_the_finite_part(tmp_path):
    obj = tmp_path / "part.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nf 1 2 3\nf 1 2 4\n")
    mesh = load_mesh(MeshSource(obj))
    assert mesh.triangle_count == 1 and any("NaN" in w for w in mesh.warnings)


def test_framing_views_and_up(gl):
    base = _scene(MODELS / "featuretype.STL")
    images = {}
    for view in ("front", "side", "top", "iso"):
        for up in ("+Y", "+Z"):
            s = dataclasses.replace(base, framing=phongview.Framing(view=view, up=up))
            images[view, up] = gl.render(s)
            assert (images[view, up][..., :3] != images[view, up][0, 0, :3]).any()
    assert not np.array_equal(images["front", "+Y"], images["side", "+Y"])
    assert not np.array_equal(images["front", "+Y"], images["front", "+Z"])


FAST_FILES = ["featuretype.STL", "fuze.obj", "sphere.obj"]


@pytest.mark.parametrize("name", FAST_FILES + ["cow"])
def test_fast_path_equals_trimesh_path(gl, monkeypatch, name, tmp_path):
    """The trimesh-free readers give the image trimesh's path gives."""
    import phongview.io.loading as loading
    from phongview.io.fastload import read_fast

    path = (Path(phongview.__file__).parent.parent / "assets" / "cow.obj" if name == "cow"
            else MODELS / name)
    assert read_fast(path) is not None  # it does take the fast path
    scene = _scene(path)
    scene = dataclasses.replace(scene, render=phongview.RenderSettings(width=160, height=120,
                                                                       msaa=0))
    fast_mesh = load_mesh(MeshSource(path))
    monkeypatch.setattr(loading, "read_fast", lambda p: None)
    slow_mesh = load_mesh(MeshSource(path))
    assert [s.material for s in fast_mesh.surfaces] == [s.material for s in slow_mesh.surfaces]
    assert [s.texture is None for s in fast_mesh.surfaces] == \
        [s.texture is None for s in slow_mesh.surfaces]
    assert np.allclose(fast_mesh.bounds, slow_mesh.bounds)
    fast, slow = gl.render(scene, fast_mesh), gl.render(scene, slow_mesh)
    diff = np.abs(fast.astype(int) - slow.astype(int))[..., :3].max(-1)
    assert (diff > 1).mean() < 0.002  # at most a few edge pixels where ties break differently


def test_fast_ply_with_colours_and_stl(tmp_path, monkeypatch):
    import trimesh

    import phongview.io.loading as loading
    from phongview.io.fastload import read_fast

    sphere = trimesh.creation.icosphere(2)
    rng = np.random.default_rng(0)
    sphere.visual.vertex_colors = rng.integers(0, 255, (len(sphere.vertices), 4))
    for name in ("c.ply", "c.stl"):
        (tmp_path / name).write_bytes(sphere.export(file_type=name[-3:]))
        assert read_fast(tmp_path / name) is not None
        fast = load_mesh(MeshSource(tmp_path / name))
        monkeypatch.setattr(loading, "read_fast", lambda p: None)
        slow = load_mesh(MeshSource(tmp_path / name))
        monkeypatch.undo()
        a, b = fast.surfaces[0], slow.surfaces[0]
        assert np.allclose(a.positions, b.positions) and np.allclose(a.normals, b.normals)
        assert (a.colors is None) == (b.colors is None)
        if a.colors is not None:
            assert np.allclose(a.colors, b.colors)
        assert a.material == b.material


def test_pbr_to_phong_rule():
    from phongview.io.materials import pbr_to_phong

    dielectric = pbr_to_phong((0.8, 0.4, 0.2), metallic=0.0, roughness=0.5)
    assert dielectric.diffuse == pytest.approx((0.8, 0.4, 0.2))
    assert dielectric.specular == pytest.approx((0.04,) * 3)
    # The Blinn exponent 2 / r^4 - 2 = 30 for N.H, as an R.V exponent of the same width.
    assert dielectric.shininess == pytest.approx(7.33, abs=0.01)
    metal = pbr_to_phong((0.9, 0.6, 0.3), metallic=1.0, roughness=1.0)
    assert metal.diffuse == pytest.approx((0, 0, 0))
    assert metal.specular == pytest.approx((0.9, 0.6, 0.3))
    assert metal.shininess == 1.0  # fully rough: the broadest lobe, not 0^0 = 1 everywhere
    assert pbr_to_phong((1, 1, 1), 0.0, 0.0).shininess == 10000.0


def test_malformed_vertex_rows_are_one_line(tmp_path):
    # trimesh reads a corrupted OBJ like this one into a (N, 1) vertex array.
    text = (MODELS / "sphere.obj").read_text().splitlines()
    text[10] = "v 0.1 0.2"
    text.insert(20, "v 1 2 3 4 5 6 7")
    path = tmp_path / "bad.obj"
    path.write_text("\n".join(text) + "\n")
    try:
        mesh = load_mesh(MeshSource(path))
    except MeshError as exc:
        assert "\n" not in str(exc)
    else:
        assert all(s.positions.shape[1] == 3 for s in mesh.surfaces)


def test_fast_obj_reader_does_not_misread_mixed_face_forms(tmp_path):
    # One slash per token on average, but three different forms: must not be read as a/b.
    path = tmp_path / "mixed.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n"
                    "f 1/1 2/2/1 3\n")
    mesh = load_mesh(MeshSource(path))
    s = mesh.surfaces[0]
    assert mesh.triangle_count == 1
    assert np.allclose(sorted(map(tuple, s.positions[s.indices[0]])),
                       [(0, 0, 0), (0, 1, 0), (1, 0, 0)])


def test_a_ply_with_int64_properties_falls_back_to_trimesh(tmp_path):
    """The fast reader gives up on anything it does not expect (here an int64 property, a
    KeyError in its type table) and trimesh reads the file."""
    header = (b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
              b"property float y\nproperty float z\nproperty int64 id\nelement face 1\n"
              b"property list uchar int vertex_indices\nend_header\n")
    vertices = np.zeros(3, dtype=[("xyz", "<f4", 3), ("id", "<i8")])
    vertices["xyz"] = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    face = np.uint8(3).tobytes() + np.array([0, 1, 2], "<i4").tobytes()
    path = tmp_path / "int64.ply"
    path.write_bytes(header + vertices.tobytes() + face)
    mesh = load_mesh(MeshSource(path))
    assert mesh.triangle_count == 1


def test_face_colours_survive_a_skipped_face(tmp_path):
    """One face with a NaN vertex is skipped; the other faces keep their own colours."""
    import trimesh

    box = trimesh.creation.box()
    colours = np.tile([200, 30, 30, 255], (len(box.faces), 1)).astype(np.uint8)
    colours[::2] = [30, 200, 30, 255]
    vertices = np.vstack([box.vertices, [[np.nan, 0, 0]]])
    faces = np.vstack([box.faces, [[0, 1, len(vertices) - 1]]])
    colours = np.vstack([colours, [[0, 0, 200, 255]]])
    mesh_in = trimesh.Trimesh(vertices, faces, face_colors=colours, process=False)
    path = tmp_path / "box.ply"
    path.write_bytes(trimesh.exchange.ply.export_ply(mesh_in, encoding="ascii"))
    mesh = load_mesh(MeshSource(path))
    s = mesh.surfaces[0]
    assert s.colors is not None and mesh.triangle_count == len(box.faces)
    corner = s.colors[s.indices[:, 0]]  # each face's colour, linear
    assert np.allclose(corner[0, 1] > corner[0, 0], True) and corner[1, 0] > corner[1, 1]
    assert any("skipped 1 face with" in note for note in mesh.warnings)


@pytest.mark.parametrize("roughness", [0.15, 0.3, 0.5, 0.7])
def test_a_gltf_highlight_is_as_wide_as_its_blinn_lobe(roughness):
    """Sweep V through the mirror direction: phongview's R.V highlight (from the glTF
    material) falls to half at the same angle as the Blinn-Phong N.H lobe it stands for."""
    from phongview.io.materials import pbr_to_phong

    blinn = 2 / roughness**4 - 2
    phong = pbr_to_phong((1, 1, 1), 0.0, roughness).shininess
    d = np.linspace(0.0, np.pi / 2, 200_001)  # the angle between V and R
    half_blinn = d[np.argmax(np.cos(d / 2) ** blinn < 0.5)]
    half_phong = d[np.argmax(np.cos(d) ** phong < 0.5)]
    assert half_phong == pytest.approx(half_blinn, abs=1e-4)
    assert half_phong != pytest.approx(d[np.argmax(np.cos(d) ** blinn < 0.5)], abs=1e-3)
    if roughness <= 0.3:  # narrow lobes: a quarter of the Blinn exponent
        assert phong == pytest.approx(blinn / 4, rel=0.02)


def test_the_obj_readers_vectorised_steps_equal_their_plain_forms():
    """The fast OBJ reader's row unique (one int64 key a row) equals np.unique(axis=0),
    overflowing bounds included; its one-pass face check takes only single-spaced
    triangles of one form, and the plain path reads everything else."""
    from phongview.io.fastload import _corners, _uniform_triangles, _unique_rows

    rng = np.random.default_rng(3)
    for rows in (rng.integers(0, 9, (500, 3)), np.array([[2**40, 2**30, 1], [0, 0, 0]])):
        want, where = np.unique(rows, axis=0, return_inverse=True)
        got, at = _unique_rows(rows)
        assert np.array_equal(got, want) and np.array_equal(at.ravel(), where.ravel())
    assert _uniform_triangles(["1/2 3/4 5/6"]).tolist() == [[1, 2, 0], [3, 4, 0], [5, 6, 0]]
    assert _uniform_triangles(["1//2 3/4/5 6//7"]).tolist() == [[1, 0, 2], [3, 4, 5], [6, 0, 7]]
    for odd in ("1/2 3/4/5 6", "1 2 3 4", "1  2 3", "-1 2 3", "1 2 3 "):
        assert _uniform_triangles([odd]) is None
    assert _corners(["1 2 3 4"]).tolist() == [[1, 0, 0], [2, 0, 0], [3, 0, 0],
                                              [1, 0, 0], [3, 0, 0], [4, 0, 0]]
    assert _corners(["1  2\t3 "]).tolist() == [[1, 0, 0], [2, 0, 0], [3, 0, 0]]


def test_a_gzipped_mesh_reads_as_its_plain_file(tmp_path):
    """Found by a new-user trial: model.obj.gz was "file_type 'gz' not supported" (trimesh
    opens .bz2 and .tar.gz itself, not a bare .gz)."""
    import gzip

    plain = load_mesh(MeshSource(MODELS / "sphere.obj"))
    packed = tmp_path / "sphere.obj.gz"
    packed.write_bytes(gzip.compress((MODELS / "sphere.obj").read_bytes()))
    mesh = load_mesh(MeshSource(packed))
    assert mesh.triangle_count == plain.triangle_count
    assert np.allclose(np.sort(mesh.surfaces[0].positions, axis=0),
                       np.sort(plain.surfaces[0].positions, axis=0))


def _load(path: Path) -> phongview.geometry.mesh.Mesh:
    return load_mesh(phongview.MeshSource(path))


def test_what_a_file_names_and_is_not_there_is_a_warning(tmp_path):
    """A missing MTL library (on the fast path and on trimesh's) and a PLY's missing
    TextureFile had rendered without a word; a found one says nothing."""
    triangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
    (tmp_path / "plain.obj").write_text("mtllib gone.mtl\n" + triangle)
    (tmp_path / "coloured.obj").write_text("mtllib gone.mtl\n" + triangle.replace(
        "0\n", "0 1 0 0\n"))  # vertex colours: trimesh's path
    (tmp_path / "found.obj").write_text("mtllib here.mtl\n" + triangle)
    (tmp_path / "here.mtl").write_text("newmtl m\nKd 1 0 0\n")
    (tmp_path / "a.ply").write_text(
        "ply\nformat ascii 1.0\ncomment TextureFile gone uv.png\nelement vertex 3\n"
        "property float x\nproperty float y\nproperty float z\nelement face 1\n"
        "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    for name, said in (("plain.obj", "material library 'gone.mtl' not found"),
                       ("coloured.obj", "material library 'gone.mtl' not found"),
                       ("a.ply", "texture 'gone uv.png' not found")):
        assert any(said in w for w in _load(tmp_path / name).warnings), name
    (tmp_path / "gone uv.png").write_bytes(b"")  # there, but empty: trimesh drops it too
    assert any("texture 'gone uv.png' unreadable" in w for w in _load(tmp_path / "a.ply")
               .warnings)
    assert _load(tmp_path / "found.obj").warnings == ()


def test_a_missing_buffer_and_a_face_past_the_vertices_are_said_plainly(tmp_path):
    gltf = tmp_path / "cube.gltf"
    gltf.write_text('{"asset": {"version": "2.0"}, "buffers": [{"uri": "cube.bin", '
                    '"byteLength": 36}], "bufferViews": [{"buffer": 0, "byteLength": 36}], '
                    '"accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, '
                    '"type": "VEC3"}], "meshes": [{"primitives": [{"attributes": '
                    '{"POSITION": 0}}]}], "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}]}')
    with pytest.raises(MeshError, match="the file cube.bin it refers to is missing"):
        _load(gltf)
    obj = tmp_path / "past.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 12//1\n")
    with pytest.raises(MeshError, match="a face refers to a vertex that is not there"):
        _load(obj)
