"""What a two-worker ``phongview batch`` spends against what twice pyrender's loop allows.

    python tools/batch_budget.py --pyrender-python OTHER_VENV/bin/python [--rounds N]

From a checkout, on the files of the set ``phongview bench --batch`` uses that pyrender's
loop renders too (8 views at 256x256 with depth, normal and mask, at the batch's own 4x MSAA).
In N interleaved rounds (medians printed):

- the batch's whole command with ``--workers 2`` on those files: wall and CPU seconds
  (every process and thread), images, when its first item ended, and how busy both cores
  were (``/proc/stat``) over the run and from the first item's end to the last's;
- pyrender's loop (``tools/pyrender_batch.py``: in memory, timed from a made renderer): wall
  and CPU seconds per image;
- phongview's GL work alone for the batch's views (the colour at 4x MSAA and its resolve,
  the AOV pass, their clears and read-backs, a transparent file's layers) and its Python
  around them, on one thread as each of two
  workers runs it (``LP_NUM_THREADS=0``), no disk;
- a worker's imports (phongview, moderngl, Pillow's PNG, trimesh with scipy).

Then the budget: at twice pyrender's rate, with both cores busy, the CPU time an image may
take, against what the batch's image takes.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from phongview.bench import batchbench

_GL_CHILD = """
import json, sys, time
import moderngl
from phongview.bench import batchbench
from phongview.gl.renderer import Renderer
from phongview.model.motion import view_cameras
from phongview.model.views import fibonacci_views
import dataclasses
gl, aov = [0.0], [0.0]
def timed(f, spent=gl):
    def g(*a, **k):
        start = time.process_time()
        try:
            return f(*a, **k)
        finally:
            spent[0] += time.process_time() - start
    return g
Renderer._aovs = timed(Renderer._aovs, aov)  # the AOV pass, its Python and GL work
Renderer._wait = timed(Renderer._wait)
moderngl.VertexArray.render = timed(moderngl.VertexArray.render)
for name in ("read", "read_into", "clear"):
    setattr(moderngl.Framebuffer, name, timed(getattr(moderngl.Framebuffer, name)))
moderngl.Query.samples = property(timed(moderngl.Query.samples.fget))  # a peel's wait
directions = [d for _, d in fibonacci_views(int(batchbench.VIEWS))]
reads = [r for r in map(batchbench._read, json.loads(sys.stdin.read())) if r is not None]
scenes = [(dataclasses.replace(s, render=dataclasses.replace(s.render, msaa=4)), m)
          for s, m in reads]
with Renderer() as renderer:
    first, mesh = scenes[0]  # untimed: the programs compiled
    for camera in view_cameras(first, mesh, directions):
        renderer.render_with_aovs(first, mesh, camera=camera)
    gl[0], aov[0], images, start = 0.0, 0.0, 0, time.process_time()
    for scene, mesh in scenes:
        for camera in view_cameras(scene, mesh, directions):
            renderer.render_with_aovs(scene, mesh, camera=camera)
            images += 1
    spent = time.process_time() - start
print(json.dumps({"images": images, "cpu": spent, "gl": gl[0], "aov": aov[0]}))
"""

_IMPORTS = ("import time; start = time.process_time(); import phongview.batch.job, "
            "phongview.gl.renderer, moderngl, PIL.PngImagePlugin; from phongview.io.objects "
            "import trimesh_module; trimesh_module(); print(time.process_time() - start)")


def _busy(samples: list[tuple[float, int, int]], start: float, end: float) -> float:
    """The share of both cores busy between ``start`` and ``end`` (Unix times)."""
    inside = [s for s in samples if start <= s[0] <= end]
    if len(inside) < 2:
        return float("nan")
    total, idle = inside[-1][1] - inside[0][1], inside[-1][2] - inside[0][2]
    return 1.0 - idle / total if total else float("nan")


def _manifest(files: list[str], folder: Path) -> str:
    """A manifest of ``files``, each its own id (the set holds two Duck.glb, for one)."""
    manifest = folder / "items.jsonl"
    manifest.write_text("".join(json.dumps({"path": path, "id": f"{k:02d}-{Path(path).name}"})
                                + "\n" for k, path in enumerate(files)))
    return str(manifest)


def _batch_round(inputs: list[str], out: Path) -> dict[str, float]:
    """One whole two-worker batch command, with its CPU time and the cores' business."""
    samples: list[tuple[float, int, int]] = []
    running = True

    def sample() -> None:
        while running:
            with open("/proc/stat") as f:
                values = list(map(int, f.readline().split()[1:]))
            samples.append((time.time(), sum(values), values[3] + values[4]))
            time.sleep(0.05)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    before = os.times()
    start = time.time()
    subprocess.run([sys.executable, "-m", "phongview", "batch", *inputs, "-o", str(out),
                    "--views", batchbench.VIEWS, "--size", batchbench.SIZE, "--aov",
                    "depth,normal,mask", "-q", "--overwrite", "--workers", "2"],
                   capture_output=True, timeout=3600)
    end = time.time()
    after = os.times()
    running = False
    sampler.join()
    records = [json.loads(line) for line in (out / "index.jsonl").read_text().splitlines()]
    finished = sorted(float(r["finished"]) for r in records if r.get("finished"))
    return {"wall": end - start,
            "cpu": after.children_user - before.children_user
            + after.children_system - before.children_system,
            "images": sum(int(r["views"]) for r in records if r.get("status") == "ok"),
            "first": finished[0] - start, "busy": _busy(samples, start, end),
            "steady busy": _busy(samples, finished[0], finished[-1])}


def _pyrender_round(python: str, files: list[str]) -> dict[str, float]:
    record = batchbench.pyrender_record(python, files, 3600)
    return {"wall": record["seconds"], "cpu": record["cpu_seconds"],
            "images": record["images"]}


def _gl_round(files: list[str]) -> dict[str, float]:
    done = subprocess.run([sys.executable, "-c", _GL_CHILD], input=json.dumps(files),
                          text=True, capture_output=True, check=True,
                          env={**os.environ, "LP_NUM_THREADS": "0"})
    return dict(json.loads(done.stdout.strip().splitlines()[-1]))


def _imports_round() -> float:
    done = subprocess.run([sys.executable, "-c", _IMPORTS], text=True, capture_output=True,
                          check=True, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    return float(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pyrender-python", required=True)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    inputs = batchbench._inputs()
    files = batchbench.files_both_render(args.pyrender_python, batchbench._mesh_files(inputs))
    batch, pyrender, gl, imports = [], [], [], []
    with tempfile.TemporaryDirectory() as folder:
        manifest = _manifest(files, Path(folder))
        for _ in range(args.rounds):
            batch.append(_batch_round([manifest], Path(folder) / "out"))
            pyrender.append(_pyrender_round(args.pyrender_python, files))
            gl.append(_gl_round(files))
            imports.append(_imports_round())

    def med(rows: list[dict[str, float]], key: str) -> float:
        return statistics.median(r[key] for r in rows)

    b_ms = statistics.median(1000 * r["cpu"] / r["images"] for r in batch)
    p_wall = statistics.median(1000 * r["wall"] / r["images"] for r in pyrender)
    p_cpu = statistics.median(1000 * r["cpu"] / r["images"] for r in pyrender)
    gl_ms = statistics.median(1000 * r["gl"] / r["images"] for r in gl)
    loop_ms = statistics.median(1000 * r["cpu"] / r["images"] for r in gl)
    aov_ms = statistics.median(1000 * r["aov"] / r["images"] for r in gl)
    rate = statistics.median(r["images"] / r["wall"] for r in batch)
    theirs = statistics.median(r["images"] / r["wall"] for r in pyrender)
    print(f"batch budget: the {len(files)} files of {' '.join(inputs)} that pyrender's loop "
          f"renders too; 8 views at 256x256 with depth, normal, mask, 4x MSAA; medians of "
          f"{args.rounds} interleaved rounds")
    print(f"  batch, 2 workers, whole command: {med(batch, 'images'):.0f} images in "
          f"{med(batch, 'wall'):.2f} s ({rate:.1f} images/s), CPU {med(batch, 'cpu'):.2f} s: "
          f"{b_ms:.1f} ms an image; its first item ended after {med(batch, 'first'):.2f} s; "
          f"both cores {med(batch, 'busy'):.0%} busy ({med(batch, 'steady busy'):.0%} from the "
          f"first item's end to the last's)")
    print(f"  pyrender's loop: {med(pyrender, 'images'):.0f} images, "
          f"{theirs:.1f} images/s: {p_wall:.1f} ms an image, CPU {p_cpu:.1f} ms an image")
    print(f"  batch / pyrender's loop: {rate / theirs:.2f}x")
    print(f"  phongview's loop, in memory, on one thread: "
          f"{loop_ms:.1f} ms of CPU an image, {gl_ms:.1f} of them the GL's (4x MSAA colour, "
          f"resolve, AOV pass, clears, read-backs, layers); the AOV pass, its Python included, "
          f"{aov_ms:.1f}")
    print(f"  a worker's imports (phongview, moderngl, Pillow's PNG, trimesh and scipy): "
          f"{statistics.median(imports):.2f} s of CPU")
    allowed = p_wall  # twice pyrender's rate on two busy cores: 2 x (wall / 2) an image
    print(f"  twice pyrender's rate on 2 busy cores allows {allowed:.1f} ms of CPU an image, "
          f"everything included; the batch takes {b_ms:.1f} ({b_ms / allowed:.2f}x that)")


if __name__ == "__main__":
    main()
