"""A turntable orbit camera: plain maths, no GL, no window.

The camera orbits ``target`` at ``distance``: ``yaw`` turns about the up axis, ``pitch``
lifts towards it and stops short of the poles, so there is no roll and no flip. Pan moves the
target in the view plane by the distance the cursor covers on the focal plane, and zoom scales
the distance, so the same gestures feel the same on a 1 mm part and on a 1 km terrain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from phongview.model.framing import UP_AXES, frame_points, nearest_axis
from phongview.model.transforms import rotation_about
from phongview.scene.data import Camera

MAX_PITCH = math.radians(89.0)
ORBIT_RADIANS_PER_PIXEL = 0.01
ZOOM_RANGE = (1e-3, 1e3)  # the nearest and farthest zoom, in model extents
ZOOM_PER_STEP = 0.85


def _basis(up: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(up, forward reference, right reference): a right-handed frame around ``up``."""
    u = np.asarray(UP_AXES[up], dtype=np.float64)
    helper = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([0.0, -1.0, 0.0])
    helper = helper if abs(u[1]) < 0.9 else np.array([0.0, 0.0, 1.0]) * np.sign(u[1])
    forward = helper - u * np.dot(helper, u)
    forward /= np.linalg.norm(forward)
    right = np.cross(u, forward)
    return u, forward, right


@dataclass(frozen=True)
class Orbit:
    target: tuple[float, float, float]
    distance: float
    yaw: float = 0.0    # radians about the up axis
    pitch: float = 0.0  # radians above the horizon
    up: str = "+Y"
    fov_y: float = 45.0

    # -- conversions ------------------------------------------------------------------------
    @classmethod
    def from_camera(cls, camera: Camera, up: str | None = None) -> Orbit:
        """The orbit through ``camera`` about the axis ``up`` (default: the axis nearest the
        camera's own up)."""
        up = nearest_axis(camera.up) if up is None else up
        u, f, r = _basis(up)
        offset = np.asarray(camera.position) - np.asarray(camera.target)
        distance = float(np.linalg.norm(offset))
        d = offset / distance
        pitch = math.asin(float(np.clip(np.dot(d, u), -1.0, 1.0)))
        yaw = math.atan2(float(np.dot(d, r)), float(np.dot(d, f)))
        pitch = float(np.clip(pitch, -MAX_PITCH, MAX_PITCH))
        return cls(camera.target, distance, yaw, pitch, up, camera.fov_y)

    def camera(self) -> Camera:
        u, f, _ = _basis(self.up)
        level = rotation_about(u, self.yaw) @ f  # yaw: about up, from the forward reference
        direction = rotation_about(np.cross(level, u), self.pitch) @ level  # then towards up
        position = np.asarray(self.target) + self.distance * direction
        return Camera(position=tuple(position), target=self.target, up=tuple(u),
                      fov_y=self.fov_y)

    # -- gestures (pixel deltas in window coordinates, +y down) -----------------------------
    def rotate(self, dx: float, dy: float) -> Orbit:
        pitch = float(np.clip(self.pitch + dy * ORBIT_RADIANS_PER_PIXEL, -MAX_PITCH, MAX_PITCH))
        return replace(self, yaw=self.yaw - dx * ORBIT_RADIANS_PER_PIXEL, pitch=pitch)

    def pan(self, dx: float, dy: float, viewport_height: float) -> Orbit:
        """Move the target so the point under the cursor follows it (on the focal plane)."""
        camera = self.camera()
        forward = np.asarray(camera.target) - np.asarray(camera.position)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, np.asarray(camera.up))
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        per_pixel = 2.0 * self.distance * math.tan(math.radians(self.fov_y) / 2) / viewport_height
        target = np.asarray(self.target) + (-dx * right + dy * up) * per_pixel
        return replace(self, target=tuple(target))

    def zoom(self, steps: float, size: float | None = None) -> Orbit:
        """Wheel steps: positive moves toward the target (never through it). With ``size``
        (the model's extent), the distance stays within ZOOM_RANGE of it: 600 steps out had
        put the camera at 4e26, 1500 in 1e-16 from the target, and coming back took
        hundreds of steps."""
        distance = max(self.distance * ZOOM_PER_STEP ** steps, 1e-30)
        if size is not None and size > 0:
            near, far = size * ZOOM_RANGE[0], size * ZOOM_RANGE[1]
            distance = min(max(distance, min(near, self.distance)), max(far, self.distance))
        return replace(self, distance=distance)

    def fit(self, points: np.ndarray, aspect: float,
            region: tuple[float, float] = (-1.0, 1.0)) -> Orbit:
        """The same direction, re-aimed and moved so that ``points`` (K, 3) fill the view
        (``region``: the NDC x range to fit, as ``frame_points`` takes it)."""
        camera = self.camera()
        direction = np.asarray(camera.position) - np.asarray(camera.target)
        framed = frame_points(points, direction, np.asarray(camera.up), self.fov_y, aspect,
                              region=region)
        distance = float(np.linalg.norm(np.asarray(framed.position) - np.asarray(framed.target)))
        return replace(self, target=framed.target, distance=distance)

    def with_up(self, up: str) -> Orbit:
        """The same view position with another up axis (the orbit re-bases around it)."""
        return Orbit.from_camera(self.camera(), up)
