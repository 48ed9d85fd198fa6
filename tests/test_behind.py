"""``io.behind.overlapped``: results taken on a second thread, in order, errors from either
side raised to the caller, and nothing still running once it returns."""

from __future__ import annotations

import threading
import time

import pytest

from phongview.io.behind import overlapped


def test_results_are_taken_in_order_on_a_second_thread():
    taken: list[tuple[int, str]] = []
    overlapped(range(20), lambda x: x * x, lambda r: taken.append(
        (r, threading.current_thread().name)), ahead=2, name="taker")
    assert [r for r, _ in taken] == [x * x for x in range(20)]
    assert {name for _, name in taken} == {"taker"}


def test_a_failed_take_stops_the_making_and_is_raised():
    made: list[int] = []

    def take(r: int) -> None:
        if r == 3:
            raise OSError("disk full")

    def make(x: int) -> int:
        made.append(x)
        time.sleep(0.01)  # the taker sees 3 before many more are made
        return x

    with pytest.raises(OSError, match="disk full"):
        overlapped(range(1000), make, take, ahead=1)
    assert len(made) < 20


def test_a_failed_make_is_raised_after_every_take_has_ended():
    ended: list[int] = []

    def take(r: int) -> None:
        time.sleep(0.05)
        ended.append(r)

    def make(x: int) -> int:
        if x == 2:
            raise ValueError("bad view")
        return x

    with pytest.raises(ValueError, match="bad view"):
        overlapped(range(5), make, take, ahead=4)
    assert ended == [0, 1]  # both written before the error reached the caller


def test_a_failed_start_is_raised_and_nothing_is_taken():
    taken: list[int] = []

    def start() -> None:
        raise RuntimeError("no priority")

    with pytest.raises(RuntimeError, match="no priority"):
        overlapped(range(100), lambda x: x, taken.append, ahead=1, start=start)
    assert taken == []
