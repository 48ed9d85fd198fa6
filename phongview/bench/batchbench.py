"""``phongview bench --batch``: dataset throughput.

The set: the renderable files of ``tests/models`` (and of ``../shared/models`` where it is
beside the checkout), 8 views each at 256x256 with depth, normal and mask. Measured: images/s
of ``phongview batch`` with 1 and 2 workers and on local Ray (whole commands, cold), and of a
shell loop of one ``phongview render`` per image; the ratios are in one run. And a worker's
resident memory over many renders of changing meshes (it must stay flat).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from phongview.resources import asset_dir

VIEWS, SIZE = "8", "256x256"


def _inputs() -> list[str]:
    root = asset_dir().parent
    inputs = [str(root / "tests" / "models")] if (root / "tests" / "models").is_dir() else []
    shared = root.parent / "shared" / "models"
    return inputs + ([str(shared)] if shared.is_dir() else []) or [str(asset_dir() / "cow.obj")]


def _batch_seconds(inputs: list[str], out: Path, *extra: str) -> tuple[float, int]:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "phongview", "batch", *inputs, "-o", str(out),
                    "--views", VIEWS, "--size", SIZE, "--aov", "depth,normal,mask", "-q",
                    "--overwrite", *extra], capture_output=True, timeout=3600)
    seconds = time.perf_counter() - start
    index = (out / "index.jsonl").read_text().splitlines() if (out / "index.jsonl").exists() \
        else []
    images = sum(int('"status": "ok"' in line) for line in index) * int(VIEWS)
    return seconds, images


def _loop_rate(files: list[Path], count: int = 8) -> float:
    """Images/s of one ``phongview render`` process per image (no AOVs: the CLI has none)."""
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        for k in range(count):
            subprocess.run([sys.executable, "-m", "phongview", "render", str(files[k % len(files)]),
                            "--size", SIZE, "-q", "-o", f"{folder}/x.png"], timeout=600)
    return count / (time.perf_counter() - start)


def _rss_mib() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def _rss_drift(renders: int) -> tuple[float, float]:
    """(RSS after the first 10% of ``renders``, after all) MiB of one Renderer rendering the
    test models in turn: a leak shows as growth."""
    from phongview.gl.renderer import Renderer
    from phongview.scene.data import Scene

    files = sorted((asset_dir().parent / "tests" / "models").glob("*.*"))
    files = [f for f in files if f.suffix.lower() in (".glb", ".obj", ".stl", ".ply")] or [
        asset_dir() / "cow.obj"]
    scenes = [Scene.from_mesh(f, width=256, height=256) for f in files]
    early = 0.0
    with Renderer() as renderer:
        for k in range(renders):
            renderer.render(scenes[k % len(scenes)])
            if k == renders // 10:
                early = _rss_mib()
        return early, _rss_mib()


def _mesh_files(inputs: list[str]) -> list[Path]:
    """The mesh files under ``inputs`` (files and folders), as ``phongview batch`` finds
    them."""
    from phongview.io.loading import mesh_files_in

    out: list[Path] = []
    for text in inputs:
        out += mesh_files_in(Path(text)) if Path(text).is_dir() else [Path(text)]
    return out


def _in_process_rate(inputs: list[str]) -> tuple[int, float]:
    """(images, images/s) of one process, one Renderer, no disk: every item's 8 views with
    colour and AOVs from one draw, MSAA off (what ``tools/pyrender_batch.py`` measures pyrender
    doing: colour and depth)."""
    from phongview.errors import PhongviewError
    from phongview.gl.renderer import Renderer
    from phongview.io.loading import load_mesh
    from phongview.model.motion import view_cameras
    from phongview.model.views import fibonacci_views
    from phongview.scene.data import Scene

    directions = [d for _, d in fibonacci_views(int(VIEWS))]
    side = int(SIZE.split("x")[0])
    images, start = 0, time.perf_counter()
    with Renderer() as renderer:
        for path in _mesh_files(inputs):
            try:
                scene = Scene.from_mesh(path, width=side, height=side, msaa=0)
                assert scene.mesh is not None
                mesh = load_mesh(scene.mesh)
            except PhongviewError:
                continue
            for camera in view_cameras(scene, mesh, directions):
                renderer.render_with_aovs(scene, mesh, camera=camera)
                images += 1
    return images, images / (time.perf_counter() - start)


def run_batch_bench(renders: int = 2000) -> str:
    inputs = _inputs()
    lines = [f"batch bench: {' '.join(inputs)}; {VIEWS} views at {SIZE} with depth, normal, mask"]
    with tempfile.TemporaryDirectory() as folder:
        rates = {}
        for label, extra in (("1 worker", ("--workers", "1")), ("2 workers", ("--workers", "2")),
                             ("ray, 2 actors", ("--workers", "2", "--ray"))):
            seconds, images = _batch_seconds(inputs, Path(folder) / label.replace(" ", "_"),
                                             *extra)
            rates[label] = images / seconds if seconds > 0 else 0.0
            lines.append(f"  {label:<16} {images:>5} images in {seconds:6.1f} s: "
                         f"{rates[label]:6.1f} images/s")
    count, rate = _in_process_rate(inputs)
    lines.append(f"  in process, one Renderer, MSAA off, no disk: {count} images, "
                 f"{rate:.1f} images/s (against tools/pyrender_batch.py)")
    files = sorted(p for p in (asset_dir().parent / "tests" / "models").glob("*")
                   if p.suffix.lower() in (".glb", ".obj", ".stl", ".ply"))
    loop = _loop_rate(files or [asset_dir() / "cow.obj"])
    lines.append(f"  shell loop of `phongview render`: {loop:.2f} images/s; batch with 2 "
                 f"workers is {rates['2 workers'] / loop:.1f}x that")
    ray_ratio = rates["ray, 2 actors"] / rates["2 workers"]
    lines.append(f"  ray / pool throughput (2 each, Ray's start included): {ray_ratio:.2f}")
    early, late = _rss_drift(renders)
    lines.append(f"  one Renderer, {renders} renders of changing meshes: RSS {early:.0f} MiB "
                 f"after {renders // 10}, {late:.0f} MiB after {renders} ({late - early:+.0f})")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    print(run_batch_bench(int(os.environ.get("RENDERS", "2000"))))
