"""Front ends over the one ``Renderer``: the CLI, the options it shares with the viewer,
the viewer (panel, orbit) and the Python API."""
