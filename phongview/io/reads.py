"""The files a load reads, and their identity: what a cached result (a batch item's outputs)
depends on beyond its own file, such as an OBJ's MTL and textures or a glTF's buffers.

The readers are many (the fast paths, trimesh's resolvers, Pillow), so the files are found
where every one of them passes: Python's ``open`` audit event. Only files in the model's own
folder are kept, which is where trimesh 5 confines a model's references; the modules that a
reader imports on the way are not the model's. A file that was asked for and is missing is
kept too, so that its appearing later counts as a change.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

_recording = threading.local()  # .paths: the list being filled on this thread, if any
_hooked = False


def _hook(event: str, args: tuple[object, ...]) -> None:
    if event != "open":
        return
    paths = getattr(_recording, "paths", None)
    if paths is not None and isinstance(args[0], str | bytes | os.PathLike):
        paths.append(os.fsdecode(args[0]))


@contextlib.contextmanager
def files_read(folder: Path) -> Iterator[list[Path]]:
    """The files under ``folder`` that the block opens on this thread (or tried to), each once,
    absolute, in the order first opened; filled in when the block ends."""
    global _hooked
    if not _hooked:  # an audit hook cannot be removed: one for the process, idle when unused
        sys.addaudithook(_hook)
        _hooked = True
    found: list[Path] = []
    outer = getattr(_recording, "paths", None)
    opened: list[str] = []
    _recording.paths = opened
    try:
        yield found
    finally:
        _recording.paths = outer
        if outer is not None:
            outer.extend(opened)
        root = folder.resolve()
        for name in dict.fromkeys(opened):
            path = Path(name).resolve()
            if path.is_relative_to(root) and path not in found:
                found.append(path)


FileIdentity = tuple[int, int] | None  # (size in bytes, modification time in ns); None: missing


def identity(path: Path) -> FileIdentity:
    """What tells a file's content apart without reading it: its size and modification time,
    None where it does not exist (or is not a file)."""
    try:
        stat = path.stat()
    except OSError:
        return None
    return (stat.st_size, stat.st_mtime_ns) if path.is_file() else None
