"""``phongview bench --batch``: dataset throughput.

The set: the renderable files of ``tests/models`` (and of ``../shared/models`` where it is
beside the checkout), 8 views each at 256x256 with depth, normal and mask. Measured, in
``runs`` interleaved rounds: images/s of ``phongview batch`` with 1 and 2 workers and, where
Ray is installed, on a local 2-CPU Ray cluster started before the command (whole commands,
cold; and steady, from the first item's end to the last's), of one process on one Renderer
with no disk, of pyrender's loop in the same process shape where ``pyrender_python`` is given (an
interpreter with pyrender: ``tools/pyrender_batch.py``), and of a shell loop of one
``phongview render`` per image. Medians, and each ratio the median of the rounds' ratios.
And a worker's resident memory over many renders of changing meshes (it must stay flat).
"""

from __future__ import annotations

import contextlib
import importlib.util
import json
import os
import select
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from phongview.errors import PhongviewError
from phongview.resources import asset_dir

if TYPE_CHECKING:
    from phongview.geometry.mesh import Mesh
    from phongview.scene.data import Scene

VIEWS, SIZE = "8", "256x256"
ONE, TWO, RAY = "batch, 1 worker", "batch, 2 workers", "batch on Ray, 2 actors"
IN_PROCESS, PYRENDER = "in process, one Renderer, no disk", "pyrender's loop, no disk"
LOOP = "shell loop of `phongview render`"


def _inputs() -> list[str]:
    root = asset_dir().parent
    inputs = [str(root / "tests" / "models")] if (root / "tests" / "models").is_dir() else []
    shared = root.parent / "shared" / "models"
    return inputs + ([str(shared)] if shared.is_dir() else []) or [str(asset_dir() / "cow.obj")]


def _batch_seconds(inputs: list[str], out: Path, *extra: str) -> tuple[float, int, float]:
    """(wall seconds, images, steady images/s) of one ``phongview batch`` command. Steady:
    the images of every item after the first over the time from the first item's end to
    the last's (index.jsonl's ``finished``), which leaves out the start and the exit."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "phongview", "batch", *inputs, "-o", str(out),
                    "--views", VIEWS, "--size", SIZE, "--aov", "depth,normal,mask", "-q",
                    "--overwrite", *extra], capture_output=True, timeout=3600)
    seconds = time.perf_counter() - start
    index = (out / "index.jsonl").read_text().splitlines() if (out / "index.jsonl").exists() \
        else []
    records = [json.loads(line) for line in index]
    images = sum(int(r["views"]) for r in records if r.get("status") == "ok")
    return seconds, images, steady_rate(records)


def steady_rate(records: list[dict[str, Any]]) -> float:
    """Images/s of the ok items rendered by this run after the first to end, over the time
    from its end to the last's (their ``finished``); 0.0 with fewer than two."""
    done = sorted((float(r["finished"]), int(r["views"])) for r in records
                  if r.get("status") == "ok" and r.get("finished") is not None
                  and not r.get("skipped"))  # a skipped item's stamp is an earlier run's
    span = done[-1][0] - done[0][0] if len(done) > 1 else 0.0
    return sum(views for _, views in done[1:]) / span if span > 0 else 0.0


#: The bench's local Ray cluster: started, its workers up (a task on each CPU, so that their
#: start does not overlap the timed command), its address printed, ended at end of input.
_RAY_HEAD = """import ray, sys
ray.init(num_cpus={cpus}, include_dashboard=False, log_to_driver=False)
ray.get([ray.remote(lambda: None).remote() for _ in range({cpus})])
print(ray.get_runtime_context().gcs_address, flush=True)
sys.stdin.read()
"""


@contextlib.contextmanager
def _ray_cluster(cpus: int = 2, timeout: float = 120.0) -> Iterator[str]:
    """A local Ray cluster of ``cpus`` CPUs, started (untimed, as a cluster is there before
    its jobs) by a process of its own that ends it when this context ends; yields its
    address for ``--ray``. That process and Ray's own are one process group, killed
    together if it does not start or end in ``timeout`` seconds."""
    head = subprocess.Popen([sys.executable, "-c", _RAY_HEAD.format(cpus=cpus)],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, start_new_session=True)
    assert head.stdin is not None and head.stdout is not None
    try:
        ready, _, _ = select.select([head.stdout], [], [], timeout)
        address = head.stdout.readline().strip() if ready else ""
        if not address:
            raise PhongviewError("the local Ray cluster for the bench did not start")
        yield address
    finally:
        head.stdin.close()
        try:
            head.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)
            head.wait()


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


def _read(path: str | Path, side: int = 256) -> tuple[Scene, Mesh] | None:
    """``path``'s scene (``side`` square, MSAA off) and mesh, or None where phongview
    cannot read it (a batch marks such an item failed and goes on)."""
    from phongview.io.loading import load_mesh
    from phongview.scene.data import Scene

    try:
        scene = Scene.from_mesh(Path(path), width=side, height=side, msaa=0)
        assert scene.mesh is not None
        return scene, load_mesh(scene.mesh)
    except PhongviewError:
        return None


def _in_process_rate(files: list[str]) -> float:
    """Images/s of one process, one Renderer, no disk: every file's 8 views with
    colour and AOVs from one draw, MSAA off (what ``tools/pyrender_batch.py`` measures pyrender
    doing: colour and depth). Timed as pyrender's loop is: from a made renderer, with trimesh
    imported."""
    from phongview.gl.renderer import Renderer
    from phongview.io.objects import trimesh_module
    from phongview.model.motion import view_cameras
    from phongview.model.views import fibonacci_views

    trimesh_module()
    directions = [d for _, d in fibonacci_views(int(VIEWS))]
    side = int(SIZE.split("x")[0])
    images = 0
    with Renderer() as renderer:
        start = time.perf_counter()
        for path in files:
            if (read := _read(path, side)) is None:
                continue
            scene, mesh = read
            for camera in view_cameras(scene, mesh, directions):
                renderer.render_with_aovs(scene, mesh, camera=camera)
                images += 1
        return images / (time.perf_counter() - start)


def _last_line(stderr: str) -> str:
    """What a failed child process said last (its error, after any traceback)."""
    return (stderr.strip().splitlines() or ["no output"])[-1]


def _pyrender_script() -> Path | None:
    script = asset_dir().parent / "tools" / "pyrender_batch.py"
    return script if script.is_file() else None


def _run_pyrender(python: str, files: list[str], timeout: float) -> tuple[int, float, list[str]]:
    """(images, seconds, the files rendered) that ``tools/pyrender_batch.py`` prints under
    ``python``; one line naming what went wrong otherwise."""
    record = pyrender_record(python, files, timeout)
    return record["images"], record["seconds"], record["files"]


def pyrender_record(python: str, files: list[str], timeout: float) -> dict[str, Any]:
    """The JSON record that ``tools/pyrender_batch.py`` prints under ``python`` (images,
    seconds, CPU seconds, the files rendered); one line naming what went wrong otherwise."""
    script = _pyrender_script()
    assert script is not None
    try:
        done = subprocess.run([python, str(script), *files], capture_output=True, text=True,
                              timeout=timeout, env={"PYOPENGL_PLATFORM": "egl", **os.environ})
    except OSError as exc:
        raise PhongviewError(f"pyrender's loop cannot start: {python}: {exc.strerror}") \
            from None
    except subprocess.TimeoutExpired:
        raise PhongviewError(f"pyrender's loop under {python} ran past {timeout:g} s") from None
    try:
        record = json.loads(done.stdout.strip().splitlines()[-1])
        return {"images": int(record["images"]), "seconds": float(record["seconds"]),
                "cpu_seconds": float(record.get("cpu_seconds", "nan")),
                "files": list(map(str, record["files"]))}
    except (IndexError, ValueError, KeyError, TypeError, AttributeError):
        raise PhongviewError(f"pyrender's loop failed under {python}: "
                             f"{_last_line(done.stderr)}") from None


def _pyrender_rate(python: str, files: list[str]) -> float:
    """Images/s of pyrender's loop on ``files``."""
    images, seconds, _ = _run_pyrender(python, files, 3600)
    return images / seconds if seconds > 0 else 0.0


def check_pyrender_python(python: str) -> None:
    """One line, before any run, where the pyrender side cannot run: the script from a
    checkout, run on no files (it imports pyrender and makes its renderer)."""
    if _pyrender_script() is None:
        raise PhongviewError("--pyrender-python needs tools/pyrender_batch.py: run the bench "
                             "from a checkout")
    _run_pyrender(python, [], 300)


def files_both_render(python: str, files: list[Path]) -> list[str]:
    """The files of ``files`` that pyrender's loop renders (one untimed run of it) and that
    phongview reads: the two loops are timed on these, the same views of the same files.
    Each side skips different files (pyrender: .3DXML, .3mf, .zae, .dae, .xaml among the
    test models), and a skipped file's views would count on one side only."""
    _, _, rendered = _run_pyrender(python, [str(f) for f in files], 3600)
    return [path for path in rendered if _read(path) is not None]


def _in_process_rate_fresh(files: list[str]) -> float:
    """``_in_process_rate`` in a process of its own, as pyrender's loop runs in one each
    round: no round starts with another's Python-level caches warm."""
    code = ("import json, sys; from phongview.bench.batchbench import _in_process_rate; "
            "print(json.dumps(_in_process_rate(json.loads(sys.stdin.read()))))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          input=json.dumps(files), timeout=3600)
    if done.returncode:
        raise PhongviewError(f"the in-process loop failed: {_last_line(done.stderr)}")
    return float(json.loads(done.stdout.strip().splitlines()[-1]))


def _median_line(label: str, rates: list[float]) -> str:
    spread = f" ({min(rates):.1f}-{max(rates):.1f})" if len(rates) > 1 else ""
    return f"  {label:<34} {statistics.median(rates):6.1f} images/s{spread}"


def _ratio(a: list[float], b: list[float]) -> str:
    ratios = [x / y for x, y in zip(a, b, strict=True) if y > 0]
    if not ratios:
        return "n/a"
    spread = f" ({min(ratios):.2f}-{max(ratios):.2f})" if len(ratios) > 1 else ""
    return f"{statistics.median(ratios):.2f}x{spread}"


def run_batch_bench(renders: int = 2000, runs: int = 3,
                    pyrender_python: str | None = None) -> str:
    inputs = _inputs()
    lines = [f"batch bench: {' '.join(inputs)}; {VIEWS} views at {SIZE} with depth, normal, "
             f"mask; medians (min-max) of {runs} interleaved rounds"]
    has_ray = importlib.util.find_spec("ray") is not None
    files = sorted(p for p in (asset_dir().parent / "tests" / "models").glob("*")
                   if p.suffix.lower() in (".glb", ".obj", ".stl", ".ply"))
    jobs: dict[str, Callable[[Path], float]] = {}
    steady: dict[str, list[float]] = {TWO: [], RAY: []}

    def batch(folder: Path, label: str, *extra: str) -> float:
        seconds, images, rate = _batch_seconds(inputs, folder / label.replace(" ", "_"), *extra)
        if label in steady:
            steady[label].append(rate)
        return images / seconds if seconds > 0 else 0.0

    jobs[ONE] = lambda folder: batch(folder, ONE, "--workers", "1")
    jobs[TWO] = lambda folder: batch(folder, TWO, "--workers", "2")
    if has_ray:
        def on_ray(folder: Path) -> float:
            with _ray_cluster(2) as address:
                return batch(folder, RAY, "--workers", "2", "--ray", address)
        jobs[RAY] = on_ray
    files_in = [str(f) for f in _mesh_files(inputs)]
    if pyrender_python:
        files_in = files_both_render(pyrender_python, _mesh_files(inputs))
        lines.append(f"  in process and pyrender's loop: the {len(files_in)} files both render")
    jobs[IN_PROCESS] = lambda folder: _in_process_rate_fresh(files_in)
    if pyrender_python:
        jobs[PYRENDER] = lambda folder: _pyrender_rate(pyrender_python, files_in)
    jobs[LOOP] = lambda folder: _loop_rate(files or [asset_dir() / "cow.obj"])
    rates: dict[str, list[float]] = {label: [] for label in jobs}
    with tempfile.TemporaryDirectory() as folder:
        for _ in range(runs):
            for label, run in jobs.items():
                rates[label].append(run(Path(folder)))
    for label, values in rates.items():
        lines.append(_median_line(label, values))
    lines.append(f"  batch (2 workers) / shell loop: {_ratio(rates[TWO], rates[LOOP])}")
    lines.append(f"  2 workers / 1 worker: {_ratio(rates[TWO], rates[ONE])}")
    if has_ray:
        lines.append(f"  Ray on a started local cluster / pool (2 each), whole commands: "
                     f"{_ratio(rates[RAY], rates[TWO])}")
        lines.append(f"  the same, steady (first item's end to last's): "
                     f"{_ratio(steady[RAY], steady[TWO])} "
                     f"({statistics.median(steady[RAY]):.1f} against "
                     f"{statistics.median(steady[TWO]):.1f} images/s)")
    if pyrender_python:
        lines.append(f"  in process / pyrender's loop: "
                     f"{_ratio(rates[IN_PROCESS], rates[PYRENDER])}")
        lines.append(f"  batch (2 workers, whole command, every file) / pyrender's loop: "
                     f"{_ratio(rates[TWO], rates[PYRENDER])}")
    early, late = _rss_drift(renders)
    lines.append(f"  one Renderer, {renders} renders of changing meshes: RSS {early:.0f} MiB "
                 f"after {renders // 10}, {late:.0f} MiB after {renders} ({late - early:+.0f})")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    print(run_batch_bench(int(os.environ.get("RENDERS", "2000")), runs=1))
