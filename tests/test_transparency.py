"""Transparency (#28): opacity from files and settings, composited as the float64 reference
defines it (every surface a ray crosses, sorted, front to back in linear light), the GL's
depth peeling within a level of it in any draw order, and a fast mode beside it."""

from __future__ import annotations

import dataclasses
import itertools
import logging

import numpy as np
import pytest
from helpers import BOUND_LSB, interior, max_error, save_failure

import phongview
from phongview.geometry import shapes
from phongview.geometry.mesh import Mesh, Surface
from phongview.model.reference import render_reference
from phongview.model.variant import Variant, alpha_mode


def _quad(z: float, x0: float, color, opacity: float | None, **material) -> Surface:
    p = np.array([[x0 - 1, -1, z], [x0 + 1, -1, z], [x0 + 1, 1, z], [x0 - 1, 1, z]], float)
    return Surface(p, np.tile([0.0, 0.0, 1.0], (4, 1)), np.array([[0, 1, 2], [0, 2, 3]],
                                                                   np.uint32),
                   phongview.Material(ambient=color, diffuse=color, specular=(0.0, 0.0, 0.0),
                                      shininess=1.0, opacity=opacity, **material))


QUADS = (_quad(0.0, -0.4, (1.0, 0.0, 0.0), 0.5), _quad(0.3, 0.0, (0.0, 1.0, 0.0), 0.4),
         _quad(0.6, 0.4, (0.0, 0.0, 1.0), 0.6))


def _scene(**render) -> phongview.Scene:
    settings = {"width": 120, "height": 90, "msaa": 0, "background": (0.2, 0.2, 0.2), **render}
    return phongview.Scene(camera=phongview.Camera(position=(0.1, 0.05, 4.0)),
                           lights=(phongview.DirectionalLight(direction=(0.0, 0.0, -1.0)),),
                           render=phongview.RenderSettings(**settings))


def _check(gl, scene, mesh, name, mask=None):
    image = gl.render(scene, mesh)
    ref = render_reference(scene, mesh)
    where = np.ones(ref.covered.shape, bool) if mask is None else mask
    error = max_error(image, ref.rgba, where)
    if error > BOUND_LSB:
        save_failure(name, image, ref.rgba)
    assert error <= BOUND_LSB, f"{name}: {error} levels off the reference"
    return image, ref


@pytest.mark.parametrize("count", [2, 3])
def test_overlapping_quads_in_every_draw_order_match_the_reference(gl, count):
    scene = _scene()
    images = []
    for order in itertools.permutations(range(count)):
        mesh = Mesh(tuple(QUADS[i] for i in order))
        image, ref = _check(gl, scene, mesh, f"quads-{count}-{order}",
                            mask=_away_from_edges(scene, QUADS[:count]))
        images.append(image)
    assert all(np.array_equal(images[0], other) for other in images[1:])  # order-independent
    # The overlap is the layers' mix, not any one of them.
    centre = ref.linear[45, 60]
    assert (centre > 0.01).sum() >= 2


def test_reversing_the_face_order_changes_no_pixel(gl):
    sphere = shapes.icosphere(3, material=phongview.Material(diffuse=(0.2, 0.4, 0.9),
                                                           opacity=0.4)).surfaces[0]
    reversed_faces = dataclasses.replace(sphere, indices=sphere.indices[::-1].copy())
    scene = _scene(width=100, height=80)
    assert np.array_equal(gl.render(scene, Mesh((sphere,))),
                          gl.render(scene, Mesh((reversed_faces,))))


def _spheres() -> Mesh:
    glass = phongview.Material(ambient=(0.1, 0.2, 0.6), diffuse=(0.2, 0.4, 0.9),
                               specular=(0.6, 0.6, 0.6), shininess=40.0, opacity=0.35)
    red = phongview.Material(ambient=(0.2, 0.05, 0.05), diffuse=(0.8, 0.2, 0.2),
                             specular=(0.3, 0.3, 0.3), shininess=20.0)
    front = shapes.icosphere(4, material=glass).surfaces[0]
    back = shapes.icosphere(4, radius=0.8, material=red).surfaces[0]
    back = dataclasses.replace(back, positions=back.positions + [0.6, 0.3, -1.5])
    return Mesh((front, back))


def _spheres_scene(**render) -> phongview.Scene:
    settings = {"width": 200, "height": 150, "msaa": 0, "background": (0.05, 0.05, 0.06),
                **render}
    return phongview.Scene(camera=phongview.Camera(position=(0.2, 0.3, 4.5),
                                                   target=(0.2, 0.1, -0.5)),
                           render=phongview.RenderSettings(**settings))


def test_a_transparent_sphere_in_front_of_an_opaque_one(gl):
    mesh = _spheres()
    image, ref = _check(gl, _spheres_scene(), mesh, "spheres",
                        mask=interior(render_reference(_spheres_scene(), mesh).covered))
    opaque = dataclasses.replace(mesh, surfaces=(dataclasses.replace(
        mesh.surfaces[0], material=dataclasses.replace(mesh.surfaces[0].material,
                                                       opacity=1.0)), mesh.surfaces[1]))
    hidden = gl.render(_spheres_scene(), opaque)
    assert (np.abs(image.astype(int) - hidden.astype(int)).max(-1) > 8).sum() > 500  # seen
    # Its back faces are layers too: two of them over the red sphere.
    assert image[75, 100, 0] > hidden[75, 100, 0]


def test_msaa_and_a_transparent_background_work_with_transparency(gl):
    mesh = _spheres()
    msaa = gl.render(_spheres_scene(msaa=4), mesh)
    # 4x MSAA is supersampled on the transparent path: the reference at twice the size,
    # each 2x2 block averaged in linear light.
    from phongview.model.reference import encode

    double = render_reference(_spheres_scene(width=400, height=300), mesh).linear
    averaged = double.reshape(150, 2, 200, 2, 3).mean(axis=(1, 3))
    expected = encode(averaged, "srgb")
    assert max_error(msaa, expected) <= BOUND_LSB
    clear = gl.render(_spheres_scene(transparent=True), mesh)
    ref_clear = render_reference(_spheres_scene(transparent=True), mesh)
    inside = interior(ref_clear.covered)
    assert np.abs(clear[..., 3].astype(int) - ref_clear.rgba[..., 3].astype(int))[inside].max() <= 1
    alpha = clear[..., 3]
    assert alpha[0, 0] == 0 and (alpha == 255).sum() > 100  # the red sphere is opaque
    assert ((alpha > 0) & (alpha < 255)).sum() > 2000      # the glass alone is not


def test_mask_cuts_out_below_the_cutoff(gl):
    quad = _quad(0.0, 0.0, (0.9, 0.6, 0.1), None, alpha_cutoff=0.5)
    alphas = np.array([0.0, 1.0, 1.0, 0.0])  # 0 on the left edge, 1 on the right
    quad = dataclasses.replace(quad, alphas=alphas)
    assert alpha_mode(quad, quad.material) == "mask"
    behind = _quad(-0.5, 0.0, (0.1, 0.2, 0.9), None)
    scene = _scene()
    image, ref = _check(gl, scene, Mesh((quad, behind)), "mask",
                        mask=interior(render_reference(scene, Mesh((quad, behind))).covered))
    row = ref.linear[45]
    assert row[40][2] > row[40][0]  # cut out (alpha about 0.13): the blue one behind
    assert row[85][0] > row[85][2]  # kept (alpha about 0.96): the orange one, opaque


def test_opacity_from_mtl_d_and_tr(tmp_path):
    from phongview.io.loading import load_mesh

    obj = tmp_path / "q.obj"
    obj.write_text("mtllib q.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    for written, opacity in (("d 0.25", 0.25), ("Tr 0.75", 0.25), ("d 0.5\nTr 0.9", 0.5),
                             ("Tr 1.000000", 1.0)):
        (tmp_path / "q.mtl").write_text(f"newmtl m\nKd 1 0 0\n{written}\n")
        assert load_mesh(phongview.MeshSource(obj)).surfaces[0].material.opacity == opacity


def test_opacity_from_gltf_blend_and_mask(tmp_path):
    import trimesh
    from trimesh.visual.material import PBRMaterial

    from phongview.io.loading import load_mesh

    for mode, expected in (("BLEND", (0.5, None)), ("MASK", (0.5, 0.3)), ("OPAQUE", (1.0, None))):
        box = trimesh.creation.box()
        box.visual = trimesh.visual.TextureVisuals(material=PBRMaterial(
            baseColorFactor=[255, 0, 0, 128], alphaMode=mode, alphaCutoff=0.3,
            metallicFactor=0.0))
        path = tmp_path / f"{mode}.glb"
        box.export(path)
        material = load_mesh(phongview.MeshSource(path)).surfaces[0].material
        assert (round(material.opacity, 2), material.alpha_cutoff) == expected, mode


def test_opacity_from_vertex_alpha(gl, tmp_path):
    from phongview.io.loading import load_mesh

    ply = tmp_path / "a.ply"
    ply.write_text("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                   "property float z\nproperty uchar red\nproperty uchar green\n"
                   "property uchar blue\nproperty uchar alpha\nelement face 2\n"
                   "property list uchar int vertex_indices\nend_header\n"
                   "-1 -1 0 255 0 0 64\n1 -1 0 255 0 0 64\n1 1 0 255 0 0 255\n"
                   "-1 1 0 255 0 0 255\n3 0 1 2\n3 0 2 3\n")
    surface = load_mesh(phongview.MeshSource(ply)).surfaces[0]
    assert surface.alphas is not None and surface.alphas.min() == pytest.approx(64 / 255)
    scene = phongview.Scene.from_mesh(str(ply), width=80, height=60, msaa=0,
                                      background=(0.0, 0.0, 0.0), view="front")
    image = gl.render(scene)
    ref = render_reference(scene, load_mesh(scene.mesh))
    assert max_error(image, ref.rgba, interior(ref.covered)) <= BOUND_LSB
    assert image[50, 40, 0] < image[10, 40, 0]  # fainter where alpha is low (the bottom)


def test_more_layers_than_the_most_are_said_and_the_rest_left_out(gl, caplog):
    stack = tuple(_quad(0.1 * k, 0.0, (0.5, 0.5, 0.5), 0.2) for k in range(10))
    scene = _scene(max_layers=8)
    with caplog.at_level(logging.WARNING, logger="phongview"):
        image = gl.render(scene, Mesh(stack))
    assert any("more than 8 transparent layers" in r.message for r in caplog.records)
    eight = gl.render(scene, Mesh(stack[2:]))  # the 8 nearest: what was drawn
    assert max_error(image, eight) <= BOUND_LSB
    assert max_error(gl.render(_scene(max_layers=10), Mesh(stack)),
                     render_reference(scene, Mesh(stack)).rgba,
                     _away_from_edges(scene, stack)) <= BOUND_LSB


def _away_from_edges(scene, surfaces) -> np.ndarray:
    """Pixels that no surface's silhouette passes near (the reference covers inclusively)."""
    mask = np.ones((scene.render.height, scene.render.width), bool)
    for surface in surfaces:
        covered = render_reference(scene, Mesh((surface,))).covered
        mask &= interior(covered) | interior(~covered)
    return mask


def test_the_fast_mode_is_near_the_reference(gl):
    mesh = _spheres()
    ref = render_reference(_spheres_scene(), mesh)
    fast = gl.render(_spheres_scene(transparency="fast"), mesh)
    diff = np.abs(fast[..., :3].astype(int) - ref.rgba[..., :3].astype(int)).max(-1)
    assert diff.mean() < 3 and diff.max() < 64  # an estimate: its error is the bench's


def test_an_opaque_scene_draws_with_the_opaque_program(gl):
    sphere = shapes.icosphere(3)
    scene = _scene()
    from phongview.model.variant import active_lights, variant_for

    material = scene.material.over(sphere.surfaces[0].material)
    variant = variant_for(scene, sphere.surfaces[0], material,
                          active_lights(scene.lights, material), True)
    assert variant.alpha == "opaque" and variant.defines()["ALPHA_BLEND"] == 0
    assert dataclasses.replace(variant, premultiplied_lights=True) == dataclasses.replace(
        Variant(), shading=variant.shading, two_sided=variant.two_sided)
    with gl.ctx:
        assert "u_opacity" not in gl.program(variant)


@pytest.mark.parametrize(("settings", "said"), [
    ({"material": {"opacity": 1.5}}, "material.opacity"),
    ({"material": {"opacity": -0.1}}, "material.opacity"),
    ({"samples": 0}, "render.samples"),
    ({"samples": 5000}, "render.samples"),
    ({"max_layers": 0}, "render.max_layers"),
    ({"transparency": "sorted"}, "render.transparency"),
])
def test_bad_transparency_settings_get_one_line(settings, said):
    with pytest.raises(phongview.SceneError, match=said) as info:
        phongview.Scene().with_settings(**settings)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(("flags", "said"), [
    (["--opacity", "1.5"], "opacity from 0 to 1"),
    (["--samples", "0"], "number of samples"),
    (["--samples", "2000"], "1 to 1,024"),
    (["--max-layers", "0"], "number of layers"),
])
def test_bad_flags_get_one_line(flags, said, tmp_path):
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-m", "phongview", "render", *flags, "-o",
                           str(tmp_path / "x.png")], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and said in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.png").exists()


def test_widths_in_pixels_hold_on_the_supersampled_path(gl):
    """With MSAA, transparency draws at twice the size: an edge is still its width in
    pixels of the image."""
    cube = shapes.icosphere(1, material=phongview.Material(opacity=1.0))
    glass = shapes.icosphere(1, material=phongview.Material(opacity=0.999))
    scene = dataclasses.replace(_scene(msaa=4), aids=phongview.Aids(
        edges="all", edge_width=3.0, edge_color=(1.0, 0.0, 0.0)))
    opaque, blended_ = gl.render(scene, cube), gl.render(scene, glass)

    def red(image):
        return ((image[..., 0].astype(int) - image[..., 1]) > 120).sum()

    assert red(opaque) > 200 and 0.7 < red(blended_) / red(opaque) < 1.4


def test_a_cut_out_is_no_surface_in_the_depth_either(gl):
    from phongview.model.reference import render_reference_aovs

    quad = dataclasses.replace(_quad(0.0, 0.0, (0.9, 0.6, 0.1), None, alpha_cutoff=0.5),
                               alphas=np.array([0.0, 1.0, 1.0, 0.0]))
    scene = _scene()
    ref_depth, _ = render_reference_aovs(scene, Mesh((quad,)))
    for settings in ({}, {"msaa": 4}):  # one draw with the colour; the AOVs' own pass
        s = scene.with_settings(**settings) if settings else scene
        _, depth, _ = gl.render_with_aovs(s, Mesh((quad,)))
        assert np.isinf(depth[45, 40]) and np.isfinite(depth[45, 85])
    assert np.isinf(ref_depth[45, 40]) and np.isfinite(ref_depth[45, 85])


def test_a_gltfs_vertex_alpha_counts_only_where_a_material_blends(tmp_path):
    import trimesh

    from phongview.io.loading import load_mesh
    from phongview.io.materials import gltf_blends

    box = trimesh.creation.box()
    box.visual = trimesh.visual.ColorVisuals(box, vertex_colors=np.tile(
        [255, 0, 0, 100], (8, 1)).astype(np.uint8))
    path = tmp_path / "coloured.glb"
    box.export(path)
    assert load_mesh(phongview.MeshSource(path)).surfaces[0].alphas is None  # OPAQUE
    assert not gltf_blends({"materials": [{"alphaMode": "OPAQUE"}, {}]})
    assert gltf_blends({"materials": [{}, {"alphaMode": "BLEND"}]})
    ply = tmp_path / "coloured.ply"
    box.export(ply)  # a PLY has no alpha mode: its vertex alpha counts
    assert load_mesh(phongview.MeshSource(ply)).surfaces[0].alphas is not None
