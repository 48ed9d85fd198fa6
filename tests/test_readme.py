"""The README and docs/ as a user meets them: every phongview command shown parses (with
``--help`` after it, so a flag or value that no longer exists fails), every Python and TOML
block is valid, every file a command names that ships with the repository exists, and every
relative link resolves, anchors included."""

from __future__ import annotations

import re
import shlex
import tomllib
from pathlib import Path

import pytest

from phongview.cli.main import main
from phongview.scene.file import parse_scene

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)
INLINE = re.compile(r"`(phongview [^`]+)`")


def _blocks(path: Path, language: str) -> list[str]:
    return [body for lang, body in FENCE.findall(path.read_text()) if lang == language]


def _commands(path: Path) -> list[str]:
    """Each phongview command in a fenced sh block (chains split at &&) and in a table's
    inline code, without comments and shell redirections."""
    out = []
    for block in _blocks(path, "sh"):
        for line in block.splitlines():
            for part in line.split("&&"):
                part = part.split("  #")[0].strip()
                part = re.sub(r"^(\S*/)?(bin/)?phongview ", "phongview ", part)
                if part.startswith("phongview "):
                    out.append(part)
    for line in path.read_text().splitlines():  # the tables' commands, one a cell
        if line.startswith("|"):
            out += [m.strip() for m in INLINE.findall(line)]
    return out


def _argv(command: str) -> list[str]:
    words = shlex.split(command)[1:]
    for stop in (">", "|", "2>"):
        if stop in words:
            words = words[:words.index(stop)]
    return words


COMMANDS = sorted({c for doc in (README, *DOCS) for c in _commands(doc)})


def test_the_readme_starts_with_the_two_commands_and_stays_short():
    text = README.read_text()
    first = _blocks(README, "sh")[:2]
    assert "phongview render" in first[0] and "pytest" in first[1]
    assert len(text.splitlines()) < 300
    assert not re.search(r"\b20\d\d-\d\d-\d\d\b", text)  # no dates


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_shown_parses(command, capsys):
    argv = _argv(command)
    with pytest.raises(SystemExit) as done:
        main([*argv, "--help"])
    assert done.value.code == 0, capsys.readouterr().err
    for word in argv:  # the repository's own files that a command names exist
        if re.match(r"^(assets|examples|tests|tools)/", word):
            assert (ROOT / word).exists(), word


def test_commands_were_found():
    assert len(COMMANDS) >= 20
    assert any("--edges" in c for c in COMMANDS) and any("--clip" in c for c in COMMANDS)


@pytest.mark.parametrize("doc", [README, *DOCS], ids=lambda p: p.name)
def test_python_and_toml_blocks_are_valid(doc, tmp_path):
    for block in _blocks(doc, "python"):
        compile(block, str(doc), "exec")
    for block in _blocks(doc, "toml"):
        parse_scene(tomllib.loads(block), tmp_path)  # keys and values, as a file's


def _anchors(path: Path) -> set[str]:
    """GitHub's heading anchors: lower case, punctuation dropped, spaces as hyphens."""
    out = set()
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            title = line.lstrip("#").strip().lower()
            out.add(re.sub(r"\s", "-", re.sub(r"[^\w\s-]", "", title)))
    return out


@pytest.mark.parametrize("doc", [README, *DOCS], ids=lambda p: p.name)
def test_relative_links_resolve(doc):
    text = FENCE.sub("", doc.read_text())
    links = re.findall(r"\]\(([^)\s]+)\)", text)
    assert links or doc != README
    for link in links:
        if re.match(r"^[a-z]+://", link):
            continue
        target, _, anchor = link.partition("#")
        path = (doc.parent / target).resolve() if target else doc
        assert path.exists(), f"{doc.name}: {link}"
        if anchor:
            assert anchor in _anchors(path), f"{doc.name}: {link}"
