"""Fixtures. The ``renderer`` fixture is the only place the tests make a GL context."""

from __future__ import annotations

import os

import hypothesis  # noqa: F401 - see below
import pytest

import phongview

# hypothesis imported here, before any test: its pytest plugin otherwise imports it in the
# terminal summary, where pytest's assertion rewriter parses it, and after the notebook
# tests have closed many widgets that parse failed with CPython 3.11's "AST constructor
# recursion depth mismatch" (seen with test_notebook.py run after test_panel.py or
# test_levels.py, not alone, and not in a script; the cause is not found).
from phongview.errors import ContextError


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--update-goldens", action="store_true",
                     help="rewrite tests/golden/*.png from the current renderer")


@pytest.fixture(scope="session")
def renderer():
    try:
        r = phongview.Renderer()
    except ContextError as exc:
        if os.environ.get("CI"):
            raise  # CI has EGL: a skip there would hide a failure
        pytest.skip(f"no EGL OpenGL 3.3 context: {exc}")
    yield r
    r.release()


@pytest.fixture()
def needs_gl(renderer):
    """For a test that renders in a process or context of its own (the CLI in a subprocess,
    ``phongview.render``): where no EGL context can be made it skips, with the renderer
    fixture's reason, instead of failing. The one way the suite decides that GL is absent."""
    return renderer


@pytest.fixture()
def gl(renderer):
    """The renderer, with GL errors checked before and after the test."""
    with renderer.ctx:  # glGetError reads the current context
        assert renderer.ctx.error == "GL_NO_ERROR"
    yield renderer
    with renderer.ctx:
        assert renderer.ctx.error == "GL_NO_ERROR"
