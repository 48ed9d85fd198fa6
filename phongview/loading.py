"""Mesh files -> ``Mesh``: the only module that imports trimesh.

Every failure a file can cause becomes a one-line ``MeshError``. Geometry is composed into world
coordinates in float64 (node transforms, inverse-transpose normals, mirrored winding fixed).
"""

from __future__ import annotations

import logging
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from . import materials
from .errors import MeshError
from .mesh import Mesh, Surface
from .normals import (
    face_normals,
    flat_normals,
    gather,
    is_identity,
    normalize,
    smooth_normals,
)
from .scene import MeshSource

log = logging.getLogger("phongview")

#: Refuse files bigger than this before trimesh reads them into memory (bytes).
MAX_FILE_BYTES = 4 << 30


def _trimesh() -> Any:
    import trimesh  # imported here so that a Scene can be built without it

    logging.getLogger("trimesh").setLevel(logging.ERROR)
    return trimesh


def _read(path: Path) -> Any:
    trimesh = _trimesh()
    if not path.is_file():
        raise MeshError(f"mesh file not found: {path}")
    size = path.stat().st_size
    if size == 0:
        raise MeshError(f"mesh file is empty: {path}")
    if size > MAX_FILE_BYTES:
        raise MeshError(f"mesh file is {size / 2**30:.1f} GiB, over the "
                        f"{MAX_FILE_BYTES / 2**30:.0f} GiB limit: {path}")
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
    """Load ``source.path`` with its materials, textures and normals as ``source`` asks."""
    path = Path(source.path)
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
        surface = _surface(geometry, world_from_model, source, path, (mtl, wraps), notes)
        if surface is not None:
            surfaces.append(surface)
    if not surfaces:
        if any(n.endswith("NaN or infinite vertices") for n in notes):
            raise MeshError(f"{path.name}: no triangle has finite vertices (NaN or infinite "
                            "coordinates)")
        raise MeshError(f"{path.name} holds {_what(all_geometry)}: nothing to render")
    mesh = Mesh(tuple(surfaces), name=path.stem.split(".")[0] or path.name, warnings=tuple(notes))
    _check_extent(mesh, path)
    return mesh


def _check_extent(mesh: Mesh, path: Path) -> None:
    """Refuse meshes that would draw nothing visible: zero area, or bounds that overflow."""
    lo, hi = mesh.bounds
    with np.errstate(over="ignore", invalid="ignore"):
        extent = float(np.linalg.norm(hi - lo))
    if not np.isfinite(extent):
        raise MeshError(f"{path.name}: coordinates span more than floating point can hold")
    if extent == 0.0 or not any(_has_area(s.positions, s.indices) for s in mesh.surfaces):
        raise MeshError(f"{path.name}: all {mesh.triangle_count} triangles have zero area "
                        "(every vertex at one point or on one line)")


def _has_area(positions: np.ndarray, indices: np.ndarray) -> bool:
    """Whether any triangle has non-zero area (a cheap look at the first ones first)."""
    head = indices[:1024]
    if np.any(face_normals(positions, head) != 0):
        return True
    return bool(np.any(face_normals(positions, indices) != 0))


def _valid_faces(vertices: np.ndarray, faces: np.ndarray, name: str,
                 notes: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """(faces whose indices are in range and whose vertices are finite, their positions)."""
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    everything = np.arange(len(faces))
    if len(faces) == 0:
        return faces, everything
    if faces.min() < 0 or faces.max() >= len(vertices):
        bad = int((~np.all((faces >= 0) & (faces < len(vertices)), axis=1)).sum())
        raise MeshError(f"{name}: {bad} faces have vertex indices out of range "
                        f"(0..{len(vertices) - 1})")
    finite_vertex = np.isfinite(vertices).all(axis=1)
    if finite_vertex.all():  # the common case: no per-corner gather
        return faces, everything
    keep = np.all(finite_vertex[faces], axis=1)
    notes.append(f"{name}: skipped {int((~keep).sum())} faces with NaN or infinite vertices")
    return faces[keep], np.flatnonzero(keep)


def _surface(geometry: Any, world_from_model: np.ndarray, source: MeshSource, path: Path,
             file_materials: tuple[dict[str, Any], dict[str, str]],
             notes: list[str]) -> Surface | None:
    vertices = np.ascontiguousarray(geometry.vertices, dtype=np.float64)
    faces, kept = _valid_faces(vertices, geometry.faces, path.name, notes)
    if len(faces) == 0:
        return None
    look = materials.from_visual(geometry, path, *file_materials, notes)
    file_normals = _file_normals(geometry, world_from_model[:3, :3])
    uvs, colors = look.uvs, look.colors
    if look.face_colors is not None and len(look.face_colors) == len(kept):
        # One colour per face: unshare the vertices so each corner carries its face's colour.
        colors = np.repeat(look.face_colors[kept], 3, axis=0)
        corner = faces.ravel()
        vertices, faces = vertices[corner], np.arange(len(corner)).reshape(-1, 3)
        uvs = None if uvs is None else uvs[corner]
        file_normals = None if file_normals is None else file_normals[corner]
    linear = world_from_model[:3, :3]
    if np.array_equal(world_from_model, np.eye(4)):
        positions = vertices
    else:
        with np.errstate(over="ignore", invalid="ignore"):
            positions = vertices @ linear.T + world_from_model[:3, 3]
        if not np.all(np.isfinite(positions)):
            raise MeshError(f"{path.name}: vertex coordinates overflow after the node transform")
    if np.linalg.det(linear) < 0:
        faces = faces[:, ::-1]  # a mirroring transform flips the winding
    source_vertex, normals, indices = _normals(positions, faces, file_normals, source)

    def remap(a: np.ndarray | None) -> np.ndarray | None:
        if a is None or is_identity(source_vertex, len(positions)):
            return a
        return gather(a, source_vertex)

    return Surface(positions=remap(positions), normals=normals, indices=indices,
                   material=look.material, uvs=remap(uvs), colors=remap(colors),
                   texture=look.texture)


def _file_normals(geometry: Any, linear: np.ndarray) -> np.ndarray | None:
    """The file's own vertex normals in world space, or None where it has none."""
    cached = geometry._cache.cache.get("vertex_normals")
    if cached is None or np.shape(cached) != np.shape(geometry.vertices):
        return None
    # Normals transform by the inverse transpose; renormalised later.
    normal_from_model = np.linalg.inv(linear).T if np.linalg.det(linear) != 0 else linear
    return np.asarray(cached, dtype=np.float64) @ normal_from_model.T


def _normals(positions: np.ndarray, faces: np.ndarray, file_normals: np.ndarray | None,
             source: MeshSource) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if source.normals == "flat":
        return flat_normals(positions, faces)
    if source.normals == "auto" and file_normals is not None:
        length = np.linalg.norm(file_normals, axis=1)
        good = np.isfinite(length) & (length > 1e-20)
        if good[faces].all():
            return np.arange(len(positions)), normalize(file_normals), faces.astype(np.uint32)
        # Some stored normals are zero or NaN: recompute those, keep the rest.
        _, smooth, _ = smooth_normals(positions, faces)
        mixed = np.where(good[:, None], normalize(file_normals), smooth)
        return np.arange(len(positions)), mixed, faces.astype(np.uint32)
    return smooth_normals(positions, faces, source.crease_angle)
