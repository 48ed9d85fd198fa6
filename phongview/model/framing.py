"""Automatic framing: the named views and a camera that fits a mesh tight.

Used by every front end through ``scene_camera``, so the CLI, the API, the viewer and the
reference frame a scene the same way.
"""

from __future__ import annotations

import math

import numpy as np

from phongview.geometry.topology import extent
from phongview.model.transforms import rotation_from_y_to
from phongview.scene.data import Camera, Scene

#: Default framing directions (from the target towards the camera), with the up they use.
VIEWS: dict[str, tuple[tuple[float, float, float], str]] = {
    "front": ((0.0, 0.0, 1.0), "+Y"),
    "back": ((0.0, 0.0, -1.0), "+Y"),
    "side": ((1.0, 0.0, 0.0), "+Y"),
    "top": ((0.0, 1.0, 0.0), "-Z"),
    "iso": ((1.0, 0.8, 1.4), "+Y"),
}
DEFAULT_VIEW = "iso"
DEFAULT_FOV_Y = 45.0
UP_AXES = {"+X": (1.0, 0.0, 0.0), "-X": (-1.0, 0.0, 0.0), "+Y": (0.0, 1.0, 0.0),
           "-Y": (0.0, -1.0, 0.0), "+Z": (0.0, 0.0, 1.0), "-Z": (0.0, 0.0, -1.0)}
#: The framed points fill this share of the image's width or height (whichever binds): the
#: rest is an even margin, so the silhouette never touches the border.
FILL = 0.9


def nearest_axis(vector: tuple[float, float, float]) -> str:
    """The name in ``UP_AXES`` of the axis closest to ``vector``."""
    return max(UP_AXES, key=lambda name: float(np.dot(UP_AXES[name], vector)))


def view_axes(view: str = DEFAULT_VIEW, up: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(direction from the target towards the camera, up vector) of a named view, its table
    entry rotated from +Y to ``up``."""
    direction, default_up = VIEWS[view]
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    up_vec = np.asarray(UP_AXES[default_up])
    if up is not None and up != "+Y":  # the view table is for +Y up: rotate it to ``up``
        rotation = rotation_from_y_to(np.asarray(UP_AXES[up]))
        d, up_vec = rotation @ d, rotation @ up_vec
    if abs(float(np.dot(d, up_vec))) > 0.999:  # looking along up: pick another up
        up_vec = np.asarray(UP_AXES["-Z"] if abs(up_vec[2]) < 0.5 else UP_AXES["+Y"])
    return d, up_vec


class _AxisFit:
    """One image axis of the framing. A point at ``along`` (across the view) and ``depth``
    (towards the camera) projects to (along - offset) / (slope (distance - depth)) half
    images; keeping that within [low, high] for every point is, for each point, a pair of
    bounds on the offset linear in the distance. So the least distance and the offset that
    centres the feasible range are exact, in closed form."""

    def __init__(self, along: np.ndarray, depth: np.ndarray, slope: float, low: float,
                 high: float) -> None:
        self.slope, self.low, self.high = slope, low, high
        self.top = float(np.max(along + high * slope * depth))      # offset >= top - high s D
        self.bottom = float(np.min(along + low * slope * depth))    # offset <= bottom - low s D
        self.least_distance = (self.top - self.bottom) / ((high - low) * slope)

    def offset(self, distance: float) -> float:
        return (self.top + self.bottom) / 2.0 - (self.high + self.low) / 2.0 * self.slope * distance


def frame_points(points: np.ndarray, direction: np.ndarray, up_vec: np.ndarray,
                 fov_y_deg: float = DEFAULT_FOV_Y, aspect: float = 4 / 3, fill: float = FILL,
                 region: tuple[float, float] = (-1.0, 1.0)) -> Camera:
    """The nearest camera looking back along ``direction`` (from the target towards the
    camera; ``up_vec`` not parallel to it) whose image holds every one of ``points`` (K, 3),
    their projected extent filling ``fill`` of the image's width or height. With ``region``
    (NDC x from, to) the points fit that part of the width instead (the viewer's part of the
    window beside its panel)."""
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    up_vec = np.asarray(up_vec, dtype=np.float64)
    right = np.cross(-d, up_vec)
    right /= np.linalg.norm(right)
    image_up = np.cross(right, -d)
    pts = np.asarray(points, dtype=np.float64)
    lo, hi = extent(pts)
    centre = (lo + hi) / 2.0  # everything relative to it, for precision far from the origin
    size = float(np.linalg.norm(hi - lo)) or 1.0
    rel = pts - centre
    depth = rel @ d
    slope = math.tan(math.radians(fov_y_deg) / 2.0)
    across = _AxisFit(rel @ right, depth, slope * aspect, region[0] * fill, region[1] * fill)
    upward = _AxisFit(rel @ image_up, depth, slope, -fill, fill)
    distance = max(across.least_distance, upward.least_distance, float(depth.max()) + 1e-3 * size)
    target = centre + across.offset(distance) * right + upward.offset(distance) * image_up
    return Camera(position=tuple(target + distance * d), target=tuple(target),
                  up=tuple(up_vec), fov_y=fov_y_deg)


def box_corners(bounds: np.ndarray) -> np.ndarray:
    """(8, 3) corners of a (2, 3) box."""
    lo, hi = np.asarray(bounds, dtype=np.float64)
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                     for z in (lo[2], hi[2])])


def scene_camera(scene: Scene, bounds: np.ndarray, points: np.ndarray | None = None) -> Camera:
    """The scene's camera, or, when it has none, the tight framing of ``points`` (the mesh's
    ``view_points``; the corners of ``bounds`` where none are given)."""
    if scene.camera is not None:
        return scene.camera
    return frame_points(box_corners(bounds) if points is None else points,
                        *view_axes(scene.framing.view, scene.framing.up),
                        aspect=scene.render.width / scene.render.height)
