"""Writes the test models that are ours (run once; the outputs are committed).

    python tests/models/make_models.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

HERE = Path(__file__).parent


def multinode_glb() -> None:
    """A glTF scene: nested nodes, an instanced mesh, an empty node, a mirrored node."""
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    box.visual = trimesh.visual.TextureVisuals(material=trimesh.visual.material.PBRMaterial(
        name="red", baseColorFactor=[200, 40, 30, 255], metallicFactor=0.0,
        roughnessFactor=0.5))
    cone = trimesh.creation.cone(0.5, 1.0, sections=24)
    cone.visual = trimesh.visual.TextureVisuals(material=trimesh.visual.material.PBRMaterial(
        name="blue", baseColorFactor=[40, 80, 220, 255], metallicFactor=0.0,
        roughnessFactor=0.3))
    scene = trimesh.Scene()
    scene.graph.update(frame_to="pivot", frame_from="world",
                       matrix=trimesh.transformations.rotation_matrix(0.4, [0, 1, 0]))
    scene.graph.update(frame_to="empty", frame_from="pivot",
                       matrix=trimesh.transformations.translation_matrix([0, 0.2, 0]))
    scene.add_geometry(box, geom_name="box", node_name="box_a", parent_node_name="pivot",
                       transform=trimesh.transformations.translation_matrix([-1.2, 0, 0]))
    # The same geometry again: an instance, not a copy.
    scene.graph.update(frame_to="box_b", frame_from="empty", geometry="box",
                       matrix=trimesh.transformations.scale_and_translate(0.5, [1.2, 0, 0]))
    mirrored = np.diag([-1.0, 1.0, 1.0, 1.0])  # the cone points along -X once mirrored
    mirrored[:3, 3] = [0.0, 1.1, 0.0]
    mirrored = mirrored @ trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0])
    scene.add_geometry(cone, geom_name="cone", node_name="cone_mirrored",
                       parent_node_name="empty", transform=mirrored)
    (HERE / "multinode.glb").write_bytes(scene.export(file_type="glb"))


MTL = """# Phong material test: values with trailing comments, as pytorch3d's cow.mtl writes them
newmtl shiny_red
Ka 0.200 0.050 0.050  # dark red ambient
Kd 0.800 0.100 0.100  # red
Ks 0.900 0.900 0.900  # white highlight
Ns 80.0
"""


def mtl_sphere() -> None:
    sphere = trimesh.creation.icosphere(3)
    lines = ["mtllib sphere.mtl", "usemtl shiny_red"]
    lines += [f"v {x:.9f} {y:.9f} {z:.9f}" for x, y, z in sphere.vertices]
    lines += [f"vn {x:.9f} {y:.9f} {z:.9f}" for x, y, z in sphere.vertex_normals]
    lines += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in sphere.faces + 1]
    (HERE / "sphere.obj").write_text("\n".join(lines) + "\n")
    (HERE / "sphere.mtl").write_text(MTL)


if __name__ == "__main__":
    multinode_glb()
    mtl_sphere()
