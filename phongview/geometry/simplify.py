"""A coarser copy of a mesh, for the frames drawn while the camera moves: the same vertices
(positions, normals, UVs, colours) under fewer triangles, chosen by meshoptimizer's sloppy
simplifier (``simplify_sloppy``: a 1.31M-face sphere to 119k faces in 0.08 s here, where its
topology-keeping ``simplify`` took 1.4 s and fast-simplification 2.0 s).

meshoptimizer comes with the ``viewer`` extra; without it there is no simplified level and
the moving frames only drop resolution and MSAA.
"""

from __future__ import annotations

import dataclasses
import threading

import numpy as np

from phongview.geometry.mesh import Mesh, Surface

#: The relative error (of the mesh's extent) the simplifier may take to reach its target:
#: none, the face budget decides (at 0.01 an 82k-face sphere stopped at 62k faces of a 10k
#: target; the copy is only drawn while the camera moves).
TARGET_ERROR = 1.0


def can_simplify() -> bool:
    """Whether meshoptimizer is installed."""
    try:
        import meshoptimizer  # noqa: F401
    except ImportError:
        return False
    return True


def simplified(mesh: Mesh, faces: int) -> Mesh | None:
    """``mesh`` with about ``faces`` triangles in all (each surface in proportion to its
    share), or None where it has no more than that already or meshoptimizer is missing."""
    total = mesh.triangle_count
    if total <= faces or not can_simplify():
        return None
    surfaces = tuple(_surface(s, max(1, round(faces * s.triangle_count / total)))
                     for s in mesh.surfaces)
    return dataclasses.replace(mesh, surfaces=surfaces, warnings=())


def _surface(surface: Surface, faces: int) -> Surface:
    import meshoptimizer

    if surface.triangle_count <= faces:
        return surface
    indices = np.ascontiguousarray(surface.indices, dtype=np.uint32).reshape(-1)
    positions = np.ascontiguousarray(surface.positions, dtype=np.float32)
    out = np.empty_like(indices)
    count = meshoptimizer.simplify_sloppy(out, indices, positions,
                                          target_index_count=3 * faces,
                                          target_error=TARGET_ERROR)
    kept = out[:count].reshape(-1, 3).astype(surface.indices.dtype, copy=False)
    if len(kept) == 0:  # simplified away (a sliver of a surface): keep it whole
        return surface
    return dataclasses.replace(surface, indices=kept)


class SimplifiedCopy:
    """The simplified copy that moving frames draw (the viewer's, the widget's): made once a
    mesh, on a thread (meshoptimizer and numpy leave the GIL mostly free), while the full
    mesh is drawn; ``mesh`` is None until it is there, or where the mesh is small enough."""

    def __init__(self) -> None:
        self.mesh: Mesh | None = None
        self._of: Mesh | None = None  # the mesh the copy is (being) made of

    def want(self, mesh: Mesh, faces: int) -> bool:
        """Start the copy of ``mesh`` at about ``faces`` faces where it is over that (once
        per mesh); whether ``mesh`` is new."""
        if mesh is self._of:
            return False
        self._of, self.mesh = mesh, None
        if mesh.triangle_count > faces and can_simplify():
            threading.Thread(target=self._make, args=(mesh, faces), daemon=True).start()
        return True

    def _make(self, mesh: Mesh, faces: int) -> None:
        coarse = simplified(mesh, faces)
        if mesh is self._of:  # not replaced meanwhile
            self.mesh = coarse

    def drawn(self, mesh: Mesh, simplified_level: bool) -> Mesh:
        """What a frame draws: the copy at a simplified level once it is made, else ``mesh``."""
        return self.mesh if simplified_level and self.mesh is not None else mesh
