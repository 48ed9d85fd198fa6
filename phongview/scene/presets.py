"""Named Phong materials: the classic OpenGL material table, and the lecture's two.

The table is the one in McReynolds and Blythe, "Programming with OpenGL: Advanced Rendering"
(SIGGRAPH 1997 course notes, "Material properties"), reproduced in the OpenGL "teapots"
sample and on http://devernay.free.fr/cours/opengl/materials.html. It gives shininess as a
fraction of 128 (GL_SHININESS's range); here it is the exponent itself (0.4 -> 51.2). The
colours are the table's, taken as linear RGB, as OpenGL's fixed pipeline lit them.
"""

from __future__ import annotations

import difflib
from types import MappingProxyType
from typing import Any

from phongview.errors import SceneError

RGB = tuple[float, float, float]
#: (k_a, k_d, k_s, alpha): the fields of a ``Material``, every one set (a preset replaces
#: the file's material whole). Plain data: ``scene.data`` makes the Material.
Fields = tuple[RGB, RGB, RGB, float]


def _m(ambient: RGB, diffuse: RGB, specular: RGB, shininess_of_128: float) -> Fields:
    return (ambient, diffuse, specular, round(shininess_of_128 * 128.0, 6))


#: name: (k_a, k_d, k_s, alpha).
PRESETS = MappingProxyType({
    # Metals (the table's).
    "brass": _m((0.329412, 0.223529, 0.027451), (0.780392, 0.568627, 0.113725),
                (0.992157, 0.941176, 0.807843), 0.21794872),
    "bronze": _m((0.2125, 0.1275, 0.054), (0.714, 0.4284, 0.18144),
                 (0.393548, 0.271906, 0.166721), 0.2),
    "chrome": _m((0.25, 0.25, 0.25), (0.4, 0.4, 0.4), (0.774597, 0.774597, 0.774597), 0.6),
    "copper": _m((0.19125, 0.0735, 0.0225), (0.7038, 0.27048, 0.0828),
                 (0.256777, 0.137622, 0.086014), 0.1),
    "gold": _m((0.24725, 0.1995, 0.0745), (0.75164, 0.60648, 0.22648),
               (0.628281, 0.555802, 0.366065), 0.4),
    "silver": _m((0.19225, 0.19225, 0.19225), (0.50754, 0.50754, 0.50754),
                 (0.508273, 0.508273, 0.508273), 0.4),
    # The table's pewter: shininess 9.84615 (of 128: 0.076923).
    "pewter": _m((0.105882, 0.058824, 0.113725), (0.427451, 0.470588, 0.541176),
                 (0.333333, 0.333333, 0.521569), 0.076923),
    # Stones (the table's).
    "emerald": _m((0.0215, 0.1745, 0.0215), (0.07568, 0.61424, 0.07568),
                  (0.633, 0.727811, 0.633), 0.6),
    "jade": _m((0.135, 0.2225, 0.1575), (0.54, 0.89, 0.63), (0.316228, 0.316228, 0.316228),
               0.1),
    "obsidian": _m((0.05375, 0.05, 0.06625), (0.18275, 0.17, 0.22525),
                   (0.332741, 0.328634, 0.346435), 0.3),
    "pearl": _m((0.25, 0.20725, 0.20725), (1.0, 0.829, 0.829), (0.296648, 0.296648, 0.296648),
                0.088),
    "ruby": _m((0.1745, 0.01175, 0.01175), (0.61424, 0.04136, 0.04136),
               (0.727811, 0.626959, 0.626959), 0.6),
    # Plastics (the table's; blue is not in it: red's values with R and B exchanged).
    "black plastic": _m((0.0, 0.0, 0.0), (0.01, 0.01, 0.01), (0.5, 0.5, 0.5), 0.25),
    "white plastic": _m((0.0, 0.0, 0.0), (0.55, 0.55, 0.55), (0.7, 0.7, 0.7), 0.25),
    "red plastic": _m((0.0, 0.0, 0.0), (0.5, 0.0, 0.0), (0.7, 0.6, 0.6), 0.25),
    "green plastic": _m((0.0, 0.0, 0.0), (0.1, 0.35, 0.1), (0.45, 0.55, 0.45), 0.25),
    "blue plastic": _m((0.0, 0.0, 0.0), (0.0, 0.0, 0.5), (0.6, 0.6, 0.7), 0.25),
    "yellow plastic": _m((0.0, 0.0, 0.0), (0.5, 0.5, 0.0), (0.6, 0.6, 0.5), 0.25),
    # Rubbers (the table's; blue: red's with R and B exchanged).
    "black rubber": _m((0.02, 0.02, 0.02), (0.01, 0.01, 0.01), (0.4, 0.4, 0.4), 0.078125),
    "white rubber": _m((0.05, 0.05, 0.05), (0.5, 0.5, 0.5), (0.7, 0.7, 0.7), 0.078125),
    "red rubber": _m((0.05, 0.0, 0.0), (0.5, 0.4, 0.4), (0.7, 0.04, 0.04), 0.078125),
    "green rubber": _m((0.0, 0.05, 0.0), (0.4, 0.5, 0.4), (0.04, 0.7, 0.04), 0.078125),
    "blue rubber": _m((0.0, 0.0, 0.05), (0.4, 0.4, 0.5), (0.04, 0.04, 0.7), 0.078125),
    "yellow rubber": _m((0.05, 0.05, 0.0), (0.5, 0.5, 0.4), (0.7, 0.7, 0.04), 0.078125),
    # The Phong lecture this project follows: "maybe 100 for metal, maybe 10 for plastic".
    # Its colours are ours: a metal's light is mostly specular, a plastic's mostly diffuse
    # with a white highlight.
    "metal": ((0.1, 0.1, 0.1), (0.3, 0.3, 0.3), (0.8, 0.8, 0.8), 100.0),
    "plastic": ((0.1, 0.1, 0.1), (0.6, 0.6, 0.6), (0.3, 0.3, 0.3), 10.0),
})


def preset_fields(name: Any, key: str = "material") -> dict[str, Any]:
    """The preset ``name`` (any case; ``_`` or ``-`` for a space) as a Material's fields;
    an unknown one is a ``SceneError`` naming the nearest."""
    wanted = name.strip().lower().replace("_", " ").replace("-", " ") if isinstance(
        name, str) else name
    if wanted in PRESETS:
        return dict(zip(("ambient", "diffuse", "specular", "shininess"), PRESETS[wanted],
                        strict=True))
    near = difflib.get_close_matches(str(wanted), list(PRESETS), n=3, cutoff=0.5)
    hint = f" (did you mean {', '.join(repr(n) for n in near)}?)" if near else \
        f": one of {', '.join(PRESETS)}"
    raise SceneError(f"{key}: no material preset {name!r}{hint}")
