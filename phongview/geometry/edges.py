"""Which of a surface's triangle edges are drawn by ``edges = "feature"``: the creases sharper
than the crease angle, the open boundary, and edges shared by more than two faces.

Edges are found by position, not by vertex index: a file that splits its vertices along a
crease (for their normals or UVs) still has one edge there, between two faces.
"""

from __future__ import annotations

import math

import numpy as np

from phongview.geometry.normals import face_normals
from phongview.geometry.topology import position_groups


def feature_edges(positions: np.ndarray, indices: np.ndarray, crease_angle: float) -> np.ndarray:
    """(M, 3) bool: edge k of triangle t (corner k to corner k + 1) is a feature edge: its two
    faces meet at more than ``crease_angle`` degrees, or it has one face, or more than two."""
    faces = len(indices)
    if faces == 0:
        return np.zeros((0, 3), dtype=bool)
    group = position_groups(positions)
    corners = np.take(group, np.asarray(indices, dtype=np.intp))
    start, end = corners.ravel(), np.roll(corners, -1, axis=1).ravel()
    count = np.int64(int(group.max()) + 1)
    key = np.minimum(start, end).astype(np.int64) * count + np.maximum(start, end)
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    run_start = np.r_[True, sorted_key[1:] != sorted_key[:-1]]
    run_id = np.cumsum(run_start) - 1
    run_length = np.bincount(run_id)[run_id]  # faces on each directed edge's edge
    feature = np.empty(len(key), dtype=bool)
    feature[order] = run_length != 2
    pairs = np.flatnonzero(run_start & (run_length == 2))  # first of each two-face edge
    first, second = order[pairs] // 3, order[pairs + 1] // 3
    normals = face_normals(positions, indices)
    unit = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    cosine = np.einsum("ij,ij->i", unit[first], unit[second])
    sharp = cosine < math.cos(math.radians(crease_angle))
    feature[order[pairs]] = sharp
    feature[order[pairs + 1]] = sharp
    return feature.reshape(faces, 3)
