"""Fast readers for the common simple files: binary STL, binary little-endian PLY, plain OBJ.

They exist so that ``phongview render`` of such a file never imports trimesh (and with it
scipy: about half a second). Each reader handles only the plain form of its format and
returns None on anything else (an unusual property, a polygon PLY, an OBJ with vertex
colours, a negative index, any parse doubt), and trimesh then reads the file as usual.
The results equal trimesh's path: the same vertices, faces, normals and materials.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from phongview.io import materials
from phongview.io.surfaces import RawGeometry


@dataclass
class FastRead:
    """What a fast reader made of a file: its geometries and notes."""

    geometries: list[RawGeometry]
    notes: list[str] = field(default_factory=list)


class _NotFast(Exception):
    """This file is not of the plain form the fast reader handles."""


def read_fast(path: Path) -> FastRead | None:
    reader = _READERS.get(path.suffix.lower())
    if reader is None:
        return None
    try:
        return reader(path)
    except MemoryError:
        raise
    except Exception:  # any failure of the fast path: trimesh reads the file or reports it
        return None


# ---- STL ------------------------------------------------------------------------------------

_STL_FACE = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])


def _stl(path: Path) -> FastRead:
    data = path.read_bytes()
    if len(data) < 84:
        raise _NotFast
    count = int(np.frombuffer(data, "<u4", 1, 80)[0])
    if len(data) != 84 + 50 * count or count == 0:  # ASCII, or not plain binary
        raise _NotFast
    faces = np.frombuffer(data, _STL_FACE, count, 84)
    vertices = faces["corners"].reshape(-1, 3).astype(np.float64)
    indices = np.arange(3 * count, dtype=np.int64).reshape(-1, 3)
    return FastRead([RawGeometry(vertices, indices, None, materials.plain_look())])


# ---- PLY ------------------------------------------------------------------------------------

_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "<i2",
              "int16": "<i2", "ushort": "<u2", "uint16": "<u2", "int": "<i4", "int32": "<i4",
              "uint": "<u4", "uint32": "<u4", "float": "<f4", "float32": "<f4",
              "double": "<f8", "float64": "<f8"}


def _ply_header(data: bytes) -> tuple[list[tuple[str, int, list[list[str]]]], int]:
    end = data.find(b"end_header\n", 0, 1 << 16)
    if not data.startswith(b"ply\n") or end < 0:
        raise _NotFast
    lines = data[:end].decode("ascii").splitlines()[1:]
    if "format binary_little_endian 1.0" not in lines:
        raise _NotFast
    elements: list[tuple[str, int, list[list[str]]]] = []
    for line in lines:
        words = line.split()
        if words[:1] == ["element"]:
            elements.append((words[1], int(words[2]), []))
        elif words[:1] == ["property"] and elements:
            elements[-1][2].append(words[1:])
        elif words[:1] == ["comment"] and "texture" in line.lower():
            raise _NotFast  # a texture: trimesh's path finds and loads it
    return elements, end + len(b"end_header\n")


def _ply(path: Path) -> FastRead:
    data = path.read_bytes()
    elements, offset = _ply_header(data)
    if [e[0] for e in elements] != ["vertex", "face"]:
        raise _NotFast
    (_, n_vertices, vprops), (_, n_faces, fprops) = elements
    if any(p[0] == "list" for p in vprops) or len(fprops) != 1 or fprops[0][0] != "list":
        raise _NotFast
    vertex_dtype = np.dtype([(p[1], _PLY_TYPES[p[0]]) for p in vprops])
    _, count_type, index_type, _name = fprops[0]
    face_dtype = np.dtype([("n", _PLY_TYPES[count_type]), ("i", _PLY_TYPES[index_type], 3)])
    if offset + n_vertices * vertex_dtype.itemsize + n_faces * face_dtype.itemsize != len(data):
        raise _NotFast  # polygons, or trailing data: not the plain triangle form
    vertex = np.frombuffer(data, vertex_dtype, n_vertices, offset)
    face = np.frombuffer(data, face_dtype, n_faces, offset + n_vertices * vertex_dtype.itemsize)
    if n_faces == 0 or np.any(face["n"] != 3):
        raise _NotFast
    names = vertex_dtype.names or ()
    xyz = np.stack([vertex[k] for k in "xyz"], axis=1).astype(np.float64)
    normals = (np.stack([vertex[k] for k in ("nx", "ny", "nz")], axis=1).astype(np.float64)
               if {"nx", "ny", "nz"} <= set(names) else None)
    look = materials.plain_look()
    if {"red", "green", "blue"} <= set(names):
        if vertex_dtype["red"] != np.uint8:
            raise _NotFast
        alpha = vertex["alpha"] if "alpha" in names and vertex_dtype["alpha"] == np.uint8 \
            else None  # the vertex colours' alpha: an opacity (io.materials)
        look = materials.vertex_color_look(np.stack([vertex[k] for k in ("red", "green", "blue")],
                                                    axis=1), alpha)
    return FastRead([RawGeometry(xyz, face["i"].astype(np.int64), normals, look)])


# ---- OBJ ------------------------------------------------------------------------------------

_OBJ_IGNORED = {"o", "g", "s"}


@dataclass
class _ObjText:
    """An OBJ's lines by kind, before any number is parsed."""

    v: list[str] = field(default_factory=list)
    vt: list[str] = field(default_factory=list)
    vn: list[str] = field(default_factory=list)
    faces: dict[str, list[str]] = field(default_factory=dict)  # corner text, by material
    mtllibs: list[str] = field(default_factory=list)


def _obj_lines(text: str) -> _ObjText:
    out = _ObjText()
    current = out.faces.setdefault("", [])
    targets = {"v": out.v, "vt": out.vt, "vn": out.vn}
    comments = "#" in text
    for raw in text.splitlines():
        if comments:
            raw = raw.split("#", 1)[0]
        key, space, rest = raw.partition(" ")  # the usual "key rest" without a list
        if not space or not key:  # tabs, leading blanks, a bare key: split it fully
            parts = raw.split(None, 1)
            if not parts:
                continue
            key, rest = parts[0], (parts[1] if len(parts) > 1 else "")
        if key in targets:
            targets[key].append(rest)
        elif key == "f":
            current.append(rest)
        elif key == "usemtl":
            current = out.faces.setdefault(rest.strip(), [])
        elif key == "mtllib":
            out.mtllibs.append(rest.strip())
        elif key not in _OBJ_IGNORED:
            raise _NotFast  # lines, points, curves, free-form: trimesh's path
    return out


def _floats(lines: list[str], width: int) -> np.ndarray:
    values = _numbers(" ".join(lines), np.float64) if lines else np.zeros(0)
    if values.size != width * len(lines):
        raise _NotFast  # e.g. "v x y z r g b" vertex colours, or "vt u v w"
    return values.reshape(-1, width)


_DIGITS = str.maketrans("", "", "0123456789")


#: What plain decimal numbers are written with (no nan or inf: trimesh's path takes those).
_NUMERIC = str.maketrans("", "", "0123456789+-.eE \t\n")


def _numbers(text: str, dtype: type) -> np.ndarray:
    """The whitespace-separated numbers of ``text``, parsed in C (a sixth of the time of
    ``np.array(text.split())``). Text with anything else in it is not read here (numpy
    would only warn and stop early), and trimesh reads the file."""
    if text.translate(_NUMERIC):
        raise _NotFast
    return np.fromstring(text, dtype=dtype, sep=" ")


def _uniform_triangles(faces: list[str]) -> np.ndarray | None:
    """The vectorised common case: every face a triangle of three single-spaced corners in
    one form (a, a/b, a//c or a/b/c), checked on the joined text in one pass: with the
    digits taken out, each face leaves only its slashes and two spaces (mixed forms could
    match a total count while the tokens differ; a sign fails too). None otherwise."""
    if not faces:
        return None
    slashes = faces[0].split(None, 1)[0].count("/")
    text = "\n".join(faces)
    one = "/" * slashes
    if slashes > 2 or text.translate(_DIGITS) != "\n".join([f"{one} {one} {one}"] * len(faces)):
        return None
    values = _numbers(text.replace("\n", " ").replace("//", "/0/").replace("/", " "), np.int64)
    table = values.reshape(len(faces) * 3, slashes + 1)
    return np.pad(table, ((0, 0), (0, 2 - slashes)))


def _corners(faces: list[str]) -> np.ndarray:
    """(K, 3) 1-based (v, vt, vn) per triangle corner, fan-triangulated; 0 where absent."""
    fast = _uniform_triangles(faces)
    if fast is not None:
        if fast.size == 0 or fast.min() < 0:
            raise _NotFast
        return fast
    rows: list[list[str]] = []
    for face in (line.split() for line in faces):
        if len(face) < 3:
            raise _NotFast
        ids = [(tok.split("/") + ["", ""])[:3] for tok in face]
        for i in range(1, len(ids) - 1):
            rows.extend((ids[0], ids[i], ids[i + 1]))
    table = np.array([[int(x) if x else 0 for x in row] for row in rows], dtype=np.int64)
    if table.size == 0 or table.min() < 0:
        raise _NotFast  # negative (relative) indices: trimesh's path
    return table.reshape(-1, 3)


def _unique_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(rows, axis=0, return_inverse=True)`` for non-negative (K, 3) int64 rows:
    one int64 key a row, which sorts as the rows sort, and a 1-D unique (a fifth of the
    time: axis=0 sorts the rows as opaque records)."""
    bounds = [int(b) for b in rows.max(axis=0) + 1]
    if bounds[0] * bounds[1] * bounds[2] >= 1 << 62:  # keys would overflow
        return np.unique(rows, axis=0, return_inverse=True)
    keys = (rows[:, 0] * bounds[1] + rows[:, 1]) * bounds[2] + rows[:, 2]
    unique_keys, inverse = np.unique(keys, return_inverse=True)
    first = np.empty(len(unique_keys), dtype=np.int64)
    first[inverse] = np.arange(len(rows))  # a row of each key
    return rows[first], inverse


def _obj_geometry(corners: np.ndarray, v: np.ndarray, vt: np.ndarray, vn: np.ndarray,
                  look_for: materials.LookFactory) -> RawGeometry:
    """One vertex per distinct (v, vt, vn) corner, as trimesh splits them."""
    has_vt, has_vn = bool(np.all(corners[:, 1] > 0)), bool(np.all(corners[:, 2] > 0))
    key = corners * np.array([1, int(has_vt), int(has_vn)])
    unique, inverse = _unique_rows(key)
    if unique[:, 0].max() > len(v) or (has_vt and unique[:, 1].max() > len(vt)) or (
            has_vn and unique[:, 2].max() > len(vn)) or unique[:, 0].min() < 1:
        raise _NotFast  # out of range: trimesh's path reports it
    vertices = v[unique[:, 0] - 1]
    uvs = vt[unique[:, 1] - 1, :2].astype(np.float32) if has_vt else None
    normals = vn[unique[:, 2] - 1] if has_vn else None
    faces = inverse.reshape(-1, 3).astype(np.int64)
    return RawGeometry(vertices, faces, normals, look_for(uvs))


def _obj(path: Path) -> FastRead:
    text = path.read_bytes().decode("utf-8")
    parsed = _obj_lines(text)
    v = _floats(parsed.v, 3)
    vt = _floats([" ".join(line.split()[:2]) for line in parsed.vt], 2)
    vn = _floats(parsed.vn, 3)
    read = FastRead([])
    mtl = materials.read_mtl_libraries(path, parsed.mtllibs, read.notes)  # read once
    for name, faces in parsed.faces.items():
        if faces:
            look_for = materials.mtl_look_factory(path, mtl, name, read.notes)
            read.geometries.append(_obj_geometry(_corners(faces), v, vt, vn, look_for))
    if not read.geometries:
        raise _NotFast
    return read


_READERS = {".stl": _stl, ".ply": _ply, ".obj": _obj}
