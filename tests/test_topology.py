"""Closedness (which decides back-face culling) and the GPU's triangle order."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from phongview.geometry import shapes
from phongview.geometry.locality import spatial_order
from phongview.geometry.topology import extent, signed_volume

SPHERE = shapes.icosphere(3).surfaces[0]


def with_indices(indices: np.ndarray):
    return dataclasses.replace(SPHERE, indices=np.ascontiguousarray(indices, dtype=np.uint32))


def test_a_closed_outward_sphere_is_closed():
    assert SPHERE.closed
    assert dataclasses.replace(SPHERE, distinct_positions=True).closed
    assert signed_volume(SPHERE.positions, SPHERE.indices) == pytest.approx(
        4 / 3 * np.pi, rel=0.02)


def test_seams_do_not_open_a_closed_mesh():
    """Faces on one side of a UV seam use their own copies of the seam's vertices: grouped by
    position, the mesh is still watertight."""
    copies = len(SPHERE.positions)
    faces = SPHERE.indices.astype(np.int64)
    east = SPHERE.positions[faces].mean(axis=1)[:, 0] > 0
    faces[east] += copies  # the east half uses the copies
    seamed = dataclasses.replace(SPHERE, positions=np.vstack([SPHERE.positions] * 2),
                                 normals=np.vstack([SPHERE.normals] * 2),
                                 indices=faces.astype(np.uint32))
    assert seamed.closed
    assert not dataclasses.replace(seamed, distinct_positions=True).closed


@pytest.mark.parametrize("change", ["hole", "one face flipped", "inside out", "face repeated",
                                    "empty"])
def test_what_is_not_closed(change):
    faces = SPHERE.indices.astype(np.int64)
    changed = {
        "hole": faces[1:],
        "one face flipped": np.vstack([faces[:1, ::-1], faces[1:]]),
        "inside out": faces[:, ::-1],
        "face repeated": np.vstack([faces, faces[:1]]),
        "empty": faces[:0],
    }[change]
    assert not with_indices(changed).closed


def test_degenerate_faces_do_not_open_a_closed_mesh():
    """A face repeating a vertex has no area and no boundary of its own (scans have them)."""
    a, b = (int(v) for v in SPHERE.indices[0, :2])
    assert with_indices(np.vstack([SPHERE.indices, [[a, a, b], [b, b, b]]])).closed


def test_two_nested_outward_shells_are_closed():
    """Back faces still cannot show: the inner shell is hidden, whatever its faces."""
    inner = SPHERE.positions * 0.5
    positions = np.vstack([SPHERE.positions, inner])
    faces = np.vstack([SPHERE.indices, SPHERE.indices + len(SPHERE.positions)])
    surface = dataclasses.replace(SPHERE, positions=positions, indices=faces.astype(np.uint32),
                                  normals=np.vstack([SPHERE.normals, SPHERE.normals]))
    assert surface.closed


def test_spatial_order_keeps_every_triangle_and_draws_neighbours_together():
    sphere = shapes.icosphere(6).surfaces[0]
    shuffled = sphere.indices[np.random.default_rng(0).permutation(len(sphere.indices))]
    ordered = spatial_order(sphere.positions, shuffled)
    # The same triangles, each with its corners in their order (so its winding).
    assert sorted(map(tuple, ordered)) == sorted(map(tuple, shuffled))

    def mean_step(faces: np.ndarray) -> float:
        corner = sphere.positions[faces[:, 0]]
        return float(np.linalg.norm(np.diff(corner, axis=0), axis=1).mean())

    assert mean_step(ordered) < mean_step(shuffled) / 5


def test_extent_is_the_columns_min_and_max():
    points = np.random.default_rng(1).normal(size=(1000, 3))
    lo, hi = extent(points)
    assert np.array_equal(lo, points.min(axis=0)) and np.array_equal(hi, points.max(axis=0))


def test_spatial_order_leaves_non_finite_meshes_as_they_are():
    positions = SPHERE.positions.copy()
    positions[3] = np.nan
    with np.errstate(all="raise"):
        assert spatial_order(positions, SPHERE.indices) is SPHERE.indices
    assert not dataclasses.replace(SPHERE, positions=positions).closed


@pytest.mark.parametrize("shift", [0.0, 1e7])
def test_volume_from_the_normals_pass_equals_the_direct_one(shift):
    """Loading computes the enclosed volume from the summed vertex normals (linear time):
    the same as summing over the faces, with UV-style seams and far from the origin."""
    from phongview.geometry.normals import shared_smooth_normals
    from phongview.geometry.topology import position_groups

    copies = len(SPHERE.positions)
    faces = SPHERE.indices.astype(np.int64)
    faces[SPHERE.positions[faces].mean(axis=1)[:, 0] > 0] += copies
    positions = np.vstack([SPHERE.positions] * 2) + shift
    (_, normals, _), volume = shared_smooth_normals(positions, faces, position_groups(positions))
    assert volume == pytest.approx(signed_volume(positions, faces), rel=1e-9)
    assert volume == pytest.approx(signed_volume(SPHERE.positions, SPHERE.indices), rel=1e-6)
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0)
