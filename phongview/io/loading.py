"""Mesh files -> ``Mesh``: the only module that imports trimesh.

Every failure a file can cause becomes a one-line ``MeshError``. Geometry is composed into world
coordinates in float64 (node transforms, inverse-transpose normals, mirrored winding fixed).
"""

from __future__ import annotations

import logging
import warnings
from collections import OrderedDict
from pathlib import Path
from typing import Any

import numpy as np

from phongview.errors import MeshError
from phongview.geometry.mesh import Mesh
from phongview.io import materials
from phongview.io.fastload import read_fast
from phongview.io.surfaces import RawGeometry, build_surface, finish_mesh
from phongview.scene.data import MeshSource

log = logging.getLogger("phongview")

#: Refuse files bigger than this before trimesh reads them into memory (bytes).
MAX_FILE_BYTES = 4 << 30


def _trimesh() -> Any:
    import trimesh  # imported here so that a Scene can be built without it

    logging.getLogger("trimesh").setLevel(logging.ERROR)
    return trimesh


def _check_file(path: Path) -> None:
    if path.is_dir():
        raise MeshError(f"{path} is a directory, not a mesh file")
    if not path.is_file():
        raise MeshError(f"mesh file not found: {path}")
    size = path.stat().st_size
    if size == 0:
        raise MeshError(f"mesh file is empty: {path}")
    if size > MAX_FILE_BYTES:
        raise MeshError(f"mesh file is {size / 2**30:.1f} GiB, over the "
                        f"{MAX_FILE_BYTES / 2**30:.0f} GiB limit: {path}")


def _read(path: Path) -> Any:
    trimesh = _trimesh()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return trimesh.load(str(path), process=False)
    except MeshError:
        raise
    except MemoryError:
        raise MeshError(f"not enough memory to load {path.name}") from None
    except BaseException as exc:
        if isinstance(exc, KeyboardInterrupt):
            raise
        text = str(exc).strip().splitlines()
        detail = text[0] if text else type(exc).__name__
        ext = "".join(path.suffixes[-2:]) or path.name
        raise MeshError(f"cannot read {path.name} ({ext} file): {detail}") from None


def _instances(loaded: Any) -> list[tuple[np.ndarray, Any]]:
    """(world_from_model (4, 4) float64, geometry) for every drawn node of a file."""
    trimesh = _trimesh()
    if isinstance(loaded, trimesh.Scene):
        out = []
        for node in loaded.graph.nodes_geometry:
            transform, geometry_name = loaded.graph[node]
            geometry = loaded.geometry.get(geometry_name)
            if geometry is not None:
                out.append((np.asarray(transform, dtype=np.float64), geometry))
        return out
    return [(np.eye(4), loaded)]


def _what(geometries: list[Any]) -> str:
    names = {type(g).__name__ for g in geometries}
    if not names:
        return "nothing"
    if names <= {"PointCloud"}:
        return "only points (a point cloud)"
    if names & {"Path2D", "Path3D"}:
        return "only lines or 2D paths"
    return "no triangles"


def load_mesh(source: MeshSource) -> Mesh:
    """Load ``source.path`` with its materials, textures and normals as ``source`` asks.

    Common simple files (binary STL and PLY, plain OBJ) take a fast path that never imports
    trimesh; anything else, or anything the fast path is unsure of, goes through trimesh.
    """
    path = Path(source.path)
    _check_file(path)
    fast = read_fast(path)
    if fast is not None:
        fast_notes = list(fast.notes)
        fast_surfaces = [s for raw in fast.geometries if (s := build_surface(
            raw, np.eye(4), source, path, fast_notes)) is not None]
        return finish_mesh(fast_surfaces, path, fast_notes, "no triangles")
    loaded = _read(path)
    trimesh = _trimesh()
    notes: list[str] = []
    mtl = materials.read_mtl_overrides(path)
    wraps = materials.wrap_modes(path, mtl)
    surfaces = []
    all_geometry = []
    for world_from_model, geometry in _instances(loaded):
        all_geometry.append(geometry)
        if not isinstance(geometry, trimesh.Trimesh) or len(geometry.faces) == 0:
            continue
        raw = RawGeometry(geometry.vertices, geometry.faces, _stored_normals(geometry),
                          materials.from_visual(geometry, path, mtl, wraps, notes))
        surface = build_surface(raw, world_from_model, source, path, notes)
        if surface is not None:
            surfaces.append(surface)
    return finish_mesh(surfaces, path, notes, _what(all_geometry))


def _stored_normals(geometry: Any) -> np.ndarray | None:
    """The vertex normals trimesh read from the file (not ones it would compute)."""
    normals = geometry._cache.cache.get("vertex_normals")
    return None if normals is None else np.asarray(normals)


class LoadedMeshes:
    """Meshes loaded once while their file is unchanged: an LRU of ``size``, keyed by the
    file's identity (path, mtime, size) and the normals settings."""

    def __init__(self, size: int = 4) -> None:
        self.size = size
        self._meshes: OrderedDict[tuple[object, ...], Mesh] = OrderedDict()

    def get(self, source: MeshSource) -> Mesh:
        path = Path(source.path)
        try:
            stat = path.stat()
        except OSError:
            return load_mesh(source)  # raises the one-line error
        key = (str(path.resolve()), stat.st_mtime_ns, stat.st_size, source.normals,
               source.crease_angle)
        if key in self._meshes:
            self._meshes.move_to_end(key)
            return self._meshes[key]
        mesh = self._meshes[key] = load_mesh(source)
        while len(self._meshes) > self.size:
            self._meshes.popitem(last=False)
        return mesh
