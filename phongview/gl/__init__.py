"""OpenGL: the context, shader sources, GPU objects, the mip chain and the ``Renderer``,
which owns every GL object."""
