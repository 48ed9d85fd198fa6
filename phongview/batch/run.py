"""``phongview batch``'s run: the items collected, what is done kept, the rest rendered on the
supervisor's workers (local processes or Ray actors), and the index written."""

from __future__ import annotations

import dataclasses
import logging
import os
import re
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from phongview.errors import PhongviewError
from phongview.report import SUCCESS
from phongview.scene.options import SceneOptions

if TYPE_CHECKING:
    from phongview.batch.inputs import Item
    from phongview.batch.job import Job
    from phongview.batch.supervisor import Workers
    from phongview.scene.data import Scene

log = logging.getLogger("phongview")


@dataclass(frozen=True)
class BatchOptions:
    """What a batch is asked to do: ``inputs`` (mesh files, folders, manifests) into the
    folder ``output``; ``scene`` the settings every item gets (its ``mesh`` unused); the views
    (names, N or random:N with ``seed``), or a ring of ``orbit`` views at ``elevation``
    degrees; the AOV names as typed (``aov``); and how the work is spread."""

    inputs: tuple[str, ...]
    output: str
    scene: SceneOptions = field(default_factory=SceneOptions)
    views: str = "front,side,top,iso"
    orbit: int | None = None
    elevation: float = 20.0
    seed: int = 0
    workers: int = os.cpu_count() or 1
    max_items_per_worker: int = 200
    timeout: float | None = 300.0
    aov: str | None = None
    overwrite: bool = False
    ray: str | None = None  # None: the local pool; "local", "auto" or a cluster's address
    gpus_per_actor: float = 0.0
    device: int | None = None


class BatchSetupError(PhongviewError):
    """What was asked cannot start (a missing input, a bad view list, an output folder that
    cannot be written): said before any item, as a usage error."""


def template_scene(options: SceneOptions) -> Scene:
    """The settings every item shares: a scene file's (its mesh replaced by each item's),
    or what a mesh alone gets, with the options applied."""
    from phongview.scene.data import (
        MESH_AMBIENT,
        MESH_RENDER,
        AmbientLight,
        MeshSource,
        RenderSettings,
        Scene,
    )
    from phongview.scene.file import load_scene

    if options.scene:
        scene = load_scene(options.scene)
    else:
        scene = Scene(ambient=AmbientLight(MESH_AMBIENT), render=RenderSettings(**MESH_RENDER))
    if scene.mesh is None and (options.normals or options.crease_angle is not None):
        scene = dataclasses.replace(scene, mesh=MeshSource(Path("<each item>")))
    return dataclasses.replace(options, view=None, up=None).apply(scene)


def plan(options: BatchOptions) -> tuple[Job, list[Item]]:
    """The job and its items, or ``BatchSetupError`` with what is wrong, before any work."""
    from phongview.batch.inputs import collect
    from phongview.batch.job import Job, parse_aovs
    from phongview.model.views import orbit_views, parse_views, turned

    try:
        items = collect(list(options.inputs))
        if not items:
            log.warning("no mesh files in %s", ", ".join(options.inputs))
        template = template_scene(options.scene)
        if template.camera is not None:
            log.warning("the batch's views replace the scene's camera position and target; "
                        "its fov_y (%g) is kept", template.camera.fov_y)
        _say_item_cameras(items)
        up = template.framing.up
        views = turned(orbit_views(options.orbit, options.elevation), up) if options.orbit \
            else parse_views(options.views, options.seed, up)
        aovs = parse_aovs(options.aov)
        if options.device is not None:
            from phongview.gl.devices import choose_device

            choose_device(options.device)  # a bad index: one line naming the devices, now
    except BatchSetupError:
        raise
    except PhongviewError as exc:
        raise BatchSetupError(str(exc)) from None
    out_dir = Path(options.output)
    _check_output_folder(out_dir)
    job = Job(template, [(name, list(map(float, d))) for name, d in views], out_dir,
              options.overwrite, aovs, options.device)
    return job, items


def _check_output_folder(out_dir: Path) -> None:
    if out_dir.exists() and not out_dir.is_dir():
        raise BatchSetupError(f"the output is a file, not a folder: {out_dir}")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a file on the way (a/b where a is a file), no permission, /proc
        raise BatchSetupError(f"cannot make the output folder {out_dir}: "
                              f"{exc.strerror or exc}") from None
    if (unwritable := _unwritable(out_dir)) is not None:
        raise BatchSetupError(f"cannot write to {out_dir}: {unwritable}")


def run_batch(options: BatchOptions) -> bool:
    """Render what ``options`` asks; whether every item ended well. Errors before any work
    raise ``BatchSetupError``; an item's failure is its index record and one warning."""
    from phongview.batch.job import item_state, previous_records, write_index

    start = time.perf_counter()
    job, items = plan(options)
    earlier = previous_records(job.out_dir)
    records: list[dict[str, object] | None] = [None] * len(items)
    todo: list[int] = []
    again: Counter[str] = Counter()  # why items that had been done are rendered again
    for i, item in enumerate(items):
        state = item_state(job, item)
        if state == "done":
            records[i] = {**earlier.get(item.id, {"id": item.id, "input": str(item.path),
                                                   "status": "ok", "error": None}),
                          "skipped": True}
        else:
            todo.append(i)
            again[state] += state != "to do"
    for why, count in again.items():
        if count:
            log.warning("%s %s: rendering %s again", "1 item was" if count == 1 else
                        f"{count} items were", "made with other settings" if why ==
                        "made with other settings" else "made from inputs that have changed",
                        "it" if count == 1 else "them")
    try:
        _render(options, job, [items[i] for i in todo], todo, records)
    finally:
        write_index(job.out_dir, [r for r in records if r is not None])
    _say_summary(records, todo, len(items), time.perf_counter() - start)
    return not any(r and r["status"] != "ok" for r in records)


def _render(options: BatchOptions, job: Job, items: list[Item], todo: list[int],
            records: list[dict[str, object] | None]) -> None:
    """Render ``items`` (``todo``: their places in ``records``), each record filled in as it
    arrives, with a progress bar on a terminal."""
    from tqdm import tqdm

    from phongview.batch.supervisor import supervise

    count = max(1, min(options.workers, len(items) or 1))
    bar = tqdm(total=len(items), unit="item", disable=not sys.stderr.isatty(), leave=False)
    try:
        for index, record in supervise(job, items, _workers(options, job, count), count,
                                       options.timeout):
            record = {**record, "finished": round(time.time(), 3)}  # Unix time, on arrival
            records[todo[index]] = record
            bar.update(1)
            for note in record.get("warnings") or ():  # as phongview render says them
                log.warning("%s", item_error(str(record["id"]), str(note)))
            if record["status"] != "ok":
                bar.set_postfix(failed=sum(1 for r in records if r and r["status"] != "ok"))
                log.warning("%s", item_error(str(record["id"]), str(record["error"])))
    finally:
        bar.close()


def _workers(options: BatchOptions, job: Job, count: int) -> Workers:
    """The backend the options ask for: Ray actors, or local processes."""
    if options.ray:
        from phongview.batch.rayrun import RayWorkers

        return RayWorkers(job, options.ray, count, options.gpus_per_actor)
    from phongview.batch.pool import ProcessWorkers, threads_per_worker

    threads = threads_per_worker(count)
    return ProcessWorkers(dataclasses.replace(job, write_behind=threads > 1), threads,
                          options.max_items_per_worker)


def _say_summary(records: list[dict[str, Any] | None], todo: list[int], total: int,
                 wall: float) -> None:
    rendered = [records[i] for i in todo]
    ok = sum(1 for r in rendered if r and r["status"] == "ok")
    failed = sum(1 for r in records if r and r["status"] != "ok")
    images = sum(int(str(r.get("views") or 0)) for r in rendered if r and r["status"] == "ok")
    log.log(SUCCESS, "%d item%s rendered, %d failed, %d skipped (done before); %.1f images/s, "
            "%.1f s", ok, "" if ok == 1 else "s", failed, total - len(todo),
            images / wall if wall > 0 else 0.0, wall)


def _say_item_cameras(items: list[Item]) -> None:
    """As for the template's camera: a manifest item's own ``[camera]`` keeps its fov_y, and
    the views replace its position and target. One line for all such items."""
    named = [item.id for item in items
             if set(item.scene.get("camera") or ()) - {"fov_y"}]  # more than the fov_y
    if named:
        shown = ", ".join(named[:3]) + (", ..." if len(named) > 3 else "")
        log.warning("the batch's views replace the camera position and target of %s (%s); "
                    "%s fov_y is kept", "1 item" if len(named) == 1 else f"{len(named)} items",
                    shown, "its" if len(named) == 1 else "their")


def _unwritable(folder: Path) -> str | None:
    """Why nothing can be written in ``folder`` (a read-only mount, no permission), found by
    writing: a batch says it once, before any item, not once an item."""
    import tempfile

    try:
        with tempfile.TemporaryFile(dir=folder):
            return None
    except OSError as exc:
        return str(exc.strerror or exc)


def item_error(item_id: str, error: str) -> str:
    """A failed item's line, naming it once: most errors name the file ("empty.stl holds
    nothing", "cannot read fuze.obj (...)"), whose first mention the item's id replaces."""
    name = Path(item_id).name
    after = r"(?![\w/\\-]|\.\w)"  # the name ends there: not "c.obj" of "c.obj.png"
    if "." not in name:  # a manifest's own id ("1", "duck_red"): no file name to find
        return f"{item_id}: {error}"
    # The file's name as a word of its own: not inside another ("a.obj" in "data.obj"),
    # and not the end of a path, where the error names the file in full already.
    found = re.search(rf"(?<![\w./\\-]){re.escape(name)}{after}", error)
    if found is None:
        return error if re.search(rf"[/\\]{re.escape(name)}{after}", error) else \
            f"{item_id}: {error}"
    return error[:found.start()] + item_id + error[found.end():]
