"""How phongview speaks to a person and stops, for every front end: the success level of
its log, one line on stderr, and SIGTERM taken as an interrupt."""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterable, Iterator
from typing import Any, NoReturn

#: A success line (the path written) is shown by default and hidden by --quiet: between
#: INFO (--verbose only) and WARNING.
SUCCESS = logging.INFO + 5


def say(line: str) -> None:
    """``line`` on stderr, or nowhere where stderr is closed (``2>&-``, or a pipe whose
    reader has gone, as with ``| head -1``): a message must not stop the work it is about
    (the render had ended at its first line, with no image)."""
    if sys.stderr is None:
        return
    with contextlib.suppress(OSError):
        print(line, file=sys.stderr)


def end_now(code: int) -> NoReturn:
    """End the process at once with ``code``, without Python's teardown (the modules'
    and the GL driver's destructors): the log shut down and the standard streams flushed
    first, so nothing said is lost. For a process whose outputs are written and closed
    and whose threads and children have ended."""
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:  # None: closed when Python started (>&-)
            with contextlib.suppress(OSError, ValueError):  # a reader gone: nothing lost
                stream.flush()
    os._exit(code)


class Stopped(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where Ctrl+C would be, so that the same clean-up runs: no
    partial clip, frame or image is left (``timeout``, ``kill`` and CI cancellation send
    SIGTERM)."""

    #: The signal of the last ``Stopped`` raised in this process: a library that catches
    #: the exception and raises a plain KeyboardInterrupt in its place (Ray's ``ray.wait``
    #: does) must not turn a SIGTERM into a Ctrl+C.
    last: int | None = None

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum
        Stopped.last = signum

    @staticmethod
    def signal_of(exc: KeyboardInterrupt) -> int:
        """The signal that ``exc`` stands for: its own, the last ``Stopped``'s, else SIGINT."""
        return int(getattr(exc, "signum", None) or Stopped.last or signal.SIGINT)


@contextlib.contextmanager
def signals_handled(handler: Callable[[int, Any], None], names: Iterable[str]) -> Iterator[None]:
    """``handler`` for the signals ``names`` (those this platform has) while the block runs,
    the caller's handlers put back after it. Signals go to the main thread only: elsewhere
    nothing is installed."""
    previous: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        for name in names:
            if hasattr(signal, name):
                number = getattr(signal, name)
                previous[number] = signal.signal(number, handler)
    try:
        yield
    finally:
        for number, old in previous.items():
            signal.signal(number, old)
