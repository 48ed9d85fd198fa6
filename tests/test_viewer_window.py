"""The viewer in a real window under Xvfb, driven by xdotool: orbit, save, parity, idle CPU."""

from __future__ import annotations

import argparse
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import BOUND_LSB, interior, sphere_arrays
from PIL import Image, ImageGrab, ImageSequence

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
    """A fresh Xvfb, handed out once it accepts connections. ``-displayfd`` makes the server
    pick a free number and write it when it is ready: waiting for the socket file instead
    raced, because a killed server leaves its socket behind and the next one at that number
    was taken as ready before it listened (CI failed so, 1 run in 3)."""
    read, write = os.pipe()
    log = tempfile.TemporaryFile()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1600x1200x24",
                               "-nolisten", "tcp"], pass_fds=(write,),
                              stdout=subprocess.DEVNULL, stderr=log)
    os.close(write)
    with os.fdopen(read) as ready:
        waited = select.select([ready], [], [], 60)[0]  # a stalled server: no endless wait
        number = ready.readline().strip() if waited else ""  # empty: it ended, or stalled
    if not number:
        server.kill()
        server.wait(timeout=10)
        log.seek(0)
        raise RuntimeError(f"Xvfb did not start: {log.read().decode()[-500:]}")
    yield f":{number}"
    server.terminate()
    server.wait(timeout=10)
    log.close()


def xdo(display, *args, check=True):
    proc = subprocess.run(["xdotool", *args], env={**os.environ, "DISPLAY": display},
                          capture_output=True, text=True, timeout=30)
    if check and proc.returncode != 0:
        raise AssertionError(f"xdotool {' '.join(args)}: exit {proc.returncode}: {proc.stderr}")
    return proc.stdout


def viewer_window(display, viewer, timeout=60.0):
    """The id of the viewer's mapped window, polled until it appears; if the viewer ends
    first, its stderr says why."""
    end = time.time() + timeout
    while time.time() < end:
        found = xdo(display, "search", "--onlyvisible", "--name", "phongview", check=False)
        if found.split():
            return found.split()[0]
        if viewer.poll() is not None:
            raise AssertionError(f"the viewer ended ({viewer.returncode}): {viewer.stderr.read()}")
        time.sleep(0.1)
    raise AssertionError("the viewer's window did not appear in time")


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


def stop(viewer):
    """End a viewer process: its stderr."""
    viewer.terminate()
    return viewer.communicate(timeout=20)[1]


def cli_image(tmp_path, *args):
    """``phongview render ARGS``'s image, as RGBA."""
    png = tmp_path / "cli.png"
    subprocess.run([sys.executable, "-m", "phongview", "render", *args, "-o", str(png)],
                   check=True, timeout=120)
    return np.asarray(Image.open(png).convert("RGBA"))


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
        window = viewer_window(display, viewer)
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
        err = stop(viewer)
    assert "Traceback" not in err
    # The settled view is the still frame refined (view3d.REFINE_SAMPLES passes): the CLI's
    # image with that many samples.
    from phongview.ui.view3d import REFINE_SAMPLES

    headless = cli_image(tmp_path, "--scene", str(out), "--samples", str(REFINE_SAMPLES))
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
    from phongview.ui.viewer import Viewer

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
        window = viewer_window(display, viewer)
        window_pixels = settled_frame(display, window)
    finally:
        err = stop(viewer)
    assert "Traceback" not in err
    headless = cli_image(tmp_path, str(stl), "--size", size, "--view", view)
    assert headless.shape == window_pixels.shape
    diff = np.abs(headless.astype(int) - window_pixels.astype(int))[..., :3].max(-1)
    assert diff.max() <= BOUND_LSB, f"{(diff > BOUND_LSB).sum()} pixels differ"


def _viewer(display, monkeypatch, scene_path, save=None, size=(640, 480)):
    monkeypatch.setenv("DISPLAY", display)
    from phongview.ui.viewer import Viewer

    viewer = Viewer(phongview.load_scene(scene_path), scene_path, save, size=size)
    for _ in range(3):
        viewer.draw()
    return viewer


def test_esc_ends_an_edit_and_asks_before_losing_changes(display, scene_file, tmp_path,
                                                         monkeypatch):
    import glfw
    from imgui_bundle import imgui

    viewer = _viewer(display, monkeypatch, scene_file, tmp_path / "out.toml")
    try:
        def esc() -> bool:
            viewer._on_key(viewer.window, glfw.KEY_ESCAPE, 0, glfw.PRESS, 0)
            return bool(glfw.window_should_close(viewer.window))

        x0, y0, x1, y1 = viewer.state.rects["shininess"]
        io = imgui.get_io()
        io.add_mouse_pos_event((x0 + x1) / 2, (y0 + y1) / 2)
        io.add_mouse_button_event(0, True)
        viewer.draw()
        viewer.draw()
        assert imgui.is_any_item_active()  # the slider is being edited
        assert not esc(), "Esc during an edit quit the viewer"
        io.add_mouse_button_event(0, False)
        io.add_mouse_pos_event(600, 400)  # off the panel
        for _ in range(3):
            viewer.draw()
        assert not imgui.is_any_item_active()
        viewer.camera = viewer._orbit().rotate(40.0, 10.0).camera()  # an unsaved change
        assert not esc() and "unsaved" in viewer.state.message
        assert esc(), "a second Esc quits"
        glfw.set_window_should_close(viewer.window, False)
        viewer.save()
        assert not viewer.unsaved() and esc()  # saved: one Esc quits
    finally:
        viewer.close()


def test_ctrl_s_without_save_writes_here_and_says_where(display, tmp_path, monkeypatch):
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    stl = Path(__file__).parent / "models" / "featuretype.STL"
    mesh_only = tmp_path / "mesh.toml"
    mesh_only.write_text(f'[mesh]\npath = "{stl.as_posix()}"\n')
    monkeypatch.setenv("DISPLAY", display)
    from phongview.ui.viewer import Viewer

    viewer = Viewer(phongview.load_scene(mesh_only), None, None, size=(320, 240))
    try:
        viewer.draw()
        viewer.save()
        written = here / "featuretype.toml"
        assert written.is_file() and str(written) in viewer.state.message
        assert phongview.load_scene(written).mesh.path == stl  # relative path, read back
        assert not (stl.parent / "featuretype.toml").exists()
        no_mesh = tmp_path / "lights.toml"
        no_mesh.write_text("[ambient]\ncolor = [0.3, 0.3, 0.3]\n")
        before = viewer.scene
        viewer._on_drop(viewer.window, [str(no_mesh)])
        assert viewer.state.message.startswith("error: ") and "[mesh]" in viewer.state.message
        assert viewer.scene is before
    finally:
        viewer.close()


def test_mesh_warnings_show_in_the_panel(display, tmp_path, monkeypatch, scene_file):
    bad = tmp_path / "nan.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nf 1 2 3\nf 1 2 4\n")
    viewer = _viewer(display, monkeypatch, scene_file, size=(320, 240))
    try:
        viewer._on_drop(viewer.window, [str(bad)])
        assert any("skipped 1 face with" in note for note in viewer.state.warnings)
        viewer.draw()
    finally:
        viewer.close()


def test_a_renderer_made_first_does_not_kill_a_window(needs_gl, display, scene_file):
    """An EGL context left current made the window's glXMakeCurrent fail with BadAccess,
    which Xlib answers by ending the process (a notebook's Renderer, then a viewer)."""
    code = ("import sys, phongview\nfrom phongview.ui.viewer import Viewer\n"
            "r = phongview.Renderer()\n"
            "v = Viewer(phongview.load_scene(sys.argv[1]), None, None, size=(160, 120))\n"
            "v.draw(); v.close(); r.release(); print('ok')\n")
    proc = subprocess.run([sys.executable, "-c", code, str(scene_file)], capture_output=True,
                          text=True, timeout=120, env={**os.environ, "DISPLAY": display})
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr


def test_record_writes_a_turntable_a_frame_a_turn(display, scene_file, tmp_path, monkeypatch):
    """T records the window's scene: one frame per loop turn (the window keeps drawing in
    between), a progress line, then the GIF in the current folder."""
    monkeypatch.chdir(tmp_path)
    viewer = _viewer(display, monkeypatch, scene_file, size=(160, 120))
    try:
        viewer.record()
        job = viewer.recording
        assert job is not None and len(job.cameras) == 72
        steps = 0
        while viewer.recording is not None:
            viewer._record_step()
            viewer.draw()  # the window still draws between frames
            steps += 1
            if steps == 10:
                assert "recording 10/72" in viewer.state.message
        assert steps == 72 and "wrote" in viewer.state.message
        out = tmp_path / "cow-turntable.gif"
        frames = list(ImageSequence.Iterator(Image.open(out)))
        render = viewer.frame_scene().render
        assert len(frames) == 72 and frames[0].size == (render.width, render.height)
    finally:
        viewer.close()


def test_a_dropped_mesh_starts_its_own_scene_and_saves_beside_it(display, scene_file,
                                                                tmp_path, monkeypatch):
    """Found by a new-user trial: a mesh dropped on a session begun with a scene file kept
    that scene's lights and material, and Ctrl+S then wrote the duck over the scene file.
    Now it is shown as ``phongview view MESH`` shows it, and saved as <mesh>.toml here;
    over unsaved changes a drop asks first."""
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    mine, before = scene_file, scene_file.read_text()
    stl = tmp_path / "part.v1.stl"
    shutil.copy(Path(__file__).parent / "models" / "featuretype.STL", stl)
    viewer = _viewer(display, monkeypatch, mine, size=(320, 240))
    try:
        viewer.camera = viewer._orbit().rotate(40.0, 10.0).camera()  # an unsaved change
        viewer._on_drop(viewer.window, [str(stl)])
        assert "unsaved" in viewer.state.message and viewer.scene.mesh.path.name == "cow.obj"
        viewer._on_drop(viewer.window, [str(stl)])  # again: opened without saving
        alone = phongview.Scene.from_mesh(stl)
        assert viewer.scene.mesh.path == stl
        assert viewer.scene.lights == alone.lights and viewer.scene.material == alone.material
        viewer.draw()
        viewer.save()
        assert mine.read_text() == before  # the scene file the session began with: untouched
        saved = here / "part.v1.toml"  # the name to its last dot: part.v2.ply has its own
        assert saved.is_file() and phongview.load_scene(saved).mesh.path == stl
    finally:
        viewer.close()


def test_esc_closes_an_open_list_and_not_the_viewer(display, scene_file, tmp_path,
                                                    monkeypatch):
    """Found by a new-user trial: Esc with the shading list (or a colour picker) open quit
    the viewer; it closes the popup, as it ends a number field's edit. (The list is below
    the fold of this small window: the panel opens a popup of its own here.)"""
    import glfw
    from imgui_bundle import imgui

    from phongview.ui import viewer as module

    popup = {"open": True}

    def panel_with_a_list(*args):
        edited = module_panel(*args)
        if popup["open"]:
            imgui.open_popup("a list")
        if imgui.begin_popup("a list"):
            imgui.text("phong")
            if not popup["open"]:
                imgui.close_current_popup()
            imgui.end_popup()
        return edited

    module_panel = module.draw_panel
    monkeypatch.setattr(module, "draw_panel", panel_with_a_list)
    viewer = _viewer(display, monkeypatch, scene_file, tmp_path / "out.toml")
    try:
        def esc() -> bool:
            viewer._on_key(viewer.window, glfw.KEY_ESCAPE, 0, glfw.PRESS, 0)
            return bool(glfw.window_should_close(viewer.window))

        assert imgui.is_popup_open("", imgui.PopupFlags_.any_popup_id)
        assert not esc(), "Esc on an open list quit"
        popup["open"] = False
        viewer.draw()
        viewer.draw()
        assert esc(), "with the list closed, Esc quits"
    finally:
        viewer.close()


@pytest.mark.parametrize("signum, said", [(2, "interrupted"), (15, "stopped by SIGTERM")])
def test_ctrl_c_and_sigterm_end_an_idle_viewer(needs_gl, display, tmp_path, signum, said):
    """Found by a new-user trial: Ctrl+C on an idle viewer did nothing until the mouse
    moved, then printed a ctypes traceback and kept running."""
    stl = Path(__file__).parent / "models" / "featuretype.STL"
    viewer = subprocess.Popen([sys.executable, "-m", "phongview", "view", str(stl), "--size",
                               "320x240"], env={**os.environ, "DISPLAY": display},
                              stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    try:
        settled_frame(display, viewer_window(display, viewer))  # drawn, and now idle
        viewer.send_signal(signum)
        err = viewer.communicate(timeout=20)[1]
    finally:
        if viewer.poll() is None:
            viewer.kill()
            viewer.wait()
    assert viewer.returncode == 128 + signum, err
    assert err.strip().splitlines() == [f"phongview: error: {said}"]


def test_the_terminal_hears_what_the_panel_says(display, tmp_path, monkeypatch, capsys):
    """Found by a new-user trial: with --hide-panel nothing was said anywhere, not a save's
    error nor its path, nor a mesh's warnings. They go to stderr too, each once."""
    from phongview.cli.messages import setup_logging

    setup_logging(argparse.Namespace(quiet=False, verbose=False))
    bad = tmp_path / "nan.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nf 1 2 3\nf 1 2 4\n")
    monkeypatch.setenv("DISPLAY", display)
    monkeypatch.chdir(tmp_path)
    from phongview.ui.viewer import Viewer

    viewer = Viewer(phongview.Scene.from_mesh(bad), None, tmp_path / "no" / "a.toml",
                    show_panel=False, size=(160, 120))
    try:
        viewer.draw()
        viewer.save()  # into a folder that is not there
        viewer.save()
        viewer.screenshot()
    finally:
        viewer.close()
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines[0].startswith("phongview: warning: ") and "skipped 1 face" in lines[0]
    assert sum("phongview: error: " in line and "no" in line for line in lines) == 1, lines
    assert lines[-1] == f"phongview: screenshot {tmp_path / 'nan-screenshot.png'}"


def test_a_mesh_of_several_materials_says_that_edits_apply_to_all(display, monkeypatch):
    """Found by a new-user trial: multinode.glb's red and blue parts showed the red material
    only, and an edit turned the blue cone too, without a word."""
    monkeypatch.setenv("DISPLAY", display)
    from phongview.ui.viewer import Viewer

    glb = Path(__file__).parent / "models" / "multinode.glb"
    viewer = Viewer(phongview.Scene.from_mesh(glb), None, None, size=(320, 240))
    try:
        assert viewer.state.file_materials == 2
        viewer.draw()
        assert viewer.renderer.ctx.error == "GL_NO_ERROR"
    finally:
        viewer.close()


# -- the 3D view's own viewport, its levels, its frame log -------------------------------------

MODELS = Path(__file__).parent / "models"
#: Where the view may put a model's centre: within 2% of the view's width of its centre.
CENTRED = 0.02
#: Columns of the view that the panel's window border covers (ImGui draws it 1 px out).
EDGE = 2


def _silhouette(image, region):
    """(x0, y0, x1, y1) of the pixels in ``region`` (x0, x1 columns of ``image``) that differ
    from the view's background (its top-right pixel), and their bounding box's centre."""
    x0, x1 = region
    view = image[:, x0:x1, :3].astype(int)
    covered = np.abs(view - view[0, -1]).max(-1) > 12
    ys, xs = np.nonzero(covered)
    assert len(xs) > 500, "no model in the view"
    box = (xs.min() + x0, ys.min(), xs.max() + x0, ys.max())
    return box, ((box[0] + box[2]) / 2, (box[1] + box[3]) / 2)


def _drag(display, window, start, delta, steps=12):
    xdo(display, "mousemove", "--window", window, str(start[0]), str(start[1]))
    xdo(display, "mousedown", "1")
    for k in range(1, steps + 1):
        xdo(display, "mousemove", "--window", window, str(start[0] + delta[0] * k // steps),
            str(start[1] + delta[1] * k // steps))
    xdo(display, "mouseup", "1")


def _open(display, *args, size="1024x768"):
    return subprocess.Popen([sys.executable, "-m", "phongview", "view", *args, "--size", size],
                            env={**os.environ, "DISPLAY": display}, stderr=subprocess.PIPE,
                            text=True)


def test_a_sphere_orbited_four_ways_stays_centred_in_its_view(needs_gl, display):
    """The orbit turns about the model's centre in the view beside the panel: drags right,
    down, left and up leave the sphere where it was, within 2% of the view's width (it had
    slid half under the panel)."""
    from phongview.ui.panel import PANEL_WIDTH

    viewer = _open(display, str(MODELS / "sphere.obj"))
    try:
        window = viewer_window(display, viewer)
        xdo(display, "windowfocus", "--sync", window, check=False)
        image = settled_frame(display, window)
        width = image.shape[1] - PANEL_WIDTH
        centre = (PANEL_WIDTH + width / 2, image.shape[0] / 2)
        for delta in ((240, 0), (0, 200), (-240, 0), (0, -200)):
            _drag(display, window, (PANEL_WIDTH + 200, 300), delta)
            image = settled_frame(display, window, unlike=image)
            _, (cx, cy) = _silhouette(image, (PANEL_WIDTH + EDGE, image.shape[1]))
            assert abs(cx - centre[0]) <= CENTRED * width, (delta, cx, centre)
            assert abs(cy - centre[1]) <= CENTRED * width, (delta, cy, centre)
    finally:
        err = stop(viewer)
    assert "Traceback" not in err


@pytest.mark.parametrize("args", [(), (str(MODELS / "featuretype.STL"),)],
                         ids=["default cow", "a mesh alone"])
def test_a_model_opens_clear_of_the_panel_and_tab_centres_it(needs_gl, display, args):
    """No part of the silhouette under the panel: the view begins at the panel's edge, so a
    model it cut there would touch the view's left edge; after Tab the view is the whole
    window and the model is framed again, centred in it."""
    from phongview.ui.panel import PANEL_WIDTH

    viewer = _open(display, *args, size="1024x768") if args else _open(display)
    try:
        window = viewer_window(display, viewer)
        xdo(display, "windowfocus", "--sync", window, check=False)
        image = settled_frame(display, window)
        edge = PANEL_WIDTH + EDGE  # the panel's border drawn over the view's first column
        (x0, y0, x1, y1), _ = _silhouette(image, (edge, image.shape[1]))
        assert x0 > edge and x1 < image.shape[1] - 2, (x0, x1)
        assert y0 > 1 and y1 < image.shape[0] - 2, (y0, y1)
        xdo(display, "key", "--window", window, "Tab")
        image = settled_frame(display, window, unlike=image)
        _, (cx, cy) = _silhouette(image, (0, image.shape[1]))
        w, h = image.shape[1], image.shape[0]
        assert abs(cx - w / 2) <= CENTRED * w and abs(cy - h / 2) <= CENTRED * w, (cx, cy)
    finally:
        err = stop(viewer)
    assert "Traceback" not in err


def _viewer_of(display, monkeypatch, scene, **kwargs):
    monkeypatch.setenv("DISPLAY", display)
    from phongview.ui.viewer import Viewer

    return Viewer(scene, None, None, **kwargs)


def _orbit_in_process(viewer, dx=120, steps=6):
    import glfw

    viewer._on_cursor(viewer.window, 600.0, 300.0)
    viewer._on_button(viewer.window, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
    for k in range(1, steps + 1):
        viewer._on_cursor(viewer.window, 600.0 + dx * k / steps, 300.0 + 5 * k)
        viewer.draw()
    viewer._on_button(viewer.window, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)


def test_f12_and_the_still_frame_are_render_of_the_saved_scene_byte_for_byte(
        needs_gl, display, monkeypatch, tmp_path):
    """With the panel shown: after an orbit, the frames drawn while moving are cheaper ones,
    the frame after the motion stops is the full one, and it, F12's screenshot and
    ``phongview render --scene`` of the Ctrl+S file are the same pixels."""
    import json

    from phongview.cli.main import main
    from phongview.gl.uniforms import read_back
    from phongview.ui.view3d import SETTLE_S

    monkeypatch.chdir(tmp_path)
    log = tmp_path / "frames.jsonl"
    scene = phongview.load_scene(asset_dir() / "default.toml")
    viewer = _viewer_of(display, monkeypatch, scene, size=(900, 600), frame_log=log)
    try:
        viewer.view.chooser.budget_ms = 0.001  # every moving frame below full
        viewer.draw()
        _orbit_in_process(viewer)
        moving = [json.loads(line) for line in log.read_text().splitlines()[1:]]
        assert moving and all(not r["full"] for r in moving if r["view"]), moving
        time.sleep(SETTLE_S)
        viewer.draw()
        still = json.loads(log.read_text().splitlines()[-1])
        assert still["view"] and still["full"] and still["msaa"] == 4
        viewer.save_path = tmp_path / "saved.toml"
        viewer.save()
        viewer.screenshot()
        with viewer.renderer.ctx:
            shown = read_back(viewer.view.kept.targets[0])
        left, _, width, height = viewer.viewport()
        assert left > 0 and (width, height) == (900 - left, 600)
    finally:
        viewer.close()
    assert main(["render", "--scene", str(tmp_path / "saved.toml"), "-o",
                 str(tmp_path / "cli.png")]) == 0
    cli = np.asarray(Image.open(tmp_path / "cli.png").convert("RGBA"))
    f12 = np.asarray(Image.open(tmp_path / "cow-screenshot.png").convert("RGBA"))
    assert cli.shape == (height, width, 4)
    assert np.array_equal(f12, cli), f"{(f12 != cli).any(-1).sum()} pixels differ"
    assert np.array_equal(shown, cli), f"{(shown != cli).any(-1).sum()} pixels differ"


def test_a_panel_only_frame_draws_no_scene_and_the_frame_log_says_so(
        needs_gl, display, monkeypatch, tmp_path):
    import json

    log = tmp_path / "frames.jsonl"
    scene = phongview.Scene.from_mesh(MODELS / "featuretype.STL")
    viewer = _viewer_of(display, monkeypatch, scene, size=(800, 600), frame_log=log)
    try:
        viewer.draw()
        while viewer.view.settles_in() is not None:  # the still frame's refinement
            viewer.draw()
        draws = viewer.renderer.draws
        viewer.draw()  # nothing changed: the panel only
        assert viewer.renderer.draws == draws
    finally:
        viewer.close()
    records = [json.loads(line) for line in log.read_text().splitlines()]
    from phongview.ui.view3d import REFINE_SAMPLES

    assert len(records) == REFINE_SAMPLES + 2 and records[0]["view"]
    assert not records[-1]["view"] and records[-2]["refined"] == REFINE_SAMPLES
    first = records[0]
    for key in ("t", "ms", "width", "height", "faces", "msaa", "full", "level", "mesh_ms",
                "resolve_ms", "panel_ms", "swap_ms"):
        assert key in first, key
    assert first["faces"] == 3476 and first["full"] and first["level"] == "full"
    assert records[-1]["shown"] == "part"  # only the panel's windows copied to the screen
    assert all(a["t"] < b["t"] for a, b in zip(records, records[1:], strict=False))


def test_esc_closes_an_open_combo_list_and_only_that(needs_gl, display, monkeypatch):
    import glfw
    from imgui_bundle import imgui

    scene = phongview.load_scene(asset_dir() / "default.toml")
    viewer = _viewer_of(display, monkeypatch, scene, size=(1024, 768))
    try:
        for _ in range(3):
            viewer.draw()
        x0, y0, x1, y1 = viewer.state.rects["light 0 space"]
        io = imgui.get_io()
        # The pointer itself: ImGui's glfw backend reads it each frame of a focused window.
        for event in (lambda: glfw.set_cursor_pos(viewer.window, (x0 + x1) / 2, (y0 + y1) / 2),
                      lambda: io.add_mouse_button_event(0, True),
                      lambda: io.add_mouse_button_event(0, False)):
            event()  # one a frame: ImGui takes queued input a frame at a time
            viewer.draw()
            viewer.draw()
        any_popup = imgui.PopupFlags_.any_popup_id | imgui.PopupFlags_.any_popup_level
        assert imgui.is_popup_open("", any_popup), "the list did not open"
        viewer._on_key(viewer.window, glfw.KEY_ESCAPE, 0, glfw.PRESS, 0)
        viewer.draw()
        viewer.draw()
        assert not imgui.is_popup_open("", any_popup), "Esc left the list open"
        assert not glfw.window_should_close(viewer.window), "Esc quit the viewer"
    finally:
        viewer.close()


def test_the_panel_fits_a_1024x768_window(needs_gl, display, monkeypatch):
    """Every light row's selectors inside the panel (the space list had been a 5-pixel
    sliver at its edge)."""
    from phongview.ui.panel import PANEL_WIDTH

    scene = phongview.load_scene(asset_dir() / "default.toml")
    viewer = _viewer_of(display, monkeypatch, scene, size=(1024, 768))
    try:
        for _ in range(3):
            viewer.draw()
        for i in range(len(scene.lights)):
            for what in ("type", "space"):
                x0, _, x1, _ = viewer.state.rects[f"light {i} {what}"]
                assert x1 - x0 >= 60 and x1 <= PANEL_WIDTH - 8, (i, what, x0, x1)
    finally:
        viewer.close()


def test_a_click_on_the_model_probes_the_point_under_it(needs_gl, display, monkeypatch):
    """A plane seen at an angle: the probed point is where the ray through the clicked
    pixel's centre meets it, within 1e-6 of the model's extent; the panel lists it and the
    arrows are drawn."""
    import glfw

    from phongview.geometry import shapes
    from phongview.model.transforms import clip_from_world

    plane = shapes.plane(size=4.0, divisions=4).surfaces[0]
    camera = phongview.Camera(position=(0.3, -0.2, 3.0), target=(0.1, 0.05, 0.0))
    scene = phongview.Scene.from_mesh((plane.positions, plane.indices), camera=camera)
    viewer = _viewer_of(display, monkeypatch, scene, size=(900, 600))
    try:
        viewer.draw()
        viewer._on_cursor(viewer.window, 610.0, 250.0)
        viewer._on_button(viewer.window, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
        viewer._on_button(viewer.window, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
        viewer.draw()
        found = viewer.probing.probe
        frame = viewer.frame_scene()
        left = viewer.viewport()[0]
        assert found is not None and found.pixel == (610 - left, 250)
        assert any("point" in line for line in viewer.state.probe)
        assert viewer.renderer.ctx.error == "GL_NO_ERROR"
        mesh = viewer.mesh
    finally:
        viewer.close()
    w, h = frame.render.width, frame.render.height
    x, y = found.pixel
    ndc = np.array([(x + 0.5) / w * 2 - 1, 1 - (y + 0.5) / h * 2])
    world_from_clip = np.linalg.inv(clip_from_world(frame.camera, mesh.view_bounds, w, h))
    near, far = (world_from_clip @ np.r_[ndc, z, 1.0] for z in (-1.0, 1.0))
    near, far = near[:3] / near[3], far[:3] / far[3]
    t = near[2] / (near[2] - far[2])  # where the ray meets z = 0
    expected = near + t * (far - near)
    extent = np.linalg.norm(np.subtract(*mesh.view_bounds))
    assert np.linalg.norm(np.asarray(found.point) - expected) <= 1e-6 * extent


def test_the_split_view_shows_two_modes_beside_a_draggable_divider(needs_gl, display,
                                                                    monkeypatch):
    """Left of the divider the scene's own shading, right of it the chosen mode: each side
    the renderer's image of that mode at the view's size; dragging the divider moves it."""
    import glfw

    scene = phongview.Scene.from_mesh(MODELS / "sphere.obj", msaa=0)
    viewer = _viewer_of(display, monkeypatch, scene, size=(800, 500))
    try:
        viewer.state.split = "flat"
        viewer.draw()
        left, _, width, _ = viewer.viewport()
        frame = viewer.frame_scene()
        phong = viewer.renderer.render(frame, viewer.mesh)
        flat = viewer.renderer.render(dataclasses_replace_shading(frame, "flat"), viewer.mesh)
        viewer.draw()
        window = xdo(display, "search", "--name", "phongview").split()[0]
        shown = grab(display, window)[..., :3].astype(int)
        cut = round(width * viewer.divider)
        view = shown[:, left:left + width]
        assert np.abs(view[:, :cut - 2] - phong[:, :cut - 2, :3]).max() <= BOUND_LSB
        assert np.abs(view[:, cut + 2:] - flat[:, cut + 2:, :3]).max() <= BOUND_LSB
        assert not np.array_equal(phong, flat)
        x = viewer._divider_x()  # drag the divider to a quarter of the view
        viewer._on_cursor(viewer.window, x, 200.0)
        viewer._on_button(viewer.window, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
        viewer._on_cursor(viewer.window, left + width / 4, 200.0)
        viewer._on_button(viewer.window, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
        assert abs(viewer.divider - 0.25) < 0.01 and viewer.camera == frame.camera
    finally:
        viewer.close()


def dataclasses_replace_shading(scene, mode):
    import dataclasses

    return dataclasses.replace(scene, render=dataclasses.replace(scene.render, shading=mode))


def test_the_split_views_error_side_is_the_still_frames_error_against_the_reference(
        needs_gl, display, monkeypatch):
    from phongview.gl.uniforms import read_back
    from phongview.model.reference import render_reference
    from phongview.ui.view3d import ERROR_SCALE

    scene = phongview.Scene.from_mesh(MODELS / "sphere.obj", msaa=0)
    viewer = _viewer_of(display, monkeypatch, scene, size=(600, 400))
    try:
        viewer.state.split = "error"
        viewer.draw()
        with viewer.renderer.ctx:
            drawn, error = (read_back(t) for t in viewer.view.kept.targets)
        frame = viewer.frame_scene()
        ref = render_reference(frame, viewer.mesh)
    finally:
        viewer.close()
    expected = np.abs(drawn[..., :3].astype(int) - ref.rgba[..., :3].astype(int)).max(-1)
    assert np.array_equal(error[..., 0], np.clip(expected * (255 // ERROR_SCALE), 0, 255))
    assert error[..., 0][interior(ref.covered)].max() <= BOUND_LSB * (255 // ERROR_SCALE)


def test_the_aids_keys_ctrl_drag_pick_and_measure(needs_gl, display, monkeypatch):
    """E, G, X and C switch the aids (the still frame is then render()'s image of the view's
    scene); Ctrl-drag moves the section plane along its normal; a click picks the point on
    the model; two shift-clicks measure the distance between their points."""
    import glfw

    from phongview.model.aids import clip_plane
    from phongview.model.pick import distance

    scene = phongview.Scene.from_mesh(sphere_arrays())
    viewer = _viewer_of(display, monkeypatch, scene, size=(900, 600))
    try:
        viewer.draw()
        for key in (glfw.KEY_E, glfw.KEY_G, glfw.KEY_X, glfw.KEY_C):
            viewer._on_key(viewer.window, key, 0, glfw.PRESS, 0)
        aids = viewer.scene.aids
        assert (aids.edges, aids.grid, aids.axes, aids.clip) == ("all", True, True, "x")
        viewer._on_key(viewer.window, glfw.KEY_E, 0, glfw.PRESS, 0)
        assert viewer.scene.aids.edges == "feature"
        from phongview.gl.uniforms import read_back

        viewer.draw()  # the full frame (before its refinement)
        with viewer.renderer.ctx:
            shown = read_back(viewer.view.kept.targets[0])
        with phongview.Renderer() as renderer:
            expected = renderer.render(viewer.frame_scene(), viewer.mesh)
        assert np.array_equal(shown, expected), f"{(shown != expected).any(-1).sum()} differ"
        before = clip_plane(viewer.scene.aids, viewer.mesh.view_bounds)
        viewer._on_cursor(viewer.window, 600.0, 300.0)
        viewer._on_button(viewer.window, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, glfw.MOD_CONTROL)
        viewer._on_cursor(viewer.window, 600.0, 240.0)
        viewer._on_button(viewer.window, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
        after = clip_plane(viewer.scene.aids, viewer.mesh.view_bounds)
        assert np.allclose(after[:3], before[:3]) and after[3] > before[3]
        viewer._on_key(viewer.window, glfw.KEY_C, 0, glfw.PRESS, 0)  # the section off
        viewer.draw()
        left = viewer.viewport()[0]
        centre = (left + (900 - left) / 2, 300.0)
        viewer._on_cursor(viewer.window, *centre)
        viewer._on_button(viewer.window, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
        viewer._on_button(viewer.window, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
        assert viewer.state.pick and "nearest vertex" in viewer.state.pick[1]
        for point in (centre, (centre[0] + 40, centre[1] - 30)):
            viewer._on_cursor(viewer.window, *point)
            viewer._on_button(viewer.window, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, glfw.MOD_SHIFT)
            viewer._on_button(viewer.window, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE,
                              glfw.MOD_SHIFT)
        first, second = viewer.picking.marked
        assert viewer.state.measure.startswith(f"distance {distance(first, second):.6g}")
        assert distance(first, second) > 0.1
        viewer.draw()
        assert viewer.renderer.ctx.error == "GL_NO_ERROR"
    finally:
        viewer.close()


def test_a_still_frame_is_refined_to_the_samples_image_and_a_move_stops_it(
        needs_gl, display, monkeypatch):
    """After the full frame, a jittered pass a frame, averaged: after N of them the view is
    ``render --samples N``'s image, and the status says how far it is; moving stops it. The
    panel's opacity slider makes the model transparent."""
    from phongview.gl.uniforms import read_back
    from phongview.ui.view3d import SETTLE_S

    scene = phongview.Scene.from_mesh(sphere_arrays(), samples=4)
    viewer = _viewer_of(display, monkeypatch, scene, size=(700, 500))
    try:
        viewer.draw()  # the full frame
        assert viewer.view.settles_in() == 0.0  # more to do at once
        for k in range(1, 5):
            viewer.draw()
            assert f"refining {k}/4" in viewer.state.level
        assert viewer.view.settles_in() is None  # done: idle
        with viewer.renderer.ctx:
            shown = read_back(viewer.view.kept.targets[0])
        with phongview.Renderer() as renderer:
            expected = renderer.render(viewer.frame_scene(), viewer.mesh)
        assert np.abs(shown.astype(int) - expected.astype(int)).max() <= 1
        _orbit_in_process(viewer, dx=40, steps=2)
        assert viewer.view.refining is None
        viewer.scene = viewer.scene.with_settings(material={"opacity": 0.4})
        time.sleep(SETTLE_S)
        viewer.draw()
        assert viewer.renderer.ctx.error == "GL_NO_ERROR"
    finally:
        viewer.close()
