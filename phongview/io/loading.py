"""Mesh files -> ``Mesh`` (through ``io.objects``, with trimesh, where the fast readers
do not serve).

Every failure a file can cause becomes a one-line ``MeshError``. Geometry is composed into world
coordinates in float64 (node transforms, inverse-transpose normals, mirrored winding fixed).
"""

from __future__ import annotations

import dataclasses
import logging
import re
import warnings
from collections import OrderedDict
from pathlib import Path
from typing import Any

import numpy as np

from phongview.errors import MeshError, first_line
from phongview.geometry.mesh import Mesh
from phongview.io import materials
from phongview.io.fastload import read_fast
from phongview.io.objects import (
    content_version,
    mesh_from_memory,
    mesh_from_trimesh,
    trimesh_module,
)
from phongview.io.surfaces import build_surface, finish_mesh
from phongview.io.unpack import check_unpacked_size, is_container, unpacked
from phongview.scene.data import MeshSource
from phongview.scene.file import COMPRESSED, MESH_SUFFIXES

log = logging.getLogger("phongview")

#: Refuse files bigger than this before trimesh reads them into memory (bytes).
MAX_FILE_BYTES = 4 << 30


def _check_file(path: Path) -> None:
    if path.is_dir():
        raise MeshError(f"{path} is a directory, not a mesh file")
    if not path.is_file():
        raise MeshError(f"{path} is not a regular file (a device or a pipe), not a mesh file"
                        if path.exists() else f"mesh file not found: {path}")
    size = path.stat().st_size
    if size == 0:
        raise MeshError(f"mesh file is empty: {path}")
    if path.suffix.lower() == ".toml":
        raise MeshError(f"{path.name} is a scene file, not a mesh: give it as --scene {path}")
    if size > MAX_FILE_BYTES:
        raise MeshError(f"mesh file is {size / 2**30:.1f} GiB, over the "
                        f"{MAX_FILE_BYTES / 2**30:.0f} GiB limit: {path}")
    if path.suffix.lower() == ".stl":
        _check_stl(path, size)
    if is_container(path) and not _one_packed_file(path):  # trimesh unpacks it in memory:
        check_unpacked_size(path, MAX_FILE_BYTES)  # every member counted, before it does


def _check_stl(path: Path, size: int) -> None:
    """An STL is binary (an 80-byte header, a face count, 50 bytes a face: the size says
    so) or ASCII (text that begins with ``solid``); anything else is not an STL, said so
    (4 KiB of random bytes had been "needs the module charset_normalizer", or "holds
    nothing")."""
    with open(path, "rb") as f:
        head = f.read(1024)
    count = int.from_bytes(head[80:84], "little") if len(head) >= 84 else -1
    if count >= 0 and size == 84 + 50 * count:
        return
    if head.lstrip().lower().startswith(b"solid") and b"\0" not in head:
        return
    binary = (f"binary, whose header counts {count:,} faces ({84 + 50 * count:,} bytes; the "
              f"file has {size:,})") if count >= 0 else "binary (shorter than its header)"
    raise MeshError(f"{path.name} is not a valid STL file: neither {binary} nor ASCII (it does "
                    "not begin with 'solid')")


#: What the ``[formats]`` extra installs, by import name (pyproject.toml).
FORMATS_MODULES = frozenset({"lxml", "networkx", "collada", "charset_normalizer"})


def _one_packed_file(path: Path) -> bool:
    """``model.obj.gz`` or ``model.obj.bz2``: one compressed mesh file, which phongview
    unpacks once for trimesh (an archive, ``.tar.gz`` or a ZIP container, trimesh opens
    itself, once ``check_unpacked_size`` has counted it)."""
    inner = Path(path.stem).suffix.lower()
    return path.suffix.lower() in COMPRESSED and bool(inner) and inner != ".tar"


def _read(path: Path) -> Any:
    trimesh = trimesh_module()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if _one_packed_file(path):
                import io  # unpacked once, bounded (trimesh refuses a bare .gz)

                return trimesh.load(io.BytesIO(unpacked(path, MAX_FILE_BYTES)),
                                    file_type=Path(path.stem).suffix.lstrip(".").lower(),
                                    resolver=trimesh.resolvers.FilePathResolver(str(path)),
                                    process=False)
            return trimesh.load(str(path), process=False)
    except MeshError:
        raise
    except MemoryError:
        raise MeshError(f"not enough memory to load {path.name}") from None
    except BaseException as exc:
        if isinstance(exc, KeyboardInterrupt):
            raise
        missing = _missing_module(exc) if isinstance(exc, ImportError) else None
        if missing:  # trimesh's optional readers
            extra = " (pip install 'phongview[formats]')" if missing.split(".")[0] in \
                FORMATS_MODULES else ""
            raise MeshError(f"reading {path.name} needs the module {missing}{extra}") from None
        text = str(exc).strip().splitlines()
        detail = text[0] if text else f"malformed data ({type(exc).__name__} in the reader)"
        if "allow_anywhere" in str(exc):  # trimesh's resolver refused a path: say it plainly
            detail = "it refers to a file outside its folder, which phongview does not read"
        elif isinstance(exc, IndexError) and (bad := re.search(
                r"index (-?\d+) is out of bounds for axis 0 with size (\d+)", str(exc))):
            detail = (f"a face refers to a vertex that is not there (index {bad.group(1)}, "
                      f"counting from 0, of {bad.group(2)} vertices)")
        elif isinstance(exc, FileNotFoundError) and exc.filename is None and len(
                exc.args) == 1 and isinstance(exc.args[0], str):  # trimesh's resolver's
            detail = (f"it is not a valid {path.suffix.lstrip('.')} file" if exc.args[0] ==
                      path.name else f"the file {exc.args[0]} it refers to is missing (its "
                      "path is relative to the model's folder)")
        ext = "".join(path.suffixes[-2:]) or path.name
        raise MeshError(f"cannot read {path.name} ({ext} file): {detail}") from None


def _missing_module(exc: ImportError) -> str | None:
    """The module an import failed for: its ``name``, or, where a reader re-raised it without
    one (trimesh's wrapped optional readers: "No module named 'networkx'"), from its text."""
    if exc.name:
        return exc.name
    found = re.search(r"No module named '([\w.]+)'|import of ([\w.]+) halted", str(exc))
    return (found.group(1) or found.group(2)) if found else None


def load_mesh(source: MeshSource) -> Mesh:
    """Load ``source.path`` with its materials, textures and normals as ``source`` asks.

    Common simple files (binary STL and PLY, plain OBJ) take a fast path that never imports
    trimesh; anything else, or anything the fast path is unsure of, goes through trimesh.
    """
    if source.data is not None:
        return mesh_from_memory(source)
    path = Path(source.path)
    _check_file(path)
    fast = read_fast(path)
    header_notes = materials.ply_texture_notes(path)  # trimesh would say nothing
    if fast is not None:
        fast_notes = [*header_notes, *fast.notes]
        fast_surfaces = [s for raw in fast.geometries if (s := build_surface(
            raw, np.eye(4), source, path, fast_notes)) is not None]
        return finish_mesh(fast_surfaces, path, fast_notes, "no triangles")
    loaded = _read(path)
    notes = list(header_notes)
    mtl = materials.read_mtl_overrides(path, notes)
    try:
        doc = materials.gltf_json(path)  # parsed once: wrap modes and missing images
        mesh = mesh_from_trimesh(loaded, source, path, mtl, materials.wrap_modes(doc, mtl),
                                 materials.missing_gltf_textures(path, doc), notes)
        if doc and not materials.gltf_blends(doc):  # all OPAQUE: vertex alpha is no opacity
            mesh = dataclasses.replace(mesh, surfaces=tuple(
                dataclasses.replace(s, alphas=None) for s in mesh.surfaces))
        return mesh
    except ValueError as exc:  # trimesh walking a malformed scene graph (a node cycle)
        if not _raised_in_a_library(exc):
            raise  # ours (SceneError among them): as it is
        raise MeshError(f"cannot read {path.name}: {first_line(exc)}") from None


def _raised_in_a_library(exc: BaseException) -> bool:
    """Whether ``exc`` was raised inside trimesh or networkx (a file they cannot walk), not
    in phongview's own code."""
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    module = str(tb.tb_frame.f_globals.get("__name__", "")) if tb is not None else ""
    return module.split(".")[0] in ("trimesh", "networkx")


#: Extensions searched for in folders. Archives (.zip, .tar.gz) only when named: they may
#: hold anything; a compressed mesh (rock.obj.bz2) says what it holds, and is found.
FOLDER_SUFFIXES = MESH_SUFFIXES - COMPRESSED - {".zip"}


def _in_a_folder_search(path: Path) -> bool:
    suffixes = [s.lower() for s in path.suffixes]
    if suffixes and suffixes[-1] in COMPRESSED:
        suffixes = suffixes[:-1]
    return bool(suffixes) and suffixes[-1] in FOLDER_SUFFIXES


def mesh_files_in(folder: Path) -> list[Path]:
    """The mesh files under ``folder``, recursively, sorted (``phongview batch``'s search)."""
    return sorted(p for p in Path(folder).rglob("*") if p.is_file() and _in_a_folder_search(p))


class LoadedMeshes:
    """Meshes loaded once while their file is unchanged: an LRU of ``size``, keyed by the
    file's identity (path, mtime, size) and the normals settings."""

    def __init__(self, size: int = 4) -> None:
        self.size = size
        self._meshes: OrderedDict[tuple[object, ...], Mesh] = OrderedDict()

    def get(self, source: MeshSource) -> Mesh:
        if source.data is not None:  # in memory: the object, as long as its content is
            return self._cached((id(source.data.obj), content_version(source.data),
                                 source.normals, source.crease_angle), source)
        path = Path(source.path)
        try:
            stat = path.stat()
        except OSError:
            return load_mesh(source)  # raises the one-line error
        return self._cached((str(path.resolve()), stat.st_mtime_ns, stat.st_size,
                             source.normals, source.crease_angle), source)

    def _cached(self, key: tuple[object, ...], source: MeshSource) -> Mesh:
        if key in self._meshes:
            self._meshes.move_to_end(key)
            return self._meshes[key]
        mesh = self._meshes[key] = load_mesh(source)
        while len(self._meshes) > self.size:
            self._meshes.popitem(last=False)
        return mesh
