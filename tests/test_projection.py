"""Where things land and where errors point, checked without the renderer's own maths.

The expected pixel is worked out by hand from the pinhole model; the image comes from the GL.
A mirrored or transposed projection moves the spot, and the test says so.
"""

from __future__ import annotations

import numpy as np
import pytest

import phongview
from phongview.geometry.mesh import Mesh, Surface
from phongview.gl import shaders

WIDTH, HEIGHT = 200, 100
# Camera at z = 5 looking at the origin, fov_y 90 deg. POINT is at depth 4, where the image
# spans y in [-4, 4] over 100 rows and x in [-8, 8] over 200 columns: 12.5 pixels per unit.
# (Off the z = 0 plane: there a transposed matrix happens to give the same x and y.)
POINT = (2.0, -1.6, 1.0)
#: (column, row) of POINT in pixel units, row 0 at the top: 100 + 12.5 * 2, 50 + 12.5 * 1.6.
EXPECTED = (125.0, 70.0)
#: The lit square's centroid may sit this far from the exact point (pixel-centre sampling of a
#: 5x5-pixel square).
TOLERANCE_PX = 0.75


def _square(centre: tuple[float, float, float], half: float = 0.2) -> Mesh:
    cx, cy, cz = centre
    positions = np.array([[cx - half, cy - half, cz], [cx + half, cy - half, cz],
                          [cx + half, cy + half, cz], [cx - half, cy + half, cz]])
    material = phongview.Material(ambient=(1.0, 1.0, 1.0), diffuse=(0.0, 0.0, 0.0),
                                  specular=(0.0, 0.0, 0.0), shininess=1.0)
    return Mesh((Surface(positions, np.tile([0.0, 0.0, 1.0], (4, 1)),
                         np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32), material),))


def _scene() -> phongview.Scene:
    return phongview.Scene(
        ambient=phongview.AmbientLight((1.0, 1.0, 1.0)), lights=(),
        camera=phongview.Camera(position=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0),
                                up=(0.0, 1.0, 0.0), fov_y=90.0),
        render=phongview.RenderSettings(width=WIDTH, height=HEIGHT, msaa=0,
                                        color_space="linear", background=(0.0, 0.0, 0.0)))


def _spot(image: np.ndarray) -> tuple[float, float]:
    rows, cols = np.nonzero(image[..., 0] > 128)
    assert len(rows) > 0, "the square is not in the image"
    return float(cols.mean() + 0.5), float(rows.mean() + 0.5)


def test_a_known_point_lands_on_its_pixel(gl):
    x, y = _spot(gl.render(_scene(), _square(POINT)))
    assert abs(x - EXPECTED[0]) <= TOLERANCE_PX and abs(y - EXPECTED[1]) <= TOLERANCE_PX, (x, y)


@pytest.mark.parametrize("broken", ["mirror x", "mirror y", "transposed"])
def test_a_wrong_projection_misses_the_pixel(gl, monkeypatch, broken):
    import phongview.gl.renderer as renderer_module

    right = renderer_module.clip_from_world
    change = {"mirror x": lambda m: np.diag([-1.0, 1.0, 1.0, 1.0]) @ m,
              "mirror y": lambda m: np.diag([1.0, -1.0, 1.0, 1.0]) @ m,
              "transposed": lambda m: m.T}[broken]
    monkeypatch.setattr(renderer_module, "clip_from_world",
                        lambda *args: change(right(*args)))
    image = gl.render(_scene(), _square(POINT))
    lit = image[..., 0] > 128
    if lit.any():
        x, y = _spot(image)
        assert abs(x - EXPECTED[0]) > TOLERANCE_PX or abs(y - EXPECTED[1]) > TOLERANCE_PX


@pytest.mark.parametrize("file,code", [("phong.frag", "f_color = vec4(color, 1.0);"),
                                       ("phong_lighting.glsl", "float n_dot_l = dot(N, L);")])
def test_shader_errors_name_the_file_and_line(gl, monkeypatch, file, code):
    """A typo injected on one line of a shader file (the main file or an include) is
    reported at that file and line, not at its place in the inlined source."""
    read = shaders._read
    line = read(file).splitlines().index(next(x for x in read(file).splitlines() if code in x)) + 1

    def with_typo(name: str) -> str:
        lines = read(name).splitlines()
        if name == file:
            lines[line - 1] = "    this_is_a_typo;"
        return "\n".join(lines) + "\n"

    monkeypatch.setattr(shaders, "_read", with_typo)
    with gl.ctx, pytest.raises(Exception) as info:
        gl._program_for("phong", {"TYPO_PROBE": line})  # a new key: nothing cached
    assert f"{file}:{line}(" in str(info.value), str(info.value)
