"""House style, checked: ruff (lint) and mypy (types) on the package, as CI runs them."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("tool,args", [
    ("ruff", ["check", "phongview", "tests"]),
    ("mypy", []),  # [tool.mypy] in pyproject.toml: strict, on phongview/
])
def test_tool_passes(tool, args):
    if shutil.which(tool) is None and not (Path(sys.executable).parent / tool).exists():
        pytest.skip(f"{tool} is not installed (pip install -e '.[test]')")
    exe = str(Path(sys.executable).parent / tool) if (Path(sys.executable).parent / tool).exists() \
        else tool
    proc = subprocess.run([exe, *args], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
