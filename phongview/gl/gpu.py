"""GL objects for one mesh and for one render target; created and released by the Renderer."""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from phongview.geometry.locality import spatial_order
from phongview.geometry.mesh import Mesh, Surface, Texture
from phongview.gl.context import gl_function
from phongview.gl.mipmaps import upload_mipmaps

if TYPE_CHECKING:
    import moderngl

GL_SRGB8_ALPHA8 = 0x8C43
GL_LINEAR_MIPMAP_LINEAR = 0x2703
GL_LINEAR = 0x2601


def render_space(mesh: Mesh) -> tuple[np.ndarray, float]:
    """(centre (3,), radius): the GPU sees (world - centre) / radius, all of order 1.

    Recentring in float64 keeps float32 exact for meshes far from the origin (1e7) and at any
    scale (1e-6 .. 1e6); the scale is uniform, so normals and every angle are unchanged.
    """
    lo, hi = mesh.view_bounds
    centre = (lo + hi) / 2.0
    radius = float(np.linalg.norm(hi - lo)) / 2.0
    return centre, radius if radius > 0 else 1.0


GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T = 0x2802, 0x2803
GL_WRAP = {"repeat": 0x2901, "clamp": 0x812F, "mirror": 0x8370}  # MIRRORED_REPEAT
_TexParameteri = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint, ctypes.c_int)


def _set_wrap(ctx: moderngl.Context, tex: moderngl.Texture, wrap: tuple[str, str]) -> None:
    """Each axis' wrap mode. moderngl knows only repeat or clamp (``repeat_x``), so mirrored
    repeat is set through the GL itself; where that is out of reach, mirror falls back to
    repeat."""
    tex.repeat_x, tex.repeat_y = (mode != "clamp" for mode in wrap)
    if "mirror" not in wrap:
        return
    parameter = gl_function(ctx, "glTexParameteri", _TexParameteri)
    if parameter is None:
        return
    tex.use(0)
    for axis, mode in zip((GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T), wrap, strict=True):
        parameter(0x0DE1, axis, GL_WRAP[mode])  # GL_TEXTURE_2D


def _texture(ctx: moderngl.Context, texture: Texture) -> moderngl.Texture:
    image = np.ascontiguousarray(texture.image[::-1])  # GL's row 0 is v = 0, the image bottom
    height, width = image.shape[:2]
    tex = ctx.texture((width, height), 4, image, internal_format=GL_SRGB8_ALPHA8)
    if not upload_mipmaps(ctx, tex, image):
        tex.build_mipmaps()
    tex.filter = (GL_LINEAR_MIPMAP_LINEAR, GL_LINEAR)
    _set_wrap(ctx, tex, texture.wrap_uv)
    # No anisotropic filtering: llvmpipe's blurs magnified textures too (38 levels off the
    # reference's bilinear on a 4x4 texture seen close, 1 level without it), and the
    # reference defines isotropic trilinear sampling.
    tex.anisotropy = 1.0
    return tex


def _same_texture(a: Texture, b: Texture) -> bool:
    """The same pixels and wrap. A sparse sample first: telling two different 2048x2048
    images apart in full takes about 6 ms, and each texture meets every earlier one."""
    if a is b:
        return True
    x, y = a.image, b.image
    if a.wrap_uv != b.wrap_uv or x.shape != y.shape or x.dtype != y.dtype:
        return False
    return bool(np.array_equal(x[::61, ::67], y[::61, ::67]) and np.array_equal(x, y))


def _textures(ctx: moderngl.Context, surfaces: Sequence[Surface]) -> list[moderngl.Texture | None]:
    """Each surface's GL texture, one per distinct texture (the same pixels and wrap): a
    glTF's primitives often share one image, and a 2048x2048 image's mip chain alone costs
    about 0.1 s (three of CesiumMilkTruck's four primitives were uploading it again)."""
    made: list[tuple[Texture, moderngl.Texture]] = []
    out: list[moderngl.Texture | None] = []
    for surface in surfaces:
        wanted = surface.texture
        if wanted is None:
            out.append(None)
            continue
        tex = next((tex for seen, tex in made if _same_texture(seen, wanted)), None)
        if tex is None:
            tex = _texture(ctx, wanted)
            made.append((wanted, tex))
        out.append(tex)
    return out


@dataclass(eq=False)
class GpuSurface:
    """One surface's GL buffers, and a vertex array for each program that drew it."""

    buffers: dict[str, moderngl.Buffer]
    index_buffer: moderngl.Buffer
    texture: moderngl.Texture | None  # owned by the GpuMesh: surfaces may share one
    vaos: dict[int, moderngl.VertexArray] = field(default_factory=dict)
    #: what the aids and line sets made for it (``gl.aids``): the edges' corner textures per
    #: (mode, crease angle), a line set's quads and their vertex arrays; released with it
    aids: dict[Any, Any] = field(default_factory=dict)

    kind: str = "triangles"  # | points | lines (``Surface.kind``)

    @property
    def triangles(self) -> int:
        """Its elements: triangles, points or segments (uint32 indices, 3, 1 or 2 each)."""
        return int(self.index_buffer.size) // (4 * {"triangles": 3, "points": 1,
                                                    "lines": 2}[self.kind])

    def vao(self, ctx: moderngl.Context, program: moderngl.Program) -> moderngl.VertexArray:
        """The vertex array binding this surface to ``program`` (cached per program)."""
        key = program.glo
        if key not in self.vaos:
            layouts = {"a_position": "3f", "a_normal": "3f", "a_uv": "2f", "a_color": "3f",
                       "a_alpha": "1f"}
            content = [(self.buffers[name], layouts[name], name) for name in layouts
                       if name in program and name in self.buffers]
            self.vaos[key] = ctx.vertex_array(program, content, self.index_buffer,
                                              index_element_size=4)
        return self.vaos[key]

    def release(self) -> None:
        for vao in self.vaos.values():
            vao.release()
        for texture in self.aids.values():
            texture.release()
        for buffer in self.buffers.values():
            buffer.release()
        self.index_buffer.release()


@dataclass(eq=False)
class GpuMesh:
    """A mesh on the GL: its surfaces, in the render space ``centre`` and ``radius`` give."""

    surfaces: list[GpuSurface]
    centre: np.ndarray
    radius: float
    triangles: int
    textures: list[moderngl.Texture] = field(default_factory=list)  # distinct, owned

    @property
    def world_from_render(self) -> np.ndarray:
        """(4, 4) float64: the recentred, rescaled space the GPU sees, back to the world."""
        m = np.eye(4)
        m[:3, :3] *= self.radius
        m[:3, 3] = self.centre
        return m

    def release(self) -> None:
        for surface in self.surfaces:
            surface.release()
        for texture in self.textures:
            texture.release()


def render_positions(positions: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """(world - centre) / radius in float64, stored as float32, a column at a time (no full
    float64 temporaries on big meshes)."""
    out = np.empty(positions.shape, dtype=np.float32)
    for axis in range(positions.shape[1]):
        out[:, axis] = (positions[:, axis] - centre[axis]) / radius
    return out


def _surface(ctx: moderngl.Context, surface: Surface, centre: np.ndarray, radius: float,
             reorder: bool, texture: moderngl.Texture | None) -> GpuSurface:
    arrays = {
        "a_position": render_positions(surface.positions, centre, radius),
        "a_normal": surface.normals,
        "a_uv": surface.uvs,
        "a_color": surface.colors,
        "a_alpha": surface.alphas,
    }
    # Arrays go to the GL as buffers (no bytes copies): the peak memory of a big mesh counts.
    buffers = {name: ctx.buffer(np.ascontiguousarray(a, dtype=np.float32))
               for name, a in arrays.items() if a is not None}
    # Neighbouring triangles drawn together, so shared vertices are shaded once (see locality).
    ordered = spatial_order(surface.positions, surface.indices) if reorder else surface.indices
    index_buffer = ctx.buffer(np.ascontiguousarray(ordered, dtype=np.uint32))
    return GpuSurface(buffers, index_buffer, texture, kind=surface.kind)


def upload(ctx: moderngl.Context, mesh: Mesh, reorder: bool = True) -> GpuMesh:
    """``mesh``'s GL objects; where one fails (out of memory, a texture the GL refuses),
    those made before it are released, not left behind."""
    centre, radius = render_space(mesh)
    textures = _textures(ctx, mesh.surfaces)
    distinct = list({id(t): t for t in textures if t is not None}.values())
    surfaces: list[GpuSurface] = []
    try:
        for s, t in zip(mesh.surfaces, textures, strict=True):
            surfaces.append(_surface(ctx, s, centre, radius, reorder, t))
    except BaseException:
        GpuMesh(surfaces, centre, radius, mesh.triangle_count, distinct).release()
        raise
    return GpuMesh(surfaces, centre, radius, mesh.triangle_count, distinct)


@dataclass(eq=False)
class Target:
    """Offscreen render target: the 8-bit image that is read back, and an MSAA buffer when on.

    The shader always encodes, exactly as the reference does. With MSAA and sRGB output the
    samples are stored as sRGB8, so that the resolve (texelFetch decodes them) averages in
    linear light, as it should.
    """

    size: tuple[int, int]
    samples: int
    srgb_storage: bool              # the MSAA and output buffers are sRGB8
    output: moderngl.Framebuffer    # framebuffer that is read back (encoded 8-bit RGBA)
    #: drawn into when samples > 1, then resolved into output
    multisample: moderngl.Framebuffer | None = None
    #: the multisample colour texture, read by the resolve
    samples_texture: moderngl.Texture | None = None
    owned: list[Any] = field(default_factory=list)  # anything with release()
    #: with AOVs (``create_aov_target``): the colour and AOV attachments drawn together, and
    #: the AOV attachment alone (cleared on its own, read back)
    both: moderngl.Framebuffer | None = None
    aovs: moderngl.Framebuffer | None = None
    #: the output's colour as a texture (8-bit targets), which a window presents; sRGB8
    #: storage where ``srgb_storage`` (sampling it decodes)
    image: moderngl.Texture | None = None

    @property
    def draw_framebuffer(self) -> moderngl.Framebuffer:
        if self.both is not None:
            return self.both
        return self.multisample if self.multisample is not None else self.output

    def release(self) -> None:
        for obj in self.owned:
            obj.release()


_GetTexLevelParameteriv = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_int, ctypes.c_uint,
                                           ctypes.POINTER(ctypes.c_int))
GL_TEXTURE_2D_MULTISAMPLE = 0x9100
GL_TEXTURE_SAMPLES = 0x9106


def real_samples(ctx: moderngl.Context, texture: moderngl.Texture, asked: int) -> int:
    """The sample count the GL gave a multisample ``texture``: it may round up (llvmpipe
    makes 4 of 2), and the resolve must average every sample. ``asked`` where the GL's
    loader is not reachable."""
    query = gl_function(ctx, "glGetTexLevelParameteriv", _GetTexLevelParameteriv)
    if query is None:
        return asked
    texture.use(0)
    count = ctypes.c_int(0)
    query(GL_TEXTURE_2D_MULTISAMPLE, 0, GL_TEXTURE_SAMPLES, ctypes.byref(count))
    return count.value if count.value > 0 else asked


def create_aov_target(ctx: moderngl.Context, size: tuple[int, int]) -> Target:
    """The 8-bit image and the float32 AOVs (normal, depth) of one draw, no MSAA: the Phong
    program writes both (AOV_OUTPUT), so a dataset view costs one draw, not two."""
    color = ctx.renderbuffer(size, 4)
    aov = ctx.renderbuffer(size, 4, dtype="f4")
    depth = ctx.depth_renderbuffer(size)
    both = ctx.framebuffer(color_attachments=[color, aov], depth_attachment=depth)
    output, aovs = ctx.framebuffer(color_attachments=[color]), ctx.framebuffer([aov])
    return Target(size, 1, False, output, owned=[both, output, aovs, color, aov, depth],
                  both=both, aovs=aovs)


def create_target(ctx: moderngl.Context, size: tuple[int, int], samples: int, srgb: bool,
                  dtype: str = "f1") -> Target:
    """``dtype`` "f4" makes a float32 target (no MSAA) for unclamped linear read-back."""
    if dtype != "f1":
        color = ctx.renderbuffer(size, 4, dtype=dtype)
        depth = ctx.depth_renderbuffer(size)
        output = ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
        return Target(size, 1, False, output, owned=[output, color, depth])
    if samples <= 1:  # a texture, not a renderbuffer: a window presents it without a copy
        image = ctx.texture(size, 4)
        depth = ctx.depth_renderbuffer(size)
        output = ctx.framebuffer(color_attachments=[image], depth_attachment=depth)
        return Target(size, 1, False, output, owned=[output, image, depth], image=image)
    fmt = GL_SRGB8_ALPHA8 if srgb else None
    ms_color = ctx.texture(size, 4, samples=samples, internal_format=fmt)
    ms_depth = ctx.depth_renderbuffer(size, samples=samples)  # as asked: moderngl compares
    multisample = ctx.framebuffer(color_attachments=[ms_color], depth_attachment=ms_depth)
    samples = real_samples(ctx, ms_color, samples)  # what the resolve must average
    resolved = ctx.texture(size, 4, internal_format=fmt)
    output = ctx.framebuffer(color_attachments=[resolved])
    return Target(size, samples, srgb, output, multisample, ms_color,
                  owned=[multisample, ms_color, ms_depth, output, resolved], image=resolved)
