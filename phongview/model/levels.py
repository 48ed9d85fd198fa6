"""How much of a frame to draw while the camera moves: the interactive front ends' rule (the
viewer and the notebook widget), written once.

A still frame is the full one, the CLI's pixels. While the camera moves, frames are drawn
without MSAA, at a fraction of the view's resolution (then scaled up to it), and, for meshes
over a face budget, from a simplified copy of the mesh: the finest level whose frame time,
as measured on the last frames, fits the budget (33 ms: 30 frames a second). On llvmpipe a
frame costs about its pixels plus its triangles (it shades 8 lanes at a time, so pixel-sized
triangles waste most of them): fewer of both is what buys frame rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

#: The frame time a moving frame should fit (ms): 30 frames a second.
BUDGET_MS = 33.0
#: Meshes over this many faces are drawn from a simplified copy of about as many while the
#: camera moves (``bench --viewer``, the 1.31M-face sphere orbited at 1280x800: 24.8-26.6
#: frames a second with a 120k-face copy, 33.3-35.3 with 50k, 34-37 with 25k).
FACE_BUDGET = 50_000
#: The resolutions tried while moving, as fractions of the view's, finest first.
SCALES = (1.0, 0.5, 0.25, 0.125)
#: A level's measured time counts for this long (s); after that it is predicted again from
#: the level in use, as the machine's speed drifts.
MEMORY_S = 2.0
#: Weight of the newest frame in a level's running time.
SMOOTHING = 0.5


@dataclass(frozen=True)
class Level:
    """What a frame draws: ``scale`` of the view's resolution, the scene's MSAA or none, the
    full mesh or its simplified copy. ``full`` is the still frame's level."""

    scale: float = 1.0
    msaa: bool = True
    simplified: bool = False

    @property
    def full(self) -> bool:
        return self.scale == 1.0 and self.msaa and not self.simplified

    def size(self, width: int, height: int) -> tuple[int, int]:
        """The pixels drawn for a view of ``width`` x ``height``."""
        return max(1, round(width * self.scale)), max(1, round(height * self.scale))

    def describe(self, faces: int) -> str:
        """The status line's words: ``full``, or ``reduced 1/2, no MSAA``, with the
        simplified mesh's ``faces`` where it is drawn."""
        if self.full:
            return "full"
        words = [] if self.scale == 1.0 else [f"reduced 1/{round(1 / self.scale)}"]
        if self.simplified:
            words.append(f"simplified {_thousands(faces)} faces")
        if not self.msaa:
            words.append("no MSAA")
        return ", ".join(words)


FULL = Level()


def _thousands(count: int) -> str:
    return f"{count / 1000:.0f}k" if count >= 10_000 else f"{count:,}"


@dataclass
class LevelChooser:
    """Picks each moving frame's level from the times the last frames took (``measured``).

    A frame's time is its draw (which the level changes) and the rest (presenting it, the
    panel, the swap: about the same at every level). Each resolution keeps a running draw
    time; one not drawn for ``MEMORY_S`` is predicted from the one in use, scaled by its
    pixels. The finest level predicted to fit the budget is drawn."""

    budget_ms: float = BUDGET_MS
    simplified: bool = False  # whether a simplified mesh is there to draw
    draws: dict[float, tuple[float, float]] = field(default_factory=dict)  # scale: (ms, when)
    rest_ms: float = 0.0  # the running time of a frame's other work
    #: the scale of the first moving frame, before anything is measured
    first: float = SCALES[0]
    current: float = SCALES[0]

    def __post_init__(self) -> None:
        self.current = self.first

    def moving(self, now: float) -> Level:
        """The level of the next moving frame."""
        fits = [s for s in SCALES if self.predicted(s, now) <= self.budget_ms]
        self.current = max(fits) if fits else SCALES[-1]
        return Level(self.current, msaa=False, simplified=self.simplified)

    def measured(self, level: Level, draw_ms: float, frame_ms: float, now: float) -> None:
        """A moving frame at ``level`` drew its scene in ``draw_ms`` of its ``frame_ms``."""
        if level.full:
            return
        old = self.draws.get(level.scale)
        fresh = old is not None and now - old[1] <= MEMORY_S
        smoothed = _smoothed(old[0], draw_ms) if old and fresh else draw_ms
        self.draws[level.scale] = (smoothed, now)
        self.rest_ms = _smoothed(self.rest_ms, max(frame_ms - draw_ms, 0.0))
        self.current = level.scale

    def predicted(self, scale: float, now: float) -> float:
        """The frame time a moving frame at ``scale`` is expected to take (ms)."""
        own = self.draws.get(scale)
        if own is not None and now - own[1] <= MEMORY_S:
            return self.rest_ms + own[0]
        base = self.draws.get(self.current)
        if base is None:  # nothing measured yet: the first scale
            return 0.0 if scale == self.first else math.inf
        return self.rest_ms + base[0] * (scale / self.current) ** 2

    def forget(self) -> None:
        """A new mesh or size: what was measured no longer says anything."""
        self.draws.clear()
        self.rest_ms = 0.0
        self.current = self.first


def _smoothed(old: float, new: float) -> float:
    return SMOOTHING * new + (1 - SMOOTHING) * old
