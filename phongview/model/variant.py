"""Which shader features a scene needs, as compile-time ``#define``s.

Pure data, shared by the GL renderer and the reference: a term whose coefficient or light is
zero, and a light whose colours are zero or which is disabled, is compiled out rather than
computed and multiplied by zero.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from phongview.geometry.mesh import Surface
from phongview.scene.data import DirectionalLight, Light, Material, PointLight, Scene


def _nonzero(*colors: tuple[float, float, float]) -> bool:
    return any(c > 0.0 for color in colors for c in color)


def alpha_mode(surface: Surface, material: Material) -> str:
    """How a surface's alpha (the material's opacity, times the texture's alpha where the
    file says so and the vertex colours' alpha) is used: ``opaque`` (there is none below 1),
    ``mask`` (a cut-out at ``alpha_cutoff``) or ``blend`` (composited over what is behind).
    Point clouds and line sets are opaque."""
    varies = surface.alphas is not None or surface.texture_alpha
    below_one = (material.opacity if material.opacity is not None else 1.0) < 1.0
    if surface.kind != "triangles" or not (varies or below_one):
        return "opaque"
    return "mask" if material.alpha_cutoff is not None else "blend"


def active_lights(lights: tuple[Light, ...], material: Material) -> tuple[Light, ...]:
    """The enabled lights that can add light with this material (no zero-colour lights)."""
    kd, ks = material.diffuse or (0, 0, 0), material.specular or (0, 0, 0)
    out = []
    for light in lights:
        contributes = (_nonzero(light.diffuse) and _nonzero(kd)) or (
            _nonzero(light.specular) and _nonzero(ks))
        if light.enabled and contributes:
            out.append(light)
    return tuple(out)


@dataclass(frozen=True, slots=True)
class Variant:
    """What one specialisation of the Phong program computes: its #defines."""

    directional_lights: int = 1
    point_lights: int = 0
    ambient: bool = True
    diffuse: bool = True
    specular: bool = True
    texture: bool = False
    vertex_colors: bool = False
    two_sided: bool = True
    shading: str = "phong"       # phong | blinn | gouraud | flat
    output_srgb: bool = True     # encode in the shader (else write linear)
    clamp_output: bool = True    # clamp to [0, 1] (off only for float read-back in tests)
    aov_output: bool = False     # also write the AOVs (normal, depth) to a second target
    edges: bool = False          # the triangles' edges mixed in (model.aids)
    clip_plane: bool = False     # a section plane, its cut capped (model.aids)
    #: the Lights block holds k_d i_d and k_s i_s (not with a section: its cap is lit with
    #: the lights' own colours)
    premultiplied_lights: bool = True
    shininess_zero: bool = False  # alpha = 0: the lobe's power is 0^0 = 1 everywhere
    alpha: str = "opaque"        # opaque | mask | blend (alpha_mode)
    texture_alpha: bool = False  # the texture's alpha multiplies the opacity
    vertex_alpha: bool = False   # the vertex colours' alpha does
    #: a blended surface's pass: 0 none, 1 a depth-peeling layer, 2 weighted blended
    #: accumulation, 3 weighted blended revealage (gl.transparency)
    transparency_pass: int = 0
    points: bool = False         # a point cloud's round points (geometry.mesh)
    point_normals: bool = False  # lit with the file's normals, not as spheres

    def defines(self) -> dict[str, int]:
        return {
            "NUM_DIRECTIONAL_LIGHTS": self.directional_lights,
            "NUM_POINT_LIGHTS": self.point_lights,
            "USE_AMBIENT": int(self.ambient),
            "USE_DIFFUSE": int(self.diffuse),
            "USE_SPECULAR": int(self.specular),
            "USE_TEXTURE": int(self.texture),
            "USE_VERTEX_COLOR": int(self.vertex_colors),
            "TWO_SIDED": int(self.two_sided),
            "SHADING_PHONG": int(self.shading in ("phong", "blinn")),
            "SPECULAR_BLINN": int(self.shading == "blinn"),
            "SHADING_GOURAUD": int(self.shading == "gouraud"),
            "SHADING_FLAT": int(self.shading == "flat"),
            "OUTPUT_SRGB": int(self.output_srgb),
            "CLAMP_OUTPUT": int(self.clamp_output),
            "AOV_OUTPUT": int(self.aov_output),
            "EDGES": int(self.edges),
            "CLIP_PLANE": int(self.clip_plane),
            "PREMULTIPLIED_LIGHTS": int(self.premultiplied_lights),
            "SHININESS_ZERO": int(self.shininess_zero),
            "ALPHA_MASK": int(self.alpha == "mask"),
            "ALPHA_BLEND": int(self.alpha == "blend"),
            "TEXTURE_ALPHA": int(self.texture_alpha),
            "VERTEX_ALPHA": int(self.vertex_alpha),
            "TRANSPARENCY_PASS": self.transparency_pass,
            "POINTS": int(self.points),
            "POINT_NORMALS": int(self.point_normals),
        }


def variant_for(scene: Scene, surface: Surface, material: Material, lights: tuple[Light, ...],
                output_srgb: bool, clamp_output: bool = True) -> Variant:
    """The variant that draws ``surface`` with the resolved ``material`` in ``scene``;
    ``lights`` is ``active_lights(scene.lights, material)``, which the caller binds too."""
    kd, ks = material.diffuse or (0, 0, 0), material.specular or (0, 0, 0)
    directional, point = _light_counts(lights)
    points = surface.kind == "points"
    return Variant(
        directional_lights=directional,
        point_lights=point,
        ambient=_nonzero(material.ambient or (0, 0, 0)) and _nonzero(scene.ambient.color),
        # (a section's cap is lit with the diffuse sums whatever the surface's k_d)
        diffuse=(_nonzero(kd) or scene.aids.clip is not None)
        and any(_nonzero(li.diffuse) for li in lights),
        specular=_nonzero(ks) and any(_nonzero(li.specular) for li in lights),
        texture=surface.texture is not None and surface.uvs is not None,
        vertex_colors=surface.colors is not None,
        two_sided=scene.render.two_sided,
        # A point is lit per fragment (its normal is its disc's): Phong's lobe or Blinn's.
        shading=scene.render.shading if not points or scene.render.shading == "blinn"
        else "phong",
        output_srgb=output_srgb,
        clamp_output=clamp_output,
        edges=scene.aids.edges != "off" and not points,
        clip_plane=scene.aids.clip is not None,
        premultiplied_lights=scene.aids.clip is None,
        shininess_zero=(material.shininess or 0.0) == 0.0,
        alpha=(mode := alpha_mode(surface, material)),
        texture_alpha=mode != "opaque" and surface.texture_alpha and surface.texture is not None
        and surface.uvs is not None,
        vertex_alpha=mode != "opaque" and surface.alphas is not None,
        points=points,
        point_normals=points and surface.point_normals,
    )


def generic_variant(variant: Variant, lights: tuple[Light, ...]) -> Variant:
    """The same features with every term on and every enabled light evaluated: what a
    renderer without compile-time skips runs (``phongview bench`` measures the difference)."""
    directional, point = _light_counts(lights)
    return replace(variant, ambient=True, diffuse=True, specular=True,
                   directional_lights=directional, point_lights=point)


def _light_counts(lights: tuple[Light, ...]) -> tuple[int, int]:
    """(directional, point) lights: the shader's array sizes."""
    return (sum(isinstance(li, DirectionalLight) for li in lights),
            sum(isinstance(li, PointLight) for li in lights))
