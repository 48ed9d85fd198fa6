"""The sphere's orbit under ``phongview bench --viewer`` with the moving frames' simplified
copy at other sizes: ``python tools/viewer_faces.py 120000 50000 25000`` (two runs each)."""

from __future__ import annotations

import sys

import phongview.geometry.simplify as simplify
import phongview.ui.bench as bench
from phongview.ui import view3d


def main(sizes: list[int]) -> None:
    name, sphere = bench._models()[-1]
    with bench._display():
        for faces in sizes:
            view3d.simplified = lambda mesh, _faces, n=faces: simplify.simplified(mesh, n)
            for _ in range(2):
                r = bench.measure(name, sphere)
                print(f"copy of {faces:>7,} faces: {r['orbit_fps']:5.1f} fps, frame "
                      f"{r['orbit_frame_ms']} ms (mesh {r['orbit_mesh_ms']})", flush=True)


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [120_000, 50_000, 25_000])
