"""pyrender's in-process loop on the batch benchmark's set, for ``phongview bench --batch``.

    PYOPENGL_PLATFORM=egl OTHER_VENV/bin/python tools/pyrender_batch.py FILE...

Loads each file with trimesh, renders 8 views (the same Fibonacci directions as
``phongview batch --views 8``, framed on the bounding sphere) at 256x256 with colour and
depth, and prints one JSON line: images rendered, seconds, CPU seconds (every thread's,
llvmpipe's included) and the files it rendered. Files
pyrender cannot take are skipped (the bench times phongview on the files both take).
pyrender has no normal output, so its loop does less work than the batch's; and it renders
with its 4x MSAA, phongview's loop without.
"""

import json
import math
import sys
import time

import numpy as np
import pyrender
import trimesh

VIEWS, SIZE = 8, 256


def directions(count):
    golden = math.pi * (3.0 - math.sqrt(5.0))
    for k in range(count):
        y = 1.0 - (2.0 * k + 1.0) / count
        r = math.sqrt(max(0.0, 1.0 - y * y))
        yield np.array([r * math.sin(k * golden), y, r * math.cos(k * golden)])


def look_at(eye, target, up=(0.0, 1.0, 0.0)):
    f = (target - eye) / np.linalg.norm(target - eye)
    up = np.asarray(up) if abs(np.dot(f, up)) < 0.999 else np.array([0.0, 0.0, -1.0])
    s = np.cross(f, up) / np.linalg.norm(np.cross(f, up))
    u = np.cross(s, f)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = s, u, -f, eye
    return pose


renderer = pyrender.OffscreenRenderer(SIZE, SIZE)
images, rendered, start, cpu = 0, [], time.perf_counter(), time.process_time()
for path in sys.argv[1:]:
    try:
        loaded = trimesh.load(path, force="scene")
        scene = pyrender.Scene.from_trimesh_scene(loaded)
        if loaded.bounds is None:
            continue
    except Exception:
        continue
    lo, hi = loaded.bounds
    centre, radius = (lo + hi) / 2, float(np.linalg.norm(hi - lo)) / 2 or 1.0
    camera = pyrender.PerspectiveCamera(yfov=math.radians(45.0))
    light = pyrender.DirectionalLight(intensity=3.0)
    cam_node, light_node = scene.add(camera), scene.add(light)
    for d in directions(VIEWS):
        pose = look_at(centre + d * radius / math.sin(math.radians(22.5)) * 1.05, centre)
        scene.set_pose(cam_node, pose)
        scene.set_pose(light_node, pose)
        try:
            color, depth = renderer.render(scene)
        except Exception:
            break
        images += 1
    else:
        rendered.append(path)
seconds, cpu_seconds = time.perf_counter() - start, time.process_time() - cpu
print(json.dumps({"images": images, "seconds": seconds, "cpu_seconds": cpu_seconds,
                  "files": rendered}))
