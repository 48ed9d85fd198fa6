"""The CLI's messages: one line each on stderr, ``phongview: error: ...`` for errors."""

from __future__ import annotations

import argparse
import contextlib
import logging
import signal
import sys
import threading
from collections.abc import Callable, Iterable, Iterator
from typing import Any

log = logging.getLogger("phongview")

EXIT_ERROR = 1


#: A success line (the path written) is shown by default and hidden by --quiet: between
#: INFO (--verbose only) and WARNING.
SUCCESS = logging.INFO + 5


class _StderrLines(logging.Handler):
    """Messages as one line each, ``phongview: warning: ...`` (or just the text for successes
    and progress), on the current stderr."""

    def emit(self, record: logging.LogRecord) -> None:
        text = record.getMessage()
        if record.levelno >= logging.WARNING:
            text = f"{record.levelname.lower()}: {text}"
        say(f"phongview: {text}")


def say(line: str) -> None:
    """``line`` on stderr, or nowhere where stderr is closed (``2>&-``, or a pipe whose
    reader has gone, as with ``| head -1``): a message must not stop the work it is about
    (the render had ended at its first line, with no image)."""
    if sys.stderr is None:
        return
    with contextlib.suppress(OSError):
        print(line, file=sys.stderr)


def setup_logging(args: argparse.Namespace) -> None:
    logger = logging.getLogger("phongview")
    if not any(isinstance(h, _StderrLines) for h in logger.handlers):
        logger.addHandler(_StderrLines())
        logger.propagate = False
    quiet, verbose = getattr(args, "quiet", False), getattr(args, "verbose", False)
    logger.setLevel(logging.ERROR if quiet else logging.INFO if verbose else SUCCESS)


def print_error(exc: Exception) -> None:
    """``phongview: error: ...`` on one line, even where a file name holds a newline."""
    say(f"phongview: error: {' '.join(str(exc).splitlines())}")


def shortened(text: str, most: int = 120) -> str:
    """``text`` on one line of at most ``most`` characters (a 300-character name, a newline)."""
    text = " ".join(text.split())
    return text if len(text) <= most else f"{text[:most // 2]}...{text[-most // 2 + 3:]}"


class Stopped(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where Ctrl+C would be, so that the same clean-up runs: no
    partial clip, frame or image is left (``timeout``, ``kill`` and CI cancellation send
    SIGTERM)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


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
