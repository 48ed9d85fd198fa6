"""``phongview bench``: run time against error, scaling curves and the skips, measured."""

from __future__ import annotations

from phongview.bench.run import bench_scene, curve_shapes, run_bench, time_frames
from phongview.bench.timing import Record

__all__ = ["Record", "bench_scene", "curve_shapes", "run_bench", "time_frames"]
