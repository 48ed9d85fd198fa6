"""Options shared by ``phongview render`` and ``phongview view``: the flags, their parsing,
and the scene they describe (``resolve_scene``)."""

from __future__ import annotations

import argparse
import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from phongview.errors import PhongviewError, SceneError, UsageError
from phongview.io.video import check_fps, fps_expected
from phongview.scene.data import (
    COLOR_SPACES,
    DEFAULT_CREASE_ANGLE,
    NORMALS_MODES,
    UP_AXIS_NAMES,
    VIEW_NAMES,
    Framing,
    MeshSource,
    Scene,
    as_color,
    as_samples,
    up_axis_name,
)
from phongview.scene.file import default_scene, load_scene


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


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (integer(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT such as 800x600, got {text!r}") from None
    if not (1 <= w <= 16384 and 1 <= h <= 16384):
        raise argparse.ArgumentTypeError(f"width and height must be 1..16384, got {text!r}")
    return w, h


def _samples(text: str) -> int:
    """``--msaa``: the scene's own rule and message (``as_samples``)."""
    try:
        value: object = integer(text)
    except ValueError:
        value = text
    try:
        return as_samples("--msaa", value)
    except SceneError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--msaa: ")) from None


def _degrees(text: str) -> float:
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


BACKGROUND_HELP = "linear RGB, 0..1, or 'transparent' (RGBA, coverage in alpha)"


def background_settings(value: tuple[float, float, float] | str | None) -> dict[str, Any]:
    """The render settings ``--background`` stands for (render, view and batch alike): a
    colour is an opaque background, over a scene file's ``transparent = true`` too."""
    if value is None:
        return {}
    if value == "transparent":
        return {"transparent": True}
    return {"background": value, "transparent": False}


def add_scene_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("mesh", nargs="?", help="mesh file (overrides the scene's mesh)")
    p.add_argument("--scene", help="scene file (TOML); default: the bundled default scene")
    p.add_argument("--size", type=_size, help="WIDTHxHEIGHT in pixels")
    p.add_argument("--msaa", type=_samples, help="MSAA samples (0 or 1 = off)")
    p.add_argument("--color-space", choices=COLOR_SPACES)
    p.add_argument("--background", type=background, metavar="R,G,B", help=BACKGROUND_HELP)
    p.add_argument("--normals", choices=NORMALS_MODES, help="normals mode for the mesh")
    p.add_argument("--crease-angle", type=_degrees, metavar="DEG",
                   help="split normals where faces meet at a sharper angle (default for "
                        f"meshes without stored normals: {DEFAULT_CREASE_ANGLE:g})")
    p.add_argument("--view", choices=VIEW_NAMES, help="framing direction when there is no camera")
    p.add_argument("--up", type=up_axis_name, choices=UP_AXIS_NAMES,
                   help="up axis for the automatic framing (Z alone is +Z)")


def resolve_scene(args: argparse.Namespace) -> Scene:
    """The scene the flags describe: a scene file, or the default scene, with overrides."""
    if args.scene:
        scene = load_scene(args.scene)
    else:  # a user's mesh alone: its own material and an automatic camera
        scene = default_scene(args.mesh)
    if args.mesh:
        normals = scene.mesh.normals if scene.mesh else "auto"
        crease = scene.mesh.crease_angle if scene.mesh else None
        scene = dataclasses.replace(scene, mesh=MeshSource(Path(args.mesh), normals, crease))
    if scene.mesh is None:
        raise UsageError("no mesh: give a MESH argument or a [mesh] table in the scene")
    return _apply_flags(scene, args)


def scene_for_mesh(path: Path, args: argparse.Namespace) -> Scene:
    """The scene ``phongview view PATH`` starts with, with the session's other flags: a
    mesh dropped on the viewer is shown as if it had been opened."""
    return resolve_scene(argparse.Namespace(**{**vars(args), "mesh": str(path), "scene": None}))


def _apply_flags(scene: Scene, args: argparse.Namespace) -> Scene:
    render: dict[str, Any] = {}
    if args.size:
        render["width"], render["height"] = args.size
    if args.msaa is not None:
        render["msaa"] = args.msaa
    if args.color_space:
        render["color_space"] = args.color_space
    render.update(background_settings(args.background))
    if render:
        scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render, **render))
    if scene.mesh is not None and (args.normals or args.crease_angle is not None):
        mesh = dataclasses.replace(scene.mesh, normals=args.normals or scene.mesh.normals)
        if args.crease_angle is not None:
            mesh = dataclasses.replace(mesh, crease_angle=args.crease_angle)
        scene = dataclasses.replace(scene, mesh=mesh)
    if args.view or args.up:  # asked for: they replace a scene's own camera, not lose to it
        framing = Framing(view=args.view or scene.framing.view, up=args.up or scene.framing.up)
        scene = dataclasses.replace(scene, framing=framing, camera=None)
    return scene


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
