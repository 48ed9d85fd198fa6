"""The aids' geometry, defined once for the GL renderer and the reference: the section plane,
the edges' coverage, the ground grid's plane and spacing, and the axis triad.

Edges. A fragment of triangle t at window position p (pixels, GL's rows from the bottom) is
``d`` pixels from the nearest of t's drawn edges, measured to each edge's line in window
space (the line through two corners' homogeneous window coordinates, so corners behind the
camera need no clipping). Its colour is mixed towards the edge colour, in linear light after
the clamp, by the box filter's coverage of a line ``width`` pixels wide:
``clamp(width / 2 + 0.5 - d, 0, 1)``. So an edge is ``width`` pixels wide at any MSAA, and
hidden where its triangle is.

Section. The plane N.P + D >= 0 keeps its side: fragments on the other side are dropped
before the depth test, and where a back face shows through the cut (the inside of a closed
mesh) the cap is drawn: the plane itself where the pixel's ray meets it, facing the cut-away
side, matte in the cap colour (k_a = k_d, k_s = 0) and lit by the scene's lights.
"""

from __future__ import annotations

import math

import numpy as np

from phongview.scene.data import UP_AXIS_NAMES, Aids, Camera

#: The axis triad: its arms' length and its origin's distance from the corner, in pixels of
#: the image's shorter side per 1000.
TRIAD_ARM = 60.0
TRIAD_MARGIN = 90.0
TRIAD_COLORS = ((1.0, 0.15, 0.1), (0.2, 0.9, 0.2), (0.25, 0.45, 1.0))  # X red, Y green, Z blue
#: The grid's reach around the model's centre, in model extents, and the linear colour of
#: its lines (mixed over the background by their coverage).
GRID_REACH = 4.0
GRID_COLOR = (0.45, 0.45, 0.48)


def clip_plane(aids: Aids, bounds: np.ndarray) -> np.ndarray | None:
    """The section plane (N, D) (4,) float64 in world space, N a unit vector, or None: an axis
    name is the plane through the bounds' centre across that axis, ``x`` cutting away the
    +X half (so the named views, which look from the + side, look into the cut) and ``-x``
    the -X half."""
    if aids.clip is None:
        return None
    centre = (np.asarray(bounds[0], float) + np.asarray(bounds[1], float)) / 2.0
    if isinstance(aids.clip, str):
        normal = np.zeros(3)
        normal["xyz".index(aids.clip[-1])] = 1.0 if aids.clip.startswith("-") else -1.0
        return np.asarray(np.r_[normal, -float(normal @ centre)])
    plane = np.asarray(aids.clip, dtype=np.float64)
    return np.asarray(plane / np.linalg.norm(plane[:3]))


def window_homogeneous(clip: np.ndarray, width: int, height: int) -> np.ndarray:
    """Clip coordinates (..., 4) as homogeneous window coordinates (..., 3): (X w, Y w, w)
    for the pixel position (X, Y), GL's rows from the bottom."""
    x, y, w = clip[..., 0], clip[..., 1], clip[..., 3]
    return np.stack([(x + w) * 0.5 * width, (y + w) * 0.5 * height, w], axis=-1)


def edge_distance(corners_clip: np.ndarray, drawn: np.ndarray, px: np.ndarray, py: np.ndarray,
                  width: int, height: int) -> np.ndarray:
    """(K,) pixels from window points (px, py) to the nearest drawn edge of their triangles:
    ``corners_clip`` (K, 3, 4), ``drawn`` (K, 3) bool (edge k from corner k to k + 1); +inf
    where a triangle draws none."""
    h = window_homogeneous(corners_clip, width, height)
    p = np.stack([px, py, np.ones_like(px)], axis=-1)
    out = np.full(len(px), np.inf)
    for k in range(3):
        line = np.cross(h[:, k], h[:, (k + 1) % 3])
        norm = np.hypot(line[:, 0], line[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            d = np.abs(np.einsum("ij,ij->i", line, p)) / norm
        out = np.where(drawn[:, k] & (norm > 0), np.minimum(out, d), out)
    return out


def edge_coverage(distance: np.ndarray, width: float) -> np.ndarray:
    """How much of a pixel the edge covers, 0..1, from its centre's distance to the edge."""
    return np.clip(width / 2.0 + 0.5 - distance, 0.0, 1.0)


def up_axis(up: str) -> tuple[int, float]:
    """(axis index, sign) of an up axis name (``+Y`` is (1, 1.0))."""
    if up not in UP_AXIS_NAMES:
        raise ValueError(f"not an up axis: {up!r}")
    return "XYZ".index(up[1]), -1.0 if up[0] == "-" else 1.0


def grid_spacing(extent: float) -> float:
    """The grid's spacing: the power of ten that gives the model 4 to 40 cells across."""
    if not (extent > 0 and math.isfinite(extent)):
        return 1.0
    return float(10.0 ** math.floor(math.log10(extent / 4.0)))


def grid_plane(bounds: np.ndarray, up: str) -> tuple[int, float, float, float]:
    """(up axis index, up sign, the plane's height along that axis, spacing): the grid lies
    across the up axis at the model's lowest point."""
    axis, sign = up_axis(up)
    lo, hi = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
    height = float(lo[axis] if sign > 0 else hi[axis])
    across = [a for a in range(3) if a != axis]
    extent = float(max(hi[a] - lo[a] for a in across))
    return axis, sign, height, grid_spacing(extent if extent > 0 else float(np.max(hi - lo)))


def axis_triad(camera: Camera, width: int, height: int
               ) -> list[tuple[str, np.ndarray, tuple[float, float, float]]]:
    """The triad's arms and labels in the lower left corner: (label, segments (K, 2, 2) in
    NDC, colour), the arms that point away from the viewer first (drawn under the others).
    Each arm is a world axis turned into camera space: it turns with the camera."""
    from phongview.model.transforms import view_from_world

    rotation = view_from_world(camera)[:3, :3]
    scale = min(width, height) / 1000.0
    origin = np.array([-1.0 + 2.0 * TRIAD_MARGIN * scale / width,
                       -1.0 + 2.0 * TRIAD_MARGIN * scale / height])
    to_ndc = np.array([2.0 / width, 2.0 / height])
    arms = []
    for k, label in enumerate("XYZ"):
        d = rotation[:, k]  # the world axis in camera space (x right, y up, z to the viewer)
        tip = origin + d[:2] * TRIAD_ARM * scale * to_ndc
        letter = _letter(label, origin + d[:2] * (TRIAD_ARM + 16.0) * scale * to_ndc,
                         9.0 * scale * to_ndc)
        segments = _thick(np.concatenate([[[origin, tip]], letter]), scale, to_ndc)
        arms.append((float(d[2]), label, segments, TRIAD_COLORS[k]))
    arms.sort(key=lambda arm: arm[0])
    return [(label, segments, color) for _, label, segments, color in arms]


def _thick(segments: np.ndarray, scale: float, to_ndc: np.ndarray) -> np.ndarray:
    """Each segment beside copies a pixel apart across it: lines about 2.5 pixels wide per
    1000 of the image's shorter side (GL's wide lines are not in every core context)."""
    copies = max(1, round(2.5 * scale))
    if copies == 1:
        return segments
    along = (segments[:, 1] - segments[:, 0]) / to_ndc
    across = np.stack([-along[:, 1], along[:, 0]], axis=1)
    across /= np.maximum(np.linalg.norm(across, axis=1, keepdims=True), 1e-12)
    offsets = np.arange(copies) - (copies - 1) / 2.0
    return np.concatenate([segments + (k * across * to_ndc)[:, None, :] for k in offsets])


_STROKES = {  # letters as segments in a unit box (-1..1)
    "X": ((-1, -1, 1, 1), (-1, 1, 1, -1)),
    "Y": ((-1, 1, 0, 0), (1, 1, 0, 0), (0, 0, 0, -1)),
    "Z": ((-1, 1, 1, 1), (1, 1, -1, -1), (-1, -1, 1, -1)),
}


def _letter(label: str, centre: np.ndarray, half: np.ndarray) -> np.ndarray:
    strokes = np.asarray(_STROKES[label], dtype=np.float64).reshape(-1, 2, 2)
    return np.asarray(centre + strokes * half)
