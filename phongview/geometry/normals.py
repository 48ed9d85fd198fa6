"""Vertex normals, vectorised (no per-vertex Python loops, no O(V*F) paths).

All inputs: positions (N, 3) float64, indices (M, 3) integer. Outputs are unit float64.
"""

from __future__ import annotations

import numpy as np

from phongview.geometry.topology import (
    FACE_CHUNK,
    cross,
    extent,
    face_chunks,
    gather,
    position_groups,
)


def face_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """(M, 3) cross products: length is twice the area, so sums are area-weighted (a view of
    a (3, M) array, filled a coordinate at a time)."""
    out = np.empty((3, len(indices)), dtype=np.float64)
    for start, _, a, b, c in face_chunks(positions, indices):
        for k, column in enumerate(cross(b - a, c - a)):
            out[k, start:start + a.shape[1]] = column
    return out.T


def normalize(v: np.ndarray, fallback: np.ndarray | None = None) -> np.ndarray:
    """Unit rows; rows of zero or non-finite length become ``fallback`` (default +Z)."""
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    good = np.isfinite(length) & (length > 0)
    out = np.divide(v, length, out=np.zeros_like(v, dtype=np.float64), where=good)
    bad = ~good[..., 0]
    if bad.any():
        out[bad] = np.array([0.0, 0.0, 1.0]) if fallback is None else fallback[bad]
    return np.asarray(out)


def _accumulate(index: np.ndarray, values: np.ndarray, count: int) -> np.ndarray:
    """Sum (K, 3) ``values`` into ``count`` rows by ``index`` (bincount: fast, vectorised)."""
    return np.stack([np.bincount(index, values[:, k], minlength=count) for k in range(3)], axis=1)


def _summed_face_normals(positions: np.ndarray, indices: np.ndarray, group: np.ndarray | None,
                         count: int, faces_out: np.ndarray | None = None) -> np.ndarray:
    """(count, 3): every face's area-weighted normal added to the groups of its corners
    (``group`` None: each vertex its own group). No (M, 3) temporaries: chunk by chunk, in
    chunks large enough that the (count,) bincount outputs are few. ``faces_out`` (3, M), if
    given, receives the face normals on the way."""
    summed = np.zeros((3, count), dtype=np.float64)
    for start, part, a, b, c in face_chunks(positions, indices, chunk=4 * FACE_CHUNK):
        normal = cross(b - a, c - a)
        if faces_out is not None:
            for k in range(3):
                faces_out[k, start:start + len(part)] = normal[k]
        corners = (part if group is None else np.take(group, part)).T.ravel()  # 3 corners
        for k in range(3):
            summed[k] += np.bincount(corners, np.tile(normal[k], 3), minlength=count)
    return summed.T


def is_identity(source_vertex: np.ndarray, count: int) -> bool:
    """Whether a remap keeps every vertex in place (then no copies are needed)."""
    return len(source_vertex) == count and bool(np.all(source_vertex == np.arange(count)))


Remap = tuple[np.ndarray, np.ndarray, np.ndarray]
"""(source_vertex (K,) int, normals (K, 3), indices (M, 3) uint32): new vertices are copies of
``source_vertex`` with their own normals, so callers remap UVs and colours the same way."""


def smooth_normals(positions: np.ndarray, indices: np.ndarray,
                   crease_angle: float | None = None,
                   group: np.ndarray | None = None) -> Remap:
    """Area-weighted smooth normals, shared by every vertex at the same position.

    Without a crease angle the topology is unchanged. With one, each corner averages only the
    faces around its position whose normals are within ``crease_angle`` degrees of its own
    face's, and each distinct (vertex, normal) pair becomes its own vertex. ``group`` is
    ``position_groups(positions)`` where the caller has it already.
    """
    group = position_groups(positions) if group is None else group
    if crease_angle is None:
        return shared_smooth_normals(positions, indices, group)[0]
    return creased_normals(positions, indices, crease_angle, group)[0]


def creased_normals(positions: np.ndarray, indices: np.ndarray, crease_angle: float,
                    group: np.ndarray, faces_out: np.ndarray | None = None) -> tuple[Remap, float]:
    """``smooth_normals`` with a crease angle, and the enclosed volume (as
    ``shared_smooth_normals`` gives it; ``faces_out`` (3, M) too).

    Fast where nothing creases: when every face at a position is within half the angle of the
    position's smooth normal, every pair is within the angle, so each corner there averages
    all of the position's faces, which is the shared smooth normal. Only corners at the other
    positions (on sharp edges) compare faces pair by pair, and only they get new vertices: a
    smooth 1.31M-face sphere costs about the smooth pass, not 6.5 s.
    """
    face_axes = np.empty((3, len(indices))) if faces_out is None else faces_out  # area-weighted
    (_, shared, shared_indices), volume = shared_smooth_normals(positions, indices, group,
                                                                face_axes)
    # Per corner, (own face) . (smooth normal) >= cos(angle / 2) |face|, a coordinate at a
    # time (no (3M, 3) gathers; a zero-area face agrees with anything). In float32: this only
    # picks the fast path, and a corner sent to the exact path by rounding gets the same
    # normal there (all its position's faces are within the angle), so it changes no normal.
    corners = np.asarray(indices, dtype=np.intp)
    shared_axes = [shared[:, k].astype(np.float32) for k in range(3)]
    face32 = face_axes.astype(np.float32)
    limit = np.sqrt(np.einsum("ij,ij->j", face32, face32))
    limit *= np.float32(np.cos(np.radians(crease_angle) / 2.0) - 1e-6)
    smooth_group = np.ones(int(group.max()) + 1 if len(group) else 0, dtype=bool)
    for k in range(3):
        vertex = corners[:, k]
        agree = sum(face32[a] * np.take(shared_axes[a], vertex) for a in range(3))
        smooth_group[np.take(group, vertex[agree < limit])] = False
    if smooth_group.all():
        return (np.arange(len(positions)), shared, shared_indices), volume
    fn = face_axes.T
    corner_vertex = corners.ravel()
    corner_group = gather(group, corner_vertex)
    hard = np.flatnonzero(~smooth_group[corner_group])
    corner_n = _creased(fn, normalize(fn), hard // 3, corner_group[hard], crease_angle)
    source, normals, inverse = _dedupe(corner_vertex[hard], corner_n)
    flat = shared_indices.ravel().copy()
    flat[hard] = len(positions) + inverse
    remap = (np.concatenate([np.arange(len(positions)), source]),
             np.concatenate([shared, normals]), flat.reshape(-1, 3).astype(np.uint32))
    return remap, volume


def shared_smooth_normals(positions: np.ndarray, indices: np.ndarray, group: np.ndarray,
                          faces_out: np.ndarray | None = None) -> tuple[Remap, float]:
    """``smooth_normals`` without a crease angle, and the signed volume the triangles enclose
    (meaningful where they are closed) as a by-product: with S_g the summed face normals
    (b - a) x (c - a) at position g, sum_g S_g . p_g = sum_f 3 a . (b x c) = 18 V, in linear
    time on the vertices instead of a second pass over the faces. ``faces_out`` (3, M), if
    given, receives the area-weighted face normals."""
    count = int(group.max()) + 1 if len(group) else 0
    identity = is_identity(group, count)
    summed = _summed_face_normals(positions, indices, None if identity else group, count,
                                  faces_out)
    if identity:
        at_group = positions
    else:
        at_group = np.zeros((count, 3))
        at_group[group] = positions
    lo, hi = extent(at_group) if count else (np.zeros(3), np.zeros(3))
    centre = (lo + hi) / 2.0  # about the centre, for precision (closed: the origin is free)
    volume = sum(float(np.dot(summed[:, k], at_group[:, k] - centre[k])) for k in range(3))
    shared = summed if identity else gather(summed, group)
    remap = (np.arange(len(positions)), normalize(shared), indices.astype(np.uint32))
    return remap, volume / 18.0


def _corner_pairs(corner_group: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every ordered pair (a, b) of corners at the same position: sum(valence^2) pairs."""
    order = np.argsort(corner_group, kind="stable")
    g_sorted = corner_group[order]
    starts = np.flatnonzero(np.r_[True, g_sorted[1:] != g_sorted[:-1]])
    sizes = np.diff(np.r_[starts, len(order)])
    size_of = np.repeat(sizes, sizes)  # per sorted corner: its group's size
    a = np.repeat(np.arange(len(order)), size_of)
    first_pair = np.cumsum(size_of) - size_of
    offset = np.arange(len(a)) - np.repeat(first_pair, size_of)
    b = np.repeat(np.repeat(starts, sizes), size_of) + offset
    return order[a], order[b]


def _creased(fn: np.ndarray, unit_fn: np.ndarray, corner_face: np.ndarray,
             corner_group: np.ndarray, crease_angle: float) -> np.ndarray:
    """(K, 3) unit normal of each given corner: the area-weighted sum of the faces at its
    position within ``crease_angle`` of its own face (falling back to its face's normal)."""
    ca, cb = _corner_pairs(corner_group)
    fa, fb = corner_face[ca], corner_face[cb]
    cos_limit = np.cos(np.radians(crease_angle))
    keep = np.einsum("ij,ij->i", unit_fn[fa], unit_fn[fb]) >= cos_limit - 1e-12
    summed = _accumulate(ca[keep], fn[fb[keep]], len(corner_group))
    return normalize(summed, unit_fn[corner_face])


def _dedupe(corner_vertex: np.ndarray,
            corner_n: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One vertex per distinct (source vertex, normal) among the corners: (source (K,),
    normals (K, 3), the vertex of each corner (C,))."""
    key = np.concatenate([corner_vertex[:, None].astype(np.float64), np.round(corner_n, 9)], axis=1)
    rows = np.ascontiguousarray(key).view(np.dtype((np.void, 32))).ravel()
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    return corner_vertex[first], corner_n[first], inverse.reshape(-1)


def flat_normals(positions: np.ndarray, indices: np.ndarray) -> Remap:
    """Unshared vertices, each carrying its face's normal."""
    fn = normalize(face_normals(positions, indices))
    source = indices.ravel().astype(np.int64)
    new_indices = np.arange(len(source), dtype=np.uint32).reshape(-1, 3)
    return source, np.repeat(fn, 3, axis=0), new_indices
