"""The one bounded unpacker, for every compressed file and archive a mesh may come in: a
compressed mesh (``rock.obj.bz2``, ``.gz``), a tar (``scene.tar.gz``, ``.tar.bz2``) and the
ZIP containers (``.zip``, ``.3mf``, ``.zae``).

A 3 KB ZIP can hold gigabytes, and trimesh reads every member of an archive into memory, so
every member is unpacked here first, a chunk at a time, and the bytes counted against one
limit for the whole file, archives inside it included: past the limit the file is refused in
one line, before trimesh sees any of it. Nothing is written to disk.
"""

from __future__ import annotations

import bz2
import gzip
import io
import tarfile
import zipfile
from pathlib import Path
from typing import IO

from phongview.errors import MeshError, first_line

CHUNK = 1 << 20  # bytes unpacked at a time
#: ZIP containers: a ZIP archive by another name (3MF and ZAE hold XML and textures).
ZIP_SUFFIXES = frozenset({".zip", ".3mf", ".zae"})
STREAM_SUFFIXES = frozenset({".gz", ".bz2"})  # one compressed stream


def _open_stream(name: str, data: IO[bytes] | Path) -> IO[bytes]:
    """The unpacked bytes of the compressed stream ``data``, by the suffix of ``name``."""
    if Path(name).suffix.lower() == ".bz2":
        return bz2.open(data, "rb")
    return gzip.open(data, "rb")  # type: ignore[return-value]  # a GzipFile is IO[bytes]


def shown_size(count: int) -> str:
    """A byte count as a limit is said: in GiB from 1 GiB, else in MiB."""
    return f"{count / 2**30:g} GiB" if count >= 2**30 else f"{count / 2**20:g} MiB"


class _Budget:
    """The bytes ``path`` may unpack to, all its members and nested archives together."""

    def __init__(self, path: Path, limit: int) -> None:
        self.name, self.limit, self.used = path.name, limit, 0

    def take(self, count: int) -> None:
        self.used += count
        if self.used > self.limit:
            raise MeshError(f"{self.name} unpacks to over {shown_size(self.limit)}, the limit")


def _drain(stream: IO[bytes], budget: _Budget, keep: bool) -> bytes:
    """Read ``stream`` to its end, counting; its bytes if ``keep``."""
    chunks = []
    while chunk := stream.read(CHUNK):
        budget.take(len(chunk))
        if keep:
            chunks.append(chunk)
    return b"".join(chunks)


def _kind(name: str) -> str | None:
    """"zip", "tar" or "stream" for a container's name; None for anything else."""
    lower = name.lower()
    if lower.endswith((".tar.gz", ".tgz", ".tar.bz2", ".tar")):
        return "tar"
    suffix = Path(lower).suffix
    return "zip" if suffix in ZIP_SUFFIXES else "stream" if suffix in STREAM_SUFFIXES else None


def _check_members(name: str, data: IO[bytes], budget: _Budget) -> None:
    """Unpack every member of the container ``name`` (read from ``data``), and of the
    containers among them, counting every byte."""
    kind = _kind(name)
    if kind == "zip":
        with zipfile.ZipFile(data) as zipped:
            for info in zipped.infolist():
                if not info.is_dir():
                    with zipped.open(info) as member:
                        _check_member(info.filename, member, budget)
    elif kind == "tar":
        with tarfile.open(fileobj=data, mode="r:*") as tarred:
            for entry in tarred:
                extracted = tarred.extractfile(entry) if entry.isfile() else None
                if extracted is not None:
                    _check_member(entry.name, extracted, budget)
    elif kind == "stream":
        with _open_stream(name, data) as stream:
            _drain(stream, budget, keep=False)


def _check_member(name: str, member: IO[bytes], budget: _Budget) -> None:
    if _kind(name) is None:
        _drain(member, budget, keep=False)
    else:  # an archive in the archive: trimesh would unpack it too
        _check_members(name, io.BytesIO(_drain(member, budget, keep=True)), budget)


def check_unpacked_size(path: Path, limit: int) -> None:
    """Unpack every member of the container ``path`` (a ZIP container or a tar, or one
    compressed file), nested containers included, counting: ``MeshError`` where it unpacks
    to more than ``limit`` bytes in all, or cannot be unpacked."""
    try:
        with open(path, "rb") as data:
            _check_members(path.name, data, _Budget(path, limit))
    except MeshError:
        raise
    except (OSError, EOFError, ValueError, zipfile.BadZipFile, tarfile.TarError,
            NotImplementedError, RuntimeError) as exc:  # corrupt, encrypted, unknown method
        raise MeshError(f"cannot unpack {path.name}: {first_line(exc)}") from None


def unpacked(path: Path, limit: int) -> bytes:
    """The content of the one compressed file ``path`` (``.gz``, ``.bz2``), refused past
    ``limit`` bytes while it unpacks."""
    try:
        with _open_stream(path.name, path) as stream:
            return _drain(stream, _Budget(path, limit), keep=True)
    except MeshError:
        raise
    except (OSError, EOFError, ValueError) as exc:
        raise MeshError(f"cannot unpack {path.name}: {first_line(exc)}") from None


def is_container(path: Path) -> bool:
    """Whether ``path`` is a compressed file or an archive, by its name."""
    return _kind(path.name) is not None
