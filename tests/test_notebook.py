"""The notebook view: Python-side events in jupyter_rfb's style (frames captured, pointer and
wheel events injected), and the example notebook run in a real kernel by nbclient."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

import phongview
from phongview.ui.notebook import _hex

pytest.importorskip("jupyter_rfb", reason="the notebook extra is not installed")
ROOT = Path(__file__).resolve().parent.parent
MODELS = Path(__file__).parent / "models"


@pytest.fixture()
def view(needs_gl):
    return phongview.show(MODELS / "featuretype.STL", width=120, height=90, msaa=0)


def test_the_first_frame_is_the_cli_image(view, gl):
    scene = phongview.Scene.from_mesh(MODELS / "featuretype.STL", width=120, height=90, msaa=0)
    assert np.array_equal(view.snapshot(), gl.render(scene))


def test_an_orbit_drag_moves_the_camera_as_the_viewer_does(view):
    from phongview.model.orbit import Orbit, nearest_axis

    before = view.scene.camera
    expected = Orbit.from_camera(before, nearest_axis(before.up)).rotate(30, 10).camera()
    view.handle_event({"event_type": "pointer_down", "x": 50, "y": 40, "button": 1,
                       "modifiers": ()})
    view.handle_event({"event_type": "pointer_move", "x": 80, "y": 50, "buttons": (1,),
                       "modifiers": ()})
    moving = view._frame()
    assert moving.shape[:2] == (45, 60)  # half size while the pointer is down
    view.handle_event({"event_type": "pointer_up", "x": 80, "y": 50, "button": 1,
                       "modifiers": ()})
    assert np.allclose(view.scene.camera.position, expected.position)
    assert view._frame().shape[:2] == (90, 120)  # full quality when released
    view.handle_event({"event_type": "wheel", "dx": 0, "dy": -100, "x": 0, "y": 0})
    far = np.linalg.norm(np.subtract(expected.position, expected.target))
    near = np.linalg.norm(np.subtract(view.scene.camera.position, view.scene.camera.target))
    assert near < far


def test_a_control_change_renders_the_new_scene(view, gl):
    shininess = next(w for w in view.controls.children if w.description == "shininess")
    shininess.value = 500.0
    assert view.scene.material.shininess == 500.0
    assert np.array_equal(view._frame(), gl.render(view.scene))
    shading = next(w for w in view.controls.children if w.description == "shading")
    shading.value = "flat"
    assert view.scene.render.shading == "flat"


def test_a_scene_set_from_code_shows_in_the_controls(view):
    """``view.scene = ...`` moves the controls to it without applying them back; a scene
    with another number of lights gets its own light rows."""
    def control(name):
        return next(w for w in view.controls.children if w.description == name)

    before = view.scene
    view.scene = before.with_settings(material={"diffuse": (0.8, 0.3, 0.2), "shininess": 64.0},
                                      shading="gouraud")
    assert control("k_d").value == _hex((0.8, 0.3, 0.2))
    assert control("shininess").value == 64.0 and control("shading").value == "gouraud"
    assert view.scene.material.diffuse == (0.8, 0.3, 0.2)  # not rounded through the picker
    old_rows = view.controls.children
    view.scene = before.with_settings(lights=before.lights[:1])
    assert [w.description for w in view.controls.children if w.description.endswith(" on")] \
        == ["light 0 on"]
    assert all(w.comm is None for w in old_rows)  # closed, observers and all
    control("light 0 on").value = False  # the rebuilt rows still apply
    assert not view.scene.lights[0].enabled


def test_late_echoes_from_the_page_are_not_edits(view):
    """The page sends back what it was given, rounded and late (seen in JupyterLab: the
    initial 32 came back as 31.99999999999997 after the kernel had set 64). Those are not
    edits, and a late one shows the latest value again; a user's return to an earlier value
    is an edit."""
    def control(name):
        return next(w for w in view.controls.children if w.description == name)

    slider = control("shininess")
    first = view.scene.material.over(view._mesh.surfaces[0].material).shininess
    view.scene = view.scene.with_settings(material={"shininess": 64.0})
    slider.value = first * (1 - 1e-15)  # the late echo of the first value
    assert view.scene.material.shininess == 64.0 and slider.value == 64.0
    slider.value = 64.0 * (1 - 1e-15)   # and of the second
    assert view.scene.material.shininess == 64.0
    for value in (100.0, 64.0, first):  # edits, back to earlier values too
        slider.value = value
        assert view.scene.material.shininess == value
    on, shading, k_d = control("light 0 on"), control("shading"), control("k_d")
    for _ in range(2):  # each way, twice
        on.value = False
        assert not view.scene.lights[0].enabled
        on.value = True
        assert view.scene.lights[0].enabled
    shading.value, shading.value = "flat", "phong"
    assert view.scene.render.shading == "phong"
    k_d.value = "red"  # a name, as the picker takes
    assert view.scene.material.diffuse == pytest.approx((1.0, 0.0, 0.0))
    k_d.value = "#0f0"
    assert view.scene.material.diffuse == pytest.approx((0.0, 1.0, 0.0))


def test_a_burst_of_events_draws_only_a_few_frames(view):
    """jupyter_rfb keeps at most max_buffered_frames in flight: 100 moves, a few frames."""
    canvas = view.canvas
    canvas._has_visible_views = True
    view.handle_event({"event_type": "pointer_down", "x": 0, "y": 0, "button": 1,
                       "modifiers": ()})
    for k in range(100):
        view.handle_event({"event_type": "pointer_move", "x": k, "y": 0, "buttons": (1,),
                           "modifiers": ()})
        canvas._rfb_maybe_draw()  # what jupyter_rfb's scheduler calls; no client acks
    assert 1 <= view.frames_drawn <= canvas.max_buffered_frames


def test_saved_scene_renders_to_the_views_image(view, tmp_path):
    view.scene = view.scene.with_settings(material={"diffuse": (0.9, 0.2, 0.1)})
    view.save(tmp_path / "v.toml")
    assert np.array_equal(np.asarray(phongview.render(tmp_path / "v.toml")), view.snapshot())


def test_without_the_extra_show_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "jupyter_rfb", None)
    with pytest.raises(phongview.PhongviewError, match=r"phongview\[notebook\]"):
        phongview.show(MODELS / "sphere.obj")


def test_the_example_notebook_runs_in_a_kernel(needs_gl, tmp_path):
    nbclient = pytest.importorskip("nbclient")
    import nbformat

    shutil.copy(ROOT / "examples" / "tour.ipynb", tmp_path / "tour.ipynb")
    notebook = nbformat.read(tmp_path / "tour.ipynb", as_version=4)
    client = nbclient.NotebookClient(notebook, timeout=120, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs]
    assert any("image/png" in o.get("data", {}) for o in outputs)  # the rendered PIL image
    assert any("the saved scene renders to the view" in o.get("text", "") for o in outputs)
    assert (tmp_path / "tuned.toml").is_file()


def _rss_bytes() -> int:
    import os

    return int(Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def _views(end, count: int = 50) -> tuple[int, int, int]:
    """(contexts before, after; RSS growth in %) over ``count`` views, each drawn once, then
    ended by ``end(view)``; RSS measured after 10 such views have warmed every cache."""
    import gc

    from phongview.gl.context import live_headless_contexts

    def one() -> None:
        view = phongview.show(MODELS / "sphere.obj", width=64, height=48, msaa=4)
        view.snapshot()
        end(view)

    for _ in range(10):
        one()
    gc.collect()
    contexts, rss = live_headless_contexts(), _rss_bytes()
    for _ in range(count):
        one()
    gc.collect()
    return contexts, live_headless_contexts(), round(100 * (_rss_bytes() - rss) / rss)


@pytest.mark.parametrize("end", ["close", "with", "del"])
def test_fifty_views_closed_or_dropped_leave_no_context_and_no_memory(needs_gl, end):
    """Re-running a cell of show() left an EGL context and its uploads each time. Closed,
    left with ``with``, or dropped, a view releases them: the count of live contexts stays,
    and so does the RSS, within 5%."""
    def ended(view):
        if end == "close":
            view.close()
            assert view.closed and view.canvas.comm is None  # its widgets closed too
        elif end == "with":
            with view:
                pass
        # "del": the last reference goes when one() returns

    before, after, growth = _views(ended)
    assert after == before
    assert growth <= 5, f"RSS grew {growth}% over 50 views"


def test_the_leak_check_sees_a_leak(needs_gl):
    kept = []
    before, after, _ = _views(kept.append, 3)
    assert after == before + 3
    for view in kept:
        view.close()


def test_a_view_whose_load_fails_makes_no_context(needs_gl, tmp_path):
    from phongview.gl.context import live_headless_contexts

    before = live_headless_contexts()
    (tmp_path / "bad.obj").write_text("f 1 2 3\n")
    with pytest.raises(phongview.PhongviewError):
        phongview.show(tmp_path / "bad.obj")
    assert live_headless_contexts() == before


def test_a_drag_draws_at_the_viewers_moving_level_and_release_draws_the_full_frame(
        view, gl, monkeypatch):
    """The viewer's rule and budget: with a budget no frame fits, the coarsest level, from
    the simplified mesh (the face budget lowered under the model's 3,476 faces)."""
    import time

    from phongview.model.levels import SCALES
    from phongview.ui import notebook

    pytest.importorskip("meshoptimizer", reason="the viewer extra is not installed")
    monkeypatch.setattr(notebook, "FACE_BUDGET", 1000)
    view._chooser.budget_ms = 0.001
    view.handle_event({"event_type": "pointer_down", "x": 50, "y": 40, "button": 1,
                       "modifiers": ()})
    sizes = []
    for k in range(6):
        view.handle_event({"event_type": "pointer_move", "x": 50 + 5 * k, "y": 40,
                           "buttons": (1,), "modifiers": ()})
        sizes.append(view._frame().shape[:2])
        time.sleep(0.05)  # the simplified mesh, made on a thread
    assert sizes[-1] == (max(1, round(90 * SCALES[-1])), max(1, round(120 * SCALES[-1])))
    assert view.level.simplified and view._coarse.triangle_count <= 1000
    view.handle_event({"event_type": "pointer_up", "x": 75, "y": 40, "button": 1,
                       "modifiers": ()})
    assert np.array_equal(view._frame(), gl.render(view.scene))  # the full frame


def test_the_show_list_draws_one_term(view, gl):
    show = next(w for w in view.controls.children if w.description == "show")
    assert "diffuse" in show.options and "light:1" in show.options
    show.value = "specular"
    assert view.scene.render.show == "specular"
    assert np.array_equal(view._frame(), gl.render(view.scene))


def test_a_click_probes_the_model_and_shows_the_numbers(view):
    """A pointer down and up at one place: the model at that pixel, as the reference has it."""
    from phongview.io.loading import load_mesh
    from phongview.model.probe import probe_reference

    for kind in ("pointer_down", "pointer_up"):
        view.handle_event({"event_type": kind, "x": 60, "y": 45, "button": 1,
                           "modifiers": ()})
    expected = probe_reference(view.scene, load_mesh(view.scene.mesh), 60, 45)
    assert "point" in view.probe_text.value and str(expected.encoded) in view.probe_text.value
    view.handle_event({"event_type": "pointer_down", "x": 1, "y": 1, "button": 1,
                       "modifiers": ()})
    view.handle_event({"event_type": "pointer_up", "x": 1, "y": 1, "button": 1,
                       "modifiers": ()})
    assert "no surface at pixel 1,1" in view.probe_text.value


def test_the_wheel_stays_within_the_viewers_bounds(view):
    """zoom(-600) had put the camera at 6.7e42: the viewer's range of the model's extent."""
    from phongview.model.orbit import ZOOM_RANGE

    lo, hi = view._mesh.view_bounds
    size = float(np.linalg.norm(hi - lo))
    for dy, bound in ((60000.0, ZOOM_RANGE[1]), (-150000.0, ZOOM_RANGE[0])):
        view.handle_event({"event_type": "wheel", "dx": 0, "dy": dy, "x": 0, "y": 0})
        camera = view.scene.camera
        distance = np.linalg.norm(np.subtract(camera.position, camera.target))
        assert distance == pytest.approx(size * bound, rel=1e-6), dy
