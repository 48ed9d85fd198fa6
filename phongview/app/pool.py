"""The batch's worker pool: spawned processes, one item at a time each, watched.

A worker that dies (a segfault in a loader or driver, SIGKILL) or runs past ``timeout`` on an
item is killed and replaced; the item is tried once more, then reported failed. A worker is
retired after ``max_items`` items, which bounds what a leak can grow to.
"""

from __future__ import annotations

import multiprocessing as mp
import queue
import time
from collections import Counter, deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from phongview.app.batch import WorkerJob, _worker

TRIES = 2  # an item whose worker crashed or hung is tried once more
#: Items a worker renders before it is replaced, where the caller does not say.
TASKS_PER_WORKER = 200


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
                 max_items: int, timeout: float | None) -> Iterator[tuple[int, dict[str, Any]]]:
    """(index, record) of every item of ``items``, rendered on ``workers`` processes, in the
    order they end. Closing the iterator early stops the workers."""
    context = mp.get_context("spawn")  # a GL context must never cross a fork
    results = context.Queue()

    def start() -> _Slot:
        tasks = context.Queue()
        process = context.Process(target=_worker, args=(job, tasks, results, threads, max_items),
                                  daemon=True)
        process.start()
        return _Slot(process, tasks)

    pending, tries = deque(range(len(items))), Counter[int]()
    slots = [start() for _ in range(min(workers, len(items)))]
    finished: set[int] = set()

    def finish(index: int, record: dict[str, Any]) -> Iterator[tuple[int, dict[str, Any]]]:
        if index not in finished:
            finished.add(index)
            yield index, record

    try:
        while len(finished) < len(items):
            for i, slot in enumerate(slots):
                if slot.index is None and (slot.count >= max_items or not slot.process.is_alive()):
                    slot.process.join(timeout=5)
                    slots[i] = slot = start()  # retired or gone while idle: a fresh one
                if slot.index is None and pending:
                    slot.index, slot.started = pending.popleft(), time.monotonic()
                    slot.tasks.put((slot.index, items[slot.index]))
            try:
                index, record = results.get(timeout=0.2)
                for slot in slots:
                    if slot.index == index:
                        slot.index, slot.count = None, slot.count + 1
                yield from finish(index, record)
            except queue.Empty:
                pass
            for i, slot in enumerate(slots):
                if slot.index is None:
                    continue
                late = timeout is not None and time.monotonic() - slot.started > timeout
                if not late and slot.process.is_alive():
                    continue
                index = slot.index
                slot.process.kill()
                slot.process.join(timeout=5)
                tries[index] += 1
                why = f"timed out after {timeout:g} s" if late else (
                    f"worker died (exit code {slot.process.exitcode})")
                if tries[index] >= TRIES:
                    yield from finish(index, {**job.failed(items[index], why),
                                              "worker": slot.process.pid})
                else:
                    pending.appendleft(index)
                slots[i] = start()
    finally:
        for slot in slots:
            if slot.process.is_alive():
                slot.tasks.put(None)
        for slot in slots:
            slot.process.join(timeout=5)
            if slot.process.is_alive():
                slot.process.kill()
