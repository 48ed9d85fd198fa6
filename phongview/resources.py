"""Where the GLSL and the bundled assets are, from a wheel or from a source checkout."""

from __future__ import annotations

from pathlib import Path

_HERE = Path(__file__).resolve().parent


def _find(name: str) -> Path:
    # A wheel carries them inside the package; a checkout (or editable install) beside it.
    for candidate in (_HERE / name, _HERE.parent / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"phongview is installed without its {name}/ folder")


def shader_dir() -> Path:
    return _find("shaders")


def asset_dir() -> Path:
    return _find("assets")


def default_scene_path() -> Path:
    return asset_dir() / "default.toml"
