"""Where the batch bench's in-process loop spends its time, for ``phongview bench --batch``'s
pyrender row.

    python tools/batch_split.py [--pyrender-python OTHER_VENV/bin/python] [--rounds N]

Runs the bench's in-process loop (``phongview.bench.batchbench._in_process_rate``: one
Renderer, 8 views of each file at 256x256 with depth and normals, no disk) in a fresh process
per round, and splits its time into reading the files, uploading them (buffers, textures and
their mip chains), waiting for the GL to finish each view, the draw calls (on llvmpipe
they do the vertex work and binning on the calling thread), the read-backs, and the rest
(Python: cameras, uniforms, turning read-backs into arrays). With ``--pyrender-python`` the
files are those both loops render, as in the bench, and pyrender's loop is timed in the same
rounds. Prints medians over the rounds.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys

from phongview.bench import batchbench

_CHILD = """
import json, sys, time
from phongview.bench import batchbench
from phongview.gl.renderer import Renderer
import moderngl
spent = {"read": 0.0, "upload": 0.0, "GL wait": 0.0, "draw calls": 0.0, "read-backs": 0.0}
def timed(key, f):
    def g(*a, **k):
        start = time.perf_counter()
        try:
            return f(*a, **k)
        finally:
            spent[key] += time.perf_counter() - start
    return g
batchbench._read = timed("read", batchbench._read)
Renderer.upload = timed("upload", Renderer.upload)
Renderer._wait = timed("GL wait", Renderer._wait)
moderngl.VertexArray.render = timed("draw calls", moderngl.VertexArray.render)
for name in ("read", "read_into"):
    setattr(moderngl.Framebuffer, name, timed("read-backs", getattr(moderngl.Framebuffer, name)))
files = json.loads(sys.stdin.read())
rate = batchbench._in_process_rate(files)
print(json.dumps({"rate": rate, **spent}))
"""


def _round(files: list[str]) -> dict[str, float]:
    done = subprocess.run([sys.executable, "-c", _CHILD], input=json.dumps(files), text=True,
                          capture_output=True, check=True)
    return dict(json.loads(done.stdout.strip().splitlines()[-1]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pyrender-python")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    paths = batchbench._mesh_files(batchbench._inputs())
    if args.pyrender_python:
        files = batchbench.files_both_render(args.pyrender_python, paths)
    else:
        files = [str(p) for p in paths if batchbench._read(p) is not None]
    images = len(files) * int(batchbench.VIEWS)
    rounds, pyrender = [], []
    for _ in range(args.rounds):
        rounds.append(_round(files))
        if args.pyrender_python:
            pyrender.append(batchbench._pyrender_rate(args.pyrender_python, files))
    total = statistics.median(images / r["rate"] for r in rounds)
    keys = ("read", "upload", "GL wait", "draw calls", "read-backs")
    parts = {k: statistics.median(r[k] for r in rounds) for k in keys}
    rest = total - sum(parts.values())
    print(f"in-process loop: {len(files)} files, {images} images, {total:.2f} s "
          f"(medians of {args.rounds} rounds)")
    for key, seconds in (*parts.items(), ("the rest", rest)):
        print(f"  {key:<10}{seconds:6.2f} s  {seconds / total:4.0%}")
    if pyrender:
        theirs = images / statistics.median(pyrender)
        gl = parts["GL wait"] + parts["draw calls"] + parts["read-backs"]
        print(f"pyrender's loop: {theirs:.2f} s; 3x it is {theirs / 3:.2f} s, against "
              f"{parts['read'] + gl:.2f} s for phongview's reading ({parts['read']:.2f} s) and "
              f"GL work ({gl:.2f} s: the wait, the draw calls and the read-backs) alone")
        print(f"as shares of pyrender's loop: phongview's loop {total / theirs:.2f}, reading "
              f"and GL work {(parts['read'] + gl) / theirs:.2f}, where 3x allows 0.33 for all")


if __name__ == "__main__":
    main()
