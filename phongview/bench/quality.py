"""``phongview bench``'s image-quality parts (``bench`` is the run's ``Bench``: its
renderer, records and round counts): anti-aliasing (each MSAA level and each
``render.samples`` count against the reference's 256-sample image, at the silhouette, in
8-bit levels and in NVIDIA's FLIP) and transparency (its cost against the same scene opaque,
the layers it peeled, and the fast mode's error against the reference)."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from typing import Any

import numpy as np

from phongview.bench.timing import Record, interleaved
from phongview.geometry import shapes
from phongview.geometry.mesh import Mesh
from phongview.model.reference import render_reference, render_reference_samples
from phongview.scene.data import Camera, Material, RenderSettings, Scene

#: The anti-aliasing table's configurations: (MSAA, samples). (llvmpipe makes 4 samples of
#: 2, and has no more than 4: its 2x and 8x rows are 4x's.)
AA_CONFIGS = ((0, 1), (2, 1), (4, 1), (8, 1), (0, 4), (0, 16), (0, 64), (4, 16), (4, 64))
REFERENCE_SAMPLES = 256


def flip_mean(reference: np.ndarray, test: np.ndarray) -> float | None:
    """The mean FLIP error (NVIDIA's, through the flip-evaluator package) of two 8-bit sRGB
    images; None without the package."""
    try:
        import flip_evaluator
    except ImportError:
        return None
    ref = np.ascontiguousarray(reference[..., :3], dtype=np.float32) / 255.0
    out = np.ascontiguousarray(test[..., :3], dtype=np.float32) / 255.0
    _, mean, _ = flip_evaluator.evaluate(ref, out, "LDR", inputsRGB=True, applyMagma=False)
    return float(mean)


def _aa_cases(quick: bool) -> dict[str, tuple[Mesh, Camera]]:
    return {"sphere": (shapes.icosphere(3 if quick else 4), Camera(position=(0.3, 0.2, 3.2))),
            "comb of 1-pixel bars": (shapes.comb(), Camera(position=(0.0, 0.0, 3.0)))}


def antialiasing(bench: Any) -> None:
    """Each MSAA level and sample count against the 256-sample reference: the error at the
    silhouette pixels (where the reference's coverage is strictly between 0 and 1), max,
    mean and 99.9th percentile in levels, the mean FLIP over the whole image, and the frame
    time (interleaved rounds)."""
    size = (64, 48) if bench.quick else (128, 96)  # (the comb's bars are a pixel at 96)
    for name, (mesh, camera) in _aa_cases(bench.quick).items():
        base = Scene(camera=camera, render=RenderSettings(
            width=size[0], height=size[1], msaa=0, background=(0.05, 0.05, 0.06)))
        if "comb" in name:  # bars one pixel wide at any size
            base = dataclasses.replace(base, camera=dataclasses.replace(
                camera, position=(0.0, 0.0, 3.0 * size[0] / 96)))
        ref, coverage = render_reference_samples(base, mesh, 16 if bench.quick
                                                 else REFERENCE_SAMPLES)
        silhouette = (coverage > 0) & (coverage < 1)
        scenes = [base.with_settings(msaa=msaa, samples=samples)
                  for msaa, samples in AA_CONFIGS]
        draws: list[Callable[[], Any]] = [functools.partial(bench.r.render, s, mesh)
                                          for s in scenes]
        times = interleaved(draws, 3)
        for (msaa, samples), scene, ms in zip(AA_CONFIGS, scenes, times, strict=True):
            image = bench.r.render(scene, mesh)
            diff = np.abs(image[..., :3].astype(np.int16) - ref[..., :3].astype(np.int16)
                          ).max(axis=-1)[silhouette]
            within = float((np.abs(image[..., :3].astype(int) - ref[..., :3].astype(int))
                            .max(-1) <= 2).mean() * 100)
            flip = flip_mean(ref, image)
            note = (f"{name}: msaa {bench.r.supported_samples(msaa)}, samples {samples}; "
                    f"{within:.2f}% within 2" + (f"; FLIP {flip:.4f}" if flip is not None
                                                   else "; FLIP: pip install flip-evaluator"))
            bench.records.append(Record(
                "aa", "phong", msaa, mesh.triangle_count, *size, len(scene.lights),
                float(np.median(ms)), float(min(ms)), float(max(ms)),
                error_max_lsb=float(diff.max()), error_mean_lsb=float(diff.mean()),
                error_p999_lsb=float(np.percentile(diff, 99.9)), note=note))


def _glass_scene(size: tuple[int, int], quick: bool) -> tuple[Scene, Mesh, Mesh]:
    """A glass sphere before an opaque one: (scene, the mesh, the same mesh opaque)."""
    glass = Material(ambient=(0.1, 0.2, 0.6), diffuse=(0.2, 0.4, 0.9),
                     specular=(0.6, 0.6, 0.6), shininess=40.0, opacity=0.35)
    red = Material(ambient=(0.2, 0.05, 0.05), diffuse=(0.8, 0.2, 0.2),
                   specular=(0.3, 0.3, 0.3), shininess=20.0)
    level = 3 if quick else 6
    front = shapes.icosphere(level, material=glass).surfaces[0]
    back = shapes.icosphere(level, radius=0.8, material=red).surfaces[0]
    back = dataclasses.replace(back, positions=back.positions + [0.6, 0.3, -1.5])
    opaque_front = dataclasses.replace(front, material=dataclasses.replace(glass, opacity=1.0))
    scene = Scene(camera=Camera(position=(0.2, 0.3, 4.5), target=(0.2, 0.1, -0.5)),
                  render=RenderSettings(width=size[0], height=size[1], msaa=0,
                                        background=(0.05, 0.05, 0.06)))
    return scene, Mesh((front, back)), Mesh((opaque_front, back))


def transparency(bench: Any) -> None:
    """The glass scene: opaque, depth peeling and the fast mode timed in interleaved rounds
    at 1080p (MSAA off), the layers peeled, and each mode's error against the reference at
    a size the reference draws quickly."""
    size = (320, 180) if bench.quick else (1920, 1080)
    scene, mesh, opaque = _glass_scene(size, bench.quick)
    cases = {"opaque (the same scene, opacity 1)": (scene, opaque),
             "depth peeling (exact)": (scene, mesh),
             "weighted blended (fast)": (scene.with_settings(transparency="fast"), mesh)}
    draws: list[Callable[[], Any]] = [functools.partial(bench.r.render, s, m)
                                      for s, m in cases.values()]
    times = interleaved(draws, bench.frames)
    small, mesh_small, _ = _glass_scene((200, 150), True)
    ref = render_reference(small, mesh_small).rgba
    errors = {}
    for key, mode in (("depth peeling (exact)", "exact"), ("weighted blended (fast)", "fast")):
        image = bench.r.render(small.with_settings(transparency=mode), mesh_small)
        errors[key] = np.abs(image[..., :3].astype(int) - ref[..., :3].astype(int)).max(-1)
    opaque_ms = float(np.median(times[0]))
    for (label, (s, m)), ms in zip(cases.items(), times, strict=True):
        median = float(np.median(ms))
        err = errors.get(label)
        layers = f", {bench.r.layers_peeled} layers peeled" if "peeling" in label else ""
        bench.records.append(Record(
            "transparency", "phong", 0, m.triangle_count, *size, len(s.lights), median,
            float(min(ms)), float(max(ms)),
            error_max_lsb=None if err is None else float(err.max()),
            error_mean_lsb=None if err is None else float(err.mean()),
            error_p999_lsb=None if err is None else float(np.percentile(err, 99.9)),
            note=f"{label}: {median / opaque_ms:.2f}x opaque{layers}"
                 + ("" if err is None else "; error against the reference at 200x150")))
