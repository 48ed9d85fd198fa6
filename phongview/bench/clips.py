"""``phongview bench --clips``: a turntable's encoders against its render loop.

A 72-frame 512x512 turntable of the bundled cow, rendered on one Renderer, to nothing (the
frame loop alone), GIF, WebP, MP4 and numbered PNG frames; medians of ``runs`` interleaved
runs, and each encoder's time as a ratio to the render-only loop of the same run.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from phongview.gl.clips import render_frames, turntable_for, write_clip
from phongview.gl.renderer import Renderer
from phongview.io.loading import load_mesh
from phongview.resources import asset_dir
from phongview.scene.data import Scene

FRAMES, SIZE = 72, 512
TARGETS = ("render only", "frames/%04d.png", "spin.mp4", "spin.gif", "spin.webp")


def run_clip_bench(runs: int = 3) -> dict[str, list[float]]:
    """Seconds per target for each run, the targets interleaved within a run."""
    scene = Scene.from_mesh(asset_dir() / "cow.obj", width=SIZE, height=SIZE)
    mesh = load_mesh(scene.mesh) if scene.mesh is not None else None
    assert mesh is not None
    cameras = turntable_for(scene, mesh, FRAMES)
    seconds: dict[str, list[float]] = {t: [] for t in TARGETS}
    with Renderer() as renderer, tempfile.TemporaryDirectory() as folder:
        render_frames(renderer, scene, mesh, cameras[:4], lambda f: None)  # warm-up
        for _ in range(runs):
            for target in TARGETS:
                job: Callable[[], None]
                if target == "render only":
                    def job() -> None:
                        render_frames(renderer, scene, mesh, cameras, lambda f: None)
                else:
                    out = Path(folder) / target
                    def job(out: Path = out) -> None:
                        write_clip(renderer, scene, mesh, cameras, out)
                start = time.perf_counter()
                job()
                seconds[target].append(time.perf_counter() - start)
    return seconds


def report(seconds: dict[str, list[float]]) -> str:
    base = seconds["render only"]
    lines = [f"{FRAMES}-frame {SIZE}x{SIZE} turntable of the cow, 4x MSAA, "
             f"medians of {len(base)} interleaved runs",
             f"{'target':<18}{'s':>8}{'frames/s':>10}{'x render only':>15}"]
    for target, values in seconds.items():
        ratio = statistics.median(v / b for v, b in zip(values, base, strict=True))
        median = statistics.median(values)
        lines.append(f"{target:<18}{median:>8.2f}{FRAMES / median:>10.1f}{ratio:>15.2f}")
    return "\n".join(lines)
