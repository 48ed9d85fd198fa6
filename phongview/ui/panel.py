"""The Dear ImGui side panel: material, ambient, lights and render settings as sliders.

``draw_panel`` is called between ``imgui.new_frame()`` and ``imgui.render()``; it edits an
immutable ``Scene`` by returning a new one, so the renderer sees a change as a new value and
sliders change uniforms only (a term switched on or off picks another cached program).
Import this module only through ``phongview.viewer`` (imgui_bundle sets pyGLFW's library).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from imgui_bundle import imgui

from phongview.model.aids import clip_plane, grid_plane
from phongview.scene.data import (
    COLOR_SPACES,
    DEFAULT_CREASE_ANGLE,
    DEFAULT_MATERIAL,
    EDGE_MODES,
    EDGE_WIDTH_MAX,
    LIGHT_SPACES,
    NORMALS_MODES,
    SHADING_MODES,
    SHOWN_TERMS,
    DirectionalLight,
    Light,
    Material,
    PointLight,
    Scene,
    material_preset,
    preset_name,
    up_axis_name,
)
from phongview.scene.presets import PRESETS

MSAA_CHOICES = (0, 2, 4, 8)
MAX_SHININESS = 10000.0
PANEL_WIDTH = 330


@dataclass
class PanelState:
    """What the panel shows beside the scene: stats, the last message, the effective material."""

    frame_ms: float = 0.0
    view_ms: float = 0.0  # the 3D view's last drawn frame
    level: str = "full"   # what the 3D view shows (model.levels.Level.describe)
    triangles: int = 0
    described: str = ""  # what the mesh holds (Mesh.described): triangles, points, lines
    message: str = ""
    file_material: Material = field(default_factory=lambda: DEFAULT_MATERIAL)
    file_materials: int = 1  # distinct materials in the mesh: the panel shows the first
    crease_edit: float | None = None  # the crease angle while its slider is dragged
    warnings: tuple[str, ...] = ()    # the loaded mesh's (skipped faces, missing textures)
    record_requested: bool = False    # the "record turntable" button was pressed
    probe: list[str] = field(default_factory=list)  # the probed point's lines (model.probe)
    split: str = "off"  # the split view's right side: a shading mode, or off
    pick: list[str] = field(default_factory=list)  # the picked point's lines (model.pick)
    measure: str = ""   # the distance between the two shift-clicked points
    bounds: Any = None  # the model's view bounds: the grid's spacing, the section's plane
    #: Screen rectangles (x0, y0, x1, y1) of the last frame's widgets, by label: for tests
    #: that drive the panel with mouse events, and for nothing else.
    rects: dict[str, tuple[float, float, float, float]] = field(default_factory=dict)


def f32(value: float) -> float:
    """A value ImGui edited, as the shortest decimal that is the same float32: 57.22, not
    57.220001220703125 (what the scene file would otherwise carry)."""
    return float(np.format_float_positional(np.float32(value), unique=True, trim="-"))


def _remember(state: PanelState, label: str) -> None:
    lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
    state.rects[label] = (lo.x, lo.y, hi.x, hi.y)


def _color(label: str, value: tuple[float, ...],
           state: PanelState | None = None) -> tuple[bool, tuple[float, float, float]]:
    flags = imgui.ColorEditFlags_.float | imgui.ColorEditFlags_.hdr
    changed, out = imgui.color_edit3(label, list(value), flags)
    if state is not None:
        _remember(state, label)
    # ImGui edits in float32: keep the components it did not change exactly as they were.
    kept = [v if np.float32(o) == np.float32(v) else max(f32(o), 0.0)
            for o, v in zip(out, value, strict=True)]
    return changed, (kept[0], kept[1], kept[2])


def _material(scene: Scene, state: PanelState) -> Scene:
    if not imgui.collapsing_header("Material", imgui.TreeNodeFlags_.default_open):
        return scene
    shown = scene.material.over(state.file_material)
    if state.file_materials > 1:  # the scene's material is one override over all of them
        imgui.text_wrapped(f"the file has {state.file_materials} materials: shown is the "
                           "first; an edited value applies to every surface")
    names = ["(the file's)", *PRESETS]
    named = preset_name(scene.material)
    current = names.index(named) if named else 0
    changed, chosen = imgui.combo("preset", current, names)
    _remember(state, "preset")
    if changed:  # a named material replaces every field; the first entry, the file's own
        return dataclasses.replace(scene, material=material_preset(names[chosen]) if chosen
                                   else Material())
    changes: dict[str, Any] = {}
    for name, label in (("ambient", "k_a ambient"), ("diffuse", "k_d diffuse"),
                        ("specular", "k_s specular")):
        changed, value = _color(label, getattr(shown, name), state)
        if changed:
            changes[name] = value
    # A drag field, not a slider: a slider's handle covered its value. Drag to change it
    # (logarithmically), or double-click to type a number.
    changed, alpha = imgui.drag_float("shininess", float(shown.shininess or 0.0), 0.5, 0.0,
                                      MAX_SHININESS, "%.2f",
                                      imgui.SliderFlags_.logarithmic
                                      | imgui.SliderFlags_.always_clamp)
    _remember(state, "shininess")
    if changed:
        changes["shininess"] = max(f32(alpha), 0.0)
    opacity = shown.opacity if shown.opacity is not None else 1.0
    changed, opacity = imgui.slider_float("opacity", opacity, 0.0, 1.0, "%.2f")
    _remember(state, "opacity")
    if changed:  # below 1: composited over what is behind (gl.transparency)
        changes["opacity"] = min(max(f32(opacity), 0.0), 1.0)
    if changes:
        scene = dataclasses.replace(scene, material=dataclasses.replace(scene.material, **changes))
    if scene.material != Material() and imgui.small_button("reset to the file's material"):
        scene = dataclasses.replace(scene, material=Material())  # every field the file's
    return scene


def _ambient(scene: Scene) -> Scene:
    if imgui.collapsing_header("Ambient light", imgui.TreeNodeFlags_.default_open):
        changed, color = _color("i_a", scene.ambient.color)
        if changed:
            scene = dataclasses.replace(scene, ambient=dataclasses.replace(scene.ambient,
                                                                           color=color))
    return scene


def _light(index: int, light: Light, state: PanelState) -> Light | None:
    """One light's widgets; None when its Remove button was pressed."""
    imgui.push_id(index)
    changes: dict[str, Any] = {}
    changed, enabled = imgui.checkbox(f"light {index}", light.enabled)
    if changed:
        changes["enabled"] = enabled
    # The type and the space share the row after the checkbox, each half of what is left:
    # at a combo's default width the space's list had been cut off at the panel's edge.
    spacing = imgui.get_style().item_spacing.x
    imgui.same_line()
    half = max((imgui.get_content_region_avail().x - spacing) / 2, 40.0)
    kinds = ["directional", "point"]
    imgui.set_next_item_width(half)
    changed, kind = imgui.combo("##type", kinds.index(light.type), kinds)
    _remember(state, f"light {index} type")
    if changed and kinds[kind] != light.type:
        light = _converted(light, kinds[kind])
    imgui.same_line()
    imgui.set_next_item_width(half)
    changed, space = imgui.combo("##space", LIGHT_SPACES.index(light.space), list(LIGHT_SPACES))
    _remember(state, f"light {index} space")
    if changed:  # camera: the light moves with the camera (the default rig's lights do)
        changes["space"] = LIGHT_SPACES[space]
    where = "direction" if isinstance(light, DirectionalLight) else "position"
    changed, value = imgui.drag_float3(where, list(getattr(light, where)), 0.01)
    if changed and (where == "position" or any(abs(v) > 0 for v in value)):
        changes[where] = tuple(f32(v) for v in value)
    for name, label in (("diffuse", "i_d diffuse"), ("specular", "i_s specular")):
        changed, color = _color(label, getattr(light, name))
        if changed:
            changes[name] = color
    removed = imgui.small_button("Remove")
    imgui.separator()
    imgui.pop_id()
    return None if removed else dataclasses.replace(light, **changes)


def _converted(light: Light, kind: str) -> Light:
    if kind == "point":
        return PointLight(position=(2.0, 2.0, 2.0), diffuse=light.diffuse,
                          specular=light.specular, enabled=light.enabled, space=light.space)
    return DirectionalLight(direction=(-1.0, -1.0, -1.0), diffuse=light.diffuse,
                            specular=light.specular, enabled=light.enabled, space=light.space)


def _lights(scene: Scene, state: PanelState) -> Scene:
    if not imgui.collapsing_header("Lights", imgui.TreeNodeFlags_.default_open):
        return scene
    lights = [kept for i, light in enumerate(scene.lights)
              if (kept := _light(i, light, state)) is not None]
    if imgui.button("Add light"):
        lights.append(DirectionalLight(direction=(-1.0, -1.0, -1.0)))
    if tuple(lights) != scene.lights:
        show = scene.render.show
        if show.startswith("light:") and int(show[6:]) >= len(lights):  # that light removed
            scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render,
                                                                          show="total"))
        scene = dataclasses.replace(scene, lights=tuple(lights))
    return scene


def _render(scene: Scene, state: PanelState) -> Scene:
    if not imgui.collapsing_header("Render", imgui.TreeNodeFlags_.default_open):
        return scene
    r = scene.render
    changes: dict[str, Any] = {}
    labels = [str(n) if n > 1 else "off" for n in MSAA_CHOICES]
    current = MSAA_CHOICES.index(r.msaa) if r.msaa in MSAA_CHOICES else 0
    changed, choice = imgui.combo("MSAA", current, labels)
    if changed:
        changes["msaa"] = MSAA_CHOICES[choice]
    changed, space = imgui.combo("colour space", COLOR_SPACES.index(r.color_space),
                                 list(COLOR_SPACES))
    if changed:
        changes["color_space"] = COLOR_SPACES[space]
    changed, shading = imgui.combo("shading", SHADING_MODES.index(r.shading), list(SHADING_MODES))
    _remember(state, "shading")
    if changed:
        changes["shading"] = SHADING_MODES[shading]
    sides = ["off", *SHADING_MODES, "error"]  # error: against the float64 reference
    changed, side = imgui.combo("split view", sides.index(state.split), sides)
    _remember(state, "split view")
    if changed:  # right of a divider (drag it), the scene in this mode
        state.split = sides[side]
    terms = shown_choices(scene)
    changed, term = imgui.combo("show", terms.index(r.show) if r.show in terms else 0, terms)
    _remember(state, "show")
    if changed:  # one term of the model alone, in linear light
        changes["show"] = terms[term]
    changed, two_sided = imgui.checkbox("two-sided", r.two_sided)
    if changed:
        changes["two_sided"] = two_sided
    changed, background = _color("background", r.background)
    if changed:
        changes["background"] = background
    if changes:
        scene = dataclasses.replace(scene, render=dataclasses.replace(r, **changes))
    if scene.camera is not None:  # the window's camera: the viewer always has one
        changed, fov = imgui.slider_float("field of view", scene.camera.fov_y, 5.0, 120.0,
                                          "%.0f deg")
        if changed:
            scene = dataclasses.replace(scene, camera=dataclasses.replace(scene.camera,
                                                                          fov_y=f32(fov)))
    if scene.mesh is not None:
        changed, mode = imgui.combo("normals", NORMALS_MODES.index(scene.mesh.normals),
                                    list(NORMALS_MODES))
        if changed:
            mesh = dataclasses.replace(scene.mesh, normals=NORMALS_MODES[mode])
            scene = dataclasses.replace(scene, mesh=mesh)
        scene = _crease(scene, state)
    return scene


def _aids(scene: Scene, state: PanelState) -> Scene:
    """Edges, grid, axes and the section plane (keys E, G, X, C; Ctrl-drag moves the plane)."""
    if not imgui.collapsing_header("Aids", imgui.TreeNodeFlags_.default_open):
        return scene
    a = scene.aids
    changes: dict[str, Any] = {}
    changed, mode = imgui.combo("edges (E)", EDGE_MODES.index(a.edges), list(EDGE_MODES))
    _remember(state, "edges")
    if changed:
        changes["edges"] = EDGE_MODES[mode]
    if a.edges != "off":
        changed, width = imgui.slider_float("edge width", a.edge_width, 0.5, EDGE_WIDTH_MAX,
                                            "%.1f px")
        if changed:
            changes["edge_width"] = max(f32(width), 0.5)
        changed, color = _color("edge colour", a.edge_color)
        if changed:
            changes["edge_color"] = color
    changed, grid = imgui.checkbox("grid (G)", a.grid)
    if changed:
        changes["grid"] = grid
    if a.grid and state.bounds is not None:
        spacing = grid_plane(state.bounds, str(up_axis_name(scene.framing.up)))[3]
        imgui.same_line()
        imgui.text(f"spacing {spacing:g}")
    changed, axes = imgui.checkbox("axes (X)", a.axes)
    if changed:
        changes["axes"] = axes
    changed, cut = imgui.checkbox("section (C)", a.clip is not None)
    _remember(state, "section")
    if changed:
        changes["clip"] = "x" if cut else None
    plane = clip_plane(a, state.bounds) if a.clip is not None and state.bounds is not None \
        else None
    if plane is not None:
        imgui.text_wrapped(f"{plane[0]:.3g} x + {plane[1]:.3g} y + {plane[2]:.3g} z + "
                           f"{plane[3]:.4g} >= 0  (Ctrl-drag: move)")
        changed, color = _color("cap colour", a.cap_color)
        if changed:
            changes["cap_color"] = color
    if changes:
        scene = dataclasses.replace(scene, aids=dataclasses.replace(a, **changes))
    return scene


def shown_choices(scene: Scene) -> list[str]:
    """What the panel's (and the widget's) "show" list offers: the total, each term, and
    each light's share."""
    return [*SHOWN_TERMS, *(f"light:{i}" for i in range(len(scene.lights)))]


def _crease(scene: Scene, state: PanelState) -> Scene:
    """The crease angle of computed normals (``auto`` without stored normals, ``smooth``):
    applied when the slider is let go, since each change rebuilds the mesh's normals."""
    assert scene.mesh is not None
    angle = scene.mesh.crease_angle
    if angle is None:  # what the loader uses: 30 deg for auto, no crease (180) for smooth
        angle = DEFAULT_CREASE_ANGLE if scene.mesh.normals == "auto" else 180.0
    changed, dragged = imgui.slider_float("crease angle", state.crease_edit or angle, 0.0,
                                          180.0, "%.0f deg")
    if changed:
        state.crease_edit = float(dragged)
    if imgui.is_item_deactivated_after_edit() and state.crease_edit is not None:
        mesh = dataclasses.replace(scene.mesh, crease_angle=state.crease_edit)
        scene = dataclasses.replace(scene, mesh=mesh)
        state.crease_edit = None
    return scene


def draw_panel(scene: Scene, state: PanelState, height: float) -> Scene:
    """Draw the panel at the window's left edge; returns the edited scene."""
    imgui.set_next_window_pos((0, 0))
    imgui.set_next_window_size((PANEL_WIDTH, height))
    imgui.begin("phongview", None, imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize
                | imgui.WindowFlags_.no_collapse)
    lights_on = sum(light.enabled for light in scene.lights)
    imgui.text(f"{state.described or f'{state.triangles:,} triangles'}  {lights_on} lights")
    imgui.text(f"view: {state.level}, {state.view_ms:.1f} ms")
    _remember(state, "status")
    if state.message:
        imgui.text_wrapped(state.message)
    for note in state.warnings:  # the mesh's, as the CLI prints them
        imgui.text_colored((1.0, 0.75, 0.3, 1.0), f"warning: {note}")
    imgui.push_text_wrap_pos(0.0)
    imgui.text_disabled("Tab: panel  Ctrl+S: save  F12: screenshot  F: frame  R: reset  "
                        "U: up axis  T: turntable  drag: orbit  right/shift-drag: pan  "
                        "wheel: zoom  click: probe and pick  shift-click twice: measure")
    imgui.pop_text_wrap_pos()
    if imgui.button("Record turntable (T)"):
        state.record_requested = True
    if state.probe and imgui.collapsing_header("Probe (click the model)",
                                               imgui.TreeNodeFlags_.default_open):
        for line in state.pick + state.probe:
            imgui.text_wrapped(line)
        _remember(state, "probe")
    if state.measure:
        imgui.text_wrapped(state.measure)
        _remember(state, "measure")
    for section in (lambda s: _material(s, state), _ambient, lambda s: _lights(s, state),
                    lambda s: _render(s, state), lambda s: _aids(s, state)):
        scene = section(scene)
    imgui.end()
    return scene
