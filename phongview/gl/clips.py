"""Clips on one ``Renderer``: frames rendered in a loop (one upload, one program) and
encoded on a second thread while the next frame renders; or a frame at a time for a caller
with a loop of its own (the viewer)."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from phongview.geometry.mesh import Mesh
from phongview.gl.renderer import Renderer
from phongview.io.behind import overlapped
from phongview.io.video import ClipWriter, check_buffered, check_frames, open_clip
from phongview.model.framing import nearest_axis
from phongview.model.motion import turntable_cameras
from phongview.scene.data import Camera, Scene

#: Frames rendered ahead of the encoder at most: bounds the memory a slow encoder can hold.
QUEUE_FRAMES = 8


def turntable_for(scene: Scene, mesh: Mesh, frames: int, turns: float = 1.0,
                  elevation_deg: float | None = None) -> list[Camera]:
    """The turntable of ``scene``'s mesh (one distance for all frames): from its camera's
    direction, elevation and field of view where it has a camera of its own (as the
    viewer's record starts from the window's camera), else from its framing's view."""
    frames = check_frames(frames)
    aspect = scene.render.width / scene.render.height
    if scene.camera is not None:
        camera = scene.camera
        return turntable_cameras(mesh.view_points, frames, turns=turns,  # about its own up
                                 elevation_deg=elevation_deg, up=nearest_axis(camera.up),
                                 aspect=aspect, fov_y_deg=camera.fov_y,
                                 direction=tuple(np.subtract(camera.position, camera.target)))
    return turntable_cameras(mesh.view_points, frames, turns=turns, elevation_deg=elevation_deg,
                             view=scene.framing.view, up=scene.framing.up, aspect=aspect)


def _progress(total: int) -> Any:
    """A progress bar on a terminal (tqdm), nothing elsewhere."""
    from tqdm import tqdm

    return tqdm(total=total, unit="frame", disable=not sys.stderr.isatty(), leave=False)


#: How much nicer than the renderer the encoding thread runs (Linux's nice, per thread).
ENCODER_NICENESS = 10


def _below_the_renderer() -> None:
    """Lower the calling thread's priority (and that of the threads it starts: x264's, the
    frame writer's) by ``ENCODER_NICENESS``, so that it runs on what llvmpipe's threads
    leave idle rather than taking turns with them: a preempted raster thread holds up the
    whole frame. Seven interleaved rounds of the bench's turntable, against the render-only
    loop: PNG frames 1.40x at the same priority, 1.23x at nice 10; MP4 1.41 and 1.21x.
    SCHED_IDLE did no better (1.28, 1.30x) and would starve the clip on a machine busy
    with other work; at nice 10 it still gets about a tenth of a contended core. Linux
    only: elsewhere the call sets the whole process's priority, the renderer's too."""
    if not sys.platform.startswith("linux"):
        return
    try:
        current = os.getpriority(os.PRIO_PROCESS, 0)  # 0: this thread, on Linux
        os.setpriority(os.PRIO_PROCESS, 0, min(19, current + ENCODER_NICENESS))
    except OSError:  # pragma: no cover - a sandbox that forbids it
        pass


def render_frames(renderer: Renderer, scene: Scene, mesh: Mesh, cameras: Sequence[Camera],
                  sink: Callable[[np.ndarray], None]) -> None:
    """Render each camera's frame on ``renderer`` and hand it to ``sink`` on a second
    thread, so encoding overlaps the next frame's GL work. An error on either side stops
    both and is raised here."""
    bar = _progress(len(cameras))

    def frame(camera: Camera) -> np.ndarray:
        image = renderer.render(scene.with_settings(camera=camera), mesh)
        bar.update(1)
        return image

    try:
        overlapped(cameras, frame, sink, QUEUE_FRAMES, start=_below_the_renderer,
                   name="phongview-encoder")
    finally:
        bar.close()


def write_clip(renderer: Renderer, scene: Scene, mesh: Mesh, cameras: Sequence[Camera],
               output: Path, fps: float = 30.0, dither: bool = False) -> None:
    """Render ``cameras`` and write them to ``output`` as a clip, atomically: an error or
    Ctrl+C leaves no file, and no frames, behind."""
    check_buffered(output, len(cameras), scene.render.width, scene.render.height)
    writer: ClipWriter = open_clip(output, fps, dither, scene.render.color_space,
                                   scene.render.transparent)
    with writer:
        render_frames(renderer, scene, mesh, cameras, writer.add)


class ClipJob:
    """A clip rendered one frame at a time, for a caller with a loop of its own (the viewer
    renders a frame per turn of its event loop, so its window stays responsive)."""

    def __init__(self, scene: Scene, mesh: Mesh, cameras: Sequence[Camera], output: Path,
                 fps: float = 30.0) -> None:
        self.scene, self.mesh, self.cameras, self.output = scene, mesh, list(cameras), output
        self.writer = open_clip(output, fps, color_space=scene.render.color_space,
                                transparent=scene.render.transparent)
        self.done = 0

    def step(self, renderer: Renderer) -> bool:
        """Render and add the next frame; True once the clip is written."""
        try:
            camera = self.cameras[self.done]
            self.writer.add(renderer.render(self.scene.with_settings(camera=camera), self.mesh))
            self.done += 1
            if self.done == len(self.cameras):
                self.writer.finish()
                return True
            return False
        except BaseException:
            self.writer.abort()
            raise

    def abort(self) -> None:
        self.writer.abort()
