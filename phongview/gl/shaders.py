"""GLSL sources from ``shaders/``, specialised by ``#define``s injected after ``#version``.

``#include "file"`` lines are expanded once per file (the included file carries its own
include guard too). Each inlined file is wrapped in ``#line`` directives: the shader's own
lines keep their numbers, and the k-th included file's line L is numbered k * LINE_BAND + L
(source string k too). The band is what names the file: Mesa reports every line as source 0
whatever ``#line`` says (measured with Mesa's llvmpipe), so only the line number reaches the
message. ``name_sources`` rewrites a compiler message as ``file:line``. No string
replacement touches the shader code itself.
"""

from __future__ import annotations

import functools
import re

from phongview.resources import shader_dir

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$')
_SOURCE_REF = re.compile(r"\b(\d+):(\d+)\b")
LINE_BAND = 10_000  # line numbers per included file; every shader file is far shorter


@functools.cache
def _read(name: str) -> str:
    return (shader_dir() / name).read_text("utf-8")


def _expand(name: str, files: list[str], first_line: int = 1) -> list[str]:
    """The lines of ``name`` from ``first_line`` on, includes inlined; ``files`` collects the
    inlined names, whose positions are their source string numbers."""
    number = files.index(name)
    if len(_read(name).splitlines()) >= LINE_BAND:
        raise ValueError(f"shaders/{name} has more than {LINE_BAND} lines")
    out = []
    for line_no, line in enumerate(_read(name).splitlines()[first_line - 1:], first_line):
        match = _INCLUDE.match(line)
        if match is None:
            out.append(line)
            continue
        included = match.group(1)
        if included in files:
            out.append("")  # inlined already: keeps the line count
            continue
        files.append(included)
        k = files.index(included)
        out += [f"#line {k * LINE_BAND + 1} {k}", *_expand(included, files),
                f"#line {number * LINE_BAND + line_no + 1} {number}"]
    return out


def source_files(name: str) -> list[str]:
    """The files of ``shaders/name`` by source string number (0: the file itself)."""
    files = [name]
    _expand(name, files)
    return files


def shader_source(name: str, defines: dict[str, int] | None = None) -> str:
    """The source of ``shaders/name`` with ``defines`` placed right after its #version line."""
    version = _read(name).partition("\n")[0]
    if not version.startswith("#version"):
        raise ValueError(f"shaders/{name} must start with #version")
    lines = [f"#define {k} {v}" for k, v in sorted((defines or {}).items())]
    return "\n".join([version, *lines, "#line 2 0", *_expand(name, [name], first_line=2)])


def name_sources(message: str, name: str) -> str:
    """A compiler message with each ``N:L`` source reference as ``file:line``."""
    files = source_files(name)

    def named(match: re.Match[str]) -> str:
        number, line = divmod(int(match.group(2)), LINE_BAND)
        return f"{files[number]}:{line}" if number < len(files) else match.group(0)

    return _SOURCE_REF.sub(named, message)
