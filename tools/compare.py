"""Same-run comparison with pyrender and PyVista on the bench's reference scene.

    python tools/compare.py [--python OTHER_PYTHON] [--frames 5]

The others run in their own processes with ``--python`` (a virtual environment that has
pyrender and pyvista; they are not phongview dependencies). Every renderer draws the same
1.31M-face sphere at 1920x1080 with one directional light and reads the image back to numpy;
each number is the median (min-max) of several steady-state frames after warm-up frames.
PyVista draws through VTK's window (give it DISPLAY, e.g. Xvfb), the others through EGL.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from phongview.bench.renderer import BenchRenderer
from phongview.bench.run import bench_scene, time_frames
from phongview.geometry import shapes
from phongview.scene.data import Scene

_OTHERS = r'''
import json, os, sys, time
import numpy as np
kind, mesh_path, frames, w, h = sys.argv[1], sys.argv[2], int(sys.argv[3]), 1920, 1080
data = np.load(mesh_path)
v, f, n = data["v"], data["f"], data["n"]

def timed(draw):
    draw(); draw()
    out = []
    for _ in range(frames):
        t = time.perf_counter(); draw(); out.append((time.perf_counter() - t) * 1000)
    return [float(np.median(out)), min(out), max(out)]

if kind.startswith("pyrender"):
    os.environ["PYOPENGL_PLATFORM"] = "egl"
    import pyrender, trimesh
    mesh = pyrender.Mesh.from_trimesh(trimesh.Trimesh(v, f, vertex_normals=n, process=False))
    scene = pyrender.Scene(ambient_light=[0.2, 0.2, 0.2])
    scene.add(mesh)
    cam = np.eye(4); cam[2, 3] = 3.0
    scene.add(pyrender.PerspectiveCamera(yfov=np.radians(45), aspectRatio=w / h), pose=cam)
    scene.add(pyrender.DirectionalLight(intensity=3.0), pose=cam)
    r = pyrender.OffscreenRenderer(w, h)
    print(json.dumps({kind: timed(lambda: r.render(scene))}))
else:
    import pyvista as pv
    mesh = pv.PolyData(v, np.hstack([np.full((len(f), 1), 3), f]).ravel())
    p = pv.Plotter(off_screen=True, window_size=[w, h])
    tuned = kind != "pyvista-defaults"
    p.add_mesh(mesh, color="tan", specular=0.5, smooth_shading=True,
               culling="back" if tuned else None)
    if kind == "pyvista-tuned":
        p.disable_anti_aliasing()
    elif kind == "pyvista-msaa4":
        p.enable_anti_aliasing("msaa", multi_samples=4)
    p.camera_position = [(0, 0, 3), (0, 0, 0), (0, 1, 0)]
    p.show(auto_close=False)

    def frame():  # a real draw each time (screenshot alone returns the cached image)
        p.render()
        return p.screenshot(return_img=True)

    print(json.dumps({kind: timed(frame)}))
'''


def _run_other(python: str, kind: str, mesh_file: Path, frames: int) -> list[float] | str:
    proc = subprocess.run([python, "-c", _OTHERS, kind, str(mesh_file), str(frames)],
                          capture_output=True, text=True, timeout=900, env=os.environ.copy())
    if proc.returncode != 0:
        tail = (proc.stderr.strip().splitlines() or ["failed"])[-1]
        return f"not measured ({tail[:80]})"
    result: list[float] = json.loads(proc.stdout.strip().splitlines()[-1])[kind]
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--python", default=sys.executable,
                        help="interpreter with pyrender and pyvista installed")
    parser.add_argument("--frames", type=int, default=5)
    args = parser.parse_args()
    sphere = shapes.icosphere(8)
    s = sphere.surfaces[0]
    rows: dict[str, list[float] | str] = {}
    with BenchRenderer() as renderer:
        for msaa in (0, 4):
            scene = bench_scene(1920, 1080, msaa)

            def floor(scene: Scene = scene) -> None:
                renderer.render_flat_color(scene, sphere)

            def phong(scene: Scene = scene) -> None:
                renderer.render(scene, sphere)

            rows[f"phongview floor (flat colour), msaa {msaa}"] = list(
                time_frames(floor, args.frames))
            rows[f"phongview Phong, msaa {msaa}"] = list(time_frames(phong, args.frames))
    with tempfile.TemporaryDirectory() as tmp:
        mesh_file = Path(tmp) / "sphere.npz"
        np.savez(mesh_file, v=s.positions, f=s.indices, n=s.normals)
        for kind in ("pyrender-defaults", "pyvista-tuned", "pyvista-msaa4", "pyvista-defaults"):
            rows[kind] = _run_other(args.python, kind, mesh_file, args.frames)
    print(f"1,310,720-face sphere, 1920x1080, one light, read-back included; "
          f"median (min-max) of {args.frames} frames")
    for name, value in rows.items():
        text = value if isinstance(value, str) else \
            f"{value[0]:8.1f} ms ({value[1]:.1f}-{value[2]:.1f})"
        print(f"  {name:<40} {text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
