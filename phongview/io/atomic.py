"""Atomic file output: a failure never leaves a partial or stale file behind."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

from phongview.errors import PhongviewError

#: Every temporary file is ``.<name>.<random>.tmp`` (batch removes an abandoned item's).
TEMPORARY_SUFFIX = ".tmp"
_NAME_MAX = 255  # bytes: the usual limit of a file name


def _prefix(name: str) -> str:
    """``.<name>.``, cut so that the temporary name (8 random characters and the suffix
    after it) is no longer than the longest name the output itself may have."""
    room = _NAME_MAX - 2 - 8 - len(TEMPORARY_SUFFIX)
    return "." + os.fsencode(name)[:room].decode(errors="ignore") + "."


def write_atomic_with(path: Path, write: Callable[[BinaryIO], None]) -> None:
    """Call ``write(file)`` on a temporary file beside ``path``, then rename it into place."""
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    if not directory.is_dir():
        raise PhongviewError(f"output directory does not exist: {directory}")
    try:
        fd, tmp = tempfile.mkstemp(prefix=_prefix(path.name), suffix=TEMPORARY_SUFFIX,
                                   dir=directory)
    except OSError as exc:
        raise PhongviewError(f"cannot write to {directory}: {exc.strerror}") from None
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise PhongviewError(f"cannot write {path}: {exc.strerror or exc}") from None
        raise


def write_atomic(path: Path, data: bytes) -> None:
    def write(f: BinaryIO) -> None:
        f.write(data)

    write_atomic_with(path, write)
