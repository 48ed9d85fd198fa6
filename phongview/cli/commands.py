"""The ``render``, ``view`` and ``bench`` commands (``batch``: ``batch_command``)."""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from phongview.cli.flags import DEFAULT_FPS, DEFAULT_TURNS, resolve_scene, scene_options
from phongview.cli.messages import SUCCESS
from phongview.errors import PhongviewError, UsageError
from phongview.io.surfaces import mesh_stem
from phongview.io.video import MAX_FRAMES, check_frames
from phongview.scene.terms import encoding_of

if TYPE_CHECKING:
    import numpy as np

    from phongview.geometry.mesh import Mesh
    from phongview.scene.data import MeshSource, Scene

log = logging.getLogger("phongview")

#: ``-o -``: the image on stdout.
STDOUT = "-"
#: The viewer's libraries, by the module name that fails to import.
VIEWER_PACKAGES = {"glfw": "glfw", "imgui_bundle": "imgui-bundle"}


def _clip_frames(args: argparse.Namespace) -> int | None:
    """The clip's frame count from --turntable or --duration (None for a plain image)."""
    if args.duration is not None and args.turntable is not None:
        raise UsageError("--turntable N and --duration S both set the frame count: give one")
    if args.duration is not None:  # positive and finite, as seconds and fps parsed them
        count = float(args.duration) * float(args.fps)
        if count > MAX_FRAMES:
            raise PhongviewError(f"--duration {args.duration:g} s at {args.fps:g} fps is "
                                 f"{count:,.0f} frames; a clip has at most {MAX_FRAMES:,}")
        return max(1, round(count))
    return None if args.turntable is None else check_frames(int(args.turntable))


def cmd_clip(args: argparse.Namespace, frames: int | None) -> int:
    """``render --turntable`` / ``--duration`` / ``--path``: a clip on one Renderer."""
    from phongview.api.motion import camera_path_size, read_camera_path, write_cameras
    from phongview.gl.clips import turntable_for, write_clip
    from phongview.gl.renderer import Renderer
    from phongview.io.output import image_format
    from phongview.io.video import open_clip

    scene = resolve_scene(args)
    if args.path and args.size is None and (size := camera_path_size(Path(args.path))):
        scene = scene.with_settings(width=size[0], height=size[1])  # as the views were made
        log.info("playing %s at its views' size, %dx%d", args.path, *size)
    assert scene.mesh is not None
    output = Path(args.output) if args.output else Path.cwd() / f"{mesh_stem(scene.mesh.path)}.gif"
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
    mesh = load(scene.mesh)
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


def load(source: MeshSource) -> Mesh:
    """The scene's mesh, its load time said with -v and its warnings printed."""
    from phongview.io.loading import load_mesh

    start = time.perf_counter()
    mesh = load_mesh(source)
    log.info("loaded %s: %s in %.2f s", source.path, mesh.described(),
             time.perf_counter() - start)
    for note in mesh.warnings:
        log.warning("%s", note)
    return mesh


def cmd_render(args: argparse.Namespace) -> int:
    from PIL import Image, PngImagePlugin  # noqa: F401 - see below

    from phongview.gl.context import prepare_headless_context, wait_for_preparation

    # The driver loads while the mesh is read. Its dlopen holds the loader's lock: an import
    # of a C extension beside it waits (Pillow's took 35 ms instead of 10, and its PNG
    # plugin's, through fractions' _decimal, 16 instead of 1), so the readers of the texture
    # and of the image (PNG, the most common of both) are imported first.
    prepare_headless_context()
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
    to_stdout = args.output == STDOUT  # -o -: a PNG on stdout, for pipes
    if to_stdout and (args.show == "all" or args.compare):
        raise UsageError("-o - writes one image on stdout: not with --show all or --compare")
    output = Path("stdout.png") if to_stdout else Path(args.output) if args.output else \
        Path.cwd() / f"{mesh_stem(scene.mesh.path)}.png"
    if not to_stdout:
        check_output(output)
    _, keeps_alpha = image_format(output)  # an unknown extension is refused before any work
    if scene.render.transparent and not keeps_alpha:
        _no_alpha(output)
    mesh = load(scene.mesh)  # first: a bad file is reported as such, GL or not
    start = time.perf_counter()
    with Renderer() as renderer:
        made = time.perf_counter()
        if log.isEnabledFor(logging.INFO):  # ctx.info queries the GL: only when asked
            log.info("OpenGL context in %.2f s (%s)", made - start,
                     renderer.ctx.info.get("GL_RENDERER", "?"))
        if renderer.software:  # one frame: bound llvmpipe's binned memory (SOFTWARE_BATCH)
            renderer.batch_triangles = SOFTWARE_BATCH
        if args.compare:
            image = _compare(renderer, scene, mesh, args.compare)
        elif args.terms:
            image = _term_strip(renderer, scene, mesh)
            scene = scene.with_settings(color_space="linear")  # the strip's own encoding
        else:
            image = renderer.render(scene, mesh)
            if args.show == "all":
                _write_terms(renderer, scene, mesh, output)
        drawn = time.perf_counter()
        log.info("drew %dx%d in %.2f s (programs and uploads included)", scene.render.width,
                 scene.render.height, drawn - made)
    if not args.terms and not args.compare and (image == image[0, 0]).all():
        log.warning("the image is one flat colour: the model covers no pixel of it (it is "
                    "behind the camera, outside the view, or thinner than a pixel)")
    if to_stdout:
        import sys

        from phongview.io.output import encode_image

        sys.stdout.buffer.write(encode_image(output, image, encoding_of(scene),
                                             scene.render.transparent))
        sys.stdout.flush()
        return 0
    write_image(output, image, encoding_of(scene), scene.render.transparent)
    log.info("encoded and wrote in %.2f s", time.perf_counter() - drawn)
    log.log(SUCCESS, "wrote %s", output)
    return 0


def _term_strip(renderer: Any, scene: Scene, mesh: Mesh) -> np.ndarray:
    """``--terms``: ambient + diffuse + specular = total, each tile the scene at the strip's
    tile size in linear light, the total too (so that the tiles add up)."""
    from phongview.io.strip import compose, tile_size
    from phongview.scene.terms import TERMS, showing

    width, height = scene.render.width, scene.render.height
    tile_w, tile_h, _ = tile_size(width, height)
    tile = scene.with_settings(width=tile_w, height=tile_h, color_space="linear")
    tiles = [renderer.render(showing(tile, term), mesh) for term in (*TERMS, "total")]
    background = tuple(int(round(min(max(c, 0.0), 1.0) * 255)) for c in scene.render.background)
    return compose(tiles, width, (background[0], background[1], background[2]))


def _compare(renderer: Any, scene: Scene, mesh: Mesh, modes: str) -> np.ndarray:
    """``--compare``: the grid of the modes and their errors; the table on stdout."""
    from phongview.bench.compare import compare, grid, parse_modes, table

    results = compare(renderer, scene, mesh, parse_modes(modes))
    print(table(results))
    background = tuple(int(c) for c in results[0].image[0, 0, :3])
    return grid(results, (background[0], background[1], background[2]))


def _write_terms(renderer: Any, scene: Scene, mesh: Mesh, output: Path) -> None:
    """``--show all``: beside the total, each term as ``<name>.<term><suffix>``."""
    from phongview.io.output import write_image
    from phongview.scene.terms import TERMS, showing

    for term in TERMS:
        path = output.with_name(f"{output.stem}.{term}{output.suffix}")
        write_image(path, renderer.render(showing(scene, term), mesh), "linear",
                    scene.render.transparent)
        log.log(SUCCESS, "wrote %s", path)


def _no_alpha(output: Path, instead: str = ".png or .webp") -> None:
    log.warning("%s keeps no transparency: the transparent background is written black "
                "(write %s)", output.name, instead)


def check_output(path: Path) -> None:
    """Refuse, before any work, an output that cannot be written."""
    if path.is_dir():
        raise PhongviewError(f"output is a directory: {path}")
    if not path.parent.is_dir():
        raise PhongviewError(f"output directory does not exist: {path.parent}")


def cmd_view(args: argparse.Namespace) -> int:
    if args.show == "all":
        raise UsageError("--show all writes each term to a file: it is for phongview render")
    if args.save:  # refused now, not when Ctrl+S is pressed after the work
        if Path(args.save).suffix.lower() != ".toml":
            raise UsageError(f"--save writes a scene file (.toml), got {args.save!r}")
        check_output(Path(args.save))
    try:
        from phongview.ui.viewer import ViewerOptions, run_viewer
    except ModuleNotFoundError as exc:
        _no_viewer_package(exc)
    if args.frame_log:
        check_output(Path(args.frame_log))  # refused now, not at the first frame
    return run_viewer(ViewerOptions(scene_options(args), args.save, args.hide_panel,
                                    args.frame_log))


def _no_viewer_package(exc: ModuleNotFoundError) -> NoReturn:
    """The one line for a viewer library that is not installed (or ``exc`` as it is)."""
    root = (exc.name or "").partition(".")[0]
    if root not in VIEWER_PACKAGES:
        raise exc
    raise PhongviewError(f"the viewer needs the {VIEWER_PACKAGES[root]} package, which is "
                         f"not installed: pip install {VIEWER_PACKAGES[root]}") from None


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
    if args.json == "-":
        raise UsageError("bench's --json takes the file to write")
    if args.viewer:
        if args.json:
            check_output(Path(args.json))
        try:
            from phongview.ui.bench import run_viewer_bench
        except ModuleNotFoundError as exc:
            _no_viewer_package(exc)
        print(run_viewer_bench(args.json))
        return 0
    if args.clips:
        from phongview.bench.clips import report, run_clip_bench

        print(report(run_clip_bench(runs=1 if args.quick else 3)))
        return 0
    if args.json == "-":
        raise UsageError("bench's --json takes the file to write")
    for destination in (args.json, args.plot):  # refused now, not after two minutes' run
        if destination:
            check_output(Path(destination))
    only = tuple(args.only) if args.only else ("goal", "accuracy", "scaling", "skips")
    return run_bench(quick=args.quick, json_path=args.json, plot_path=args.plot, only=only)


def cmd_probe(args: argparse.Namespace) -> int:
    """``phongview probe``: the model at ``--pixel``, as lines or as JSON."""
    import json

    from phongview.api.probe import probe

    if args.show == "all":
        raise UsageError("--show all is for phongview render: probe one term, or the total")
    scene = resolve_scene(args)
    if args.json not in (None, "-"):
        check_output(Path(args.json))
    found = probe(scene, *args.pixel)
    if args.json is None:
        print("\n".join(found.lines()))
    elif args.json == "-":
        print(json.dumps(found.record(), indent=1))
    else:
        from phongview.io.atomic import write_atomic

        write_atomic(Path(args.json), json.dumps(found.record(), indent=1).encode())
        log.log(SUCCESS, "wrote %s", args.json)
    return 0
