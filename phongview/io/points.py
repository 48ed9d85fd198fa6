"""Point clouds and line sets as surfaces (``Surface.kind`` points or lines): a PLY, XYZ or
OBJ with vertices and no faces, an OBJ's ``l`` elements (which trimesh drops), and trimesh's
``Path3D``. Vertex colours are kept (sRGB, decoded to linear); points and segments with a
NaN or infinite coordinate are left out, and said."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from phongview.errors import MeshError
from phongview.geometry.mesh import Surface
from phongview.io import materials


def _placed(vertices: np.ndarray, world_from_model: np.ndarray) -> np.ndarray:
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    if np.array_equal(world_from_model, np.eye(4)):
        return vertices
    with np.errstate(over="ignore", invalid="ignore"):
        return np.asarray(vertices @ world_from_model[:3, :3].T + world_from_model[:3, 3])


def _look(colors: Any, count: int) -> materials.Look:
    """Vertex colours (N, 3 or 4: uint8, or floats 0..1, sRGB) or the defaults."""
    if colors is None:
        return materials.plain_look()
    array = np.asarray(colors)
    if array.ndim != 2 or len(array) != count or array.shape[1] not in (3, 4):
        return materials.plain_look()
    rgb8 = array[:, :3] if array.dtype.kind in "iu" else np.round(
        np.clip(array[:, :3], 0.0, 1.0) * 255.0)
    return materials.vertex_color_look(np.asarray(rgb8, dtype=np.uint8))


def cloud_surface(vertices: Any, colors: Any, normals: Any, world_from_model: np.ndarray,
                  path: Path, notes: list[str]) -> Surface:
    """A point cloud's surface; a one-line ``MeshError`` for a cloud with fewer than two
    finite points (nothing to size a point by, or to frame)."""
    positions = _placed(vertices, world_from_model)
    finite = np.all(np.isfinite(positions), axis=1)
    if not finite.any():
        raise MeshError(f"{path.name} holds a point cloud with no finite points (NaN or "
                        "infinite coordinates): nothing to render")
    if (~finite).any():
        notes.append(f"{path.name}: {int((~finite).sum())} points with NaN or infinite "
                     "coordinates left out")
    look = _look(colors, len(positions))
    keep = np.flatnonzero(finite)
    if len(np.unique(positions[keep], axis=0)) < 2:
        raise MeshError(f"{path.name} holds a point cloud of one point: nothing to size the "
                        "points by or to frame")
    given = normals is not None and np.shape(normals) == positions.shape
    point_normals = np.zeros_like(positions)
    if given:
        n = np.asarray(normals, dtype=np.float64) @ world_from_model[:3, :3].T
        length = np.linalg.norm(n, axis=1, keepdims=True)
        point_normals = np.where(length > 0, n / np.where(length > 0, length, 1.0), 0.0)
    return Surface(positions[keep], point_normals[keep], np.arange(len(keep)).reshape(-1, 1),
                   look.material, colors=None if look.colors is None else look.colors[keep],
                   kind="points", point_normals=bool(given))


def line_surface(vertices: Any, segments: np.ndarray, colors: Any,
                 world_from_model: np.ndarray, path: Path, notes: list[str]) -> Surface | None:
    """A line set's surface (segments (M, 2) into ``vertices``), None where none is finite."""
    positions = _placed(vertices, world_from_model)
    segments = np.asarray(segments, dtype=np.int64).reshape(-1, 2)
    finite = np.all(np.isfinite(positions), axis=1)
    keep = finite[segments].all(axis=1) & (segments[:, 0] != segments[:, 1])
    if (~keep).any():
        notes.append(f"{path.name}: {int((~keep).sum())} line segments with NaN or infinite "
                     "ends, or of no length, left out")
    if not keep.any():
        return None
    look = _look(colors, len(positions))
    return Surface(positions, np.zeros_like(positions), segments[keep].astype(np.uint32),
                   look.material, colors=look.colors, kind="lines")


_LINE = re.compile(rb"(?m)^[ \t]*(v|l)[ \t]+([^\r\n#]*)")


def obj_line_set(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """(vertices (N, 3), segments (M, 2)) of an OBJ's ``v`` and ``l`` statements (polylines
    as their consecutive segments; 1-based or negative indices, ``v/vt`` forms), or None."""
    try:
        data = path.read_bytes()
    except OSError:
        return None
    try:
        return _parse_line_set(data)
    except (ValueError, IndexError) as exc:
        raise MeshError(f"{path.name}: cannot read its 'v' and 'l' statements: {exc}") from None


def _parse_line_set(data: bytes) -> tuple[np.ndarray, np.ndarray] | None:
    vertices: list[list[float]] = []
    segments: list[tuple[int, int]] = []
    for kind, rest in _LINE.findall(data):
        fields = rest.split()
        if kind == b"v":
            if len(fields) < 3:
                raise ValueError(f"a vertex needs x y z, got {rest.decode(errors='replace')!r}")
            vertices.append([float(f) for f in fields[:3]])
            continue
        chain = []
        for f in fields:
            index = int(f.split(b"/")[0])
            chain.append(index - 1 if index > 0 else len(vertices) + index)
        segments += list(zip(chain[:-1], chain[1:], strict=True))
    if not segments:
        return None
    array = np.asarray(segments, dtype=np.int64)
    if array.min() < 0 or array.max() >= len(vertices):
        raise ValueError("a line ('l') refers to a vertex that does not exist")
    return np.asarray(vertices, dtype=np.float64), array


def path_line_set(path3d: Any) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, segments) of a trimesh ``Path3D``: each entity as its discrete polyline."""
    vertices, segments, start = [], [], 0
    for polyline in path3d.discrete:
        points = np.asarray(polyline, dtype=np.float64).reshape(-1, 3)
        vertices.append(points)
        k = np.arange(start, start + len(points) - 1)
        segments.append(np.stack([k, k + 1], axis=1))
        start += len(points)
    if not vertices:
        return np.zeros((0, 3)), np.zeros((0, 2), dtype=np.int64)
    return np.concatenate(vertices), np.concatenate(segments)
