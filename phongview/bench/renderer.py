"""The renderer the benchmark measures: the production ``Renderer`` with each skip
switchable, and the flat-colour floor. Production code never sees these switches."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from phongview.geometry.mesh import Mesh, Surface
from phongview.gl import gpu
from phongview.gl.renderer import Renderer
from phongview.gl.uniforms import read_back, write_uniforms
from phongview.model.transforms import with_world_lights
from phongview.model.variant import Variant, generic_variant
from phongview.scene.data import DEFAULT_MATERIAL, Camera, DirectionalLight, Light, Material, Scene

if TYPE_CHECKING:
    import moderngl


class BenchRenderer(Renderer):
    """``Renderer`` with its skips as switches, so that each can be measured off."""

    PROGRAMS = {**Renderer.PROGRAMS, "flat_color": ("flat_color.vert", "flat_color.frag"),
                "varyings": ("bench_minimal.vert", "bench_varyings.frag"),
                "lambert": ("bench_minimal.vert", "bench_lambert.frag"),
                "minimal_phong": ("bench_minimal.vert", "bench_minimal_phong.frag")}
    #: the lower bounds ``render_floor`` draws beside the flat colour, with the culled floor
    #: program: (its label in the bench's mode column, what it is)
    LOWER_BOUNDS = {"varyings": ("varyings", "the floor with the Phong frame's two varyings read"),
                    "lambert": ("lambert", "ambient and diffuse only, linear (one "
                                           "directional light)"),
                    "minimal_phong": ("min_phong", "a minimal Phong program (one directional "
                                                   "light, sRGB)")}
    #: the lower bounds that light: they take the light and material terms as uniforms
    LIT_BOUNDS = ("lambert", "minimal_phong")

    def __init__(self, ctx: moderngl.Context | None = None) -> None:
        super().__init__(ctx)
        self.specialise = True  # compile out zero terms and zero-colour lights
        self.cull = True        # cull back faces of closed meshes seen from outside
        self.reorder = True     # draw triangles in spatial order (applies to new uploads)

    def _upload_new(self, mesh: Mesh) -> gpu.GpuMesh:
        return gpu.upload(self.ctx, mesh, self.reorder)

    def _can_cull(self, mesh: Mesh, eye: np.ndarray, uploaded: gpu.GpuMesh,
                  camera: Camera) -> bool:
        return self.cull and super()._can_cull(mesh, eye, uploaded, camera)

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
        return self.render_floor(scene, mesh, cull, "flat_color")

    def render_floor(self, scene: Scene, mesh: Mesh, cull: bool, program_name: str) -> np.ndarray:
        """``program_name`` (flat_color or one of LOWER_BOUNDS) on the Phong frame's
        geometry, target, culling and read-back."""
        import moderngl

        with self.ctx:
            settings = scene.render
            srgb = program_name == "minimal_phong" and settings.color_space == "srgb"
            target = self.target(settings.width, settings.height, settings.msaa, srgb)
            uploaded = self.upload(mesh)
            program = self._program_for(program_name, {})
            clip_from_render, eye, camera = self._frame(scene, mesh, uploaded)
            values = {"u_clip_from_world": clip_from_render.T.astype(np.float32).tobytes(),
                      "u_color": (0.8, 0.5, 0.2), "u_eye": tuple(eye)}
            if program_name in self.LIT_BOUNDS:  # only their frames pay for light terms
                values.update(_minimal_phong_terms(with_world_lights(scene, camera), mesh))
            write_uniforms(program, values)
            fbo = target.draw_framebuffer
            fbo.use()
            self.ctx.viewport = (0, 0, *target.size)
            fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
            self.ctx.enable(moderngl.DEPTH_TEST)
            self._set_culling(cull and self._can_cull(mesh, eye, uploaded, camera))
            for gpu_surface in uploaded.surfaces:
                gpu_surface.vao(self.ctx, program).render()
            if target.multisample is not None:
                self._resolve(target)
            return read_back(target)


def _minimal_phong_terms(scene: Scene, mesh: Mesh) -> dict[str, Any]:
    """The minimal Phong program's uniforms: the first directional light and the first
    surface's material, as products."""
    light = next((li for li in scene.lights if isinstance(li, DirectionalLight)),
                 DirectionalLight())
    material = scene.material.over(mesh.surfaces[0].material).over(DEFAULT_MATERIAL)
    assert material.ambient and material.diffuse and material.specular
    d = np.asarray(light.direction, dtype=np.float64)
    return {"u_to_light": tuple(-d / np.linalg.norm(d)),
            "u_ambient_term": tuple(np.multiply(material.ambient, scene.ambient.color)),
            "u_diffuse_term": tuple(np.multiply(material.diffuse, light.diffuse)),
            "u_specular_term": tuple(np.multiply(material.specular, light.specular)),
            "u_shininess": material.shininess}
