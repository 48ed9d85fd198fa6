"""The ImGui panel, headless: drawn on the EGL context into an offscreen framebuffer and driven
by injected mouse events (one event per frame), as Dear ImGui expects."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import BOUND_LSB, interior, max_error

import phongview
from phongview.geometry import shapes
from phongview.model.reference import render_reference

panel = pytest.importorskip("phongview.ui.panel", reason="imgui-bundle is not installed")
from imgui_bundle import imgui  # noqa: E402  (after phongview.ui.panel, which fixes the import order)

W, H = 480, 600


class Driver:
    """An ImGui context on the renderer's GL context, drawing the panel each frame."""

    def __init__(self, renderer, scene):
        self.renderer, self.ctx = renderer, renderer.ctx
        self.scene = scene
        self.state = panel.PanelState()
        with self.ctx:
            self.imgui = imgui.create_context()
            io = imgui.get_io()
            io.set_ini_filename("")
            io.display_size = (W, H)
            imgui.backends.opengl3_init("#version 330")
        self.frame()
        self.frame()

    def frame(self, pos=None, down=None):
        io = imgui.get_io()
        if pos is not None:
            io.add_mouse_pos_event(*pos)
        if down is not None:
            io.add_mouse_button_event(0, down)
        io.delta_time = 1 / 60
        with self.ctx:
            imgui.backends.opengl3_new_frame()
            imgui.new_frame()
            self.scene = panel.draw_panel(self.scene, self.state, H)
            imgui.render()
            fbo = self._framebuffer()
            fbo.use()
            fbo.clear(0, 0, 0, 1)
            imgui.backends.opengl3_render_draw_data(imgui.get_draw_data())

    def drag(self, label, start_fraction, dx):
        x0, y0, x1, y1 = self.state.rects[label]
        x, y = x0 + (x1 - x0) * start_fraction, (y0 + y1) / 2
        for event in [dict(pos=(x, y)), dict(down=True)]:
            self.frame(**event)
        for step in range(1, 6):  # one small move per frame
            self.frame(pos=(x + dx * step / 5, y))
        self.frame(down=False)
        self.frame()

    def _framebuffer(self):
        """An offscreen 8-bit target owned (and released) by the renderer."""
        return self.renderer.target(W, H, 0, False).output

    def pixels(self):
        with self.ctx:
            data = self._framebuffer().read(components=4)
            return np.frombuffer(data, np.uint8).reshape(H, W, 4)

    def close(self):
        with self.ctx:
            imgui.backends.opengl3_shutdown()
            imgui.destroy_context(self.imgui)


@pytest.fixture()
def driver(gl):
    mat = phongview.Material((0.1, 0.1, 0.1), (0.6, 0.5, 0.4), (0.5, 0.5, 0.5), 20.0)
    scene = phongview.Scene(
        material=mat, lights=(phongview.DirectionalLight(direction=(0.2, 0.1, -1.0)),),
        camera=phongview.Camera(position=(0.3, 0.2, 3.0)),
        render=phongview.RenderSettings(width=160, height=120, msaa=0))
    d = Driver(gl, scene)
    yield d
    d.close()


SPHERE = shapes.icosphere(4)


def _assert_matches_reference(gl, scene):
    image = gl.render(scene, SPHERE)
    ref = render_reference(scene, SPHERE)
    assert max_error(image, ref.rgba, interior(ref.covered)) <= BOUND_LSB
    return image


def test_panel_is_drawn(driver):
    pixels = driver.pixels()
    assert pixels[..., :3].std() > 5  # text and widgets, not a blank target
    for label in ("k_a ambient", "k_d diffuse", "k_s specular", "shininess"):
        assert label in driver.state.rects


def test_dragging_the_shininess_slider_relights_as_predicted(gl, driver):
    before = driver.scene
    driver.drag("shininess", 0.3, -60)  # the slider starts at 20 (log scale): drag down
    after = driver.scene
    assert after.material.shininess < before.material.shininess
    assert after.material.diffuse == before.material.diffuse
    old = _assert_matches_reference(gl, before)
    new = _assert_matches_reference(gl, after)
    assert max_error(old, new) > 0  # the highlight changed


def test_dragging_kd_red_relights_as_predicted(gl, driver):
    before = driver.scene
    driver.drag("k_d diffuse", 0.1, -40)  # the first field: red
    after = driver.scene
    assert after.material.diffuse[0] < before.material.diffuse[0]
    assert after.material.diffuse[1:] == before.material.diffuse[1:]
    old = _assert_matches_reference(gl, before)
    new = _assert_matches_reference(gl, after)
    lit = old[..., 0] > 40
    assert (new[..., 0][lit] <= old[..., 0][lit]).all() and (new[..., 0] < old[..., 0]).any()
    assert np.array_equal(new[..., 2], old[..., 2])  # blue untouched


def test_slider_changes_touch_uniforms_only(gl, driver):
    gl.render(driver.scene, SPHERE)
    programs, uploads = gl.program_count, gl.upload_count
    driver.drag("shininess", 0.3, -30)
    gl.render(driver.scene, SPHERE)
    assert (gl.program_count, gl.upload_count) == (programs, uploads)
    # Switching the specular term off picks another cached program, once.
    off = dataclasses.replace(driver.scene, material=dataclasses.replace(
        driver.scene.material, specular=(0.0, 0.0, 0.0)))
    gl.render(off, SPHERE)
    gl.render(off, SPHERE)
    assert gl.program_count == programs + 1
