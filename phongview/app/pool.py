"""The batch's worker pool: spawned processes, one item at a time each, watched.

A worker that dies (a segfault in a loader or driver, SIGKILL) or runs past ``timeout`` on an
item is killed and replaced; the item is tried once more, then reported failed. A worker is
retired after ``max_items`` items, which bounds what a leak can grow to.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import signal
import time
from collections import Counter, deque
from collections.abc import Callable, Generator, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from phongview.app.batch import WorkerJob, _worker

TRIES = 2  # an item whose worker crashed or hung is tried once more


def threads_per_worker(workers: int) -> int:
    """llvmpipe's threads for each of ``workers`` processes: workers x threads = the cores."""
    return max(1, (os.cpu_count() or 1) // workers)


#: Items a worker renders before it is replaced, where the caller does not say.
TASKS_PER_WORKER = 200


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


@dataclass
class _Slot:
    process: Any
    tasks: Any
    index: int | None = None
    started: float = 0.0
    count: int = 0


def run_pool(job: WorkerJob, items: Sequence[Any], workers: int, threads: int,
             max_items: int, timeout: float | None,
             on_result: Callable[[int, dict[str, Any]], None]) -> None:
    """Render every item of ``items`` on ``workers`` processes; ``on_result(index, record)``
    for each as it ends, in the order they end."""
    for index, record in pool_results(job, items, workers, threads, max_items, timeout):
        on_result(index, record)


def pool_results(job: WorkerJob, items: Sequence[Any], workers: int, threads: int,
                 max_items: int, timeout: float | None,
                 may_start: Callable[[int], bool] | None = None
                 ) -> Generator[tuple[int, dict[str, Any]], None, None]:
    """(index, record) of every item of ``items``, rendered on ``workers`` processes, in the
    order they end. ``may_start(index)``: whether that item may be handed out yet (a caller
    that keeps results in order bounds what it holds). The time the caller spends between
    results does not count against an item's ``timeout``. Closing the iterator early stops
    the workers."""
    context = mp.get_context("spawn")  # a GL context must never cross a fork
    results = context.Queue()

    def start() -> _Slot:
        tasks = context.Queue()
        process = context.Process(target=_worker, args=(job, tasks, results, threads, max_items),
                                  daemon=True)
        _start_deaf_to_ctrl_c(process)
        return _Slot(process, tasks)

    pending, tries = deque(range(len(items))), Counter[int]()
    slots: list[_Slot] = []
    finished: set[int] = set()

    def hand_out(index: int, record: dict[str, Any]) -> Iterator[tuple[int, dict[str, Any]]]:
        if index in finished:
            return
        finished.add(index)
        paused = time.monotonic()
        yield index, record
        away = time.monotonic() - paused  # the caller's time, not the workers'
        for slot in slots:
            slot.started += away

    try:
        slots.extend(start() for _ in range(min(workers, len(items))))
        while len(finished) < len(items):
            for i, slot in enumerate(slots):
                if slot.index is None and (slot.count >= max_items or not slot.process.is_alive()):
                    slot.process.join(timeout=5)
                    slots[i] = slot = start()  # retired or gone while idle: a fresh one
                if slot.index is None and pending and (may_start is None or
                                                       may_start(pending[0])):
                    slot.index, slot.started = pending.popleft(), time.monotonic()
                    slot.tasks.put((slot.index, items[slot.index]))
            arrived = _arrived(results)
            for index, _ in arrived:  # every result in first: its worker is not late, nor dead
                for slot in slots:
                    if slot.index == index:
                        slot.index, slot.count = None, slot.count + 1
            for index, record in arrived:
                yield from hand_out(index, record)
            for i, slot in enumerate(slots):
                if slot.index is None:
                    continue
                late = timeout is not None and time.monotonic() - slot.started > timeout
                if not late and slot.process.is_alive():
                    continue
                index = slot.index
                slot.process.kill()
                slot.process.join(timeout=5)
                job.abandoned(items[index])
                tries[index] += 1
                why = f"timed out after {timeout:g} s" if late else (
                    f"worker died (exit code {slot.process.exitcode})")
                slots[i] = start()
                if tries[index] >= TRIES:
                    yield from hand_out(index, {**job.failed(items[index], why),
                                                "worker": slot.process.pid})
                else:
                    pending.appendleft(index)
    finally:
        for slot in slots:
            if slot.process.is_alive():
                slot.tasks.put(None)
        for slot in slots:
            slot.process.join(timeout=5)
            if slot.process.is_alive():
                slot.process.kill()
                slot.process.join(timeout=5)
            if slot.index is not None:  # it ended inside an item: no half-written files
                job.abandoned(items[slot.index])


def _arrived(results: Any) -> list[tuple[int, dict[str, Any]]]:
    """The results waiting: the first awaited for up to 0.2 s, the rest as they are."""
    out: list[tuple[int, dict[str, Any]]] = []
    try:
        out.append(results.get(timeout=0.2))
        while True:
            out.append(results.get_nowait())
    except queue.Empty:
        return out
