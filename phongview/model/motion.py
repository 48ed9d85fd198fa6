"""Camera paths: turntables about the up axis, and keyframes played smoothly.

A turntable keeps one target and one distance for the whole turn, chosen so that the frame
that needs the most room still holds every point with the framing's margin: no frame cuts the
model off, and the widest one fills ``FILL`` of the image's width or height.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from phongview.errors import PhongviewError, SceneError
from phongview.geometry.mesh import Mesh
from phongview.geometry.topology import extent
from phongview.model.framing import DEFAULT_FOV_Y, FILL, UP_AXES, view_axes
from phongview.model.transforms import rotation_about
from phongview.scene.data import Camera, Scene, as_number

#: A turntable's elevation stays this far from the poles (looking along the axis has no
#: "up" to keep).
MAX_ELEVATION_DEG = 89.0
#: A bound on --turns: beyond it the frames' angles (2 pi turns k / N) lose the precision
#: that places each frame, and no clip has a use for more.
MAX_TURNS = 1e6


def _plain(value: object) -> str:
    """A value for a message: numpy's scalars as plain numbers (numpy 2 shows
    ``np.float64(95.0)``)."""
    return f"{float(value):g}" if isinstance(value, np.number) else repr(value)


def _within(key: str, value: object, bound: float, expected: str) -> float:
    """``value`` as a finite number within +-``bound`` (the scene's number rule), or one
    line: ``key: expected..., got value``."""
    try:
        return float(as_number(key, value, low=-bound, high=bound))
    except SceneError:
        raise PhongviewError(f"{key}: {expected}, got {_plain(value)}") from None


def check_elevation(degrees: object) -> float:
    """An elevation asked for, in degrees within +-MAX_ELEVATION_DEG, or one line (one the
    camera's own direction gives is held to that range instead)."""
    return _within("elevation", degrees, MAX_ELEVATION_DEG,
                   f"expected degrees from -{MAX_ELEVATION_DEG:g} to {MAX_ELEVATION_DEG:g} "
                   "(at 90 the camera would look along its up axis)")


def check_turns(turns: object) -> float:
    """``turns`` as a finite number of turns (negative: the other way), or one line."""
    return _within("turns", turns, MAX_TURNS,
                   f"expected a number from -{MAX_TURNS:g} to {MAX_TURNS:g}")


def _world_up(up: str | None) -> np.ndarray:
    return np.asarray(UP_AXES[up or "+Y"], dtype=np.float64)


def view_elevation(view: str = "iso", up: str | None = None) -> float:
    """The named view's elevation above the horizon of the ``up`` axis, in degrees (iso:
    about 27), kept within MAX_ELEVATION_DEG."""
    d, _ = view_axes(view, up)
    elevation = math.degrees(math.asin(float(np.clip(np.dot(d, _world_up(up)), -1.0, 1.0))))
    return float(np.clip(elevation, -MAX_ELEVATION_DEG, MAX_ELEVATION_DEG))


def _direction(azimuth: float, elevation: float, start: np.ndarray,
               up_vec: np.ndarray) -> np.ndarray:
    """The unit direction from the target to the camera: ``start``'s azimuth turned by
    ``azimuth`` about ``up_vec``, lifted to ``elevation`` (radians)."""
    level = start - up_vec * float(np.dot(start, up_vec))
    norm = float(np.linalg.norm(level))
    level = level / norm if norm > 1e-9 else np.cross(up_vec, [1.0, 0.0, 0.0])
    level = rotation_about(up_vec, azimuth) @ level
    return math.cos(elevation) * level + math.sin(elevation) * up_vec


def turntable_cameras(points: np.ndarray, frames: int, *, turns: float = 1.0,
                      elevation_deg: float | None = None, view: str = "iso",
                      up: str | None = None, aspect: float = 1.0,
                      fov_y_deg: float = DEFAULT_FOV_Y, fill: float = FILL,
                      direction: Sequence[float] | None = None) -> list[Camera]:
    """``frames`` cameras over ``turns`` full turns about the up axis through the centre of
    ``points`` (K, 3), starting from ``view`` (or from ``direction``, target to camera) at
    ``elevation_deg`` (default: the start's own), all at the one distance that fits every
    frame."""
    turns = check_turns(turns)
    up_vec = _world_up(up)  # the turn is about the world's up axis
    if direction is None:
        d0, _ = view_axes(view, up)
        chosen = view_elevation(view, up) if elevation_deg is None else \
            check_elevation(elevation_deg)
    else:
        d0 = np.asarray(direction, dtype=np.float64) / np.linalg.norm(direction)
        own = math.degrees(math.asin(float(np.clip(np.dot(d0, up_vec), -1.0, 1.0))))
        chosen = own if elevation_deg is None else check_elevation(elevation_deg)
    elevation = math.radians(float(np.clip(chosen, -MAX_ELEVATION_DEG, MAX_ELEVATION_DEG)))
    directions = [_direction(2.0 * math.pi * turns * k / frames, elevation, d0, up_vec)
                  for k in range(frames)]
    return shared_distance_cameras(points, directions, up_vec, aspect, fov_y_deg, fill)


def view_cameras(scene: Scene, mesh: Mesh, directions: Sequence[Any]) -> list[Camera]:
    """A dataset's cameras: one per direction (target to camera), framing ``mesh`` at the
    scene's size about its up axis, all at one distance (``shared_distance_cameras``), with
    the field of view of the scene's camera where it has one (the views replace its
    position and target)."""
    fov_y = scene.camera.fov_y if scene.camera is not None else DEFAULT_FOV_Y
    return shared_distance_cameras(mesh.view_points,
                                   [np.asarray(d, dtype=np.float64) for d in directions],
                                   _world_up(scene.framing.up),
                                   scene.render.width / scene.render.height, fov_y)


def _up_for(d: np.ndarray, up_vec: np.ndarray) -> np.ndarray:
    """``up_vec``, or another axis where the view looks along it (no image "up" there)."""
    if abs(float(np.dot(d, up_vec))) < 0.999:
        return up_vec
    return np.array([0.0, 0.0, -1.0]) if abs(up_vec[2]) < 0.5 else np.array([0.0, 1.0, 0.0])


def shared_distance_cameras(points: np.ndarray, directions: Sequence[np.ndarray],
                            up_vec: np.ndarray, aspect: float = 1.0,
                            fov_y_deg: float = DEFAULT_FOV_Y,
                            fill: float = FILL) -> list[Camera]:
    """Cameras looking at the centre of ``points`` (K, 3) from each unit ``direction``
    (target to camera), all at the one distance that fits every view with the framing's
    margin: so their depths compare, and no view cuts the model off."""
    lo, hi = extent(np.asarray(points, dtype=np.float64))
    centre = (lo + hi) / 2.0
    rel = np.asarray(points, dtype=np.float64) - centre
    size = float(np.linalg.norm(hi - lo)) or 1.0
    slope_y = math.tan(math.radians(fov_y_deg) / 2.0) * fill
    slope_x = slope_y * aspect
    distance, ups = 0.0, []
    for d in directions:
        ups.append(_up_for(d, up_vec))
        right = np.cross(-d, ups[-1])
        right /= np.linalg.norm(right)
        image_up = np.cross(right, -d)
        depth = rel @ d
        # Centred on the target: |x| <= slope (D - depth) for every point, on both axes.
        need = np.maximum(np.abs(rel @ right) / slope_x, np.abs(rel @ image_up) / slope_y)
        distance = max(distance, float(np.max(depth + need)), float(depth.max()) + 1e-3 * size)
    return [Camera(position=tuple(centre + distance * d), target=tuple(centre),
                   up=tuple(u), fov_y=fov_y_deg) for d, u in zip(directions, ups, strict=True)]


def _catmull_rom(points: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(K, 3) keyframe points at parameters ``t`` in [0, K - 1]: the uniform Catmull-Rom
    spline, through every keyframe, ends held by repeating the end points."""
    padded = np.vstack([points[:1], points, points[-1:]])
    i = np.clip(np.floor(t).astype(np.int64), 0, len(points) - 2)
    u = (t - i)[:, None]
    p0, p1, p2, p3 = padded[i], padded[i + 1], padded[i + 2], padded[i + 3]
    return np.asarray(0.5 * (2 * p1 + (p2 - p0) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u**2
                             + (3 * p1 - p0 - 3 * p2 + p3) * u**3))


def keyframe_cameras(keys: Sequence[Camera], frames: int) -> list[Camera]:
    """``frames`` cameras through the keyframe cameras ``keys``: position, target and field
    of view on a Catmull-Rom spline (the field of view held within the keys' range: the
    spline may overshoot), up from the nearest key before (kept, not turned)."""
    if len(keys) < 2:
        raise ValueError("a camera path needs at least two keyframes")
    t = np.linspace(0.0, len(keys) - 1.0, frames)
    positions = _catmull_rom(np.array([k.position for k in keys], dtype=np.float64), t)
    targets = _catmull_rom(np.array([k.target for k in keys], dtype=np.float64), t)
    fovs = np.array([[k.fov_y] for k in keys], dtype=np.float64)
    fov_y = np.clip(_catmull_rom(fovs, t)[:, 0], fovs.min(), fovs.max())
    out = []
    for p, q, f, s in zip(positions, targets, fov_y, t, strict=True):
        key = keys[min(int(s), len(keys) - 1)]
        out.append(Camera(position=tuple(p), target=tuple(q), up=key.up, fov_y=float(f)))
    return out
