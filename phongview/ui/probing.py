"""The viewer's probe: a click on the model shows the Phong model at that point (the float64
reference's ``model.probe``), its numbers in the panel and its vectors as labelled arrows over
the shaded model: N, V, and each light's L and R (H with Blinn's lobe). The arrows are drawn
from the probed surface point with the current camera, so they stay on it while it orbits.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from phongview.geometry.mesh import Mesh
from phongview.model.pick import Pick, distance, pick_at
from phongview.model.probe import NoSurface, Probe, probe_reference
from phongview.model.transforms import clip_from_world
from phongview.scene.data import Scene

#: An arrow's length, as a fraction of the model's extent (its view bounds' diagonal).
ARROW_FRACTION = 0.2
#: Linear colours, written as they are: N white, V cyan, L yellow, R (or H) red.
COLORS: dict[str, tuple[float, float, float]] = {
    "N": (1.0, 1.0, 1.0), "V": (0.2, 0.8, 1.0), "L": (1.0, 0.85, 0.1), "R": (1.0, 0.3, 0.25)}
#: A click is a press and release within this many window pixels (else it is a drag).
CLICK_PX = 3.0


class ProbeView:
    """What the viewer's probe shows: the probe, and its arrows."""

    def __init__(self) -> None:
        self.probe: Probe | None = None

    def at(self, scene: Scene, mesh: Mesh, x: int, y: int) -> str:
        """Probe the view's pixel (x, y) (row 0 at the top) of ``scene`` (at the view's
        size, with its camera); what the panel says."""
        try:
            self.probe = probe_reference(scene, mesh, x, y)
        except (NoSurface, ValueError) as exc:
            self.probe = None
            return str(exc)
        return f"probe at {x},{y}: point " + ", ".join(f"{c:.6g}" for c in self.probe.point)

    def arrows(self, mesh: Mesh) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """(label, start, end) of each vector, in world space."""
        if self.probe is None:
            return []
        lo, hi = mesh.view_bounds
        length = ARROW_FRACTION * float(np.linalg.norm(hi - lo))
        P = np.asarray(self.probe.point)
        out = [("N", P, P + length * np.asarray(self.probe.N)),
               ("V", P, P + length * np.asarray(self.probe.V))]
        for light in self.probe.lights:
            out.append((f"L{light.index}", P, P + length * np.asarray(light.L)))
            out.append((f"R{light.index}", P, P + length * np.asarray(light.lobe_vector)))
        return out

    def lines(self, scene: Scene, mesh: Mesh
              ) -> list[tuple[np.ndarray, tuple[float, float, float]]]:
        """The arrows as clip-space segments (shaft and head) by colour, for
        ``Renderer.draw_lines``, with ``scene``'s camera and size."""
        assert scene.camera is not None
        clip_from = clip_from_world(scene.camera, mesh.view_bounds, scene.render.width,
                                    scene.render.height)
        out = []
        for label, start, end in self.arrows(mesh):
            shaft = end - start
            side = np.cross(shaft, np.asarray(scene.camera.position) - end)
            side = side / (np.linalg.norm(side) or 1.0) * 0.08 * np.linalg.norm(shaft)
            back = end - 0.2 * shaft
            points = np.array([start, end, end, back + side, end, back - side])
            clip = np.c_[points, np.ones(len(points))] @ clip_from.T
            out.append((clip.reshape(-1, 2, 4), COLORS[label[0]]))
        return out

    def labels(self, scene: Scene, mesh: Mesh) -> list[tuple[str, float, float]]:
        """(label, x, y) of each arrow's tip in the view's pixels (row 0 at the top); tips
        behind the camera left out."""
        assert scene.camera is not None
        clip_from = clip_from_world(scene.camera, mesh.view_bounds, scene.render.width,
                                    scene.render.height)
        out = []
        for label, _, end in self.arrows(mesh):
            x, y, _, w = clip_from @ np.r_[end, 1.0]
            if w > 0:
                out.append((label, (x / w + 1) / 2 * scene.render.width,
                            (1 - y / w) / 2 * scene.render.height))
        return out


#: The measured points' marks and the line between them: linear yellow, written as it is.
MEASURE_COLOR = (1.0, 0.85, 0.1)


class PickView:
    """The viewer's picks: a click's point (``model.pick``, from the renderer's depth), and
    the two points that shift-clicks measure."""

    def __init__(self, renderer: Any) -> None:
        self.renderer = renderer
        self.marked: list[Pick] = []

    def at(self, scene: Scene, mesh: Mesh, x: int, y: int) -> Pick | None:
        """The pick at the view's pixel (x, y) of ``scene`` (at the view's size)."""
        if not (0 <= x < scene.render.width and 0 <= y < scene.render.height):
            return None
        depth, _ = self.renderer.render_aovs(scene, mesh)
        return pick_at(scene, mesh, x, y, float(depth[y, x]))

    def measure(self, scene: Scene, mesh: Mesh, x: int, y: int) -> str:
        """A shift-click: the first point, or the second and the distance (a third starts
        again). What the panel says."""
        found = self.at(scene, mesh, x, y)
        if found is None:
            return f"measure: no surface at pixel {x},{y}"
        self.marked = [found] if len(self.marked) != 1 else [self.marked[0], found]
        point = ", ".join(f"{c:.6g}" for c in found.point)
        if len(self.marked) == 1:
            return f"measure: from ({point}); shift-click a second point"
        return f"distance {distance(*self.marked):.6g} (to {point})"

    def lines(self, scene: Scene, mesh: Mesh
              ) -> list[tuple[np.ndarray, tuple[float, float, float]]]:
        """Each marked point's cross and the line between two, as clip-space segments."""
        assert scene.camera is not None
        clip_from = clip_from_world(scene.camera, mesh.view_bounds, scene.render.width,
                                    scene.render.height)
        out = []
        clips = [clip_from @ np.r_[pick.point, 1.0] for pick in self.marked]
        for c in clips:
            dx, dy = 6.0 / scene.render.width * c[3], 6.0 / scene.render.height * c[3]
            cross = np.array([[c - (dx, 0, 0, 0), c + (dx, 0, 0, 0)],
                              [c - (0, dy, 0, 0), c + (0, dy, 0, 0)]])
            out.append((cross, MEASURE_COLOR))
        if len(clips) == 2:
            out.append((np.array([[clips[0], clips[1]]]), MEASURE_COLOR))
        return out


def draw_labels(probing: ProbeView, scene: Scene, mesh: Mesh, offset: tuple[float, float],
                scale: float, imgui: Any) -> None:
    """The arrows' labels on ImGui's foreground (window pixels: ``offset`` the view's corner,
    ``scale`` the view's pixels a window pixel)."""
    draw = imgui.get_foreground_draw_list()
    for label, x, y in probing.labels(scene, mesh):
        color = imgui.get_color_u32((*COLORS[label[0]], 1.0))
        draw.add_text(imgui.ImVec2(offset[0] + x / scale + 4, offset[1] + y / scale - 8),
                      color, label)
