"""From one geometry as a file holds it to a drawable ``Surface``: the pipeline every reader
shares (validation, node transform in float64, normals, attribute remapping)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from phongview.errors import MeshError
from phongview.geometry.mesh import Mesh, Surface
from phongview.geometry.normals import (
    Remap,
    creased_normals,
    face_normals,
    flat_normals,
    is_identity,
    normalize,
    shared_smooth_normals,
    smooth_normals,
)
from phongview.geometry.topology import extent, gather, position_groups, unique_positions
from phongview.io.materials import Look
from phongview.scene.data import DEFAULT_CREASE_ANGLE, MeshSource
from phongview.scene.file import COMPRESSED


@dataclass(frozen=True, eq=False)
class RawGeometry:
    """One geometry in model space, as read: vertices (N, 3) float64, faces (F, 3) int,
    the file's vertex normals (N, 3) or None, and what its material gives the shader."""

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None
    look: Look


#: Peak bytes per face and per vertex while building and uploading a surface (measured on a
#: 1.31M-face sphere: about 350 MiB for 1.31M faces and 655k vertices, rounded up).
BYTES_PER_FACE, BYTES_PER_VERTEX = 240, 160


def _available_memory() -> int | None:
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def check_memory(vertices: int, faces: int, name: str) -> None:
    """Refuse, in one line, a mesh that would not fit in memory (rather than be killed)."""
    need = vertices * BYTES_PER_VERTEX + faces * BYTES_PER_FACE
    available = _available_memory()
    if available is not None and need > available:
        raise MeshError(f"{name}: {faces:,} faces and {vertices:,} vertices need about "
                        f"{need / 2**30:.1f} GiB, but only {available / 2**30:.1f} GiB of "
                        "memory is free")


def mesh_stem(path: str | os.PathLike[str]) -> str:
    """A mesh file's name without its extension, for the names of what is made from it:
    part.v1.stl is part.v1 (not part: part.v2.ply's outputs would replace its own), and a
    compressed file loses both (rock.obj.bz2, scene.tar.gz)."""
    name = Path(path).name
    stem, suffix = os.path.splitext(name)
    if suffix.lower() in COMPRESSED:
        stem = os.path.splitext(stem)[0]
    return stem or name


def finish_mesh(surfaces: list[Surface], path: Path, notes: list[str], what: str) -> Mesh:
    """The mesh of ``surfaces``, or the one-line error for a file that draws nothing."""
    if not surfaces:
        if any(n.endswith("NaN or infinite vertices") for n in notes):
            raise MeshError(f"{path.name}: no triangle has finite vertices (NaN or infinite "
                            "coordinates)")
        raise MeshError(f"{path.name} holds {what}: nothing to render")
    name = mesh_stem(path)
    mesh = Mesh(tuple(surfaces), name=name, warnings=tuple(notes))
    flat = _check_extent(mesh, path)
    if flat:
        notes.append(f"{path.name}: {flat} of {mesh.triangle_count} faces have zero area "
                     "(their corners on one line): they draw nothing")
        mesh = Mesh(tuple(surfaces), name=name, warnings=tuple(notes))
    return mesh


#: A face whose doubled area |(b - a) x (c - a)| is at most this fraction of the squared
#: extent of its surface (of the mesh's ``view_bounds`` where stray vertices were left out)
#: has zero area: its corners are on one line up to rounding.
ZERO_AREA = 1e-12


def _check_extent(mesh: Mesh, path: Path) -> int:
    """Refuse meshes that would draw nothing visible (no face with area, or bounds that
    overflow); the number of zero-area faces otherwise."""
    lo, hi = mesh.bounds
    with np.errstate(over="ignore", invalid="ignore"):
        extent_full = float(np.linalg.norm(hi - lo))
    if not np.isfinite(extent_full):
        raise MeshError(f"{path.name}: coordinates span more than floating point can hold")
    flat = sum(s.zero_area_faces for s in mesh.surfaces)
    view_lo, view_hi = mesh.view_bounds
    if flat and not (np.array_equal(view_lo, lo) and np.array_equal(view_hi, hi)):
        # Stray vertices inflated the surfaces' extents: count against what is framed.
        view = float(np.linalg.norm(view_hi - view_lo))
        flat = sum(int(np.count_nonzero(_doubled_areas(s.positions, s.indices)
                                        <= ZERO_AREA * view * view))
                   for s in mesh.triangle_surfaces)
    others = any(s.kind != "triangles" for s in mesh.surfaces)  # points or lines draw
    if extent_full == 0.0 or (flat == mesh.triangle_count and not others):
        raise MeshError(f"{path.name}: no face with non-zero area (all {mesh.triangle_count} "
                        "faces have their corners at one point or on one line)")
    return flat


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
    skipped = int((~keep).sum())
    notes.append(f"{name}: skipped {skipped} face{'' if skipped == 1 else 's'} with NaN or "
                 "infinite vertices")
    return faces[keep], np.flatnonzero(keep)


def build_surface(raw: RawGeometry, world_from_model: np.ndarray, source: MeshSource,
                  path: Path, notes: list[str]) -> Surface | None:
    """The drawable surface of ``raw`` placed by ``world_from_model`` (4, 4) float64."""
    check_memory(len(raw.vertices), len(raw.faces), path.name)
    vertices = np.ascontiguousarray(raw.vertices, dtype=np.float64)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or np.ndim(raw.faces) != 2 or \
            np.shape(raw.faces)[1] != 3:
        raise MeshError(f"{path.name}: malformed geometry (vertices {vertices.shape}, faces "
                        f"{np.shape(raw.faces)}; expected (N, 3) each)")
    faces, kept = _valid_faces(vertices, raw.faces, path.name, notes)
    if len(faces) == 0:
        return None
    look = raw.look
    file_normals = _world_normals(raw.normals, vertices, world_from_model[:3, :3])
    uvs, colors, alphas = look.uvs, look.colors, look.alphas
    if look.face_colors is not None and len(look.face_colors) == np.shape(raw.faces)[0]:
        # One colour per face: unshare the vertices so each corner carries its face's colour.
        colors = np.repeat(look.face_colors[kept], 3, axis=0)
        corner = faces.ravel()
        vertices, faces = vertices[corner], np.arange(len(corner)).reshape(-1, 3)
        uvs = None if uvs is None else uvs[corner]
        alphas = None if alphas is None else alphas[corner]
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
    group = None
    if (uvs is None and colors is None and alphas is None and file_normals is None
            and source.normals != "flat"):
        positions, faces = _merged(positions, faces)
        group = np.arange(len(positions))  # every position now distinct
    if (source.normals == "auto" and source.crease_angle is not None
            and file_normals is not None):
        note = (f"{path.name} has normals of its own, which the crease angle does not change "
                "(--normals smooth recomputes them, within the crease angle)")
        if note not in notes:
            notes.append(note)
    (source_vertex, normals, indices), volume, doubled = _normals(positions, faces, file_normals,
                                                                  source, group)
    lo, hi = extent(positions)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):  # skipped faces' vertices
        lo, hi = extent(positions[np.isfinite(positions).all(axis=1)])
    with np.errstate(over="ignore"):
        size = float(np.linalg.norm(hi - lo))

    identity = is_identity(source_vertex, len(positions))

    def remap(a: np.ndarray) -> np.ndarray:
        return a if identity else gather(a, source_vertex)

    return Surface(positions=remap(positions), normals=normals, indices=indices,
                   material=look.material, uvs=None if uvs is None else remap(uvs),
                   colors=None if colors is None else remap(colors), texture=look.texture,
                   alphas=None if alphas is None else remap(alphas),
                   texture_alpha=look.texture_alpha and look.texture is not None,
                   distinct_positions=group is not None and identity, enclosed_volume=volume,
                   zero_area_faces=int(np.count_nonzero(doubled <= ZERO_AREA * size * size)))


def _merged(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One vertex per distinct position, where nothing else tells equal positions apart.

    An STL (or any triangle soup) stores each corner on its own: merging loses nothing and
    makes normals and the upload work on a third of the vertices.
    """
    group, first = unique_positions(positions)
    if len(first) == len(positions):
        return positions, faces
    return gather(positions, first), gather(group, faces)


def _world_normals(normals: np.ndarray | None, vertices: np.ndarray,
                   linear: np.ndarray) -> np.ndarray | None:
    """The file's own vertex normals in world space, or None where it has none."""
    if normals is None or np.shape(normals) != np.shape(vertices):
        return None
    if np.array_equal(linear, np.eye(3)):
        return np.asarray(normals, dtype=np.float64)
    # Normals transform by the inverse transpose; renormalised later.
    normal_from_model = np.linalg.inv(linear).T if np.linalg.det(linear) != 0 else linear
    return np.asarray(normals, dtype=np.float64) @ normal_from_model.T


def _normals(positions: np.ndarray, faces: np.ndarray, file_normals: np.ndarray | None,
             source: MeshSource,
             group: np.ndarray | None = None) -> tuple[Remap, float | None, np.ndarray]:
    """The vertex normals (as a Remap), the enclosed signed volume where computing the
    normals gave it for free (None elsewhere), and each face's doubled area (M,) (from the
    normals pass where it has them)."""
    if source.normals == "flat":
        return flat_normals(positions, faces), None, _doubled_areas(positions, faces)
    if source.normals == "auto" and file_normals is not None:
        length = np.linalg.norm(file_normals, axis=1)
        good = np.isfinite(length) & (length > 1e-20)
        if good[faces].all():
            stored = (np.arange(len(positions)), normalize(file_normals), faces.astype(np.uint32))
            return stored, None, _doubled_areas(positions, faces)
        # Some stored normals are zero or NaN: recompute those, keep the rest.
        _, smooth, _ = smooth_normals(positions, faces)
        mixed = np.where(good[:, None], normalize(file_normals), smooth)
        remap = (np.arange(len(positions)), mixed, faces.astype(np.uint32))
        return remap, None, _doubled_areas(positions, faces)
    group = position_groups(positions) if group is None else group
    crease = source.crease_angle
    if crease is None and source.normals == "auto":  # no stored normals: keep hard edges
        crease = DEFAULT_CREASE_ANGLE
    face_axes = np.empty((3, len(faces)))
    if crease is None:
        remap, volume = shared_smooth_normals(positions, faces, group, face_axes)
    else:
        remap, volume = creased_normals(positions, faces, crease, group, face_axes)
    return remap, volume, np.sqrt(np.einsum("ij,ij->j", face_axes, face_axes))


def _doubled_areas(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(M,) |(b - a) x (c - a)| of each face."""
    return np.asarray(np.linalg.norm(face_normals(positions, faces), axis=1))
