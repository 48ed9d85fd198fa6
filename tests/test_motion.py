"""Turntables and camera paths: frames equal single renders, clips decode to their frames,
framing holds for the whole turn, and a failed encode leaves nothing behind."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from re import escape as re_escape

import numpy as np
import pytest
from PIL import Image, ImageSequence

import phongview
from phongview.gl.clips import render_frames, turntable_for, write_clip
from phongview.io.loading import load_mesh
from phongview.model.motion import keyframe_cameras

MODELS = Path(__file__).parent / "models"
MESH = MODELS / "featuretype.STL"
FRAMES = 8
SIZE = (96, 72)
#: The widest frame of a turntable fills at least this share of the width or height.
MIN_TURN_COVERAGE = 0.6


def _scene(**extra) -> phongview.Scene:
    return phongview.Scene.from_mesh(MESH, width=SIZE[0], height=SIZE[1], msaa=0,
                                     background=(0.0, 0.0, 0.0), **extra)


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "phongview", *args], capture_output=True,
                          text=True, timeout=300)


def test_png_frames_equal_single_renders(needs_gl, gl, tmp_path):
    cams = tmp_path / "cams.json"
    proc = cli("render", str(MESH), "--turntable", str(FRAMES), "--size", "96x72", "--msaa",
               "0", "-o", str(tmp_path / "f" / "%03d.png"), "--cameras-out", str(cams), "-q")
    assert proc.returncode == 0, proc.stderr
    cameras = json.loads(cams.read_text())
    assert len(cameras) == FRAMES and len(list((tmp_path / "f").iterdir())) == FRAMES
    scene = phongview.Scene.from_mesh(MESH, width=96, height=72, msaa=0)
    for k, camera in enumerate(cameras):
        frame = np.asarray(Image.open(tmp_path / "f" / f"{k:03d}.png").convert("RGBA"))
        single = gl.render(scene, camera=phongview.Camera(**camera))
        assert np.array_equal(frame, single), f"frame {k}"


@pytest.mark.parametrize(("color_space", "transparent"),
                         [("srgb", False), ("linear", False), ("srgb", True)])
def test_png_frames_through_ffmpeg_or_pillow_are_the_same_image(gl, tmp_path, monkeypatch,
                                                                 color_space, transparent):
    """Numbered PNG frames go through FFmpeg's encoder where PyAV is installed (twice as
    fast as Pillow's) and through Pillow otherwise: the same pixels, odd sizes included, RGB
    where nothing is transparent and RGBA on a transparent background, and the colour chunks
    ``write_image`` writes (sRGB, or gAMA 1.0 for linear)."""
    pytest.importorskip("av")
    scene = _scene(color_space=color_space).with_settings(width=97, height=71,
                                                          transparent=transparent)
    mesh = load_mesh(scene.mesh)
    cameras = turntable_for(scene, mesh, 3)
    write_clip(gl, scene, mesh, cameras, tmp_path / "ffmpeg" / "%d.png")
    monkeypatch.setitem(sys.modules, "av", None)
    write_clip(gl, scene, mesh, cameras, tmp_path / "pillow" / "%d.png")
    for k in range(3):
        a, b = (Image.open(tmp_path / kind / f"{k}.png") for kind in ("ffmpeg", "pillow"))
        assert a.mode == b.mode == ("RGBA" if transparent else "RGB")
        assert np.array_equal(np.asarray(a), np.asarray(b))
        if color_space == "srgb":
            assert "srgb" in a.info and "srgb" in b.info
        else:
            assert a.info.get("gamma") == b.info.get("gamma") == 1.0
            assert "srgb" not in a.info
        assert a.info.get("dpi", (1, 1))[0] == a.info.get("dpi", (1, 1))[1]  # square pixels


def test_numbered_frames_of_changing_size_keep_their_size(tmp_path):
    """One encoder a size: FFmpeg's would rescale a frame of another size to the first's."""
    from phongview.io.video import open_clip

    frames = [np.full((h, w, 4), 200, np.uint8) for h, w in ((6, 10), (8, 8), (6, 10))]
    with open_clip(tmp_path / "f" / "%d.png", transparent=True) as clip:  # RGBA kept
        for frame in frames:
            clip.add(frame)
    for k, frame in enumerate(frames):
        assert np.array_equal(np.asarray(Image.open(tmp_path / "f" / f"{k}.png")), frame)


def test_every_frame_holds_the_model_and_the_widest_fills(gl):
    scene = _scene()
    mesh = load_mesh(scene.mesh)
    fills = []
    for view in ("iso", "front", "top"):
        for camera in turntable_for(scene.with_settings(view=view), mesh, 12):
            covered = np.any(gl.render(scene, mesh, camera=camera)[..., :3] != 0, axis=-1)
            assert not np.r_[covered[0], covered[-1], covered[:, 0], covered[:, -1]].any()
            rows, cols = np.nonzero(covered)
            fills.append(max((np.ptp(cols) + 1) / SIZE[0], (np.ptp(rows) + 1) / SIZE[1]))
        assert max(fills[-12:]) >= MIN_TURN_COVERAGE, (view, max(fills[-12:]))
    distances = {round(float(np.linalg.norm(np.subtract(c.position, c.target))), 9)
                 for c in turntable_for(scene, mesh, 12)}
    assert len(distances) == 1  # one distance for the whole turn


@pytest.mark.parametrize("suffix", [".gif", ".webp", ".mp4"])
def test_clips_decode_to_their_frames(gl, tmp_path, suffix):
    scene = _scene()
    mesh = load_mesh(scene.mesh)
    cameras = turntable_for(scene, mesh, FRAMES)
    out = tmp_path / f"spin{suffix}"
    write_clip(gl, scene, mesh, cameras, out, fps=24)
    if suffix == ".mp4":
        av = pytest.importorskip("av")
        with av.open(str(out)) as container:
            decoded = [f.to_ndarray(format="rgb24") for f in container.decode(video=0)]
        assert len(decoded) == FRAMES and decoded[0].shape == (72, 96, 3)
        return
    image = Image.open(out)
    decoded, shown = [], 0
    for frame in ImageSequence.Iterator(image):
        decoded.append(np.asarray(frame.convert("RGB")))
        shown += frame.info["duration"]
    assert len(decoded) == FRAMES and decoded[0].shape == (72, 96, 3)
    assert image.info.get("loop") == 0  # loops forever
    # The frames keep to their times k / fps (GIF counts hundredths: 40, 40, 50, ...).
    assert abs(shown - 1000 * FRAMES / 24) <= (10 if suffix == ".gif" else 1)
    if suffix == ".webp":  # lossless: frame k is the render
        frames: list[np.ndarray] = []
        render_frames(gl, scene, mesh, cameras, frames.append)
        for k in range(FRAMES):
            assert np.array_equal(decoded[k], frames[k][..., :3]), k


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="per-thread nice is Linux's")
def test_the_encoder_runs_on_what_the_renderer_leaves_idle(gl, tmp_path, monkeypatch):
    """The encoding thread, and the frame writer's threads it starts, run nicer than the
    renderer, so they do not preempt llvmpipe's raster threads; the rendering thread keeps
    its own priority."""
    import threading

    from phongview.gl.clips import ENCODER_NICENESS

    own = os.getpriority(os.PRIO_PROCESS, 0)
    scene = _scene()
    mesh = load_mesh(scene.mesh)
    nice: list[int] = []
    render_frames(gl, scene, mesh, turntable_for(scene, mesh, 2),
                  lambda frame: nice.append(os.getpriority(os.PRIO_PROCESS, 0)))
    assert nice == [min(19, own + ENCODER_NICENESS)] * 2
    assert os.getpriority(os.PRIO_PROCESS, 0) == own

    import phongview.io.video as video

    writes: list[tuple[int, str]] = []
    write = video._Numbered._write

    def recording(self, out, rgba):
        writes.append((os.getpriority(os.PRIO_PROCESS, 0), threading.current_thread().name))
        write(self, out, rgba)

    monkeypatch.setattr(video._Numbered, "_write", recording)
    write_clip(gl, scene, mesh, turntable_for(scene, mesh, 4), tmp_path / "f" / "%d.png")
    assert len(writes) == 4
    assert all(n == min(19, own + ENCODER_NICENESS) and name.startswith("phongview-frame")
               for n, name in writes)
    assert not [t for t in threading.enumerate() if t.name.startswith("phongview-frame")]


@pytest.mark.parametrize("suffix", [".gif", ".webp", ".mp4", "/%04d.png"])
def test_a_failed_encode_leaves_nothing(gl, tmp_path, suffix, monkeypatch):
    if suffix == ".mp4":
        pytest.importorskip("av")
    scene = _scene()
    mesh = load_mesh(scene.mesh)
    calls = {"n": 0}
    original = gl.render

    def flaky(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 4:
            raise KeyboardInterrupt  # Ctrl+C in the middle of the clip
        return original(*args, **kwargs)

    monkeypatch.setattr(gl, "render", flaky)
    out = tmp_path / "clip" / f"spin{suffix}" if suffix[0] != "/" else tmp_path / "fr" / "%04d.png"
    if suffix[0] != "/":
        out.parent.mkdir()
    with pytest.raises(KeyboardInterrupt):
        write_clip(gl, scene, mesh, turntable_for(scene, mesh, FRAMES), out)
    assert calls["n"] == 4
    leftovers = list(tmp_path.rglob("*"))
    assert all(p.is_dir() for p in leftovers), leftovers  # no file, partial or temporary


def test_a_frame_that_fails_on_an_encoding_thread_fails_the_clip(gl, tmp_path, monkeypatch):
    """Numbered frames are encoded on threads of the writer's own: a failure there is
    raised by the clip, and no frame is left behind."""
    import phongview.io.video as video

    assert video.FRAME_THREADS >= 1
    scene = _scene()
    mesh = load_mesh(scene.mesh)
    write = video._Numbered._write

    def failing(self, out, rgba):
        if out.name == "0005.png":
            raise OSError("No space left on device")
        write(self, out, rgba)

    monkeypatch.setattr(video._Numbered, "_write", failing)
    with pytest.raises(OSError, match="No space"):
        write_clip(gl, scene, mesh, turntable_for(scene, mesh, FRAMES),
                   tmp_path / "fr" / "%04d.png")
    assert not (tmp_path / "fr").exists()


def test_abandoned_frames_in_flight_leave_nothing_even_under_a_second_ctrl_c(tmp_path,
                                                                               monkeypatch):
    """``abort`` while frames are still being written into a folder that was already there:
    it waits for the frame threads (a file removed while one still writes it would come
    back), and a Ctrl+C during that wait is raised after the frames are gone. A writer
    abandoned or finished takes no more frames."""
    import concurrent.futures
    import threading
    import time
    from concurrent.futures import ThreadPoolExecutor

    import phongview.io.video as video

    write = video._Numbered._write

    def slow(self, out, rgba):
        time.sleep(0.05)
        write(self, out, rgba)

    class Interrupted(ThreadPoolExecutor):
        interrupts = 1

        def shutdown(self, wait=True, *, cancel_futures=False):
            if Interrupted.interrupts:
                Interrupted.interrupts -= 1
                raise KeyboardInterrupt  # Ctrl+C again, while the threads are joined
            super().shutdown(wait=wait, cancel_futures=cancel_futures)

    monkeypatch.setattr(video._Numbered, "_write", slow)
    monkeypatch.setattr(concurrent.futures, "ThreadPoolExecutor", Interrupted)
    folder = tmp_path / "frames"
    folder.mkdir()
    writer = video.open_clip(folder / "%d.png")
    for _ in range(3):
        writer.add(np.full((8, 8, 4), 90, np.uint8))
    with pytest.raises(KeyboardInterrupt):
        writer.abort()
    assert folder.is_dir() and list(folder.iterdir()) == []
    assert not [t for t in threading.enumerate() if t.name.startswith("phongview-frame")]
    with pytest.raises(phongview.PhongviewError, match="already finished"):
        writer.add(np.zeros((8, 8, 4), np.uint8))


def test_an_interrupted_clip_keeps_the_earlier_frames_it_would_have_replaced(gl, tmp_path,
                                                                             caplog):
    """Frames are staged and moved into place at the end: a clip interrupted over an
    earlier one leaves the earlier frames as they were, a finished one replaces them (and
    says which frames after its last are still the earlier clip's)."""
    scene = _scene()
    mesh = load_mesh(scene.mesh)
    pattern = tmp_path / "fr" / "%04d.png"
    write_clip(gl, scene, mesh, turntable_for(scene, mesh, 6), pattern)
    before = {p.name: p.read_bytes() for p in (tmp_path / "fr").iterdir()}
    assert sorted(before) == [f"{k:04d}.png" for k in range(6)]

    original = gl.render
    calls = {"n": 0}

    def interrupted(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return original(*args, **kwargs)

    gl.render = interrupted
    try:
        with pytest.raises(KeyboardInterrupt):
            write_clip(gl, scene, mesh, turntable_for(scene, mesh, 4, elevation_deg=50.0),
                       pattern)
    finally:
        gl.render = original
    assert {p.name: p.read_bytes() for p in (tmp_path / "fr").iterdir()} == before

    write_clip(gl, scene, mesh, turntable_for(scene, mesh, 4, elevation_deg=50.0), pattern)
    after = {p.name: p.read_bytes() for p in (tmp_path / "fr").iterdir()}
    assert sorted(after) == sorted(before)  # nothing staged is left
    assert all(after[f"{k:04d}.png"] != before[f"{k:04d}.png"] for k in range(4))
    assert after["0004.png"] == before["0004.png"]
    assert "frames from 4 on are an earlier clip's" in caplog.text


def test_a_frame_pattern_has_one_number_in_the_file_name(tmp_path):
    from phongview.io.video import open_clip

    with pytest.raises(phongview.PhongviewError, match="one frame number"):
        open_clip(tmp_path / "%d%d.png")
    (tmp_path / "afile").write_text("x")  # found by a new-user trial: an internal error
    with pytest.raises(phongview.PhongviewError, match="afile is a file"):
        open_clip(tmp_path / "afile" / "%02d.png")
    assert [p.name for p in tmp_path.iterdir()] == ["afile"]  # nothing staged beside it


def test_a_still_webp_and_bad_clip_flags(needs_gl, tmp_path):
    """``-o x.webp`` alone is one image (a .gif or .mp4 alone is a turntable); a bad --fps is
    one line, before any work."""
    proc = cli("render", str(MESH), "--size", "96x72", "-o", str(tmp_path / "s.webp"), "-q")
    assert proc.returncode == 0, proc.stderr
    assert getattr(Image.open(tmp_path / "s.webp"), "n_frames", 1) == 1
    for flag, value in (("--fps", "0"), ("--fps", "-2"), ("--fps", "1e9"), ("--fps", "x"),
                        ("--turns", "nan"), ("--turns", "inf"), ("--turns", "y"),
                        ("--turns", "-inf"), ("--elevation", "-inf")):  # values, not flags
        proc = cli("render", str(MESH), "--turntable", "4", flag, value, "-o",
                   str(tmp_path / "t.gif"))
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and f"argument {flag}" in lines[0], lines
    assert not (tmp_path / "t.gif").exists()
    with pytest.raises(phongview.PhongviewError, match="turns"):  # and from Python
        phongview.turntable(MESH, frames=2, turns=float("nan"), width=8, height=8)
    for elevation in (95, float("nan")):  # the CLI's range, not a silent clamp
        with pytest.raises(phongview.PhongviewError, match="elevation: expected degrees"):
            phongview.turntable(MESH, frames=2, elevation=elevation, width=8, height=8)
    from phongview.io.video import open_clip

    with pytest.raises(phongview.PhongviewError, match="fps"):  # the API's path too
        open_clip(tmp_path / "t.gif", fps=0)
    # Numbered frames get their own folder made, as an image's folder must exist already.
    with pytest.raises(phongview.PhongviewError, match="does not exist"):
        open_clip(tmp_path / "missing" / "deep" / "%03d.png")
    open_clip(tmp_path / "frames" / "%03d.png").abort()
    assert not (tmp_path / "missing").exists() and not (tmp_path / "frames").exists()


def test_mp4_without_pyav_is_one_line(tmp_path, monkeypatch, capsys):
    from phongview.cli.main import main

    monkeypatch.setitem(sys.modules, "av", None)
    assert main(["render", str(MESH), "--turntable", "4", "-o", str(tmp_path / "s.mp4")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "phongview[video]" in err[0]
    assert not list(tmp_path.iterdir())


def test_a_camera_path_passes_through_its_keyframes(tmp_path, needs_gl):
    keys = [phongview.Camera(position=(3.0, 0.0, 0.0)), phongview.Camera(position=(0.0, 1.0, 3.0)),
            phongview.Camera(position=(-3.0, 2.0, 0.0))]
    path = keyframe_cameras(keys, 9)  # frames 0, 4, 8 are the keys
    for frame, key in ((0, 0), (4, 1), (8, 2)):
        assert np.allclose(path[frame].position, keys[key].position)
    steps = np.linalg.norm(np.diff([c.position for c in path], axis=0), axis=1)
    assert steps.max() < 2.5 * steps.min()  # smooth: no jumps
    cams = tmp_path / "keys.json"
    cams.write_text(json.dumps([{"phongview": {"position": list(k.position),
                                               "target": [0, 0, 0]}} for k in keys]))
    out = tmp_path / "fly.webp"
    proc = cli("render", str(MESH), "--path", str(cams), "--turntable", "6", "--size", "64x48",
               "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    assert len(list(ImageSequence.Iterator(Image.open(out)))) == 6


def test_a_camera_path_eases_the_field_of_view_between_keyframes():
    """Found by a new-user trial: fov 45, 45, 30 held 45 to the last frame, then jumped."""
    keys = [phongview.Camera(position=(3.0, 0.0, 0.0), fov_y=45.0),
            phongview.Camera(position=(0.0, 1.0, 3.0), fov_y=45.0),
            phongview.Camera(position=(-3.0, 2.0, 0.0), fov_y=30.0)]
    fov = np.array([c.fov_y for c in keyframe_cameras(keys, 13)])  # keys at frames 0, 6, 12
    assert fov[0] == fov[6] == 45.0 and fov[12] == 30.0
    assert np.all(np.diff(fov[6:]) < 0) and np.all((fov >= 30.0) & (fov <= 45.0))
    assert np.abs(np.diff(fov)).max() < 4.0  # eased: no jump


def test_the_api_turntable(needs_gl, tmp_path):
    frames = phongview.turntable(MESH, frames=5, width=40, height=30)
    assert len(frames) == 5 and frames[0].shape == (30, 40, 4)
    assert not np.array_equal(frames[0], frames[2])
    out = tmp_path / "t.gif"
    assert phongview.turntable(MESH, frames=3, output=out, width=40, height=30) is None
    assert len(list(ImageSequence.Iterator(Image.open(out)))) == 3


def test_the_renderer_waits_for_the_gl_with_the_gil_released(gl):
    """moderngl holds the GIL in every call, and llvmpipe finishes the draw inside the one
    that binds the samples for the MSAA resolve: the Renderer waits through its own ctypes
    glFinish (which releases the GIL) before the resolve and before the read, so an encoding
    thread runs meanwhile."""
    assert gl._gl_finish is not None
    steps: list[str] = []
    finish, resolve = gl._gl_finish, gl._resolve
    gl._gl_finish = lambda: (steps.append("wait"), finish())[1]
    gl._resolve = lambda *a, **k: (steps.append("resolve"), resolve(*a, **k))[1]
    try:
        gl.render(_scene().with_settings(msaa=4))
    finally:
        gl._gl_finish, gl._resolve = finish, resolve
    assert steps == ["wait", "resolve", "wait"]


def test_sigterm_stops_a_clip_as_ctrl_c_does(needs_gl, tmp_path):
    """``kill``, ``timeout`` and CI cancellation send SIGTERM: the clip stops as on Ctrl+C,
    leaves no frame, and exits 128 + 15."""
    import signal
    import time

    proc = subprocess.Popen([sys.executable, "-m", "phongview", "render", str(MESH),
                             "--turntable", "5000", "--size", "96x72", "--msaa", "0", "-o",
                             str(tmp_path / "fr" / "%04d.png")], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    end = time.monotonic() + 120
    while not any(p.is_file() for p in tmp_path.rglob("*")):  # frames are being written
        assert proc.poll() is None and time.monotonic() < end, proc.communicate()
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    assert stderr.strip().splitlines()[-1] == "phongview: error: stopped by SIGTERM"
    assert not [p for p in tmp_path.rglob("*") if p.is_file()]


def test_clip_flags_on_a_still_image_say_they_are_not_used(needs_gl, tmp_path):
    proc = cli("render", str(MESH), "--size", "32x24", "--cameras-out", str(tmp_path / "c.json"),
               "--dither", "-o", str(tmp_path / "x.png"))
    assert proc.returncode == 0 and (tmp_path / "x.png").is_file()
    assert "--cameras-out is for clips" in proc.stderr and "--dither is for clips" in proc.stderr
    proc = cli("render", str(MESH), "--size", "32x24", "--elevation", "80", "--turns", "2",
               "--fps", "12", "-o", str(tmp_path / "y.png"))  # were silently ignored
    assert proc.returncode == 0 and all(f"{flag} is for clips" in proc.stderr
                                        for flag in ("--elevation", "--turns", "--fps"))


def test_clips_of_absurd_lengths_are_one_line_before_any_work(tmp_path):
    """A --duration in the wrong unit once ran for ten minutes and filled 3.6 GB; an
    infinite one was an internal error; a .gif that would not fit in memory is refused."""
    cases = [(["--turntable", "99999999999", "-o", "a.gif"], "1 to 1,000,000 frames"),
             (["--duration", "inf", "-o", "a.gif"], "a positive number of seconds"),
             (["--duration", "0", "-o", "a.gif"], "a positive number of seconds"),
             (["--turntable", "4", "--elevation", "90", "-o", "a.gif"], "from -89 to 89"),
             (["--duration", "1e9", "-o", "a.mp4"], "30,000,000,000 frames"),
             (["--duration", "600", "--size", "800x600", "-o", "a.gif"], "32.2 GiB"),
             (["--turntable", "24", "--duration", "2", "-o", "a.gif"], "give one"),
             (["--turntable", "4", "--elevation", "nan", "-o", "a.gif"], "from -89 to 89")]
    for args, says in cases:
        proc = subprocess.run([sys.executable, "-m", "phongview", "render", str(MESH), *args],
                              capture_output=True, text=True, timeout=60, cwd=tmp_path)
        assert proc.returncode != 0 and proc.stderr.count("\n") == 1, proc.stderr
        assert says in proc.stderr, proc.stderr
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(phongview.PhongviewError, match="whole number"):
        phongview.turntable(MESH, frames=2.5)


def test_a_refused_vector_shows_its_numbers_as_numbers():
    with pytest.raises(phongview.PhongviewError, match=r"got \(nan, 0, 1\.5\)$"):
        phongview.Camera(position=np.array([np.nan, 0.0, 1.5]))


def test_a_scenes_own_camera_starts_the_turntable():
    """Found by a new-user trial: the turn started from the automatic view, not the scene's
    camera. It starts from the camera's direction and field of view (framed at one distance,
    as the viewer's record does)."""
    from phongview.geometry import shapes
    from phongview.gl.clips import turntable_for

    mesh = shapes.icosphere(2)
    camera = phongview.Camera(position=(4.0, 1.0, 0.5), target=(0.0, 0.0, 0.0), fov_y=30.0)
    scene = phongview.Scene(camera=camera)
    first = turntable_for(scene, mesh, 8)[0]
    ahead = np.subtract(first.position, first.target)
    assert np.allclose(ahead / np.linalg.norm(ahead), np.array(camera.position) / np.linalg.norm(
        camera.position), atol=1e-9)
    assert first.fov_y == 30.0
    auto = turntable_for(scene.with_settings(view="iso"), mesh, 8)[0]  # --view: automatic
    assert auto.fov_y != 30.0 or not np.allclose(auto.position, first.position)
    z_up = phongview.Scene(camera=phongview.Camera(position=(0.0, -3.0, 1.0), up=(0, 0, 1)))
    turn = turntable_for(z_up, mesh, 8)  # about the camera's own up (found by a review)
    assert all(c.up == (0.0, 0.0, 1.0) for c in turn)
    assert np.allclose([c.position[2] for c in turn], turn[0].position[2])


@pytest.mark.parametrize(("records", "said"), [
    ([{"foo": 1}], "expected an object with position and target"),
    ([{"position": [1, 1, 1]}], "expected an object with position and target"),
    ([{"position": [1, 1, 1], "target": [0, 0, 0], "fovy": 30}],
     "unknown key 'camera[0].fovy' (did you mean 'fov_y'?)"),
    ({"camera_angle_x": 0.7, "frames": [{"transform_matrix": [[1, 0, 0, 0]] * 4}]},
     "a NeRF transforms.json holds no phongview cameras"),
])
def test_a_camera_path_is_checked_before_any_frame(tmp_path, records, said):
    """A path of objects that are not cameras is one line, not a clip of default cameras."""
    from phongview.api.motion import read_camera_path

    path = tmp_path / "cams.json"
    path.write_text(json.dumps(records))
    with pytest.raises(phongview.PhongviewError, match=re_escape(said)):
        read_camera_path(path)


@pytest.mark.parametrize("encoder", ["ffmpeg", "pillow"])
def test_a_transparent_renders_frames_stay_rgba_where_the_model_fills_them(tmp_path,
                                                                          monkeypatch, encoder):
    """RGB or RGBA follows the render's setting, not the pixels: a close-up frame of a
    transparent clip, opaque everywhere, is RGBA like its other frames (a review found a
    mixed sequence)."""
    from phongview.io.output import write_image
    from phongview.io.video import open_clip

    if encoder == "pillow":
        monkeypatch.setitem(sys.modules, "av", None)
    else:
        pytest.importorskip("av")
    opaque = np.full((6, 8, 4), 200, np.uint8)
    opaque[..., 3] = 255
    for transparent, mode in ((True, "RGBA"), (False, "RGB")):
        folder = tmp_path / f"{transparent}"
        with open_clip(folder / "%d.png", transparent=transparent) as clip:
            clip.add(opaque)
        assert Image.open(folder / "0.png").mode == mode
        write_image(folder / "still.png", opaque, transparent=transparent)
        assert Image.open(folder / "still.png").mode == mode


def test_a_camera_paths_count_and_values_are_checked_and_cameras_out_follows_the_clip(
        tmp_path, monkeypatch, capsys):
    """Found by a fuzz run: a path of more cameras than a clip may have frames ran for
    minutes; a camera's bad value did not name its camera; --cameras-out was written before
    the clip, and stayed when the clip failed."""
    import phongview.io.video as video
    from phongview.api.motion import read_camera_path
    from phongview.cli.main import main

    camera = {"position": [0, 0, 3], "target": [0, 0, 0]}
    path = tmp_path / "cams.json"
    path.write_text(json.dumps([camera] * 4))
    monkeypatch.setattr(video, "MAX_FRAMES", 3)
    with pytest.raises(phongview.PhongviewError, match="a clip has 1 to 3 frames, got 4"):
        read_camera_path(path)
    monkeypatch.undo()
    path.write_text(json.dumps([camera, {**camera, "fov_y": 0}]))
    with pytest.raises(phongview.PhongviewError, match=re_escape("camera[1]: camera.fov_y")):
        read_camera_path(path)
    path.write_text(json.dumps([camera] * 2))
    out = tmp_path / "cameras-out.json"
    code = main(["render", str(MESH), "--path", str(path), "--cameras-out", str(out), "-o",
                 str(tmp_path / "missing" / "x.gif")])
    assert code != 0 and not out.exists(), capsys.readouterr().err
