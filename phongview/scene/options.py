"""What a front end asks of a scene beside its file: the render flags as typed data.

``phongview render``, ``view`` and ``batch`` each build one ``SceneOptions`` from their flags
(``cli.flags``), and the viewer, the batch engine and the commands apply it through
``SceneOptions.apply``: one rule for every front end, with no argparse below the CLI.
A field left None leaves the scene's own value.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from phongview.errors import UsageError
from phongview.scene.data import AIDS_KEYS, Framing, MeshSource, Scene, material_preset

Background = tuple[float, float, float] | str  # linear RGB, or "transparent"


@dataclass(frozen=True, slots=True)
class SceneOptions:
    """A scene file or a mesh, and the settings asked for over it (None: the scene's own).

    ``size`` (width, height) in pixels; ``background`` linear RGB or ``"transparent"``;
    ``view`` and ``up`` replace the scene's camera by an automatic framing; ``normals`` and
    ``crease_angle`` (degrees) apply to the scene's mesh."""

    scene: str | None = None
    mesh: str | None = None
    size: tuple[int, int] | None = None
    msaa: int | None = None
    color_space: str | None = None
    background: Background | None = None
    normals: str | None = None
    crease_angle: float | None = None
    view: str | None = None
    up: str | None = None
    show: str | None = None  # one term of the model alone (``scene.terms``)
    material: str | None = None  # a preset's name (``scene.presets``), over the file's
    point_size: float | None = None  # pixels (RenderSettings)
    line_width: float | None = None
    samples: int | None = None  # jittered passes a pixel (model.sampling)
    transparency: str | None = None  # exact | fast
    max_layers: int | None = None
    opacity: float | None = None  # the material's, over the file's (and a preset's)
    # The aids (``scene.data.Aids``), over the file's [aids]:
    edges: str | None = None
    edge_width: float | None = None
    edge_color: tuple[float, float, float] | None = None
    grid: bool | None = None
    axes: bool | None = None
    clip: tuple[float, float, float, float] | str | None = None

    def resolve(self) -> Scene:
        """The scene: the file's (or the bundled default scene, or the mesh alone with its
        own material and an automatic camera), its mesh replaced by ``mesh``, then
        ``apply``."""
        from phongview.scene.file import default_scene, load_scene

        scene = load_scene(self.scene) if self.scene else default_scene(self.mesh)
        if self.mesh:
            normals = scene.mesh.normals if scene.mesh else "auto"
            crease = scene.mesh.crease_angle if scene.mesh else None
            scene = dataclasses.replace(scene, mesh=MeshSource(Path(self.mesh), normals, crease))
        if scene.mesh is None:
            raise UsageError("no mesh: give a MESH argument or a [mesh] table in the scene")
        return self.apply(scene)

    def for_mesh(self, path: Path) -> SceneOptions:
        """These options for ``path`` alone, as ``phongview view PATH`` would start (a mesh
        dropped on the viewer)."""
        return dataclasses.replace(self, mesh=str(path), scene=None)

    def apply(self, scene: Scene) -> Scene:
        """``scene`` with every setting these options give."""
        if render := self.render_settings():
            scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render,
                                                                          **render))
        if scene.mesh is not None and (self.normals or self.crease_angle is not None):
            mesh = dataclasses.replace(scene.mesh, normals=self.normals or scene.mesh.normals)
            if self.crease_angle is not None:
                mesh = dataclasses.replace(mesh, crease_angle=self.crease_angle)
            scene = dataclasses.replace(scene, mesh=mesh)
        if self.material:
            scene = dataclasses.replace(scene, material=material_preset(self.material,
                                                                        "--material"))
        if self.opacity is not None:
            scene = dataclasses.replace(scene, material=dataclasses.replace(
                scene.material, opacity=self.opacity))
        if aids := {k: getattr(self, k) for k in AIDS_KEYS
                    if getattr(self, k, None) is not None}:
            scene = dataclasses.replace(scene, aids=dataclasses.replace(scene.aids, **aids))
        if self.view or self.up:  # asked for: they replace a scene's own camera, not lose to it
            framing = Framing(view=self.view or scene.framing.view,
                              up=self.up or scene.framing.up)
            scene = dataclasses.replace(scene, framing=framing, camera=None)
        return scene

    def render_settings(self) -> dict[str, Any]:
        """The ``RenderSettings`` fields these options set. A background colour is an opaque
        background, over a scene file's ``transparent = true`` too."""
        render: dict[str, Any] = {}
        if self.size:
            render["width"], render["height"] = self.size
        if self.msaa is not None:
            render["msaa"] = self.msaa
        if self.color_space:
            render["color_space"] = self.color_space
        if self.show:
            render["show"] = self.show
        for key in ("point_size", "line_width", "samples", "transparency", "max_layers"):
            if getattr(self, key) is not None:
                render[key] = getattr(self, key)
        if self.background == "transparent":
            render["transparent"] = True
        elif self.background is not None:
            render.update(background=self.background, transparent=False)
        return render
