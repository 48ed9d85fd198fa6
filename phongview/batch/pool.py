"""The batch's local workers: spawned processes, one item at a time each, for the supervisor.

Each worker is started with ``spawn`` (a GL context must never cross a fork) and talks to the
parent over a pipe of its own: a worker killed while it writes a message can break only that
pipe, which dies with it, where one queue shared by every worker could be left corrupt for
all of them (Python's multiprocessing documentation warns of exactly this). Each worker holds
one renderer for all its items (``job.create_renderer``) and says when it starts an item, so
that its start-up is not counted against the item's timeout.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing as mp
import os
import signal
from collections.abc import Callable, Generator, Hashable, Sequence
from multiprocessing.connection import Connection, wait
from typing import Any, Protocol

from phongview.batch.supervisor import Died, Event, Finished, Started, supervise
from phongview.report import end_now

#: Items a worker renders before it is replaced, where the caller does not say.
TASKS_PER_WORKER = 200
#: Seconds a worker is given to end by itself (its renderer released) before it is killed.
JOIN_S = 5.0


class WorkerJob(Protocol):
    """What a pool worker runs: ``job.Job`` (files) or ``many.ArraysJob`` (arrays back)."""

    def create_renderer(self) -> Any: ...

    def run(self, renderer: Any, item: Any) -> dict[str, Any]: ...

    def failed(self, item: Any, error: str) -> dict[str, Any]: ...

    def abandoned(self, item: Any) -> None: ...


def threads_per_worker(workers: int) -> int:
    """llvmpipe's threads for each of ``workers`` processes: workers x threads = the cores."""
    return max(1, (os.cpu_count() or 1) // workers)


def worker_threads(threads: int) -> dict[str, str]:
    """The environment a worker starts with, where the user's has not set these: ``threads``
    llvmpipe threads, and one BLAS thread; each library reads its variable when it loads, so
    they are set before the worker's interpreter starts.

    A worker of one thread rasterises on its own thread (``LP_NUM_THREADS=0``): handing each
    frame to one llvmpipe thread and waiting for it cost a two-worker batch 7% of its rate
    (medians of 7 interleaved runs). The BLAS calls here are small (4x4 matrices, Nx3
    products), so OpenBLAS's pools (numpy's and scipy's, a thread a core) only spun: 3.6% of
    a two-worker batch's CPU time."""
    wanted = {"LP_NUM_THREADS": str(threads if threads > 1 else 0),
              "OPENBLAS_NUM_THREADS": "1"}
    return {name: os.environ.get(name, value) for name, value in wanted.items()}


@contextlib.contextmanager
def _environment(values: dict[str, str]) -> Generator[None, None, None]:
    """``os.environ`` with ``values`` while a worker is started (a spawned process takes the
    parent's environment), as it was after."""
    before = {name: os.environ.get(name) for name in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for name, value in before.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


#: glibc's mallopt parameters, and the sizes a worker sets them to (``keep_freed_memory``):
#: 32 MiB is the largest mmap threshold glibc before 2.35 accepts on 64-bit systems.
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
KEPT_BLOCK, KEPT_FREE = 32 << 20, 128 << 20


def keep_freed_memory() -> None:
    """Keep freed blocks of up to ``KEPT_BLOCK`` bytes in the worker's heap, and up to
    ``KEPT_FREE`` bytes free at its top, instead of giving them back to the kernel. A worker
    allocates the same large buffers for every view (read-backs, AOV arrays, llvmpipe's
    bins): glibc mapped and unmapped each one, and the kernel zero-filled every page again,
    183,000-198,000 page faults in the bench's two-worker batch, 130,000-135,000 after
    (three runs each), and 1.05x its rate (medians of 7 interleaved runs). Freed blocks
    serve the next view's, so what is kept is at most the worker's own peak, and at most
    ``KEPT_FREE`` of it idle at the heap's top. glibc only; where the first setting is
    refused the second is not made (it alone would pin the mmap threshold at its 128 KiB
    start)."""
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError, TypeError):  # pragma: no cover - not glibc
        return
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    if mallopt(M_MMAP_THRESHOLD, KEPT_BLOCK) == 1:
        mallopt(M_TRIM_THRESHOLD, KEPT_FREE)


def _worker(job: WorkerJob, conn: Connection) -> None:
    """A worker process: one renderer, then (attempt, item) tasks until told to stop (None)
    or until the parent has gone (the pipe's end)."""
    from phongview.batch.job import run_safely

    keep_freed_memory()

    renderer = job.create_renderer()
    try:
        while True:
            try:
                task = conn.recv()
            except (EOFError, OSError):
                break
            if task is None:
                break
            attempt, item = task
            conn.send(("started", attempt, None))
            record = run_safely(renderer, job, item)
            conn.send(("finished", attempt, {**record, "worker": os.getpid()}))
    finally:
        renderer.release()
    # Its outputs are written and its results sent: ended without Python's teardown of
    # the modules it imported (trimesh, scipy) and of the GL driver, about 0.2 s that the
    # parent's join waited for. (A worker that fails ends as Python does, with its traceback.)
    end_now(0)


def _start_deaf_to_ctrl_c(process: Any) -> None:
    """Start a worker with SIGINT blocked, which it inherits through exec. Ctrl+C reaches
    the whole process group; the parent handles it and ends the workers, where each worker
    printed a KeyboardInterrupt traceback of its own. A Ctrl+C to the parent meanwhile
    waits, and arrives when the block is lifted."""
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - not POSIX
        process.start()
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        process.start()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


class ProcessWorkers:
    """Spawned worker processes, each with its own pipe; a worker's key is its pid."""

    def __init__(self, job: WorkerJob, threads: int, items_per_worker: int | None) -> None:
        self.job, self.threads = job, threads
        self.items_per_worker = items_per_worker
        self._context = mp.get_context("spawn")
        self._live: dict[int, tuple[Any, Connection]] = {}  # pid: (process, parent's end)
        self._retired: list[Any] = []

    def start(self) -> Hashable:
        ours, theirs = self._context.Pipe(duplex=True)
        process = self._context.Process(target=_worker, args=(self.job, theirs), daemon=True)
        with _environment(worker_threads(self.threads)):
            _start_deaf_to_ctrl_c(process)
        theirs.close()  # the child's end lives in the child: its death closes the pipe
        assert process.pid is not None  # started
        self._live[process.pid] = (process, ours)
        return process.pid

    def hand(self, worker: Hashable, attempt: int, item: Any) -> None:
        with contextlib.suppress(OSError):  # a worker gone: its death is heard next
            self._live[worker][1].send((attempt, item))  # type: ignore[index]

    def events(self, wait_s: float) -> list[Event]:
        self._retired = [p for p in self._retired if p.is_alive()]  # reaps those that ended
        by_handle: dict[Any, int] = {}
        for pid, (process, conn) in self._live.items():
            by_handle[conn] = by_handle[process.sentinel] = pid
        out: list[Event] = []
        dead: list[int] = []
        for ready in wait(list(by_handle), timeout=wait_s):
            pid = by_handle[ready]
            if pid in dead:
                continue
            process, conn = self._live[pid]
            if not self._read(pid, conn, out) or not process.is_alive():
                dead.append(pid)
        for pid in dead:
            process, _ = self._live[pid]
            process.join(JOIN_S)
            out.append(Died(pid, f"exit code {process.exitcode}"))
        return out

    @staticmethod
    def _read(pid: int, conn: Connection, out: list[Event]) -> bool:
        """Every message waiting on ``conn``; False where the pipe has ended (the worker
        died, perhaps in the middle of a message)."""
        kinds: dict[str, Callable[[int, Any], Event]] = {
            "started": lambda attempt, _: Started(pid, attempt),
            "finished": lambda attempt, record: Finished(pid, attempt, record)}
        try:
            while conn.poll():
                kind, attempt, payload = conn.recv()
                out.append(kinds[kind](attempt, payload))
        except Exception:  # EOF, or a message cut short, which unpickles to any error
            return False
        return True

    def kill(self, worker: Hashable) -> None:
        entry = self._live.pop(worker, None)  # type: ignore[call-overload]
        if entry is None:
            return
        process, conn = entry
        process.kill()
        process.join(JOIN_S)
        conn.close()

    def retire(self, worker: Hashable) -> None:
        process, conn = self._live.pop(worker)  # type: ignore[call-overload]
        with contextlib.suppress(OSError):
            conn.send(None)
        conn.close()
        self._retired.append(process)

    def close(self) -> None:
        for pid in list(self._live):
            _, conn = self._live[pid]
            with contextlib.suppress(OSError):
                conn.send(None)
        ending = [process for process, _ in self._live.values()] + self._retired
        for process in ending:
            process.join(JOIN_S)
            if process.is_alive():
                process.kill()
                process.join(JOIN_S)
        for _, conn in self._live.values():
            conn.close()
        self._live.clear()
        self._retired.clear()


def pool_results(job: WorkerJob, items: Sequence[Any], workers: int, threads: int,
                 max_items: int, timeout: float | None,
                 may_start: Callable[[int], bool] | None = None
                 ) -> Generator[tuple[int, dict[str, Any]], None, None]:
    """(index, record) of every item of ``items``, rendered on ``workers`` local processes,
    in the order they end (``supervise``'s rules)."""
    yield from supervise(job, items, ProcessWorkers(job, threads, max_items), workers, timeout,
                         may_start)
