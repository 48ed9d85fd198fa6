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

from collections.abc import Callable, Sequence
from typing import Any

from phongview.app.batch import Item, Job, run_safely
from phongview.errors import PhongviewError


def run_ray(job: Job, items: Sequence[Item], address: str | None, actors: int,
            gpus_per_actor: float, on_result: Callable[[int, dict[str, Any]], None]) -> None:
    """Render ``items`` on ``actors`` Ray actors; ``on_result(index, record)`` for each."""
    try:
        import ray
        from ray.util import ActorPool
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

    @ray.remote(num_gpus=gpus_per_actor)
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

    pool = ActorPool([Renderer.remote(job)  # type: ignore[attr-defined]  # ray.remote adds it
                      for _ in range(max(1, actors))])
    for index, record in pool.map_unordered(lambda a, task: a.render.remote(*task),
                                            list(enumerate(items))):
        on_result(index, record)
