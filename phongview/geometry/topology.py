"""Mesh topology and the array passes under it: bounds, position groups, closedness and
enclosed volume. Plain numpy on positions (N, 3) float64 and indices (M, 3) integer.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np


def extent(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(min (3,), max (3,)) of (N, 3) points; column by column, which is over ten times
    faster than numpy's axis-0 reduction of narrow rows."""
    return (np.array([points[:, k].min() for k in range(points.shape[1])]),
            np.array([points[:, k].max() for k in range(points.shape[1])]))


def gather(values: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``values[index]`` along axis 0; np.take is 3-4x faster than fancy indexing here."""
    return np.take(values, index, axis=0)


FACE_CHUNK = 1 << 16  # faces per step: bounds the temporaries (a few MB) on big meshes


def coordinates(positions: np.ndarray, origin: np.ndarray | None = None) -> np.ndarray:
    """(3, N) float64 positions - origin: gathering from each coordinate's own array is about
    twice as fast as gathering (N, 3) rows."""
    coords = np.empty((positions.shape[1], len(positions)), dtype=np.float64)
    for axis in range(positions.shape[1]):
        coords[axis] = positions[:, axis]
        if origin is not None:
            coords[axis] -= origin[axis]
    return coords


def face_chunks(positions: np.ndarray, indices: np.ndarray, origin: np.ndarray | None = None,
                chunk: int = FACE_CHUNK
                ) -> Iterator[tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """(start, part, a, b, c) per chunk of faces: ``part`` its (K, 3) intp indices, corners as
    (3, K) coordinate arrays relative to ``origin``. Chunks keep every temporary small."""
    coords = coordinates(positions, origin)
    for start in range(0, len(indices), chunk):
        part = np.asarray(indices[start:start + chunk], dtype=np.intp)
        a, b, c = (np.take(coords, part[:, k], axis=1) for k in range(3))
        yield start, part, a, b, c


def cross(u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """u x v for (3, K) arrays, written out (np.cross is several times slower here)."""
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def signed_volume(positions: np.ndarray, indices: np.ndarray) -> float:
    """Volume enclosed by closed triangles, positive when they are wound outward
    (counter-clockwise seen from outside); taken about the bounds' centre, for precision."""
    if len(indices) == 0:
        return 0.0
    lo, hi = extent(positions)
    total = 0.0
    for _, _, a, b, c in face_chunks(positions, indices, origin=(lo + hi) / 2.0):
        # Six times the volume of each triangle's cone to the centre: a . (b x c).
        total += float(sum(float(np.dot(a[k], column)) for k, column in enumerate(cross(b, c))))
    return total / 6.0


def mix64(v: np.ndarray) -> np.ndarray:
    """splitmix64's finaliser: every input bit reaches every output bit (uint64, wrapping)."""
    v = (v ^ (v >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    v = (v ^ (v >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return np.asarray(v ^ (v >> np.uint64(31)))


def position_groups(positions: np.ndarray) -> np.ndarray:
    """(N,) id of each vertex's position, so seams split by UVs still share a normal."""
    return unique_positions(positions)[0]


def unique_positions(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(group (N,) of each vertex, first (G,) vertex of each group), groups by position.

    Rows are hashed to one int64 (sorting those is far faster than sorting 24-byte rows);
    distinct hashes mean distinct positions; a collision is detected and then the exact row
    comparison is used instead.
    """
    exact = np.ascontiguousarray(positions, dtype=np.float64) + 0.0  # -0.0 -> 0.0
    bits = exact.view(np.uint64)
    key = mix64(mix64(mix64(bits[:, 0]) ^ bits[:, 1]) ^ bits[:, 2])
    ordered = np.sort(key)  # a plain sort: distinct keys (the common case) settle it, cheaply
    if not np.any(ordered[1:] == ordered[:-1]):
        every = np.arange(len(exact))
        return every, every
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    if np.array_equal(gather(exact, first[inverse]), exact):
        return inverse, first
    rows = exact.view(np.dtype((np.void, 24))).ravel()  # a collision: compare exactly
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    return inverse.reshape(-1), first


def is_closed(positions: np.ndarray, indices: np.ndarray, *, distinct_positions: bool = False,
              enclosed_volume: float | None = None) -> bool:
    """Watertight, consistently wound and wound outward.

    Watertight and consistent: along every edge the faces' uses in one direction cancel those
    in the other (the triangles' boundary is zero). Each directed edge adds the hash of its
    undirected edge when it runs from the lower vertex to the higher and subtracts it when it
    runs back; the 64-bit sum is zero exactly then (but for a 2^-64 chance): linear time, no
    sort, cheap enough to decide culling on a mesh's first frame. Outward: the enclosed signed
    volume is positive, so along any ray from outside the first crossing is a front face.
    Not caught: a separate inward-wound part beside a larger outward one (a broken file; a
    per-part check would need a connected-components pass that costs more than culling saves).
    """
    if len(indices) == 0:
        return False
    corners = np.asarray(indices)
    group = None if distinct_positions else position_groups(positions)
    count = np.uint64(len(positions) if group is None else int(group.max()) + 1)
    rising_sum, falling_sum = 0, 0
    for first in range(0, len(corners), FACE_CHUNK):  # in chunks: bounded temporaries
        part = corners[first:first + FACE_CHUNK].astype(np.intp)
        part = part if group is None else np.take(group, part)
        start = part.ravel().astype(np.uint64)
        end = np.roll(part, -1, axis=1).ravel().astype(np.uint64)
        edge_hash = mix64(np.minimum(start, end) * count + np.maximum(start, end))
        rising_sum += int(edge_hash[start < end].sum(dtype=np.uint64))
        falling_sum += int(edge_hash[start > end].sum(dtype=np.uint64))  # a -> a: no edge
    balanced = (rising_sum - falling_sum) % (1 << 64) == 0
    if not balanced:
        return False
    volume = signed_volume(positions, corners) if enclosed_volume is None else enclosed_volume
    return volume > 0.0


def nearest_spacing(points: np.ndarray, sample: int = 20_000) -> float:
    """The median distance from a point to its nearest other point, over an even sample of
    at most ``sample`` points (their neighbours searched among all of them); 0 for fewer than
    two distinct points."""
    from scipy.spatial import cKDTree

    if len(points) < 2:
        return 0.0
    tree = cKDTree(points)
    step = max(1, len(points) // sample)
    distance, _ = tree.query(points[::step], k=2)
    gaps = distance[:, 1]
    gaps = gaps[np.isfinite(gaps) & (gaps > 0)]
    return float(np.median(gaps)) if len(gaps) else 0.0
