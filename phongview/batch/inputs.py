"""A batch's items: from mesh files, folders (searched recursively) and manifests (``.txt``,
``.jsonl``), each with an id that is its folder under OUT_DIR."""

from __future__ import annotations

import json
import posixpath
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path, PurePosixPath
from typing import Any

from phongview.errors import PhongviewError, SceneError, first_line
from phongview.io.loading import mesh_files_in
from phongview.scene.data import check_keys

INDEX_NAME = "index.jsonl"  # the report, at the top of OUT_DIR: no item's id


@dataclass(frozen=True)
class Item:
    id: str
    path: Path
    scene: dict[str, Any] = field(default_factory=dict)  # per-item scene-file overrides


def collect(inputs: Sequence[str]) -> list[Item]:
    """Items from mesh files, folders (searched recursively for mesh files) and manifests
    (``.txt``: a path a line; ``.jsonl``: ``{"path", "id", "scene"}`` a line), paths
    relative to the manifest. One line for a missing input or a bad manifest line."""
    items: list[Item] = []
    for text in inputs:
        path = Path(text)
        if path.is_dir():
            items += [Item(p.relative_to(path).as_posix(), p) for p in mesh_files_in(path)]
        elif path.suffix.lower() in (".txt", ".jsonl"):
            items += list(_manifest(path))
        elif path.is_file():
            items.append(Item(path.name, path))
        elif path.exists():
            raise PhongviewError(f"batch input is not a regular file (a device or a pipe): "
                                 f"{path}")
        else:
            raise PhongviewError(f"batch input not found: {path}")
    _check_ids(items)
    return items


def _check_ids(items: list[Item]) -> None:
    """Each item needs a folder of its own: no two ids alike, and none inside another's
    folder (``x`` and ``x/front.png`` would write into each other)."""
    seen: dict[str, Item] = {}
    for item in items:
        if (first := seen.setdefault(item.id, item)) is not item:
            inputs_of = "" if first.path == item.path else f" ({first.path} and {item.path})"
            raise PhongviewError(f"two items have the id {item.id!r}{inputs_of}: each needs "
                                 "its own (a manifest's \"id\" sets it)")
    for item in items:
        for folder in PurePosixPath(item.id).parents:
            if str(folder) in seen:
                raise PhongviewError(f"the id {item.id!r} lies inside the folder of the item "
                                     f"{str(folder)!r}: give ids that do not nest")


def _manifest(path: Path) -> Iterator[Item]:
    try:
        lines = path.read_text("utf-8").splitlines()
    except OSError as exc:
        raise PhongviewError(f"cannot read manifest {path}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise PhongviewError(f"manifest {path.name} is not UTF-8 text (byte {exc.start})") \
            from None
    for number, line in enumerate(lines, 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if path.suffix.lower() == ".txt":
            yield Item(_default_id(line.strip()), path.parent / line.strip())
            continue
        where = f"{path.name}:{number}"
        try:
            record = json.loads(line)
        except (ValueError, RecursionError) as exc:
            message = "too deeply nested" if isinstance(exc, RecursionError) else \
                exc.msg if isinstance(exc, json.JSONDecodeError) else first_line(exc)
            raise PhongviewError(f"{where}: not valid JSON ({message})") from None
        if isinstance(record, dict):  # a mistyped "pth" is named before "path" is missed
            try:
                check_keys("", record, ("path", "id", "scene"))
            except SceneError as exc:
                raise PhongviewError(f"{where}: {exc}") from None
        try:
            mesh = path.parent / record["path"]
            item = Item(_default_id(str(record["path"])), mesh, record.get("scene", {}))
        except (ValueError, KeyError, TypeError, RecursionError):
            raise PhongviewError(f'{where}: expected a JSON object with a "path"') from None
        if not isinstance(item.scene, dict):
            raise PhongviewError(f'{where}: "scene" must be an object (scene-file keys)')
        if isinstance(item.scene.get("mesh"), dict) and "path" in item.scene["mesh"]:
            raise PhongviewError(f'{where}: the item\'s mesh is its "path"; a [mesh] override '
                                 "sets normals and crease_angle only")
        if "\0" in str(record["path"]) + str(record.get("id", "")):
            raise PhongviewError(f"{where}: a path or id holds a NUL character")
        if "id" in record:
            item = replace(item, id=_given_id(record["id"], f"{path.name}:{number}"))
        yield item


def _default_id(path: str) -> str:
    """The id of a manifest path: the path itself, normalised and kept inside OUT_DIR (an
    absolute path loses its root, leading ``..`` parts are dropped: /data/a.obj is
    data/a.obj, ../b.obj is b.obj, x/../m.obj is m.obj)."""
    parts = [p for p in PurePosixPath(posixpath.normpath(path)).parts if p not in ("/", "..")]
    if not parts:
        raise PhongviewError(f"the manifest path {path!r} names no file")
    return "/".join(parts)


def _given_id(value: object, where: str) -> str:
    """A manifest's own id, a folder under OUT_DIR: relative, without ``..`` or ``.``."""
    parts = PurePosixPath(str(value)).parts
    if not parts or PurePosixPath(str(value)).is_absolute() or any(
            p in ("..", ".") for p in parts) or parts[0] == INDEX_NAME:
        raise PhongviewError(f"{where}: the id {value!r} must be a relative path inside the "
                             f"output folder (not absolute, no '..', not {INDEX_NAME})")
    return "/".join(parts)
