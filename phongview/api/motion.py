"""Turntables and camera paths for the CLI and the API (the frame loop: ``gl.clips``).

    phongview render MESH --turntable 72 -o spin.gif      # or .webp, .mp4, frames/%04d.png
    phongview.turntable(mesh, frames=72)                  # a list of (H, W, 4) arrays
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from phongview.errors import PhongviewError, SceneError
from phongview.gl.clips import render_frames, turntable_for, write_clip
from phongview.io.atomic import write_atomic
from phongview.io.video import check_frames
from phongview.model.motion import keyframe_cameras
from phongview.scene.data import Camera, camera_from_fields


def _records(path: Path) -> list[Any]:
    """The camera path file's list of records, or one line."""
    try:
        data = json.loads(Path(path).read_text("utf-8"))
    except (OSError, ValueError) as exc:
        raise PhongviewError(f"cannot read the camera path {path}: {exc}") from None
    if isinstance(data, dict):
        if "camera_angle_x" in data:  # NeRF's layout: its frames hold matrices, no cameras
            raise PhongviewError(f"{path}: a NeRF transforms.json holds no phongview cameras; "
                                 "give the batch's cameras.json beside it")
        data = data.get("cameras", data.get("views", data.get("frames")))
    if not isinstance(data, list) or not data:
        raise PhongviewError(f"{path}: expected a JSON list of cameras")
    return data


def camera_path_size(path: Path) -> tuple[int, int] | None:
    """The image size that every record of the camera path names (a batch's cameras.json
    does), or None: the views reproduce only at that size and aspect."""
    sizes: set[tuple[int, int] | None] = set()
    for record in _records(path):
        size = None
        if isinstance(record, dict):
            w, h = record.get("width"), record.get("height")
            if type(w) is int and type(h) is int and w > 0 and h > 0:  # not bool, not float
                size = (w, h)
        sizes.add(size)
    return sizes.pop() if len(sizes) == 1 else None


def read_camera_path(path: Path, frames: int | None = None) -> list[Camera]:
    """A JSON list of cameras: ``{position, target, up, fov_y}`` objects (or a batch's view
    records, which hold one under ``"phongview"`` or ``"camera"``). Played as they are, or,
    with ``frames``, as keyframes of a smooth path of that many frames."""
    records = _records(path)
    if frames is None:  # played as they are: as many frames as cameras
        try:
            check_frames(len(records))
        except PhongviewError as exc:
            raise PhongviewError(f"{path}: {exc}") from None
    cameras = []
    for i, item in enumerate(records):
        fields = item.get("phongview", item.get("camera", item)) if isinstance(item, dict) \
            else None
        if not isinstance(fields, dict) or not {"position", "target"} <= fields.keys():
            raise PhongviewError(f"{path}: camera[{i}]: expected an object with position "
                                 "and target (and up, fov_y)")
        try:
            cameras.append(camera_from_fields(f"camera[{i}]", fields))
        except SceneError as exc:  # a key names its camera; a value is named here
            said = str(exc) if f"camera[{i}]" in str(exc) else f"camera[{i}]: {exc}"
            raise PhongviewError(f"{path}: {said}") from None
    if frames is None:
        return cameras
    try:
        return keyframe_cameras(cameras, frames)
    except ValueError as exc:
        raise PhongviewError(f"{path}: {exc}") from None


def cameras_json(cameras: Sequence[Camera]) -> bytes:
    """The camera list as JSON, in the form ``read_camera_path`` reads."""
    records = [{"position": list(c.position), "target": list(c.target), "up": list(c.up),
                "fov_y": c.fov_y} for c in cameras]
    return json.dumps(records, indent=1).encode()


def turntable(obj: Any, frames: int = 72, *, turns: float = 1.0,
              elevation: float | None = None, output: str | Path | None = None,
              fps: float = 30.0, dither: bool = False,
              **settings: Any) -> list[np.ndarray] | None:
    """A turntable of ``obj`` (anything ``phongview.render`` takes, with its settings):
    ``frames`` (H, W, 4) uint8 arrays, or, with ``output`` (.gif, .webp, .mp4,
    frames/%04d.png), the clip written there."""
    from phongview.gl.renderer import Renderer
    from phongview.io.loading import load_mesh
    from phongview.scene.file import as_scene

    scene = as_scene(obj, **settings)
    if scene.mesh is None:
        raise PhongviewError("the scene has no mesh")
    mesh = load_mesh(scene.mesh)
    cameras = turntable_for(scene, mesh, frames, turns, elevation)
    with Renderer() as renderer:
        if output is not None:
            write_clip(renderer, scene, mesh, cameras, Path(output), fps, dither)
            return None
        images: list[np.ndarray] = []
        render_frames(renderer, scene, mesh, cameras, images.append)
        return images


def write_cameras(path: Path, cameras: Sequence[Camera]) -> None:
    write_atomic(path, cameras_json(cameras))
