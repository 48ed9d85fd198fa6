"""The CLI's messages: one line each on stderr, ``phongview: error: ...`` for errors."""

from __future__ import annotations

import argparse
import logging

from phongview.report import SUCCESS, Stopped, say, signals_handled

__all__ = ["EXIT_ERROR", "SUCCESS", "Stopped", "print_error", "say", "setup_logging",
           "shortened", "signals_handled"]

log = logging.getLogger("phongview")

EXIT_ERROR = 1


class _StderrLines(logging.Handler):
    """Messages as one line each, ``phongview: warning: ...`` (or just the text for successes
    and progress), on the current stderr."""

    def emit(self, record: logging.LogRecord) -> None:
        text = record.getMessage()
        if record.levelno >= logging.WARNING:
            text = f"{record.levelname.lower()}: {text}"
        say(f"phongview: {text}")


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
