"""``phongview batch``: many meshes, many views each, on a pool of worker processes.

Each worker is started with ``spawn`` (never ``fork`` after GL), holds one ``Renderer`` for
all its items and is replaced after ``max_items`` items (bounded memory), or when it crashes
or hangs past the timeout; its item is then tried once more, then marked failed. Outputs are
written atomically and ``cameras.json`` last: an item is done when that exists, so a rerun
skips finished items (``--overwrite`` renders them again).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import time
import tomllib
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from phongview.batch.inputs import INDEX_NAME, Item
from phongview.errors import PhongviewError, first_line
from phongview.io.atomic import TEMPORARY_SUFFIX, write_atomic
from phongview.io.behind import overlapped
from phongview.scene.data import Scene
from phongview.scene.file import parse_scene, scene_to_toml
from phongview.scene.terms import encoding_of

#: Views rendered ahead of their files' writing at most (``Job.write_behind``): three views'
#: arrays held at most (``io.behind.overlapped``), as much as needed to keep both busy.
WRITE_AHEAD = 1
DONE_MARKER = "cameras.json"  # written last: its presence means every output exists
SETTINGS_FILE = ".phongview-settings"  # item_settings of the run that made the outputs
#: The views an item's run is writing, listed before its first file and removed with the done
#: marker's writing: an interrupted run's views are known to the next, which removes them.
PENDING_FILE = ".phongview-pending"


@dataclass(frozen=True)
class Job:
    """What every worker needs: picklable, sent once per worker."""

    template: Scene
    views: list[tuple[str, list[float]]]  # (name, unit direction target -> camera)
    out_dir: Path
    overwrite: bool = False
    aovs: tuple[str, ...] = ()  # of AOVS
    device: int | None = None   # the EGL device (gl.devices: the order of precedence)
    #: Write each view's files on a second thread while the next view renders: for a worker
    #: with a core to spare (one worker on two cores: 1.16x the items a second; two workers
    #: keep both cores busy without it, 0.99x with it). Medians of 7 and 5 interleaved runs
    #: of the bench's set.
    write_behind: bool = False

    @functools.cached_property
    def settings(self) -> str:
        """What every item's outputs are made of (``item_settings``), once per job: the
        check runs for every item before any work."""
        return json.dumps([scene_to_toml(self.template, Path("/")), self.views,
                           list(self.aovs)])

    def create_renderer(self) -> Any:
        """A worker's renderer, on the job's EGL device (its ``release()`` ends it)."""
        from phongview.gl.renderer import Renderer

        return Renderer(device=self.device)

    def run(self, renderer: Any, item: Item) -> dict[str, Any]:
        return render_item(renderer, self, item)

    def failed(self, item: Item, error: str) -> dict[str, Any]:
        return {"id": item.id, "input": str(item.path), "status": "error", "error": error,
                "faces": None, "views": 0, "seconds": None}

    def abandoned(self, item: Item) -> None:
        """A worker ended while it rendered ``item`` (killed, crashed, or a SIGTERM to the
        process group): remove the temporary files its atomic writes left. Its finished
        files stay; without the done marker the item is rendered again."""
        for tmp in (self.out_dir / item.id).glob(f".*{TEMPORARY_SUFFIX}"):
            tmp.unlink(missing_ok=True)


#: Outputs besides the image (``--aov``), each a file per view beside its view's
#: ``<view>.png``: ``<view><suffix>``.
AOV_SUFFIXES = {"depth": ".depth.npy", "normal": ".normal.png", "normal.npy": ".normal.npy",
                "mask": ".mask.png"}
AOVS = tuple(AOV_SUFFIXES)


def parse_aovs(text: str | None) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",")) if text else ()
    for name in names:
        if name not in AOVS:
            raise PhongviewError(f"--aov: expected some of {', '.join(AOVS)}, got {name!r}")
    return names


def item_scene(job: Job, item: Item) -> Scene:
    """The template with the item's mesh and its overrides (scene-file keys)."""
    document = tomllib.loads(scene_to_toml(job.template, Path.cwd()))
    document["mesh"] = {**document.get("mesh", {}), "path": str(item.path.resolve())}
    for key, value in item.scene.items():
        base = document.get(key)  # a table is merged key by key; a list (lights) replaced
        document[key] = {**base, **value} if isinstance(value, dict) and isinstance(
            base, dict) else value
    return parse_scene(document, Path.cwd())


def render_item(renderer: Any, job: Job, item: Item) -> dict[str, Any]:
    """Render one item's views and write its outputs; its index record."""
    from phongview.io.loading import load_mesh
    from phongview.io.output import write_image
    from phongview.io.reads import files_read, identity
    from phongview.model.cameras import camera_record, nerf_transforms
    from phongview.model.motion import view_cameras
    from phongview.model.views import turned

    start = time.perf_counter()
    scene = item_scene(job, item)
    assert scene.mesh is not None
    mesh_file = item.path.resolve()
    inputs = {str(mesh_file): identity(mesh_file)}  # before it is read: an edit meanwhile shows
    with files_read(mesh_file.parent) as read:
        mesh = load_mesh(scene.mesh)
    inputs.update({str(p): identity(p) for p in read if str(p) not in inputs})
    w, h = scene.render.width, scene.render.height
    views = turned([(name, np.asarray(d)) for name, d in job.views],  # the item's own up
                   scene.framing.up, job.template.framing.up)
    cameras = view_cameras(scene, mesh, [d for _, d in views])
    folder = job.out_dir / item.id
    folder.mkdir(parents=True, exist_ok=True)
    clear_earlier_outputs(folder, [name for name, _ in job.views])
    records, files = [], []
    View = tuple[str, np.ndarray, np.ndarray | None, np.ndarray | None]

    def render(view: tuple[str, Any]) -> View:
        name, camera = view
        records.append({"view": name, **camera_record(camera, mesh.view_bounds, w, h)})
        files.append(f"{name}.png")
        return name, *render_view(renderer, scene, mesh, camera, bool(job.aovs))

    def write(view: View) -> None:
        name, image, depth, normal = view
        if depth is not None and normal is not None:
            write_aovs(folder, name, job.aovs, depth, normal)
        write_image(folder / f"{name}.png", image, encoding_of(scene),
                    scene.render.transparent)

    named = list(zip([name for name, _ in job.views], cameras, strict=True))
    if job.write_behind:
        overlapped(named, render, write, WRITE_AHEAD, name="phongview-writer")
    else:
        for view in named:
            write(render(view))
    write_atomic(folder / "transforms.json",
                 json.dumps(nerf_transforms(records, files), indent=1).encode())
    write_atomic(folder / SETTINGS_FILE, json.dumps(
        {"made_of": item_settings(job, item), "inputs": inputs}, indent=1).encode())
    write_atomic(folder / DONE_MARKER, json.dumps(records, indent=1).encode())
    (folder / PENDING_FILE).unlink(missing_ok=True)
    return {"id": item.id, "input": str(item.path), "status": "ok", "error": None,
            "faces": mesh.triangle_count, "views": len(records),
            "seconds": round(time.perf_counter() - start, 3),
            "warnings": list(mesh.warnings)}  # what a single render says of the mesh


#: The files of one view: its image and every AOV's.
VIEW_SUFFIXES = (".png", *AOV_SUFFIXES.values())


def _json_list(path: Path) -> list[Any]:
    try:
        listed = json.loads(path.read_text())
    except (OSError, ValueError):
        return []
    return listed if isinstance(listed, list) else []


def _done_views(folder: Path) -> list[str]:
    """The views a finished run's done marker (cameras.json) records."""
    return [str(r["view"]) for r in _json_list(folder / DONE_MARKER)
            if isinstance(r, dict) and "view" in r]


def clear_earlier_outputs(folder: Path, planned: list[str]) -> None:
    """Before an item is rendered (again): list every view that may have files here (an
    earlier finished run's, an interrupted one's, and the ``planned`` ones) in the pending
    file, then remove the done marker (a run stopped from here on must not count as done)
    and the earlier views' files, so that no view or AOV of other settings stays beside the
    new ones, whenever the run stops."""
    earlier = [*_done_views(folder), *map(str, _json_list(folder / PENDING_FILE))]
    write_atomic(folder / PENDING_FILE, json.dumps(list(dict.fromkeys(
        [*earlier, *planned]))).encode())
    (folder / DONE_MARKER).unlink(missing_ok=True)
    for name in [f"{v}{suffix}" for v in dict.fromkeys(earlier) for suffix in VIEW_SUFFIXES] + [
            "transforms.json", SETTINGS_FILE]:
        if Path(name).name == name:  # never outside the item's folder
            (folder / name).unlink(missing_ok=True)


def render_view(renderer: Any, scene: Scene, mesh: Any, camera: Any, aovs: bool
                ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """(image, depth, normal) of one view; the AOVs None unless asked for, and then from
    the colour's own draw where it can be (no MSAA: ``Renderer.render_with_aovs``)."""
    if aovs:
        image, depth, normal = renderer.render_with_aovs(scene, mesh, camera=camera)
        return image, depth, normal
    return renderer.render(scene, mesh, camera=camera), None, None


def write_aovs(folder: Path, view: str, names: Sequence[str], depth: np.ndarray,
               normal: np.ndarray) -> None:
    """The AOV files of one view: <view>.depth.npy (float32, +inf on the background),
    <view>.normal.png ((n + 1) / 2, 8-bit), <view>.normal.npy (float32), <view>.mask.png
    (8-bit coverage), each written atomically."""
    from phongview.io.atomic import write_atomic_with
    from phongview.io.output import write_image

    def npy(path: Path, array: np.ndarray) -> None:
        write_atomic_with(path, lambda f: np.save(f, array.astype(np.float32)))

    def out(name: str) -> Path:
        return folder / f"{view}{AOV_SUFFIXES[name]}"

    covered = np.isfinite(depth)
    if "depth" in names:
        npy(out("depth"), depth)
    if "normal" in names:  # 8-bit RGB; the background 0
        rgb = np.where(covered[..., None], np.round((normal + 1.0) * 127.5), 0).astype(np.uint8)
        write_image(out("normal"), rgb, "linear")
    if "normal.npy" in names:
        npy(out("normal.npy"), normal)
    if "mask" in names:  # 8-bit, one channel: 255 where a surface covers the pixel
        write_image(out("mask"), (covered * 255).astype(np.uint8), "linear")


def item_settings(job: Job, item: Item) -> str:
    """A digest of what makes an item's outputs besides its files' content: the template,
    views and AOVs, the item's own overrides, and which file it is (its resolved path: a
    manifest id pointed at another file is another item)."""
    made_of = [job.settings, item.scene, str(item.path.resolve())]
    return hashlib.sha256(json.dumps(made_of, sort_keys=True, default=str).encode()).hexdigest()


def item_state(job: Job, item: Item) -> str:
    """"done" where every output of ``item`` exists, made with this job's settings from
    input files as they are now; "made with other settings" where they exist from another
    run's settings; "inputs changed" where a file the item read then (its mesh, an MTL, a
    texture, a buffer) has another size or modification time, or has appeared or gone; else
    "to do" (and with ``overwrite``, always). Written beside the outputs by ``render_item``
    (``SETTINGS_FILE``)."""
    from phongview.io.reads import identity

    folder = job.out_dir / item.id
    if job.overwrite or not (folder / DONE_MARKER).is_file():
        return "to do"
    try:
        made = json.loads((folder / SETTINGS_FILE).read_text())
        same = made["made_of"] == item_settings(job, item)
        inputs = dict(made["inputs"])
    except (OSError, ValueError, KeyError, TypeError):  # none, or an older run's digest
        return "made with other settings"
    if not same:
        return "made with other settings"
    for name, was in inputs.items():
        now = identity(Path(name))
        if (None if was is None else tuple(was)) != now:
            return "inputs changed"
    return "done"


class _Runs(Protocol):
    def run(self, renderer: Any, item: Any) -> dict[str, Any]: ...

    def failed(self, item: Any, error: str) -> dict[str, Any]: ...


def run_safely(renderer: Any, job: _Runs, item: Any) -> dict[str, Any]:
    """``job.run`` of one item; any failure is the item's one-line error, never the
    worker's end."""
    try:
        with warnings.catch_warnings():  # numpy's overflow notes on a bad item: not printed
            if not os.environ.get("PHONGVIEW_DEBUG"):  # (a worker has no filter of main's)
                warnings.simplefilter("ignore", RuntimeWarning)
            return job.run(renderer, item)
    except PhongviewError as exc:
        return job.failed(item, str(exc))
    except Exception as exc:  # a bug of ours, or a library's: one line in the report
        return job.failed(item, f"internal error ({type(exc).__name__}: {first_line(exc)})")


def write_index(out_dir: Path, records: list[dict[str, Any]]) -> None:
    """``index.jsonl``: one line per item, in input order."""
    lines = "".join(json.dumps(r) + "\n" for r in records)
    write_atomic(out_dir / INDEX_NAME, lines.encode())


def previous_records(out_dir: Path) -> dict[str, dict[str, Any]]:
    """The last run's index records by id, for the items a rerun skips."""
    try:
        lines = (out_dir / INDEX_NAME).read_text("utf-8").splitlines()
    except OSError:
        return {}
    out = {}
    for line in lines:
        try:
            record = json.loads(line)
            out[str(record["id"])] = record
        except (ValueError, KeyError, TypeError):
            continue
    return out
