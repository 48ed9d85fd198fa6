"""The GL renderer: owns every GL object, draws a ``Scene`` and reads it back.

Programs are cached by shader variant, meshes are uploaded once (an LRU of a few), render
targets are cached by size and sample count, and uniforms carry every value that changes
without changing the variant. It reads no files: a scene without a given ``Mesh`` has its
mesh from ``phongview.io.loading.LoadedMeshes``.
"""

from __future__ import annotations

import ctypes
import dataclasses
import logging
import time
from collections import OrderedDict
from typing import TYPE_CHECKING, Any, Self, cast

import numpy as np

from phongview.errors import PhongviewError
from phongview.geometry.mesh import Mesh, Surface
from phongview.gl import gpu
from phongview.gl.aids import (
    clip_uniforms,
    corner_texture,
    edge_mode,
    edge_uniforms,
    grid_quad,
    line_quads,
    point_uniforms,
)
from phongview.gl.context import create_headless_context, gl_function, release_headless_context
from phongview.gl.shaders import name_sources, shader_source
from phongview.gl.transparency import PeelTargets, blended, create_peel_targets, draw_transparent
from phongview.gl.uniforms import (
    LIGHT_BYTES,
    light_block,
    read_back,
    surface_uniforms,
    uniform,
    write_uniforms,
)
from phongview.io.loading import LoadedMeshes
from phongview.model.color import linear_to_srgb
from phongview.model.framing import scene_camera
from phongview.model.sampling import SampleMean, jitter_matrix, passes_offsets
from phongview.model.transforms import (
    clip_from_world,
    near_far,
    view_from_world,
    with_world_lights,
)
from phongview.model.variant import Variant, active_lights, alpha_mode, variant_for
from phongview.scene.data import Camera, Light, Material, Scene
from phongview.scene.file import as_scene
from phongview.scene.terms import term_scene

if TYPE_CHECKING:
    import moderngl

log = logging.getLogger("phongview")

MESH_CACHE_SIZE = 4

# llvmpipe bins triangles into scenes and double-buffers them, binning one while rasterising
# the other: a 1.31M-face 4x MSAA frame held two at once (58 MiB more). Finishing each batch of
# this many triangles before binning the next keeps one (peak 411 -> 353 MiB) but gives up the
# overlap (5-17% of that frame): what a one-shot render wants, not a viewer or a batch.
SOFTWARE_BATCH = 1 << 19
GL_CLIP_DISTANCE0 = 0x3000


def _depth_and_normal(data: bytes, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """An AOV read-back (RGBA float32, GL's bottom row first) as (depth (H, W), normal
    (H, W, 3)), row 0 at the top: the normal in rgb, the depth in a."""
    aov = np.frombuffer(data, dtype=np.float32).reshape(height, width, 4)[::-1]
    return np.ascontiguousarray(aov[..., 3]), np.ascontiguousarray(aov[..., :3])


#: Target sizes kept: a window's full frame and the reduced ones of its moving frames (each
#: new size zero-fills its buffers: 13 ms for MSAA at 1280x800 on llvmpipe).
TARGET_SIZES = 3


def _near_cuts(camera: Camera, mesh: Mesh) -> bool:
    """Whether the near plane may clip the mesh: the nearest corner of its bounds is nearer
    than the plane."""
    near, _ = near_far(camera, mesh.view_bounds)
    lo, hi = mesh.bounds
    corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    return bool((-(corners @ view_from_world(camera).T)[:, 2]).min() < near)


class Renderer:
    """Renders scenes headlessly (or into a given context). Use as a context manager."""

    def __init__(self, ctx: moderngl.Context | None = None, device: int | None = None) -> None:
        self._owns_context = ctx is None
        self.ctx = ctx if ctx is not None else create_headless_context(device)
        self._released = False
        self._programs: dict[tuple[str, tuple[tuple[str, int], ...]], moderngl.Program] = {}
        self.meshes = LoadedMeshes()
        self._uploads: OrderedDict[int, tuple[Mesh, gpu.GpuMesh]] = OrderedDict()
        self._targets: dict[tuple[Any, ...], gpu.Target] = {}
        self._resolve_vaos: dict[int, moderngl.VertexArray] = {}
        #: Draws made: a window's kept frame is still its target's image while this stays.
        self.draws = 0
        #: Within-pixel offset of the frame being drawn (a pass of render.samples; the
        #: viewer's refinement), or None: the pixel centres.
        self.jitter: tuple[float, float] | None = None
        #: The layers the last transparent frame's depth peeling drew (bench, tests).
        self.layers_peeled = 0
        self._query: moderngl.Query | None = None
        #: Pixels of the target a pixel of the image is (the transparent path supersamples
        #: for MSAA): widths given in pixels are scaled by it.
        self.pixel_scale = 1
        with self.ctx:  # current only while in use (see context._leave)
            self._light_buffer = self.ctx.buffer(reserve=LIGHT_BYTES)
            # moderngl rebinds its "current" framebuffer after creating one: keep a live one
            # bound whenever a target is released, or the next creation raises
            # GL_INVALID_OPERATION.
            self._idle_color = self.ctx.renderbuffer((1, 1), 4)
            self._idle_fbo = self.ctx.framebuffer(color_attachments=[self._idle_color])
            info = self.ctx.info  # queried from the GL: it must be current
        self.max_lights = (int(info.get("GL_MAX_UNIFORM_BLOCK_SIZE", 16384)) - 16) // LIGHT_BYTES
        self.software = "llvmpipe" in str(info.get("GL_RENDERER", ""))
        #: > 0: surfaces over this many triangles drawn in batches finished one by one, which
        #: bounds a software rasteriser's memory at some cost in speed (see SOFTWARE_BATCH).
        self.batch_triangles = 0
        self._gl_finish = gl_function(self.ctx, "glFinish", ctypes.CFUNCTYPE(None))

    # -- lifetime ---------------------------------------------------------------------------
    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def release(self) -> None:
        """Free every GL object this renderer made (and the context, if it made it)."""
        if self._released:
            return
        self._released = True
        with self.ctx:
            self._release_objects()
            if not self._owns_context:  # another renderer goes on in this context: moderngl
                # rebinds its last bound framebuffer (our released one) after creating one,
                # which was GL_INVALID_OPERATION in that renderer's next new target
                self.ctx.detect_framebuffer(0).use()
        if self._owns_context:
            release_headless_context(self.ctx)

    def _release_objects(self) -> None:
        for _, uploaded in self._uploads.values():
            uploaded.release()
        self._idle_fbo.use()
        for target in self._targets.values():
            target.release()
        for vao in self._resolve_vaos.values():
            vao.release()
        self._resolve_vaos.clear()
        for program in self._programs.values():
            program.release()
        self._uploads.clear()
        self._targets.clear()
        self._programs.clear()
        self._light_buffer.release()
        self._idle_fbo.release()
        self._idle_color.release()

    # -- caches -----------------------------------------------------------------------------
    #: Program kinds: (vertex shader, fragment shader) in shaders/.
    PROGRAMS: dict[str, tuple[str, str]] = {"phong": ("phong.vert", "phong.frag"),
                                            "resolve": ("resolve.vert", "resolve.frag"),
                                            "aov": ("aov.vert", "aov.frag"),
                                            "present": ("resolve.vert", "present.frag"),
                                            "overlay": ("overlay.vert", "flat_color.frag"),
                                            "grid": ("grid.vert", "grid.frag"),
                                            "lines": ("lines.vert", "lines.frag"),
                                            "composite": ("resolve.vert", "composite.frag")}

    def _program_for(self, kind: str, defines: dict[str, int]) -> moderngl.Program:
        key = (kind, tuple(sorted(defines.items())))
        if key not in self._programs:
            vert, frag = self.PROGRAMS[kind]
            try:
                self._programs[key] = self.ctx.program(
                    vertex_shader=shader_source(vert, defines),
                    fragment_shader=shader_source(frag, defines))
            except Exception as exc:  # moderngl.Error: the compiler's log, files named
                failed = frag if "fragment_shader" in str(exc) else vert
                raise type(exc)(name_sources(str(exc), failed)) from None
        return self._programs[key]

    def program(self, variant: Variant) -> moderngl.Program:
        return self._program_for("phong", variant.defines())

    @property
    def program_count(self) -> int:
        return len(self._programs)

    def upload(self, mesh: Mesh) -> gpu.GpuMesh:
        """GL buffers for ``mesh``, uploaded on first use and kept for the next frames."""
        key = id(mesh)  # the entry keeps the mesh alive: no other mesh can have its id
        if key in self._uploads:
            self._uploads.move_to_end(key)
            return self._uploads[key][1]
        uploaded = self._upload_new(mesh)
        self._uploads[key] = (mesh, uploaded)
        while len(self._uploads) > MESH_CACHE_SIZE:
            _, (_, old) = self._uploads.popitem(last=False)
            old.release()
        return uploaded

    def _upload_new(self, mesh: Mesh) -> gpu.GpuMesh:
        return gpu.upload(self.ctx, mesh)

    @property
    def upload_count(self) -> int:
        return len(self._uploads)

    def target(self, width: int, height: int, samples: int, srgb: bool,
               slot: int = 0) -> gpu.Target:
        """The kept target of that size and kind; ``slot`` keeps others of the same kind
        apart (a window's split view holds two images at once)."""
        samples = self.supported_samples(samples)
        key = (width, height, samples, srgb and samples > 1) + ((slot,) if slot else ())
        if key not in self._targets:
            self._targets[key] = gpu.create_target(self.ctx, (width, height), samples, srgb)
            sizes = list(dict.fromkeys(k[:2] for k in reversed(self._targets)))  # newest first
            for old in [k for k in self._targets if k[:2] in sizes[TARGET_SIZES:]]:
                self._idle_fbo.use()
                self._targets.pop(old).release()  # a resized viewer frees the old sizes
        else:
            self._targets[key] = self._targets.pop(key)  # the most recently used last
        return self._targets[key]

    def supported_samples(self, samples: int) -> int:
        if samples <= 1:
            return 1
        limit = int(self.ctx.max_samples)
        if samples > limit:
            log.warning("msaa %d is more than this OpenGL allows; using %d", samples, limit)
        return min(samples, limit)

    # -- drawing ----------------------------------------------------------------------------
    def render(self, scene: Any, mesh: Mesh | None = None, **settings: Any) -> np.ndarray:
        """Draw ``scene`` and read it back: (H, W, 4) uint8, row 0 at the top.

        ``scene`` is a ``Scene``, or anything ``phongview.render`` takes (a mesh or scene
        file, a trimesh object, a (vertices, faces) pair), with ``settings`` as there. An
        in-memory mesh is converted and uploaded once while its content is unchanged."""
        if settings or not isinstance(scene, Scene):
            scene = as_scene(scene, **settings)
        with self.ctx:  # make this context current: another Renderer may have been used
            return self._render(scene, mesh)

    def _float_target(self, width: int, height: int) -> gpu.Target:
        """The float32 target without MSAA (the linear sum's and the AOVs'), kept per size."""
        key = (width, height, 1, "f4")
        if key not in self._targets:
            self._targets[key] = gpu.create_target(self.ctx, (width, height), 1, False, "f4")
        return self._targets[key]

    def _mesh_for(self, scene: Scene, mesh: Mesh | None) -> Mesh:
        """``mesh``, or the scene's own, loaded once (``LoadedMeshes``)."""
        if mesh is not None:
            return mesh
        if scene.mesh is None:
            raise PhongviewError("the scene has no mesh")
        return self.meshes.get(scene.mesh)

    def render_linear(self, scene: Scene, mesh: Mesh | None = None) -> np.ndarray:
        """The unclamped linear sum in a float32 target, no MSAA: (H, W, 3) float32, top row
        first. For checking that nothing non-finite reaches the framebuffer."""
        with self.ctx:
            w, h = scene.render.width, scene.render.height
            target = self._float_target(w, h)
            self.draw(scene, mesh, target, linear=True)
            data = target.output.read(components=4, dtype="f4")
            image = np.frombuffer(data, dtype=np.float32).reshape(h, w, 4)[::-1, :, :3]
            return np.ascontiguousarray(image)

    def render_aovs(self, scene: Any, mesh: Mesh | None = None,
                    **settings: Any) -> tuple[np.ndarray, np.ndarray]:
        """(depth (H, W) float32, normal (H, W, 3) float32), row 0 at the top, as
        ``model.reference`` defines them: the camera-space distance along the view axis in
        the mesh's units (+inf on the background) and the world-space unit normal the shading
        uses (zero on the background). Drawn without MSAA: each pixel is one surface."""
        if settings or not isinstance(scene, Scene):
            scene = as_scene(scene, **settings)
        with self.ctx:
            return self._aovs(scene, mesh)

    def render_with_aovs(self, scene: Any, mesh: Mesh | None = None, **settings: Any
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(image, depth, normal): ``render``'s image and ``render_aovs``'s outputs of one
        view. Without MSAA from one draw (the Phong program writes the AOVs beside the
        colour); with MSAA, or flat shading, the AOVs from their own pass, as defined."""
        if settings or not isinstance(scene, Scene):
            scene = as_scene(scene, **settings)
        scene = term_scene(scene)
        with self.ctx:
            drawn = self._mesh_for(scene, mesh)
            # One draw only where every draw writes both targets: the Phong program's
            # triangles and points (the grid, the axes and line sets write colour alone).
            if (self.supported_samples(scene.render.msaa) > 1 or scene.render.shading == "flat"
                    or scene.render.samples > 1 or blended(scene, drawn) or scene.aids.grid
                    or scene.aids.axes or any(s.kind == "lines" for s in drawn.surfaces)):
                return (self._render(scene, mesh), *self._aovs(scene, mesh))
            w, h = scene.render.width, scene.render.height
            key = (w, h, 1, "aov")
            if key not in self._targets:
                self._targets[key] = gpu.create_aov_target(self.ctx, (w, h))
            target = self._targets[key]
            self.draw(scene, mesh, target)
            self._wait()
            assert target.aovs is not None
            data = target.aovs.read(components=4, dtype="f4")
            image = read_back(target)
        return (image, *_depth_and_normal(data, w, h))

    def _aovs(self, scene: Scene, mesh: Mesh | None) -> tuple[np.ndarray, np.ndarray]:
        import moderngl

        mesh = self._mesh_for(scene, mesh)
        w, h = scene.render.width, scene.render.height
        target, uploaded = self._float_target(w, h), self.upload(mesh)
        clipped = scene.aids.clip is not None
        clip_from_render, eye, camera = self._frame(scene, mesh, uploaded)
        view = view_from_world(camera) @ uploaded.world_from_render
        target.output.use()
        self.ctx.viewport = (0, 0, w, h)
        target.output.clear(0.0, 0.0, 0.0, float("inf"), depth=1.0)
        self.ctx.enable(moderngl.DEPTH_TEST | moderngl.PROGRAM_POINT_SIZE)
        self._set_culling(False)  # every surface a pixel shows, from either side
        for surface, gpu_surface in zip(mesh.surfaces, uploaded.surfaces, strict=True):
            if surface.kind == "lines":
                continue  # a line set has no surface normal: not in the AOVs
            points = surface.kind == "points"
            material = scene.material.over(surface.material)
            mask = alpha_mode(surface, material) == "mask"
            program = self._program_for("aov", {
                "TWO_SIDED": int(scene.render.two_sided),
                "FLAT": int(scene.render.shading == "flat" and not points),
                "CLIP_PLANE": int(clipped), "POINTS": int(points),
                "POINT_NORMALS": int(points and surface.point_normals),
                "ALPHA_MASK": int(mask),
                "TEXTURE_ALPHA": int(mask and surface.texture_alpha
                                     and gpu_surface.texture is not None),
                "VERTEX_ALPHA": int(mask and surface.alphas is not None)})
            if mask:
                values_mask = {"u_opacity": material.opacity if material.opacity is not None
                               else 1.0, "u_alpha_cutoff": material.alpha_cutoff or 0.0,
                               "u_diffuse_map": 0}
                write_uniforms(program, values_mask)
                if gpu_surface.texture is not None:
                    gpu_surface.texture.use(0)
            values: dict[str, Any] = {
                "u_clip_from_world": clip_from_render.T.astype("f4").tobytes(),
                "u_view_from_world": view.T.astype("f4").tobytes(), "u_eye": tuple(eye)}
            if clipped:
                values["u_clip_plane"] = clip_uniforms(scene, mesh, uploaded)["u_clip_plane"]
            if points:
                values.update(point_uniforms(scene, surface, camera, h))
            write_uniforms(program, values)
            gpu_surface.vao(self.ctx, program).render(moderngl.POINTS if points
                                                      else moderngl.TRIANGLES)
        self._wait()
        return _depth_and_normal(target.output.read(components=4, dtype="f4"), w, h)

    def _render(self, scene: Scene, mesh: Mesh | None) -> np.ndarray:
        scene = term_scene(scene)  # a term alone is its own scene (linear: a linear target)
        if scene.render.samples > 1:
            return self._render_samples(scene, mesh)
        return self._render_once(scene, mesh)

    def _render_samples(self, scene: Scene, mesh: Mesh | None) -> np.ndarray:
        """``render.samples`` passes at ``model.sampling``'s offsets (each drawn as a frame
        is, MSAA included), averaged in linear light: the reference's
        ``render_reference_samples``. A transparent background's colours are averaged
        weighted by their coverage."""
        count = scene.render.samples
        mean = SampleMean(scene.render.color_space == "srgb")
        for offset in passes_offsets(count, self.supported_samples(scene.render.msaa)):
            self.jitter = (float(offset[0]), float(offset[1]))
            try:
                mean.add(self._render_once(scene, mesh))
            finally:
                self.jitter = None
        return mean.image()

    def _render_once(self, scene: Scene, mesh: Mesh | None) -> np.ndarray:
        settings = scene.render
        target = self.target(settings.width, settings.height, settings.msaa,
                             settings.color_space == "srgb")
        self.draw(scene, mesh, target)
        self._wait()
        return read_back(target)

    def finish(self) -> None:
        """Wait until the GL has drawn everything asked of it (a frame's time, measured)."""
        self._wait()

    def _wait(self) -> None:
        """Wait for the frame with Python's GIL released (a ctypes call releases it):
        moderngl's read holds it while the GL finishes, and a thread encoding the previous
        frame of a clip then got 12% of a core instead of the 30% the renderer leaves idle."""
        if self._gl_finish is not None:
            self._gl_finish()
        else:  # a window's context (no loader to reach): moderngl's, which holds the GIL
            self.ctx.finish()

    def draw(self, scene: Scene, mesh: Mesh | None, target: gpu.Target,
             linear: bool = False, split: dict[str, float] | None = None) -> None:
        """Draw into ``target``; ends with the encoded image in ``target.output``
        (or, with ``linear``, the unclamped linear sum). With ``split``, the GL is waited
        for after the mesh and after the MSAA resolve, and their milliseconds written there
        (``mesh_ms``, ``resolve_ms``): the viewer's frame log and ``bench --viewer``."""
        start = time.perf_counter()
        self.draws += 1
        scene = term_scene(scene)  # render.show: one term of the model, as its own scene
        mesh = self._mesh_for(scene, mesh)
        uploaded = self.upload(mesh)
        srgb = scene.render.color_space == "srgb"
        fbo = target.draw_framebuffer
        fbo.use()
        self.ctx.viewport = (0, 0, *target.size)
        encodes = not linear  # the shader encodes (exactly as the reference rounds)
        if scene.render.transparent:  # the surfaces write alpha 1: coverage, and no colour
            fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        else:
            fbo.clear(*self._clear_color(scene, shader_encodes=encodes), 1.0, depth=1.0)
        if target.aovs is not None:  # as render_aovs clears its own: no normal, depth +inf
            target.aovs.clear(0.0, 0.0, 0.0, float("inf"))
            fbo.use()
        if blended(scene, mesh) and target.aovs is None:
            # Transparent surfaces: composited in linear float images, into target.output.
            draw_transparent(self, scene, mesh, uploaded, target, srgb and encodes)
            if scene.aids.axes:
                self._draw_triad(scene, mesh, target.size, srgb and encodes)
            if split is not None:
                self._wait()
                split["mesh_ms"], split["resolve_ms"] = (time.perf_counter() - start) * 1000, 0.0
            return
        if scene.aids.grid:  # under the model: drawn first, the model over it
            self.draw_grid(scene, mesh, uploaded, output_srgb=srgb and encodes)
        self._draw_mesh(scene, mesh, uploaded, output_srgb=srgb and encodes, clamp=not linear,
                        aovs=target.aovs is not None)
        if scene.aids.axes:
            self._draw_triad(scene, mesh, target.size, srgb and encodes)
        if split is not None:
            self._wait()
            split["mesh_ms"], start = (time.perf_counter() - start) * 1000, time.perf_counter()
        if target.multisample is not None:
            # Binding the samples for the resolve makes llvmpipe finish the draw inside
            # moderngl's call, holding the GIL (6 of a 512x512 frame's 10 ms): finish first.
            self._wait()
            self._resolve(target, scene.render.transparent)
        if split is not None:
            self._wait()
            split["resolve_ms"] = (time.perf_counter() - start) * 1000

    def _resolve(self, target: gpu.Target, transparent: bool = False) -> None:
        """MSAA resolve by a shader pass (resolve.frag): sRGB8 samples hold the shader's
        encoded values, decoded by texelFetch, averaged in linear light and encoded again.
        ``transparent``: alpha is the coverage, and the colour is that of the covered
        samples (straight alpha, as PNG means it), not blended with the background.
        The GL's own resolve blit does the same, but its first use in a process costs
        llvmpipe about 30 ms more (it builds its blit shaders) and this pass is disk-cached."""
        import moderngl

        assert target.samples_texture is not None  # only multisample targets are resolved
        program = self._program_for("resolve", {"SAMPLES": target.samples,
                                                "OUTPUT_SRGB": int(target.srgb_storage),
                                                "STRAIGHT_ALPHA": int(transparent)})
        if program.glo not in self._resolve_vaos:
            self._resolve_vaos[program.glo] = self.ctx.vertex_array(program, [])
        target.output.use()
        self.ctx.viewport = (0, 0, *target.size)
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        target.samples_texture.use(0)
        uniform(program, "u_samples").value = 0
        self._resolve_vaos[program.glo].render(moderngl.TRIANGLES, vertices=3)

    # -- a window's frame -------------------------------------------------------------------
    def present(self, target: gpu.Target, viewport: tuple[int, int, int, int]) -> None:
        """Draw ``target``'s image into ``viewport`` (x, y, width, height: GL's window
        pixels, y up) of the bound framebuffer: texel for pixel at the same size, filtered
        up from a smaller one (a moving frame's)."""
        import moderngl

        assert target.image is not None  # an 8-bit target
        program = self._program_for("present", {"DECODES": int(target.srgb_storage)})
        if program.glo not in self._resolve_vaos:
            self._resolve_vaos[program.glo] = self.ctx.vertex_array(program, [])
        same = target.size == tuple(viewport[2:])
        target.image.filter = (moderngl.NEAREST, moderngl.NEAREST) if same else (
            moderngl.LINEAR, moderngl.LINEAR)
        self.ctx.viewport = viewport
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
        target.image.use(0)
        uniform(program, "u_frame").value = 0
        uniform(program, "u_viewport_origin").value = (float(viewport[0]), float(viewport[1]))
        uniform(program, "u_viewport_size").value = (float(viewport[2]), float(viewport[3]))
        self._resolve_vaos[program.glo].render(moderngl.TRIANGLES, vertices=3)

    def draw_lines(self, lines: list[tuple[np.ndarray, tuple[float, float, float]]],
                   viewport: tuple[int, int, int, int]) -> None:
        """Line segments over what the bound framebuffer holds, no depth test: each entry
        (clip-space ends (K, 2, 4) float64, a colour written as it is)."""
        import moderngl

        program = self._program_for("overlay", {})
        self.ctx.viewport = viewport
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
        for ends, color in lines:
            buffer = self.ctx.buffer(np.ascontiguousarray(ends, dtype="f4").tobytes())
            vao = self.ctx.vertex_array(program, [(buffer, "4f", "a_clip")])
            try:
                uniform(program, "u_color").value = color
                vao.render(moderngl.LINES)
            finally:
                vao.release()
                buffer.release()

    def draw_grid(self, scene: Scene, mesh: Mesh, uploaded: gpu.GpuMesh,
                  output_srgb: bool) -> None:
        """The ground grid (``model.aids``) over the cleared frame, no depth written."""
        import moderngl

        program = self._program_for("grid", {"OUTPUT_SRGB": int(output_srgb),
                                             "STRAIGHT_ALPHA": int(scene.render.transparent)})
        vertices, uniforms = grid_quad(scene, mesh, uploaded)
        clip_from_render, _, _ = self._frame(scene, mesh, uploaded)
        uniform(program, "u_clip_from_world").write(clip_from_render.T.astype("f4").tobytes())
        write_uniforms(program, uniforms)
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
        buffer = self.ctx.buffer(vertices.tobytes())
        vao = self.ctx.vertex_array(program, [(buffer, "3f 2f", "a_position", "a_cell")])
        try:
            vao.render(moderngl.TRIANGLES)
        finally:
            vao.release()
            buffer.release()

    def _draw_triad(self, scene: Scene, mesh: Mesh, size: tuple[int, int],
                    encode: bool) -> None:
        """The axis triad in the lower left corner (``model.aids.axis_triad``)."""
        from phongview.model.aids import axis_triad

        camera = scene_camera(scene, mesh.view_bounds, mesh.view_points)
        lines = []
        for _, segments, color in axis_triad(camera, *size):
            ends = np.concatenate([segments, np.zeros((*segments.shape[:2], 1)),
                                   np.ones((*segments.shape[:2], 1))], axis=2)
            shown = linear_to_srgb(np.asarray(color)) if encode else np.asarray(color)
            lines.append((ends, (float(shown[0]), float(shown[1]), float(shown[2]))))
        self.draw_lines(lines, (0, 0, *size))

    @staticmethod
    def _clear_color(scene: Scene, shader_encodes: bool) -> tuple[float, float, float]:
        """The background as the target stores it: encoded and quantised like the shader's."""
        background = np.clip(np.asarray(scene.render.background, dtype=np.float64), 0, 1)
        if not shader_encodes:
            return tuple(background)
        if scene.render.color_space == "srgb":
            background = linear_to_srgb(background)
        return tuple(np.round(background * 255.0) / 255.0)

    def _frame(self, scene: Scene, mesh: Mesh,
               uploaded: gpu.GpuMesh) -> tuple[np.ndarray, np.ndarray, Camera]:
        """(clip_from_render (4, 4) float64, the eye in render space (3,) float64, the
        camera in world space)."""
        w, h = scene.render.width, scene.render.height
        bounds = mesh.view_bounds
        camera = scene_camera(scene, bounds, mesh.view_points)
        clip_from_render = clip_from_world(camera, bounds, w, h) @ uploaded.world_from_render
        if self.jitter is not None:  # a pass of render.samples (model.sampling)
            clip_from_render = jitter_matrix(self.jitter, w, h) @ clip_from_render
        eye = (np.asarray(camera.position) - uploaded.centre) / uploaded.radius
        return clip_from_render, eye, camera

    def draw_layer(self, scene: Scene, mesh: Mesh, uploaded: gpu.GpuMesh, which: str,
                   pass_number: int = 0,
                   depths: tuple[moderngl.Texture, moderngl.Texture] | None = None) -> None:
        """The transparent path's draws (``gl.transparency``), in linear light: the opaque
        layer (``which`` "opaque": every surface that is not blended), or the blended
        surfaces in transparency pass ``pass_number`` with the opaque layer's and the last
        peeled layer's ``depths``."""
        self._draw_mesh(scene, mesh, uploaded, output_srgb=False, which=which,
                        pass_number=pass_number, depths=depths)

    def peel_targets(self, size: tuple[int, int]) -> PeelTargets:
        """The transparent path's float images of that size, kept as targets are."""
        key = (*size, 1, "peel")
        if key not in self._targets:
            self._targets[key] = create_peel_targets(self.ctx, size)  # type: ignore[assignment]
        return self._targets[key]  # type: ignore[return-value]

    def samples_query(self) -> moderngl.Query:
        """The renderer's one samples-passed query (moderngl's queries cannot be released:
        one made a size or a frame would leak)."""
        if self._query is None:
            self._query = self.ctx.query(samples=True)
        return self._query

    def composite_program(self, defines: dict[str, int]) -> moderngl.Program:
        return self._program_for("composite", defines)

    def fullscreen_vao(self, program: moderngl.Program) -> moderngl.VertexArray:
        """A vertex array with no attributes (the full-screen triangle is made in
        resolve.vert), kept per program."""
        if program.glo not in self._resolve_vaos:
            self._resolve_vaos[program.glo] = self.ctx.vertex_array(program, [])
        return self._resolve_vaos[program.glo]

    def _draw_mesh(self, scene: Scene, mesh: Mesh, uploaded: gpu.GpuMesh,
                   output_srgb: bool, clamp: bool = True, aovs: bool = False,
                   which: str = "all", pass_number: int = 0,
                   depths: tuple[moderngl.Texture, moderngl.Texture] | None = None) -> None:
        ctx = self.ctx
        import moderngl

        if pass_number >= 2:  # weighted blended: every fragment counts, none is kept
            ctx.disable(moderngl.DEPTH_TEST)
        else:
            ctx.enable(moderngl.DEPTH_TEST)
        clip_from_render, eye, camera = self._frame(scene, mesh, uploaded)
        scene = with_world_lights(scene, camera)  # camera-space lights follow the camera
        # A section shows the back faces its cut opens, and a blended surface its own back
        # faces: nothing is culled.
        self._set_culling(scene.aids.clip is None and which != "blend"
                          and self._can_cull(mesh, eye, uploaded, camera))
        if depths is not None:
            for unit, texture in zip((2, 3), depths, strict=True):
                texture.use(unit)
        # depth = -z in camera space, from the render-space position: one row for the view
        depth_row = tuple(-(view_from_world(camera) @ uploaded.world_from_render)[2]) \
            if aovs else ()
        try:
            for surface, gpu_surface in zip(mesh.surfaces, uploaded.surfaces, strict=True):
                mode = alpha_mode(surface, scene.material.over(surface.material))
                if (which == "opaque" and mode == "blend") or (which == "blend"
                                                              and mode != "blend"):
                    continue
                self._draw_surface(scene, mesh, surface, gpu_surface, uploaded, output_srgb,
                                   clamp, aovs, clip_from_render, eye, camera, depth_row,
                                   pass_number)
        finally:
            ctx.disable_direct(GL_CLIP_DISTANCE0)

    def _draw_surface(self, scene: Scene, mesh: Mesh, surface: Surface,
                      gpu_surface: gpu.GpuSurface, uploaded: gpu.GpuMesh, output_srgb: bool,
                      clamp: bool, aovs: bool, clip_from_render: np.ndarray, eye: np.ndarray,
                      camera: Camera, depth_row: tuple[float, ...], pass_number: int) -> None:
        """One surface: its program variant, uniforms and draw (triangles, points, lines)."""
        import moderngl

        ctx = self.ctx
        material = scene.material.over(surface.material)
        if surface.kind == "lines":
            self._draw_line_set(scene, mesh, surface, gpu_surface, uploaded, material,
                                clip_from_render, output_srgb)
            return
        variant, lights = self._variant(scene, surface, material, output_srgb, clamp)
        if aovs:
            variant = dataclasses.replace(variant, aov_output=True)
        if variant.alpha == "blend":
            variant = dataclasses.replace(variant, transparency_pass=pass_number)
        if len(lights) > self.max_lights:
            raise PhongviewError(f"{len(lights)} lights are more than this OpenGL's "
                                 f"limit of {self.max_lights}")
        program = self.program(variant)
        write_uniforms(program, surface_uniforms(material, scene, clip_from_render, eye))
        if aovs:
            uniform(program, "u_depth_from_render").value = depth_row
        self._bind_lights(program, lights, uploaded,
                          material if variant.premultiplied_lights else None)
        if gpu_surface.texture is not None and "u_diffuse_map" in program:
            gpu_surface.texture.use(0)
            uniform(program, "u_diffuse_map").value = 0
        write_uniforms(program, {"u_opacity": material.opacity if material.opacity is not None
                                 else 1.0, "u_alpha_cutoff": material.alpha_cutoff or 0.0,
                                 "u_opaque_depth": 2, "u_peeled_depth": 3})
        if variant.edges:
            corner_texture(ctx, surface, gpu_surface, uploaded, edge_mode(scene)).use(1)
            uniform(program, "u_corners").value = 1
            write_uniforms(program, edge_uniforms(scene, (ctx.viewport[2], ctx.viewport[3]),
                                                  self.pixel_scale))
        if variant.clip_plane:
            write_uniforms(program, clip_uniforms(scene, mesh, uploaded))
            ctx.enable_direct(GL_CLIP_DISTANCE0)
        if variant.points:
            write_uniforms(program, point_uniforms(scene, surface, camera, ctx.viewport[3],
                                                   self.pixel_scale))
            ctx.enable(moderngl.PROGRAM_POINT_SIZE)
            gpu_surface.vao(ctx, program).render(moderngl.POINTS)
            return
        self._draw_triangles(gpu_surface.vao(ctx, program), gpu_surface.triangles, program)

    def _draw_line_set(self, scene: Scene, mesh: Mesh, surface: Surface,
                       gpu_surface: gpu.GpuSurface, uploaded: gpu.GpuMesh, material: Material,
                       clip_from_render: np.ndarray, output_srgb: bool) -> None:
        """A line set: its segments as quads ``render.line_width`` pixels wide, unlit, cut
        by a section as the surfaces are."""
        import moderngl

        clipped = scene.aids.clip is not None
        program = self._program_for("lines", {"OUTPUT_SRGB": int(output_srgb),
                                              "CLIP_PLANE": int(clipped)})
        if clipped:
            write_uniforms(program, {"u_clip_plane": clip_uniforms(scene, mesh, uploaded)[
                "u_clip_plane"]})
            self.ctx.enable_direct(GL_CLIP_DISTANCE0)
        else:
            self.ctx.disable_direct(GL_CLIP_DISTANCE0)
        buffer = line_quads(self.ctx, surface, gpu_surface, uploaded)
        key = ("lines", program.glo)
        if key not in gpu_surface.aids:
            gpu_surface.aids[key] = self.ctx.vertex_array(program, [
                (buffer, "3f 3f 2f 3f", "a_start", "a_end", "a_corner", "a_color")])
        write_uniforms(program, {
            "u_clip_from_world": clip_from_render.T.astype(np.float32).tobytes(),
            "u_target_size": (float(self.ctx.viewport[2]), float(self.ctx.viewport[3])),
            "u_line_width": scene.render.line_width * self.pixel_scale,
            "u_diffuse": material.diffuse})
        self.ctx.disable(moderngl.CULL_FACE)
        gpu_surface.aids[key].render(moderngl.TRIANGLES)

    def _variant(self, scene: Scene, surface: Surface, material: Material, output_srgb: bool,
                 clamp: bool) -> tuple[Variant, tuple[Light, ...]]:
        """The program variant for one surface and the lights it evaluates: zero terms and
        lights that add nothing are compiled out."""
        lights = active_lights(scene.lights, material)
        return variant_for(scene, surface, material, lights, output_srgb, clamp), lights

    def _draw_triangles(self, vao: moderngl.VertexArray, triangles: int,
                        program: moderngl.Program) -> None:
        """One draw, or with ``batch_triangles`` set, batches finished one by one (see
        SOFTWARE_BATCH); the image is the same (the edges' u_first_triangle follows)."""
        batch = self.batch_triangles
        numbered = "u_first_triangle" in program
        if numbered:
            uniform(program, "u_first_triangle").value = 0
        if not batch or triangles <= batch:
            vao.render()
            return
        for first in range(0, triangles, batch):
            if first:
                self.ctx.finish()
            if numbered:
                uniform(program, "u_first_triangle").value = first
            vao.render(first=3 * first, vertices=3 * min(batch, triangles - first))

    def _set_culling(self, on: bool) -> None:
        import moderngl

        if on:
            self.ctx.enable(moderngl.CULL_FACE)
            self.ctx.front_face = "ccw"
            self.ctx.cull_face = "back"
        else:
            self.ctx.disable(moderngl.CULL_FACE)

    def _can_cull(self, mesh: Mesh, eye: np.ndarray, uploaded: gpu.GpuMesh,
                  camera: Camera) -> bool:
        """Back faces cannot show on a closed, outward-wound mesh seen from outside its
        bounds, unless the near plane cuts it open: near is kept at no less than far/10,000,
        which for a long model seen from close by is nearer than its near end, and the
        back faces behind the cut then show (``_near_cuts``). Deciding costs a linear pass
        over the edges (cached per mesh): less than what culling saves on the first frame,
        so one-shot renders cull too."""
        lo, hi = (mesh.bounds - uploaded.centre) / uploaded.radius
        outside = bool(np.any(eye < lo) or np.any(eye > hi))
        return outside and mesh.closed and not _near_cuts(camera, mesh)

    def _bind_lights(self, program: moderngl.Program, lights: tuple[Light, ...],
                     uploaded: gpu.GpuMesh, premultiplied_by: Material | None = None) -> None:
        if "Lights" not in program:
            return
        block = light_block(lights, uploaded.centre, uploaded.radius, premultiplied_by)
        if self._light_buffer.size < len(block):
            self._light_buffer.release()
            self._light_buffer = self.ctx.buffer(reserve=len(block))
        self._light_buffer.write(block)
        cast("moderngl.UniformBlock", program["Lights"]).binding = 0
        self._light_buffer.bind_to_uniform_block(0)
