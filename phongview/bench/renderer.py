"""The renderer the benchmark measures: the production ``Renderer`` with each skip
switchable, and the flat-colour floor. Production code never sees these switches."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from phongview.geometry.mesh import Mesh, Surface
from phongview.gl import gpu
from phongview.gl.renderer import Renderer
from phongview.gl.uniforms import read_back, uniform
from phongview.model.variant import Variant, generic_variant
from phongview.scene.data import Light, Material, Scene

if TYPE_CHECKING:
    import moderngl


class BenchRenderer(Renderer):
    """``Renderer`` with its skips as switches, so that each can be measured off."""

    PROGRAMS = {**Renderer.PROGRAMS, "flat_color": ("flat_color.vert", "flat_color.frag")}

    def __init__(self, ctx: moderngl.Context | None = None) -> None:
        super().__init__(ctx)
        self.specialise = True  # compile out zero terms and zero-colour lights
        self.cull = True        # cull back faces of closed meshes seen from outside
        self.reorder = True     # draw triangles in spatial order (applies to new uploads)

    def _upload_new(self, mesh: Mesh) -> gpu.GpuMesh:
        return gpu.upload(self.ctx, mesh, self.reorder)

    def _can_cull(self, mesh: Mesh, eye: np.ndarray, uploaded: gpu.GpuMesh) -> bool:
        return self.cull and super()._can_cull(mesh, eye, uploaded)

    def _variant(self, scene: Scene, surface: Surface, material: Material, output_srgb: bool,
                 clamp: bool) -> tuple[Variant, tuple[Light, ...]]:
        variant, lights = super()._variant(scene, surface, material, output_srgb, clamp)
        if self.specialise:
            return variant, lights
        lights = tuple(li for li in scene.lights if li.enabled)  # every term and light
        return generic_variant(variant, lights), lights

    def render_flat_color(self, scene: Scene, mesh: Mesh, cull: bool = False) -> np.ndarray:
        """The benchmark's floor: the same geometry, target and read-back, one flat colour.
        Without ``cull`` it is the minimal program (every triangle rasterised); with it, it
        culls exactly when the Phong frame would."""
        import moderngl

        with self.ctx:
            settings = scene.render
            target = self.target(settings.width, settings.height, settings.msaa, False)
            uploaded = self.upload(mesh)
            program = self._program_for("flat_color", {})
            clip_from_render, eye, _ = self._frame(scene, mesh, uploaded)
            matrix = clip_from_render.T.astype(np.float32).tobytes()  # GLSL: column-major
            uniform(program, "u_clip_from_world").write(matrix)
            uniform(program, "u_color").value = (0.8, 0.5, 0.2)
            fbo = target.draw_framebuffer
            fbo.use()
            self.ctx.viewport = (0, 0, *target.size)
            fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
            self.ctx.enable(moderngl.DEPTH_TEST)
            self._set_culling(cull and self._can_cull(mesh, eye, uploaded))
            for gpu_surface in uploaded.surfaces:
                gpu_surface.vao(self.ctx, program).render()
            if target.multisample is not None:
                self._resolve(target)
            return read_back(target)
