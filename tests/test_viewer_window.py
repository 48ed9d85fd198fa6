"""The viewer in a real window under Xvfb, driven by xdotool: orbit, save, parity, idle CPU."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import BOUND_LSB, interior
from PIL import Image, ImageGrab

import phongview
from phongview.resources import asset_dir

TOOLS = ("Xvfb", "xdotool")
missing = [t for t in TOOLS if shutil.which(t) is None]
if missing and os.environ.get("CI"):
    raise RuntimeError(f"CI must install {missing} (.ci/run does)")
pytestmark = pytest.mark.skipif(bool(missing), reason=f"needs {', '.join(TOOLS)}")

SIZE = (320, 240)
#: The viewer's idle process may use at most this share of one core (issue: under 2%).
IDLE_CPU_LIMIT = 0.02


@pytest.fixture(scope="module")
def display():
    number = 90 + os.getpid() % 9
    server = subprocess.Popen(["Xvfb", f":{number}", "-screen", "0", "800x600x24", "-nolisten",
                               "tcp"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    socket = Path(f"/tmp/.X11-unix/X{number}")
    for _ in range(100):
        if socket.exists():
            break
        time.sleep(0.05)
    yield f":{number}"
    server.terminate()
    server.wait(timeout=10)


def xdo(display, *args, check=True):
    return subprocess.run(["xdotool", *args], env={**os.environ, "DISPLAY": display},
                          capture_output=True, text=True, timeout=30, check=check).stdout


def grab(display, window):
    geometry = xdo(display, "getwindowgeometry", "--shell", window)
    g = dict(line.split("=") for line in geometry.split())
    x, y, w, h = (int(g[k]) for k in ("X", "Y", "WIDTH", "HEIGHT"))
    image = ImageGrab.grab(bbox=(x, y, x + w, y + h), xdisplay=display)
    return np.asarray(image.convert("RGBA"))


def settled_frame(display, window, unlike=None, timeout=60.0):
    """The window's image once a frame has been drawn and the window has stopped changing:
    two grabs in a row equal, not all one colour, and (with ``unlike``) different from that
    earlier image. Waits for the event instead of sleeping a fixed time, which failed on a
    busy machine."""
    end = time.time() + timeout
    previous = None
    while time.time() < end:
        image = grab(display, window)
        drawn = not np.all(image == image[0, 0])
        changed = unlike is None or not np.array_equal(image, unlike)
        if drawn and changed and previous is not None and np.array_equal(image, previous):
            return image
        previous = image
        time.sleep(0.1)
    raise AssertionError("the viewer drew no settled frame in time")


def cpu_seconds(pid):
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def wait_for(predicate, timeout=30.0):
    end = time.time() + timeout
    while time.time() < end:
        if predicate():
            return True
        time.sleep(0.1)
    return False


@pytest.fixture()
def scene_file(tmp_path):
    for name in ("cow.obj", "cow.mtl", "cow_texture.png"):
        shutil.copy(asset_dir() / name, tmp_path / name)
    text = (asset_dir() / "default.toml").read_text()
    path = tmp_path / "start.toml"
    path.write_text(text.replace("width = 800", f"width = {SIZE[0]}")
                    .replace("height = 600", f"height = {SIZE[1]}"))
    return path


def test_orbit_save_and_parity(needs_gl, display, scene_file, tmp_path):
    out = tmp_path / "saved.toml"
    env = {**os.environ, "DISPLAY": display}
    viewer = subprocess.Popen(
        [sys.executable, "-m", "phongview", "view", "--scene", str(scene_file), "--save",
         str(out), "--size", f"{SIZE[0]}x{SIZE[1]}"],
        env=env, stderr=subprocess.PIPE, text=True)
    try:
        window = xdo(display, "search", "--sync", "--onlyvisible", "--name", "phongview").split()[0]
        xdo(display, "windowfocus", "--sync", window, check=False)
        with_panel = settled_frame(display, window)
        xdo(display, "key", "--window", window, "Tab")  # hide the panel: the bare render
        before = settled_frame(display, window, unlike=with_panel)
        # Orbit: a left drag across the model (to the right of where the panel was).
        xdo(display, "mousemove", "--window", window, "200", "120")
        xdo(display, "mousedown", "1")
        for x in range(205, 260, 5):
            xdo(display, "mousemove", "--window", window, str(x), "130")
        xdo(display, "mouseup", "1")
        after = settled_frame(display, window, unlike=before)
        assert (np.abs(after.astype(int) - before.astype(int)) > 8).mean() > 0.01
        xdo(display, "key", "--window", window, "ctrl+s")
        assert wait_for(out.exists), "Ctrl+S wrote nothing"
        saved = phongview.load_scene(out)
        start = phongview.load_scene(scene_file)
        assert saved.camera.position != start.camera.position
        assert (saved.render.width, saved.render.height) == SIZE
        # Idle: once the last frame has settled, no input for a while, then measure.
        settled_frame(display, window)
        time.sleep(1.0)
        cpu0, t0 = cpu_seconds(viewer.pid), time.time()
        time.sleep(3.0)
        share = (cpu_seconds(viewer.pid) - cpu0) / (time.time() - t0)
        assert share < IDLE_CPU_LIMIT, f"idle viewer used {share:.1%} of a core"
        window_pixels = grab(display, window)
    finally:
        viewer.terminate()
        _, err = viewer.communicate(timeout=20)
    assert "Traceback" not in err
    png = tmp_path / "headless.png"
    subprocess.run([sys.executable, "-m", "phongview", "render", "--scene", str(out), "-o",
                    str(png)], check=True, timeout=120)
    headless = np.asarray(Image.open(png).convert("RGBA"))
    assert headless.shape == window_pixels.shape
    background = np.all(headless[..., :3] == headless[0, 0, :3], axis=-1)
    mask = interior(~background)
    diff = np.abs(headless.astype(int) - window_pixels.astype(int))[..., :3].max(-1)
    assert mask.sum() > 1000 and diff[mask].max() <= BOUND_LSB


def test_without_display_one_line(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.run([sys.executable, "-m", "phongview", "view"], env=env,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "phongview render" in lines[0] and "Xvfb" in lines[0]


def test_bad_file_at_start_is_one_line(display, tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    proc = subprocess.run([sys.executable, "-m", "phongview", "view", str(bad)],
                          env={**os.environ, "DISPLAY": display}, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("phongview: error: ")


def test_dropped_files_load_or_show_their_error(display, scene_file, tmp_path, monkeypatch):
    """A dropped scene or mesh replaces the current one; a bad file shows its error in the
    panel and the session goes on (in-process, on the Xvfb display)."""
    monkeypatch.setenv("DISPLAY", display)
    from phongview.app.viewer import Viewer

    viewer = Viewer(phongview.load_scene(scene_file), scene_file, None, size=SIZE)
    try:
        viewer.draw()
        bad = tmp_path / "bad.ply"
        bad.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n")
        before = viewer.scene
        viewer._on_drop(viewer.window, [str(bad)])
        assert viewer.state.message.startswith("error: ") and viewer.scene is before
        viewer.draw()  # still drawing
        stl = Path(__file__).parent / "models" / "featuretype.STL"
        viewer._on_drop(viewer.window, [str(stl)])
        assert viewer.scene.mesh.path == stl and viewer.state.triangles == 3476
        viewer._on_drop(viewer.window, [str(scene_file)])
        assert viewer.scene.mesh.path.name == "cow.obj"
        viewer.draw()
        assert viewer.renderer.ctx.error == "GL_NO_ERROR"
    finally:
        viewer.close()


@pytest.mark.parametrize("view", ["front", "top"])
def test_first_frame_equals_render(needs_gl, display, tmp_path, view):
    """A mesh alone, panel hidden: the viewer's first frame is ``phongview render``'s image
    of it at the same size and view (same framing, same camera rig)."""
    stl = Path(__file__).parent / "models" / "featuretype.STL"
    size = f"{SIZE[0]}x{SIZE[1]}"
    viewer = subprocess.Popen(
        [sys.executable, "-m", "phongview", "view", str(stl), "--hide-panel", "--size", size,
         "--view", view], env={**os.environ, "DISPLAY": display}, stderr=subprocess.PIPE,
        text=True)
    try:
        window = xdo(display, "search", "--sync", "--onlyvisible", "--name", "phongview").split()[0]
        window_pixels = settled_frame(display, window)
    finally:
        viewer.terminate()
        _, err = viewer.communicate(timeout=20)
    assert "Traceback" not in err
    png = tmp_path / "cli.png"
    subprocess.run([sys.executable, "-m", "phongview", "render", str(stl), "--size", size,
                    "--view", view, "-o", str(png)], check=True, timeout=120)
    headless = np.asarray(Image.open(png).convert("RGBA"))
    assert headless.shape == window_pixels.shape
    diff = np.abs(headless.astype(int) - window_pixels.astype(int))[..., :3].max(-1)
    assert diff.max() <= BOUND_LSB, f"{(diff > BOUND_LSB).sum()} pixels differ"
