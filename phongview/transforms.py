"""Camera maths in float64 on the CPU: transforms named destination_from_source.

Conventions: right-handed world; view space looks down -Z with +Y up; clip space is OpenGL's
(z in [-w, w]). Matrices are (4, 4) float64 and act on column vectors: p_view = V @ p_world.
"""

from __future__ import annotations

import math

import numpy as np

from .scene import Camera, Scene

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


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def view_from_world(camera: Camera) -> np.ndarray:
    """The look-at matrix: the camera at the origin looking down -Z, ``up`` towards +Y."""
    eye = np.asarray(camera.position, dtype=np.float64)
    forward = _unit(np.asarray(camera.target, dtype=np.float64) - eye)
    right = _unit(np.cross(forward, np.asarray(camera.up, dtype=np.float64)))
    up = np.cross(right, forward)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = right, up, -forward
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def clip_from_view(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL perspective projection."""
    f = 1.0 / math.tan(math.radians(fov_y_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def near_far(camera: Camera, bounds: np.ndarray) -> tuple[float, float]:
    """Near and far planes that hold the whole bounding box in front of the camera.

    Uses the box corners' depths along the view axis, so nothing in view is clipped; near is
    kept at no less than 1/10000 of far (depth precision), which only matters with the
    camera inside or touching the bounds.
    """
    view = view_from_world(camera)
    lo, hi = bounds
    corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    depth = -(corners @ view.T)[:, 2]
    extent = float(np.linalg.norm(hi - lo)) or 1.0
    far = max(float(depth.max()), 0.0) * 1.01 + 1e-6 * extent
    near = max(float(depth.min()) * 0.99, far * 1e-4)
    return near, far


def frame_bounds(bounds: np.ndarray, fov_y_deg: float = 45.0, aspect: float = 4 / 3,
                 view: str = DEFAULT_VIEW, up: str | None = None) -> Camera:
    """A camera that fits the bounding sphere of ``bounds`` from a named view direction."""
    direction, default_up = VIEWS[view]
    d = _unit(np.asarray(direction, dtype=np.float64))
    up_vec = np.asarray(UP_AXES[default_up])
    if up is not None and up != "+Y":  # the view table is for +Y up: rotate it to ``up``
        rotation = _rotation_from_y_to(np.asarray(UP_AXES[up]))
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


def _rotation_from_y_to(up: np.ndarray) -> np.ndarray:
    """The rotation taking +Y to the unit axis ``up`` (a half turn about Z for -Y)."""
    y = np.array([0.0, 1.0, 0.0])
    if np.allclose(up, -y):
        return np.diag([-1.0, -1.0, 1.0])
    axis = _unit(np.cross(y, up))
    angle = math.acos(float(np.clip(np.dot(y, up), -1.0, 1.0)))
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def scene_camera(scene: Scene, bounds: np.ndarray) -> Camera:
    """The scene's camera, or its automatic framing of ``bounds`` when it has none."""
    if scene.camera is not None:
        return scene.camera
    return frame_bounds(bounds, aspect=scene.render.width / scene.render.height,
                        view=scene.framing.view, up=scene.framing.up)


def clip_from_world(camera: Camera, bounds: np.ndarray, width: int, height: int) -> np.ndarray:
    """The full float64 projection the GL renderer and the reference both use."""
    near, far = near_far(camera, bounds)
    return clip_from_view(camera.fov_y, width / height, near, far) @ view_from_world(camera)
