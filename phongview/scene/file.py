"""Scene files in TOML: read with tomllib, validated into ``phongview.scene`` objects, and
turned back into text (tomli-w) in the same contract. Writing the file is io's
(``phongview.io.output.save_scene``, atomic)."""

from __future__ import annotations

import dataclasses
import os
import tomllib
from pathlib import Path
from typing import Any

from phongview.errors import SceneError
from phongview.scene.data import (
    AIDS_KEYS,
    CAMERA_RIG,
    LIGHT_KEYS,
    MATERIAL_KEYS,
    MESH_AMBIENT,
    MESH_RENDER,
    Aids,
    AmbientLight,
    Camera,
    Framing,
    Material,
    MeshSource,
    RenderSettings,
    Scene,
    as_bool,
    check_keys,
    light_from_table,
    material_preset,
)

# table -> (constructor, keys it accepts)
_TABLES: dict[str, tuple[type, tuple[str, ...]]] = {
    "mesh": (MeshSource, ("path", "normals", "crease_angle")),
    "material": (Material, MATERIAL_KEYS),
    "ambient": (AmbientLight, ("color",)),
    "camera": (Camera, ("position", "target", "up", "fov_y")),
    "framing": (Framing, ("view", "up")),
    "render": (RenderSettings, ("width", "height", "msaa", "background", "color_space",
                                "two_sided", "shading", "transparent", "show", "point_size",
                                "line_width", "transparency", "max_layers", "samples")),
    "aids": (Aids, AIDS_KEYS),
}
#: ``light_rig = true`` adds the camera rig to the [[light]] tables; ``false`` (or
#: ``light = []``) leaves a scene without [[light]] unlit but for the ambient term. A scene
#: with neither gets the rig.
_TOP_KEYS = (*_TABLES, "light", "light_rig")
_REQUIRED = {"mesh": ("path",)}
#: Extensions of mesh files (what a scene file is not), for a clear message on a mix-up.
MESH_SUFFIXES = frozenset({".obj", ".stl", ".ply", ".off", ".glb", ".gltf", ".dae", ".zae",
                           ".3mf", ".3dxml", ".xaml", ".xyz", ".bz2", ".gz", ".zip"})
#: Compressed single files (rock.obj.bz2), and archives' outer layer (scene.tar.gz).
COMPRESSED = frozenset({".gz", ".bz2"})


def _table(name: str, value: Any) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise SceneError(f"{name}: expected a table, got {value!r}")
    return value


def parse_scene(data: dict[str, Any], base_dir: Path) -> Scene:
    """Validate a parsed TOML document into a ``Scene``; relative paths are against base_dir."""
    check_keys("", data, _TOP_KEYS)
    parts: dict[str, Any] = {}
    if isinstance(data.get("material"), str):  # material = "gold": a preset's name
        data = {**data, "material": {"preset": data["material"]}}
    for name, (cls, keys) in _TABLES.items():
        if name in data:
            table = _table(name, data[name])
            if name == "material" and "preset" in table:  # a preset, the keys beside it over
                check_keys(name, table, (*keys, "preset"))
                parts[name] = material_preset(table["preset"], "material.preset", **{
                    k: v for k, v in table.items() if k != "preset"})
                continue
            check_keys(name, table, keys)
            for key in _REQUIRED.get(name, ()):
                if key not in table:
                    raise SceneError(f"{name}.{key}: missing (required in [{name}])")
            parts[name] = cls(**table)
    # What the file leaves out is what a mesh given alone gets (``Scene.from_mesh``): a scene
    # file that states only a mesh gives ``phongview render MESH``'s pixels.
    if "render" not in parts:
        parts["render"] = RenderSettings(**MESH_RENDER)
    elif "background" not in data["render"]:
        parts["render"] = dataclasses.replace(parts["render"],
                                              background=MESH_RENDER["background"])
    if "ambient" not in parts:
        parts["ambient"] = AmbientLight(MESH_AMBIENT)
    if "mesh" in parts:
        mesh: MeshSource = parts["mesh"]
        path = Path(os.path.normpath(base_dir / mesh.path))
        parts["mesh"] = MeshSource(path, mesh.normals, mesh.crease_angle)
    listed = data.get("light", [])
    if not isinstance(listed, list):
        raise SceneError(f"light: expected an array of tables ([[light]]), got {listed!r}")
    lights = tuple(light_from_table(f"light[{i}]", t) for i, t in enumerate(listed))
    rig = as_bool("light_rig", data["light_rig"]) if "light_rig" in data else "light" not in data
    parts["lights"] = lights + CAMERA_RIG if rig else lights
    return Scene(**parts)


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read and validate a scene file. Raises SceneError (one line) on any problem."""
    path = Path(path)
    if path.is_dir():
        raise SceneError(f"scene file is a directory: {path}")
    if path.suffix.lower() in MESH_SUFFIXES and path.is_file():
        raise SceneError(f"{path.name} looks like a mesh, not a scene file (TOML): give it as "
                         "the MESH argument, without --scene")
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise SceneError(f"scene file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"cannot read scene file {path}: {exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"invalid TOML in {path}: {exc}") from None
    return parse_scene(data, path.parent.resolve())


# ---- writing -------------------------------------------------------------------------------

def _fields(obj: Any, keys: tuple[str, ...]) -> dict[str, Any]:
    """The set fields of ``obj`` as TOML values (tuples as arrays, paths as text)."""
    out = {}
    for key in keys:
        value = getattr(obj, key, None)
        if value is not None:
            out[key] = list(value) if isinstance(value, tuple) else value
    return out


def scene_to_toml(scene: Scene, base_dir: Path) -> str:
    """The scene-file text for ``scene`` (written by tomli-w, so any mesh path, newlines and
    control characters included, reads back as it was); the mesh path is relative to
    ``base_dir``."""
    import tomli_w

    document: dict[str, Any] = {}
    if scene.mesh is not None:
        mesh = _fields(scene.mesh, _TABLES["mesh"][1])
        mesh["path"] = Path(os.path.relpath(Path(scene.mesh.path).resolve(),
                                            base_dir.resolve())).as_posix()
        document["mesh"] = mesh
    for name in ("material", "ambient", "camera", "render", "framing"):  # (aids: below)
        value = getattr(scene, name)
        if value is not None:
            document[name] = _fields(value, _TABLES[name][1])
    aids = _fields(scene.aids, AIDS_KEYS)
    document["aids"] = {k: v for k, v in aids.items() if v != _fields(Aids(), AIDS_KEYS).get(k)}
    if not document["aids"]:  # all off: files stay as they were
        del document["aids"]
    for key, default in (("show", "total"), ("point_size", 0.0), ("line_width", 1.0),
                         ("transparency", "exact"), ("max_layers", 8), ("samples", 1)):
        if document["render"].get(key) == default:  # the default: files stay as they were
            del document["render"][key]
    # Always written, [] included: a file without [[light]] means the camera rig.
    document["light"] = [_fields(light, LIGHT_KEYS[light.type][1]) for light in scene.lights]
    return tomli_w.dumps(document)


def default_scene(mesh: Any = None) -> Scene:
    """What ``phongview render`` draws: the bundled scene (Spot the cow) or, with ``mesh``
    (a path or an in-memory mesh, as ``Scene.from_mesh`` takes), that mesh with its own
    material and normals, the camera rig and an automatic camera."""
    from phongview.resources import default_scene_path

    return load_scene(default_scene_path()) if mesh is None else Scene.from_mesh(mesh)


def as_scene(obj: Any, **settings: Any) -> Scene:
    """A ``Scene`` for ``obj``: a ``Scene``, a scene file (.toml), a mesh file or an
    in-memory mesh (``Scene.from_mesh``), with ``settings`` applied (``Scene.with_settings``)."""
    if isinstance(obj, Scene):
        return obj.with_settings(**settings)
    if isinstance(obj, (str, os.PathLike)) and Path(obj).suffix.lower() == ".toml":
        return load_scene(obj).with_settings(**settings)
    return Scene.from_mesh(obj, **settings)
