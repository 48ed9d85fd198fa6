"""The one bounded unpacker: every container a mesh may come in (gz, bz2, tar, zip, 3mf,
zae, and containers inside them) is counted against one limit while it streams, before
trimesh sees it; a bomb is one line and leaves nothing behind."""

from __future__ import annotations

import bz2
import io
import tarfile
import zipfile
from pathlib import Path

import pytest

import phongview
from phongview.errors import MeshError
from phongview.io import loading

MODELS = Path(__file__).parent / "models"
LIMIT = 2 << 20  # the limit these tests set: 2 MiB
#: An OBJ of 3 MiB (a comment, then a triangle): over the limit, about 3 KB once deflated.
BIG_OBJ = b"#" * (3 << 20) + b"\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def _zipped(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return buffer.getvalue()


def _tarred(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w:gz") as archive:
        for name, data in members.items():
            info = tarfile.TarInfo(name)
            info.size = len(data)
            archive.addfile(info, io.BytesIO(data))
    return buffer.getvalue()


BOMBS = {
    "bomb.zip": lambda: _zipped({"a.obj": BIG_OBJ}),
    # a 3MF is a ZIP: its model part padded past the limit
    "bomb.3mf": lambda: _zipped({"[Content_Types].xml": b"<Types/>",
                                 "3D/3dmodel.model": b"<model>" + b" " * (3 << 20)}),
    "bomb.zae": lambda: _zipped({"manifest.xml": b"<dae_root>a.dae</dae_root>",
                                 "a.dae": b"<COLLADA>" + b" " * (3 << 20)}),
    "bomb.tar.gz": lambda: _tarred({"a.obj": BIG_OBJ}),
    # one that is small on its own: a 3MF of 1.5 MiB inside a ZIP with 1.5 MiB more
    "nested.zip": lambda: _zipped({"inner.3mf": _zipped({"3D/3dmodel.model": b" " * (
        3 << 19)}), "b.obj": b"#" * (3 << 19)}),
    "rock.obj.bz2": lambda: bz2.compress(BIG_OBJ),
}


@pytest.fixture
def small_limit(monkeypatch):
    monkeypatch.setattr(loading, "MAX_FILE_BYTES", LIMIT)


@pytest.mark.parametrize("name", sorted(BOMBS))
def test_a_bomb_is_refused_while_it_unpacks(tmp_path, small_limit, name):
    path = tmp_path / name
    path.write_bytes(BOMBS[name]())
    assert path.stat().st_size < 40_000  # a few KB on disk
    with pytest.raises(MeshError, match=rf"^{name.replace('.', '[.]')} unpacks to over 2 MiB, "
                                        "the limit$"):
        loading.load_mesh(phongview.MeshSource(path))


@pytest.mark.parametrize("name", ["bomb.zip", "bomb.3mf", "bomb.zae"])
def test_a_bomb_is_one_line_from_the_cli_and_leaves_nothing(tmp_path, small_limit, capsys,
                                                            name):
    from phongview.cli.main import main

    path = tmp_path / name
    path.write_bytes(BOMBS[name]())
    assert main(["render", str(path), "-o", str(tmp_path / "out.png"), "--size", "32x24"]) == 1
    err = capsys.readouterr().err
    assert err == f"phongview: error: {name} unpacks to over 2 MiB, the limit\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]  # no image, no temporary


def test_an_archive_under_the_limit_loads(tmp_path, small_limit):
    """The same OBJ, small, in a ZIP and in a tar: read as it is read bare."""
    data = (MODELS / "featuretype.STL").read_bytes()
    bare = loading.load_mesh(phongview.MeshSource(MODELS / "featuretype.STL"))
    for name, packed in (("a.zip", _zipped({"featuretype.STL": data})),
                         ("a.tar.gz", _tarred({"featuretype.STL": data}))):
        (tmp_path / name).write_bytes(packed)
        mesh = loading.load_mesh(phongview.MeshSource(tmp_path / name))
        assert mesh.triangle_count == bare.triangle_count, name


def test_a_corrupt_archive_is_one_line(tmp_path):
    path = tmp_path / "cut.zip"
    path.write_bytes(_zipped({"a.obj": BIG_OBJ})[:-200])  # its central directory cut off
    with pytest.raises(MeshError, match=r"^cannot unpack cut.zip: "):
        loading.load_mesh(phongview.MeshSource(path))


def test_the_limit_counts_what_is_unpacked_not_what_the_archive_says(tmp_path):
    """A member whose header understates its size is still counted by what it unpacks to."""
    from phongview.io.unpack import check_unpacked_size

    path = tmp_path / "liar.zip"
    data = bytearray(_zipped({"a.obj": BIG_OBJ}))
    central = data.rfind(b"PK\x01\x02")  # the central directory's entry: its size field
    data[central + 24:central + 28] = (1000).to_bytes(4, "little")
    path.write_bytes(bytes(data))
    with pytest.raises(MeshError, match="liar.zip"):  # over the limit, or a bad CRC: refused
        check_unpacked_size(path, LIMIT)
