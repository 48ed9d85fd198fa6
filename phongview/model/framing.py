"""Automatic framing: the named views and a camera that fits a mesh's bounds.

Used by every front end through ``scene_camera``, so the CLI, the API, the viewer and the
reference frame a scene the same way.
"""

from __future__ import annotations

import math

import numpy as np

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
UP_AXES = {"+X": (1.0, 0.0, 0.0), "-X": (-1.0, 0.0, 0.0), "+Y": (0.0, 1.0, 0.0),
           "-Y": (0.0, -1.0, 0.0), "+Z": (0.0, 0.0, 1.0), "-Z": (0.0, 0.0, -1.0)}


def frame_bounds(bounds: np.ndarray, fov_y_deg: float = 45.0, aspect: float = 4 / 3,
                 view: str = DEFAULT_VIEW, up: str | None = None) -> Camera:
    """A camera that fits the bounding sphere of ``bounds`` from a named view direction."""
    direction, default_up = VIEWS[view]
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    up_vec = np.asarray(UP_AXES[default_up])
    if up is not None and up != "+Y":  # the view table is for +Y up: rotate it to ``up``
        rotation = rotation_from_y_to(np.asarray(UP_AXES[up]))
        d, up_vec = rotation @ d, rotation @ up_vec
    if abs(float(np.dot(d, up_vec))) > 0.999:  # looking along up: pick another up
        up_vec = np.asarray(UP_AXES["-Z"] if abs(up_vec[2]) < 0.5 else UP_AXES["+Y"])
    lo, hi = np.asarray(bounds, dtype=np.float64)
    centre = (lo + hi) / 2.0
    radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-30)
    half = math.radians(fov_y_deg) / 2.0
    half_fit = min(half, math.atan(math.tan(half) * aspect))
    distance = radius / math.sin(half_fit) * 1.05
    return Camera(position=tuple(centre + d * distance), target=tuple(centre),
                  up=tuple(up_vec), fov_y=fov_y_deg)


def scene_camera(scene: Scene, bounds: np.ndarray) -> Camera:
    """The scene's camera, or its automatic framing of ``bounds`` when it has none."""
    if scene.camera is not None:
        return scene.camera
    return frame_bounds(bounds, aspect=scene.render.width / scene.render.height,
                        view=scene.framing.view, up=scene.framing.up)
