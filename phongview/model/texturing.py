"""Texture sampling as the reference defines it, and as the GL does it with phongview's
settings: sRGB texels decoded before filtering, each axis wrapped (repeat, clamp to edge,
mirrored repeat), bilinear on level 0 where the texture is magnified, trilinear between the
two nearest levels of the mip chain (``model.mipchain``, the levels the GL is given) where it
is minified. The level of detail is the GL's, from the exact screen derivatives of the UVs:
lambda = log2(max(|d(uv * size)/dx|, |d(uv * size)/dy|)), per pixel.
"""

from __future__ import annotations

import numpy as np

from phongview.model.color import srgb_to_linear
from phongview.model.mipchain import mip_levels


def _wrapped(index: np.ndarray, size: int, mode: str) -> np.ndarray:
    """Texel indices (any integers) folded into [0, size) as GL's wrap ``mode`` does."""
    if mode == "clamp":  # CLAMP_TO_EDGE
        return np.asarray(np.clip(index, 0, size - 1))
    if mode == "mirror":  # MIRRORED_REPEAT: 0 1 .. n-1 n-1 .. 1 0 0 1 ..
        m = index % (2 * size)
        return np.asarray(np.where(m < size, m, 2 * size - 1 - m))
    return np.asarray(index % size)


def _bilinear(linear: np.ndarray, uv: np.ndarray, wrap: tuple[str, str]) -> np.ndarray:
    """(K, 2) uv -> (K, C): bilinear on one level, (h, w, C) linear with row 0 at v = 0."""
    h, w = linear.shape[:2]
    x = uv[:, 0] * w - 0.5
    y = uv[:, 1] * h - 0.5
    fx, fy = np.floor(x), np.floor(y)
    tx, ty = (x - fx)[:, None], (y - fy)[:, None]
    ix, iy = fx.astype(np.int64), fy.astype(np.int64)
    x0, x1 = _wrapped(ix, w, wrap[0]), _wrapped(ix + 1, w, wrap[0])
    y0, y1 = _wrapped(iy, h, wrap[1]), _wrapped(iy + 1, h, wrap[1])
    top = linear[y0, x0] * (1 - tx) + linear[y0, x1] * tx
    bottom = linear[y1, x0] * (1 - tx) + linear[y1, x1] * tx
    return np.asarray(top * (1 - ty) + bottom * ty)


def _linear(level: np.ndarray) -> np.ndarray:
    """An (h, w, 4) uint8 level as (h, w, 4) float64: RGB decoded from sRGB, alpha as it is
    (SRGB8_ALPHA8 stores alpha linear)."""
    return np.concatenate([srgb_to_linear(level[..., :3] / 255.0), level[..., 3:] / 255.0],
                          axis=2)


def _levels(image: np.ndarray) -> list[np.ndarray]:
    """Every level, decoded to linear RGB and alpha, in GL row order (as they are
    uploaded)."""
    level0 = np.ascontiguousarray(image[::-1])  # row 0 is v = 0
    return [_linear(level) for level in [level0, *mip_levels(level0)]]


def sample_texture(image: np.ndarray, uv: np.ndarray,
                   wrap: tuple[str, str] = ("repeat", "repeat"),
                   lod: np.ndarray | None = None, alpha: bool = False) -> np.ndarray:
    """(K, 2) uv -> (K, 3) linear colour of the (H, W, 4) uint8 sRGB ``image`` (row 0 at
    the top), or with ``alpha`` (K, 4), its alpha last. ``lod`` (K,) is lambda per sample;
    None samples level 0 (magnification)."""
    out = _sampled(image, uv, wrap, lod)
    return out if alpha else np.ascontiguousarray(out[:, :3])


def _sampled(image: np.ndarray, uv: np.ndarray, wrap: tuple[str, str],
             lod: np.ndarray | None) -> np.ndarray:
    levels = _levels(image) if lod is not None and np.any(lod > 0) else [
        _linear(np.ascontiguousarray(image[::-1]))]
    out = _bilinear(levels[0], uv, wrap)
    if lod is None or len(levels) == 1:
        return out
    top = len(levels) - 1
    minified = np.flatnonzero(lod > 0)
    lam = np.minimum(lod[minified], top)
    d1 = np.floor(lam).astype(np.int64)
    frac = np.where(d1 >= top, 0.0, lam - d1)[:, None]
    d2 = np.minimum(d1 + 1, top)
    picked = np.zeros((len(minified), 4))
    for level in np.unique(np.r_[d1, d2]):
        for which, weight in ((d1, 1.0 - frac), (d2, frac)):
            at = which == level
            if at.any():
                picked[at] += weight[at] * _bilinear(levels[level], uv[minified[at]], wrap)
    out[minified] = picked
    return out


def texture_lod(clip: np.ndarray, uv_corners: np.ndarray, pixel_x: np.ndarray,
                pixel_y: np.ndarray, width: int, height: int,
                texture_size: tuple[int, int]) -> np.ndarray:
    """(K,) lambda at pixel centres (``pixel_x``, ``pixel_y`` in GL's order, row 0 at the
    bottom) on triangles with clip-space corners ``clip`` (K, 3, 4) and ``uv_corners``
    (K, 3, 2): the exact screen derivatives of the perspective-correct UVs. The barycentrics
    are beta / sum(beta), beta = M (x_ndc, y_ndc, 1), M the inverse of the corners' (x, y, w)
    matrix, as the reference rasterises."""
    xyw = clip[..., [0, 1, 3]].transpose(0, 2, 1)
    m = np.linalg.inv(xyw)
    ndc = ((pixel_x + 0.5) / width * 2.0 - 1.0, (pixel_y + 0.5) / height * 2.0 - 1.0)
    beta = m[:, :, 0] * ndc[0][:, None] + m[:, :, 1] * ndc[1][:, None] + m[:, :, 2]
    total = beta.sum(axis=1)
    alpha = beta / total[:, None]
    size = np.asarray(texture_size, dtype=np.float64)
    lengths = []
    for axis, pixels in ((0, width), (1, height)):
        d_alpha = (m[:, :, axis] - alpha * m[:, :, axis].sum(axis=1)[:, None]) / total[:, None]
        d_uv = np.einsum("ki,kij->kj", d_alpha, uv_corners) * (2.0 / pixels) * size
        lengths.append(np.hypot(d_uv[:, 0], d_uv[:, 1]))
    with np.errstate(divide="ignore"):
        return np.asarray(np.log2(np.maximum(lengths[0], lengths[1])))
