"""The moving frames' levels (model.levels) and the simplified mesh (geometry.simplify):
no GL, no window."""

from __future__ import annotations

import numpy as np
import pytest

from phongview.model.levels import FULL, SCALES, Level, LevelChooser


def test_the_levels_say_what_they_draw():
    assert FULL.full and FULL.describe(5856) == "full"
    assert Level(0.5, msaa=False).describe(5856) == "reduced 1/2, no MSAA"
    assert Level(0.25, msaa=False, simplified=True).describe(119_000) == \
        "reduced 1/4, simplified 119k faces, no MSAA"
    assert Level(0.5).size(1001, 799) == (500, 400) and Level(0.125).size(4, 4) == (1, 1)


def _settle(chooser: LevelChooser, cost, frames: int = 20) -> list[float]:
    """Frames drawn with ``cost(scale) -> (draw_ms, frame_ms)``; the scales chosen."""
    chosen = []
    for k in range(frames):
        now = k * 0.03
        level = chooser.moving(now)
        chosen.append(level.scale)
        chooser.measured(level, *cost(level.scale), now)
    return chosen


def test_a_cheap_scene_moves_at_full_resolution():
    chosen = _settle(LevelChooser(), lambda s: (5 * s * s, 5 * s * s + 8))
    assert set(chosen) == {1.0}


def test_a_costly_scene_settles_on_the_finest_level_that_fits():
    """Draw 80 ms at full resolution (by pixels), 10 ms for the rest: 1/2 takes 30, fits."""
    chosen = _settle(LevelChooser(), lambda s: (80 * s * s, 80 * s * s + 10))
    assert chosen[0] == 1.0 and set(chosen[3:]) == {0.5}


def test_a_scene_too_costly_for_any_level_takes_the_coarsest():
    chosen = _settle(LevelChooser(), lambda s: (200.0, 240.0))
    assert chosen[-1] == SCALES[-1]


def test_a_faster_machine_is_noticed_once_the_measurement_is_old():
    """A level's time counts for MEMORY_S: after that it is predicted again, from the level
    in use, and a finer one is tried when it would fit."""
    from phongview.model.levels import MEMORY_S

    chooser = LevelChooser()
    _settle(chooser, lambda s: (80 * s * s, 80 * s * s + 10))  # settles on 1/2
    now = 1.0 + MEMORY_S
    for k in range(40):  # the machine is 4x faster now
        level = chooser.moving(now + k * 0.03)
        chooser.measured(level, 20 * level.scale ** 2, 20 * level.scale ** 2 + 3, now + k * 0.03)
    assert chooser.moving(now + 2 * MEMORY_S).scale == 1.0


def test_a_simplified_mesh_keeps_its_vertices_under_fewer_faces():
    pytest.importorskip("meshoptimizer", reason="the viewer extra is not installed")
    import trimesh

    from phongview.geometry.simplify import simplified
    from phongview.io.objects import mesh_from_memory
    from phongview.scene.data import InMemoryMesh, MeshSource

    sphere = trimesh.creation.icosphere(subdivisions=6)  # 81,920 faces
    mesh = mesh_from_memory(MeshSource("sphere", data=InMemoryMesh(sphere)))
    coarse = simplified(mesh, 10_000)
    assert coarse is not None and 5_000 <= coarse.triangle_count <= 10_000
    full, less = mesh.surfaces[0], coarse.surfaces[0]
    assert less.positions is full.positions and less.normals is full.normals
    assert less.indices.max() < len(full.positions)
    assert np.allclose(coarse.bounds, mesh.bounds, atol=0.02)  # the same sphere
    assert simplified(mesh, 100_000) is None  # under the budget already
