"""``phongview render --compare flat,gouraud,phong,blinn``: shading modes side by side, each
over its error image against the float64 reference of Phong shading on the same samples (one
a pixel: MSAA off), with each mode's error in 8-bit levels and its frame time. The bench's
"time against error" for one mesh.
"""

from __future__ import annotations

import dataclasses
import statistics
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from phongview.errors import UsageError
from phongview.geometry.mesh import Mesh
from phongview.model.reference import render_reference
from phongview.scene.data import SHADING_MODES, Scene

#: Error levels shown at full brightness in an error image (a difference of 16 levels or
#: more is white).
ERROR_SCALE = 16
FRAMES = 5  # timed frames a mode, after one untimed


@dataclass(frozen=True)
class ModeResult:
    mode: str
    max_error: int     # 8-bit levels, over covered pixels away from silhouettes
    mean_error: float
    p999_error: float  # the 99.9th percentile
    frame_ms: float    # the median of FRAMES
    image: np.ndarray  # (H, W, 4) uint8
    error: np.ndarray  # (H, W) int: per-pixel max over RGB


def error_levels(image: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """(H, W) int: each pixel's largest difference over RGB, in 8-bit levels."""
    return np.asarray(np.abs(image[..., :3].astype(int) - ref[..., :3].astype(int)).max(-1))


def error_heat(error: np.ndarray) -> np.ndarray:
    """(H, W) uint8: ``error`` as an image, black where exact, white from ERROR_SCALE up."""
    return np.asarray(np.clip(error * (255 // ERROR_SCALE), 0, 255).astype(np.uint8))


def parse_modes(text: str) -> tuple[str, ...]:
    modes = tuple(m.strip() for m in text.split(",") if m.strip())
    for mode in modes:
        if mode not in SHADING_MODES:
            raise UsageError(f"--compare: expected shading modes among "
                             f"{', '.join(SHADING_MODES)}, got {mode!r}")
    if not modes:
        raise UsageError("--compare: name the shading modes, such as flat,gouraud,phong,blinn")
    return modes


def compare(renderer: Any, scene: Scene, mesh: Mesh, modes: tuple[str, ...]
            ) -> list[ModeResult]:
    """Each mode drawn without MSAA and timed, against the reference's Phong image."""
    exact = dataclasses.replace(scene, render=dataclasses.replace(scene.render, msaa=0,
                                                                  shading="phong"))
    ref = render_reference(exact, mesh)
    covered = _interior(ref.covered)
    out = []
    for mode in modes:
        s = dataclasses.replace(exact, render=dataclasses.replace(exact.render, shading=mode))
        image = renderer.render(s, mesh)
        times = []
        for _ in range(FRAMES):
            start = time.perf_counter()
            renderer.render(s, mesh)
            times.append((time.perf_counter() - start) * 1000)
        error = error_levels(image, ref.rgba)
        on = error[covered] if covered.any() else np.zeros(1, int)
        out.append(ModeResult(mode, int(on.max()), float(on.mean()),
                              float(np.percentile(on, 99.9)), statistics.median(times),
                              image, error))
    return out


def _interior(covered: np.ndarray) -> np.ndarray:
    """Covered pixels whose 8 neighbours are covered too: away from silhouettes, where the
    GL's rasterisation rules and the reference's inclusive edges may pick other pixels."""
    padded = np.pad(covered, 1)
    out = covered.copy()
    h, w = covered.shape
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            out &= padded[dy:dy + h, dx:dx + w]
    return out


def grid(results: list[ModeResult], background: tuple[int, int, int]) -> np.ndarray:
    """The modes in a row, each over its error image (black: exact; white: ERROR_SCALE
    levels or more), labelled: (H, W, 3) uint8."""
    from PIL import Image, ImageDraw, ImageFont

    h, w = results[0].image.shape[:2]
    label_h = max(18, w // 12)
    font = ImageFont.load_default(size=max(10, label_h * 2 // 3))
    sheet = Image.new("RGB", (w * len(results), 2 * h + 2 * label_h), background)
    draw = ImageDraw.Draw(sheet)
    ink = (235, 235, 235) if sum(background) < 384 else (20, 20, 20)
    for k, r in enumerate(results):
        x = k * w
        sheet.paste(Image.fromarray(np.ascontiguousarray(r.image[..., :3])), (x, 0))
        draw.text((x + w / 2, h + label_h / 2), r.mode, fill=ink, font=font, anchor="mm")
        sheet.paste(Image.fromarray(error_heat(r.error)), (x, h + label_h))
        draw.text((x + w / 2, 2 * h + 1.5 * label_h), f"max {r.max_error}, mean "
                  f"{r.mean_error:.2f}", fill=ink, font=font, anchor="mm")
    return np.asarray(sheet)


def table(results: list[ModeResult]) -> str:
    lines = ["against the float64 reference of Phong shading, same samples (MSAA off); "
             "8-bit levels over covered pixels away from silhouettes",
             f"{'mode':<10}{'max':>6}{'mean':>8}{'99.9%':>8}{'frame ms':>10}"]
    lines += [f"{r.mode:<10}{r.max_error:>6}{r.mean_error:>8.3f}{r.p999_error:>8.1f}"
              f"{r.frame_ms:>10.2f}" for r in results]
    return "\n".join(lines)
