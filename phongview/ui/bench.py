"""``phongview bench --viewer``: the viewer in a real glfw window (under a private Xvfb where
there is no display), orbited by a scripted drag, with its frame log read back.

For each model: frames a second while orbiting (the 3D frames the log records over a
3-second drag), the panel-only redraw's time (a frame whose view is unchanged), the still
frame's time (the full frame after the motion stops), and the split of the frames' time
into the mesh draw, the MSAA resolve, the panel and the swap.
"""

from __future__ import annotations

import contextlib
import json
import os
import select
import shutil
import statistics
import subprocess
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from phongview.errors import PhongviewError

WINDOW = (1280, 800)
DRAG_S = 3.0
DRAG_PX_PER_S = 400.0  # a brisk orbit: a full turn in about 2 s at the orbit's rate
SHARED_BUNNY = Path("models") / "common3d" / "stanford-bunny.obj"


def _bunny() -> Path | None:
    """The Stanford bunny of ``../shared`` beside the checkout (or the current folder)."""
    here = Path(__file__).resolve()
    for root in (*here.parents, Path.cwd(), *Path.cwd().parents):
        found = root / "shared" / SHARED_BUNNY
        if found.is_file():
            return found
    return None


def _models() -> list[tuple[str, Any]]:
    """(name, what Scene.from_mesh takes) of the bench's models."""
    import trimesh

    from phongview.resources import asset_dir

    models: list[tuple[str, Any]] = [("cow (5.9k faces)", asset_dir() / "cow.obj")]
    bunny = _bunny()
    if bunny is not None:
        models.append(("bunny (69k faces)", bunny))
    models.append(("sphere (1.31M faces)", trimesh.creation.icosphere(subdivisions=8)))
    return models


@contextlib.contextmanager
def _display() -> Iterator[None]:
    """A display for the window: the one there is, or a private Xvfb for the run."""
    if os.environ.get("DISPLAY"):
        yield
        return
    if shutil.which("Xvfb") is None:
        raise PhongviewError("bench --viewer needs a display, or Xvfb to make one "
                             "(apt-get install xvfb)")
    read, write = os.pipe()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0",
                               f"{WINDOW[0] + 64}x{WINDOW[1] + 64}x24", "-nolisten", "tcp"],
                              pass_fds=(write,), stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as ready:
        number = ready.readline().strip() if select.select([ready], [], [], 30)[0] else ""
    try:
        if not number:
            raise PhongviewError("Xvfb did not start")
        os.environ["DISPLAY"] = f":{number}"
        yield
    finally:
        os.environ.pop("DISPLAY", None)
        server.terminate()
        server.wait(timeout=10)


def _orbit(viewer: Any) -> None:
    """A left drag across the view, ``DRAG_S`` seconds long, a step per frame as a
    window's events come: the cursor where the clock says it is."""
    import glfw

    x0, y0 = viewer.viewport()[0] / 2 + WINDOW[0] / 2, WINDOW[1] / 2
    viewer._on_cursor(viewer.window, x0, y0)
    viewer._on_button(viewer.window, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
    start = time.monotonic()
    while (elapsed := time.monotonic() - start) < DRAG_S:
        viewer._on_cursor(viewer.window, x0 + DRAG_PX_PER_S * elapsed, y0)
        viewer.draw()
    viewer._on_button(viewer.window, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)


def _median(records: list[dict[str, Any]], key: str) -> float | None:
    values = [r[key] for r in records if key in r]
    return round(statistics.median(values), 2) if values else None


def measure(name: str, obj: Any) -> dict[str, Any]:
    """One model's figures (see the module's docstring)."""
    import glfw

    from phongview.scene.data import Scene
    from phongview.ui.view3d import SETTLE_S
    from phongview.ui.viewer import Viewer

    with tempfile.TemporaryDirectory() as folder:
        log = Path(folder) / "frames.jsonl"
        viewer = Viewer(Scene.from_mesh(obj), None, None, size=WINDOW, frame_log=log)
        try:
            for _ in range(3):  # programs compiled, uploads made, ImGui settled
                viewer.draw()
            time.sleep(0.5)  # the simplified mesh, made on a thread
            mark = len(log.read_text().splitlines())
            _orbit(viewer)
            moving = [json.loads(line) for line in log.read_text().splitlines()[mark:]]
            time.sleep(SETTLE_S)
            viewer.draw()  # the full frame
            while viewer.view.settles_in() is not None:  # its refinement, a pass a frame
                viewer.draw()
            refined = len(log.read_text().splitlines()) - mark - len(moving) - 1
            for _ in range(20):  # panel-only frames
                viewer.draw()
            glfw.poll_events()
            after = [json.loads(line) for line in log.read_text().splitlines()[mark:]]
        finally:
            viewer.close()
    views = [r for r in moving if r["view"]]
    still = after[len(moving)]
    refining = after[len(moving) + 1:len(moving) + 1 + refined]
    panel = after[len(moving) + 1 + refined:]
    span = views[-1]["t"] - views[0]["t"] if len(views) > 1 else 0.0
    return {
        "model": name, "window": f"{WINDOW[0]}x{WINDOW[1]}",
        "orbit_fps": round((len(views) - 1) / span, 1) if span > 0 else 0.0,
        "orbit_levels": sorted({r["level"] for r in views}),
        "orbit_frame_ms": _median(views, "ms"), "orbit_mesh_ms": _median(views, "mesh_ms"),
        "orbit_resolve_ms": _median(views, "resolve_ms"),
        "orbit_panel_ms": _median(views, "panel_ms"), "orbit_swap_ms": _median(views, "swap_ms"),
        "still_ms": still["ms"], "still_full": still["full"],
        "still_mesh_ms": still.get("mesh_ms"), "still_resolve_ms": still.get("resolve_ms"),
        "panel_only_ms": _median(panel, "ms"),
        "refine_passes": len(refining), "refine_pass_ms": _median(refining, "ms"),
    }


def run_viewer_bench(json_path: str | None = None) -> str:
    """Every model's figures as a table (and JSON lines at ``json_path``)."""
    with _display():
        rows = [measure(name, obj) for name, obj in _models()]
    if json_path:
        from phongview.io.atomic import write_atomic

        write_atomic(Path(json_path), "".join(json.dumps(r) + "\n" for r in rows).encode())
    return _table(rows)


def _table(rows: list[dict[str, Any]]) -> str:
    head = (f"{'model':<22}{'orbit fps':>10}{'frame':>8}{'mesh':>7}{'resolve':>8}"
            f"{'panel':>7}{'swap':>6}{'still':>8}{'refine':>7}{'panel-only':>11}  levels while "
            "orbiting")
    lines = [f"viewer, window {WINDOW[0]}x{WINDOW[1]}, panel shown; times in ms (medians); "
             "refine: a pass of the still frame's refinement",
             head]
    for r in rows:
        def ms(key: str, r: dict[str, Any] = r) -> str:
            return "-" if r[key] is None else f"{r[key]:.1f}"

        lines.append(f"{r['model']:<22}{r['orbit_fps']:>10.1f}{ms('orbit_frame_ms'):>8}"
                     f"{ms('orbit_mesh_ms'):>7}{ms('orbit_resolve_ms'):>8}"
                     f"{ms('orbit_panel_ms'):>7}{ms('orbit_swap_ms'):>6}{r['still_ms']:>8.1f}"
                     f"{ms('refine_pass_ms'):>7}{ms('panel_only_ms'):>11}  "
                     f"{'; '.join(r['orbit_levels'])}")
    return "\n".join(lines)
