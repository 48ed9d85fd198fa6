"""File materials -> Phong coefficients, textures and vertex colours.

Mappings (also tabled in the README):
- OBJ/MTL: Ka, Kd, Ks, Ns -> k_a, k_d, k_s, alpha, read by our own MTL parser (trimesh drops
  Ka/Kd/Ks from lines with trailing comments and rounds to 8 bits). map_Kd multiplies k_d.
- glTF PBR (metallic-roughness): k_d = baseColor * (1 - metallic), k_s = lerp(0.04, baseColor,
  metallic), alpha = 2 / r^4 - 2 with r = roughness (the Blinn-Phong/Beckmann equivalence),
  capped at 10,000, and k_a = k_d. baseColorTexture multiplies k_d.
- Vertex or face colours (PLY, OFF, ...): sRGB 8-bit, decoded to linear, multiply k_d.
- Anything else: ``scene.DEFAULT_MATERIAL``.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from .mesh import Texture
from .scene import DEFAULT_MATERIAL, Material

#: Largest texture side we upload; bigger images are refused with a warning (plain k_d).
MAX_TEXTURE_SIDE = 16384
MAX_SHININESS_FROM_ROUGHNESS = 10000.0


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * np.power(np.maximum(c, 0.0031308),
                                                                  1 / 2.4) - 0.055)


_MTL_KEYS = {"ka": "ambient", "kd": "diffuse", "ks": "specular", "ns": "shininess"}
_FLOAT = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def parse_mtl(text: str) -> dict[str, dict[str, Any]]:
    """{material name: {ambient, diffuse, specular, shininess}} as written, comments stripped."""
    out: dict[str, dict[str, Any]] = {}
    current: dict[str, Any] | None = None
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        head, _, rest = line.partition(" ")
        head = head.lower()
        if head == "newmtl":
            current = out.setdefault(rest.strip(), {})
        elif current is not None and head in _MTL_KEYS:
            values = [float(v) for v in _FLOAT.findall(rest)]
            if head == "ns" and values:
                current["shininess"] = max(values[0], 0.0)
            elif len(values) >= 3:
                current[_MTL_KEYS[head]] = tuple(max(v, 0.0) for v in values[:3])
            elif len(values) == 1:  # "Kd 0.5" means grey
                current[_MTL_KEYS[head]] = (max(values[0], 0.0),) * 3
    return out


def read_mtl_overrides(obj_path: Path) -> dict[str, dict[str, Any]]:
    """The MTL values for an OBJ file, read from its mtllib lines (same directory only)."""
    if obj_path.suffix.lower() != ".obj":
        return {}
    out: dict[str, dict[str, Any]] = {}
    try:
        with open(obj_path, "rb") as f:
            head = f.read(1 << 20)  # mtllib lines come first in practice
    except OSError:
        return {}
    for match in re.finditer(rb"^mtllib[ \t]+(.+?)[ \t]*$", head, re.MULTILINE):
        name = match.group(1).decode("utf-8", "replace").strip()
        mtl = (obj_path.parent / name).resolve()
        if mtl.parent != obj_path.parent.resolve() or not mtl.is_file():
            continue  # never read outside the model's directory
        try:
            out.update(parse_mtl(mtl.read_text("utf-8", "replace")))
        except OSError:
            continue
    return out


def _rgb(value: Any) -> tuple[float, float, float] | None:
    if value is None:
        return None
    arr = np.asarray(value, dtype=np.float64).ravel()
    if arr.size < 3 or not np.all(np.isfinite(arr[:3])):
        return None
    if arr.dtype.kind in "ui" or arr[:3].max() > 1.0:
        arr = arr / 255.0
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _is_placeholder(image: Any) -> bool:
    """trimesh's 2x2 single-colour image, attached whenever UVs exist without a texture."""
    return (getattr(image, "size", None) == (2, 2) and getattr(image, "format", None) is None)


def _texture(image: Any, name: str, notes: list[str]) -> Texture | None:
    if image is None or _is_placeholder(image):
        return None
    try:
        width, height = image.size
        if max(width, height) > MAX_TEXTURE_SIDE:
            notes.append(f"{name}: texture of {width}x{height} is over the {MAX_TEXTURE_SIDE} "
                         "limit; using plain diffuse")
            return None
        rgba = np.asarray(image.convert("RGBA"), dtype=np.uint8)
    except Exception as exc:  # an unreadable texture file is a warning, not a failure
        notes.append(f"{name}: texture unreadable ({exc}); using plain diffuse")
        return None
    return Texture(np.ascontiguousarray(rgba))


def _simple(material: Any, mtl: dict[str, dict[str, Any]]) -> Material:
    written = mtl.get(getattr(material, "name", None) or "", None)
    if written is not None:
        return Material(**written).over(DEFAULT_MATERIAL)
    if mtl:  # an OBJ with an MTL that doesn't name this material
        return DEFAULT_MATERIAL
    return Material(ambient=_rgb(getattr(material, "ambient", None)),
                    diffuse=_rgb(getattr(material, "diffuse", None)),
                    specular=_rgb(getattr(material, "specular", None)),
                    shininess=getattr(material, "glossiness", None)).over(DEFAULT_MATERIAL)


def pbr_to_phong(base: tuple[float, float, float], metallic: float, roughness: float) -> Material:
    """The documented glTF metallic-roughness -> Phong rule (see the module docstring)."""
    b = np.asarray(base, dtype=np.float64)
    m = float(np.clip(metallic, 0.0, 1.0))
    r = float(np.clip(roughness, 0.0, 1.0))
    diffuse = b * (1.0 - m)
    specular = 0.04 * (1.0 - m) + b * m
    shininess = MAX_SHININESS_FROM_ROUGHNESS if r < 0.1 else min(
        2.0 / r**4 - 2.0, MAX_SHININESS_FROM_ROUGHNESS)
    return Material(ambient=tuple(diffuse), diffuse=tuple(diffuse), specular=tuple(specular),
                    shininess=max(shininess, 0.0))


def _pbr(material: Any) -> Material:
    base = _rgb(getattr(material, "baseColorFactor", None)) or (1.0, 1.0, 1.0)
    metallic = getattr(material, "metallicFactor", None)
    roughness = getattr(material, "roughnessFactor", None)
    return pbr_to_phong(base, 1.0 if metallic is None else metallic,
                        1.0 if roughness is None else roughness)


def from_visual(geometry: Any, path: Path, mtl: dict[str, dict[str, Any]],
                notes: list[str]) -> tuple[Material, Texture | None, np.ndarray | None,
                                           np.ndarray | None]:
    """(material, texture, uvs (N, 2) float32 | None, colours (N, 3) linear | None)."""
    visual = getattr(geometry, "visual", None)
    kind = getattr(visual, "kind", None)
    if kind == "texture":
        material = visual.material
        is_pbr = type(material).__name__ == "PBRMaterial"
        phong = _pbr(material) if is_pbr else _simple(material, mtl)
        image = getattr(material, "baseColorTexture" if is_pbr else "image", None)
        uv = getattr(visual, "uv", None)
        texture = _texture(image, path.name, notes) if uv is not None else None
        uvs = None
        if texture is not None and np.shape(uv) == (len(geometry.vertices), 2):
            uvs = np.nan_to_num(np.asarray(uv, dtype=np.float32))
        else:
            texture = None
        return phong, texture, uvs, None
    if kind == "vertex":
        colors = np.asarray(visual.vertex_colors)[:, :3]
        plain = Material(diffuse=(1.0, 1.0, 1.0)).over(_simple(None, mtl))
        return plain, None, None, srgb_to_linear(colors / 255.0)
    return _simple(getattr(visual, "material", None), mtl), None, None, None
