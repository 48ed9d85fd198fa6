"""File materials -> Phong coefficients, textures and vertex colours.

Mappings (also tabled in the README):
- OBJ/MTL: Ka, Kd, Ks, Ns -> k_a, k_d, k_s, alpha, read by our own MTL parser (trimesh drops
  Ka/Kd/Ks from lines with trailing comments and rounds to 8 bits). map_Kd multiplies k_d.
  ``Ns 0`` means k_s = 0: exporters write it for "unset", and alpha = 0 would light every
  pixel with the full k_s (0^0 = 1). A scene's [material] shininess = 0 keeps its meaning.
- glTF PBR (metallic-roughness): k_d = baseColor * (1 - metallic), k_s = lerp(0.04, baseColor,
  metallic), k_a = k_d + metallic * k_s, and alpha the Phong (R.V) exponent whose
  highlight is as wide as the Blinn-Phong (N.H) lobe 2 / r^4 - 2 that is Beckmann's
  equivalent for r = roughness
  (``phong_exponent``), kept within [1, 10,000]. baseColorTexture multiplies k_d.
- Vertex or face colours (PLY, OFF, ...): sRGB 8-bit, decoded to linear, multiply k_d.
- Anything else: ``scene.DEFAULT_MATERIAL``.
"""

from __future__ import annotations

import dataclasses
import math
import re
import struct
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import unquote

import numpy as np

from phongview.errors import first_line
from phongview.geometry.mesh import Texture
from phongview.model.color import srgb_to_linear
from phongview.model.lobes import phong_exponent
from phongview.scene.data import DEFAULT_MATERIAL, Material

#: Largest texture side we upload; bigger images are refused with a warning (plain k_d).
MAX_TEXTURE_SIDE = 16384
MAX_SHININESS = 10000.0
MIN_SHININESS_FROM_ROUGHNESS = 1.0


_MTL_KEYS = {"ka": "ambient", "kd": "diffuse", "ks": "specular", "ns": "shininess"}
_FLOAT = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _note(notes: list[str] | None, note: str) -> None:
    """``note`` in ``notes`` once (a library with the same slip in 50 materials: one line)."""
    if notes is not None and note not in notes:
        notes.append(note)


def parse_mtl(text: str, notes: list[str] | None = None, name: str = "MTL"
              ) -> dict[str, dict[str, Any]]:
    """{material name: {ambient, diffuse, specular, shininess}} as written, comments stripped.
    A value that is no number (``Kd nan``, ``Kd 1e999``) is left out and a negative one read
    as 0, each with a note in ``notes`` (``name``: the file's)."""
    out: dict[str, dict[str, Any]] = {}
    current: dict[str, Any] | None = None
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.split(None, 1)  # MTL separates with spaces or tabs
        head, rest = parts[0].lower(), (parts[1].strip() if len(parts) > 1 else "")
        if head == "newmtl":
            current = out.setdefault(rest.strip(), {})
        elif current is not None and head in _MTL_KEYS:
            values = [float(v) for v in _FLOAT.findall(rest)]
            said = f"{name}: {parts[0]} {rest}"
            what = "a number" if head == "ns" else "a colour (3 numbers, or 1 for grey)"
            if not values or len(values) == 2 or not all(math.isfinite(v) for v in values):
                _note(notes, f"{said}: not {what}; the default is used")  # "Kd nan", "1e999"
                continue
            if min(values) < 0.0:
                _note(notes, f"{said}: below 0, read as 0")
            if head == "ns" and values:
                current["shininess"] = max(values[0], 0.0)
            elif len(values) >= 3:
                current[_MTL_KEYS[head]] = tuple(max(v, 0.0) for v in values[:3])
            elif len(values) == 1:  # "Kd 0.5" means grey
                current[_MTL_KEYS[head]] = (max(values[0], 0.0),) * 3
        elif current is not None and head in ("d", "tr"):
            values = [float(v) for v in _FLOAT.findall(rest)]
            if not values or not math.isfinite(values[0]):
                _note(notes, f"{name}: {parts[0]} {rest}: not a number; opaque")
                continue
            value = min(max(values[0], 0.0), 1.0)
            if head == "d":  # dissolve: the opacity (d wins over Tr where both are written)
                current["opacity"] = value
                current["dissolve"] = True
            elif not current.get("dissolve"):  # Tr: the transparency, 1 - d
                # ... except "Tr 1", which exporters write for opaque (fuze.obj's MTL does):
                # taken literally, the surface would not be there at all.
                current["opacity"] = 1.0 - value if value < 1.0 else 1.0
        elif current is not None and head == "map_kd":
            current["wrap"] = "clamp" if re.search(r"-clamp\s+on", rest) else "repeat"
            current["map"] = _map_file(rest)
    for entry in out.values():
        if entry.get("shininess") == 0.0:
            # Exporters (MeshLab among them) write "Ns 0" with "Ks 1" for "no exponent set";
            # taken literally, 0^0 = 1 paints k_s over every lit pixel. Read it as no highlight.
            entry["specular"] = (0.0, 0.0, 0.0)
    return out


def _map_file(rest: str) -> str:
    """The file name of a map statement, after its options (-clamp on, -s 1 1 1, ...)."""
    tokens = rest.split()
    takes = {"-blendu": 1, "-blendv": 1, "-clamp": 1, "-bm": 1, "-imfchan": 1, "-texres": 1,
             "-mm": 2, "-o": 3, "-s": 3, "-t": 3, "-boost": 1, "-cc": 1, "-type": 1}
    i = 0
    while i < len(tokens) and tokens[i].lower() in takes:
        i += 1 + takes[tokens[i].lower()]
    return " ".join(tokens[i:])


def missing_texture_note(model: Path, name: str) -> str:
    """Why a texture the MTL names did not load: outside the folder, missing, or too big."""
    from PIL import Image

    path = (model.parent / name).resolve()
    if not path.is_relative_to(model.parent.resolve()):
        return f"{model.name}: texture {name!r} is outside the model's folder; not read"
    if not path.is_file():
        return f"{model.name}: texture {name!r} not found; using plain diffuse"
    try:
        with Image.open(path) as image:  # reads the header only
            width, height = image.size
    except Exception as exc:
        return (f"{model.name}: texture {name!r} unreadable ({first_line(exc)}); "
                "using plain diffuse")
    limit = Image.MAX_IMAGE_PIXELS or 0
    if max(width, height) > MAX_TEXTURE_SIDE or (limit and width * height > limit):
        return (f"{model.name}: texture {name!r} is {width}x{height}, over the size limit "
                f"({MAX_TEXTURE_SIDE} per side, {limit} pixels); using plain diffuse")
    return f"{model.name}: texture {name!r} could not be loaded; using plain diffuse"


def texture_readable(model: Path, name: str) -> bool:
    """Whether the texture ``name`` beside ``model`` is there, inside its folder, and an
    image Pillow can identify (an empty file is not; a truncated one is found when it is
    decoded): trimesh drops one that is not, without a word."""
    from PIL import Image

    path = (model.parent / name).resolve()
    if not path.is_relative_to(model.parent.resolve()) or not path.is_file():
        return False
    try:
        with Image.open(path):  # the header only
            return True
    except Exception:
        return False


def ply_texture_notes(path: Path) -> list[str]:
    """A note for each texture a PLY header names (``comment TextureFile NAME``) that is not
    there to read: trimesh then renders without it, saying nothing."""
    if path.suffix.lower() != ".ply":
        return []
    try:
        with open(path, "rb") as f:
            head = f.read(1 << 16)
    except OSError:
        return []
    head = head.split(b"end_header", 1)[0]
    names = [m.group(1).decode("utf-8", "replace").strip()
             for m in re.finditer(rb"^comment[ \t]+TextureFile[ \t]+(.+?)[ \t]*\r?$", head,
                                  re.MULTILINE)]
    return [missing_texture_note(path, name) for name in names
            if not texture_readable(path, name)]


def read_mtl_overrides(obj_path: Path, notes: list[str] | None = None
                       ) -> dict[str, dict[str, Any]]:
    """The MTL values for an OBJ file, read from its mtllib lines (same directory only); a
    library that is not there is a note."""
    if obj_path.suffix.lower() != ".obj":
        return {}
    try:
        with open(obj_path, "rb") as f:
            head = f.read(1 << 20)  # mtllib lines come first in practice
    except OSError:
        return {}
    names: list[str] = []
    for m in re.finditer(rb"^mtllib[ \t]+(.+?)[ \t]*$", head, re.MULTILINE):
        text = m.group(1).decode("utf-8", "replace").strip()
        # The format's mtllib lists files, space-separated; a name with a space in it (some
        # exporters write one) is taken whole where that file is there.
        names += [text] if (obj_path.parent / text).is_file() else text.split()
    return read_mtl_libraries(obj_path, names, notes)


def read_mtl_libraries(obj_path: Path, names: list[str], notes: list[str] | None = None
                       ) -> dict[str, dict[str, Any]]:
    """The MTL files ``names`` beside ``obj_path`` (never outside its folder), parsed; one
    that is missing, outside or unreadable is a note (its materials are the defaults)."""
    out: dict[str, dict[str, Any]] = {}
    for name in names:
        mtl = (obj_path.parent / name).resolve()
        why = None
        if not mtl.is_relative_to(obj_path.parent.resolve()):
            why = "is outside the model's folder (not read)"  # never read outside it
        elif not mtl.is_file():
            why = "not found"
        else:
            try:
                out.update(parse_mtl(mtl.read_text("utf-8", "replace"), notes, mtl.name))
            except OSError as exc:
                why = f"unreadable ({exc.strerror})"
        if why is not None:
            _note(notes, f"{obj_path.name}: material library {name!r} {why}; using the "
                         "default material")
    return out


#: trimesh's placeholder colour (0.4 grey) for a material a file did not give.
_TRIMESH_DEFAULT = (102, 102, 102)


_GL_WRAP = {33071: "clamp", 33648: "mirror", 10497: "repeat"}


def gltf_json(path: Path) -> dict[str, Any]:
    """The JSON part of a .gltf or .glb file ({} if unreadable, or any other file), read
    once per load for ``wrap_modes`` and ``missing_gltf_textures``."""
    if path.suffix.lower() not in (".gltf", ".glb"):
        return {}
    try:
        data = path.read_bytes()
        if data[:4] == b"glTF":  # GLB: 12-byte header, then the JSON chunk
            length = struct.unpack_from("<I", data, 12)[0]
            data = data[20:20 + length]
        import json  # glTF only: not on every start

        parsed: dict[str, Any] = json.loads(data.decode("utf-8"))
        return parsed
    except (OSError, ValueError, struct.error, UnicodeDecodeError):
        return {}


def wrap_modes(doc: dict[str, Any], mtl: dict[str, dict[str, Any]]
               ) -> dict[str, tuple[str, str]]:
    """{material name: (u, v) wrap, each repeat | clamp | mirror} for the diffuse map, as the
    file says (an MTL ``-clamp on`` clamps both).

    trimesh drops glTF samplers and MTL map options, so they are read here.
    """
    if mtl:
        return {name: (entry.get("wrap", "repeat"),) * 2 for name, entry in mtl.items()}
    textures, samplers = doc.get("textures", []), doc.get("samplers", [])
    out = {}
    for material in doc.get("materials", []):
        try:
            texture = textures[material["pbrMetallicRoughness"]["baseColorTexture"]["index"]]
            sampler = samplers[texture["sampler"]]
            out[material.get("name", "")] = (_GL_WRAP.get(sampler.get("wrapS", 10497), "repeat"),
                                             _GL_WRAP.get(sampler.get("wrapT", 10497), "repeat"))
        except (KeyError, IndexError, TypeError, AttributeError):  # a malformed entry: repeat
            continue
    return out


def missing_gltf_textures(path: Path, doc: dict[str, Any]) -> dict[str, dict[str, str]]:
    """{material name: {"base" | "metallic": the image file}} for the textures of ``path``
    (its ``gltf_json``) whose image file is not beside it, or not an image (trimesh drops
    them without a word)."""
    if path.suffix.lower() != ".gltf":
        return {}
    textures, images = doc.get("textures", []), doc.get("images", [])
    out: dict[str, dict[str, str]] = {}
    materials = [m for m in doc.get("materials", []) if isinstance(m, dict)]
    names = [str(m.get("name", "")) for m in materials]
    for material, name in zip(materials, names, strict=True):
        if names.count(name) > 1:  # trimesh's materials are matched by name: only unique ones
            continue
        pbr = material.get("pbrMetallicRoughness", {})
        for role, key in (("base", "baseColorTexture"), ("metallic", "metallicRoughnessTexture")):
            try:
                uri = images[textures[pbr[key]["index"]]["source"]]["uri"]
            except (KeyError, IndexError, TypeError, AttributeError):
                continue  # not used, or embedded (a buffer view): nothing to miss
            if isinstance(uri, str) and not uri.startswith("data:") and not any(
                    texture_readable(path, name) for name in (uri, unquote(uri))):
                out.setdefault(name, {})[role] = unquote(uri)
    return out


def _rgb(value: Any) -> tuple[float, float, float] | None:
    """A colour from trimesh (uint8 0..255 or float 0..1); None for its placeholder grey."""
    if value is None:
        return None
    arr = np.asarray(value).ravel()
    if arr.size < 3:
        return None
    if arr.dtype.kind in "ui":
        if tuple(int(v) for v in arr[:3]) == _TRIMESH_DEFAULT:
            return None
        arr = arr / 255.0
    arr = arr.astype(np.float64)
    if not np.all(np.isfinite(arr[:3])):
        return None
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _is_placeholder(image: Any) -> bool:
    """trimesh's 2x2 single-colour image, attached whenever UVs exist without a texture."""
    return getattr(image, "size", None) == (2, 2) and getattr(image, "format", None) is None


def _texture(image: Any, name: str, notes: list[str],
             wrap: tuple[str, str] | str = "repeat") -> Texture | None:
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
        notes.append(f"{name}: texture unreadable ({first_line(exc)}); using plain diffuse")
        return None
    return Texture(np.ascontiguousarray(rgba), wrap)


def _simple(material: Any, mtl: dict[str, dict[str, Any]]) -> Material:
    """A trimesh SimpleMaterial, with our own MTL reading where the file is an OBJ."""
    if mtl:  # an OBJ with an MTL: what it wrote, or nothing
        return mtl_material(mtl, getattr(material, "name", None) or "")
    return Material(ambient=_rgb(getattr(material, "ambient", None)),
                    diffuse=_rgb(getattr(material, "diffuse", None)),
                    specular=_rgb(getattr(material, "specular", None)),
                    # trimesh reports 1.0 for an unset glossiness; only a set one is the file's
                    shininess=getattr(material, "_glossiness", None))


_MATERIAL_KEYS = ("ambient", "diffuse", "specular", "shininess", "opacity")


def mtl_material(mtl: dict[str, dict[str, Any]], name: str) -> Material:
    """The Phong values the MTL wrote for material ``name`` (unset ones stay None)."""
    return Material(**{k: v for k, v in mtl.get(name, {}).items() if k in _MATERIAL_KEYS})


#: At and under this roughness the Phong exponent is the cap: the formula gives 80,000 at
#: 0.05 (the cap is reached near 0.084), and in float64 it breaks down (2^(-1/b) rounds to
#: 1) for much smaller ones. The cut had been at 0.1, where the formula gives 4,999: a jump
#: from 10,000 to 4,999.
SMOOTH_ROUGHNESS = 0.05


def pbr_to_phong(base: tuple[float, float, float], metallic: float, roughness: float) -> Material:
    """The documented glTF metallic-roughness -> Phong rule (see the module docstring)."""
    b = np.asarray(base, dtype=np.float64)
    # A NaN factor (a broken file) is glTF's default: metallic 1 and roughness 1.
    m = 1.0 if math.isnan(metallic) else float(np.clip(metallic, 0.0, 1.0))
    r = 1.0 if math.isnan(roughness) else float(np.clip(roughness, 0.0, 1.0))
    diffuse = b * (1.0 - m)
    specular = 0.04 * (1.0 - m) + b * m
    if r <= SMOOTH_ROUGHNESS:  # the formula gives over the cap there too: continuous
        shininess = MAX_SHININESS
    else:
        blinn = 2.0 / r**4 - 2.0  # Beckmann's equivalent, m = r^2
        shininess = min(phong_exponent(blinn), MAX_SHININESS)
    # Fully rough gives 0 by the formula, and 0^0 = 1 would spread k_s evenly over every lit
    # pixel; the broadest real lobe, alpha = 1, is what "rough" means.
    # k_a = k_d + metallic k_s: a dielectric's ambient is its diffuse colour, as before; a
    # metal's, the colour it reflects, since in Phong the ambient light stands in for the
    # environment a metal mirrors (k_d = k_a = 0 had drawn a rough metal black wherever no
    # highlight fell).
    ambient = diffuse + m * specular
    return Material(ambient=tuple(ambient), diffuse=tuple(diffuse), specular=tuple(specular),
                    shininess=max(shininess, MIN_SHININESS_FROM_ROUGHNESS))


def _texture_mean(image: Any, channel: int) -> float:
    """The mean of one channel of a (small, reduced) image, in 0..1; 1.0 if unreadable."""
    try:
        small = image.convert("RGB").reduce(max(1, max(image.size) // 64))
        return float(np.asarray(small, dtype=np.float64)[..., channel].mean() / 255.0)
    except Exception:
        return 1.0


def _pbr(material: Any, metallic_map_missing: bool = False) -> Material:
    """``metallic_map_missing``: the file's metallic-roughness image is not there; its
    metallic is taken as 0 (with glTF's default factor of 1 the surface was black)."""
    base = _rgb(getattr(material, "baseColorFactor", None)) or (1.0, 1.0, 1.0)
    metallic = getattr(material, "metallicFactor", None)
    roughness = getattr(material, "roughnessFactor", None)
    metallic = 1.0 if metallic is None else float(metallic)  # glTF's defaults
    if metallic_map_missing:
        metallic = 0.0
    roughness = 1.0 if roughness is None else float(roughness)
    mr = getattr(material, "metallicRoughnessTexture", None)
    if mr is not None:  # glTF: roughness in G, metallic in B, multiplying the factors
        roughness *= _texture_mean(mr, 1)
        metallic *= _texture_mean(mr, 2)
    return dataclasses.replace(pbr_to_phong(base, metallic, roughness), **_gltf_alpha(material))


def _gltf_alpha(material: Any) -> dict[str, Any]:
    """glTF's alphaMode: OPAQUE ignores alpha; BLEND composites with baseColorFactor's alpha
    (times the texture's and the vertex colours'); MASK cuts out below alphaCutoff (0.5)."""
    mode = str(getattr(material, "alphaMode", None) or "OPAQUE").upper()
    if mode == "OPAQUE":
        return {}
    given = getattr(material, "baseColorFactor", None)
    factor = np.asarray([255] * 4 if given is None else given).ravel()
    alpha = 1.0
    if factor.size >= 4 and np.isfinite(factor[3]):
        alpha = float(factor[3]) / (255.0 if factor.dtype.kind in "ui" else 1.0)
    alpha = min(max(alpha, 0.0), 1.0)
    if mode == "MASK":
        cutoff = getattr(material, "alphaCutoff", None)
        cutoff = 0.5 if cutoff is None or not math.isfinite(float(cutoff)) else float(cutoff)
        return {"opacity": alpha, "alpha_cutoff": min(max(cutoff, 0.0), 1.0)}
    return {"opacity": alpha}


def gltf_blends(doc: dict[str, Any]) -> bool:
    """Whether any material of a glTF document (``gltf_json``) blends or masks: where none
    does, every primitive is OPAQUE and its vertex colours' alpha is ignored, as the spec
    says (trimesh keeps no material on a vertex-coloured primitive to tell it by)."""
    materials = doc.get("materials", [])
    return isinstance(materials, list) and any(
        isinstance(m, dict) and str(m.get("alphaMode", "OPAQUE")).upper() in ("BLEND", "MASK")
        for m in materials)


def _uses_alpha(material: Any) -> bool:
    """Whether a glTF material's alphaMode makes the texture's alpha count."""
    return str(getattr(material, "alphaMode", None) or "OPAQUE").upper() in ("BLEND", "MASK")


@dataclass(frozen=True)
class Look:
    """What a geometry's visual gives the shader."""

    material: Material               # the file's values; None fields fall back to defaults
    texture: Texture | None = None
    uvs: np.ndarray | None = None    # (N, 2) float32
    colors: np.ndarray | None = None  # (N, 3) linear, per vertex
    face_colors: np.ndarray | None = None  # (F, 3) linear, per face (the caller unshares)
    alphas: np.ndarray | None = None  # (N,) the vertex colours' alpha, 0..1, where not all 1
    texture_alpha: bool = False  # the texture's alpha multiplies the opacity (glTF blend, mask)


LookFactory = Callable[[np.ndarray | None], Look]


def plain_look() -> Look:
    """A file with no material: the defaults."""
    return Look(_resolved(Material(), False))


def vertex_color_look(rgb8: np.ndarray, alpha8: np.ndarray | None = None) -> Look:
    """(N, 3) uint8 sRGB vertex colours: decoded to linear, multiplying k_d = 1; with
    ``alpha8`` (N,) uint8, their alpha (kept where any is below 255)."""
    alphas = None
    if alpha8 is not None and np.any(np.asarray(alpha8) < 255):
        alphas = np.asarray(alpha8, dtype=np.float64) / 255.0
    return Look(_resolved(Material(), True), colors=srgb_to_linear(np.asarray(rgb8) / 255.0),
                alphas=alphas)


def _texture_file(model: Path, name: str, wrap: str, notes: list[str]) -> Texture | None:
    """The texture ``name`` beside ``model`` (never outside its folder), or None with a note."""
    from PIL import Image

    path = (model.parent / name).resolve()
    if path.is_relative_to(model.parent.resolve()) and path.is_file():
        try:
            with Image.open(path) as image:
                image.load()
                texture = _texture(image, model.name, [], wrap)
            if texture is not None:
                return texture
        except Exception:
            pass
    notes.append(missing_texture_note(model, name))
    return None


def mtl_look_factory(model: Path, mtl: dict[str, dict[str, Any]], name: str,
                     notes: list[str]) -> LookFactory:
    """How an OBJ group using material ``name`` looks, given its UVs (or None). A name its
    libraries do not define is a note (the group gets the default material)."""
    if mtl and name and name not in mtl:
        _note(notes, f"{model.name}: usemtl {name!r} is in no material library; the default "
                     "is used")
    entry = mtl.get(name, {})
    written = mtl_material(mtl, name)

    def look(uvs: np.ndarray | None) -> Look:
        if uvs is None or not entry.get("map"):
            return Look(_resolved(written, False))
        texture = _texture_file(model, entry["map"], entry.get("wrap", "repeat"), notes)
        if texture is None:
            return Look(_resolved(written, False))
        return Look(_resolved(written, True), texture, np.nan_to_num(uvs))

    return look


def _resolved(material: Material, textured: bool) -> Material:
    """Fill unset values: a texture or colours stand for k_d = 1, else the defaults."""
    if textured and material.diffuse is None:
        material = Material(diffuse=(1.0, 1.0, 1.0)).over(material)
    return material.over(DEFAULT_MATERIAL)


def from_visual(geometry: Any, path: Path, mtl: dict[str, dict[str, Any]],
                wraps: dict[str, tuple[str, str]], notes: list[str],
                missing: dict[str, dict[str, str]]) -> Look:
    """``missing``: ``missing_gltf_textures`` of the file."""
    visual = getattr(geometry, "visual", None)
    kind = getattr(visual, "kind", None)
    if kind == "texture":
        return _textured(geometry, visual, path, mtl, wraps, notes, missing)
    if kind == "vertex" and not _placeholder(visual.vertex_colors):  # type: ignore[union-attr]
        rgba = np.asarray(visual.vertex_colors)  # type: ignore[union-attr]
        return vertex_color_look(rgba[:, :3], rgba[:, 3] if rgba.shape[1] > 3 else None)
    if kind == "face" and not _placeholder(visual.face_colors):  # type: ignore[union-attr]
        colors = srgb_to_linear(np.asarray(visual.face_colors)[:, :3] / 255.0)  # type: ignore[union-attr]
        return Look(_resolved(_simple(None, mtl), True), face_colors=colors)
    material = getattr(visual, "material", None)
    if type(material).__name__ == "PBRMaterial":
        return Look(_resolved(_pbr(material, _note_missing(path, material, missing, notes)),
                              False))
    return Look(_resolved(_simple(material, mtl), False))


def _note_missing(path: Path, material: Any, missing: dict[str, dict[str, str]],
                  notes: list[str]) -> bool:
    """Note each of a glTF material's missing image files once; whether its metallic map
    is one of them."""
    mine = missing.get(str(getattr(material, "name", None) or ""), {})
    for role, image in mine.items():
        what = "base colour" if role == "base" else "metallic-roughness"
        where = (path.parent / image).resolve()
        why = "outside the model's folder" if not where.is_relative_to(
            path.parent.resolve()) else "unreadable" if where.is_file() else "not found"
        _note(notes, f"{path.name}: {what} texture {image!r} {why}; using "
                     + ("the base colour factor" if role == "base" else "metallic 0"))
    return "metallic" in mine


def _placeholder(colors: Any) -> bool:
    """Every colour trimesh's default grey (102, 102, 102, 255): what it fills in where a
    reader found no colour it could use (plane.xaml's gradient brush), not a colour."""
    rgba = np.asarray(colors)
    return bool(rgba.size) and bool(np.all(rgba == _TRIMESH_GREY))


#: trimesh.visual.DEFAULT_COLOR, written out: importing trimesh here would cost every start.
_TRIMESH_GREY = np.array([102, 102, 102, 255], dtype=np.uint8)


def _textured(geometry: Any, visual: Any, path: Path, mtl: dict[str, dict[str, Any]],
              wraps: dict[str, tuple[str, str]], notes: list[str],
              missing: dict[str, dict[str, str]]) -> Look:
    material = visual.material
    is_pbr = type(material).__name__ == "PBRMaterial"
    image = getattr(material, "baseColorTexture" if is_pbr else "image", None)
    uv = getattr(visual, "uv", None)
    name = getattr(material, "name", None) or ""
    texture = None
    if uv is not None and np.shape(uv) == (len(geometry.vertices), 2):
        texture = _texture(image, path.name, notes, wraps.get(name, ("repeat", "repeat")))
    phong = _pbr(material, _note_missing(path, material, missing, notes)) if is_pbr else \
        _simple(material, mtl)
    if texture is None:
        named = mtl.get(name, {}).get("map")
        if named:
            notes.append(missing_texture_note(path, named))
        return Look(_resolved(phong, False))
    uvs = np.nan_to_num(np.asarray(uv, dtype=np.float32))
    return Look(_resolved(phong, True), texture, uvs,
                texture_alpha=is_pbr and _uses_alpha(material))
