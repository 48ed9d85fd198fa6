"""The term strip, ``ambient + diffuse + specular = total``: the Phong model's sum drawn as
images side by side, each labelled (Pillow's own font), laid out for a given width."""

from __future__ import annotations

import numpy as np

from phongview.scene.terms import TERMS

#: The strip's words: each tile's label, and the sign after it.
LABELS = (*TERMS, "total")
SIGNS = ("+", "+", "=")


def tile_size(width: int, height: int) -> tuple[int, int, int]:
    """(tile width, tile height, gap) of a strip ``width`` wide, the tiles at the aspect of
    a ``width`` x ``height`` image."""
    gap = max(16, width // 40)
    tile_w = max(1, (width - 3 * gap) // 4)
    return tile_w, max(1, round(tile_w * height / width)), gap


def compose(tiles: list[np.ndarray], width: int, background: tuple[int, int, int]
            ) -> np.ndarray:
    """The strip of four (h, w, 4) uint8 ``tiles`` (ambient, diffuse, specular, total),
    ``width`` pixels wide: (H, width, 3) uint8."""
    from PIL import Image, ImageDraw, ImageFont

    tile_h, tile_w = tiles[0].shape[:2]
    gap = (width - 4 * tile_w) // 3
    label_h = max(18, tile_w // 9)
    font = ImageFont.load_default(size=max(10, label_h * 2 // 3))
    strip = Image.new("RGB", (width, tile_h + label_h), background)
    draw = ImageDraw.Draw(strip)
    ink = (235, 235, 235) if sum(background) < 384 else (20, 20, 20)
    for k, tile in enumerate(tiles):
        x = k * (tile_w + gap)
        strip.paste(Image.fromarray(np.ascontiguousarray(tile[..., :3])), (x, 0))
        draw.text((x + tile_w / 2, tile_h + label_h / 2), LABELS[k], fill=ink, font=font,
                  anchor="mm")
        if k < len(SIGNS):
            draw.text((x + tile_w + gap / 2, tile_h / 2), SIGNS[k], fill=ink, font=font,
                      anchor="mm")
    return np.asarray(strip)
