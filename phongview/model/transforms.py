"""Camera maths in float64 on the CPU: transforms named destination_from_source.

Conventions: right-handed world; view space looks down -Z with +Y up; clip space is OpenGL's
(z in [-w, w]). Matrices are (4, 4) float64 and act on column vectors: p_view = V @ p_world.

pyrr builds the look-at, perspective and axis-rotation matrices. Its matrices act on row
vectors (p' = p @ M), so each one is transposed here, once, and nowhere else.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
from pyrr import matrix33, matrix44

from phongview.scene.data import Camera, DirectionalLight, Light, PointLight, Scene


def _column_form(row_form: np.ndarray) -> np.ndarray:
    """pyrr's row-vector matrix as ours (column vectors): the one conversion."""
    return np.ascontiguousarray(np.asarray(row_form, dtype=np.float64).T)


@functools.lru_cache(maxsize=256)
def view_from_world(camera: Camera) -> np.ndarray:
    """The look-at matrix: the camera at the origin looking down -Z, ``up`` towards +Y.
    Read-only and kept per camera: a frame asks for it about six times (framing, lights,
    depth), and pyrr takes 0.18 ms to build it."""
    view = _column_form(matrix44.create_look_at(
        np.asarray(camera.position, dtype=np.float64), np.asarray(camera.target, dtype=np.float64),
        np.asarray(camera.up, dtype=np.float64), dtype=np.float64))
    view.flags.writeable = False
    return view


def clip_from_view(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL perspective projection (``fov_y_deg`` the full vertical angle)."""
    return _column_form(matrix44.create_perspective_projection(
        fov_y_deg, aspect, near, far, dtype=np.float64))


def rotation_about(axis: np.ndarray, radians: float) -> np.ndarray:
    """(3, 3) rotation by ``radians`` about ``axis`` (right-handed: counter-clockwise seen
    from the axis' tip)."""
    return _column_form(matrix33.create_from_axis_rotation(
        np.asarray(axis, dtype=np.float64), radians, dtype=np.float64))


def rotation_from_y_to(up: np.ndarray) -> np.ndarray:
    """(3, 3): the rotation taking +Y to the unit axis ``up`` (a half turn about Z for -Y)."""
    y = np.array([0.0, 1.0, 0.0])
    up = np.asarray(up, dtype=np.float64)
    if np.allclose(up, -y):
        return np.diag([-1.0, -1.0, 1.0])
    if np.allclose(up, y):
        return np.eye(3)
    axis = np.cross(y, up)
    return rotation_about(axis, math.acos(float(np.clip(np.dot(y, up), -1.0, 1.0))))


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


def clip_from_world(camera: Camera, bounds: np.ndarray, width: int, height: int) -> np.ndarray:
    """The full float64 projection the GL renderer and the reference both use."""
    near, far = near_far(camera, bounds)
    return np.asarray(clip_from_view(camera.fov_y, width / height, near, far)
                      @ view_from_world(camera))


def lights_in_world(lights: tuple[Light, ...], camera: Camera) -> tuple[Light, ...]:
    """``lights`` with every camera-space light turned into the world light it is for this
    camera (view space: x right, y up, z towards the viewer); world lights as they are."""
    if all(light.space == "world" for light in lights):
        return lights
    world_from_view = view_from_world(camera)[:3, :3].T  # a rotation: its inverse
    eye = np.asarray(camera.position, dtype=np.float64)
    out: list[Light] = []
    for light in lights:
        if light.space == "world":
            out.append(light)
        elif isinstance(light, DirectionalLight):
            direction = world_from_view @ np.asarray(light.direction, dtype=np.float64)
            out.append(dataclasses.replace(light, direction=tuple(direction), space="world"))
        else:
            assert isinstance(light, PointLight)
            position = eye + world_from_view @ np.asarray(light.position, dtype=np.float64)
            out.append(dataclasses.replace(light, position=tuple(position), space="world"))
    return tuple(out)


def with_world_lights(scene: Scene, camera: Camera) -> Scene:
    """``scene`` with its lights in world space for ``camera`` (the scene itself if all are)."""
    lights = lights_in_world(scene.lights, camera)
    return scene if lights is scene.lights else dataclasses.replace(scene, lights=lights)
