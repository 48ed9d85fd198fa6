"""What a draw tells its program: uniform values, the ``Lights`` block, and the read-back
of the image it made. Plain functions over moderngl objects; the Renderer owns those."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

import numpy as np

from phongview.gl import gpu
from phongview.model.lobes import blinn_exponent
from phongview.scene.data import DirectionalLight, Light, Material, Scene

if TYPE_CHECKING:
    import moderngl

LIGHT_BYTES = 48  # std140: three vec4 per light


def light_block(lights: tuple[Light, ...], centre: np.ndarray, radius: float,
                material: Material | None = None) -> bytes:
    """The ``Lights`` uniform block: directional lights, then point lights, then one vec4.
    With ``material`` (the PREMULTIPLIED_LIGHTS variant), each light's colours are k_d i_d
    and k_s i_s, multiplied here once instead of in every fragment."""
    kd = np.asarray(material.diffuse if material else (1.0, 1.0, 1.0), dtype=np.float64)
    ks = np.asarray(material.specular if material else (1.0, 1.0, 1.0), dtype=np.float64)
    rows = []
    for light in sorted(lights, key=lambda li: not isinstance(li, DirectionalLight)):
        if isinstance(light, DirectionalLight):
            d = np.asarray(light.direction, dtype=np.float64)
            where = -d / np.linalg.norm(d)
        else:
            where = (np.asarray(light.position, dtype=np.float64) - centre) / radius
        rows += [(*where, 0.0), (*(kd * light.diffuse), 0.0), (*(ks * light.specular), 0.0)]
    rows.append((0.0, 0.0, 0.0, 0.0))
    return np.asarray(rows, dtype=np.float32).tobytes()


def uniform(program: moderngl.Program, name: str) -> moderngl.Uniform:
    """``program[name]`` as the uniform it is (moderngl's stub types it as a union of every
    member kind)."""
    return cast("moderngl.Uniform", program[name])


def surface_uniforms(material: Material, scene: Scene, clip_from_render: np.ndarray,
                     eye: np.ndarray) -> dict[str, Any]:
    """The Phong program's uniforms for one surface: matrices as column-major bytes."""
    ambient_term = np.asarray(material.ambient) * np.asarray(scene.ambient.color)
    return {
        # GLSL matrices are column-major: write the transpose of the row-major numpy.
        "u_clip_from_world": clip_from_render.T.astype(np.float32).tobytes(),
        "u_eye": tuple(eye),
        "u_ambient_term": tuple(ambient_term),
        "u_diffuse": material.diffuse,
        "u_specular": material.specular,
        # Blinn's N.H lobe takes the exponent of Phong's highlight width (model.lobes).
        "u_shininess": blinn_exponent(material.shininess or 0.0)
        if scene.render.shading == "blinn" else material.shininess,
    }


def write_uniforms(program: moderngl.Program, values: dict[str, Any]) -> None:
    """Set each of ``values`` that ``program`` has (a variant may have compiled one out)."""
    for name, value in values.items():
        if name in program:
            if isinstance(value, bytes):
                uniform(program, name).write(value)
            else:
                uniform(program, name).value = value


def read_back(target: gpu.Target) -> np.ndarray:
    """The target's 8-bit image as (H, W, 4) uint8, row 0 at the top (GL's is the bottom)."""
    width, height = target.size
    image = np.empty((height, width, 4), dtype=np.uint8)
    target.output.read_into(image, components=4, alignment=1)  # no intermediate bytes
    return image[::-1].copy()
