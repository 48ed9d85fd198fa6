"""The exponents that give Phong's R.V lobe and Blinn's N.H lobe the same highlight width.

Move V away from the mirror direction R by an angle d in the plane of incidence: the half
vector H turns from N by d / 2, so the Blinn lobe is cos(d / 2)^b and the Phong lobe
cos(d)^p. Equal at half maximum: cos(d)^p = 1/2 gives d = acos(2^(-1/p)), and then
b = -ln 2 / ln cos(d / 2). For narrow lobes cos^n(x) ~ exp(-n x^2 / 2), so b ~ 4 p: the
angle to H is half the angle to R, and a Phong exponent applied to N.H unchanged would make
every highlight twice as wide. three.js's and VTK's "Phong" materials are Blinn's lobe.
"""

from __future__ import annotations

import math


def blinn_exponent(phong_exponent: float) -> float:
    """The N.H exponent whose highlight has the half-maximum width of ``max(R.V, 0)^p``
    (0 for 0: the model's 0^0 = 1 everywhere, in either lobe)."""
    if phong_exponent <= 0.0:
        return 0.0
    d = math.acos(2.0 ** (-1.0 / phong_exponent))
    return -math.log(2.0) / math.log(math.cos(d / 2.0))


def phong_exponent(blinn_exponent: float) -> float:
    """The R.V exponent whose highlight has the half-maximum width of ``max(N.H, 0)^b``
    (0 where no R.V lobe is that wide: d = 2 acos(2^(-1/b)) of a quarter turn or more)."""
    if blinn_exponent <= 0.0:
        return 0.0
    d = 2.0 * math.acos(2.0 ** (-1.0 / blinn_exponent))
    if d >= math.pi / 2:  # wider than any R.V lobe with p > 0 reaches
        return 0.0
    return -math.log(2.0) / math.log(math.cos(d))
