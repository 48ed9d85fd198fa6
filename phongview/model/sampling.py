"""Anti-aliasing by supersampling, defined once for the GL and the reference: ``render.samples``
passes, each with the projection shifted by a subpixel offset, averaged in linear light (a box
filter over the pixel). The offsets are a scrambled Sobol sequence (``sample_offsets``) with a
fixed seed, so an image is reproducible, and a first part of them (the viewer's refinement)
is spread over the pixel too.
"""

from __future__ import annotations

import functools
import math

import numpy as np


@functools.lru_cache(maxsize=16)
def sample_offsets(count: int, seed: int = 0) -> np.ndarray:
    """(count, 2) offsets in [0, 1)^2 within the pixel (0.5, 0.5 its centre): the first
    ``count`` points of an Owen-scrambled Sobol sequence (scipy's), a (0, 2)-sequence in base
    2. For a power of two every elementary interval of the pixel (1 x N, 2 x N/2, ... N x 1
    boxes) holds one sample, so edges at any angle are resolved as finely as the count
    allows, and each leading power of two of them is itself so stratified (the viewer's
    refinement stops at any). A fixed seed. Read-only."""
    if count <= 1:
        out = np.array([[0.5, 0.5]])
    else:
        import warnings

        from scipy.stats import qmc

        with warnings.catch_warnings():  # counts that are no power of two: fine, if less even
            warnings.simplefilter("ignore")
            out = qmc.Sobol(d=2, scramble=True, seed=seed + 1).random(count)
    out.flags.writeable = False
    return out


def jitter_matrix(offset: tuple[float, float] | np.ndarray, width: int,
                  height: int) -> np.ndarray:
    """(4, 4), to apply after the projection: the image moved so that each pixel's centre
    samples the point at ``offset`` within the pixel (GL's rows, from the bottom). The shift
    is in NDC units times w, so it is the same everywhere on the image."""
    m = np.eye(4)
    m[0, 3] = -(float(offset[0]) - 0.5) * 2.0 / width
    m[1, 3] = -(float(offset[1]) - 0.5) * 2.0 / height
    return m


def passes_offsets(count: int, msaa: int) -> np.ndarray:
    """The offsets the passes of ``render.samples`` take over a frame of ``msaa`` samples a
    pixel: the pattern as it is without MSAA; with it, drawn in towards the centre by
    ceil(sqrt(msaa)) (2 for 4x), so that MSAA's own spread of samples (about the pixel) and
    the passes' together cover the pixel, not a box twice its size."""
    offsets = sample_offsets(count)
    if msaa <= 1 or count <= 1:
        return offsets
    shrink = math.ceil(math.sqrt(msaa))
    return np.asarray(0.5 + (offsets - 0.5) / shrink)


class SampleMean:
    """The running mean of 8-bit passes in linear light: each pass decoded (``srgb``, or
    linear already), weighted by its coverage (a transparent background's alpha), and the
    mean encoded again. ``render.samples`` and the viewer's refinement average this way."""

    def __init__(self, srgb: bool) -> None:
        from phongview.model.color import srgb_to_linear

        self.srgb = srgb
        self.decode = srgb_to_linear(np.arange(256) / 255.0) if srgb else np.arange(256) / 255.0
        self.total: np.ndarray | None = None
        self.alpha: np.ndarray | None = None
        self.count = 0

    def add(self, image: np.ndarray) -> None:
        """One pass: (H, W, 4) uint8."""
        a = image[..., 3] / 255.0
        linear = self.decode[image[..., :3]] * a[..., None]
        if self.total is None or self.alpha is None:
            self.total, self.alpha = linear, a
        else:
            self.total += linear
            self.alpha += a
        self.count += 1

    def image(self) -> np.ndarray:
        """The mean so far, (H, W, 4) uint8 (straight colour, the mean coverage in alpha)."""
        from phongview.model.color import linear_to_srgb

        assert self.total is not None and self.alpha is not None and self.count
        rgb = self.total / np.where(self.alpha > 0, self.alpha, 1.0)[..., None]
        encoded = linear_to_srgb(np.clip(rgb, 0.0, 1.0)) if self.srgb else np.clip(rgb, 0, 1)
        out = np.empty((*rgb.shape[:2], 4), dtype=np.uint8)
        out[..., :3] = np.round(encoded * 255.0)
        out[..., 3] = np.round(self.alpha / self.count * 255.0)
        return out
