"""Fixtures. The ``renderer`` fixture is the only place the tests make a GL context."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import phongview
from phongview.errors import ContextError

FAILURES = Path(__file__).parent / "failures"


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
def gl(renderer):
    """The renderer, with GL errors checked before and after the test."""
    with renderer.ctx:  # glGetError reads the current context
        assert renderer.ctx.error == "GL_NO_ERROR"
    yield renderer
    with renderer.ctx:
        assert renderer.ctx.error == "GL_NO_ERROR"


def save_failure(name: str, actual: np.ndarray, expected: np.ndarray) -> Path:
    """Write actual / expected / diff PNGs to tests/failures/ for a failed comparison."""
    from PIL import Image

    FAILURES.mkdir(exist_ok=True)
    diff = np.abs(actual.astype(np.int16) - expected.astype(np.int16))[..., :3]
    scaled = np.clip(diff * 32, 0, 255).astype(np.uint8)
    Image.fromarray(actual).save(FAILURES / f"{name}-actual.png")
    Image.fromarray(expected).save(FAILURES / f"{name}-expected.png")
    Image.fromarray(scaled).save(FAILURES / f"{name}-diff.png")
    return FAILURES
