"""The batch's one supervisor: attempts with ids, a pipe per worker, timeouts counted from an
item's start, clean-up on every way out. Stub jobs and a scripted backend, no GL."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from helpers import NoRenderer

from phongview.batch.pool import pool_results
from phongview.batch.supervisor import Died, Finished, Started, supervise


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


@dataclass
class ScriptedWorkers:
    """A backend whose workers do what ``script`` says: on each ``events`` call, the next
    list of events (each a function of what was handed out), and the clock moved on."""

    clock: Clock
    script: list
    items_per_worker: int | None = None
    started: list = field(default_factory=list)
    handed: list = field(default_factory=list)  # (worker, attempt, item)
    killed: list = field(default_factory=list)
    closed: bool = False

    def start(self):
        self.started.append(f"w{len(self.started) + 1}")
        return self.started[-1]

    def hand(self, worker, attempt, item):
        self.handed.append((worker, attempt, item))

    def events(self, wait):
        self.clock.now += 0.5
        step = self.script.pop(0) if self.script else []
        return [make(self) for make in step]

    def kill(self, worker):
        self.killed.append(worker)

    def retire(self, worker):
        self.killed.append(worker)

    def close(self):
        self.closed = True


@dataclass
class StubJob:
    abandoned_items: list = field(default_factory=list)

    def failed(self, item, error):
        return {"status": "error", "error": error, "item": item}

    def abandoned(self, item):
        self.abandoned_items.append(item)


def test_a_result_that_arrives_after_its_attempt_was_abandoned_is_dropped():
    """Item a's first attempt starts and runs past the 1 s timeout: its worker is killed and
    a second attempt goes to a new worker. The first attempt's result then arrives (a late
    word from the killed worker), before the second's: it is dropped, frees nothing, and the
    item's result is the second attempt's."""
    clock = Clock()
    workers = ScriptedWorkers(clock, [
        [lambda w: Started("w1", 1)],                      # t=0.5
        [],                                                # t=1.0
        [],                                                # t=1.5: 1 s past its start: late
        [lambda w: Started("w2", 2),                       # t=2.0: the retry starts on w2
         lambda w: Finished("w1", 1, {"status": "ok", "from": "stale"})],
        [lambda w: Finished("w2", 2, {"status": "ok", "from": "retry"})],
    ])
    job = StubJob()
    results = list(supervise(job, ["a"], workers, 1, timeout=0.9, clock=clock))
    assert results == [(0, {"status": "ok", "from": "retry"})]
    assert workers.killed == ["w1"] and job.abandoned_items == ["a"]
    assert [(w, a) for w, a, _ in workers.handed] == [("w1", 1), ("w2", 2)]


def test_a_stale_result_frees_no_slot_and_starts_no_clock():
    """Two items on one worker at a time: the stale result of a's killed attempt must not
    mark w2 idle (it would hand b to a busy worker) nor end a's retry."""
    clock = Clock()
    workers = ScriptedWorkers(clock, [
        [lambda w: Started("w1", 1)],
        [], [],                                            # a late on w1 at t=1.5
        [lambda w: Finished("w1", 1, {"status": "ok", "from": "stale"})],
        [lambda w: Started("w2", 2)],
        [lambda w: Finished("w2", 2, {"status": "ok", "from": "a"})],
        [lambda w: Started("w2", 3)],
        [lambda w: Finished("w2", 3, {"status": "ok", "from": "b"})],
    ])
    results = list(supervise(StubJob(), ["a", "b"], workers, 1, timeout=0.9, clock=clock))
    assert results == [(0, {"status": "ok", "from": "a"}), (1, {"status": "ok", "from": "b"})]
    # b was handed out only once w2 had finished a's retry
    assert [(w, a, item) for w, a, item in workers.handed] == [
        ("w1", 1, "a"), ("w2", 2, "a"), ("w2", 3, "b")]


def test_the_timeout_counts_from_the_workers_start_not_the_hand_out():
    """A worker that takes 5 s to start (its renderer) is not late on a 1 s timeout."""
    clock = Clock()
    script = [[] for _ in range(10)] + [[lambda w: Started("w1", 1)], [],
                                        [lambda w: Finished("w1", 1, {"status": "ok"})]]
    workers = ScriptedWorkers(clock, script)
    results = list(supervise(StubJob(), ["a"], workers, 1, timeout=1.0, clock=clock))
    assert results == [(0, {"status": "ok"})] and workers.killed == []


def test_a_worker_that_dies_is_replaced_and_its_item_tried_once_more_then_failed():
    clock = Clock()
    workers = ScriptedWorkers(clock, [
        [lambda w: Started("w1", 1), lambda w: Died("w1", "exit code -9")],
        [lambda w: Started("w2", 2), lambda w: Died("w2", "exit code -9")],
    ])
    job = StubJob()
    results = list(supervise(job, ["a"], workers, 1, timeout=None, clock=clock))
    assert len(results) == 1 and results[0][1]["status"] == "error"
    assert "worker died (exit code -9)" in results[0][1]["error"]
    assert job.abandoned_items == ["a", "a"] and workers.started[:2] == ["w1", "w2"]


def test_stopping_early_kills_the_busy_workers_then_cleans_up_their_items():
    clock = Clock()
    workers = ScriptedWorkers(clock, [
        [lambda w: Started("w1", 1), lambda w: Started("w2", 2),
         lambda w: Finished("w1", 1, {"status": "ok"})],
        [],
    ])
    job = StubJob()
    results = supervise(job, ["a", "b", "c"], workers, 2, timeout=None, clock=clock)
    assert next(results) == (0, {"status": "ok"})
    results.close()  # as Ctrl+C or SIGTERM does, raised in the caller
    assert workers.killed == ["w2"]  # b's; w1 is idle, and ended by close()
    assert job.abandoned_items == ["b"] and workers.closed


# -- real processes, stub jobs (importable by a spawned worker: this module is) ---------------

@dataclass(frozen=True)
class SlowStartJob:
    """A worker that takes ``start_s`` to make its renderer, then ``item_s`` an item."""

    start_s: float
    item_s: float

    def create_renderer(self):
        time.sleep(self.start_s)
        return NoRenderer()

    def run(self, renderer, item):
        time.sleep(self.item_s)
        return {"status": "ok", "item": item}

    def failed(self, item, error):
        return {"status": "error", "error": error}

    def abandoned(self, item):
        pass


def test_a_slow_starting_worker_is_not_timed_out_on_its_items():
    """3 s to start, 0.1 s an item, a timeout of 1 s: every item is done, by one worker."""
    job = SlowStartJob(3.0, 0.1)
    records = [r for _, r in pool_results(job, list(range(4)), 1, 1, 100, 1.0)]
    assert [r["status"] for r in records] == ["ok"] * 4, records
    assert len({r["worker"] for r in records}) == 1


@dataclass(frozen=True)
class KilledWhileSendingJob:
    """Item "big" returns a 64 MiB record; the first time, its worker writes half of that
    message into its pipe and is SIGKILLed there (the worker's pipe writer is replaced, in
    the worker only, by one that does so). The other items are small."""

    marker: Path

    def create_renderer(self):
        return NoRenderer()

    def run(self, renderer, item):
        if item != "big":
            return {"status": "ok", "item": item}
        if not self.marker.exists():
            self.marker.write_text("killed once")
            import signal
            from multiprocessing import connection

            def half_then_killed(conn, buf, write=os.write):
                write(conn._handle, bytes(buf[:len(buf) // 2]))
                os.kill(os.getpid(), signal.SIGKILL)

            connection.Connection._send = half_then_killed
        return {"status": "ok", "item": item, "payload": b"x" * (64 << 20)}

    def failed(self, item, error):
        return {"status": "error", "error": error, "item": item}

    def abandoned(self, item):
        pass


def test_a_worker_killed_while_it_sends_a_result_breaks_nothing_else(tmp_path):
    """The half-sent record dies with its worker's pipe: the item is tried again and comes
    back whole, and the other worker's results, on their own pipes, all arrive."""
    job = KilledWhileSendingJob(tmp_path / "marker")
    items = ["big", *(f"small{i}" for i in range(8))]
    records = dict(pool_results(job, items, 2, 1, 100, None))
    assert (tmp_path / "marker").exists()  # the kill happened
    assert sorted(records) == list(range(len(items)))
    assert all(r["status"] == "ok" for r in records.values()), [
        r.get("error") for r in records.values()]
    assert len(records[0]["payload"]) == 64 << 20
    assert [records[i]["item"] for i in range(1, len(items))] == items[1:]


def test_a_hung_start_up_is_ended_by_the_start_limit(monkeypatch):
    """A worker that never says it has started its item is replaced after START_LIMIT_S."""
    from phongview.batch import supervisor

    monkeypatch.setattr(supervisor, "START_LIMIT_S", 1.0)
    job = SlowStartJob(30.0, 0.0)
    start = time.monotonic()
    records = [r for _, r in pool_results(job, ["a"], 1, 1, 100, None)]
    assert time.monotonic() - start < 15
    assert records[0]["status"] == "error" and "did not start it in 1 s" in records[0]["error"]


@pytest.mark.parametrize("limit", [1, 2])
def test_a_worker_is_retired_after_its_items(limit):
    job = SlowStartJob(0.0, 0.0)
    records = [r for _, r in pool_results(job, list(range(4)), 1, 1, limit, None)]
    assert [r["status"] for r in records] == ["ok"] * 4
    assert len({r["worker"] for r in records}) == 4 // limit
