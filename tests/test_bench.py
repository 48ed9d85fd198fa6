"""``phongview bench --quick`` as a smoke test: the fields exist and are finite (not speed)."""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

FIELDS = ("case", "mode", "msaa", "faces", "width", "height", "lights", "frame_ms_median",
          "frame_ms_min", "frame_ms_max", "error_max_lsb", "error_mean_lsb", "error_p999_lsb")


def test_quick_bench_writes_finite_records(needs_gl, tmp_path):
    out, plot = tmp_path / "out.json", tmp_path / "plot.png"
    proc = subprocess.run([sys.executable, "-m", "phongview", "bench", "--quick", "--json",
                           str(out), "--plot", str(plot)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    def refuse(constant: str) -> None:  # NaN / Infinity: not JSON (JSON.parse, jq refuse)
        raise AssertionError(f"{constant} in the JSON")

    records = json.loads(out.read_text(), parse_constant=refuse)
    assert {r["case"] for r in records} >= {"accuracy", "floor", "scale_faces", "scale_pixels",
                                            "scale_lights", "skip", "goal"}
    for r in records:
        assert all(k in r for k in FIELDS)
        assert r["frame_ms_min"] <= r["frame_ms_median"] <= r["frame_ms_max"]
        assert all(math.isfinite(r[k]) for k in FIELDS[7:10])
    accuracy = [r for r in records if r["case"] == "accuracy"]
    assert {(r["mode"], r["msaa"]) for r in accuracy} == {
        (m, s) for m in ("phong", "gouraud", "flat") for s in (0, 4)}
    assert all(math.isfinite(r[k]) for r in accuracy for k in FIELDS[10:])
    # Finer tessellation gets closer to the exact sphere (per-fragment Phong, no MSAA).
    phong = sorted((r["faces"], r["error_mean_lsb"]) for r in accuracy
                   if r["mode"] == "phong" and r["msaa"] == 0)
    assert phong[-1][1] < phong[0][1]
    assert plot.stat().st_size > 1000
    assert "floor" in proc.stdout and "x floor: frame time" in proc.stdout
    assert max(len(line) for line in proc.stdout.splitlines()) <= 100
    # The quick run's faces and pixels series have two points each: no curve fit for them.
    shapes = proc.stdout.split("curve shapes:")[1].strip().splitlines()
    assert [line.split(":")[0].strip() for line in shapes] == ["lights"]
    goal = [r for r in records if r["case"] == "goal"]
    assert len(goal) == 4 and all(r["ratio_to_floor"] > 0 for r in goal)  # 2 spheres x 2 MSAA
    assert {r["note"].rsplit(", ", 1)[1] for r in goal} == {"phongview's icosphere",
                                                            "trimesh's icosphere"}
    bounds = [r for r in records if r["case"] == "bound"]
    assert len(bounds) == 12 and all(r["ratio_to_floor"] > 0 for r in bounds)  # 3 each
    assert {r["mode"] for r in bounds} == {"varyings", "lambert", "min_phong"}
    assert all(r["ratio_to_floor"] is None for r in records if r["case"] == "floor")


def test_curve_shape_of_a_linear_series_is_linear():
    from phongview.bench import Record, curve_shapes

    records = [Record("scale_lights", "phong", 0, 100, 64, 64, n, 10.0 + 2.0 * n, 0, 0)
               for n in (0, 1, 4, 16, 64)]
    (line,) = curve_shapes(records)
    assert line.startswith("lights: 10.0 ms + 2.00 ms per light (R^2 1.000)")
    assert "local exponent 0.86 from 16 to 64" in line  # log(138 / 42) / log(64 / 16)


def test_a_pyrender_side_that_cannot_run_is_refused_before_the_run(tmp_path):
    """``--pyrender-python`` is checked first, in one line; it belongs to ``--batch``."""
    cases = [(["--pyrender-python", sys.executable], "goes with --batch", 2),  # usage
             (["--batch", "--pyrender-python", str(tmp_path / "python")], "No such file", 1),
             (["--batch", "--pyrender-python", sys.executable], "No module named 'pyrender'",
              1)]
    if importlib.util.find_spec("pyrender") is not None:  # this interpreter would pass
        cases.pop()
    for args, says, code in cases:
        proc = subprocess.run([sys.executable, "-m", "phongview", "bench", *args],
                              capture_output=True, text=True, timeout=60)
        assert proc.returncode == code
        assert proc.stderr.strip().count("\n") == 0 and says in proc.stderr
        assert proc.stdout == ""


def test_batch_bench_ratios_are_medians_of_the_rounds_ratios():
    from phongview.bench.batchbench import _ratio

    assert _ratio([10.0, 30.0, 20.0], [10.0, 10.0, 10.0]) == "2.00x (1.00-3.00)"
    assert _ratio([4.0], [2.0]) == "2.00x"
    assert _ratio([4.0], [0.0]) == "n/a"


def test_the_steady_rate_leaves_out_the_first_item_and_failures():
    from phongview.bench.batchbench import steady_rate

    records = [{"status": "ok", "views": 8, "finished": 100.0},
               {"status": "ok", "views": 8, "finished": 104.0},
               {"status": "error", "views": 0, "finished": 101.0},
               {"status": "ok", "views": 8, "finished": 102.0}]
    assert steady_rate(records) == 16 / 4.0  # two items after the first, over 4 s
    assert steady_rate(records[:1]) == 0.0
    skipped = {"status": "ok", "views": 8, "finished": 10.0, "skipped": True}  # an earlier run
    assert steady_rate([*records, skipped]) == 16 / 4.0
    assert steady_rate([{**r, "finished": None} for r in records]) == 0.0


def test_phongview_and_pyrender_are_timed_on_the_files_both_render(monkeypatch, tmp_path):
    """pyrender's loop says which files it rendered; of those, the ones phongview cannot
    read are left out too, so both loops time the same views of the same files."""
    import phongview.bench.batchbench as bb

    models = Path(__file__).parent / "models"
    good, bad = models / "featuretype.STL", tmp_path / "broken.obj"
    bad.write_text("v 0 0 0\n")  # no faces: phongview refuses it
    seen: list[list[str]] = []

    def pyrender(python, files, timeout):
        seen.append(files)
        return 16, 1.0, files  # it rendered everything it was given

    monkeypatch.setattr(bb, "_run_pyrender", pyrender)
    assert bb.files_both_render("py", [good, bad, models / "sphere.obj"]) == [
        str(good), str(models / "sphere.obj")]
    assert seen == [[str(good), str(bad), str(models / "sphere.obj")]]


def test_the_minimal_phong_bound_draws_the_phong_frames_pixels(needs_gl):
    """The goal's lower bound is a fair one: the minimal program computes the same image."""
    import numpy as np

    from phongview.bench.renderer import BenchRenderer
    from phongview.bench.run import MATERIAL, _trimesh_icosphere, bench_scene
    from phongview.geometry import shapes

    with BenchRenderer() as renderer:
        for mesh in (shapes.icosphere(3, material=MATERIAL), _trimesh_icosphere(3)):
            for msaa in (0, 4):
                scene = bench_scene(96, 64, msaa)
                phong = renderer.render(scene, mesh).astype(np.int16)
                bound = renderer.render_floor(scene, mesh, True, "minimal_phong")
                assert np.abs(phong - bound).max() <= 1
                assert (phong[..., :3] > 0).any(axis=-1).mean() > 0.3  # a lit sphere, not black


def test_the_lambert_bound_draws_phongviews_ambient_and_diffuse(needs_gl):
    """The cheapest lit bound computes what phongview does without specular, in linear."""
    import dataclasses

    import numpy as np

    from phongview.bench.renderer import BenchRenderer
    from phongview.bench.run import MATERIAL, bench_scene
    from phongview.geometry import shapes

    material = dataclasses.replace(MATERIAL, specular=(0.0, 0.0, 0.0))
    mesh = shapes.icosphere(3, material=material)
    with BenchRenderer() as renderer:
        for msaa in (0, 4):
            scene = bench_scene(96, 64, msaa, material=material)
            linear = dataclasses.replace(scene, render=dataclasses.replace(
                scene.render, color_space="linear"))
            phong = renderer.render(linear, mesh).astype(np.int16)
            bound = renderer.render_floor(scene, mesh, True, "lambert")
            assert np.abs(phong - bound).max() <= 1
            assert (phong[..., :3] > 0).any(axis=-1).mean() > 0.3  # a lit sphere, not black
