"""``phongview view``: a glfw window that draws the scene with the core renderer and edits it
with Dear ImGui sliders. Writes no shading or camera maths of its own.

The loop is driven by events: an idle window blocks in glfw's wait and draws nothing;
input draws a few frames (ImGui settles hover and active states over a frame or two).
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import logging
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import glfw  # noqa: I001
import imgui_bundle  # noqa: F401  -- first: it points pyGLFW at its bundled GLFW library
import numpy as np
from imgui_bundle import imgui

from phongview.errors import PhongviewError
from phongview.geometry.mesh import Mesh
from phongview.gl.clips import ClipJob
from phongview.gl.context import attach_to_current_context
from phongview.gl.renderer import Renderer
from phongview.io.loading import load_mesh
from phongview.io.output import save_scene, write_image
from phongview.io.surfaces import mesh_stem
from phongview.model.aids import clip_plane
from phongview.model.framing import frame_points, nearest_axis, view_axes
from phongview.model.motion import turntable_cameras
from phongview.model.orbit import Orbit
from phongview.report import SUCCESS, Stopped, signals_handled
from phongview.scene.data import UP_AXIS_NAMES, Camera, Scene
from phongview.scene.file import load_scene
from phongview.scene.options import SceneOptions
from phongview.scene.terms import encoding_of
from phongview.ui.panel import PANEL_WIDTH, PanelState, draw_panel
from phongview.ui.probing import CLICK_PX, PickView, ProbeView, draw_labels
from phongview.ui.swap import Rect, Swapper
from phongview.ui.view3d import View3D
from phongview.ui.window import PANEL_BACKDROP, create_window, title_of, window_size

log = logging.getLogger("phongview")

FRAMES_AFTER_INPUT = 3
DIVIDER_PX = 6.0  # a press this near the split view's divider drags it
SIGNAL_CHECK_S = 0.25  # how often an idle window wakes to see whether a signal came
QUIT_CONFIRM_S = 5.0  # a second Esc within this many seconds quits with unsaved changes
#: E cycles the edges: off, every triangle's, the feature edges, off.
EDGE_CYCLE = {"off": "all", "all": "feature", "feature": "off"}
RECORD_FRAMES = 72  # a turntable from the viewer: 72 frames, 2.4 s at 30 fps
class Viewer:
    """One window, one scene. Keys and mouse gestures go through tables, not if-chains."""

    def __init__(self, scene: Scene, scene_path: Path | None, save_path: Path | None,
                 show_panel: bool = True, size: tuple[int, int] | None = None,
                 scene_for: Callable[[Path], Scene] = Scene.from_mesh,
                 frame_log: Path | None = None) -> None:
        self.scene, self.scene_path, self.save_path = scene, scene_path, save_path
        #: the scene a dropped mesh starts with: what ``phongview view MESH`` would show
        self.scene_for = scene_for
        #: what last asked to be confirmed over unsaved changes (quitting, a dropped file),
        #: and when: the same again within QUIT_CONFIRM_S goes ahead
        self.asked: tuple[object, float] | None = None
        self.interrupted: int | None = None  # the signal that asked to stop, if any
        self.show_panel = show_panel
        self.state = PanelState()
        self.pending = FRAMES_AFTER_INPUT
        self.drag: str | None = None  # "orbit" or "pan" while a button is held
        self.closing_popups = False  # Esc was pressed over an open list: closed next frame
        self.pressed_at: tuple[float, float] | None = None  # where a left press began
        self.probing = ProbeView()  # what a click on the model probed
        self.divider = 0.5  # the split view's divider, a fraction of the view's width
        self.cursor = (0.0, 0.0)      # the last position the cursor events reported
        assert scene.mesh is not None
        mesh = load_mesh(scene.mesh)  # before the window: a bad file fails in one line
        self.window = create_window(title_of(scene), size or window_size(scene, show_panel))
        self.renderer = Renderer(attach_to_current_context())
        self.picking = PickView(self.renderer)  # picked points; two shift-clicks measured
        self.view = View3D(self.renderer, frame_log)
        self.swapper = Swapper(self.window)
        self.exposed = True  # the whole window is to be shown again (first frame, resize)
        self.mesh = self._load(scene, mesh)
        self.home = self.camera = self._initial_camera()
        self.up_axis = nearest_axis(self.camera.up)  # the orbit's turntable axis
        self.saved = self.frame_scene()  # what a save or load last matched: for "unsaved"
        self.recording: ClipJob | None = None  # a turntable being written, a frame a turn
        self._install_callbacks()
        imgui.create_context()
        imgui.get_io().set_ini_filename("")
        window_address = ctypes.cast(self.window, ctypes.c_void_p).value or 0
        imgui.backends.glfw_init_for_opengl(window_address, True)  # chains to ours
        imgui.backends.opengl3_init("#version 330")

    def _say(self, text: str, level: int = logging.INFO) -> None:
        """A message for the panel (an error's begins ``error:``), and for the terminal at
        ``level``, where --hide-panel shows nothing; each once: a draw that fails says so
        every frame."""
        shown = f"error: {text}" if level >= logging.ERROR else text
        if shown != self.state.message:
            self.state.message = shown
            log.log(level, "%s", text)

    # -- scene and camera ------------------------------------------------------------------
    def _load(self, scene: Scene, mesh: Mesh | None = None) -> Mesh:
        assert scene.mesh is not None
        mesh = mesh or self.renderer.meshes.get(scene.mesh)
        self.state.triangles = mesh.triangle_count
        self.state.described = mesh.described()
        self.state.file_material = mesh.surfaces[0].material
        self.state.file_materials = len({surface.material for surface in mesh.surfaces})
        self.state.warnings = mesh.warnings
        self.state.bounds = mesh.view_bounds
        for note in mesh.warnings:  # as phongview render prints them
            log.warning("%s", note)
        return mesh

    def panel_docked(self) -> bool:
        """Whether the panel takes its strip of the window (a window too narrow for both
        gives the view all of it, the panel over it)."""
        width, _ = glfw.get_window_size(self.window)
        return self.show_panel and width > 2 * PANEL_WIDTH

    def viewport(self) -> tuple[int, int, int, int]:
        """The 3D view's part of the window in framebuffer pixels (x, y, width, height; GL's
        y up): right of the docked panel, or all of it."""
        fb_w, fb_h = glfw.get_framebuffer_size(self.window)
        win_w, _ = glfw.get_window_size(self.window)
        left = round(PANEL_WIDTH * fb_w / max(win_w, 1)) if self.panel_docked() else 0
        return left, 0, max(fb_w - left, 1), max(fb_h, 1)

    def _aspect(self) -> float:
        _, _, w, h = self.viewport()
        return w / h

    def _initial_camera(self) -> Camera:
        """The scene's camera exactly as given, or the automatic framing (``--view``,
        ``[framing]``) of the view's viewport, about the model's centre: the camera
        ``phongview render`` uses at the viewport's size."""
        if self.scene.camera is not None:
            return self.scene.camera
        return frame_points(self.mesh.view_points,
                            *view_axes(self.scene.framing.view, self.scene.framing.up),
                            aspect=self._aspect())

    def _orbit(self) -> Orbit:
        return Orbit.from_camera(self.camera, self.up_axis)

    def frame_scene(self) -> Scene:
        """The scene as the view shows it: the current camera, the viewport's size."""
        _, _, w, h = self.viewport()
        render = dataclasses.replace(self.scene.render, width=w, height=h)
        return dataclasses.replace(self.scene, camera=self.camera, render=render)

    def open_file(self, path: Path) -> None:
        """Load a dropped file: a scene file replaces the scene; a mesh starts the scene
        ``phongview view MESH`` would (its own material, the camera rig), and Ctrl+S then
        writes <mesh>.toml, not over the scene file the session began with. Over unsaved
        changes, only a second drop of the same file within QUIT_CONFIRM_S opens it."""
        if not self._confirmed(path, f"unsaved changes: drop {path.name} again to open it "
                               "without saving, Ctrl+S to save"):
            return
        try:
            if path.suffix.lower() == ".toml":
                scene = load_scene(path)
                if scene.mesh is None:
                    raise PhongviewError(f"{path.name} has no [mesh] table: nothing to show")
                scene_path: Path | None = path
            else:
                scene, scene_path = self.scene_for(path), None
            self.mesh = self._load(scene)
        except PhongviewError as exc:  # shown in the window; the session goes on
            self._say(str(exc), logging.ERROR)
            return
        self.scene, self.scene_path = scene, scene_path
        self.home = self.camera = self._initial_camera()
        self.up_axis = nearest_axis(self.camera.up)
        self.saved = self.frame_scene()
        glfw.set_window_title(self.window, title_of(scene))
        self._say(f"loaded {path.name}")

    # -- actions (the key map) -------------------------------------------------------------
    def save(self) -> None:
        """Ctrl+S: to --save, else the loaded scene file, else <mesh>.toml in the current
        folder (as F12's screenshots; the model's folder may be someone else's, or read-only).
        The mesh path in it is relative to the scene file."""
        stem = _stem(self.scene)
        path = (self.save_path or self.scene_path or Path.cwd() / f"{stem}.toml").resolve()
        try:
            scene = self.frame_scene()
            save_scene(scene, path)
            self.saved = scene
            self._say(f"saved {path}", SUCCESS)
        except PhongviewError as exc:
            self._say(str(exc), logging.ERROR)

    def unsaved(self) -> bool:
        return self.frame_scene() != self.saved

    def request_quit(self) -> None:
        """Esc (or the window's close button): quit, but with unsaved changes only when asked
        twice within QUIT_CONFIRM_S; the first time the panel says so."""
        quits = self._confirmed("quit", "unsaved changes: press Esc again to quit without "
                                "saving, Ctrl+S to save")
        glfw.set_window_should_close(self.window, quits)

    def _confirmed(self, what: object, prompt: str) -> bool:
        """Whether ``what`` goes ahead: at once without unsaved changes, else only when it
        is asked for again within QUIT_CONFIRM_S (the first time, the panel says ``prompt``)."""
        now = time.monotonic()
        if not self.unsaved() or (self.asked is not None and self.asked[0] == what
                                  and now - self.asked[1] <= QUIT_CONFIRM_S):
            self.asked = None
            return True
        self.asked = (what, now)
        self._say(prompt, logging.WARNING)
        return False

    def screenshot(self) -> None:
        stem = _stem(self.scene)
        path = Path.cwd() / f"{stem}-screenshot.png"
        try:
            scene = self.frame_scene()
            write_image(path, self.renderer.render(scene, self.mesh), encoding_of(scene),
                        scene.render.transparent)
            self._say(f"screenshot {path}", SUCCESS)
        except PhongviewError as exc:
            self._say(str(exc), logging.ERROR)

    def cycle_up(self) -> None:
        """U: the next up axis, and the model framed again about it."""
        up = UP_AXIS_NAMES[(UP_AXIS_NAMES.index(self.up_axis) + 2) % len(UP_AXIS_NAMES)]
        self.camera, self.up_axis = self._orbit().with_up(up).camera(), up
        self.frame_model()
        self._say(f"up axis {up}")

    def frame_model(self) -> None:
        """F: the same direction, moved so the model fills the view, about its centre."""
        self.camera = self._orbit().fit(self.mesh.view_points, self._aspect()).camera()

    def toggle_panel(self) -> None:
        """Tab: the panel hidden (the view takes the whole window) or shown, and the model
        framed again in the view's new shape."""
        self.show_panel = not self.show_panel
        self.frame_model()

    def record(self) -> None:
        """T, or the panel's button: a turntable of the scene as the window shows it (the
        panel's settings, the window's size), from the current camera's direction and
        elevation, to <mesh>-turntable.gif in the current folder."""
        if self.recording is not None:
            return
        scene = self.frame_scene()
        direction = tuple(np.subtract(self.camera.position, self.camera.target))
        cameras = turntable_cameras(self.mesh.view_points, RECORD_FRAMES, up=self.up_axis,
                                    aspect=scene.render.width / scene.render.height,
                                    fov_y_deg=self.camera.fov_y, direction=direction)
        output = (Path.cwd() / f"{_stem(self.scene)}-turntable.gif").resolve()
        try:
            self.recording = ClipJob(scene, self.mesh, cameras, output)
        except PhongviewError as exc:
            self._say(str(exc), logging.ERROR)

    def _record_step(self) -> None:
        job = self.recording
        assert job is not None
        try:
            finished = job.step(self.renderer)
        except PhongviewError as exc:
            self.recording = None
            self._say(str(exc), logging.ERROR)
            return
        if finished:
            self.recording = None
            self._say(f"wrote {job.output}", SUCCESS)
        else:
            self._say(f"recording {job.done}/{len(job.cameras)} to {job.output.name}")

    def _keys(self) -> dict[tuple[int, bool], Callable[[], None]]:
        return {
            (glfw.KEY_F, False): self.frame_model,
            (glfw.KEY_R, False): lambda: setattr(self, "camera", self.home),
            (glfw.KEY_U, False): self.cycle_up,
            (glfw.KEY_TAB, False): self.toggle_panel,
            (glfw.KEY_F12, False): self.screenshot,
            (glfw.KEY_T, False): self.record,
            (glfw.KEY_S, True): self.save,
            (glfw.KEY_ESCAPE, False): self.request_quit,
            (glfw.KEY_E, False): lambda: self._aid(edges=EDGE_CYCLE[self.scene.aids.edges]),
            (glfw.KEY_G, False): lambda: self._aid(grid=not self.scene.aids.grid),
            (glfw.KEY_X, False): lambda: self._aid(axes=not self.scene.aids.axes),
            (glfw.KEY_C, False): lambda: self._aid(
                clip=None if self.scene.aids.clip is not None else "x"),
        }

    def _aid(self, **change: Any) -> None:
        """An aid switched by its key (``scene.data.Aids``): a new variant, drawn next."""
        self._apply(dataclasses.replace(self.scene,
                                        aids=dataclasses.replace(self.scene.aids, **change)))

    def move_section(self, dy: float) -> None:
        """Ctrl-drag: the section plane along its normal, the view's height a model extent."""
        plane = clip_plane(self.scene.aids, self.mesh.view_bounds)
        if plane is None:
            return
        lo, hi = self.mesh.view_bounds
        _, height = glfw.get_window_size(self.window)
        plane[3] += dy / max(height, 1) * float(np.linalg.norm(hi - lo))
        self._aid(clip=tuple(float(v) for v in plane))

    # -- input -----------------------------------------------------------------------------
    def _install_callbacks(self) -> None:
        w = self.window
        glfw.set_key_callback(w, self._on_key)
        glfw.set_mouse_button_callback(w, self._on_button)
        glfw.set_cursor_pos_callback(w, self._on_cursor)
        glfw.set_scroll_callback(w, self._on_scroll)
        glfw.set_drop_callback(w, self._on_drop)  # type: ignore[arg-type]
        glfw.set_window_close_callback(w, lambda *_: self.request_quit())
        glfw.set_framebuffer_size_callback(w, lambda *_: self._expose())
        glfw.set_window_refresh_callback(w, lambda *_: self._expose())

    def _on_drop(self, window: Any, paths: list[str]) -> None:
        self._wake()
        self.open_file(Path(paths[0]))

    def _wake(self) -> None:
        self.pending = FRAMES_AFTER_INPUT

    def _expose(self) -> None:
        """The window was resized or uncovered: its next frame is shown whole."""
        self.exposed = True
        self._wake()

    def _panel_has(self, what: str) -> bool:
        return self.show_panel and bool(getattr(imgui.get_io(), what))

    def _on_key(self, window: Any, key: int, scancode: int, action: int, mods: int) -> None:
        self._wake()
        tab = key == glfw.KEY_TAB  # Tab always toggles, even with a widget focused
        if action != glfw.PRESS or (self._panel_has("want_capture_keyboard") and not tab):
            return
        popup = self.show_panel and imgui.is_popup_open(
            "", imgui.PopupFlags_.any_popup_id | imgui.PopupFlags_.any_popup_level)
        if popup and key == glfw.KEY_ESCAPE:  # a list or a colour picker: Esc closes it
            self.closing_popups = True  # (ImGui leaves a combo's list open on Esc)
            return
        if popup or (self.show_panel and imgui.is_any_item_active()):
            return  # an edit or a popup: the key is theirs, not an action's
        action_for = self._keys().get((key, bool(mods & glfw.MOD_CONTROL)))
        if action_for is not None:
            action_for()

    def _on_button(self, window: Any, button: int, action: int, mods: int) -> None:
        self._wake()
        if action == glfw.RELEASE:
            pressed, self.pressed_at = self.pressed_at, None
            clicked = pressed is not None and bool(
                np.hypot(*np.subtract(self.cursor, pressed)) < CLICK_PX)
            if clicked and self.drag == "orbit":
                self.probe_click(*self.cursor)  # a click, not a drag: probe there
            elif clicked and self.drag == "pan" and button == glfw.MOUSE_BUTTON_LEFT:
                self.measure_click(*self.cursor)  # a shift-click: a point to measure
            self.drag = None
            return
        if self._panel_has("want_capture_mouse") or not self._over_view():
            return  # the mouse over the panel never moves the camera
        self.pressed_at = self.cursor
        pan = button in (glfw.MOUSE_BUTTON_RIGHT, glfw.MOUSE_BUTTON_MIDDLE) or bool(
            mods & glfw.MOD_SHIFT)
        self.drag = "pan" if pan else "orbit"
        if mods & glfw.MOD_CONTROL and self.scene.aids.clip is not None:
            self.drag = "section"  # moves the section plane, not the camera
        if self.split() and not pan and abs(self.cursor[0] - self._divider_x()) <= DIVIDER_PX:
            self.drag = "divider"  # the split view's divider, not the camera

    def _on_cursor(self, window: Any, x: float, y: float) -> None:
        # Deltas between reported events: glfw.get_cursor_pos would read the pointer *now*,
        # ahead of the queued events.
        self._wake()
        x0, y0 = self.cursor
        self.cursor = (x, y)
        if self.drag == "divider":
            left = PANEL_WIDTH if self.panel_docked() else 0
            width = max(glfw.get_window_size(window)[0] - left, 1)
            self.divider = min(max((x - left) / width, 0.0), 1.0)
            self.exposed = True  # the view is shown again, split elsewhere
        elif self.drag == "orbit":
            self.camera = self._orbit().rotate(x - x0, y - y0).camera()
            self.view.moved()
        elif self.drag == "section":
            self.move_section(y0 - y)
        elif self.drag == "pan":
            _, height = glfw.get_window_size(window)
            self.camera = self._orbit().pan(x - x0, y - y0, max(height, 1)).camera()
            self.view.moved()

    def _view_pixel(self, x: float, y: float) -> tuple[int, int]:
        """The view's pixel (row 0 at the top) under the window point (x, y)."""
        left, _, _, _ = self.viewport()
        fb_w, _ = glfw.get_framebuffer_size(self.window)
        scale = fb_w / max(glfw.get_window_size(self.window)[0], 1)
        return int((x * scale) - left), int(y * scale)

    def probe_click(self, x: float, y: float) -> None:
        """Probe and pick the model under the window pixel (x, y): the numbers in the panel
        (and the pick on stderr), the vectors over the view (``ui.probing``)."""
        px, py = self._view_pixel(x, y)
        said = self.probing.at(self.frame_scene(), self.mesh, px, py)
        self.state.probe = self.probing.probe.lines() if self.probing.probe else []
        found = self.picking.at(self.frame_scene(), self.mesh, px, py)
        self.state.pick = found.lines() if found else []
        for line in self.state.pick:
            log.log(SUCCESS, "%s", line)
        self._say(said)
        self.exposed = True  # the arrows are drawn over the whole view

    def measure_click(self, x: float, y: float) -> None:
        """Shift-click: the second of two points gives their distance, and a line between
        them over the view."""
        px, py = self._view_pixel(x, y)
        said = self.picking.measure(self.frame_scene(), self.mesh, px, py)
        self.state.measure = said
        log.log(SUCCESS, "%s", said)
        self.exposed = True

    def split(self) -> str | None:
        """The split view's right side (a shading mode), or None."""
        return None if self.state.split == "off" else self.state.split

    def _divider_x(self) -> float:
        """The split view's divider, in window pixels from the left."""
        left = PANEL_WIDTH if self.panel_docked() else 0
        return left + self.divider * (glfw.get_window_size(self.window)[0] - left)

    def _over_view(self) -> bool:
        """Whether the cursor is over the 3D view (not over the docked panel's strip)."""
        return not self.panel_docked() or self.cursor[0] >= PANEL_WIDTH

    def _on_scroll(self, window: Any, dx: float, dy: float) -> None:
        self._wake()
        if not self._panel_has("want_capture_mouse") and self._over_view():
            lo, hi = self.mesh.view_bounds
            self.camera = self._orbit().zoom(dy, float(np.linalg.norm(hi - lo))).camera()
            self.view.moved()

    # -- drawing ---------------------------------------------------------------------------
    def draw(self) -> None:
        """One frame: the panel laid out, the scene drawn again only if what the view shows
        changed, then shown: the whole window, or, where only the panel's windows changed,
        just them (``swap.Swapper``: the view is neither presented nor copied again)."""
        start = time.perf_counter()
        self._lay_out_panel()
        scene = self.frame_scene()
        frame: dict[str, Any] = {"view": False}
        try:
            frame = self.view.update(scene, self.mesh, self.split())
            if frame["view"]:
                self.state.view_ms = frame["view_ms"]
            self.state.level = frame["level"]
        except PhongviewError as exc:
            self._say(str(exc), logging.ERROR)
        damage = self.swapper.damage()
        whole = (self.exposed or frame["view"] or not self.swapper.partial
                 or self._reaches_view(damage))
        panel_start = time.perf_counter()
        self._compose(whole, damage)
        self.renderer.finish()
        swap_start = time.perf_counter()
        frame["shown"] = self.swapper.show(None if whole else damage)
        self.exposed = False
        end = time.perf_counter()
        self.state.frame_ms = (end - start) * 1000.0
        self.view.finished(frame, self.state.frame_ms)
        self.view.record({**frame, "ms": round(self.state.frame_ms, 3),
                          "panel_ms": round((swap_start - panel_start) * 1000, 3),
                          "swap_ms": round((end - swap_start) * 1000, 3)})

    def _reaches_view(self, damage: Rect | None) -> bool:
        """Whether the panel's windows (a list, a tooltip) cover part of the view."""
        return damage is not None and damage[2] > (PANEL_WIDTH if self.panel_docked() else 0)

    def _compose(self, whole: bool, damage: Rect | None) -> None:
        """The back buffer: cleared (all of it, or the damaged part), the view presented
        where the whole window is shown, the panel's windows over it."""
        ctx = self.renderer.ctx
        ctx.screen.use()
        fb_w, fb_h = glfw.get_framebuffer_size(self.window)
        ctx.viewport = (0, 0, fb_w, fb_h)
        if whole:
            ctx.clear(*PANEL_BACKDROP)
            self.view.present(self.viewport(), self.divider)
            if self.probing.probe is not None:  # its vectors, over the shaded model
                self.renderer.draw_lines(self.probing.lines(self.frame_scene(), self.mesh),
                                         self.viewport())
            if self.picking.marked:  # the measured points and the line between them
                self.renderer.draw_lines(self.picking.lines(self.frame_scene(), self.mesh),
                                         self.viewport())
            ctx.screen.use()
            ctx.viewport = (0, 0, fb_w, fb_h)
        elif damage is not None:
            ctx.scissor = self.swapper.gl_rect(damage)
            ctx.clear(*PANEL_BACKDROP)
            ctx.scissor = None
        imgui.backends.opengl3_render_draw_data(imgui.get_draw_data())

    def _lay_out_panel(self) -> None:
        """This frame's panel: laid out (an edit applied to the scene now, so this frame
        shows it), drawn later by ``_compose``."""
        imgui.backends.opengl3_new_frame()
        imgui.backends.glfw_new_frame()
        imgui.new_frame()
        if self.closing_popups:
            imgui.internal.close_popups_except_modals()
            self.closing_popups = False
        if self.show_panel:
            _, win_h = glfw.get_window_size(self.window)
            shown = dataclasses.replace(self.scene, camera=self.camera)  # its fov slider
            edited = draw_panel(shown, self.state, win_h)
            if edited != shown:
                self.camera = edited.camera or self.camera
                self._apply(dataclasses.replace(edited, camera=self.scene.camera))
        if self.probing.probe is not None:
            left, _, _, _ = self.viewport()
            scale = glfw.get_framebuffer_size(self.window)[0] / max(
                glfw.get_window_size(self.window)[0], 1)
            draw_labels(self.probing, self.frame_scene(), self.mesh, (left / scale, 0.0),
                        scale, imgui)
        imgui.render()

    def _apply(self, edited: Scene) -> None:
        if edited.mesh != self.scene.mesh:  # a new normals mode: the mesh is rebuilt once
            try:
                self.mesh = self._load(edited)
            except PhongviewError as exc:
                self._say(str(exc), logging.ERROR)
                return
        self.scene = edited

    def run(self) -> int:
        with _signals_noted(self):
            return self._loop()

    def _loop(self) -> int:
        while not glfw.window_should_close(self.window):
            settles = self.view.settles_in()
            if self.pending > 0 or self.recording is not None:
                glfw.poll_events()
            else:  # idle: block until input (or a signal's next check, or the full frame)
                glfw.wait_events_timeout(SIGNAL_CHECK_S if settles is None else
                                         min(SIGNAL_CHECK_S, settles))
            if self.view.settles_in() == 0.0:  # the camera has stopped: the full frame
                self.pending = max(self.pending, 1)
            if self.interrupted is not None:
                break
            if self.recording is not None:  # one frame of the clip a turn: still responsive
                self._record_step()
                self.pending = max(self.pending, 1)
            if self.pending > 0:
                self.draw()
                self.pending -= 1
            if self.state.record_requested:
                self.state.record_requested = False
                self.record()
        if self.recording is not None:
            self.recording.abort()  # quit mid-clip: nothing half-written
        if self.interrupted is not None:  # as the CLI reports Ctrl+C and SIGTERM
            raise Stopped(self.interrupted)
        return 0

    def close(self) -> None:
        imgui.backends.opengl3_shutdown()
        imgui.backends.glfw_shutdown()
        imgui.destroy_context()
        self.view.close()
        self.renderer.release()
        glfw.destroy_window(self.window)
        glfw.terminate()


def _signals_noted(viewer: Viewer) -> contextlib.AbstractContextManager[None]:
    """Ctrl+C, SIGTERM and SIGHUP noted for the loop to end on. Python runs a handler only
    between bytecodes: in glfw's wait it ran at the next input, inside a ctypes callback
    that swallowed its KeyboardInterrupt, so Ctrl+C left an idle viewer running."""
    def note(signum: int, frame: object) -> None:
        viewer.interrupted = signum
        glfw.post_empty_event()

    return signals_handled(note, ("SIGINT", "SIGTERM", "SIGHUP"))


def _stem(scene: Scene) -> str:
    assert scene.mesh is not None
    return mesh_stem(scene.mesh.path)


@dataclasses.dataclass(frozen=True)
class ViewerOptions:
    """What ``phongview view`` is asked: the scene (``scene.options``), where Ctrl+S writes,
    and whether the panel starts hidden."""

    scene: SceneOptions = dataclasses.field(default_factory=SceneOptions)
    save: str | None = None
    hide_panel: bool = False
    frame_log: str | None = None  # a JSON line per drawn frame (View3D.record)


def run_viewer(options: ViewerOptions) -> int:
    scene = options.scene.resolve()
    viewer = Viewer(scene, Path(options.scene.scene) if options.scene.scene else None,
                    Path(options.save) if options.save else None,
                    show_panel=not options.hide_panel, size=options.scene.size,
                    scene_for=lambda path: options.scene.for_mesh(path).resolve(),
                    frame_log=Path(options.frame_log) if options.frame_log else None)
    try:
        return viewer.run()
    finally:
        viewer.close()
