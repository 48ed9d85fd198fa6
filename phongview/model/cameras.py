"""Camera records for datasets, in the conventions other tools read.

- ``world_from_camera_opengl``: the camera's axes in the world, OpenGL and Blender's way: x
  right, y up, looking down -z. The NeRF ``transforms.json`` ``transform_matrix`` is this.
- ``world_from_camera_opencv``: OpenCV's way: x right, y down, looking down +z (the same
  matrix with its y and z axes negated).
- ``K``: OpenCV intrinsics with pixel centres at integer coordinates, so the principal point
  is (W/2 - 0.5, H/2 - 0.5) and fx = fy = (H/2) / tan(fov_y/2).
- ``phongview``: position, target, up, fov_y: ``phongview render`` of this camera gives the
  same image.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from phongview.model.transforms import near_far, view_from_world
from phongview.scene.data import Camera

_OPENCV_FROM_OPENGL = np.diag([1.0, -1.0, -1.0, 1.0])


def intrinsics(width: int, height: int, fov_y_deg: float) -> np.ndarray:
    """(3, 3) OpenCV K for an image of ``width`` x ``height`` pixels."""
    f = (height / 2.0) / math.tan(math.radians(fov_y_deg) / 2.0)
    return np.array([[f, 0.0, width / 2.0 - 0.5], [0.0, f, height / 2.0 - 0.5],
                     [0.0, 0.0, 1.0]])


def camera_record(camera: Camera, bounds: np.ndarray, width: int, height: int) -> dict[str, Any]:
    """One view's record for ``cameras.json`` (see the module for the conventions)."""
    world_from_gl = np.linalg.inv(view_from_world(camera))
    near, far = near_far(camera, bounds)
    return {
        "width": width, "height": height, "fov_y": camera.fov_y,
        "K": intrinsics(width, height, camera.fov_y).tolist(),
        "world_from_camera_opencv": (world_from_gl @ _OPENCV_FROM_OPENGL).tolist(),
        "world_from_camera_opengl": world_from_gl.tolist(),
        "near": near, "far": far,
        "phongview": {"position": list(camera.position), "target": list(camera.target),
                      "up": list(camera.up), "fov_y": camera.fov_y},
    }


def nerf_transforms(records: list[dict[str, Any]], files: list[str]) -> dict[str, Any]:
    """The ``transforms.json`` that NeRF and Gaussian-splatting tools read (instant-ngp's
    fields too), for views sharing one image size and field of view."""
    first = records[0]
    w, h, k = first["width"], first["height"], first["K"]
    return {
        "camera_angle_x": 2.0 * math.atan(w / (2.0 * k[0][0])),
        "w": w, "h": h, "fl_x": k[0][0], "fl_y": k[1][1], "cx": k[0][2] + 0.5,
        "cy": k[1][2] + 0.5,  # instant-ngp's cx, cy: edge-based, W/2 and H/2
        "frames": [{"file_path": name, "transform_matrix": r["world_from_camera_opengl"]}
                   for name, r in zip(files, records, strict=True)],
    }
