"""``phongview batch --ray [ADDRESS]``: the same work as Ray actors, one Renderer each.

Ray starts its workers by ``fork``, so nothing GL is made in this process before them and
moderngl is imported inside the actors only. With GPUs an actor asks for a fraction of one
(``gpus_per_actor``), so several renderers share a GPU, and makes its EGL context on the GPU
Ray gave it (``gl.devices`` maps CUDA ordinals to EGL devices). The outputs are the local
pool's, byte for byte: the same ``render_item`` writes them.

On a cluster: ``ray start --head`` on one node and ``ray start --address HEAD:6379`` on the
others, then ``phongview batch ... --ray auto`` with OUT_DIR on a filesystem every node
mounts (or per-node folders gathered afterwards: each item's folder is complete on its own,
and index.jsonl names the worker that made it).
"""

from __future__ import annotations

import time
from collections import Counter, deque
from collections.abc import Callable, Sequence
from typing import Any

from phongview.app.batch import Job, run_safely
from phongview.app.inputs import Item
from phongview.app.pool import TRIES
from phongview.errors import PhongviewError


def run_ray(job: Job, items: Sequence[Item], address: str | None, actors: int,
            gpus_per_actor: float, on_result: Callable[[int, dict[str, Any]], None],
            timeout: float | None = None) -> None:
    """Render ``items`` on ``actors`` Ray actors; ``on_result(index, record)`` for each.
    As on the local pool, an actor that dies (a crash, a kill) or runs an item past
    ``timeout`` seconds is replaced, what it left half-written is removed, and its item is
    tried once more, then failed."""
    try:
        import ray
    except ImportError:
        raise PhongviewError("--ray needs Ray: pip install 'phongview[ray]'") from None
    if not ray.is_initialized():
        local = address in (None, "local")
        options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        if local:
            options["num_cpus"] = actors
        else:
            options["address"] = address
        ray.init(**options)

    @ray.remote(num_gpus=gpus_per_actor, max_restarts=0)
    class Renderer:  # an actor: its own process, its own GL context
        def __init__(self, job: Job) -> None:
            import os

            from phongview.gl.renderer import Renderer as GLRenderer

            gpus = ray.get_gpu_ids()
            if gpus:  # the GPU Ray assigned: its EGL device (gl.devices maps CUDA ordinals)
                os.environ["CUDA_VISIBLE_DEVICES"] = ",".join(str(g) for g in gpus)
            self.job, self.renderer = job, GLRenderer(device=job.device)
            self.pid = os.getpid()

        def render(self, index: int, item: Item) -> tuple[int, dict[str, Any]]:
            record = run_safely(self.renderer, self.job, item)
            return index, {**record, "worker": f"ray:{self.pid}"}

    def start() -> Any:
        return Renderer.remote(job)  # type: ignore[attr-defined]  # ray.remote adds it

    slots = [start() for _ in range(max(1, min(actors, len(items))))]
    pending, tries = deque(range(len(items))), Counter[int]()
    running: dict[Any, tuple[int, int, float]] = {}  # task ref: (slot, index, started)

    def hand_out(slot: int) -> None:
        if pending:
            index = pending.popleft()
            running[slots[slot].render.remote(index, items[index])] = (
                slot, index, time.monotonic())

    def lost(slot: int, index: int, why: str) -> None:
        """The actor in ``slot`` is gone or killed inside ``index``: replace it, clean up,
        retry the item once."""
        slots[slot] = start()
        job.abandoned(items[index])
        tries[index] += 1
        if tries[index] >= TRIES:
            on_result(index, {**job.failed(items[index], why), "worker": "ray"})
        else:
            pending.appendleft(index)

    for slot in range(len(slots)):
        hand_out(slot)
    poll = 0.5 if timeout is None else min(0.5, max(timeout / 2, 1e-3))  # notices it in time
    while running:
        done, _ = ray.wait(list(running), num_returns=1, timeout=poll)
        for ref in done:
            slot, index, _ = running.pop(ref)
            try:
                _, record = ray.get(ref)
            except ray.exceptions.RayActorError as exc:
                lost(slot, index, f"worker died ({type(exc).__name__})")
            else:
                on_result(index, record)
            hand_out(slot)
        if timeout is not None:
            now = time.monotonic()
            for ref, (slot, index, started) in list(running.items()):
                if now - started > timeout:
                    del running[ref]
                    ray.kill(slots[slot], no_restart=True)
                    lost(slot, index, f"timed out after {timeout:g} s")
                    hand_out(slot)
