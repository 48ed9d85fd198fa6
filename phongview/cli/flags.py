"""Every flag of the ``phongview`` command, each declared once (``FLAGS``), with the types that
parse what is typed, and the typed options the layers below take (``scene_options``)."""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from phongview.errors import PhongviewError, SceneError
from phongview.io.video import MAX_FPS, check_fps, fps_expected
from phongview.model.views import MAX_VIEWS
from phongview.scene.data import (
    COLOR_SPACES,
    DEFAULT_CREASE_ANGLE,
    EDGE_MODES,
    EDGE_WIDTH_MAX,
    MAX_LAYERS,
    NORMALS_MODES,
    POINT_SIZE_MAX,
    SAMPLES_MAX,
    TRANSPARENCY_MODES,
    UP_AXIS_NAMES,
    VIEW_NAMES,
    Scene,
    as_clip,
    as_color,
    as_samples,
    as_shown,
    up_axis_name,
)
from phongview.scene.options import SceneOptions
from phongview.scene.presets import preset_fields


def number(text: str) -> float:
    """A number as typed on a command line: Python's ``float`` without its digit-grouping
    underscores, which made ``--background 1_0,0,0`` a background of 10."""
    if "_" in text or not text.isascii():  # float() also reads other scripts' digits
        raise ValueError(f"not a number: {text!r}")
    return float(text)


def integer(text: str) -> int:
    """A whole number as typed on a command line (no underscores, as ``number``)."""
    if "_" in text or not text.isascii():
        raise ValueError(f"not a whole number: {text!r}")
    return int(text)


def size(text: str) -> tuple[int, int]:
    try:
        w, h = (integer(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT such as 800x600, got {text!r}") from None
    if not (1 <= w <= 16384 and 1 <= h <= 16384):
        raise argparse.ArgumentTypeError(f"width and height must be 1..16384, got {text!r}")
    return w, h


def samples(text: str) -> int:
    """``--msaa``: the scene's own rule and message (``as_samples``)."""
    try:
        value: object = integer(text)
    except ValueError:
        value = text
    try:
        return as_samples("--msaa", value)
    except SceneError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--msaa: ")) from None


def degrees(text: str) -> float:
    try:
        value = number(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected degrees (0..180), got {text!r}") from None
    if not 0.0 <= value <= 180.0:
        raise argparse.ArgumentTypeError(f"expected degrees (0..180), got {text!r}")
    return value


def background(text: str) -> tuple[float, float, float] | str:
    """``--background``: linear R,G,B, or "transparent"."""
    if text == "transparent":
        return text
    try:
        r, g, b = (number(v) for v in text.split(","))
        return as_color("--background", (r, g, b))  # the scene's rule: finite, >= 0
    except SceneError as exc:  # (a ValueError too: first)
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--background: ")) from None
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected R,G,B such as 0,0,0, or transparent, got "
                                         f"{text!r}") from None


DEFAULT_FPS, DEFAULT_TURNS = 30.0, 1.0  # a clip's, as --fps and --turns give them


def whole(what: str, most: int | None = None) -> Callable[[str], int]:
    """An argparse type: a whole number of ``what``, 1 or more (and at most ``most``)."""
    def parse(text: str) -> int:
        try:
            value = integer(text)
        except ValueError:
            value = 0
        if value < 1 or (most is not None and value > most):
            bound = "1 or more" if most is None else f"1 to {most:,}"
            raise argparse.ArgumentTypeError(f"expected a number of {what} ({bound}), "
                                              f"got {text!r}")
        return value

    return parse


frame_count = whole("frames")


def fps(text: str) -> float:
    try:
        return check_fps(number(text))
    except (ValueError, PhongviewError):
        raise argparse.ArgumentTypeError(f"{fps_expected()}, got {text!r}") from None


def seconds(text: str) -> float:
    try:
        value = number(text)
    except ValueError:
        value = math.nan
    if not 0 < value < math.inf:
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def turns(text: str) -> float:
    from phongview.model.motion import check_turns

    try:
        return check_turns(number(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of turns, got {text!r}") from None
    except PhongviewError as exc:  # out of range
        raise _as_typed(exc, "turns", text) from None


def elevation(text: str) -> float:
    from phongview.model.motion import check_elevation

    try:
        value = number(text)
    except ValueError:
        value = math.nan
    try:
        return check_elevation(value)
    except PhongviewError as exc:
        raise _as_typed(exc, "elevation", text) from None


def _as_typed(exc: PhongviewError, key: str, text: str) -> argparse.ArgumentTypeError:
    """A model rule's ``key: expected..., got value`` as argparse's error, with the value as
    it was typed."""
    said = str(exc).removeprefix(f"{key}: ").rsplit(", got ", 1)[0]
    return argparse.ArgumentTypeError(f"{said}, got {text!r}")


def shown(text: str) -> str:
    """``--show``: a term the scene's rule names (``as_shown``), or all of them."""
    if text == "all":
        return text
    try:
        return as_shown("--show", text)
    except SceneError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--show: ").replace(
            " or light:N", ", light:N or all")) from None


def pixel(text: str) -> tuple[int, int]:
    """``--pixel X,Y``: a pixel's column and row, whole numbers from 0."""
    try:
        x, y = (integer(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y such as 320,240, got {text!r}") from None
    if x < 0 or y < 0:
        raise argparse.ArgumentTypeError(f"a pixel's column and row are 0 or more, got {text!r}")
    return x, y


def color(text: str) -> tuple[float, float, float]:
    """A linear R,G,B colour (the scene's rule: finite, >= 0)."""
    try:
        r, g, b = (number(v) for v in text.split(","))
        return as_color("color", (r, g, b))
    except SceneError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("color: ")) from None
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected R,G,B such as 0,0,0, got {text!r}") from None


def fraction(what: str) -> Callable[[str], float]:
    """An argparse type: a number from 0 to 1."""
    def parse(text: str) -> float:
        try:
            value = number(text)
        except ValueError:
            value = math.nan
        if not 0.0 <= value <= 1.0:
            raise argparse.ArgumentTypeError(f"expected an {what} from 0 to 1, got {text!r}")
        return value

    return parse


def positive_pixels(what: str, most: float) -> Callable[[str], float]:
    """An argparse type: a number of pixels above 0 and at most ``most``."""
    def parse(text: str) -> float:
        try:
            value = number(text)
        except ValueError:
            value = math.nan
        if not 0 < value <= most:
            raise argparse.ArgumentTypeError(f"expected a {what} in pixels above 0, at most "
                                             f"{most:g}, got {text!r}")
        return value

    return parse


edge_width = positive_pixels("width", EDGE_WIDTH_MAX)


def clip_plane(text: str) -> tuple[float, float, float, float] | str:
    """``--clip``: x, y or z (-x, -y, -z), the plane through the centre, or NX,NY,NZ,D."""
    try:
        value: object = text if text.lower() in ("x", "y", "z", "-x", "-y", "-z") else tuple(
            number(v) for v in text.split(","))
    except ValueError:
        value = text
    try:
        plane = as_clip("--clip", value)
    except SceneError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--clip: ").replace(
            "[NX, NY, NZ, D]", "NX,NY,NZ,D").rsplit(", got ", 1)[0] + f", got {text!r}") from None
    assert plane is not None
    return plane


def material_name(text: str) -> str:
    """``--material``: a preset's name, the nearest ones named for a mistake."""
    try:
        preset_fields(text, "--material")
    except SceneError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--material: ")) from None
    return text


def gpus(text: str) -> float:
    """``--gpus-per-actor``: what Ray takes, a finite count of GPUs, 0 or more."""
    try:
        value = number(text)
    except ValueError:
        value = math.nan
    if not 0.0 <= value < math.inf:
        raise argparse.ArgumentTypeError(f"expected a number of GPUs (0 or more; fractions "
                                         f"share one), got {text!r}")
    return value


@dataclass(frozen=True)
class Flag:
    """One flag: its names and argparse's keywords. A command may give it its own ``help``,
    ``default`` or ``required`` (batch's --scene is every item's settings), never another
    type or name."""

    names: tuple[str, ...]
    options: dict[str, Any] = field(default_factory=dict)


BACKGROUND_HELP = "linear RGB, 0..1, or 'transparent' (RGBA, coverage in alpha)"

#: Every flag of every command, declared here once: render, view and batch take the scene's
#: from the same entries, and ``scene_options`` turns them into the one ``SceneOptions``.
FLAGS: dict[str, Flag] = {
    # The scene's flags (SceneOptions).
    "mesh": Flag(("mesh",), {"nargs": "?", "help": "mesh file (overrides the scene's mesh)"}),
    "scene": Flag(("--scene",), {"help": "scene file (TOML); default: the bundled default "
                                         "scene"}),
    "size": Flag(("--size",), {"type": size, "help": "WIDTHxHEIGHT in pixels"}),
    "msaa": Flag(("--msaa",), {"type": samples, "help": "MSAA samples (0 or 1 = off)"}),
    "color_space": Flag(("--color-space",), {"choices": COLOR_SPACES}),
    "background": Flag(("--background",), {"type": background, "metavar": "R,G,B",
                                           "help": BACKGROUND_HELP}),
    "normals": Flag(("--normals",), {"choices": NORMALS_MODES,
                                     "help": "normals mode for the mesh"}),
    "crease_angle": Flag(("--crease-angle",), {
        "type": degrees, "metavar": "DEG",
        "help": "split computed normals where faces meet at a sharper angle (default for "
                f"meshes without stored normals: {DEFAULT_CREASE_ANGLE:g}; a file's own normals "
                "are kept: --normals smooth recomputes them)"}),
    "show": Flag(("--show",), {
        "type": shown, "metavar": "TERM",
        "help": "one term of the Phong model alone, in linear light: ambient, diffuse, "
                "specular or light:N (light N's diffuse and specular); total (the default); "
                "with render, all: the total, and each term beside it as <name>.<term>.png"}),
    "material": Flag(("--material",), {
        "type": material_name, "metavar": "NAME",
        "help": "a named Phong material over the file's: brass, bronze, chrome, copper, gold, "
                "silver, pewter, jade, obsidian, pearl, ruby, emerald, {black,white,red,green,"
                "blue,yellow} {plastic,rubber}, metal, plastic (quote a name with a space)"}),
    "compare": Flag(("--compare",), {
        "metavar": "MODES",
        "help": "instead: these shading modes (such as flat,gouraud,phong,blinn) side by side, "
                "each over its error against the float64 reference of Phong shading, with "
                "their errors and frame times printed"}),
    "terms": Flag(("--terms",), {
        "action": "store_true",
        "help": "write the model's sum as one labelled strip, ambient + diffuse + specular = "
                "total (in linear light), laid out for the image's width"}),
    "edges": Flag(("--edges",), {
        "nargs": "?", "const": "all", "choices": EDGE_MODES, "metavar": "all|feature",
        "help": "draw the triangles' edges over the surface (all, the default), or only the "
                "feature edges: creases sharper than the crease angle, and the open boundary"}),
    "edge_width": Flag(("--edge-width",), {"type": edge_width, "metavar": "PX",
                                           "help": "edge width in pixels (1)"}),
    "edge_color": Flag(("--edge-color",), {"type": color, "metavar": "R,G,B",
                                           "help": "edge colour, linear RGB (0,0,0)"}),
    "grid": Flag(("--grid",), {"action": "store_const", "const": True,
                               "help": "a ground grid under the model, across the up axis"}),
    "axes": Flag(("--axes",), {"action": "store_const", "const": True,
                               "help": "an X/Y/Z axis triad in the lower left corner"}),
    "clip": Flag(("--clip",), {
        "type": clip_plane, "metavar": "PLANE",
        "help": "a section: keep the side N.P + D >= 0 of the plane NX,NY,NZ,D; or x, y or z: "
                "cut away the model's + half across that axis (-x, -y, -z: the - half); the "
                "cut is capped in the cap colour"}),
    "point_size": Flag(("--point-size",), {
        "type": positive_pixels("point size", POINT_SIZE_MAX), "metavar": "PX",
        "help": "a point cloud's points this many pixels across (default: spheres sized by "
                "the cloud's spacing)"}),
    "line_width": Flag(("--line-width",), {"type": positive_pixels("line width",
                                                                   EDGE_WIDTH_MAX),
                                           "metavar": "PX",
                                           "help": "a line set's lines, in pixels (1)"}),
    "opacity": Flag(("--opacity",), {
        "type": fraction("opacity"), "metavar": "A",
        "help": "the material's opacity over the file's, 0..1: below 1 the model is "
                "composited over what is behind it"}),
    "samples": Flag(("--samples",), {
        "type": whole("samples", SAMPLES_MAX), "metavar": "N",
        "help": "anti-aliasing: N jittered passes a pixel (a scrambled Sobol pattern), "
                "averaged in linear light, on top of MSAA where it is on (1)"}),
    "transparency": Flag(("--transparency",), {
        "choices": TRANSPARENCY_MODES,
        "help": "transparent surfaces: exact (depth peeling, as the reference composites; "
                "the default) or fast (weighted blended, one pass)"}),
    "max_layers": Flag(("--max-layers",), {
        "type": whole("layers", MAX_LAYERS), "metavar": "N",
        "help": "depth peeling's most transparent layers (8): more are left out, and said"}),
    "view": Flag(("--view",), {"choices": VIEW_NAMES,
                               "help": "framing direction when there is no camera"}),
    "up": Flag(("--up",), {"type": up_axis_name, "choices": UP_AXIS_NAMES,
                           "help": "up axis for the automatic framing (Z alone is +Z)"}),
    # render
    "output": Flag(("-o", "--output"), {
        "help": "image path: .png (default: <mesh name>.png here), .jpg, .webp or .tif, by "
                "its extension; for a clip .gif, .webp, .mp4 or frames/%%04d.png (default: "
                "<mesh name>.gif)"}),
    "turntable": Flag(("--turntable",), {"type": frame_count, "metavar": "N",
                                         "help": "N frames over a full turn about the up axis"}),
    "duration": Flag(("--duration",), {"type": seconds, "metavar": "S",
                                       "help": "seconds of clip, instead of N (N = S x fps)"}),
    "turns": Flag(("--turns",), {"type": turns, "default": DEFAULT_TURNS,
                                 "help": "turns over the clip (1)"}),
    "fps": Flag(("--fps",), {"type": fps, "default": DEFAULT_FPS,
                             "help": f"frames per second (30; at most {MAX_FPS:g})"}),
    "elevation": Flag(("--elevation",), {
        "type": elevation, "metavar": "DEG",
        "help": "camera elevation above the horizon (default: the view's)"}),
    "path": Flag(("--path",), {"metavar": "CAMERAS.json",
                               "help": "a list of cameras: played as they are, or with N or "
                                       "--duration as keyframes of a smooth path"}),
    "dither": Flag(("--dither",), {"action": "store_true", "help": "dither a GIF's palette"}),
    "cameras_out": Flag(("--cameras-out",), {
        "metavar": "PATH", "help": "write each frame's camera here (JSON, as --path reads)"}),
    # probe
    "pixel": Flag(("--pixel",), {"type": pixel, "metavar": "X,Y", "required": True,
                                 "help": "the pixel to probe: column, row (row 0 at the top)"}),
    # view
    "save": Flag(("--save",), {"help": "where Ctrl+S writes the scene"}),
    "hide_panel": Flag(("--hide-panel",), {"action": "store_true",
                                           "help": "start with the panel hidden"}),
    "frame_log": Flag(("--frame-log",), {
        "metavar": "FILE", "help": "write a JSON line per drawn frame: its time (monotonic "
                                   "s), ms, the 3D resolution, faces and MSAA drawn, whether "
                                   "it is the full frame, and the split of its time"}),
    # batch
    "inputs": Flag(("inputs",), {"nargs": "+", "metavar": "INPUT",
                                 "help": "mesh files, folders (searched recursively) or "
                                         "manifests (.txt, .jsonl)"}),
    "views": Flag(("--views",), {
        "default": "front,side,top,iso",
        "help": "names (front,side,top,iso), N (spread evenly over the sphere) or random:N "
                "(see --seed); default front,side,top,iso"}),
    "orbit": Flag(("--orbit",), {"type": whole("views", MAX_VIEWS), "metavar": "N",
                                 "help": "instead: a ring of N views"}),
    "seed": Flag(("--seed",), {"type": integer, "default": 0,
                               "help": "for --views random:N (0)"}),
    "workers": Flag(("--workers",), {"type": whole("workers"), "default": os.cpu_count() or 1,
                                     "help": "worker processes (default: one per core)"}),
    "max_items_per_worker": Flag(("--max-items-per-worker",), {
        "type": whole("items"), "default": 200, "metavar": "M",
        "help": "a worker is replaced after M items, bounding its memory (200)"}),
    "timeout": Flag(("--timeout",), {
        "type": seconds, "default": 300.0, "metavar": "S",
        "help": "an item running longer (counted from its worker's start on it) is stopped "
                "and tried again once (300)"}),
    "aov": Flag(("--aov",), {
        "metavar": "LIST",
        "help": "also per view: depth (.npy, float32, camera-space, inf background), normal "
                "(.png, (n+1)/2), normal.npy, mask (.png)"}),
    "overwrite": Flag(("--overwrite",), {"action": "store_true",
                                         "help": "render finished items again"}),
    "ray": Flag(("--ray",), {"nargs": "?", "const": "local", "metavar": "ADDRESS",
                             "help": "run on Ray actors instead (extra [ray]): a local "
                                     "instance, or a cluster's ADDRESS (auto: the one `ray "
                                     "start` made)"}),
    "gpus_per_actor": Flag(("--gpus-per-actor",), {
        "type": gpus, "default": 0.0, "metavar": "G",
        "help": "with --ray: GPUs each actor asks for (fractions share a GPU)"}),
    "device": Flag(("--device",), {
        "type": integer, "metavar": "K",
        "help": "the EGL device to render on (default: the CUDA_VISIBLE_DEVICES one, else 0); "
                "GLCONTEXT_DEVICE_INDEX overrides it"}),
    # bench
    "quick": Flag(("--quick",), {"action": "store_true",
                                 "help": "a small run for CI (< 1 minute)"}),
    "json": Flag(("--json",), {"nargs": "?", "const": "-", "metavar": "FILE",
                               "help": "write one record per configuration to this file"}),
    "plot": Flag(("--plot",), {"help": "draw frame time against error to this PNG"}),
    "only": Flag(("--only",), {"action": "append",
                               "choices": ("goal", "accuracy", "scaling", "skips", "aids",
                                           "antialiasing", "transparency"),
                               "help": "run only this part (repeatable); the goal alone takes "
                                       "~20 s"}),
    "batch": Flag(("--batch",), {"action": "store_true", "help": "instead: dataset throughput "
                                 "and a worker's memory (a few minutes)"}),
    "pyrender_python": Flag(("--pyrender-python",), {
        "metavar": "PYTHON", "help": "with --batch: also time pyrender's loop under this "
                                     "interpreter (one with pyrender installed; from a checkout)"}),
    "viewer": Flag(("--viewer",), {"action": "store_true", "help": "instead: the viewer in a "
                                   "real window, orbited: frames a second, the panel-only "
                                   "redraw, the still frame, their split (1 min)"}),
    "clips": Flag(("--clips",), {"action": "store_true", "help": "instead: a turntable's "
                                 "encoders against its render loop (1 min)"}),
}

#: The flags that make ``SceneOptions``: the same for render, view and batch.
SCENE_FLAGS = ("mesh", "scene", "size", "msaa", "color_space", "background", "normals",
               "crease_angle", "view", "up", "show", "material", "edges", "edge_width",
               "edge_color", "grid", "axes", "clip", "point_size", "line_width", "samples",
               "transparency", "max_layers", "opacity")
#: What a command may set of a flag for itself.
OWN_KEYWORDS = frozenset({"help", "default", "required", "metavar"})


def add_flags(parser: argparse.ArgumentParser | Any, *names: str, **own: dict[str, Any]
              ) -> None:
    """Add the ``FLAGS`` named to ``parser`` (a parser or an argument group), in order;
    ``own[name]`` gives a command's own help, default, metavar or requiredness of a flag."""
    for name in names:
        keywords = own.get(name, {})
        if not set(keywords) <= OWN_KEYWORDS:
            raise ValueError(f"{name}: a command may set only {sorted(OWN_KEYWORDS)}")
        flag = FLAGS[name]
        parser.add_argument(*flag.names, **{**flag.options, **keywords})


def scene_options(args: argparse.Namespace) -> SceneOptions:
    """The ``SceneOptions`` the parsed scene flags describe (a flag the command does not have
    is None; ``--show all`` is the render command's, which draws each term itself)."""
    values = {name: getattr(args, name, None) for name in SCENE_FLAGS}
    if values["show"] == "all":
        values["show"] = None
    return SceneOptions(**values)


def resolve_scene(args: argparse.Namespace) -> Scene:
    """The scene the flags describe: a scene file, or the default scene, with overrides."""
    return scene_options(args).resolve()
