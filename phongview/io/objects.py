"""Meshes held in Python -> ``Mesh``: trimesh objects (loaded from files or made in Python)
and (vertices, faces) arrays, through the same surface building as files, so they get the
same normals and defaults. The only module that imports trimesh.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np

from phongview.errors import MeshError
from phongview.geometry.mesh import Mesh, Texture
from phongview.io import materials
from phongview.io.points import cloud_surface, line_surface, obj_line_set, path_line_set
from phongview.io.surfaces import RawGeometry, build_surface, finish_mesh
from phongview.scene.data import InMemoryMesh, Material, MeshSource


def trimesh_module() -> Any:
    import trimesh  # imported here so that a Scene can be built without it

    logging.getLogger("trimesh").setLevel(logging.ERROR)
    return trimesh


def _instances(loaded: Any) -> list[tuple[np.ndarray, Any]]:
    """(world_from_model (4, 4) float64, geometry) for every drawn node of a file."""
    trimesh = trimesh_module()
    if isinstance(loaded, trimesh.Scene):
        out = []
        for node in loaded.graph.nodes_geometry:
            transform, geometry_name = loaded.graph[node]
            geometry = loaded.geometry.get(geometry_name)
            if geometry is not None:
                out.append((np.asarray(transform, dtype=np.float64), geometry))
        return out
    return [(np.eye(4), loaded)]


def _what(geometries: list[Any], path: Path) -> str:
    """What a file without triangles holds, in words."""
    names = {type(g).__name__ for g in geometries}
    if not names:
        return "nothing"
    if names <= {"PointCloud"} and _has_obj_lines(path):  # trimesh drops an OBJ's lines
        return "only lines (the OBJ's 'l' elements)"
    if names <= {"PointCloud"}:
        return "only points (a point cloud)"
    if names & {"Path2D", "Path3D"}:
        return "only lines or 2D paths"
    return "no triangles"


def _has_obj_lines(path: Path) -> bool:
    """Whether ``path`` is an OBJ with line elements (``l`` statements)."""
    import re

    if path.suffix.lower() != ".obj":
        return False
    try:
        return re.search(rb"(?m)^[ \t]*l[ \t]", path.read_bytes()) is not None
    except OSError:
        return False


def mesh_from_trimesh(loaded: Any, source: MeshSource, path: Path,
                      mtl: dict[str, dict[str, Any]] | None = None,
                      wraps: dict[str, tuple[str, str]] | None = None,
                      missing: dict[str, dict[str, str]] | None = None,
                      notes: list[str] | None = None) -> Mesh:
    """A ``Mesh`` from what trimesh loaded (a Trimesh or a Scene, from a file or made in
    Python), with its materials: the one conversion every trimesh object goes through.
    ``notes``: the loader's warnings so far (a missing MTL library)."""
    trimesh = trimesh_module()
    mtl, wraps, missing = mtl or {}, wraps or {}, missing or {}
    notes = list(notes or [])
    surfaces = []
    all_geometry = []
    for world_from_model, geometry in _instances(loaded):
        all_geometry.append(geometry)
        if not isinstance(geometry, trimesh.Trimesh) or len(geometry.faces) == 0:
            other = _points_or_lines(geometry, world_from_model, path, notes)
            if other is not None:
                surfaces.append(other)
            continue
        raw = RawGeometry(geometry.vertices, geometry.faces, _stored_normals(geometry),
                          materials.from_visual(geometry, path, mtl, wraps, notes,
                                                missing))
        surface = build_surface(raw, world_from_model, source, path, notes)
        if surface is not None:
            surfaces.append(surface)
    return finish_mesh(surfaces, path, notes, _what(all_geometry, path))


def _points_or_lines(geometry: Any, world_from_model: np.ndarray, path: Path,
                     notes: list[str]) -> Any:
    """A point cloud's or line set's surface (``io.points``), or None for anything else."""
    trimesh = trimesh_module()
    if isinstance(geometry, (trimesh.PointCloud, trimesh.Trimesh)):
        shape = np.shape(geometry.vertices)
        if len(shape) != 2 or shape[0] == 0 or shape[1] != 3:
            return None  # nothing, or not 3D points: the file "holds no triangles"
        lines = obj_line_set(path) if _has_obj_lines(path) else None
        if lines is not None:  # trimesh read an OBJ's 'l' elements as bare vertices
            return line_surface(*lines, None, world_from_model, path, notes)
        colors = getattr(geometry, "colors", None)
        if colors is None or not len(colors):
            colors = getattr(geometry.visual, "vertex_colors", None) if hasattr(
                geometry, "visual") else None
        return cloud_surface(geometry.vertices, colors, _ply_normals(geometry),
                             world_from_model, path, notes)
    if isinstance(geometry, trimesh.path.Path3D):
        vertices, segments = path_line_set(geometry)
        return line_surface(vertices, segments, None, world_from_model, path, notes)
    return None


def _ply_normals(geometry: Any) -> np.ndarray | None:
    """A PLY point cloud's per-vertex normals (nx, ny, nz), which trimesh reads but does not
    keep on a PointCloud."""
    raw: Any = getattr(geometry, "metadata", {}).get("_ply_raw")
    try:
        data = raw["vertex"]["data"]
        normals = np.stack([np.ravel(data[k]) for k in ("nx", "ny", "nz")], axis=1).astype(
            np.float64)
    except (TypeError, KeyError, ValueError, IndexError):
        return None
    return normals if len(normals) == len(geometry.vertices) else None


def _stored_normals(geometry: Any) -> np.ndarray | None:
    """The vertex normals trimesh read from the file or was given (not ones it would
    compute)."""
    normals = geometry._cache.cache.get("vertex_normals")
    return None if normals is None else np.asarray(normals)



def content_version(data: InMemoryMesh) -> object:
    """What changes when an in-memory mesh is edited: trimesh tracks its own arrays (its
    hash is cached until they change); plain arrays are hashed (BLAKE2, about 1 GB/s)."""
    import hashlib

    trimesh = trimesh_module()
    if isinstance(data.obj, (trimesh.parent.Geometry, trimesh.Scene)):
        return hash(data.obj)
    digest = hashlib.blake2b(digest_size=16)
    parts = list(data.obj) if isinstance(data.obj, (tuple, list)) else [data.obj]
    for part in [*parts, data.normals, data.colors, data.uvs, data.texture]:
        if part is not None:
            array = np.ascontiguousarray(np.asarray(part))
            digest.update(str((array.dtype, array.shape)).encode())
            digest.update(array.tobytes())
    return digest.hexdigest()


def mesh_from_memory(source: MeshSource) -> Mesh:
    """The ``Mesh`` of ``source.data`` (an ``InMemoryMesh``), or a one-line ``MeshError``
    naming what was expected."""
    data = source.data
    assert data is not None
    trimesh = trimesh_module()
    if isinstance(data.obj, (trimesh.parent.Geometry, trimesh.Scene)):  # a Trimesh, a
        return mesh_from_trimesh(data.obj, source, Path(source.path))  # PointCloud, a Path3D
    raw = _raw_arrays(data)
    notes: list[str] = []
    surface = build_surface(raw, np.eye(4), source, Path(source.path), notes)
    return finish_mesh([surface] if surface is not None else [], Path(source.path), notes,
                       "no triangles")


def _array(name: str, value: Any, columns: tuple[int, ...], kind: str) -> np.ndarray:
    try:
        array = np.asarray(value)
    except Exception:
        raise MeshError(f"{name}: expected an array, got {type(value).__name__}") from None
    shape = " or ".join(f"(N, {c})" for c in columns)
    if array.ndim == 2 and array.shape[1] in columns and array.dtype.kind not in kind and (
            kind == "iu" and array.dtype.kind == "f"):  # the shape is right: the dtype is not
        raise MeshError(f"{name}: expected integer indices, got {array.dtype} (convert them, "
                        f"as with .astype(int))")
    if array.ndim != 2 or array.shape[1] not in columns or array.dtype.kind not in kind:
        raise MeshError(f"{name}: expected a {shape} array of numbers, got shape "
                        f"{array.shape} of {array.dtype}")
    return array


def _raw_arrays(data: InMemoryMesh) -> RawGeometry:
    """Check and convert a (vertices, faces) pair and its optional arrays."""
    if not isinstance(data.obj, (tuple, list)) or len(data.obj) != 2:
        raise MeshError("expected a mesh file's path, a trimesh.Trimesh, PointCloud, Path3D or "
                        f"Scene, or a (vertices, faces) pair of arrays; got "
                        f"{type(data.obj).__name__}")
    vertices = _array("vertices", data.obj[0], (3,), "iuf").astype(np.float64)
    faces = _array("faces", data.obj[1], (3,), "iu").astype(np.int64)
    if not np.isfinite(vertices).all():
        bad = int((~np.isfinite(vertices).all(axis=1)).sum())
        raise MeshError(f"vertices: {bad} rows are NaN or infinite (expected finite numbers)")
    if len(faces) and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise MeshError(f"faces: indices must be in 0..{len(vertices) - 1}, got "
                        f"{faces.min()}..{faces.max()}")
    count = len(vertices)
    normals = None if data.normals is None else _per_vertex("normals", data.normals, (3,), count)
    look = _look(data, count)
    return RawGeometry(vertices, faces, normals, look)


def _per_vertex(name: str, value: Any, columns: tuple[int, ...], count: int) -> np.ndarray:
    array = _array(name, value, columns, "iuf")
    if len(array) != count:
        raise MeshError(f"{name}: expected one row per vertex ({count}), got {len(array)}")
    return array


def _look(data: InMemoryMesh, count: int) -> materials.Look:
    """The material of an arrays mesh: the defaults, vertex colours (sRGB, uint8 0..255 or
    floats 0..1) and a texture with UVs."""
    if data.colors is not None:
        colors = _per_vertex("colors", data.colors, (3, 4), count)
        rgba8 = colors if colors.dtype.kind in "iu" else np.round(
            np.clip(colors, 0.0, 1.0) * 255.0)
        look = materials.vertex_color_look(rgba8[:, :3].astype(np.uint8), rgba8[:, 3].astype(
            np.uint8) if rgba8.shape[1] == 4 else None)
    else:
        look = materials.plain_look()
    if (data.uvs is None) != (data.texture is None):
        raise MeshError("uvs and texture go together: give both or neither")
    if data.uvs is not None:
        uvs = _per_vertex("uvs", data.uvs, (2,), count).astype(np.float32)
        image = np.asarray(data.texture.convert("RGBA") if hasattr(data.texture, "convert")
                           else data.texture)
        if image.ndim != 3 or image.shape[2] not in (3, 4) or image.dtype != np.uint8:
            raise MeshError(f"texture: expected an (H, W, 3 or 4) uint8 image, got shape "
                            f"{image.shape} of {image.dtype}")
        if image.shape[2] == 3:
            image = np.concatenate([image, np.full(image.shape[:2] + (1,), 255, np.uint8)], 2)
        material = look.material if data.colors is not None else Material(
            diffuse=(1.0, 1.0, 1.0)).over(look.material)
        look = materials.Look(material, Texture(np.ascontiguousarray(image)), uvs, look.colors,
                              alphas=look.alphas,
                              texture_alpha=bool(np.any(image[..., 3] < 255)))
    return look
