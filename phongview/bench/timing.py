"""The bench's record of one configuration, and its interleaved timing."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any


@dataclasses.dataclass
class Record:
    case: str
    mode: str
    msaa: int
    faces: int
    width: int
    height: int
    lights: int
    frame_ms_median: float
    frame_ms_min: float
    frame_ms_max: float
    # None where they do not apply: JSON null (NaN is not JSON; JSON.parse and jq refuse it).
    error_max_lsb: float | None = None
    error_mean_lsb: float | None = None
    error_p999_lsb: float | None = None
    note: str = ""
    ratio_to_floor: float | None = None  # frame time / the culled flat-colour floor


def interleaved(draws: list[Callable[[], Any]], rounds: int) -> list[list[float]]:
    """Milliseconds of each of ``draws`` over ``rounds`` rounds of one call each, after two
    warm-up rounds: a ratio between them is not skewed by the machine's drift."""
    for _ in range(2):
        for draw in draws:
            draw()
    times: list[list[float]] = [[] for _ in draws]
    for _ in range(rounds):
        for draw, out in zip(draws, times, strict=True):
            start = time.perf_counter()
            draw()
            out.append((time.perf_counter() - start) * 1000.0)
    return times
