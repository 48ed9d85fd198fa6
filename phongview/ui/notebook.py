"""``phongview.show(obj, **settings)``: a live notebook view, rendered on the kernel's side by
the same ``Renderer`` (EGL, headless: it works on a remote server with no display).

Built on jupyter_rfb (vispy's remote frame buffer, an anywidget) and ipywidgets controls: no
frame protocol of ours. jupyter_rfb throttles frames (at most ``max_buffered_frames`` in
flight), so a fast drag never queues more than it can draw; while the pointer is down the
frames are drawn at the viewer's moving level (``model.levels``: no MSAA, the finest
resolution that the last frames' times fit in the 33 ms budget, a simplified mesh over the
face budget), and at full quality when it is released.
The state is a ``Scene``: ``.scene`` reads and sets it, ``.save(path)`` writes a scene file
that ``phongview render --scene`` turns into the view's image, ``.snapshot()`` returns that
image as an array (drawing it when no frame has been drawn since the last change, so it
works with no browser attached, as under nbclient or papermill).
"""

from __future__ import annotations

import dataclasses
import math
import weakref
from collections.abc import Callable
from pathlib import Path
from typing import Any, cast

import numpy as np

from phongview.errors import PhongviewError
from phongview.geometry.simplify import SimplifiedCopy
from phongview.model.framing import nearest_axis
from phongview.model.levels import FACE_BUDGET, FULL, LevelChooser
from phongview.model.orbit import Orbit
from phongview.scene.data import (
    COLOR_SPACES,
    NORMALS_MODES,
    SHADING_MODES,
    SHOWN_TERMS,
    Material,
    Scene,
    material_preset,
    preset_name,
)
from phongview.scene.presets import PRESETS

MAX_SHININESS = 10000.0
#: The values the kernel gave a control that still count as echoes when they come back.
ECHOES = 8


def _libraries() -> tuple[Any, Any]:
    try:
        import ipywidgets
        import jupyter_rfb
    except ImportError:
        raise PhongviewError("phongview.show needs the notebook extra: pip install "
                             "'phongview[notebook]'") from None
    return ipywidgets, jupyter_rfb


def _hex(color: tuple[float, float, float]) -> str:
    """Linear RGB in [0, 1] as the colour picker's sRGB hex (so the swatch looks right)."""
    from phongview.model.color import linear_to_srgb

    encoded = np.round(linear_to_srgb(np.clip(np.asarray(color), 0.0, 1.0)) * 255).astype(int)
    return "#" + "".join(f"{c:02x}" for c in encoded)


def _same(shown: Any, current: Any) -> bool:
    """Whether a control's value is the one it shows for the current scene."""
    if isinstance(shown, str) and isinstance(current, str):
        return shown.lower() == current.lower()
    if isinstance(shown, float) and isinstance(current, float):
        return math.isclose(shown, current, rel_tol=1e-9)
    return bool(shown == current)


def _linear(text: str) -> tuple[float, float, float]:
    """The picker's colour (``#rrggbb``, ``#rgb`` or a CSS name, as it accepts) in linear
    RGB."""
    from PIL import ImageColor

    from phongview.model.color import srgb_to_linear

    rgb = srgb_to_linear(np.array(ImageColor.getrgb(text)[:3]) / 255.0)
    return (float(rgb[0]), float(rgb[1]), float(rgb[2]))


def show(obj: Any, **settings: Any) -> Any:
    """A live view of ``obj`` (anything ``phongview.render`` takes, with its settings)."""
    _libraries()
    _close_dropped()  # the widgets of views dropped since the last
    from phongview.gl.renderer import Renderer
    from phongview.io.loading import load_mesh
    from phongview.model.framing import scene_camera
    from phongview.scene.file import as_scene

    scene = as_scene(obj, **settings)
    if scene.mesh is None:
        raise PhongviewError("the scene has no mesh")
    mesh = load_mesh(scene.mesh)  # first: a file that fails to load leaves no context
    if scene.camera is None:  # the CLI's framing, made explicit: the orbit starts from it
        scene = dataclasses.replace(scene, camera=scene_camera(scene, mesh.view_bounds,
                                                                mesh.view_points))
    renderer = Renderer()
    try:
        return NotebookView(scene, mesh, renderer)
    except BaseException:
        renderer.release()
        raise


#: The widgets of views dropped without ``close()``, closed by the next ``show()`` or
#: ``close()``. Closing them in the finalizer itself, which runs inside the view's
#: deallocation, left CPython 3.11's recursion count off by the depth it ran at: the next
#: ``ast.parse`` failed ("AST constructor recursion depth mismatch"; the explicit close did
#: not). The GL context is released there and then.
_DROPPED: list[tuple[Any, ...]] = []


def _close_widgets(widgets: tuple[Any, ...]) -> None:
    """Close ``widgets`` and their children (the controls are rebuilt at times)."""
    for widget in widgets:
        for child in getattr(widget, "children", ()):
            child.close()
        widget.close()


def _close_dropped() -> None:
    while _DROPPED:
        _close_widgets(_DROPPED.pop())


def _dropped(renderer: Any, widgets: tuple[Any, ...]) -> None:
    """A view dropped without ``close()``: its GL context released now, its widgets' comms
    at the next safe moment (``_DROPPED``)."""
    _DROPPED.append(widgets)
    renderer.release()


class NotebookView:
    """The canvas (``.canvas``, a jupyter_rfb widget) and its controls (``.controls``), shown
    together (``.widget``); the notebook displays it as that widget.

    The view owns a ``Renderer``: ``close()`` (or a ``with`` block) releases it and closes
    the widgets; dropping the last reference to the view (re-running the cell that made it)
    releases it at once, and its widgets are closed by the next ``show()`` or ``close()``.
    The widgets reach the view only through a weak reference, since ipywidgets keeps every
    open widget alive."""

    def __init__(self, scene: Scene, mesh: Any, renderer: Any) -> None:
        ipywidgets, jupyter_rfb = _libraries()
        self._scene, self._mesh, self._renderer = scene, mesh, renderer
        self._drag: str | None = None
        self._last: tuple[float, float] = (0.0, 0.0)
        self._pressed: tuple[float, float] | None = None  # where the pointer went down
        self._fresh: np.ndarray | None = None  # the full-quality image of the current scene
        self.frames_drawn = 0
        # The moving frames' level, as the viewer's; from half size, as a frame also travels
        # to the page (encoded, sent: time the render's does not count).
        self._chooser = LevelChooser(first=0.5)
        self.level = FULL  # the level of the last frame drawn mid-drag
        self._copy = SimplifiedCopy()  # what mid-drag frames draw of a big mesh
        # What the widgets hold of the view (show() releases the renderer if this fails).
        view = self._weak = cast(NotebookView, weakref.proxy(self))

        class Canvas(jupyter_rfb.RemoteFrameBuffer):  # type: ignore[misc,name-defined]
            def get_frame(self) -> np.ndarray:
                return view._frame()

            def handle_event(self, event: dict[str, Any]) -> None:
                view.handle_event(event)

        self.canvas = Canvas(css_width=f"{scene.render.width}px",
                             css_height=f"{scene.render.height}px")
        self.controls = self._build_controls(ipywidgets)
        self.probe_text = ipywidgets.HTML("<pre>click the model to probe it</pre>")
        self.widget = ipywidgets.HBox([self.canvas, ipywidgets.VBox([self.controls,
                                                                     self.probe_text])])
        self._finalizer = weakref.finalize(self, _dropped, renderer,
                                           (self.widget, self.controls, self.canvas,
                                            self.probe_text))

    def close(self) -> None:
        """Release the GL context and close the widgets (once; later calls do nothing)."""
        held = self._finalizer.detach()
        if held is not None:
            _, _, (renderer, widgets), _ = held
            try:
                _close_widgets(widgets)
            finally:
                renderer.release()
        _close_dropped()

    @property
    def closed(self) -> bool:
        return not self._finalizer.alive

    def __enter__(self) -> NotebookView:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _repr_mimebundle_(self, **kwargs: Any) -> Any:
        return self.widget._repr_mimebundle_(**kwargs)

    # -- the scene ---------------------------------------------------------------------------
    @property
    def scene(self) -> Scene:
        return self._scene

    @scene.setter
    def scene(self, scene: Scene) -> None:
        if scene.mesh != self._scene.mesh:
            from phongview.io.loading import load_mesh

            assert scene.mesh is not None
            self._mesh = load_mesh(scene.mesh)
        self._scene, self._fresh = scene, None
        self._sync_controls()
        self.canvas.request_draw()

    def _change(self, **settings: Any) -> None:
        self.scene = self._scene.with_settings(**settings)

    def snapshot(self) -> np.ndarray:
        """The view's current image, (H, W, 4) uint8 at full quality: what ``save`` writes
        renders to."""
        if self._fresh is None:
            self._fresh = self._renderer.render(self._scene, self._mesh)
        return self._fresh

    def save(self, path: str | Path) -> None:
        """Write the view's scene file; an in-memory mesh goes beside it as ``<name>.ply``
        (positions, normals and vertex colours as loaded, in float64, so the file renders
        to the same pixels; a texture is not written)."""
        from phongview.io.atomic import write_atomic
        from phongview.io.output import save_scene

        path = Path(path)
        scene = self._scene
        if scene.mesh is not None and scene.mesh.data is not None:
            mesh_path = path.with_suffix(".ply")
            write_atomic(mesh_path, _ply_bytes(self._mesh))
            scene = dataclasses.replace(scene, mesh=dataclasses.replace(
                scene.mesh, path=mesh_path, data=None, normals="auto"))
        save_scene(scene, path)

    # -- drawing and input ---------------------------------------------------------------------
    def _frame(self) -> np.ndarray:
        """What the canvas shows: the current scene; mid-drag at the viewer's moving level,
        chosen from the last frames' times against the same budget (``model.levels``):
        without MSAA, smaller, and from a simplified mesh over the face budget."""
        import time

        self.frames_drawn += 1
        if self._drag is None:
            return self.snapshot()
        self._copy.want(self._mesh, FACE_BUDGET)
        now = time.monotonic()
        self._chooser.simplified = self._copy.mesh is not None
        level = self._chooser.moving(now)
        width, height = level.size(self._scene.render.width, self._scene.render.height)
        moving = self._scene.with_settings(width=width, height=height, msaa=0)
        mesh = self._copy.drawn(self._mesh, level.simplified)
        start = time.perf_counter()
        image = np.asarray(self._renderer.render(moving, mesh))
        ms = (time.perf_counter() - start) * 1000
        self._chooser.measured(level, ms, ms, now)
        self.level = level
        return image

    @property
    def _coarse(self) -> Any:
        """The simplified copy of the mesh, once made (None before, or for a small mesh)."""
        return self._copy.mesh

    def probe(self, x: int, y: int) -> Any:
        """The Phong model at the view's pixel (x, y) (``model.probe``, from the float64
        reference), shown under the controls; the probe, or None on the background."""
        from phongview.model.probe import NoSurface, probe_reference

        try:
            found = probe_reference(self._scene, self._mesh, x, y)
        except (NoSurface, ValueError) as exc:
            self.probe_text.value = f"<pre>{exc}</pre>"
            return None
        import html

        self.probe_text.value = "<pre>" + html.escape("\n".join(found.lines())) + "</pre>"
        return found

    def _orbit(self) -> Orbit:
        """The viewer's turntable orbit through the current camera."""
        assert self._scene.camera is not None
        return Orbit.from_camera(self._scene.camera, nearest_axis(self._scene.camera.up))

    def handle_event(self, event: dict[str, Any]) -> None:
        """jupyter_rfb's events: drag to orbit, right- or shift-drag to pan, wheel to zoom,
        with the viewer's turntable orbit; a resize sets the image size."""
        kind = event.get("event_type", event.get("type"))
        if kind == "resize":
            ratio = float(event.get("pixel_ratio", 1.0))
            self._change(width=max(1, round(event["width"] * ratio)),
                         height=max(1, round(event["height"] * ratio)))
        elif kind == "pointer_down":
            shift = "Shift" in event.get("modifiers", ())
            self._drag = "pan" if event.get("button") in (2, 3) or shift else "orbit"
            self._last = self._pressed = (event["x"], event["y"])
        elif kind == "pointer_move" and self._drag is not None:
            dx, dy = event["x"] - self._last[0], event["y"] - self._last[1]
            self._last = (event["x"], event["y"])
            orbit = self._orbit()
            moved = orbit.rotate(dx, dy) if self._drag == "orbit" else orbit.pan(
                dx, dy, self._scene.render.height)
            self._change(camera=moved.camera())
        elif kind == "pointer_up":
            clicked = self._drag == "orbit" and self._pressed == (event["x"], event["y"])
            self._drag = None
            self._fresh = None
            if clicked:  # a click, not a drag: the model at that point
                ratio = float(event.get("pixel_ratio", 1.0))
                self.probe(round(event["x"] * ratio), round(event["y"] * ratio))
            self.canvas.request_draw()  # the full-quality frame
        elif kind == "wheel":
            steps = -float(event.get("dy", 0.0)) / 100.0
            lo, hi = self._mesh.view_bounds  # the viewer's bounds: within ZOOM_RANGE of it
            self._change(camera=self._orbit().zoom(steps, float(np.linalg.norm(hi - lo)))
                         .camera())

    # -- the controls --------------------------------------------------------------------------
    def _build_controls(self, ipywidgets: Any) -> Any:
        self._ipywidgets = ipywidgets
        self._bindings: list[tuple[Callable[[Any], None], Callable[[Scene], Any]]] = []
        self._syncing = False
        return ipywidgets.VBox(self._rows())

    def _material(self, scene: Scene) -> Any:
        return scene.material.over(self._mesh.surfaces[0].material)

    def _bind(self, control: Any, read: Callable[[Scene], Any], apply: Any) -> Any:
        """``control`` shows ``read(scene)``, and a user's change is applied with ``apply``.

        The page sends back the values the kernel gives a control, rounded and sometimes
        late: a log slider sent 31.99999999999997 for its first 32 after the kernel had moved
        it on to 64. Those echoes are not edits. Each value the kernel gave is kept until its
        echo or a user's edit comes; a late echo of an older one shows the latest again."""
        given = [control.value]  # oldest first
        view = self._weak  # the widget must not keep the view alive

        def changed(change: dict[str, Any]) -> None:
            if view._syncing:
                return
            new = change["new"]
            echo = next((k for k in reversed(range(len(given))) if _same(new, given[k])), None)
            if echo is None:  # an edit: the page has shown everything the kernel gave
                given[:] = [new]
                apply(new)
                return
            del given[:echo]
            if len(given) > 1:  # a late echo of an older value
                view._syncing = True
                try:
                    control.value = given[-1]
                finally:
                    view._syncing = False

        def show(value: Any) -> None:
            if not _same(value, control.value):
                given.append(value)
                del given[:-ECHOES]
                control.value = value

        control.observe(changed, names="value")
        self._bindings.append((show, read))
        return control

    def _rows(self) -> list[Any]:
        ipywidgets, s = self._ipywidgets, self._scene
        view = self._weak  # the widgets' callbacks must not keep the view alive
        self._bindings.clear()
        self._light_rows = len(s.lights)

        def colour(label: str, read: Callable[[Scene], Any], apply: Any) -> Any:
            picker = ipywidgets.ColorPicker(description=label, value=_hex(read(s)))
            return self._bind(picker, lambda scene: _hex(read(scene)),
                              lambda text: apply(_linear(text)))

        def material(name: str) -> Callable[[Any], None]:
            return lambda v: view._change(material=dataclasses.replace(view._scene.material,
                                                                       **{name: v}))

        def term(name: str) -> Callable[[Scene], Any]:
            return lambda scene: getattr(view._material(scene), name)

        def named(scene: Scene) -> str:
            return preset_name(scene.material) or "-"

        presets = ipywidgets.Dropdown(options=["-", *PRESETS], value=named(s),
                                      description="preset")
        rows = [self._bind(presets, named, lambda v: view._change(
            material=material_preset(v) if v != "-" else Material()))]
        rows += [colour(label, term(name), material(name))
                 for name, label in (("ambient", "k_a"), ("diffuse", "k_d"),
                                     ("specular", "k_s"))]

        def shininess(scene: Scene) -> float:
            return max(view._material(scene).shininess or 1.0, 1.0)

        rows.append(self._bind(ipywidgets.FloatLogSlider(
            value=shininess(s), base=10, min=0, max=math.log10(MAX_SHININESS),
            step=None, readout_format=".3g", description="shininess"),  # step: no snapping
            shininess, lambda v: material("shininess")(float(v))))
        rows.append(colour("i_a", lambda scene: scene.ambient.color,
                           lambda v: view._change(ambient=v)))
        def light(i: int, name: str) -> tuple[Callable[[Scene], Any], Callable[[Any], None]]:
            """(read, apply) of light ``i``'s field ``name``."""
            return (lambda scene: getattr(scene.lights[i], name),
                    lambda v: view._set_light(i, **{name: v}))

        for i, each in enumerate(s.lights):
            rows.append(colour(f"light {i}", *light(i, "diffuse")))
            on = ipywidgets.Checkbox(value=each.enabled, description=f"light {i} on")
            rows.append(self._bind(on, *light(i, "enabled")))
        menus: tuple[tuple[str, tuple[str, ...], Callable[[Scene], str], Any], ...] = (
            ("normals", NORMALS_MODES, lambda scene: scene.mesh.normals if scene.mesh else "auto",
             lambda v: view._set_normals(v)),  # not the bound method: it holds the view
            ("shading", SHADING_MODES, lambda scene: scene.render.shading,
             lambda v: view._change(shading=v)),
            ("colour", COLOR_SPACES, lambda scene: scene.render.color_space,
             lambda v: view._change(color_space=v)),
            ("show", tuple(SHOWN_TERMS) + tuple(f"light:{i}" for i in range(len(s.lights))),
             lambda scene: scene.render.show, lambda v: view._change(show=v)))
        for label, choices, read, apply in menus:
            rows.append(self._bind(ipywidgets.Dropdown(options=list(choices), value=read(s),
                                                       description=label), read, apply))
        return rows

    def _sync_controls(self) -> None:
        """Show the current scene in the controls (after ``view.scene = ...``); a different
        number of lights rebuilds them."""
        if self._light_rows != len(self._scene.lights):
            old = self.controls.children
            self.controls.children = self._rows()
            for control in old:  # their comms and observers go with them
                control.close()
            return
        self._syncing = True
        try:
            for show, read in self._bindings:
                show(read(self._scene))
        finally:
            self._syncing = False

    def _set_light(self, index: int, **changes: Any) -> None:
        lights = list(self._scene.lights)
        lights[index] = dataclasses.replace(lights[index], **changes)
        self._change(lights=tuple(lights))

    def _set_normals(self, mode: str) -> None:
        assert self._scene.mesh is not None
        self.scene = dataclasses.replace(self._scene,
                                         mesh=dataclasses.replace(self._scene.mesh, normals=mode))


def _ply_bytes(mesh: Any) -> bytes:
    """A binary PLY of every surface of ``mesh`` together: float64 positions and normals,
    uchar sRGB colours where the surface has them."""
    from phongview.errors import PhongviewError
    from phongview.model.color import linear_to_srgb

    kinds_held = {s.kind for s in mesh.surfaces}
    if "lines" in kinds_held or len(kinds_held) > 1:
        raise PhongviewError("the widget saves an in-memory mesh as PLY: triangles or a "
                             "point cloud, not line sets or a mix")
    surfaces = mesh.surfaces
    points = kinds_held == {"points"}
    coloured = all(s.colors is not None for s in surfaces)
    fields = [("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("nx", "<f8"), ("ny", "<f8"),
              ("nz", "<f8")] + ([("red", "u1"), ("green", "u1"), ("blue", "u1")] if coloured
                                else [])
    vertices = np.zeros(sum(len(s.positions) for s in surfaces), dtype=fields)
    faces, offset, start = [], 0, 0
    for s in surfaces:
        end = start + len(s.positions)
        for k, axis in enumerate("xyz"):
            vertices[axis][start:end] = s.positions[:, k]
            vertices["n" + axis][start:end] = s.normals[:, k]
        if coloured:
            rgb = np.round(linear_to_srgb(s.colors) * 255).astype(np.uint8)
            for k, name in enumerate(("red", "green", "blue")):
                vertices[name][start:end] = rgb[:, k]
        if not points:  # a cloud is its vertices alone (no faces: read back as a cloud)
            faces.append(np.asarray(s.indices, dtype=np.int64) + offset)
        offset, start = end, end
    triangles = np.concatenate(faces) if faces else np.zeros((0, 3), dtype=np.int64)
    records = np.zeros(len(triangles), dtype=[("n", "u1"), ("v", "<i4", 3)])
    records["n"], records["v"] = 3, triangles
    kinds = {"<f8": "double", "u1": "uchar"}
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(vertices)}"]
    header += [f"property {kinds[kind]} {name}" for name, kind in fields]
    header += [f"element face {len(triangles)}", "property list uchar int vertex_indices",
               "end_header"]
    return ("\n".join(header) + "\n").encode() + vertices.tobytes() + records.tobytes()
