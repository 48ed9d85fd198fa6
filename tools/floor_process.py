"""The cold-start floor: the least a process that renders a PNG must do.

    python tools/floor_process.py OUT.png

Imports numpy, moderngl and Pillow, makes an EGL context, draws one 800x600 triangle with
4x MSAA, resolves it, reads it back and writes the PNG. ``tools/cold_start.sh`` times it
against ``phongview render`` of the bundled scene, interleaved.
"""

import sys

import moderngl
import numpy as np
from PIL import Image

ctx = moderngl.create_standalone_context(require=330, backend="egl")
prog = ctx.program(vertex_shader="#version 330\nin vec2 p; void main() { gl_Position = vec4(p, 0, 1); }",
                   fragment_shader="#version 330\nout vec4 c; void main() { c = vec4(1, .5, .2, 1); }")
vbo = ctx.buffer(np.array([-0.8, -0.8, 0.8, -0.8, 0.0, 0.8], dtype="f4"))
vao = ctx.vertex_array(prog, [(vbo, "2f", "p")])
samples = ctx.framebuffer(color_attachments=[ctx.renderbuffer((800, 600), 4, samples=4)])
resolved = ctx.framebuffer(color_attachments=[ctx.renderbuffer((800, 600), 4)])
samples.use()
samples.clear(0.05, 0.05, 0.06, 1.0)
vao.render()
ctx.copy_framebuffer(resolved, samples)
image = np.frombuffer(resolved.read(components=4), dtype=np.uint8).reshape(600, 800, 4)[::-1]
Image.fromarray(image, "RGBA").save(sys.argv[1], compress_level=1)
