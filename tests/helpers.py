"""Shared test helpers: scenes with a known answer and image comparison."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

import phongview
from phongview.batch.inputs import Item
from phongview.batch.job import Job
from phongview.model.reference import render_reference

FAILURES = Path(__file__).parent / "failures"

#: The core's accuracy bound: GL and the float64 reference agree to one 8-bit level.
BOUND_LSB = 1

MATERIAL = phongview.Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.6, 0.5, 0.4),
                              specular=(0.5, 0.5, 0.5), shininess=20.0)


def sphere_arrays() -> tuple[np.ndarray, np.ndarray]:
    """trimesh's icosphere(3) as (vertices, faces) arrays: an in-memory mesh."""
    import trimesh

    t = trimesh.creation.icosphere(3)
    return np.asarray(t.vertices), np.asarray(t.faces)


def interior(covered: np.ndarray, margin: int = 1) -> np.ndarray:
    """Pixels whose (2*margin+1)^2 neighbourhood is all covered: away from the silhouette."""
    out = covered.copy()
    h, w = covered.shape
    for dy in range(-margin, margin + 1):
        for dx in range(-margin, margin + 1):
            shifted = np.zeros_like(covered)
            shifted[max(dy, 0):h + min(dy, 0), max(dx, 0):w + min(dx, 0)] = \
                covered[max(-dy, 0):h + min(-dy, 0), max(-dx, 0):w + min(-dx, 0)]
            out &= shifted
    return out


def max_error(a: np.ndarray, b: np.ndarray, mask: np.ndarray | None = None) -> int:
    """Largest per-channel difference in 8-bit levels (RGB), over ``mask`` if given."""
    diff = np.abs(a[..., :3].astype(np.int16) - b[..., :3].astype(np.int16)).max(axis=-1)
    return int(diff[mask].max() if mask is not None else diff.max())


def scene(color_space: str = "linear", lights=None, camera=None, material=MATERIAL,
          size=(200, 150), **render) -> phongview.Scene:
    if lights is None:
        lights = (phongview.DirectionalLight(direction=(0.2, 0.1, -1.0)),
                  phongview.PointLight(position=(0.6, 0.8, 1.5), diffuse=(0.5, 0.4, 0.3),
                                       specular=(0.8, 0.8, 0.8)))
    settings = {"width": size[0], "height": size[1], "msaa": 0, "color_space": color_space}
    settings.update(render)
    return phongview.Scene(
        material=material, ambient=phongview.AmbientLight((0.2, 0.2, 0.2)), lights=lights,
        camera=camera or phongview.Camera(position=(0.3, 0.2, 3.0), target=(0.0, 0.0, 0.0)),
        render=phongview.RenderSettings(**settings))


def save_failure(name: str, actual: np.ndarray, expected: np.ndarray) -> Path:
    """Write actual / expected / diff PNGs to tests/failures/ for a failed comparison."""
    from PIL import Image

    FAILURES.mkdir(exist_ok=True)
    diff = np.abs(actual.astype(np.int16) - expected.astype(np.int16))[..., :3]
    scaled = np.clip(diff * 32, 0, 255).astype(np.uint8)
    Image.fromarray(actual).save(FAILURES / f"{name}-actual.png")
    Image.fromarray(expected).save(FAILURES / f"{name}-expected.png")
    Image.fromarray(scaled).save(FAILURES / f"{name}-diff.png")
    return FAILURES


def same_triangle_interior(triangle: np.ndarray) -> np.ndarray:
    """Pixels whose 3x3 neighbourhood lies on one triangle (flat shading jumps at edges)."""
    out = np.ones(triangle.shape, bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            out &= np.roll(triangle, (dy, dx), axis=(0, 1)) == triangle
    return out


def check_against_reference(gl, scene: phongview.Scene, mesh, name: str, full: bool = False,
                            background: bool = True, finite: bool = False):
    """Render ``scene`` with GL and the reference and hold them to BOUND_LSB: on every pixel
    (``full``) or away from silhouettes (and, flat-shaded, away from triangle edges). Also,
    with ``background``, the background away from the silhouette is exactly the clear colour;
    with ``finite``, the unclamped float sum has no NaN or Inf. Writes the images to
    tests/failures/ on failure. Returns (image, reference)."""
    image = gl.render(scene, mesh)
    ref = render_reference(scene, mesh)
    mask = np.ones(ref.covered.shape, bool) if full else interior(ref.covered)
    if scene.render.shading == "flat":
        mask &= same_triangle_interior(ref.triangle)
    assert mask.any() and ref.covered[mask].all()
    error = max_error(image, ref.rgba, mask)
    if error > BOUND_LSB:
        save_failure(name, image, ref.rgba)
    assert error <= BOUND_LSB, f"{name}: {error} levels off the reference"
    if background and not full:
        assert max_error(image, ref.rgba, interior(~ref.covered)) == 0
    if finite:
        assert np.isfinite(gl.render_linear(scene, mesh)).all()
    return image, ref


class NoRenderer:
    """A stub job's renderer: nothing to draw with, nothing to release."""

    def release(self) -> None:
        pass


@dataclasses.dataclass(frozen=True)
class DyingJob:
    """A batch job whose worker writes half a file the way write_atomic does, then dies:
    what the pool must clean up (importable by a spawned worker, as this module is)."""

    out_dir: Path
    device: int | None = None

    def create_renderer(self) -> object:
        return NoRenderer()

    def run(self, renderer: object, item: Item) -> dict[str, object]:
        import os
        import tempfile

        folder = self.out_dir / item.id
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.mkstemp(prefix=".front.png.", suffix=".tmp", dir=folder)
        os._exit(9)  # a crash mid-write: no finally runs

    def failed(self, item: object, error: str) -> dict[str, object]:
        return {"status": "error", "error": error}

    def abandoned(self, item: Item) -> None:
        Job(phongview.Scene(), [], self.out_dir).abandoned(item)


def gltf_with_image_files(folder: Path) -> Path:
    """A textured glTF box whose base colour and metallic-roughness maps are image files."""
    import json

    import trimesh
    from PIL import Image

    box = trimesh.creation.box()
    uv = np.random.default_rng(0).random((len(box.vertices), 2))
    material = trimesh.visual.material.PBRMaterial(
        name="m", baseColorTexture=Image.new("RGB", (4, 4), (200, 100, 50)),
        metallicRoughnessTexture=Image.new("RGB", (4, 4), (0, 128, 0)))
    box.visual = trimesh.visual.TextureVisuals(uv=uv, material=material)
    files = trimesh.exchange.gltf.export_gltf(trimesh.Scene(box))
    doc = json.loads(files.pop("model.gltf"))
    doc["images"] = [{"uri": "base colour.png"}, {"uri": "mr.png"}]
    for name, data in files.items():
        (folder / name).write_bytes(data)
    Image.new("RGB", (4, 4), (200, 100, 50)).save(folder / "base colour.png")
    Image.new("RGB", (4, 4), (0, 128, 0)).save(folder / "mr.png")
    (folder / "box.gltf").write_text(json.dumps(doc))
    return folder / "box.gltf"
