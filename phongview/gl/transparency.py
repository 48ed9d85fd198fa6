"""Transparent surfaces, drawn as ``model.reference`` composites them: order-independent.

``exact`` (depth peeling, front to back): the opaque layer is drawn into linear float images
(its colour and depth); then, layer by layer, the blended surfaces' fragments that lie in
front of the opaque layer and behind the last layer peeled are drawn, the nearest of them
kept by the depth test, and the layer is blended under what was accumulated. It stops when
an occlusion query says that a pass drew nothing, or at ``render.max_layers``, with a
warning naming how many pixels had more. Last, the accumulated layers go over the opaque
layer and the result is clamped and encoded. ``fast`` (weighted blended order-independent
transparency, McGuire and Bavoil 2013): one weighted sum and one product of the blended
fragments, in any order, then the same composite; its error against the reference is in
``phongview bench``.

With MSAA the transparent path renders at SCALE x SCALE the size (2 for 4x) and averages in
linear light: a supersampled edge where MSAA's samples would not carry the layers.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from phongview.geometry.mesh import Mesh
from phongview.model.variant import alpha_mode
from phongview.scene.data import Scene

if TYPE_CHECKING:
    import moderngl

    from phongview.gl.gpu import GpuMesh, Target

log = logging.getLogger("phongview")


def blended(scene: Scene, mesh: Mesh) -> bool:
    """Whether any surface of ``mesh`` is blended (``model.variant.alpha_mode``): only then is
    the transparent path taken; an opaque scene draws exactly as before."""
    return any(alpha_mode(s, scene.material.over(s.material)) == "blend" for s in mesh.surfaces)


def scale_for(msaa: int) -> int:
    """The supersampling that stands in for ``msaa`` samples: SCALE x SCALE >= msaa."""
    return 1 if msaa <= 1 else math.ceil(math.sqrt(msaa))


@dataclass(eq=False)
class PeelTargets:
    """The linear float images of one size: the opaque layer, two layers (each one's depth
    is the next one's "peeled" depth), the accumulation, the revealage, and a depth of 0."""

    opaque: moderngl.Framebuffer
    opaque_color: moderngl.Texture
    opaque_depth: moderngl.Texture
    #: (framebuffer, colour, the float depth each fragment wrote, a framebuffer of that alone)
    layers: list[tuple[moderngl.Framebuffer, moderngl.Texture, moderngl.Texture,
                       moderngl.Framebuffer]]
    accum: moderngl.Framebuffer
    accum_color: moderngl.Texture
    reveal: moderngl.Framebuffer
    reveal_color: moderngl.Texture
    zero_depth: moderngl.Texture
    owned: list[Any] = field(default_factory=list)

    def release(self) -> None:
        for obj in self.owned:
            obj.release()


def create_peel_targets(ctx: moderngl.Context, size: tuple[int, int]) -> PeelTargets:
    owned: list[Any] = []

    def color() -> moderngl.Texture:
        tex = ctx.texture(size, 4, dtype="f4")
        tex.filter = (0x2600, 0x2600)  # GL_NEAREST: fetched
        owned.append(tex)
        return tex

    def depth() -> moderngl.Texture:
        tex = ctx.depth_texture(size)
        tex.compare_func = ""  # read as values, not as a shadow comparison
        tex.filter = (0x2600, 0x2600)
        owned.append(tex)
        return tex

    def fbo(*colors: moderngl.Texture, depth_attachment: Any = None) -> moderngl.Framebuffer:
        made = ctx.framebuffer(color_attachments=list(colors), depth_attachment=depth_attachment)
        owned.append(made)
        return made

    opaque_color, opaque_depth = color(), depth()
    layers = []
    for _ in range(2):  # colour, the float depth it wrote (read by the next), depth buffer
        c, written = color(), color()
        layers.append((fbo(c, written, depth_attachment=depth()), c, written, fbo(written)))
    accum_color, reveal_color, zero = color(), color(), color()
    zero_fbo = fbo(zero)
    zero_fbo.clear(0.0, 0.0, 0.0, 0.0)  # the "last layer peeled" before the first: nothing
    return PeelTargets(fbo(opaque_color, depth_attachment=opaque_depth), opaque_color,
                       opaque_depth, layers, fbo(accum_color), accum_color, fbo(reveal_color),
                       reveal_color, zero, owned)


def draw_transparent(r: Any, scene: Scene, mesh: Mesh, uploaded: GpuMesh,
                     target: Target, output_srgb: bool) -> None:
    """``scene`` into ``target.output``: the opaque layer, the blended layers over it."""
    import moderngl

    ctx = r.ctx
    scale = scale_for(r.supported_samples(scene.render.msaa))
    width, height = target.size
    size = (width * scale, height * scale)
    peel = r.peel_targets(size)
    r.pixel_scale = scale  # widths in pixels of the image, drawn at SCALE x its size
    try:
        _layers(r, scene, mesh, uploaded, peel, size)
    finally:
        r.pixel_scale = 1
    step = 2 if scene.render.transparency == "fast" else 1
    program = r.composite_program({"STEP": step, "SCALE": scale,
                                   "OUTPUT_SRGB": int(output_srgb),
                                   "STRAIGHT_ALPHA": int(scene.render.transparent)})
    target.output.use()
    ctx.viewport = (0, 0, width, height)
    ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
    _fullscreen(r, program, {"u_layer": peel.accum_color, "u_opaque": peel.opaque_color,
                             "u_reveal": peel.reveal_color})


def _layers(r: Any, scene: Scene, mesh: Mesh, uploaded: GpuMesh, peel: PeelTargets,
            size: tuple[int, int]) -> None:
    """The opaque layer, then the blended ones (peeled, or weighted)."""
    ctx = r.ctx
    peel.opaque.use()
    ctx.viewport = (0, 0, *size)
    r_, g_, b_ = (min(max(float(c), 0.0), 1.0) for c in scene.render.background)
    peel.opaque.clear(r_, g_, b_, 0.0 if scene.render.transparent else 1.0, depth=1.0)
    if scene.aids.grid:
        r.draw_grid(scene, mesh, uploaded, output_srgb=False)
    r.draw_layer(scene, mesh, uploaded, "opaque")
    if scene.render.transparency == "fast":
        _weighted(r, scene, mesh, uploaded, peel)
    else:
        _peel(r, scene, mesh, uploaded, peel)


def _fullscreen(r: Any, program: moderngl.Program,
                textures: dict[str, moderngl.Texture]) -> None:
    """One full-screen triangle of ``program`` with ``textures`` bound to its samplers."""
    import moderngl

    from phongview.gl.uniforms import uniform

    for unit, (name, texture) in enumerate(textures.items()):
        if name in program:
            texture.use(unit)
            uniform(program, name).value = unit
    r.fullscreen_vao(program).render(moderngl.TRIANGLES, vertices=3)


def _peel(r: Any, scene: Scene, mesh: Mesh, uploaded: GpuMesh, peel: PeelTargets) -> None:
    import moderngl

    ctx = r.ctx
    peel.accum.use()
    peel.accum.clear(0.0, 0.0, 0.0, 0.0)
    under = r.composite_program({"STEP": 0})
    peeled = peel.zero_depth
    limit = scene.render.max_layers
    for layer in range(limit + 1):
        fbo, color, depth, written = peel.layers[layer % 2]
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        # Where this layer draws nothing, the next must find nothing behind it: its written
        # depth is the far plane's (not 0, which would peel that pixel from the front again).
        written.clear(1.0, 1.0, 1.0, 1.0)
        fbo.use()
        query = r.samples_query()
        with query:
            r.draw_layer(scene, mesh, uploaded, "blend", pass_number=1,
                         depths=(peel.opaque_depth, peeled))
        drawn = query.samples
        if drawn == 0:
            r.layers_peeled = layer
            return
        if layer == limit:  # a layer past the limit: only counted
            scale = scale_for(r.supported_samples(scene.render.msaa))
            log.warning("%d pixels show more than %d transparent layers: the layers behind "
                        "the %dth are left out (render.max_layers)",
                        math.ceil(drawn / (scale * scale)), limit, limit)
            r.layers_peeled = limit
            return
        peel.accum.use()
        ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.ONE_MINUS_DST_ALPHA, moderngl.ONE  # under: front to back
        _fullscreen(r, under, {"u_layer": color})
        ctx.disable(moderngl.BLEND)
        peeled = depth


def _weighted(r: Any, scene: Scene, mesh: Mesh, uploaded: GpuMesh,
              peel: PeelTargets) -> None:
    """The weighted sum (blended ONE, ONE) and the revealage (ZERO, ONE_MINUS_SRC_COLOR),
    each a pass over the blended surfaces, tested against the opaque layer's depth."""
    import moderngl

    ctx = r.ctx
    for fbo, clear, pass_number, factors in (
            (peel.accum, 0.0, 2, (moderngl.ONE, moderngl.ONE)),
            (peel.reveal, 1.0, 3, (moderngl.ZERO, moderngl.ONE_MINUS_SRC_COLOR))):
        fbo.use()
        fbo.clear(clear, clear, clear, clear)
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = factors
        r.draw_layer(scene, mesh, uploaded, "blend", pass_number=pass_number,
                     depths=(peel.opaque_depth, peel.zero_depth))
        ctx.disable(moderngl.BLEND)
