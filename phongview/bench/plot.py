"""A small log-log plot of frame time against error, drawn with Pillow (no plotting library)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from PIL import Image, ImageDraw

COLOURS = {("phong", 0): (200, 40, 40), ("phong", 4): (255, 140, 120),
           ("gouraud", 0): (40, 120, 200), ("gouraud", 4): (120, 180, 255),
           ("flat", 0): (40, 150, 60), ("flat", 4): (140, 210, 140)}
W, H, MARGIN = 900, 600, 70


def plot_time_against_error(records: list[Any], path: Path) -> None:
    """One curve per (mode, MSAA): x = frame ms (log), y = mean error in LSB (log)."""
    from phongview.io.atomic import write_atomic_with

    points = [r for r in records if r.case == "accuracy" and r.error_mean_lsb is not None]
    if not points:
        return
    xs = [math.log10(max(r.frame_ms_median, 1e-3)) for r in points]
    ys = [math.log10(max(r.error_mean_lsb, 1e-3)) for r in points]
    x0, x1, y0, y1 = min(xs), max(xs) + 1e-9, min(ys), max(ys) + 1e-9

    def to_px(x: float, y: float) -> tuple[float, float]:
        return (MARGIN + (x - x0) / (x1 - x0) * (W - 2 * MARGIN),
                H - MARGIN - (y - y0) / (y1 - y0) * (H - 2 * MARGIN))

    image = Image.new("RGB", (W, H), "white")
    draw = ImageDraw.Draw(image)
    draw.rectangle((MARGIN, MARGIN, W - MARGIN, H - MARGIN), outline="black")
    draw.text((W / 2 - 120, H - 40), "frame time, ms (log scale)", fill="black")
    draw.text((8, 20), "mean error vs exact sphere, 8-bit levels (log scale)", fill="black")
    for frac in (0.0, 0.5, 1.0):
        x, y = x0 + frac * (x1 - x0), y0 + frac * (y1 - y0)
        draw.text((to_px(x, y0)[0] - 10, H - MARGIN + 5), f"{10 ** x:.0f}", fill="black")
        draw.text((8, to_px(x0, y)[1] - 6), f"{10 ** y:.2g}", fill="black")
    for n, (key, colour) in enumerate(COLOURS.items()):
        curve = sorted((r.faces, to_px(math.log10(max(r.frame_ms_median, 1e-3)),
                                       math.log10(max(r.error_mean_lsb, 1e-3))))
                       for r in points if (r.mode, r.msaa) == key)
        if not curve:
            continue
        xy = [p for _, p in curve]
        if len(xy) > 1:
            draw.line(xy, fill=colour, width=2)
        for px, py in xy:
            draw.ellipse((px - 3, py - 3, px + 3, py + 3), fill=colour)
        draw.text((W - MARGIN - 150, MARGIN + 10 + 16 * n), f"{key[0]}, msaa {key[1]}",
                  fill=colour)
    write_atomic_with(path, lambda f: image.save(f, format="PNG"))
