"""``phongview.render_many``: items rendered from many views into numpy arrays, in this
process or on the batch's pool of spawned workers (each item's arrays sent back whole)."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from phongview.batch.job import render_view
from phongview.batch.pool import TASKS_PER_WORKER, pool_results, threads_per_worker
from phongview.errors import PhongviewError, first_line


@dataclass(frozen=True)
class ArraysJob:
    """``render_many``'s work on a pool: each item's views as arrays, sent back whole."""

    views: str | Sequence[tuple[str, Any]]
    aovs: tuple[str, ...]
    settings: dict[str, Any]
    device: int | None = None

    def create_renderer(self) -> Any:
        from phongview.gl.renderer import Renderer

        return Renderer(device=self.device)

    def run(self, renderer: Any, item: Any) -> dict[str, Any]:
        return {"status": "ok", "views": list(item_views(renderer, item, self.views, self.aovs,
                                                         self.settings))}

    def failed(self, item: Any, error: str) -> dict[str, Any]:
        return {"status": "error", "error": error}

    def abandoned(self, item: Any) -> None:
        """Nothing to remove: the arrays never reached a file."""


Rendered = tuple[Any, str, dict[str, np.ndarray]]
#: With workers, how far past the next item to yield work is handed out (a slow item holds
#: at most this many finished ones in memory).
AHEAD_PER_WORKER = 2


def item_views(renderer: Any, item: Any, views: str | Sequence[tuple[str, Any]],
               aovs: Sequence[str], settings: dict[str, Any]
               ) -> Iterator[tuple[str, dict[str, np.ndarray]]]:
    """(view name, images) of each view of ``item`` on ``renderer``."""
    from phongview.io.loading import load_mesh
    from phongview.model.motion import view_cameras
    from phongview.model.views import parse_views
    from phongview.scene.file import as_scene

    scene = as_scene(item, **settings)
    chosen = parse_views(views, up=scene.framing.up) if isinstance(views, str) else views
    assert scene.mesh is not None
    mesh = load_mesh(scene.mesh)
    cameras = view_cameras(scene, mesh, [d for _, d in chosen])
    for (view, _), camera in zip(chosen, cameras, strict=True):
        color, depth, normal = render_view(renderer, scene, mesh, camera, bool(aovs))
        images = {"color": color}
        if depth is not None and normal is not None:
            extra = {"depth": depth, "normal": normal, "mask": np.isfinite(depth)}
            images.update({k: extra[k] for k in aovs})
        yield view, images


def render_many(items: Sequence[Any],
                views: str | Sequence[tuple[str, Any]] = "front,side,top,iso",
                aovs: Sequence[str] = (), workers: int = 1, timeout: float | None = None,
                **settings: Any) -> Iterator[Rendered]:
    """Render each of ``items`` (anything ``phongview.render`` takes) from every view:
    yields ``(item, view name, images)`` in input order, the images a dict of arrays:
    ``"color"`` (H, W, 4) uint8 and, as asked in ``aovs``, ``"depth"`` (H, W) float32,
    ``"normal"`` (H, W, 3) float32, ``"mask"`` (H, W) bool. For pipelines that never touch
    disk. ``workers=1``: in this process, on one Renderer; more: on that many spawned
    processes, each with its Renderer, with the batch's fault rules (a worker that crashes,
    or runs past ``timeout`` seconds on an item, is replaced and its item tried once more).
    A bad item raises its ``PhongviewError`` when its turn comes. With workers, a script
    needs the ``if __name__ == "__main__":`` guard that ``spawn`` asks for (each worker
    imports the main module)."""
    for name in aovs:
        if name not in ("depth", "normal", "mask"):
            raise PhongviewError(f"aovs: expected some of depth, normal, mask, got {name!r}")
    if workers <= 1:
        from phongview.gl.renderer import Renderer

        with Renderer() as renderer:
            for item in items:
                for view, images in item_views(renderer, item, views, aovs, settings):
                    yield item, view, images
        return
    yield from _render_many_on_a_pool(list(items), ArraysJob(views, tuple(aovs), settings),
                                      workers, timeout)


def _render_many_on_a_pool(items: list[Any], job: ArraysJob, workers: int,
                           timeout: float | None) -> Iterator[Rendered]:
    import contextlib
    import pickle

    for what, value in (("the settings", job), *((f"item {k}", v) for k, v in enumerate(items))):
        try:  # something that cannot cross to a worker would be lost on the way
            pickle.dumps(value)
        except Exception as exc:
            raise PhongviewError(f"render_many with workers: {what} cannot be sent to a "
                                 f"worker process ({first_line(exc)})") from None
    done: dict[int, dict[str, Any]] = {}
    following = 0
    threads = threads_per_worker(workers)
    ahead = AHEAD_PER_WORKER * workers  # items handed out past the next one to yield, at most
    results = pool_results(job, items, workers, threads, TASKS_PER_WORKER, timeout,
                           may_start=lambda index: index < following + ahead)
    with contextlib.closing(results):  # stopping early stops the workers, now
        for index, record in results:
            done[index] = record
            while following in done:  # in input order: hold the ones that finished early
                record = done.pop(following)
                if record["status"] != "ok":
                    raise PhongviewError(str(record["error"]))
                for view, images in record["views"]:
                    yield items[following], view, images
                following += 1
