"""Analytic test shapes as ``Mesh``es: exact planes and spheres with exact normals.

Used by the tests (GL against the reference) and by ``phongview bench``.
"""

from __future__ import annotations

import numpy as np

from phongview.geometry.mesh import Mesh, Surface
from phongview.scene.data import DEFAULT_MATERIAL, Material


def plane(size: float = 2.0, divisions: int = 8, material: Material = DEFAULT_MATERIAL,
          centre: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Mesh:
    """A square in the z = centre.z plane facing +Z, split into divisions^2 * 2 triangles."""
    t = np.linspace(-size / 2, size / 2, divisions + 1)
    x, y = np.meshgrid(t, t)
    positions = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1) + centre
    normals = np.tile([0.0, 0.0, 1.0], (len(positions), 1))
    i = np.arange(divisions)
    a = (i[None, :] + i[:, None] * (divisions + 1)).ravel()
    b, c, d = a + 1, a + divisions + 1, a + divisions + 2
    indices = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)]).astype(np.uint32)
    return Mesh((Surface(positions, normals, indices, material),), name="plane")


def icosphere(subdivisions: int = 4, radius: float = 1.0, material: Material = DEFAULT_MATERIAL,
              centre: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Mesh:
    """A subdivided icosahedron: 20 * 4^subdivisions faces, normals exactly radial."""
    phi = (1 + 5 ** 0.5) / 2
    v = np.array([[-1, phi, 0], [1, phi, 0], [-1, -phi, 0], [1, -phi, 0], [0, -1, phi],
                  [0, 1, phi], [0, -1, -phi], [0, 1, -phi], [phi, 0, -1], [phi, 0, 1],
                  [-phi, 0, -1], [-phi, 0, 1]], dtype=np.float64)
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                  [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                  [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                  [8, 6, 7], [9, 8, 1]], dtype=np.int64)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    for _ in range(subdivisions):
        v, f = _subdivide(v, f)
    positions = v * radius + np.asarray(centre)
    return Mesh((Surface(positions, v.copy(), f.astype(np.uint32), material),), name="sphere")


def _subdivide(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split each triangle in four, midpoints shared and pushed onto the unit sphere."""
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    mid = v[unique[:, 0]] + v[unique[:, 1]]
    mid /= np.linalg.norm(mid, axis=1, keepdims=True)
    m = inverse.reshape(3, -1) + len(v)
    a, b, c = f[:, 0], f[:, 1], f[:, 2]
    ab, bc, ca = m[0], m[1], m[2]
    faces = np.concatenate([np.stack([a, ab, ca], 1), np.stack([b, bc, ab], 1),
                            np.stack([c, ca, bc], 1), np.stack([ab, bc, ca], 1)])
    return np.concatenate([v, mid]), faces


def uv_sphere(rings: int, radius: float = 1.0, material: Material = DEFAULT_MATERIAL) -> Mesh:
    """A latitude-longitude sphere: ``rings`` bands by 2 * rings segments, 4 * rings^2 faces
    (the poles' degenerate halves included), normals exactly radial. Fast to build at 4M."""
    theta = np.linspace(0.0, np.pi, rings + 1)
    phi = np.linspace(0.0, 2.0 * np.pi, 2 * rings + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    unit = np.stack([np.sin(t) * np.cos(p), np.cos(t), -np.sin(t) * np.sin(p)], -1).reshape(-1, 3)
    cols = 2 * rings + 1
    i, j = np.meshgrid(np.arange(rings), np.arange(2 * rings), indexing="ij")
    a = (i * cols + j).ravel()
    b, c, d = a + cols, a + cols + 1, a + 1
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.uint32)
    return Mesh((Surface(unit * radius, unit.copy(), faces, material),), name="uv_sphere")


def comb(teeth: int = 8, tooth_width: float = 0.04, pitch: float = 0.1, length: float = 1.0,
         material: Material = DEFAULT_MATERIAL) -> Mesh:
    """A thin-feature test mesh: ``teeth`` flat bars ``tooth_width`` wide, ``pitch`` apart,
    ``length`` long, in the z = 0 plane facing +Z, joined by a spine along their top."""
    quads = []
    left = -pitch * (teeth - 1) / 2.0
    for k in range(teeth):
        x = left + k * pitch
        quads.append((x - tooth_width / 2, x + tooth_width / 2, -length / 2, length / 2))
    quads.append((left - tooth_width / 2, -left + tooth_width / 2, length / 2,
                  length / 2 + tooth_width))
    positions: list[tuple[float, float, float]] = []
    faces: list[tuple[int, int, int]] = []
    for x0, x1, y0, y1 in quads:
        base = len(positions)
        positions += [(x0, y0, 0.0), (x1, y0, 0.0), (x1, y1, 0.0), (x0, y1, 0.0)]
        faces += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    p = np.asarray(positions, dtype=np.float64)
    n = np.tile([0.0, 0.0, 1.0], (len(p), 1))
    return Mesh((Surface(p, n, np.asarray(faces, dtype=np.uint32), material),), name="comb")
