"""The scene description: plain, validated, immutable data with no GL in it.

Field names are the scene-file keys (see ``phongview.scene.file``). Colours are linear RGB
floats; positions and directions are world coordinates. Every constructor validates its
arguments and raises :class:`SceneError` naming the key and the bad value, so a ``Scene`` that
exists is a scene that can be rendered.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from phongview.errors import SceneError
from phongview.scene.presets import PRESETS, preset_fields

Vec3 = tuple[float, float, float]
Color = tuple[float, float, float]

NORMALS_MODES = ("auto", "smooth", "flat")
COLOR_SPACES = ("srgb", "linear")
#: phong (per fragment) | blinn (per fragment, N.H: model.lobes) | gouraud (per vertex) | flat
SHADING_MODES = ("phong", "blinn", "gouraud", "flat")
LIGHT_TYPES = ("directional", "point")
#: Where a light's direction or position is given: the world, or the camera's view space
#: (x right, y up, z towards the viewer), so that it moves with the camera.
LIGHT_SPACES = ("world", "camera")
VIEW_NAMES = ("front", "back", "side", "top", "iso")
UP_AXIS_NAMES = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")

#: Degrees: ``auto`` normals split where faces meet at a sharper angle (VTK's
#: vtkPolyDataNormals feature angle and Blender's auto smooth use about this value).
DEFAULT_CREASE_ANGLE = 30.0


def up_axis_name(value: object) -> object:
    """An up axis as people write it: ``z`` and ``Z`` are ``+Z``, ``-y`` is ``-Y``; anything
    else as given, for the check to name."""
    if not isinstance(value, str):
        return value
    text = value.strip().upper()
    return f"+{text}" if text in ("X", "Y", "Z") else text if text in UP_AXIS_NAMES else value


def _shown(value: Any) -> str:
    """``value`` as a message shows it, on one line: numpy's scalars as plain numbers (their
    repr in numpy 2 is ``np.float64(nan)``), an array's rows run together."""
    try:
        if len(value) <= 4 and all(isinstance(v, (int, float, np.number)) and not isinstance(
                v, (bool, np.bool_)) for v in value):  # numbers, not strings that look so
            return "(" + ", ".join(f"{float(v):g}" for v in value) + ")"
    except TypeError:  # no len: a scalar
        pass
    text = " ".join(repr(value).split())
    return text if len(text) <= 80 else f"{text[:77]}..."  # a 10**6-element array too


def as_vec3(key: str, value: Any, *, non_negative: bool = False) -> Vec3:
    """Validate ``value`` as three finite numbers (non-negative for colours)."""
    if type(value) is tuple and len(value) == 3 and all(  # what this returned before: a
            type(v) is float and math.isfinite(v) and (v >= 0.0 or not non_negative)
            for v in value):  # scene's dataclasses re-validate it on every replace()
        return value
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or np.ndim(
            value) == 0 or len(value) != 3:  # a 0-d array has __len__ and no length
        raise SceneError(f"{key}: expected a list of 3 numbers, got {_shown(value)}")
    out = []
    for v in value:
        if isinstance(v, (bool, str, bytes)) or np.ndim(v) != 0 or not isinstance(
                v, (int, float)) and not hasattr(v, "__float__"):  # (3, 1) arrays too
            raise SceneError(f"{key}: expected a list of 3 numbers, got {_shown(value)}")
        try:
            f = float(v)
        except (TypeError, ValueError):  # a numpy string, an object that will not convert
            raise SceneError(f"{key}: expected a list of 3 numbers, got {_shown(value)}") \
                from None
        if not math.isfinite(f):
            raise SceneError(f"{key}: components must be finite, got {_shown(value)}")
        if non_negative and f < 0.0:
            raise SceneError(f"{key}: colour components must be >= 0, got {_shown(value)}")
        out.append(f)
    return (out[0], out[1], out[2])


def as_color(key: str, value: Any) -> Color:
    return as_vec3(key, value, non_negative=True)


def as_number(key: str, value: Any, *, low: float | None = None, high: float | None = None,
              integer: bool = False) -> Any:
    """Validate a finite number in [low, high]; ``integer`` also requires a whole number."""
    kind = "an integer" if integer else "a number"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
        raise SceneError(f"{key}: expected {kind}, got {value!r}")
    if isinstance(value, np.number):  # numpy scalars, as arrays are accepted elsewhere
        if integer and not isinstance(value, np.integer) and not float(value).is_integer():
            raise SceneError(f"{key}: expected {kind}, got {value!r}")
        value = int(value) if isinstance(value, np.integer) else float(value)
    if integer and (isinstance(value, float) and not value.is_integer()):
        raise SceneError(f"{key}: expected {kind}, got {value!r}")
    if not math.isfinite(value):
        raise SceneError(f"{key}: expected a finite number, got {value!r}")
    if low is not None and value < low:
        raise SceneError(f"{key}: must be >= {low:g}, got {value!r}")
    if high is not None and value > high:
        raise SceneError(f"{key}: must be <= {high:g}, got {value!r}")
    return int(value) if integer else float(value)


#: MSAA sample counts a scene may ask for: 0 and 1 (off) and powers of two (clamped, with a
#: warning, to what the GL offers).
MSAA_MAX = 64


def as_samples(key: str, value: Any) -> int:
    """An MSAA sample count: 0, 1 or a power of two up to ``MSAA_MAX``; one message for
    every other value."""
    try:
        n = int(as_number(key, value, low=0, high=MSAA_MAX, integer=True))
        valid = n <= 1 or n & (n - 1) == 0
    except SceneError:
        n, valid = 0, False
    if not valid:
        raise SceneError(f"{key}: expected 0 or 1 (off) or a power of two up to {MSAA_MAX} "
                         f"(2, 4, 8, ...), got {value!r}")
    return n


def as_choice(key: str, value: Any, choices: tuple[str, ...]) -> str:
    if value not in choices:
        raise SceneError(f"{key}: expected one of {', '.join(choices)}, got {value!r}")
    return str(value)


#: What ``render.show`` names besides ``light:N``: the sum, or one term of it.
SHOWN_TERMS = ("total", "ambient", "diffuse", "specular")


def as_shown(key: str, value: Any) -> str:
    """``total``, ``ambient``, ``diffuse``, ``specular`` or ``light:N`` (N a light's index,
    checked against the scene's lights by ``Scene``)."""
    if isinstance(value, str) and (value in SHOWN_TERMS or (
            value.startswith("light:") and value[6:].isascii() and value[6:].isdigit())):
        return value
    raise SceneError(f"{key}: expected one of {', '.join(SHOWN_TERMS)} or light:N, got "
                     f"{_shown(value)}")


def as_bool(key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise SceneError(f"{key}: expected true or false, got {value!r}")
    return value


def _set(obj: object, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


def _norm(v: tuple[float, ...]) -> float:
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


MATERIAL_KEYS = ("ambient", "diffuse", "specular", "shininess", "opacity", "alpha_cutoff")


@dataclass(frozen=True, slots=True)
class Material:
    """Phong coefficients. ``None`` means "the mesh file's own value" (else the default)."""

    ambient: Color | None = None   # k_a
    diffuse: Color | None = None   # k_d
    specular: Color | None = None  # k_s
    shininess: float | None = None  # alpha, >= 0
    #: 0..1, times the texture's alpha (where the file says it is one) and the vertex
    #: colours' alpha: below 1 the surface is composited over what is behind it
    opacity: float | None = None
    #: a cut-out (glTF's MASK): opaque where the alpha is at least this, nothing below it
    alpha_cutoff: float | None = None

    def __post_init__(self) -> None:
        for name in ("ambient", "diffuse", "specular"):
            value = getattr(self, name)
            if value is not None:
                _set(self, name, as_color(f"material.{name}", value))
        if self.shininess is not None:
            _set(self, "shininess", as_number("material.shininess", self.shininess, low=0.0))
        for name in ("opacity", "alpha_cutoff"):
            if getattr(self, name) is not None:
                _set(self, name, as_number(f"material.{name}", getattr(self, name),
                                           low=0.0, high=1.0))

    def over(self, base: Material) -> Material:
        """This material's given values, falling back to ``base`` for the rest."""
        return _material_over(self, base)


@functools.lru_cache(maxsize=256)
def _material_over(top: Material, base: Material) -> Material:
    """``Material.over``, kept: a frame asks it several times a surface (its variant, its
    alpha mode, its uniforms), and a batch for every view. Materials are immutable, and
    equal ones (their fields are floats once validated) share one result."""
    return Material(*(getattr(base, n) if getattr(top, n) is None else getattr(top, n)
                      for n in MATERIAL_KEYS))


def material_preset(name: str, key: str = "material", **overrides: Any) -> Material:
    """The named Phong material (``scene.presets``: brass, gold, ruby, red plastic, metal,
    ...), with ``overrides`` of its fields."""
    return Material(**{**preset_fields(name, key), **overrides})


def materials() -> dict[str, Material]:
    """Every material preset by name (``phongview.materials()``), in the table's order."""
    return {name: material_preset(name) for name in PRESETS}


_NAMED: dict[Material, str] = {}


def preset_name(material: Material) -> str | None:
    """The preset that ``material`` is, if it is one."""
    if not _NAMED:
        _NAMED.update({m: name for name, m in materials().items()})
    return _NAMED.get(material)


#: What a mesh without a material of its own is lit with.
DEFAULT_MATERIAL = Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.7, 0.7, 0.7),
                            specular=(0.3, 0.3, 0.3), shininess=32.0, opacity=1.0)


@dataclass(frozen=True, slots=True)
class AmbientLight:
    """The ambient light i_a, which every surface reflects by its k_a."""

    color: Color = (0.2, 0.2, 0.2)  # i_a

    def __post_init__(self) -> None:
        _set(self, "color", as_color("ambient.color", self.color))


@dataclass(frozen=True, slots=True)
class DirectionalLight:
    """A light at infinity; ``direction`` is the way it travels: L = -normalize(direction),
    in world coordinates or, with ``space = "camera"``, in the camera's view space."""

    direction: Vec3 = (-1.0, -1.0, -1.0)
    diffuse: Color = (1.0, 1.0, 1.0)   # i_d
    specular: Color = (1.0, 1.0, 1.0)  # i_s
    enabled: bool = True
    space: str = "world"
    type: Literal["directional"] = field(default="directional", init=False)

    def __post_init__(self) -> None:
        _set(self, "direction", as_vec3("light.direction", self.direction))
        if _norm(self.direction) == 0.0:
            raise SceneError(f"light.direction: must not be zero, got {list(self.direction)}")
        _set(self, "diffuse", as_color("light.diffuse", self.diffuse))
        _set(self, "specular", as_color("light.specular", self.specular))
        _set(self, "enabled", as_bool("light.enabled", self.enabled))
        _set(self, "space", as_choice("light.space", self.space, LIGHT_SPACES))


@dataclass(frozen=True, slots=True)
class PointLight:
    """A light at ``position``: L = normalize(position - P), no distance falloff. World
    coordinates, or with ``space = "camera"`` view space (the camera at the origin)."""

    position: Vec3 = (0.0, 0.0, 0.0)
    diffuse: Color = (1.0, 1.0, 1.0)
    specular: Color = (1.0, 1.0, 1.0)
    enabled: bool = True
    space: str = "world"
    type: Literal["point"] = field(default="point", init=False)

    def __post_init__(self) -> None:
        _set(self, "position", as_vec3("light.position", self.position))
        _set(self, "diffuse", as_color("light.diffuse", self.diffuse))
        _set(self, "specular", as_color("light.specular", self.specular))
        _set(self, "enabled", as_bool("light.enabled", self.enabled))
        _set(self, "space", as_choice("light.space", self.space, LIGHT_SPACES))


Light = DirectionalLight | PointLight
#: a light table's ``type`` -> (class, the keys its table takes)
LIGHT_KEYS: dict[str, tuple[type, tuple[str, ...]]] = {
    "directional": (DirectionalLight, ("type", "direction", "diffuse", "specular", "enabled",
                                       "space")),
    "point": (PointLight, ("type", "position", "diffuse", "specular", "enabled", "space")),
}


def check_keys(where: str, given: dict[str, Any], allowed: tuple[str, ...],
               what: str = "key", listed: bool = False) -> None:
    """One line naming the first key of ``given`` not in ``allowed``, with the nearest (and,
    ``listed``, all that are allowed)."""
    for key in given:
        if key not in allowed:
            import difflib  # only for a mistake: not on every start

            near = difflib.get_close_matches(str(key), allowed, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            name = f"{where}.{key}" if where else key
            known = f"; known: {', '.join(allowed)}" if listed else ""
            raise SceneError(f"unknown {what} {name!r}{hint}{known}")


def light_from_table(where: str, table: Any) -> Light:
    """A light from a scene file's [[light]] table, or the same dict from Python."""
    if not isinstance(table, dict):
        raise SceneError(f"{where}: expected a table, got {table!r}")
    kind = as_choice(f"{where}.type", table.get("type", "directional"), LIGHT_TYPES)
    cls, keys = LIGHT_KEYS[kind]
    check_keys(where, table, keys)
    if kind == "point" and "position" not in table:
        raise SceneError(f"{where}.position: a point light needs a position")
    light: Light = cls(**{k: v for k, v in table.items() if k != "type"})
    return light


def _from_fields(cls: type, where: str, fields: dict[str, Any]) -> Any:
    """``cls(**fields)`` for a dataclass, a mistyped key one line naming the nearest."""
    check_keys(where, fields, tuple(f.name for f in dataclasses.fields(cls)))
    return cls(**fields)


def camera_from_fields(where: str, fields: dict[str, Any]) -> Camera:
    """A ``Camera`` from a dict of its fields (a camera path's record, ``camera=``)."""
    camera: Camera = _from_fields(Camera, where, fields)
    return camera


def _from_camera_side(elevation_deg: float, azimuth_deg: float) -> Vec3:
    """The travel direction, in view space, of a light that sits ``elevation_deg`` above and
    ``azimuth_deg`` to the right of the line from the subject to the camera."""
    el, az = math.radians(elevation_deg), math.radians(azimuth_deg)
    towards = (math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az))
    return (-towards[0], -towards[1], -towards[2])


#: The default lights for a mesh that brings none (in the spirit of VTK's light kit): key,
#: fill and rim, in camera space, so they follow the camera. The key (upper right) and the fill
#: (lower left) are mirror images through the view axis: their L vectors sum to a vector
#: along it, so every face turned towards the camera has N.L > 0 for at least one of them.
#: The rim light sits behind the subject, above, and picks out its outline.
CAMERA_RIG: tuple[Light, ...] = (
    DirectionalLight(direction=_from_camera_side(40.0, 35.0), diffuse=(0.8, 0.8, 0.8),
                     specular=(0.5, 0.5, 0.5), space="camera"),
    DirectionalLight(direction=_from_camera_side(-40.0, -35.0), diffuse=(0.35, 0.35, 0.38),
                     specular=(0.0, 0.0, 0.0), space="camera"),
    DirectionalLight(direction=_from_camera_side(35.0, 180.0), diffuse=(0.4, 0.4, 0.4),
                     specular=(0.25, 0.25, 0.25), space="camera"),
)


#: Beyond this the view's differences, squares and cross products overflow float64 (a
#: camera at 1e308 passed and then drew nothing, or failed naming another key).
MAX_CAMERA_COORDINATE = 1e150


@dataclass(frozen=True, slots=True)
class Camera:
    """A perspective camera at ``position`` looking at ``target``; ``fov_y`` in degrees."""

    position: Vec3 = (0.0, 0.0, 3.0)
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    fov_y: float = 45.0

    def __post_init__(self) -> None:
        for name in ("position", "target", "up"):
            _set(self, name, as_vec3(f"camera.{name}", getattr(self, name)))
            if max(map(abs, getattr(self, name))) > MAX_CAMERA_COORDINATE:
                raise SceneError(f"camera.{name}: components must lie within "
                                 f"+-{MAX_CAMERA_COORDINATE:g}, got {list(getattr(self, name))}")
        _set(self, "fov_y", as_number("camera.fov_y", self.fov_y, low=1e-3, high=179.0))
        view = tuple(t - p for t, p in zip(self.target, self.position, strict=True))
        if _norm(view) == 0.0:
            raise SceneError("camera.target: must differ from camera.position, got "
                             f"{list(self.target)} for both")
        up = self.up
        cross = (view[1] * up[2] - view[2] * up[1], view[2] * up[0] - view[0] * up[2],
                 view[0] * up[1] - view[1] * up[0])
        if _norm(cross) <= 1e-9 * _norm(view) * _norm(up):
            raise SceneError(f"camera.up: must not be zero or parallel to the view direction, "
                             f"got {list(up)}")


EDGE_WIDTH_MAX = 32.0
POINT_SIZE_MAX = 256.0  # pixels: what GL implementations draw at the least (llvmpipe: 255)
TRANSPARENCY_MODES = ("exact", "fast")
MAX_LAYERS = 64
#: render.samples' most: 1024 passes of a frame (the reference's definition uses 256)
SAMPLES_MAX = 1024


@dataclass(frozen=True, slots=True)
class RenderSettings:
    """How the image is made: its size, samples, background, encoding and shading."""

    width: int = 800
    height: int = 600
    msaa: int = 4                           # samples; 0 or 1 = off
    background: Color = (0.0, 0.0, 0.0)    # linear RGB
    color_space: str = "srgb"               # srgb | linear
    two_sided: bool = True                  # back faces lit with the flipped normal
    shading: str = "phong"                  # phong (per fragment) | gouraud (per vertex) | flat
    transparent: bool = False               # the background's alpha 0: coverage in alpha
    #: total | ambient | diffuse | specular | light:N: one term of the model alone, in
    #: linear light (``scene.terms``)
    show: str = "total"
    #: a point cloud's points: a diameter in pixels, or 0: spheres sized by its spacing
    point_size: float = 0.0
    line_width: float = 1.0                 # a line set's, in pixels
    #: transparent surfaces: exact (depth peeling, order-independent, as the reference
    #: composites) | fast (weighted blended, one pass)
    transparency: str = "exact"
    max_layers: int = 8                     # depth peeling's most layers
    #: jittered passes a pixel, accumulated in linear light (1: one at the pixel's centre)
    samples: int = 1

    def __post_init__(self) -> None:
        _set(self, "width", as_number("render.width", self.width, low=1, high=16384, integer=True))
        _set(self, "height", as_number("render.height", self.height, low=1, high=16384,
                                       integer=True))
        _set(self, "msaa", as_samples("render.msaa", self.msaa))
        _set(self, "background", as_color("render.background", self.background))
        _set(self, "color_space", as_choice("render.color_space", self.color_space, COLOR_SPACES))
        _set(self, "two_sided", as_bool("render.two_sided", self.two_sided))
        _set(self, "shading", as_choice("render.shading", self.shading, SHADING_MODES))
        _set(self, "transparent", as_bool("render.transparent", self.transparent))
        _set(self, "show", as_shown("render.show", self.show))
        _set(self, "point_size", as_number("render.point_size", self.point_size, low=0.0,
                                           high=POINT_SIZE_MAX))
        _set(self, "line_width", as_number("render.line_width", self.line_width, low=0.0,
                                           high=EDGE_WIDTH_MAX))
        if self.line_width <= 0:
            raise SceneError(f"render.line_width: expected pixels above 0, got "
                             f"{self.line_width:g}")
        _set(self, "transparency", as_choice("render.transparency", self.transparency,
                                             TRANSPARENCY_MODES))
        _set(self, "max_layers", as_number("render.max_layers", self.max_layers, low=1,
                                           high=MAX_LAYERS, integer=True))
        _set(self, "samples", as_number("render.samples", self.samples, low=1,
                                        high=SAMPLES_MAX, integer=True))


#: off | all (every triangle's edges) | feature (creases sharper than the crease angle, and
#: the open boundary)
EDGE_MODES = ("off", "all", "feature")
#: ``clip = "x"``: the plane through the model's centre across X, cutting away the +X half
#: (``-x``: the -X half).
CLIP_AXES = ("x", "y", "z", "-x", "-y", "-z")


def as_clip(key: str, value: Any) -> tuple[float, float, float, float] | str | None:
    """A section plane: None, an axis name (``CLIP_AXES``), or (NX, NY, NZ, D) keeping the
    side where N.P + D >= 0, N not zero."""
    if value is None or (isinstance(value, str) and value.lower() in CLIP_AXES):
        return value.lower() if isinstance(value, str) else None
    if isinstance(value, str) or not hasattr(value, "__len__") or len(value) != 4:
        raise SceneError(f"{key}: expected x, y, z (-x, -y, -z) or [NX, NY, NZ, D], got "
                         f"{_shown(value)}")
    plane = tuple(as_number(key, v) for v in value)
    if _norm(plane[:3]) == 0.0:
        raise SceneError(f"{key}: the plane's normal (NX, NY, NZ) must not be zero, got "
                         f"{_shown(value)}")
    return (plane[0], plane[1], plane[2], plane[3])


@dataclass(frozen=True, slots=True)
class Aids:
    """What is drawn with the shaded model to read it, each off by default (and then not
    compiled in): the triangles' edges, a ground grid, an axis triad, and a section plane.

    ``edge_width`` is in pixels; colours are linear RGB. ``clip`` keeps the side of the plane
    where N.P + D >= 0 and caps the cut: the plane, matte in ``cap_color`` and lit, where the
    inside (back faces) shows."""

    edges: str = "off"
    edge_width: float = 1.0
    edge_color: Color = (0.0, 0.0, 0.0)
    grid: bool = False
    axes: bool = False
    clip: tuple[float, float, float, float] | str | None = None
    cap_color: Color = (0.85, 0.3, 0.2)

    def __post_init__(self) -> None:
        edges: object = self.edges  # edges=True from Python: all of them
        edges = {True: "all", False: "off"}.get(edges, edges) if isinstance(edges, bool) else edges
        _set(self, "edges", as_choice("aids.edges", edges, EDGE_MODES))
        _set(self, "edge_width", as_number("aids.edge_width", self.edge_width, low=0.0,
                                           high=EDGE_WIDTH_MAX))
        if self.edge_width <= 0:
            raise SceneError(f"aids.edge_width: expected pixels above 0, got {self.edge_width:g}")
        _set(self, "edge_color", as_color("aids.edge_color", self.edge_color))
        _set(self, "grid", as_bool("aids.grid", self.grid))
        _set(self, "axes", as_bool("aids.axes", self.axes))
        _set(self, "clip", as_clip("aids.clip", self.clip))
        _set(self, "cap_color", as_color("aids.cap_color", self.cap_color))


AIDS_KEYS = ("edges", "edge_width", "edge_color", "grid", "axes", "clip", "cap_color")


@dataclass(frozen=True, eq=False)
class InMemoryMesh:
    """A mesh held in Python: a ``trimesh.Trimesh`` or ``trimesh.Scene``, or ``vertices``
    (N, 3) and ``faces`` (M, 3) arrays with optional per-vertex ``normals`` (N, 3),
    ``colors`` (N, 3 or 4; uint8 sRGB or floats in [0, 1] sRGB), ``uvs`` (N, 2) and a
    ``texture`` (H, W, 3 or 4 uint8, or a PIL image). Opaque here (the readers check and
    convert it); equal only to itself, so a scene holding one compares by identity."""

    obj: Any
    normals: Any = None
    colors: Any = None
    uvs: Any = None
    texture: Any = None


@dataclass(frozen=True, slots=True)
class MeshSource:
    """Where the mesh comes from and how its normals are made.

    ``normals``: ``auto`` uses the file's own normals and, where it has none, smooths within
    ``crease_angle`` (default ``DEFAULT_CREASE_ANGLE``): hard edges stay hard. ``smooth``
    recomputes them, across every edge unless ``crease_angle`` is given. ``flat`` gives each
    face its plane's normal. ``crease_angle`` is in degrees: faces meeting at a sharper angle
    get split normals.
    """

    path: Path
    normals: str = "auto"
    crease_angle: float | None = None
    #: An in-memory mesh (``InMemoryMesh``) instead of the file; ``path`` then only names it.
    data: InMemoryMesh | None = None

    def __post_init__(self) -> None:
        if self.data is not None and not isinstance(self.data, InMemoryMesh):
            raise SceneError(f"mesh.data: expected an InMemoryMesh, got {self.data!r}")
        if not isinstance(self.path, (str, Path)) or str(self.path) == "":
            raise SceneError(f"mesh.path: expected a file path, got {self.path!r}")
        _set(self, "path", Path(self.path))
        _set(self, "normals", as_choice("mesh.normals", self.normals, NORMALS_MODES))
        if self.crease_angle is not None:
            _set(self, "crease_angle", as_number("mesh.crease_angle", self.crease_angle,
                                                 low=0.0, high=180.0))


@dataclass(frozen=True, slots=True)
class Framing:
    """How a scene without a camera is framed: a named view direction and an up axis."""

    view: str = "iso"  # front | back | side | top | iso
    up: str = "+Y"     # +X | -X | +Y | -Y | +Z | -Z

    def __post_init__(self) -> None:
        _set(self, "view", as_choice("framing.view", self.view, VIEW_NAMES))
        _set(self, "up", as_choice("framing.up", up_axis_name(self.up), UP_AXIS_NAMES))


#: What a mesh shown alone gets (``Scene.from_mesh``): the bundled scene states the same
#: ambient light and render settings (tested), so Spot and anyone's file look alike.
MESH_AMBIENT = (0.15, 0.15, 0.15)
MESH_RENDER: dict[str, Any] = {"width": 800, "height": 600, "msaa": 4,
                               "background": (0.05, 0.05, 0.06), "color_space": "srgb",
                               "two_sided": True}
_RENDER_KEYS = ("width", "height", "msaa", "background", "color_space", "two_sided", "shading",
                "transparent", "show", "point_size", "line_width", "transparency", "max_layers",
                "samples")
_ARRAY_KEYS = ("normals", "colors", "uvs", "texture")


def _keep_aspect(render: dict[str, Any], base: RenderSettings) -> None:
    """Given a width or a height alone, the other at ``base``'s aspect ratio (width=640 of
    an 800x600 scene is 640x480, not 640x600). Invalid values are left for the validator."""
    for given, other, ratio in (("width", "height", base.height / base.width),
                                ("height", "width", base.width / base.height)):
        value = render.get(given)
        if other in render or not isinstance(value, numbers.Real) or isinstance(value, bool):
            continue
        size = float(value)
        if math.isfinite(size) and size >= 1:
            render[other] = max(1, round(size * ratio))
            return


@dataclass(frozen=True, slots=True)
class Scene:
    """Everything a frame needs. Without ``lights`` a scene has the camera rig
    (``CAMERA_RIG``); ``lights=()`` is a scene lit by the ambient term alone."""

    mesh: MeshSource | None = None
    material: Material = field(default_factory=Material)
    ambient: AmbientLight = field(default_factory=AmbientLight)
    lights: tuple[Light, ...] = CAMERA_RIG
    camera: Camera | None = None  # None: framed automatically on the mesh's bounds
    render: RenderSettings = field(default_factory=RenderSettings)
    framing: Framing = field(default_factory=Framing)
    aids: Aids = field(default_factory=Aids)

    def __post_init__(self) -> None:
        checks = (("mesh", self.mesh, (MeshSource, type(None))),
                  ("aids", self.aids, Aids),
                  ("material", self.material, Material),
                  ("ambient", self.ambient, AmbientLight),
                  ("camera", self.camera, (Camera, type(None))),
                  ("render", self.render, RenderSettings),
                  ("framing", self.framing, Framing))
        for key, value, kind in checks:
            if not isinstance(value, kind):
                raise SceneError(f"{key}: expected {kind}, got {value!r}")
        lights = tuple(self.lights)
        for light in lights:
            if not isinstance(light, (DirectionalLight, PointLight)):
                raise SceneError(f"light: expected a DirectionalLight or PointLight, got {light!r}")
        _set(self, "lights", lights)
        show = self.render.show
        if show.startswith("light:") and int(show[6:]) >= len(lights):
            have = "no lights" if not lights else f"{len(lights)} light" + (
                "s" if len(lights) > 1 else "") + f" (light:0 to light:{len(lights) - 1})"
            raise SceneError(f"render.show: {show}, but the scene has {have}")

    @classmethod
    def from_mesh(cls, obj: Any, **settings: Any) -> Scene:
        """The scene ``phongview render MESH`` draws: ``obj`` (a mesh file's path, a
        ``trimesh.Trimesh`` or ``trimesh.Scene``, a ``(vertices, faces)`` pair, or an
        ``InMemoryMesh``) with its own materials and normals, the camera rig, the automatic
        camera and ``MESH_RENDER``; then ``settings`` (``with_settings``). For arrays,
        ``normals=``, ``colors=``, ``uvs=`` and ``texture=`` go with the mesh."""
        if isinstance(obj, (str, os.PathLike)):
            source = MeshSource(Path(obj))
        else:
            if not isinstance(obj, InMemoryMesh):
                extras = {k: settings.pop(k) for k in _ARRAY_KEYS if k in settings}
                obj = InMemoryMesh(obj, **extras)
            source = MeshSource(Path(f"<{type(obj.obj).__name__}>"), data=obj)
        scene = cls(mesh=source, ambient=AmbientLight(MESH_AMBIENT),
                    render=RenderSettings(**MESH_RENDER))
        return scene.with_settings(**settings)

    def with_settings(self, **settings: Any) -> Scene:
        """This scene with the common settings changed: ``width``, ``height`` (one alone
        keeps the scene's aspect ratio), ``msaa``,
        ``background``, ``color_space``, ``two_sided``, ``shading`` (render), ``view`` and
        ``up`` (framing; they replace a camera), the aids (``edges``, ``edge_width``,
        ``edge_color``, ``grid``, ``axes``, ``clip``, ``cap_color``: ``Aids``),
        ``material`` (a ``Material`` or a dict of its fields, over the file's), ``ambient``
        (a colour), ``lights`` and ``camera`` (a ``Camera`` or a dict)."""
        scene = self
        render = {k: settings.pop(k) for k in _RENDER_KEYS if k in settings}
        if isinstance(render.get("background"), str) and render["background"] == "transparent":
            render.pop("background")  # as the CLI's --background takes it
            render["transparent"] = True
        _keep_aspect(render, self.render)
        if render:
            scene = replace(scene, render=replace(scene.render, **render))
        if "view" in settings or "up" in settings:
            framing = Framing(settings.pop("view", scene.framing.view),
                              settings.pop("up", scene.framing.up))
            scene = replace(scene, framing=framing, camera=None)
        if "material" in settings:
            material = settings.pop("material")
            if isinstance(material, str):  # a preset's name
                material = material_preset(material)
            scene = replace(scene, material=_from_fields(Material, "material", material)
                            if isinstance(material, dict) else material)
        if "camera" in settings:
            camera = settings.pop("camera")
            scene = replace(scene, camera=_from_fields(Camera, "camera", camera)
                            if isinstance(camera, dict) else camera)
        if "ambient" in settings:
            scene = replace(scene, ambient=AmbientLight(settings.pop("ambient")))
        if aids := {k: settings.pop(k) for k in AIDS_KEYS if k in settings}:
            scene = replace(scene, aids=replace(scene.aids, **aids))
        if "lights" in settings:
            lights = settings.pop("lights")
            if isinstance(lights, dict | str) or not hasattr(lights, "__iter__"):
                raise SceneError(f"lights: expected a list of lights, got {lights!r}")
            scene = replace(scene, lights=tuple(
                light_from_table(f"lights[{i}]", light) if isinstance(light, dict) else light
                for i, light in enumerate(lights)))
        check_keys("", settings, (*_RENDER_KEYS, "view", "up", "material", "ambient", "lights",
                                  "camera", *AIDS_KEYS), "setting", listed=True)
        return scene
