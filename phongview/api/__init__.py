"""The Python API's front ends over the one ``Renderer``: ``render`` and clips
(``turntable``, camera paths)."""
