"""One supervisor for the batch's workers, local processes (``pool``) or Ray actors
(``rayrun``): the retry, clean-up and timeout rules, written once.

- Each time an item is handed to a worker is an *attempt*, with an id of its own. A worker's
  message counts only for the attempt that is running on that worker now: a result that
  arrives after its attempt was abandoned (its worker killed for a timeout) is dropped, and
  can neither free the slot of the retry nor stand in for its result.
- An item's timeout starts when its worker says that it has started the item, not when the
  item was handed over: a worker's start-up (imports, its GL context) is not the item's. A
  worker that has not started an item ``START_LIMIT_S`` after it was handed over is taken to
  hang in its start-up, and is replaced as a late one is.
- A worker that dies (a segfault in a loader or driver, SIGKILL) or runs an item past the
  timeout is killed and replaced; once it can no longer write, what its item left
  half-written is removed (``job.abandoned``), and the item is tried once more, then failed.
- Stopping, for any reason (Ctrl+C, SIGTERM raised as ``Stopped``, the caller closing the
  iterator), kills the busy workers and cleans up after their items, on either backend.
- The time the caller spends between results does not count against any item.
"""

from __future__ import annotations

import itertools
import math
import time
from collections import Counter, deque
from collections.abc import Callable, Generator, Hashable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

TRIES = 2  # an item whose worker crashed or hung is tried once more
#: Seconds a worker may take from an item's hand-over to its word that it has started it:
#: past this its start-up is taken to hang (a GL driver that never answers).
START_LIMIT_S = 120.0
#: Seconds the supervisor waits for a worker's word before it looks at the clocks again.
POLL_S = 0.2

Record = dict[str, Any]


@dataclass(frozen=True)
class Started:
    """A worker has begun the attempt ``attempt``."""

    worker: Hashable
    attempt: int


@dataclass(frozen=True)
class Finished:
    """A worker has ended the attempt ``attempt``, with the item's index record."""

    worker: Hashable
    attempt: int
    record: Record


@dataclass(frozen=True)
class Died:
    """A worker is gone (``why``: its exit code, or Ray's word); it can no longer write."""

    worker: Hashable
    why: str


Event = Started | Finished | Died


class Workers(Protocol):
    """A backend: the processes or actors the supervisor hands attempts to."""

    #: Items a worker serves before it is replaced (bounding a leak), or None.
    items_per_worker: int | None

    def start(self) -> Hashable:
        """Start a worker; its key."""

    def hand(self, worker: Hashable, attempt: int, item: Any) -> None:
        """Give ``worker`` (idle) the item ``item`` as attempt ``attempt``."""

    def events(self, wait: float) -> list[Event]:
        """What the workers said or did, waiting up to ``wait`` seconds for the first: a
        worker's messages come before its death."""

    def kill(self, worker: Hashable) -> None:
        """End ``worker`` now; return once it can no longer write a file or a message."""

    def retire(self, worker: Hashable) -> None:
        """End the idle ``worker`` once it has cleaned up after itself."""

    def close(self) -> None:
        """End every worker left."""


class Job(Protocol):
    """What the supervisor asks of the work (``job.Job``, ``many.ArraysJob``)."""

    def failed(self, item: Any, error: str) -> Record: ...

    def abandoned(self, item: Any) -> None: ...


@dataclass
class Attempt:
    id: int
    index: int
    worker: Hashable
    handed: float  # the clock when it was handed over
    started: float | None = None  # the clock when its worker said it began


def supervise(job: Job, items: Sequence[Any], workers: Workers, count: int,
              timeout: float | None, may_start: Callable[[int], bool] | None = None,
              clock: Callable[[], float] = time.monotonic
              ) -> Generator[tuple[int, Record], None, None]:
    """(index, record) of every item of ``items``, run on ``count`` workers of ``workers``,
    in the order they end. ``may_start(index)``: whether that item may be handed out yet
    (a caller that keeps results in order bounds what it holds). Closing the iterator early
    stops the workers."""
    run = _Run(job, items, workers, timeout, clock)
    try:
        run.idle.extend(workers.start() for _ in range(min(count, len(items))))
        while len(run.finished) < len(items):
            run.hand_out(may_start)
            for event in workers.events(run.wait_s()):
                yield from run.hear(event)
            yield from run.end_late_attempts()
    finally:
        run.stop()


class _Run:
    """The state of one ``supervise``: which attempt runs where, what is left, what ended."""

    def __init__(self, job: Job, items: Sequence[Any], workers: Workers,
                 timeout: float | None, clock: Callable[[], float]) -> None:
        self.job, self.items, self.workers = job, items, workers
        self.timeout, self.clock = timeout, clock
        self.pending: deque[int] = deque(range(len(items)))
        self.tries: Counter[int] = Counter()
        self.finished: set[int] = set()
        self.running: dict[int, Attempt] = {}  # by attempt id
        self.idle: list[Hashable] = []
        self.served: Counter[Hashable] = Counter()
        self._ids = itertools.count(1)

    def hand_out(self, may_start: Callable[[int], bool] | None) -> None:
        limit = self.workers.items_per_worker
        for i, worker in enumerate(self.idle):
            if limit is not None and self.served[worker] >= limit:
                self.workers.retire(worker)  # its items served: a fresh one for the next
                self.idle[i] = worker = self.workers.start()
        while self.idle and self.pending and (may_start is None or may_start(self.pending[0])):
            worker = self.idle.pop(0)
            attempt = Attempt(next(self._ids), self.pending.popleft(), worker, self.clock())
            self.running[attempt.id] = attempt
            self.workers.hand(worker, attempt.id, self.items[attempt.index])

    def _attempt_on(self, worker: Hashable, attempt_id: int | None = None) -> Attempt | None:
        """The attempt running on ``worker`` (and with the id ``attempt_id``, if given)."""
        for attempt in self.running.values():
            if attempt.worker == worker and attempt_id in (None, attempt.id):
                return attempt
        return None

    def hear(self, event: Event) -> Generator[tuple[int, Record], None, None]:
        if isinstance(event, Started):
            if (attempt := self._attempt_on(event.worker, event.attempt)) is not None:
                attempt.started = self.clock()
        elif isinstance(event, Finished):
            attempt = self._attempt_on(event.worker, event.attempt)
            if attempt is None:  # an abandoned attempt's word: its item is another's now
                return
            del self.running[attempt.id]
            self.idle.append(event.worker)
            self.served[event.worker] += 1
            yield from self._hand_over(attempt.index, event.record)
        else:
            lost = self._attempt_on(event.worker)
            if event.worker in self.idle:  # gone while idle: a fresh one in its place
                self.idle[self.idle.index(event.worker)] = self.workers.start()
            elif lost is not None:
                self.workers.kill(event.worker)  # reaped, and its messages no longer read
                yield from self._lose(lost, f"worker died ({event.why})")

    def _deadline(self, attempt: Attempt) -> float:
        if attempt.started is None:
            return attempt.handed + START_LIMIT_S
        return attempt.started + (math.inf if self.timeout is None else self.timeout)

    def wait_s(self) -> float:
        """How long to wait for the workers: until the first deadline, at most ``POLL_S``.
        A result read by then is the item's, however long it took to read."""
        first = min((self._deadline(a) for a in self.running.values()), default=math.inf)
        return max(0.0, min(POLL_S, first - self.clock()))

    def end_late_attempts(self) -> Generator[tuple[int, Record], None, None]:
        now = self.clock()
        for attempt in list(self.running.values()):
            if now < self._deadline(attempt):
                continue
            why = f"timed out after {self.timeout:g} s" if attempt.started is not None else \
                f"its worker did not start it in {START_LIMIT_S:g} s"
            self.workers.kill(attempt.worker)
            yield from self._lose(attempt, why)

    def _lose(self, attempt: Attempt, why: str) -> Generator[tuple[int, Record], None, None]:
        """``attempt``'s worker is dead (killed, or gone by itself): clean up after its item,
        start a worker in its place, and try the item again or fail it."""
        del self.running[attempt.id]
        self.job.abandoned(self.items[attempt.index])
        self.idle.append(self.workers.start())
        self.tries[attempt.index] += 1
        if self.tries[attempt.index] >= TRIES:
            yield from self._hand_over(attempt.index, {
                **self.job.failed(self.items[attempt.index], why), "worker": attempt.worker})
        else:
            self.pending.appendleft(attempt.index)

    def _hand_over(self, index: int, record: Record) -> Generator[tuple[int, Record], None, None]:
        if index in self.finished:
            return
        self.finished.add(index)
        paused = self.clock()
        yield index, record
        away = self.clock() - paused  # the caller's time, not the workers'
        for attempt in self.running.values():
            attempt.handed += away
            if attempt.started is not None:
                attempt.started += away

    def stop(self) -> None:
        """Kill the busy workers, end the others, and clean up after every item that was
        running (after the workers can no longer write)."""
        try:
            for attempt in self.running.values():
                self.workers.kill(attempt.worker)
        finally:
            self.workers.close()
            for attempt in self.running.values():
                self.job.abandoned(self.items[attempt.index])
