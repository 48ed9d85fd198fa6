"""The ``phongview`` command: ``render`` (headless images), ``view`` (window), ``bench``.

Every error a user can cause is one line, ``phongview: error: ...``, and a non-zero exit.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import os
import re
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from phongview.app.options import BACKGROUND_HELP, add_scene_options, background, resolve_scene
from phongview.errors import PhongviewError, UsageError
from phongview.io.video import MAX_FPS, MAX_FRAMES, check_fps, check_frames, fps_expected
from phongview.model.views import MAX_VIEWS

if TYPE_CHECKING:
    from phongview.geometry.mesh import Mesh
    from phongview.scene.data import MeshSource

log = logging.getLogger("phongview")

EXIT_ERROR = 1
DEFAULT_FPS, DEFAULT_TURNS = 30.0, 1.0  # a clip's, as --fps and --turns give them
#: The viewer's libraries, by the module name that fails to import.
VIEWER_PACKAGES = {"glfw": "glfw", "imgui_bundle": "imgui-bundle"}


DESCRIPTION = "Phong-lit triangle meshes: render them headless, or look at them in a window."


class _Parser(argparse.ArgumentParser):
    """argparse with our one-line error format (no usage block: that is ``--help``), and the
    nearest subcommand or flag suggested for a mistyped one (argparse does this from Python
    3.14)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        # Values that begin with "-" and are no flag: an axis (--up -Z) and numbers with
        # commas (--background -1,0,0), as argparse already takes -2 (it had said "expected
        # one argument"). No flag of ours is a dash and one letter of X, Y, Z.
        self._negative_number_matcher = re.compile(
            r"^-([XYZxyz]|[\d.][\d.,eE+-]*|inf|infinity|nan)$", re.IGNORECASE)  # -inf too

    def error(self, message: str) -> None:  # type: ignore[override]
        print(f"phongview: error: {message}{self._suggestion(message)} (see {self.prog} "
              "--help)", file=sys.stderr)
        sys.exit(2)

    def _suggestion(self, message: str) -> str:
        if "invalid choice: " in message:  # a subcommand: "invalid choice: 'rendr' (choose..."
            wrong = message.split("invalid choice: ", 1)[1].split(" ", 1)[0].strip("'")
            known = [c for a in self._actions if a.choices for c in a.choices]
        elif message.startswith("unrecognized arguments: "):
            # ``main`` has the subcommand's own parser report it: its flags, not the others'.
            wrong = message.removeprefix("unrecognized arguments: ").split()[0].split("=")[0]
            known = [o for a in self._actions for o in a.option_strings]
            elsewhere = [name for name, p in self.siblings.items() if p is not self
                         and any(wrong in a.option_strings for a in p._actions)]
            if wrong.startswith("-") and elsewhere:
                return f" ({wrong} is an option of phongview {' and '.join(elsewhere)})"
        else:
            return ""
        import difflib  # only for a mistake: not on every start

        near = difflib.get_close_matches(wrong, [k for k in known if k != wrong], n=1)
        return f" (did you mean {near[0]!r}?)" if near else ""

    #: The subcommands' parsers by name (``build_parser`` gives each of them the set).
    siblings: dict[str, argparse.ArgumentParser] = {}  # noqa: RUF012 - replaced per parser


class _Version(argparse.Action):
    """``--version``: the installed package's version (read only when asked: importing
    importlib.metadata costs a one-shot render about 15 ms)."""

    def __call__(self, parser: argparse.ArgumentParser, *args: object) -> None:
        from importlib.metadata import PackageNotFoundError, version

        try:
            text = version("phongview")
        except PackageNotFoundError:  # a checkout on sys.path, not installed
            text = "(not installed)"
        print(f"phongview {text}")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="phongview", description=DESCRIPTION)
    parser.add_argument("--version", action=_Version, nargs=0, help="print the version")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    render = sub.add_parser("render", help="render a scene or mesh to an image, headless")
    add_scene_options(render)
    render.add_argument("-o", "--output", help="image path: .png (default: <mesh name>.png "
                        "here), .jpg, .webp or .tif, by its extension; for a clip .gif, "
                        ".webp, .mp4 or frames/%%04d.png (default: <mesh name>.gif)")
    motion = render.add_argument_group("clips (a turntable or a camera path)")
    motion.add_argument("--turntable", type=_count, metavar="N",
                        help="N frames over a full turn about the up axis")
    motion.add_argument("--duration", type=_seconds, metavar="S",
                        help="seconds of clip, instead of N (N = S x fps)")
    motion.add_argument("--turns", type=_turns, default=DEFAULT_TURNS,
                        help="turns over the clip (1)")
    motion.add_argument("--fps", type=_fps, default=DEFAULT_FPS,
                        help=f"frames per second (30; at most {MAX_FPS:g})")
    motion.add_argument("--elevation", type=_elevation, metavar="DEG",
                        help="camera elevation above the horizon (default: the view's)")
    motion.add_argument("--path", metavar="CAMERAS.json",
                        help="a list of cameras: played as they are, or with N or --duration "
                             "as keyframes of a smooth path")
    motion.add_argument("--dither", action="store_true", help="dither a GIF's palette")
    motion.add_argument("--cameras-out", metavar="PATH",
                        help="write each frame's camera here (JSON, as --path reads)")
    view = sub.add_parser("view", help="open an interactive window")
    add_scene_options(view)
    view.add_argument("--save", help="where Ctrl+S writes the scene")
    view.add_argument("--hide-panel", action="store_true", help="start with the panel hidden")
    _batch_options(sub.add_parser("batch", help="render many meshes from many views (a "
                                  "dataset), on a pool of worker processes"))
    bench = sub.add_parser("bench", help="benchmark run time against error (about 2.5 minutes)")
    bench.add_argument("--quick", action="store_true", help="a small run for CI (< 1 minute)")
    bench.add_argument("--json", help="write one record per configuration to this file")
    bench.add_argument("--plot", help="draw frame time against error to this PNG")
    bench.add_argument("--only", action="append", choices=("goal", "accuracy", "scaling",
                                                            "skips"),
                       help="run only this part (repeatable); the goal alone takes ~20 s")
    bench.add_argument("--batch", action="store_true",
                       help="instead: dataset throughput and a worker's memory (a few minutes)")
    bench.add_argument("--pyrender-python", metavar="PYTHON",
                       help="with --batch: also time pyrender's loop under this interpreter "
                            "(one with pyrender installed; from a checkout)")
    bench.add_argument("--clips", action="store_true",
                       help="instead: a turntable's encoders against its render loop (1 min)")
    for command in (render, view, bench, sub.choices["batch"]):
        loudness = command.add_mutually_exclusive_group()
        loudness.add_argument("-q", "--quiet", action="store_true",
                              help="print errors only (no warnings, no path written)")
        loudness.add_argument("-v", "--verbose", action="store_true",
                              help="also print what is loaded and how long each step takes")
    for subparser in _subcommands(parser).values():
        if isinstance(subparser, _Parser):
            subparser.siblings = _subcommands(parser)
    return parser


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """The subcommands' parsers by name."""
    return {name: p for a in parser._actions if isinstance(a, argparse._SubParsersAction)
            for name, p in a.choices.items()}


def _batch_options(p: argparse.ArgumentParser) -> None:
    from phongview.app.options import _samples, _size

    p.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="mesh files, folders (searched recursively) or manifests (.txt, .jsonl)")
    p.add_argument("-o", "--output", required=True, metavar="OUT_DIR",
                   help="OUT_DIR/<id>/<view>.png, cameras.json, transforms.json; index.jsonl")
    p.add_argument("--scene", help="a scene file whose settings every item gets (not its mesh)")
    p.add_argument("--size", type=_size, help="WIDTHxHEIGHT in pixels")
    p.add_argument("--msaa", type=_samples, help="MSAA samples (0 or 1 = off)")
    p.add_argument("--color-space", choices=("srgb", "linear"))
    p.add_argument("--background", type=background, metavar="R,G,B", help=BACKGROUND_HELP)
    p.add_argument("--normals", choices=("auto", "smooth", "flat"))
    p.add_argument("--views", default="front,side,top,iso",
                   help="names (front,side,top,iso), N (spread evenly over the sphere) or "
                        "random:N (see --seed); default front,side,top,iso")
    p.add_argument("--orbit", type=_whole("views", MAX_VIEWS), metavar="N",
                   help="instead: a ring of N views")
    p.add_argument("--elevation", type=_elevation, default=20.0, metavar="DEG",
                   help="the ring's elevation (20; -89 to 89)")
    p.add_argument("--seed", type=int, default=0, help="for --views random:N (0)")
    p.add_argument("--workers", type=_whole("workers"), default=os.cpu_count() or 1,
                   help="worker processes (default: one per core)")
    p.add_argument("--max-items-per-worker", type=_whole("items"), default=200, metavar="M",
                   help="a worker is replaced after M items, bounding its memory (200)")
    p.add_argument("--timeout", type=_seconds, default=300.0, metavar="S",
                   help="an item running longer is stopped and tried again once (300)")
    p.add_argument("--aov", metavar="LIST",
                   help="also per view: depth (.npy, float32, camera-space, inf background), "
                        "normal (.png, (n+1)/2), normal.npy, mask (.png)")
    p.add_argument("--overwrite", action="store_true", help="render finished items again")
    p.add_argument("--ray", nargs="?", const="local", metavar="ADDRESS",
                   help="run on Ray actors instead (extra [ray]): a local instance, or a "
                        "cluster's ADDRESS (auto: the one `ray start` made)")
    p.add_argument("--gpus-per-actor", type=float, default=0.0, metavar="G",
                   help="with --ray: GPUs each actor asks for (fractions share a GPU)")
    p.add_argument("--device", type=int, metavar="K",
                   help="the EGL device to render on (default: the CUDA_VISIBLE_DEVICES one, "
                        "else 0); GLCONTEXT_DEVICE_INDEX overrides it")


def cmd_batch(args: argparse.Namespace) -> int:
    from phongview.app.batch import (
        Job,
        item_state,
        parse_aovs,
        previous_records,
        template_scene,
        write_index,
    )
    from phongview.app.inputs import collect
    from phongview.app.pool import run_pool, threads_per_worker
    from phongview.model.views import orbit_views, parse_views, turned

    start = time.perf_counter()
    try:  # what the command line asked for: a mistake here is a usage error (exit 2)
        items = collect(args.inputs)
        if not items:
            log.warning("no mesh files in %s", ", ".join(args.inputs))
        template = template_scene(args.scene, args.size, args.msaa, args.color_space,
                                  args.background, args.normals)
        if template.camera is not None:
            log.warning("the batch's views replace the scene's camera position and target; "
                        "its fov_y (%g) is kept", template.camera.fov_y)
        up = template.framing.up
        views = turned(orbit_views(args.orbit, args.elevation), up) if args.orbit else \
            parse_views(args.views, args.seed, up)
        aovs = parse_aovs(args.aov)
        if args.device is not None:
            from phongview.gl.devices import choose_device

            choose_device(args.device)  # a bad index: one line naming the devices, now
    except PhongviewError as exc:
        _print_error(exc)
        return 2
    out_dir = Path(args.output)
    if out_dir.exists() and not out_dir.is_dir():
        print(f"phongview: error: the output is a file, not a folder: {out_dir}",
              file=sys.stderr)
        return 2
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a file on the way (a/b where a is a file), no permission, /proc
        print(f"phongview: error: cannot make the output folder {out_dir}: "
              f"{exc.strerror or exc}", file=sys.stderr)
        return 2
    if (unwritable := _unwritable(out_dir)) is not None:
        print(f"phongview: error: cannot write to {out_dir}: {unwritable}", file=sys.stderr)
        return 2
    job = Job(template, [(name, list(map(float, d))) for name, d in views], out_dir,
              args.overwrite, aovs, args.device)
    earlier = previous_records(out_dir)
    records: list[dict[str, object] | None] = [None] * len(items)
    todo, remade = [], 0
    for i, item in enumerate(items):
        state = item_state(job, item)
        if state == "done":
            records[i] = {**earlier.get(item.id, {"id": item.id, "input": str(item.path),
                                                   "status": "ok", "error": None}),
                          "skipped": True}
        else:
            todo.append(i)
            remade += state == "made with other settings"
    if remade:
        log.warning("%s made with other settings: rendering %s again",
                    "1 item was" if remade == 1 else f"{remade} items were",
                    "it" if remade == 1 else "them")
    workers = max(1, min(args.workers, len(todo) or 1))
    threads = threads_per_worker(workers)

    from tqdm import tqdm

    bar = tqdm(total=len(todo), unit="item", disable=not sys.stderr.isatty(), leave=False)

    def done(index: int, record: dict[str, object]) -> None:
        record = {**record, "finished": round(time.time(), 3)}  # Unix time, as it arrived
        records[todo[index]] = record
        bar.update(1)
        if record["status"] != "ok":
            bar.set_postfix(failed=sum(1 for r in records if r and r["status"] != "ok"))
            log.warning("%s", _item_error(str(record["id"]), str(record["error"])))

    try:
        if args.ray:
            from phongview.app.rayrun import run_ray

            run_ray(job, [items[i] for i in todo], args.ray, workers, args.gpus_per_actor, done,
                    args.timeout)
        else:
            run_pool(job, [items[i] for i in todo], workers, threads, args.max_items_per_worker,
                     args.timeout, done)
    finally:
        bar.close()
        write_index(out_dir, [r for r in records if r is not None])
    rendered = [records[i] for i in todo]
    ok = sum(1 for r in rendered if r and r["status"] == "ok")
    failed = sum(1 for r in records if r and r["status"] != "ok")
    wall = time.perf_counter() - start
    images = sum(int(str(r.get("views") or 0)) for r in rendered if r and r["status"] == "ok")
    log.log(SUCCESS, "%d item%s rendered, %d failed, %d skipped (done before); %.1f images/s, "
            "%.1f s", ok, "" if ok == 1 else "s", failed, len(items) - len(todo),
            images / wall if wall > 0 else 0.0, wall)
    return 0 if failed == 0 else EXIT_ERROR


def _whole(what: str, most: int | None = None) -> Callable[[str], int]:
    """An argparse type: a whole number of ``what``, 1 or more (and at most ``most``)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = 0
        if value < 1 or (most is not None and value > most):
            bound = "1 or more" if most is None else f"1 to {most:,}"
            raise argparse.ArgumentTypeError(f"expected a number of {what} ({bound}), "
                                              f"got {text!r}")
        return value

    return parse


_count = _whole("frames")


def _fps(text: str) -> float:
    try:
        return check_fps(float(text))
    except (ValueError, PhongviewError):
        raise argparse.ArgumentTypeError(f"{fps_expected()}, got {text!r}") from None


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0 < value < math.inf:
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def _turns(text: str) -> float:
    from phongview.model.motion import check_turns

    try:
        return check_turns(float(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of turns, got {text!r}") from None
    except PhongviewError as exc:  # out of range
        raise _as_typed(exc, "turns", text) from None


def _elevation(text: str) -> float:
    from phongview.model.motion import check_elevation

    try:
        value = float(text)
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


def _clip_frames(args: argparse.Namespace) -> int | None:
    """The clip's frame count from --turntable or --duration (None for a plain image)."""
    if args.duration is not None and args.turntable is not None:
        raise UsageError("--turntable N and --duration S both set the frame count: give one")
    if args.duration is not None:  # positive and finite, as _seconds and _fps parsed them
        count = float(args.duration) * float(args.fps)
        if count > MAX_FRAMES:
            raise PhongviewError(f"--duration {args.duration:g} s at {args.fps:g} fps is "
                                 f"{count:,.0f} frames; a clip has at most {MAX_FRAMES:,}")
        return max(1, round(count))
    return None if args.turntable is None else check_frames(int(args.turntable))


def _unwritable(folder: Path) -> str | None:
    """Why nothing can be written in ``folder`` (a read-only mount, no permission), found by
    writing: a batch says it once, before any item, not once an item."""
    import tempfile

    try:
        with tempfile.TemporaryFile(dir=folder):
            return None
    except OSError as exc:
        return str(exc.strerror or exc)


def _item_error(item_id: str, error: str) -> str:
    """A failed item's line, naming it once: most errors name the file ("empty.stl holds
    nothing", "cannot read fuze.obj (...)"), whose first mention the item's id replaces."""
    name = Path(item_id).name
    after = r"(?![\w/\\-]|\.\w)"  # the name ends there: not "c.obj" of "c.obj.png"
    if "." not in name:  # a manifest's own id ("1", "duck_red"): no file name to find
        return f"{item_id}: {error}"
    # The file's name as a word of its own: not inside another ("a.obj" in "data.obj"),
    # and not the end of a path, where the error names the file in full already.
    found = re.search(rf"(?<![\w./\\-]){re.escape(name)}{after}", error)
    if found is None:
        return error if re.search(rf"[/\\]{re.escape(name)}{after}", error) else \
            f"{item_id}: {error}"
    return error[:found.start()] + item_id + error[found.end():]


def cmd_clip(args: argparse.Namespace, frames: int | None) -> int:
    """``render --turntable`` / ``--duration`` / ``--path``: a clip on one Renderer."""
    from phongview.app.motion import camera_path_size, read_camera_path, write_cameras
    from phongview.gl.clips import turntable_for, write_clip
    from phongview.gl.renderer import Renderer
    from phongview.io.output import image_format
    from phongview.io.video import open_clip

    scene = resolve_scene(args)
    if args.path and args.size is None and (size := camera_path_size(Path(args.path))):
        scene = scene.with_settings(width=size[0], height=size[1])  # as the views were made
        log.info("playing %s at its views' size, %dx%d", args.path, *size)
    assert scene.mesh is not None
    output = Path(args.output) if args.output else Path.cwd() / f"{_stem(scene.mesh.path)}.gif"
    open_clip(output, args.fps).abort()  # an unknown kind of clip is refused before any work
    numbered = "%" in output.name  # only numbered frames of an alpha format keep it
    if scene.render.transparent and not (numbered and image_format(
            Path(str(output) % 0))[1]):
        _no_alpha(output, "numbered frames such as frames/%04d.png")
    if args.cameras_out:
        check_output(Path(args.cameras_out))  # refused before any work; written after it
        if Path(args.cameras_out).resolve() == output.resolve():
            raise UsageError("--cameras-out names the clip's own file: give another")
    for flag, given in (("--turns", args.turns != DEFAULT_TURNS),
                        ("--elevation", args.elevation is not None)):
        if args.path and given:
            log.warning("%s is for turntables: a camera path's cameras are used as given", flag)
    mesh = _load(scene.mesh)
    if args.path:
        cameras = read_camera_path(Path(args.path), frames)
    else:
        assert frames is not None
        cameras = turntable_for(scene, mesh, frames, args.turns, args.elevation)
    start = time.perf_counter()
    with Renderer() as renderer:
        write_clip(renderer, scene, mesh, cameras, output, args.fps, args.dither)
    if args.cameras_out:  # only for a clip that was written: nothing left behind by a failure
        write_cameras(Path(args.cameras_out), cameras)
    log.info("drew and encoded %d frames in %.2f s", len(cameras), time.perf_counter() - start)
    log.log(SUCCESS, "wrote %s (%d frame%s)", output, len(cameras),
            "" if len(cameras) == 1 else "s")
    return 0


def _load(source: MeshSource) -> Mesh:
    """The scene's mesh, its load time said with -v and its warnings printed."""
    from phongview.io.loading import load_mesh

    start = time.perf_counter()
    mesh = load_mesh(source)
    log.info("loaded %s: %s triangle%s in %.2f s", source.path, f"{mesh.triangle_count:,}",
             "" if mesh.triangle_count == 1 else "s", time.perf_counter() - start)
    for note in mesh.warnings:
        log.warning("%s", note)
    return mesh


def cmd_render(args: argparse.Namespace) -> int:
    from phongview.gl.context import prepare_headless_context, wait_for_preparation

    prepare_headless_context()  # the driver loads while the mesh is read
    try:
        return _render(args)
    finally:
        wait_for_preparation()


def _render(args: argparse.Namespace) -> int:
    from phongview.gl.renderer import SOFTWARE_BATCH, Renderer
    from phongview.io.output import image_format, write_image
    from phongview.io.video import is_clip_only

    frames = _clip_frames(args)
    if frames is not None or args.path or (args.output and is_clip_only(args.output)):
        return cmd_clip(args, frames or (None if args.path else 72))
    for flag, given in (("--cameras-out", args.cameras_out), ("--dither", args.dither),
                        ("--elevation", args.elevation is not None),
                        ("--turns", args.turns != DEFAULT_TURNS),
                        ("--fps", args.fps != DEFAULT_FPS)):
        if given:
            log.warning("%s is for clips (--turntable, --duration, --path): not used for an "
                        "image", flag)
    scene = resolve_scene(args)
    assert scene.mesh is not None
    output = Path(args.output) if args.output else Path.cwd() / f"{_stem(scene.mesh.path)}.png"
    check_output(output)
    _, keeps_alpha = image_format(output)  # an unknown extension is refused before any work
    if scene.render.transparent and not keeps_alpha:
        _no_alpha(output)
    mesh = _load(scene.mesh)  # first: a bad file is reported as such, GL or not
    start = time.perf_counter()
    with Renderer() as renderer:
        made = time.perf_counter()
        if log.isEnabledFor(logging.INFO):  # ctx.info queries the GL: only when asked
            log.info("OpenGL context in %.2f s (%s)", made - start,
                     renderer.ctx.info.get("GL_RENDERER", "?"))
        if renderer.software:  # one frame: bound llvmpipe's binned memory (SOFTWARE_BATCH)
            renderer.batch_triangles = SOFTWARE_BATCH
        image = renderer.render(scene, mesh)
        drawn = time.perf_counter()
        log.info("drew %dx%d in %.2f s (programs and uploads included)", scene.render.width,
                 scene.render.height, drawn - made)
    write_image(output, image, scene.render.color_space, scene.render.transparent)
    log.info("encoded and wrote in %.2f s", time.perf_counter() - drawn)
    log.log(SUCCESS, "wrote %s", output)
    return 0


def _no_alpha(output: Path, instead: str = ".png or .webp") -> None:
    log.warning("%s keeps no transparency: the transparent background is written black "
                "(write %s)", output.name, instead)


def check_output(path: Path) -> None:
    """Refuse, before any work, an output that cannot be written."""
    if path.is_dir():
        raise PhongviewError(f"output is a directory: {path}")
    if not path.parent.is_dir():
        raise PhongviewError(f"output directory does not exist: {path.parent}")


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

    if args.batch:
        from phongview.bench.batchbench import check_pyrender_python, run_batch_bench

        if args.pyrender_python:
            check_pyrender_python(args.pyrender_python)
        print(run_batch_bench(renders=200 if args.quick else 2000, runs=1 if args.quick else 3,
                              pyrender_python=args.pyrender_python))
        return 0
    if args.pyrender_python:
        raise UsageError("--pyrender-python goes with --batch")
    if args.clips:
        from phongview.bench.clips import report, run_clip_bench

        print(report(run_clip_bench(runs=1 if args.quick else 3)))
        return 0
    for destination in (args.json, args.plot):  # refused now, not after two minutes' run
        if destination:
            check_output(Path(destination))
    only = tuple(args.only) if args.only else ("goal", "accuracy", "scaling", "skips")
    return run_bench(quick=args.quick, json_path=args.json, plot_path=args.plot, only=only)


COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "render": cmd_render, "view": cmd_view, "bench": cmd_bench, "batch": cmd_batch,
}


#: A success line (the path written) is shown by default and hidden by --quiet: between
#: INFO (--verbose only) and WARNING.
SUCCESS = logging.INFO + 5


class _StderrLines(logging.Handler):
    """Messages as one line each, ``phongview: warning: ...`` (or just the text for successes
    and progress), on the current stderr."""

    def emit(self, record: logging.LogRecord) -> None:
        text = record.getMessage()
        if record.levelno >= logging.WARNING:
            text = f"{record.levelname.lower()}: {text}"
        print(f"phongview: {text}", file=sys.stderr)


def _setup_logging(args: argparse.Namespace) -> None:
    logger = logging.getLogger("phongview")
    if not any(isinstance(h, _StderrLines) for h in logger.handlers):
        logger.addHandler(_StderrLines())
        logger.propagate = False
    quiet, verbose = getattr(args, "quiet", False), getattr(args, "verbose", False)
    logger.setLevel(logging.ERROR if quiet else logging.INFO if verbose else SUCCESS)


class Stopped(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where Ctrl+C would be, so that the same clean-up runs: no
    partial clip, frame or image is left (``timeout``, ``kill`` and CI cancellation send
    SIGTERM)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


@contextlib.contextmanager
def _stop_cleanly_on_signals(on: bool = True) -> Iterator[None]:
    """With ``on``, SIGTERM and SIGHUP raise ``Stopped`` while the command runs (the
    handlers the caller had are put back after it: ``main`` may be called in a longer-lived
    process)."""
    def stop(signum: int, frame: object) -> None:
        raise Stopped(signum)

    previous: dict[int, Any] = {}
    if on and threading.current_thread() is threading.main_thread():  # signals go to it
        for name in ("SIGTERM", "SIGHUP"):
            if hasattr(signal, name):
                number = getattr(signal, name)
                previous[number] = signal.signal(number, stop)
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def _print_error(exc: Exception) -> None:
    """``phongview: error: ...`` on one line, even where a file name holds a newline."""
    print(f"phongview: error: {' '.join(str(exc).splitlines())}", file=sys.stderr)


def _shortened(text: str, most: int = 120) -> str:
    """``text`` on one line of at most ``most`` characters (a 300-character name, a newline)."""
    text = " ".join(text.split())
    return text if len(text) <= most else f"{text[:most // 2]}...{text[-most // 2 + 3:]}"


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # reported by the subcommand's parser (its help, its flags suggested), unless
        words = list(sys.argv[1:] if argv is None else argv)  # it came before the subcommand
        command = _subcommands(parser).get(args.command or "", parser)
        if args.command is None or (extra[0] in words
                                    and words.index(extra[0]) < words.index(args.command)):
            command = parser
        command.error(f"unrecognized arguments: {' '.join(extra)}")
    if args.command is None:  # no subcommand: what there is to do, as a usage error
        parser.print_help(sys.stderr)
        return 2
    _setup_logging(args)
    if not os.environ.get("PHONGVIEW_DEBUG"):  # numpy's overflow notes on bad input: two
        warnings.simplefilter("ignore", RuntimeWarning)  # lines of code, not our one line
    try:
        # Not the viewer: it blocks in glfw's event wait, where Python's handlers never run,
        # and SIGTERM must still end it.
        with _stop_cleanly_on_signals(args.command != "view"):
            return COMMANDS[args.command](args)
    except UsageError as exc:  # as argparse's: the help to read
        _print_error(UsageError(f"{exc} (see phongview {args.command} --help)"))
        return 2
    except PhongviewError as exc:
        _print_error(exc)
    except KeyboardInterrupt as exc:  # Ctrl+C, or a signal that _stop_cleanly_on_signals took
        signum = getattr(exc, "signum", signal.SIGINT)
        said = "interrupted" if signum == signal.SIGINT else \
            f"stopped by {signal.Signals(signum).name}"
        print(f"phongview: error: {said}", file=sys.stderr)
        return 128 + signum  # as a shell reports a signal
    except MemoryError:
        print("phongview: error: out of memory", file=sys.stderr)
    except OSError as exc:  # the system refused a path: too long a name, no permission...
        if os.environ.get("PHONGVIEW_DEBUG"):
            raise
        where = f": {_shortened(str(exc.filename))}" if exc.filename else ""
        print(f"phongview: error: {exc.strerror or exc}{where}", file=sys.stderr)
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
