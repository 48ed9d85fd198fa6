"""Atomic file output: a failure never leaves a partial or stale file behind."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import BinaryIO

from phongview.errors import PhongviewError


def write_atomic_with(path: Path, write: Callable[[BinaryIO], None]) -> None:
    """Call ``write(file)`` on a temporary file beside ``path``, then rename it into place."""
    with _beside(Path(path), ".tmp") as (fd, tmp):
        with os.fdopen(fd, "wb") as f:
            write(f)


def write_atomic_to(path: Path, write: Callable[[Path], None]) -> None:
    """Call ``write(temporary_path)``, then rename that file into place. The temporary
    name ends in ``path``'s suffix, for writers that take the format from it: Pillow, given
    a file object and a format, first imports its five common plugins (10 ms here), and
    given a name, only the one that name asks for."""
    path = Path(path)
    with _beside(path, f".tmp{path.suffix}") as (fd, tmp):
        os.close(fd)
        write(Path(tmp))


@contextlib.contextmanager
def _beside(path: Path, suffix: str) -> Iterator[tuple[int, str]]:
    """A new temporary file in ``path``'s folder (its descriptor and name), renamed over
    ``path`` when the block ends, and removed when it raises."""
    directory = path.parent if str(path.parent) else Path(".")
    if not directory.is_dir():
        raise PhongviewError(f"output directory does not exist: {directory}")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=directory)
    except OSError as exc:
        raise PhongviewError(f"cannot write to {directory}: {exc.strerror}") from None
    try:
        yield fd, tmp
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
