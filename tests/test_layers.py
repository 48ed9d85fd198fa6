"""The house layout, enforced: the layer contract (import-linter), no import cycles (lazy imports
included), and hoisting every function-level import to module level breaks no import."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "phongview"

grimp = pytest.importorskip("grimp", reason="import-linter is not installed (.[test])")


def _tool(name: str) -> str:
    local = Path(sys.executable).parent / name
    return str(local) if local.exists() else (shutil.which(name) or name)


def test_layer_contract_is_kept():
    proc = subprocess.run([_tool("lint-imports"), "--no-cache"], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "1 kept, 0 broken" in proc.stdout


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = 0
    for root in sorted(edges):
        if root in index:
            continue
        work = [(root, iter(sorted(edges[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(edges.get(child, ())))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def _graph() -> dict[str, set[str]]:
    graph = grimp.build_graph("phongview", cache_dir=None)  # every import, lazy ones included
    return {m: set(graph.find_modules_directly_imported_by(m)) for m in graph.modules}


def test_no_import_cycles():
    assert _cycles(_graph()) == []


def test_the_cycle_check_finds_a_cycle():
    edges = _graph()
    edges["phongview.geometry.topology"].add("phongview.geometry.mesh")  # mesh -> topology
    assert ["phongview.geometry.mesh", "phongview.geometry.topology"] in _cycles(edges)


def _lazy_imports(tree: ast.Module) -> list[ast.stmt]:
    """Import statements inside functions (the package's own imports are all absolute)."""
    return [inner for node in ast.walk(tree)
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
            for inner in ast.walk(node) if isinstance(inner, ast.Import | ast.ImportFrom)]


def test_hoisting_every_lazy_import_breaks_no_import(tmp_path):
    """Each function-level import copied to the top of its module (after the docstring and
    ``__future__``), then every module imported: a cycle closed by a lazy import would fail."""
    copy = tmp_path / "phongview"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    hoisted = 0
    for path in sorted(copy.rglob("*.py")):
        source = path.read_text("utf-8")
        tree = ast.parse(source)
        lazy = _lazy_imports(tree)
        if not lazy:
            continue
        lines = source.splitlines()
        after = max((n.end_lineno or 0) for n in tree.body
                    if isinstance(n, ast.ImportFrom) and n.module == "__future__")  # every module
        lines[after:after] = [ast.unparse(n) for n in lazy]
        path.write_text("\n".join(lines) + "\n", "utf-8")
        hoisted += len(lazy)
    assert hoisted > 5  # the check checks something
    modules = sorted(".".join(p.relative_to(tmp_path).with_suffix("").parts).removesuffix(
        ".__init__") for p in copy.rglob("*.py") if p.name != "__main__.py")
    code = "import importlib, sys\nfor m in sys.argv[1:]:\n    importlib.import_module(m)\n"
    proc = subprocess.run([sys.executable, "-c", code, *modules], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]


#: The front ends that take typed options: none of them may reach the CLI, even indirectly.
BELOW_THE_CLI = ("phongview.batch", "phongview.ui", "phongview.api", "phongview.bench",
                 "phongview.gl", "phongview.io", "phongview.model", "phongview.scene")


def _reaches_the_cli(graph: object) -> list[str]:
    return [p for p in BELOW_THE_CLI if graph.chain_exists(  # type: ignore[attr-defined]
        importer=p, imported="phongview.cli", as_packages=True)]


def test_the_batch_engine_and_the_ui_never_import_the_cli():
    graph = grimp.build_graph("phongview", cache_dir=None)
    assert {"phongview.cli", "phongview.batch", "phongview.ui"} <= set(graph.modules)
    assert _reaches_the_cli(graph) == []
    graph.add_import(importer="phongview.batch.job", imported="phongview.cli.flags")
    assert _reaches_the_cli(graph) == ["phongview.batch"]  # the check can fail


def test_the_layers_contract_names_the_new_subpackages():
    import tomllib

    layers = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"][
        "contracts"][0]["layers"]
    assert layers[:3] == ["phongview.cli", "phongview.batch | phongview.ui", "phongview.api"]


def test_only_the_cli_parses_flags():
    """argparse is the CLI's: the layers below it take typed options."""
    importers = []
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text("utf-8"))
        for node in ast.walk(tree):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            if "argparse" in names:
                importers.append(path.relative_to(PACKAGE).parts[0])
    assert importers and set(importers) == {"cli"}, importers


def _declared_option_strings(package: Path = PACKAGE) -> list[tuple[str, str]]:
    """(option string, file) of every flag name written in the package: in a ``Flag(...)``
    or an ``add_argument(...)`` call."""
    found = []
    for path in sorted(package.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text("utf-8"))):
            if not isinstance(node, ast.Call):
                continue
            name = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(
                node.func, "id", "")
            if name == "Flag" and node.args and isinstance(node.args[0], ast.Tuple):
                strings = node.args[0].elts
            elif name == "add_argument":
                strings = node.args
            else:
                continue
            found += [(s.value, path.name) for s in strings
                      if isinstance(s, ast.Constant) and isinstance(s.value, str)
                      and s.value.startswith("-")]
    return found


def test_every_flag_is_declared_once():
    """Each flag's name appears in one declaration in the whole package, and every flag of
    every command comes from that declaration (render, view and batch share the scene's)."""
    from collections import Counter

    from phongview.cli.flags import FLAGS, SCENE_FLAGS
    from phongview.cli.main import _subcommands, build_parser

    declared = _declared_option_strings()
    twice = [name for name, n in Counter(name for name, _ in declared).items() if n > 1]
    assert twice == [], twice
    assert {"--size", "--msaa", "--background", "--normals"} <= {n for n, _ in declared}
    by_name = {name: flag for flag in FLAGS.values() for name in flag.names}
    own = {"-h", "--help", "-q", "--quiet", "-v", "--verbose"}
    parsers = _subcommands(build_parser())
    for command, parser in parsers.items():
        for action in parser._actions:
            for name in set(action.option_strings) - own:
                flag = by_name[name]  # a KeyError: declared outside FLAGS
                assert action.type is flag.options.get("type"), (command, name)
                assert action.choices == flag.options.get("choices"), (command, name)
    for command in ("render", "view"):  # the scene's flags, all of them
        dests = {a.dest for a in parsers[command]._actions}
        assert set(SCENE_FLAGS) <= dests, command


def test_the_flag_check_finds_a_second_declaration(tmp_path):
    copy = tmp_path / "phongview"
    shutil.copytree(PACKAGE / "cli", copy / "cli", ignore=shutil.ignore_patterns("__pycache__"))
    (copy / "batch").mkdir()
    (copy / "batch" / "engine.py").write_text('def f(p):\n    p.add_argument("--size")\n')
    names = [n for n, _ in _declared_option_strings(copy)]
    assert names.count("--size") == 2
