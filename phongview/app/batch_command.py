"""The ``batch`` command: its options, and the run over a pool (or Ray) with its index."""

from __future__ import annotations

import argparse
import logging
import math
import os
import re
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from phongview.app.messages import EXIT_ERROR, SUCCESS, print_error, say
from phongview.app.options import (
    BACKGROUND_HELP,
    background,
    elevation,
    integer,
    number,
    seconds,
    whole,
)
from phongview.errors import PhongviewError

if TYPE_CHECKING:
    from phongview.app.inputs import Item
from phongview.model.views import MAX_VIEWS

log = logging.getLogger("phongview")


def add_batch_options(p: argparse.ArgumentParser) -> None:
    from phongview.app.options import _samples, _size

    p.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="mesh files, folders (searched recursively) or manifests (.txt, .jsonl)")
    p.add_argument("-o", "--output", required=True, metavar="OUT_DIR",
                   help="OUT_DIR/<id>/<view>.png, cameras.json, transforms.json; index.jsonl")
    p.add_argument("--scene", help="a scene file whose settings every item gets (not its mesh)")
    p.add_argument("--size", type=_size, help="WIDTHxHEIGHT in pixels")
    p.add_argument("--msaa", type=_samples, help="MSAA samples (0 or 1 = off)")
    p.add_argument("--color-space", choices=("srgb", "linear"))
    p.add_argument("--background", type=background, metavar="R,G,B", help=BACKGROUND_HELP)
    p.add_argument("--normals", choices=("auto", "smooth", "flat"))
    p.add_argument("--views", default="front,side,top,iso",
                   help="names (front,side,top,iso), N (spread evenly over the sphere) or "
                        "random:N (see --seed); default front,side,top,iso")
    p.add_argument("--orbit", type=whole("views", MAX_VIEWS), metavar="N",
                   help="instead: a ring of N views")
    p.add_argument("--elevation", type=elevation, default=20.0, metavar="DEG",
                   help="the ring's elevation (20; -89 to 89)")
    p.add_argument("--seed", type=integer, default=0, help="for --views random:N (0)")
    p.add_argument("--workers", type=whole("workers"), default=os.cpu_count() or 1,
                   help="worker processes (default: one per core)")
    p.add_argument("--max-items-per-worker", type=whole("items"), default=200, metavar="M",
                   help="a worker is replaced after M items, bounding its memory (200)")
    p.add_argument("--timeout", type=seconds, default=300.0, metavar="S",
                   help="an item running longer is stopped and tried again once (300)")
    p.add_argument("--aov", metavar="LIST",
                   help="also per view: depth (.npy, float32, camera-space, inf background), "
                        "normal (.png, (n+1)/2), normal.npy, mask (.png)")
    p.add_argument("--overwrite", action="store_true", help="render finished items again")
    p.add_argument("--ray", nargs="?", const="local", metavar="ADDRESS",
                   help="run on Ray actors instead (extra [ray]): a local instance, or a "
                        "cluster's ADDRESS (auto: the one `ray start` made)")
    p.add_argument("--gpus-per-actor", type=_gpus, default=0.0, metavar="G",
                   help="with --ray: GPUs each actor asks for (fractions share a GPU)")
    p.add_argument("--device", type=integer, metavar="K",
                   help="the EGL device to render on (default: the CUDA_VISIBLE_DEVICES one, "
                        "else 0); GLCONTEXT_DEVICE_INDEX overrides it")


def cmd_batch(args: argparse.Namespace) -> int:
    from phongview.app.batch import (
        Job,
        item_state,
        parse_aovs,
        previous_records,
        template_scene,
        write_index,
    )
    from phongview.app.inputs import collect
    from phongview.app.pool import run_pool, threads_per_worker
    from phongview.model.views import orbit_views, parse_views, turned

    start = time.perf_counter()
    try:  # what the command line asked for: a mistake here is a usage error (exit 2)
        items = collect(args.inputs)
        if not items:
            log.warning("no mesh files in %s", ", ".join(args.inputs))
        template = template_scene(args.scene, args.size, args.msaa, args.color_space,
                                  args.background, args.normals)
        if template.camera is not None:
            log.warning("the batch's views replace the scene's camera position and target; "
                        "its fov_y (%g) is kept", template.camera.fov_y)
        _say_item_cameras(items)
        up = template.framing.up
        views = turned(orbit_views(args.orbit, args.elevation), up) if args.orbit else \
            parse_views(args.views, args.seed, up)
        aovs = parse_aovs(args.aov)
        if args.device is not None:
            from phongview.gl.devices import choose_device

            choose_device(args.device)  # a bad index: one line naming the devices, now
    except PhongviewError as exc:
        print_error(exc)
        return 2
    out_dir = Path(args.output)
    if out_dir.exists() and not out_dir.is_dir():
        say(f"phongview: error: the output is a file, not a folder: {out_dir}")
        return 2
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a file on the way (a/b where a is a file), no permission, /proc
        say(f"phongview: error: cannot make the output folder {out_dir}: "
            f"{exc.strerror or exc}")
        return 2
    if (unwritable := _unwritable(out_dir)) is not None:
        say(f"phongview: error: cannot write to {out_dir}: {unwritable}")
        return 2
    job = Job(template, [(name, list(map(float, d))) for name, d in views], out_dir,
              args.overwrite, aovs, args.device)
    earlier = previous_records(out_dir)
    records: list[dict[str, object] | None] = [None] * len(items)
    todo, remade = [], 0
    for i, item in enumerate(items):
        state = item_state(job, item)
        if state == "done":
            records[i] = {**earlier.get(item.id, {"id": item.id, "input": str(item.path),
                                                   "status": "ok", "error": None}),
                          "skipped": True}
        else:
            todo.append(i)
            remade += state == "made with other settings"
    if remade:
        log.warning("%s made with other settings: rendering %s again",
                    "1 item was" if remade == 1 else f"{remade} items were",
                    "it" if remade == 1 else "them")
    workers = max(1, min(args.workers, len(todo) or 1))
    threads = threads_per_worker(workers)

    from tqdm import tqdm

    bar = tqdm(total=len(todo), unit="item", disable=not sys.stderr.isatty(), leave=False)

    def done(index: int, record: dict[str, object]) -> None:
        record = {**record, "finished": round(time.time(), 3)}  # Unix time, as it arrived
        records[todo[index]] = record
        bar.update(1)
        if record["status"] != "ok":
            bar.set_postfix(failed=sum(1 for r in records if r and r["status"] != "ok"))
            log.warning("%s", item_error(str(record["id"]), str(record["error"])))

    try:
        if args.ray:
            from phongview.app.rayrun import run_ray

            run_ray(job, [items[i] for i in todo], args.ray, workers, args.gpus_per_actor, done,
                    args.timeout)
        else:
            run_pool(job, [items[i] for i in todo], workers, threads, args.max_items_per_worker,
                     args.timeout, done)
    finally:
        bar.close()
        write_index(out_dir, [r for r in records if r is not None])
    rendered = [records[i] for i in todo]
    ok = sum(1 for r in rendered if r and r["status"] == "ok")
    failed = sum(1 for r in records if r and r["status"] != "ok")
    wall = time.perf_counter() - start
    images = sum(int(str(r.get("views") or 0)) for r in rendered if r and r["status"] == "ok")
    log.log(SUCCESS, "%d item%s rendered, %d failed, %d skipped (done before); %.1f images/s, "
            "%.1f s", ok, "" if ok == 1 else "s", failed, len(items) - len(todo),
            images / wall if wall > 0 else 0.0, wall)
    return 0 if failed == 0 else EXIT_ERROR


def _gpus(text: str) -> float:
    """``--gpus-per-actor``: what Ray takes, a finite count of GPUs, 0 or more."""
    try:
        value = number(text)
    except ValueError:
        value = math.nan
    if not 0.0 <= value < math.inf:
        raise argparse.ArgumentTypeError(f"expected a number of GPUs (0 or more; fractions "
                                         f"share one), got {text!r}")
    return value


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
