"""``phongview bench``: frame time against error, scaling, the flat-colour floor, and each skip.

Every time is a steady-state frame: draw plus read-back to numpy, median (min-max) of several
frames after a warm-up, in one process and one context. Error is in 8-bit levels against the
float64 reference of the *exact* sphere (ray-cast, with MSAA's 4 sample positions where MSAA
is on), so it shows what tessellation, interpolation and anti-aliasing each cost and buy.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from phongview.bench.renderer import BenchRenderer
from phongview.bench.timing import Record, interleaved
from phongview.geometry import shapes
from phongview.geometry.mesh import Mesh, Surface
from phongview.gl.renderer import SOFTWARE_BATCH, Renderer
from phongview.model.reference import render_exact_sphere
from phongview.scene.data import (
    Aids,
    AmbientLight,
    Camera,
    DirectionalLight,
    Light,
    Material,
    PointLight,
    RenderSettings,
    Scene,
)

MATERIAL = Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.6, 0.45, 0.3), specular=(0.6, 0.6, 0.6),
                    shininess=40.0)
KEY_LIGHT = DirectionalLight(direction=(-0.4, -0.5, -1.0))
CAMERA = Camera(position=(0.0, 0.0, 3.0), fov_y=45.0)
GOAL_ROUNDS = 9  # interleaved frames of each program in the goal step


def bench_scene(width: int, height: int, msaa: int = 0, mode: str = "phong",
                lights: tuple[Light, ...] = (KEY_LIGHT,), material: Material = MATERIAL) -> Scene:
    return Scene(material=material, ambient=AmbientLight((0.2, 0.2, 0.2)), lights=tuple(lights),
                 camera=CAMERA, render=RenderSettings(width=width, height=height, msaa=msaa,
                                                      shading=mode, background=(0, 0, 0)))


def time_frames(draw: Callable[[], Any], frames: int) -> tuple[float, float, float]:
    """(median, min, max) milliseconds of ``frames`` calls after two warm-up calls (shader
    compilation, uploads and first-touch memory stay out of the steady state)."""
    draw()
    draw()
    times = []
    for _ in range(frames):
        start = time.perf_counter()
        draw()
        times.append((time.perf_counter() - start) * 1000.0)
    return float(np.median(times)), float(min(times)), float(max(times))


def _trimesh_icosphere(subdivisions: int) -> Mesh:
    """trimesh's icosphere with its triangles in the order trimesh writes them (its vertices
    lie on the unit sphere: the normals are the positions)."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    vertices = np.asarray(sphere.vertices, dtype=np.float64)
    faces = np.asarray(sphere.faces, dtype=np.uint32)
    normals = vertices / np.linalg.norm(vertices, axis=1, keepdims=True)
    return Mesh((Surface(vertices, normals, faces, MATERIAL),), name="trimesh icosphere")


def _errors(image: np.ndarray, exact: np.ndarray) -> dict[str, float]:
    diff = np.abs(image[..., :3].astype(np.int16) - exact[..., :3].astype(np.int16)).max(-1)
    return {"error_max_lsb": float(diff.max()), "error_mean_lsb": float(diff.mean()),
            "error_p999_lsb": float(np.percentile(diff, 99.9))}


class Bench:
    def __init__(self, renderer: BenchRenderer, quick: bool) -> None:
        self.r = renderer
        self.quick = quick
        self.frames = 3 if quick else 5
        self.records: list[Record] = []
        self._spheres: dict[int, Mesh] = {}

    def sphere(self, subdivisions: int) -> Mesh:
        if subdivisions not in self._spheres:
            self._spheres[subdivisions] = shapes.icosphere(subdivisions, material=MATERIAL)
        return self._spheres[subdivisions]

    def measure(self, case: str, scene: Scene, mesh: Mesh, exact: np.ndarray | None = None,
                note: str = "") -> Record:
        median, low, high = time_frames(lambda: self.r.render(scene, mesh), self.frames)
        errors = _errors(self.r.render(scene, mesh), exact) if exact is not None else {}
        rec = Record(case, scene.render.shading, scene.render.msaa, mesh.triangle_count,
                     scene.render.width, scene.render.height, len(scene.lights),
                     median, low, high, note=note, **errors)
        self.records.append(rec)
        return rec

    def floor(self, scene: Scene, mesh: Mesh, cull: bool = False) -> Record:
        """The same geometry with a flat-colour shader: rasterise and read back, no shading.
        ``cull``: the floor the goal is measured against, culled exactly as the Phong frame
        is (same triangles, same order); without it, the minimal program (every triangle)."""
        median, low, high = time_frames(lambda: self.r.render_flat_color(scene, mesh, cull),
                                        self.frames)
        rec = Record("floor", "flat_color", scene.render.msaa, mesh.triangle_count,
                     scene.render.width, scene.render.height, 0, median, low, high,
                     note="culled like the Phong frame" if cull else "minimal: no culling")
        self.records.append(rec)
        return rec

    # -- the cases --------------------------------------------------------------------------
    def accuracy(self) -> None:
        """Run time against error: tessellation x shading mode x MSAA on the exact sphere."""
        width, height = (320, 240) if self.quick else (1920, 1080)
        levels = (1, 3, 5) if self.quick else (1, 2, 3, 4, 5, 6, 7, 8)  # 80 .. 1.31M faces
        for msaa in (0, 4):
            exact = render_exact_sphere(bench_scene(width, height, msaa), samples=msaa or 1)
            for level in levels:
                mesh = self.sphere(level)
                floor = self.floor(bench_scene(width, height, msaa), mesh, cull=True)
                for mode in ("phong", "gouraud", "flat"):
                    scene = bench_scene(width, height, msaa, mode)
                    rec = self.measure("accuracy", scene, mesh, exact)
                    rec.ratio_to_floor = rec.frame_ms_median / floor.frame_ms_median

    def scaling(self) -> None:
        faces = (10_000, 100_000) if self.quick else (10_000, 100_000, 1_000_000, 4_000_000)
        for count in faces:  # a UV sphere of about ``count`` faces (4 n^2 for n rings)
            mesh = shapes.uv_sphere(int(math.sqrt(count / 4)), material=MATERIAL)
            self.measure("scale_faces", bench_scene(*((320, 240) if self.quick else (1920, 1080))),
                         mesh)
        pixels = ((320, 240), (640, 480)) if self.quick else (
            (640, 400), (1280, 800), (1920, 1080), (2560, 1600), (3840, 2160))
        mesh = self.sphere(4 if self.quick else 6)
        for width, height in pixels:
            self.measure("scale_pixels", bench_scene(width, height), mesh)
        rng = np.random.default_rng(0)
        for count in (0, 1, 4, 16, 64):
            lights = tuple(PointLight(position=tuple(rng.uniform(-3, 3, 3) + (0, 0, 2)),
                                      diffuse=(0.05,) * 3, specular=(0.05,) * 3)
                           for _ in range(count))
            self.measure("scale_lights", bench_scene(*((320, 240) if self.quick else (1920, 1080)),
                                                lights=lights), mesh)

    def goal(self) -> None:
        """The issue's reference scene: 1.31M faces at 1080p, one light, against the culled
        floor, on the bench's own icosphere and on trimesh's (in its file order), with the
        lower bounds beside it."""
        level = 5 if self.quick else 8
        size = (640, 360) if self.quick else (1920, 1080)
        meshes = {"phongview's icosphere": self.sphere(level),
                  "trimesh's icosphere": _trimesh_icosphere(level)}
        for name, mesh in meshes.items():
            for msaa in (0, 4):
                self._goal_rounds(name, bench_scene(*size, msaa), mesh)

    def _goal_rounds(self, name: str, scene: Scene, mesh: Mesh) -> None:
        """Each program draws one frame in turn, GOAL_ROUNDS times (interleaved, so that the
        machine's drift falls on all of them alike): the minimal and the culled floor, the
        lower bounds, the Phong frame; each ratio is to the culled floor of the same rounds."""
        r = self.r
        draws: dict[tuple[str, str, str], Callable[[], Any]] = {
            ("floor", "flat_color", "minimal: no culling"):
                lambda: r.render_flat_color(scene, mesh),
            ("floor", "flat_color", "culled like the Phong frame"):
                lambda: r.render_flat_color(scene, mesh, cull=True)}

        def bound(program: str) -> Callable[[], Any]:
            return lambda: r.render_floor(scene, mesh, True, program)

        for program, (label, what) in BenchRenderer.LOWER_BOUNDS.items():
            draws["bound", label, f"lower bound: {what}"] = bound(program)
        draws["goal", "phong", "phongview's Phong frame"] = lambda: r.render(scene, mesh)
        times = interleaved(list(draws.values()), 3 if self.quick else GOAL_ROUNDS)
        culled = float(np.median(times[1]))
        for (case, mode, note), frame_ms in zip(draws, times, strict=True):
            rec = Record(case, mode, scene.render.msaa, mesh.triangle_count, scene.render.width,
                         scene.render.height, len(scene.lights), float(np.median(frame_ms)),
                         min(frame_ms), max(frame_ms), note=f"{note}, {name}")
            if case != "floor":
                rec.ratio_to_floor = rec.frame_ms_median / culled
            self.records.append(rec)

    def skips(self) -> None:
        """Each skip on against off on the same scene."""
        size = (640, 360) if self.quick else (1920, 1080)
        mesh = self.sphere(5 if self.quick else 8)
        no_spec = dataclasses.replace(MATERIAL, specular=(0.0, 0.0, 0.0))
        dark = tuple(DirectionalLight(direction=(0.1 * i, -1.0, -1.0), diffuse=(0, 0, 0),
                                      specular=(0, 0, 0)) for i in range(15))
        cases = {
            "zero specular compiled out": bench_scene(*size, material=no_spec),
            "15 zero-colour lights compiled out": bench_scene(*size, lights=(KEY_LIGHT, *dark)),
        }
        for name, scene in cases.items():
            self._switched("specialise", name, scene, mesh)
        for lights in ((), (KEY_LIGHT,)):  # what no lights save against one
            self.measure("skip", bench_scene(*size, lights=lights), mesh,
                         note=f"no lights (ambient only) against one: {len(lights)} lights")
        self._switched("cull", "back-face culling (closed mesh)", bench_scene(*size), mesh)
        self._order_skip(size, mesh)
        self._upload_skip(size, mesh)
        self._context_skip(size, mesh)
        for msaa in (0, 4):
            self.measure("skip", bench_scene(*size, msaa), mesh,
                         note=f"MSAA resolve only when on: msaa {msaa}")

    def aids(self) -> None:
        """Each viewer aid on against all of them off, in interleaved rounds, at 1080p with
        4x MSAA: on the 1.31M-face sphere and on the cow. What turning one on costs (off
        compiles nothing in: the off frame is the plain program's)."""
        from phongview.io.loading import load_mesh
        from phongview.resources import asset_dir

        size = (640, 360) if self.quick else (1920, 1080)
        cow = Scene.from_mesh(str(asset_dir() / "cow.obj"), width=size[0], height=size[1],
                              msaa=4)
        assert cow.mesh is not None
        models = [("sphere", bench_scene(*size, msaa=4), self.sphere(5 if self.quick else 8)),
                  ("cow", cow, load_mesh(cow.mesh))]
        cases = {"all off": Aids(), "edges (all)": Aids(edges="all"),
                 "edges (feature)": Aids(edges="feature"), "grid": Aids(grid=True),
                 "axes": Aids(axes=True), "section (x)": Aids(clip="x")}
        for model, base, mesh in models:
            scenes = [dataclasses.replace(base, aids=aids) for aids in cases.values()]
            draws: list[Callable[[], Any]] = [
                functools.partial(self.r.render, scene, mesh) for scene in scenes]
            times = interleaved(draws, self.frames)
            off = float(np.median(times[0]))
            for name, ms in zip(cases, times, strict=True):
                median = float(np.median(ms))
                self.records.append(Record(
                    "aid", "phong", 4, mesh.triangle_count, *size, len(base.lights), median,
                    float(min(ms)), float(max(ms)),
                    note=f"{model}, {name}: {median / off:.2f}x all off"))

    def antialiasing(self) -> None:
        from phongview.bench.quality import antialiasing

        antialiasing(self)

    def transparency(self) -> None:
        from phongview.bench.quality import transparency

        transparency(self)

    def _on_off(self, note: str, size: tuple[int, int], mesh: Mesh,
                on: Callable[[], Any], off: Callable[[], Any]) -> None:
        for name, draw in (("on", on), ("off", off)):
            median, low, high = time_frames(draw, self.frames)
            self.records.append(Record("skip", "phong", 0, mesh.triangle_count, *size, 1,
                                       median, low, high, note=f"{note}: {name}"))

    def _switched(self, switch: str, name: str, scene: Scene, mesh: Mesh,
                  on: Any = True, off: Any = False, fresh_upload: bool = False) -> None:
        """The renderer's ``switch`` set to ``on`` then ``off`` on the same scene, then put
        back; ``fresh_upload``: each setting on its own upload of the mesh."""
        kept = getattr(self.r, switch)
        try:
            for label, value in (("on", on), ("off", off)):
                setattr(self.r, switch, value)
                drawn = Mesh(mesh.surfaces, mesh.name) if fresh_upload else mesh
                self.measure("skip", scene, drawn, note=f"{name}: {label}")
        finally:
            setattr(self.r, switch, kept)

    def _order_skip(self, size: tuple[int, int], mesh: Mesh) -> None:
        """Triangles in spatial order against the mesh's own; batched draws on llvmpipe."""
        for msaa in (0, 4):
            self._switched("reorder", f"triangles in spatial order, msaa {msaa}",
                           bench_scene(*size, msaa), mesh, fresh_upload=True)
        if self.r.software:  # what bounding llvmpipe's binned memory costs (the CLI does)
            self._switched("batch_triangles", f"draws batched by {SOFTWARE_BATCH} (bounded "
                           "software scene memory), msaa 4", bench_scene(*size, 4), mesh,
                           on=SOFTWARE_BATCH, off=0)

    def _upload_skip(self, size: tuple[int, int], mesh: Mesh) -> None:
        scene = bench_scene(*size)

        def reupload() -> None:  # what a renderer without a mesh cache does each frame
            self.r.render(scene, Mesh(mesh.surfaces, mesh.name))

        self._on_off("geometry uploaded once", size, mesh,
                     lambda: self.r.render(scene, mesh), reupload)

    def _context_skip(self, size: tuple[int, int], mesh: Mesh) -> None:
        """A batch (turntable) render: one Renderer for every frame, or a fresh one each."""
        scene = bench_scene(*size)

        def fresh() -> None:
            with Renderer() as renderer:
                renderer.render(scene, mesh)

        self._on_off("context, programs, buffers reused", size, mesh,
                     lambda: self.r.render(scene, mesh), fresh)


#: case: (what grows, its value in a record, the unit of the fitted slope, the slope's label)
_SCALING: dict[str, tuple[str, Callable[[Record], float], float, str]] = {
    "scale_faces": ("faces", lambda r: r.faces, 1e6, "per million faces"),
    "scale_pixels": ("pixels", lambda r: r.width * r.height, 1e6, "per megapixel"),
    "scale_lights": ("lights", lambda r: r.lights, 1.0, "per light"),
}


def curve_shapes(records: list[Record]) -> list[str]:
    """Each scaling curve's shape: the least-squares line (fixed cost + cost per unit, with its
    R^2) and the local exponent d log t / d log x between the two largest points (1: linear
    there; below 1: fixed costs still show)."""
    lines = []
    for case, (what, value, unit, label) in _SCALING.items():
        points = sorted((value(r), r.frame_ms_median) for r in records if r.case == case)
        if len(points) < 3:  # two points fit any line exactly: no shape to report
            continue
        x = np.array([p[0] for p in points], dtype=np.float64) / unit
        t = np.array([p[1] for p in points])
        slope, intercept = np.polyfit(x, t, 1)
        fitted = intercept + slope * x
        spread = float(np.sum((t - t.mean()) ** 2))
        r2 = 1.0 - float(np.sum((t - fitted) ** 2)) / spread if spread > 0 else 1.0
        text = (f"{what}: {intercept:.1f} ms + {slope:.2f} ms {label} (R^2 {r2:.3f})")
        (x1, t1), (x2, t2) = points[-2], points[-1]
        if x1 > 0 and t1 > 0:
            exponent = math.log(t2 / t1) / math.log(x2 / x1)
            text += f"; local exponent {exponent:.2f} from {x1:,.0f} to {x2:,.0f} {what}"
        lines.append(text)
    return lines


LEGEND = """\
ms: frame time (draw and read-back), median (min-max) of the frames measured
err: 8-bit levels off the float64 ray-cast exact sphere: max, mean, 99.9th percentile (aa:
  at the silhouette, against the reference's 256-sample image, "within 2" over all pixels,
  FLIP the mean over the image; transparency: against the reference, at 200x150)
x floor: frame time / the flat-colour floor (the same triangles in the same order, culled as
  the Phong frame is, one colour, same target and read-back); on the row it describes"""


def render_table(records: list[Record]) -> str:
    """The records as a table 100 columns wide; a row's note follows it, indented."""
    head = (f"{'case':<13}{'mode':<11}{'msaa':>4}{'faces':>8}{'size':>10}{'lights':>7}"
            f"{'ms (min-max)':>20}{'err max':>8}{'mean':>6}{'p99.9':>6}{'x floor':>7}")
    lines = [head, "-" * len(head)]
    for r in records:
        err = (f"{r.error_max_lsb:>8.0f}{r.error_mean_lsb or 0.0:>6.2f}"
               f"{r.error_p999_lsb or 0.0:>6.1f}" if r.error_max_lsb is not None else " " * 20)
        ratio = f"{r.ratio_to_floor:>7.2f}" if r.ratio_to_floor is not None else ""
        timing = f"{r.frame_ms_median:.1f} ({r.frame_ms_min:.1f}-{r.frame_ms_max:.1f})"
        lines.append(f"{r.case:<13}{r.mode:<11}{r.msaa:>4}{r.faces:>8}"
                     f"{f'{r.width}x{r.height}':>10}{r.lights:>7}{timing:>20}{err}{ratio}"
                     .rstrip())
        if r.note:
            lines.append(f"    {r.note}"[:100])
    return "\n".join(lines)


STEPS = ("goal", "accuracy", "scaling", "skips", "aids", "antialiasing", "transparency")


def run_bench(quick: bool = False, json_path: str | None = None,
              plot_path: str | None = None, only: tuple[str, ...] = STEPS) -> int:
    from phongview.io.atomic import write_atomic

    start = time.perf_counter()
    with BenchRenderer() as renderer:
        bench = Bench(renderer, quick)
        for step in (getattr(bench, name) for name in STEPS if name in only):
            step()
            print(f"phongview bench: {step.__name__} done ({time.perf_counter() - start:.0f} s)",
                  file=sys.stderr)
        info = renderer.ctx.info.get("GL_RENDERER", "?")
    print(f"GL renderer: {info}; frames per configuration: {bench.frames} after two warm-up frames")
    print(render_table(bench.records))
    print(LEGEND)
    shapes = curve_shapes(bench.records)
    if shapes:
        print("curve shapes:")
        for line in shapes:
            print(f"  {line}")
    if json_path:
        data = [dataclasses.asdict(r) for r in bench.records]
        write_atomic(Path(json_path), json.dumps(data, indent=1).encode())
    if plot_path:
        from phongview.bench.plot import plot_time_against_error

        plot_time_against_error(bench.records, Path(plot_path))
    return 0
