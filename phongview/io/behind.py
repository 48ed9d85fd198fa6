"""Work made on the calling thread and taken on a second one, in order, so that the two
overlap: a clip's frames rendered while the previous ones are encoded (``gl.clips``), a batch
item's views rendered while the previous views' files are written (``batch.job``)."""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Iterable
from typing import TypeVar

Made = TypeVar("Made")
Input = TypeVar("Input")

_END = object()  # after the last result: the taking thread ends


def overlapped(inputs: Iterable[Input], make: Callable[[Input], Made],
               take: Callable[[Made], None], ahead: int,
               start: Callable[[], None] | None = None, name: str = "phongview-behind"
               ) -> None:
    """``make(x)`` for each of ``inputs`` on this thread, and ``take`` of each result on a
    second thread, in the inputs' order, with at most ``ahead`` results waiting: with the
    one being taken and the one just made, ``ahead + 2`` results are held at most (the
    memory a slow ``take`` can hold). ``start`` runs first on the second thread (its
    priority); if it fails, nothing is taken and its error is raised here.

    An error on either side stops both: no input is made after ``take`` has failed, and
    the first error is raised here. When this returns or raises, every ``take`` has ended:
    nothing is still being written."""
    waiting: queue.Queue[object] = queue.Queue(maxsize=max(1, ahead))
    failure: list[BaseException] = []

    def taking() -> None:
        if start is not None:
            try:
                start()
            except BaseException as exc:  # raised by the making thread; the queue drained
                failure.append(exc)
        while (result := waiting.get()) is not _END:
            if not failure:
                try:
                    take(result)  # type: ignore[arg-type]
                except BaseException as exc:  # raised by the making thread
                    failure.append(exc)

    thread = threading.Thread(target=taking, name=name, daemon=True)
    thread.start()
    try:
        for item in inputs:
            if failure:
                break
            waiting.put(make(item))
    finally:
        waiting.put(_END)
        thread.join()
    if failure:
        raise failure[0]
