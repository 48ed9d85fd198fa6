"""The turntable camera maths (no GL, no window)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import phongview
from phongview.model.framing import FILL, box_corners
from phongview.model.orbit import MAX_PITCH, Orbit
from phongview.model.transforms import clip_from_world


def _forward(camera):
    d = np.asarray(camera.target) - np.asarray(camera.position)
    return d / np.linalg.norm(d)


@pytest.mark.parametrize("up", ["+Y", "+Z", "-Y", "+X"])
def test_from_camera_round_trip(up):
    axis = {"+Y": (0, 1, 0), "+Z": (0, 0, 1), "-Y": (0, -1, 0), "+X": (1, 0, 0)}[up]
    position = np.array([2.0, 1.5, 3.0]) + np.asarray(axis) * 0.3
    camera = phongview.Camera(position=tuple(position), target=(0.1, 0.2, 0.3), up=axis)
    again = Orbit.from_camera(camera, up).camera()
    assert np.allclose(again.position, camera.position) and again.target == camera.target


def test_turntable_has_no_roll_and_no_flip():
    orbit = Orbit(target=(0.0, 0.0, 0.0), distance=5.0)
    for _ in range(200):  # drag far past the pole
        orbit = orbit.rotate(13.0, -9.0)
        camera = orbit.camera()
        forward = _forward(camera)
        right = np.cross(forward, camera.up)
        assert abs(right[1]) < 1e-9  # the horizon stays level: no roll
        assert abs(orbit.pitch) <= MAX_PITCH + 1e-12  # never over the pole
    assert math.isclose(np.linalg.norm(np.asarray(orbit.camera().position)), 5.0)


@pytest.mark.parametrize("size", [1e-3, 1.0, 1e3])
def test_pan_and_zoom_scale_with_the_model(size):
    orbit = Orbit(target=(0.0, 0.0, 0.0), distance=3.0 * size, fov_y=45.0)
    moved = orbit.pan(100.0, 0.0, viewport_height=600.0)
    step = np.linalg.norm(np.asarray(moved.target))
    # 100 px of a 600 px high view at the focal plane: 100/600 of the visible height.
    visible = 2 * 3.0 * size * math.tan(math.radians(22.5))
    assert math.isclose(step, visible * 100 / 600, rel_tol=1e-9)
    assert math.isclose(orbit.zoom(1).distance / orbit.distance, 0.85)
    assert orbit.zoom(1000).distance > 0  # never through the target


@pytest.mark.parametrize("size", [1e-3, 1.0, 1e4])
def test_zoom_stays_within_a_range_of_the_models_size(size):
    """Found by a new-user trial: 600 wheel steps out put the camera at 4e26 and the model
    out of sight, 1500 in left it 1e-16 from the target; back took hundreds of steps."""
    orbit = Orbit(target=(0.0, 0.0, 0.0), distance=3.0 * size, fov_y=45.0)
    out, near = orbit.zoom(-600, size), orbit.zoom(1500, size)
    assert math.isclose(out.distance, 1e3 * size) and math.isclose(near.distance, 1e-3 * size)
    assert orbit.zoom(1, size).distance == orbit.zoom(1).distance  # within it: as before
    far = Orbit(target=(0.0, 0.0, 0.0), distance=1e4 * size)  # a camera set farther out
    assert far.zoom(-1, size).distance == far.distance and far.zoom(1, size).distance < far.distance


def test_fit_keeps_the_direction_and_frames_the_bounds():
    orbit = Orbit(target=(9.0, 9.0, 9.0), distance=100.0, yaw=0.7, pitch=0.3)
    bounds = np.array([[-1.0, -2.0, -1.0], [1.0, 2.0, 1.0]])
    corners = box_corners(bounds)
    fitted = orbit.fit(corners, aspect=4 / 3)
    assert (fitted.yaw, fitted.pitch) == (0.7, 0.3)
    assert fitted.distance < orbit.distance
    assert np.linalg.norm(fitted.target) < 0.5  # re-aimed at the box (tight: off its centre)
    camera = fitted.camera()
    clip = np.c_[corners, np.ones(8)] @ clip_from_world(camera, bounds, 400, 300).T
    ndc = clip[:, :2] / clip[:, 3:]
    assert np.abs(ndc).max() <= FILL + 1e-9  # every corner inside, the margin kept
    assert np.isclose(max(np.ptp(ndc[:, 0]), np.ptp(ndc[:, 1])), 2 * FILL)  # and tight
