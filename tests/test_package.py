"""Packaging: the wheel carries shaders/ and assets/, found from any directory."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import phongview
from phongview.errors import ContextError

ROOT = Path(__file__).resolve().parent.parent


def test_wheel_carries_shaders_and_assets(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                           str(tmp_path / "dist"), str(ROOT)], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    wheel = next((tmp_path / "dist").glob("phongview-*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    for needed in ("phongview/shaders/phong.frag", "phongview/shaders/phong.vert",
                   "phongview/shaders/phong_lighting.glsl", "phongview/assets/default.toml",
                   "phongview/assets/cow.obj", "phongview/assets/cow_texture.png",
                   "phongview/py.typed"):
        assert needed in names, needed
    # Installed alone (no checkout beside it) and run from elsewhere, it finds its files.
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target",
                    str(site), str(wheel)], check=True, timeout=600)
    code = ("import phongview.resources as r; print(r.shader_dir()); "
            "print(r.default_scene_path().is_file())")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True, env={**os.environ, "PYTHONPATH": str(site)}, check=True)
    shader_dir, exists = out.stdout.split()
    assert Path(shader_dir).is_relative_to(site) and exists == "True"


def test_no_opengl_is_one_clear_line(monkeypatch, capsys):
    import moderngl

    def fail(**kwargs):
        raise Exception("eglGetDisplay failed\nmore detail")

    monkeypatch.setattr(moderngl, "create_standalone_context", fail)
    with pytest.raises(ContextError) as info:
        phongview.Renderer()
    message = str(info.value)
    assert "\n" not in message and "EGL" in message and "apt-get install" in message
    from phongview.cli.main import main

    assert main(["render", "--size", "8x8", "-o", os.devnull + ".png"]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("phongview: error: no OpenGL 3.3 context")


def test_api_render_returns_a_pil_image(needs_gl):
    from PIL import Image

    scene = phongview.load_scene(ROOT / "assets" / "default.toml")
    import dataclasses

    small = dataclasses.replace(scene, render=dataclasses.replace(scene.render, width=64,
                                                                  height=48))
    image = phongview.render(small)
    assert isinstance(image, Image.Image) and image.size == (64, 48)


def test_missing_mesh_is_reported_as_such_without_opengl(monkeypatch, capsys, tmp_path):
    """The mesh is loaded before the GL context is made: a bad file is named as the problem
    even on a machine with no EGL."""
    import moderngl

    def fail(**kwargs):
        raise Exception("eglGetDisplay failed")

    monkeypatch.setattr(moderngl, "create_standalone_context", fail)
    from phongview.cli.main import main

    assert main(["render", str(tmp_path / "missing.stl"), "-o", str(tmp_path / "o.png")]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "mesh file not found" in err[0], err
