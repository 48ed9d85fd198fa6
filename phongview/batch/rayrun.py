"""``phongview batch --ray [ADDRESS]``: the batch's workers as Ray actors, one Renderer each,
under the same supervisor (and so the same retry, timeout and clean-up rules) as the pool.

Ray starts its workers by ``fork``, so nothing GL is made in this process before them and
moderngl is imported inside the actors only. With GPUs an actor asks for a fraction of one
(``gpus_per_actor``), so several renderers share a GPU, and makes its EGL context on the GPU
Ray gave it (``gl.devices`` maps CUDA ordinals to EGL devices). The outputs are the local
pool's, byte for byte: the same ``render_item`` writes them.

An actor is handed an item as soon as it exists, and says it has started that item when its
``ready`` call (queued before any item, after its renderer is made) has returned: an actor's
calls run in the order they were made, so that is when its first item begins.

On a cluster: ``ray start --head`` on one node and ``ray start --address HEAD:6379`` on the
others, then ``phongview batch ... --ray auto`` with OUT_DIR on a filesystem every node
mounts (or per-node folders gathered afterwards: each item's folder is complete on its own,
and index.jsonl names the worker that made it).
"""

from __future__ import annotations

import contextlib
import itertools
import os
import signal
import threading
import time
from collections.abc import Hashable, Iterator
from dataclasses import dataclass
from typing import Any

from phongview.batch.supervisor import Died, Event, Finished, Started
from phongview.errors import PhongviewError

#: Seconds a killed actor is given to be reported dead by Ray before its item's files are
#: cleaned up regardless (``ray.kill`` returns before the actor has ended).
KILL_WAIT_S = 10.0


def _ray() -> Any:
    try:
        import ray
    except ImportError:
        raise PhongviewError("--ray needs Ray: pip install 'phongview[ray]'") from None
    return ray


@contextlib.contextmanager
def _signal_handlers_kept() -> Iterator[None]:
    """Put back the handlers of SIGTERM, SIGINT and SIGHUP after the block: ``ray.init``
    replaces them with its own (SIGTERM: ``sys.exit(15)``, exit 1, and the core worker's
    report on stderr), where the caller's handler stops the batch and cleans up as the pool
    does."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    names = [name for name in ("SIGTERM", "SIGINT", "SIGHUP") if hasattr(signal, name)]
    kept = {name: signal.getsignal(getattr(signal, name)) for name in names}
    try:
        yield
    finally:
        for name, handler in kept.items():
            if handler is not None:
                signal.signal(getattr(signal, name), handler)


def _actor_class(ray: Any, gpus_per_actor: float) -> Any:
    @ray.remote(num_gpus=gpus_per_actor, max_restarts=0)
    class Renderer:  # an actor: its own process, its own GL context
        def __init__(self, job: Any) -> None:
            import os

            from phongview.batch.pool import keep_freed_memory, worker_threads

            gpus = ray.get_gpu_ids()
            if gpus:  # the GPU Ray assigned: its EGL device (gl.devices maps CUDA ordinals)
                os.environ["CUDA_VISIBLE_DEVICES"] = ",".join(str(g) for g in gpus)
            # An actor has one CPU: llvmpipe on its own thread, as a pool worker of one
            # (its BLAS threads were set when Ray's worker imported numpy: left as they are).
            os.environ["LP_NUM_THREADS"] = worker_threads(1)["LP_NUM_THREADS"]
            keep_freed_memory()
            self.job, self.renderer = job, job.create_renderer()
            self.pid = os.getpid()

        def ready(self) -> tuple[int, str]:
            """Returns once the renderer is made (the call is queued before any item): its
            process and node."""
            return self.pid, ray.get_runtime_context().get_node_id()

        def render(self, attempt: int, item: Any) -> tuple[int, dict[str, Any]]:
            from phongview.batch.job import run_safely

            record = run_safely(self.renderer, self.job, item)
            return attempt, {**record, "worker": f"ray:{self.pid}"}

    return Renderer


def _wait_until_gone(pid: int, limit_s: float) -> None:
    """Wait up to ``limit_s`` seconds for the process ``pid`` of this machine to have ended
    (gone, or a zombie its parent has not reaped yet)."""
    deadline = time.monotonic() + max(0.0, limit_s)
    while time.monotonic() < deadline:
        try:
            with open(f"/proc/{pid}/stat") as stat:
                if stat.read().rsplit(")", 1)[-1].split()[0] == "Z":
                    return
        except FileNotFoundError:
            return
        except OSError:  # no /proc (not Linux): the signal test, which a zombie passes
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                return
            except PermissionError:
                pass
        time.sleep(0.01)


@dataclass
class _Actor:
    handle: Any
    ready: Any  # the ref of its ready() call, None once it has returned
    process: tuple[int, str] | None = None  # (pid, node) that ready() returned
    attempt: int | None = None
    task: Any = None  # the ref of its render() call


class RayWorkers:
    """Ray actors as the supervisor's workers; a worker's key is ``ray:N``."""

    items_per_worker: int | None = None  # an actor is not retired: Ray owns its process

    def __init__(self, job: Any, address: str | None, actors: int,
                 gpus_per_actor: float) -> None:
        ray = self._ray = _ray()
        if not ray.is_initialized():
            options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
            if address in (None, "local"):
                options["num_cpus"] = actors
            else:
                options["address"] = address
            with _signal_handlers_kept():
                ray.init(**options)
        self.job = job
        # This machine's node, whose actors' processes can be watched here: none through
        # Ray's client (ray://), where this process runs on no node of the cluster.
        self._node = None if str(address).startswith("ray://") else \
            ray.get_runtime_context().get_node_id()
        self._class = _actor_class(ray, gpus_per_actor)
        self._actors: dict[str, _Actor] = {}
        self._names = (f"ray:{n}" for n in itertools.count(1))
        self._said: list[Event] = []  # events known before the next events() call

    def start(self) -> Hashable:
        name = next(self._names)
        handle = self._class.remote(self.job)
        self._actors[name] = _Actor(handle, handle.ready.remote())
        return name

    def hand(self, worker: Hashable, attempt: int, item: Any) -> None:
        actor = self._actors[str(worker)]
        actor.attempt, actor.task = attempt, actor.handle.render.remote(attempt, item)
        if actor.ready is None:  # running already: the item begins now
            self._said.append(Started(worker, attempt))

    def events(self, wait_s: float) -> list[Event]:
        out, self._said = self._said, []
        owner = {ref: name for name, a in self._actors.items()
                 for ref in (a.ready, a.task) if ref is not None}
        if not owner:
            return out
        done, _ = self._ray.wait(list(owner), num_returns=1, timeout=0 if out else wait_s)
        if done:  # and whatever else is done by now
            done, _ = self._ray.wait(list(owner), num_returns=len(owner), timeout=0)
        for ref in done:
            name = owner[ref]
            if name in self._actors:
                out.extend(self._heard(name, ref))
        return out

    def _heard(self, name: str, ref: Any) -> list[Event]:
        actor = self._actors[name]
        try:
            value = self._ray.get(ref)
        except self._ray.exceptions.RayActorError as exc:
            del self._actors[name]
            return [Died(name, type(exc).__name__)]
        if ref is actor.ready:
            actor.ready, actor.process = None, value
            return [] if actor.attempt is None else [Started(name, actor.attempt)]
        attempt, record = value
        actor.attempt = actor.task = None
        return [Finished(name, attempt, record)]

    def kill(self, worker: Hashable) -> None:
        actor = self._actors.pop(str(worker), None)
        if actor is None:
            return
        self._ray.kill(actor.handle, no_restart=True)
        # ray.kill returns at once; the actor's calls fail once it has ended, and only then
        # can its files be cleaned up without it writing after the clean-up.
        waiting = [ref for ref in (actor.ready, actor.task) if ref is not None] or [
            actor.handle.ready.remote()]
        start = time.monotonic()
        self._ray.wait(waiting, num_returns=len(waiting), timeout=KILL_WAIT_S)
        # Ray may fail the calls as soon as it has marked the actor dead, while its process
        # still runs for a moment: on this node, wait for the process itself (the SIGTERM
        # test once found a temporary file that an actor made after the clean-up).
        process = actor.process or self._process_said(actor)
        if process is not None and process[1] == self._node:
            _wait_until_gone(process[0], KILL_WAIT_S - (time.monotonic() - start))

    def _process_said(self, actor: _Actor) -> tuple[int, str] | None:
        """What the actor's ready() returned, where it did but was not read yet (an item
        handed at its start may be running); None where it never did (nothing ran)."""
        if actor.ready is None:
            return None
        try:
            return tuple(self._ray.get(actor.ready, timeout=0))
        except Exception:  # it failed with the actor, or is not done: no item began
            return None

    def retire(self, worker: Hashable) -> None:
        self.kill(worker)

    def close(self) -> None:
        for name in list(self._actors):
            self._ray.kill(self._actors.pop(name).handle, no_restart=True)
