"""Turntables and camera paths: frames rendered in a loop on one ``Renderer`` (one upload,
one program), encoded on a second thread while the next frame renders.

    phongview render MESH --turntable 72 -o spin.gif      # or .webp, .mp4, frames/%04d.png
    phongview.turntable(mesh, frames=72)                  # a list of (H, W, 4) arrays
"""

from __future__ import annotations

import json
import queue
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from phongview.errors import PhongviewError
from phongview.geometry.mesh import Mesh
from phongview.io.atomic import write_atomic
from phongview.io.video import ClipWriter, open_clip
from phongview.model.motion import keyframe_cameras, turntable_cameras
from phongview.scene.data import Camera, Scene

#: Frames rendered ahead of the encoder at most: bounds the memory a slow encoder can hold.
QUEUE_FRAMES = 8


def turntable_for(scene: Scene, mesh: Mesh, frames: int, turns: float = 1.0,
                  elevation_deg: float | None = None) -> list[Camera]:
    """The turntable of ``scene``'s mesh, from its framing's view (one distance for all)."""
    if frames < 1:
        raise PhongviewError(f"a turntable needs at least one frame, got {frames}")
    return turntable_cameras(mesh.view_points, frames, turns=turns, elevation_deg=elevation_deg,
                             view=scene.framing.view, up=scene.framing.up,
                             aspect=scene.render.width / scene.render.height)


def read_camera_path(path: Path, frames: int | None = None) -> list[Camera]:
    """A JSON list of cameras: ``{position, target, up, fov_y}`` objects (or a batch's view
    records, which hold one under ``"phongview"`` or ``"camera"``). Played as they are, or,
    with ``frames``, as keyframes of a smooth path of that many frames."""
    try:
        data = json.loads(Path(path).read_text("utf-8"))
    except (OSError, ValueError) as exc:
        raise PhongviewError(f"cannot read the camera path {path}: {exc}") from None
    if isinstance(data, dict):
        data = data.get("cameras", data.get("views", data.get("frames")))
    if not isinstance(data, list) or not data:
        raise PhongviewError(f"{path}: expected a JSON list of cameras")
    cameras = []
    for i, item in enumerate(data):
        fields = item.get("phongview", item.get("camera", item)) if isinstance(item, dict) \
            else None
        if not isinstance(fields, dict):
            raise PhongviewError(f"{path}: camera {i}: expected an object with position "
                                 "and target")
        known = {k: fields[k] for k in ("position", "target", "up", "fov_y") if k in fields}
        cameras.append(Camera(**known))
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


def _progress(total: int) -> Any:
    """A progress bar on a terminal (tqdm), nothing elsewhere."""
    from tqdm import tqdm

    return tqdm(total=total, unit="frame", disable=not sys.stderr.isatty(), leave=False)


def render_frames(renderer: Any, scene: Scene, mesh: Mesh, cameras: Sequence[Camera],
                  sink: Callable[[np.ndarray], None]) -> None:
    """Render each camera's frame on ``renderer`` and hand it to ``sink`` on a second
    thread, so encoding overlaps the next frame's GL work. An error on either side stops
    both and is raised here."""
    frames: queue.Queue[np.ndarray | None] = queue.Queue(maxsize=QUEUE_FRAMES)
    failure: list[BaseException] = []

    def encode() -> None:
        while (frame := frames.get()) is not None:
            if not failure:
                try:
                    sink(frame)
                except BaseException as exc:  # reported by the rendering thread
                    failure.append(exc)

    worker = threading.Thread(target=encode, name="phongview-encoder", daemon=True)
    worker.start()
    bar = _progress(len(cameras))
    try:
        for camera in cameras:
            if failure:
                break
            frames.put(renderer.render(scene.with_settings(camera=camera), mesh))
            bar.update(1)
    finally:
        frames.put(None)
        worker.join()
        bar.close()
    if failure:
        raise failure[0]


def write_clip(renderer: Any, scene: Scene, mesh: Mesh, cameras: Sequence[Camera],
               output: Path, fps: float = 30.0, dither: bool = False) -> None:
    """Render ``cameras`` and write them to ``output`` as a clip, atomically: an error or
    Ctrl+C leaves no file, and no frames, behind."""
    writer: ClipWriter = open_clip(output, fps, dither)
    with writer:
        render_frames(renderer, scene, mesh, cameras, writer.add)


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
