"""The sRGB transfer pair in float64: the CPU twin of ``shaders/color.glsl``.

The reference encodes with ``linear_to_srgb`` exactly; the shader uses a polynomial within
0.0017 of a level of it (tested). Colours elsewhere in phongview are linear RGB.
"""

from __future__ import annotations

import numpy as np


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * np.power(np.maximum(c, 0.0031308),
                                                                  1 / 2.4) - 0.055)
