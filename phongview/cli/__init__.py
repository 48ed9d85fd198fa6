"""The ``phongview`` command: the parser with each flag declared once (``flags``), the
commands, and the one-line messages. It parses, then hands typed options to the layers
below (``batch``, ``ui``, ``api``), which import nothing from here."""
