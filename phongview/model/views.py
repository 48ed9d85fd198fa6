"""View sets for datasets: named views, N views spread evenly over the sphere, N random ones,
or a ring. Each is (name, unit direction from the target towards the camera).

The even spread is the Fibonacci (golden-angle) sphere: view k of N has height
y_k = 1 - (2k + 1) / N along the up axis and azimuth k * 137.5077... degrees (pi (3 - sqrt 5)
radians), starting from +Z; deterministic, and no two views closer than about 3.4 / sqrt(N)
radians.
"""

from __future__ import annotations

import math

import numpy as np

from phongview.errors import PhongviewError
from phongview.model.framing import UP_AXES, VIEWS
from phongview.model.transforms import rotation_from_y_to

GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))

View = tuple[str, np.ndarray]


def _unit(v: np.ndarray) -> np.ndarray:
    return np.asarray(v, dtype=np.float64) / float(np.linalg.norm(v))


def fibonacci_views(count: int) -> list[View]:
    """``count`` directions spread evenly over the sphere (+Y up; see the module)."""
    out = []
    for k in range(count):
        y = 1.0 - (2.0 * k + 1.0) / count
        r = math.sqrt(max(0.0, 1.0 - y * y))
        a = k * GOLDEN_ANGLE
        out.append((f"view{k:03d}", np.array([r * math.sin(a), y, r * math.cos(a)])))
    return out


def random_views(count: int, seed: int) -> list[View]:
    """``count`` directions uniform on the sphere (normalised Gaussians), from ``seed``."""
    rng = np.random.default_rng(seed)
    return [(f"random{k:03d}", _unit(v)) for k, v in enumerate(rng.normal(size=(count, 3)))]


def orbit_views(count: int, elevation_deg: float) -> list[View]:
    """``count`` directions on a ring at ``elevation_deg`` above the horizon, from +Z."""
    e = math.radians(elevation_deg)
    return [(f"orbit{k:03d}", np.array([math.cos(e) * math.sin(2 * math.pi * k / count),
                                        math.sin(e),
                                        math.cos(e) * math.cos(2 * math.pi * k / count)]))
            for k in range(count)]


def parse_views(spec: str, seed: int = 0, up: str = "+Y") -> list[View]:
    """``front,side,top,iso`` (names from ``VIEWS``), ``N`` (``fibonacci_views``) or
    ``random:N`` (``random_views``), turned from +Y to ``up``; one line for anything else."""
    text = spec.strip()
    count = text.removeprefix("random:")  # N, or random:N
    try:
        if count.isdigit():
            if not count.isascii():  # int() reads other scripts' digits (and "1_0")
                raise ValueError(count)
            n = _positive(int(count))
            views = fibonacci_views(n) if count == text else random_views(n, seed)
        else:
            names = [name.strip() for name in text.split(",")]
            views = [(name, _unit(np.asarray(VIEWS[name][0]))) for name in names]
            if len(set(names)) != len(names):  # both would write <name>.png
                twice = next(name for name in names if names.count(name) > 1)
                raise PhongviewError(f"--views: {twice} is named twice, got {spec!r}")
    except (KeyError, ValueError):
        raise PhongviewError(f"--views: expected names ({', '.join(VIEWS)}), a count N >= 1 "
                             f"or random:N, got {spec!r}") from None
    return turned(views, up)


def turned(views: list[View], up: str, defined_for: str = "+Y") -> list[View]:
    """``views`` (defined for ``defined_for`` up) rotated so that it becomes ``up``: a batch
    item whose own framing names another up axis than the template's turns the template's."""
    if up == defined_for:
        return views
    rotation = rotation_from_y_to(np.asarray(UP_AXES[up])) @ rotation_from_y_to(
        np.asarray(UP_AXES[defined_for])).T  # a rotation's inverse is its transpose
    return [(name, rotation @ d) for name, d in views]


#: The most views an item may have: a typo of 10,000,000 had run silently for minutes.
MAX_VIEWS = 10_000


def _positive(count: int) -> int:
    if count < 1:
        raise ValueError(count)
    if count > MAX_VIEWS:
        raise PhongviewError(f"--views: at most {MAX_VIEWS:,} views an item, got {count:,}")
    return count
