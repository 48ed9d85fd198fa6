"""Scenes as plain, validated data: materials, lights, camera, render settings, the TOML
file. Importing it pulls in no GL and no trimesh."""

from __future__ import annotations

from phongview.scene.data import (
    COLOR_SPACES,
    DEFAULT_MATERIAL,
    LIGHT_TYPES,
    NORMALS_MODES,
    SHADING_MODES,
    UP_AXIS_NAMES,
    VIEW_NAMES,
    Aids,
    AmbientLight,
    Camera,
    DirectionalLight,
    Framing,
    Light,
    Material,
    MeshSource,
    PointLight,
    RenderSettings,
    Scene,
)
from phongview.scene.file import default_scene, load_scene, parse_scene, scene_to_toml

__all__ = [
    "COLOR_SPACES", "DEFAULT_MATERIAL", "LIGHT_TYPES", "NORMALS_MODES", "SHADING_MODES",
    "UP_AXIS_NAMES", "VIEW_NAMES", "Aids", "AmbientLight", "Camera", "DirectionalLight", "Framing",
    "Light", "Material", "MeshSource", "PointLight", "RenderSettings", "Scene", "default_scene",
    "load_scene", "parse_scene", "scene_to_toml",
]
