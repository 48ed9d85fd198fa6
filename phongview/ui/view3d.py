"""The viewer's 3D view: drawn into its own viewport beside the panel, only when what it shows
changes, at a cheaper level while the camera moves (``model.levels``), and logged frame by
frame (``--frame-log``).

A frame whose scene, level and mesh are those of the kept frame draws no scene: the kept
frame, still in the renderer's target, is presented again (``Renderer.present``) and the
panel drawn over it, which is all that a hover, a tooltip or typing costs. The camera is
moving while it has moved within ``SETTLE_S``; the first frame after that is the full one,
the pixels ``phongview render`` gives the saved scene.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np

from phongview.bench.compare import ERROR_SCALE, error_heat, error_levels
from phongview.geometry.mesh import Mesh
from phongview.geometry.simplify import SimplifiedCopy
from phongview.gl.renderer import Renderer
from phongview.model.levels import FACE_BUDGET, FULL, Level, LevelChooser
from phongview.model.sampling import SampleMean, passes_offsets
from phongview.scene.data import Scene
from phongview.scene.terms import term_scene

#: The split view's side that shows the full frame's error against the float64 reference
#: (as ``render --compare`` draws it: ``bench.compare.error_heat``).
ERROR_SIDE = "error"
__all__ = ["ERROR_SCALE", "ERROR_SIDE", "SETTLE_S", "View3D"]
#: The camera counts as still once it has not moved for this long (s): a wheel's steps and
#: a drag's pauses between events are motion, a held button over a still pointer is not.
SETTLE_S = 0.15
#: A still frame is refined by this many jittered passes, one a frame (render.samples where
#: the scene sets it): the full frame, then ever closer to the anti-aliased image.
REFINE_SAMPLES = 16


@dataclass(frozen=True)
class Shown:
    """What the kept frame shows: the scene at the view's size, the level, the mesh."""

    scene: Scene
    level: Level
    mesh: int  # id() of the mesh drawn


@dataclass(frozen=True)
class Kept:
    """The kept frame: the targets holding it (two in a split view: the scene's shading left
    of the divider, another mode right of it), as the renderer's draw count left them
    (another draw, a screenshot's or a recording's, may have drawn into one since)."""

    shown: Shown
    targets: tuple[Any, ...]
    draws: int
    split: str | None = None  # the right side's shading mode


class View3D:
    """The 3D view of one window: its kept frame, its levels, its frame log."""

    def __init__(self, renderer: Renderer, frame_log: Path | None = None,
                 face_budget: int = FACE_BUDGET) -> None:
        self.renderer = renderer
        #: the still frame's refinement: jittered passes averaged, one a frame
        self.refining: SampleMean | None = None
        self.face_budget = face_budget
        self.chooser = LevelChooser()
        self.kept: Kept | None = None
        self.moved_at = -math.inf
        self.copy = SimplifiedCopy()  # what moving frames draw of a big mesh
        self._log: IO[str] | None = open(frame_log, "w", buffering=1) if frame_log else None

    # -- the mesh and its simplified copy ---------------------------------------------------
    def set_mesh(self, mesh: Mesh) -> None:
        """A new mesh: its simplified copy begins, and what was measured is forgotten."""
        if self.copy.want(mesh, self.face_budget):
            self.chooser.forget()

    # -- motion -----------------------------------------------------------------------------
    def moved(self) -> None:
        """The camera moved by input (a drag, the wheel): a refinement stops."""
        self.moved_at = time.monotonic()
        self.refining = None

    def moving(self, now: float) -> bool:
        return now - self.moved_at < SETTLE_S

    def settles_in(self) -> float | None:
        """Seconds until the next frame is due without input: the full frame where a cheaper
        one is shown, or at once while the still frame is being refined; else None."""
        if self.kept is None:
            return None
        if self.kept.shown.level.full:
            return 0.0 if self._refines(self.kept.shown.scene, self.kept.split) else None
        return max(0.0, self.moved_at + SETTLE_S - time.monotonic())

    @staticmethod
    def passes(scene: Scene) -> int:
        """How many jittered passes refine a still frame: ``render.samples``, or
        ``REFINE_SAMPLES`` where the scene asks for one."""
        return scene.render.samples if scene.render.samples > 1 else REFINE_SAMPLES

    def _refines(self, scene: Scene, split: str | None) -> bool:
        """Whether the still frame takes another refining pass."""
        done = self.refining.count if self.refining is not None else 0
        return split is None and done < self.passes(scene)

    # -- drawing ----------------------------------------------------------------------------
    def level(self, now: float) -> Level:
        if not self.moving(now):
            return FULL
        self.chooser.simplified = self.copy.mesh is not None
        return self.chooser.moving(now)

    def update(self, scene: Scene, mesh: Mesh, split: str | None = None) -> dict[str, Any]:
        """Draw the scene into the kept frame unless it shows it already; what was done, for
        the frame log (``record``): ``view`` (whether the scene was drawn), the resolution,
        faces and MSAA drawn, ``full``, ``level``, and the split of the draw's time. With
        ``split`` (a shading mode), the same scene in that mode too, for the view's right side."""
        self.set_mesh(mesh)
        start = time.perf_counter()
        level = self.level(time.monotonic())
        wanted = Shown(scene, level, id(mesh))
        kept = self.kept
        fresh = kept is not None and kept.shown == wanted and kept.split == split and (
            kept.draws == self.renderer.draws)
        drawn: dict[str, Any] = {"view": not fresh}
        timing: dict[str, float] = {}
        if fresh and level.full and self._refines(scene, split):
            drawn.update(self._refine(scene, mesh, level), view=True)
        elif not fresh:
            self.refining = None
            target, facts = self._draw_scene(scene, mesh, level, timing)
            targets: tuple[Any, ...] = (target,)
            if split == ERROR_SIDE and level.full:  # while moving: no error image
                targets += (self._error_image(scene, mesh, target),)
            elif split is not None and split != ERROR_SIDE:  # the other mode, its own target
                other = dataclasses.replace(scene, render=dataclasses.replace(
                    scene.render, shading=split))
                targets += (self._draw_scene(other, mesh, level, {}, slot=1)[0],)
            drawn.update(facts)
            self.kept = Kept(wanted, targets, self.renderer.draws, split)
        described = level.describe(self._faces(level, mesh))
        if self.refining is not None and level.full:
            described += f", refining {self.refining.count}/{self.passes(scene)}"
        drawn.update(timing, full=level.full, level=described,
                     view_ms=(time.perf_counter() - start) * 1000)
        return drawn

    def _refine(self, scene: Scene, mesh: Mesh, level: Level) -> dict[str, Any]:
        """One more jittered pass of the still frame, averaged into the kept frame's image
        (``model.sampling``: after N passes it is ``phongview render --samples N``'s)."""
        from phongview.gl.uniforms import read_back

        assert self.kept is not None
        count = self.passes(scene)
        msaa = self.renderer.supported_samples(scene.render.msaa)
        if self.refining is None:
            self.refining = SampleMean(term_scene(scene).render.color_space == "srgb")
        offset = passes_offsets(count, msaa)[self.refining.count]
        self.renderer.jitter = (float(offset[0]), float(offset[1]))
        try:
            scratch, _ = self._draw_scene(scene, mesh, level, {}, slot=2)
            self.renderer.finish()
            self.refining.add(read_back(scratch))
        finally:
            self.renderer.jitter = None
        target = self.kept.targets[0]
        assert target.image is not None
        target.image.write(np.ascontiguousarray(self.refining.image()[::-1]).tobytes())
        self.kept = dataclasses.replace(self.kept, draws=self.renderer.draws)
        return {"refined": self.refining.count}

    def present(self, viewport: tuple[int, int, int, int], divider: float = 0.5) -> None:
        """Draw the kept frame into ``viewport`` of the bound framebuffer (GL pixels: x, y,
        width, height); a split one's two sides at ``divider`` (a fraction of the width),
        with a line between them."""
        if self.kept is None:
            return
        if len(self.kept.targets) == 1:
            self.renderer.present(self.kept.targets[0], viewport)
            return
        x, y, w, h = viewport
        cut = round(w * divider)
        ctx = self.renderer.ctx
        for target, (left, width) in zip(self.kept.targets, ((x, cut), (x + cut, w - cut)),
                                         strict=True):
            ctx.scissor = (left, y, max(width, 0), h)
            self.renderer.present(target, viewport)
        ctx.scissor = None
        line = 2.0 * divider - 1.0  # the divider, in clip space
        self.renderer.draw_lines([(np.array([[[line, -1.0, 0.0, 1.0], [line, 1.0, 0.0, 1.0]]]),
                                   (1.0, 1.0, 1.0))], viewport)

    def finished(self, frame: dict[str, Any], ms: float) -> None:
        """The window's frame that ``update`` began took ``ms`` in all (the panel and the swap
        too: the budget is the whole frame's): the level chooser learns from it."""
        if frame.get("view") and not frame.get("full", True) and self.kept is not None:
            self.chooser.measured(self.kept.shown.level, frame["view_ms"], ms,
                                  time.monotonic())

    def _faces(self, level: Level, mesh: Mesh) -> int:
        return self.copy.drawn(mesh, level.simplified).triangle_count

    def _draw_scene(self, scene: Scene, mesh: Mesh, level: Level, split: dict[str, float],
                    slot: int = 0) -> tuple[Any, dict[str, Any]]:
        scene = term_scene(scene)  # a term alone is drawn linear: a linear target
        r = scene.render
        width, height = level.size(r.width, r.height)
        msaa = r.msaa if level.msaa else 0
        at_level = dataclasses.replace(scene, render=dataclasses.replace(
            r, width=width, height=height, msaa=msaa))
        drawn_mesh = self.copy.drawn(mesh, level.simplified)
        target = self.renderer.target(width, height, msaa, r.color_space == "srgb", slot)
        self.renderer.draw(at_level, drawn_mesh, target, split=split)
        return target, {"width": width, "height": height, "faces": drawn_mesh.triangle_count,
                        "msaa": target.samples if target.samples > 1 else 0}

    def _error_image(self, scene: Scene, mesh: Mesh, drawn: Any) -> Any:
        """A target holding the error of ``drawn`` (the full frame) against the float64
        reference of ``scene``: the per-pixel maximum over RGB in 8-bit levels, white from
        ``ERROR_SCALE`` levels up (the reference has one sample a pixel: with MSAA the
        silhouette shows as well)."""
        from phongview.gl.uniforms import read_back
        from phongview.model.reference import render_reference

        grey = error_heat(error_levels(read_back(drawn), render_reference(scene, mesh).rgba))
        rgba = np.dstack([grey, grey, grey, np.full_like(grey, 255)])
        w, h = drawn.size
        target = self.renderer.target(w, h, 0, False, slot=1)
        assert target.image is not None
        target.image.write(np.ascontiguousarray(rgba[::-1]).tobytes())
        return target

    def record(self, frame: dict[str, Any]) -> None:
        """One line of the frame log: ``t`` (monotonic s), ``ms``, whether the view was
        drawn, its resolution, faces and MSAA, whether it is the full frame, the split."""
        if self._log is not None:
            self._log.write(json.dumps({"t": round(time.monotonic(), 6), **frame}) + "\n")

    def close(self) -> None:
        if self._log is not None:
            self._log.close()
            self._log = None
