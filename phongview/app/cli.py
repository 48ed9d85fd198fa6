"""The ``phongview`` command: ``render`` (headless PNG), ``view`` (window), ``bench``.

Every error a user can cause is one line, ``phongview: error: ...``, and a non-zero exit.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from phongview.app.options import add_scene_options, resolve_scene
from phongview.errors import PhongviewError

EXIT_ERROR = 1
#: The viewer's libraries, by the module name that fails to import.
VIEWER_PACKAGES = {"glfw": "glfw", "imgui_bundle": "imgui-bundle"}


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
    add_scene_options(render)
    render.add_argument("-o", "--output", help="PNG path (default: <mesh name>.png here)")
    view = sub.add_parser("view", help="open an interactive window")
    add_scene_options(view)
    view.add_argument("--save", help="where Ctrl+S writes the scene")
    view.add_argument("--hide-panel", action="store_true", help="start with the panel hidden")
    bench = sub.add_parser("bench", help="benchmark run time against error")
    bench.add_argument("--quick", action="store_true", help="a small run for CI (< 1 minute)")
    bench.add_argument("--json", help="write one record per configuration to this file")
    bench.add_argument("--plot", help="draw frame time against error to this PNG")
    return parser


def cmd_render(args: argparse.Namespace) -> int:
    from phongview.gl.renderer import SOFTWARE_BATCH, Renderer
    from phongview.io.loading import load_mesh
    from phongview.io.output import write_png

    scene = resolve_scene(args)
    assert scene.mesh is not None
    output = Path(args.output) if args.output else Path.cwd() / f"{_stem(scene.mesh.path)}.png"
    if output.is_dir():
        raise PhongviewError(f"output is a directory: {output}")
    if not output.parent.is_dir():
        raise PhongviewError(f"output directory does not exist: {output.parent}")
    mesh = load_mesh(scene.mesh)  # first: a bad file is reported as such, GL or not
    for note in mesh.warnings:
        logging.getLogger("phongview").warning("%s", note)
    with Renderer() as renderer:
        if renderer.software:  # one frame: bound llvmpipe's binned memory (SOFTWARE_BATCH)
            renderer.batch_triangles = SOFTWARE_BATCH
        image = renderer.render(scene, mesh)
    write_png(output, image)
    return 0


def _stem(path: Path) -> str:
    name = Path(path).name
    return name.split(".")[0] or name


def cmd_view(args: argparse.Namespace) -> int:
    try:
        from phongview.app.viewer import run_viewer
    except ModuleNotFoundError as exc:
        root = (exc.name or "").partition(".")[0]
        if root not in VIEWER_PACKAGES:
            raise
        raise PhongviewError(f"the viewer needs the {VIEWER_PACKAGES[root]} package, which is "
                             f"not installed: pip install {VIEWER_PACKAGES[root]}") from None
    return run_viewer(args)


def cmd_bench(args: argparse.Namespace) -> int:
    from phongview.bench.run import run_bench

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
