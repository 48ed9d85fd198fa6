"""GLSL sources from ``shaders/``, specialised by ``#define``s injected after ``#version``.

``#include "file"`` lines are expanded once per file (the included file carries its own
include guard too). No string replacement touches the shader code itself.
"""

from __future__ import annotations

import functools
import re

from phongview.resources import shader_dir

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.MULTILINE)


@functools.cache
def _read(name: str) -> str:
    return (shader_dir() / name).read_text("utf-8")


def _expand(source: str, seen: set[str]) -> str:
    def include(match: re.Match[str]) -> str:
        name = match.group(1)
        if name in seen:
            return ""
        seen.add(name)
        return _expand(_read(name), seen) + "\n"

    return _INCLUDE.sub(include, source)


def shader_source(name: str, defines: dict[str, int] | None = None) -> str:
    """The source of ``shaders/name`` with ``defines`` placed right after its #version line."""
    source = _expand(_read(name), set())
    version, _, body = source.partition("\n")
    if not version.startswith("#version"):
        raise ValueError(f"shaders/{name} must start with #version")
    lines = [f"#define {k} {v}" for k, v in sorted((defines or {}).items())]
    return "\n".join([version, *lines, "#line 2", body])
