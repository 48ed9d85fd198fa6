"""Golden images of real meshes (tests/golden/*.png), regenerated only with --update-goldens."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from helpers import save_failure
from PIL import Image

import phongview
from phongview.resources import default_scene_path
from phongview.scene.file import default_scene

GOLDEN = Path(__file__).parent / "golden"
MODELS = Path(__file__).parent / "models"

#: Goldens may differ from a re-render on another GL driver only where rasterisation rules
#: and MSAA sample patterns differ, i.e. along edges: at most this many 8-bit levels ...
GOLDEN_TOLERANCE_LSB = 2
#: ... except on at most this fraction of the pixels (silhouette and crease pixels).
GOLDEN_OUTLIER_FRACTION = 0.005

SIZE = dict(width=240, height=180)


def _default_scene() -> phongview.Scene:
    scene = phongview.load_scene(default_scene_path())
    return dataclasses.replace(scene, render=dataclasses.replace(scene.render, **SIZE))


def _featuretype() -> phongview.Scene:
    return phongview.Scene(
        mesh=phongview.MeshSource(MODELS / "featuretype.STL", normals="smooth", crease_angle=30),
        material=phongview.Material((0.05, 0.05, 0.08), (0.3, 0.45, 0.7), (0.6, 0.6, 0.6), 60.0),
        lights=(phongview.DirectionalLight(direction=(-0.5, -1.0, -0.7)),
                phongview.PointLight(position=(3.0, 2.0, 4.0), diffuse=(0.3, 0.3, 0.3))),
        render=phongview.RenderSettings(msaa=4, background=(1, 1, 1), **SIZE))


def _as_given(name: str, **framing):
    """A model file as ``phongview render FILE`` shows it: its own materials and textures."""
    def make() -> phongview.Scene:
        scene = default_scene(MODELS / name)
        return dataclasses.replace(scene, render=dataclasses.replace(scene.render, **SIZE),
                                   framing=phongview.Framing(**framing))
    return make


CASES = {
    "cow-default": _default_scene,                     # textured OBJ, MTL with comments
    "featuretype-crease30": _featuretype,              # binary STL, crease-angle normals
    "fuze-obj": _as_given("fuze.obj"),                 # OBJ + MTL + JPEG texture (Ns 0)
    "duck-glb": _as_given("Duck.glb"),                 # GLB, PBR, embedded palette PNG
    "multinode-glb": _as_given("multinode.glb", view="front"),  # nested, instanced, mirrored
    "sphere-mtl": _as_given("sphere.obj"),             # MTL Ka/Kd/Ks/Ns with comments
    "vertex-colour-ply": _as_given("test_pos_color_ascii.ply"),
}
SHARED = Path(__file__).resolve().parents[2] / "shared" / "models"
#: Goldens of ../shared/models files (permissive licences only; checked where the folder is
#: beside the checkout): other people's files whose first image the defaults changed.
SHARED_CASES = {
    "halfdonut-stl": "numpy-stl/stl_ascii/HalfDonut.stl",  # BSD-3-Clause, no normals
    "soup-stl": "trimesh/soup.stl",                        # MIT, a triangle soup
    "truck-glb": "trimesh/CesiumMilkTruck.glb",            # CC-BY-4.0, textured PBR
}
for _name, _relative in SHARED_CASES.items():
    CASES[_name] = _as_given(str(SHARED / _relative))


@pytest.mark.parametrize("name", sorted(CASES))
def test_golden(gl, request, name):
    if name in SHARED_CASES and not (SHARED / SHARED_CASES[name]).is_file():
        pytest.skip(f"{SHARED_CASES[name]}: ../shared/models is not beside this checkout")
    image = gl.render(CASES[name]())
    path = GOLDEN / f"{name}.png"
    if request.config.getoption("--update-goldens"):
        GOLDEN.mkdir(exist_ok=True)
        Image.fromarray(image).save(path)
    assert path.is_file(), f"missing golden {path}: run pytest --update-goldens to create it"
    golden = np.asarray(Image.open(path).convert("RGBA"))
    diff = np.abs(image.astype(np.int16) - golden.astype(np.int16))[..., :3].max(-1)
    outliers = float((diff > GOLDEN_TOLERANCE_LSB).mean())
    if outliers > GOLDEN_OUTLIER_FRACTION:
        save_failure(name, image, golden)
    assert outliers <= GOLDEN_OUTLIER_FRACTION, f"{outliers:.2%} pixels off by > 2 levels"
