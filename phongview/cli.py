"""The ``phongview`` command: ``render`` (headless PNG), ``view`` (window), ``bench``.

Every error a user can cause is one line, ``phongview: error: ...``, and a non-zero exit.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .errors import PhongviewError
from .scene import (
    COLOR_SPACES,
    NORMALS_MODES,
    UP_AXIS_NAMES,
    VIEW_NAMES,
    Framing,
    MeshSource,
    Scene,
)

EXIT_ERROR = 1
#: zlib level for PNGs, by measurement on a 1080p RGBA render of the default scene (the frame:
#: 71 ms): level 1 takes 50 ms for 317 KiB, Pillow's default 6 takes 97 ms for 220 KiB,
#: 9 takes 449 ms. Level 1 keeps compression shorter than rendering.
PNG_COMPRESS_LEVEL = 1


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT such as 800x600, got {text!r}") from None
    if not (1 <= w <= 16384 and 1 <= h <= 16384):
        raise argparse.ArgumentTypeError(f"width and height must be 1..16384, got {text!r}")
    return w, h


def _samples(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a sample count (0, 1, 2, 4, 8), got {text!r}") from None
    if not 0 <= n <= 64:
        raise argparse.ArgumentTypeError(f"expected 0..64 samples, got {text!r}")
    return n


def _scene_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("mesh", nargs="?", help="mesh file (overrides the scene's mesh)")
    p.add_argument("--scene", help="scene file (TOML); default: the bundled default scene")
    p.add_argument("--size", type=_size, help="WIDTHxHEIGHT in pixels")
    p.add_argument("--msaa", type=_samples, help="MSAA samples (0 or 1 = off)")
    p.add_argument("--color-space", choices=COLOR_SPACES)
    p.add_argument("--normals", choices=NORMALS_MODES, help="normals mode for the mesh")
    p.add_argument("--view", choices=VIEW_NAMES, help="framing direction when there is no camera")
    p.add_argument("--up", choices=UP_AXIS_NAMES, help="up axis for the automatic framing")


class _Parser(argparse.ArgumentParser):
    """argparse with our one-line error format (after its usage line)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        print(f"phongview: error: {message}", file=sys.stderr)
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="phongview", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    render = sub.add_parser("render", help="render a scene or mesh to a PNG, headless")
    _scene_options(render)
    render.add_argument("-o", "--output", help="PNG path (default: <mesh name>.png here)")
    view = sub.add_parser("view", help="open an interactive window")
    _scene_options(view)
    view.add_argument("--save", help="where Ctrl+S writes the scene")
    view.add_argument("--hide-panel", action="store_true", help="start with the panel hidden")
    bench = sub.add_parser("bench", help="benchmark run time against error")
    bench.add_argument("--quick", action="store_true", help="a small run for CI (< 1 minute)")
    bench.add_argument("--json", help="write one record per configuration to this file")
    bench.add_argument("--plot", help="draw frame time against error to this PNG")
    return parser


def resolve_scene(args: argparse.Namespace) -> Scene:
    """The scene the flags describe: a scene file, or the default scene, with overrides."""
    from .scenefile import default_scene, load_scene

    if args.scene:
        scene = load_scene(args.scene)
    else:  # a user's mesh alone: its own material and an automatic camera
        scene = default_scene(args.mesh)
    if args.mesh:
        normals = scene.mesh.normals if scene.mesh else "auto"
        crease = scene.mesh.crease_angle if scene.mesh else None
        scene = dataclasses.replace(scene, mesh=MeshSource(Path(args.mesh), normals, crease))
    if scene.mesh is None:
        raise PhongviewError("no mesh: give a MESH argument or a [mesh] table in the scene")
    return _apply_flags(scene, args)


def _apply_flags(scene: Scene, args: argparse.Namespace) -> Scene:
    render: dict[str, Any] = {}
    if args.size:
        render["width"], render["height"] = args.size
    if args.msaa is not None:
        render["msaa"] = args.msaa
    if args.color_space:
        render["color_space"] = args.color_space
    if render:
        scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render, **render))
    if args.normals and scene.mesh is not None:
        scene = dataclasses.replace(scene, mesh=dataclasses.replace(scene.mesh,
                                                                    normals=args.normals))
    if args.view or args.up:
        framing = Framing(view=args.view or scene.framing.view, up=args.up or scene.framing.up)
        scene = dataclasses.replace(scene, framing=framing)
    return scene


def write_png(path: Path, rgba: np.ndarray) -> None:
    """Write an (H, W, 4) uint8 image as an RGBA PNG, atomically (what render() returns, as
    is: RGB would be 15% smaller and no faster to write)."""
    from PIL import Image

    from .atomic import write_atomic_with

    image = Image.fromarray(np.ascontiguousarray(rgba), "RGBA")
    write_atomic_with(path, lambda f: image.save(f, format="PNG",
                                                 compress_level=PNG_COMPRESS_LEVEL))


def cmd_render(args: argparse.Namespace) -> int:
    from .renderer import SOFTWARE_BATCH, Renderer

    scene = resolve_scene(args)
    assert scene.mesh is not None
    output = Path(args.output) if args.output else Path.cwd() / f"{_stem(scene.mesh.path)}.png"
    if output.is_dir():
        raise PhongviewError(f"output is a directory: {output}")
    if not output.parent.is_dir():
        raise PhongviewError(f"output directory does not exist: {output.parent}")
    with Renderer() as renderer:
        if renderer.software:  # one frame: bound llvmpipe's binned memory (SOFTWARE_BATCH)
            renderer.batch_triangles = SOFTWARE_BATCH
        mesh = renderer.load(scene.mesh)
        for note in mesh.warnings:
            logging.getLogger("phongview").warning("%s", note)
        image = renderer.render(scene, mesh)
    write_png(output, image)
    return 0


def _stem(path: Path) -> str:
    name = Path(path).name
    return name.split(".")[0] or name


def cmd_view(args: argparse.Namespace) -> int:
    from .viewer import run_viewer

    return run_viewer(args)


def cmd_bench(args: argparse.Namespace) -> int:
    from .bench import run_bench

    return run_bench(quick=args.quick, json_path=args.json, plot_path=args.plot)


COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "render": cmd_render, "view": cmd_view, "bench": cmd_bench,
}


class _StderrLines(logging.Handler):
    """Warnings as one line each, ``phongview: warning: ...``, on the current stderr."""

    def emit(self, record: logging.LogRecord) -> None:
        print(f"phongview: {record.levelname.lower()}: {record.getMessage()}", file=sys.stderr)


def _setup_logging() -> None:
    logger = logging.getLogger("phongview")
    if not any(isinstance(h, _StderrLines) for h in logger.handlers):
        logger.addHandler(_StderrLines())
        logger.setLevel(logging.WARNING)
        logger.propagate = False


def main(argv: Sequence[str] | None = None) -> int:
    _setup_logging()
    args = build_parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except PhongviewError as exc:
        print(f"phongview: error: {exc}", file=sys.stderr)
    except KeyboardInterrupt:
        print("phongview: error: interrupted", file=sys.stderr)
    except MemoryError:
        print("phongview: error: out of memory", file=sys.stderr)
    except Exception as exc:  # a bug of ours: still one line, with a way to see more
        if os.environ.get("PHONGVIEW_DEBUG"):
            raise
        text = str(exc).strip().splitlines()
        print(f"phongview: error: internal error ({type(exc).__name__}: "
              f"{text[0] if text else ''}); set PHONGVIEW_DEBUG=1 for the traceback",
              file=sys.stderr)
    return EXIT_ERROR


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
