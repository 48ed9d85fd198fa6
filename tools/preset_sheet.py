"""The material presets on a sphere, one labelled tile each: ``python tools/preset_sheet.py
docs/presets.png`` (the README's sheet)."""

from __future__ import annotations

import sys

import numpy as np
from PIL import Image, ImageDraw, ImageFont

import phongview
from phongview.geometry import shapes

TILE, LABEL, COLUMNS = 150, 22, 7


def main(out: str) -> None:
    presets = phongview.materials()
    rows = -(-len(presets) // COLUMNS)
    sheet = Image.new("RGB", (COLUMNS * TILE, rows * (TILE + LABEL)), (13, 13, 15))
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default(size=13)
    with phongview.Renderer() as renderer:
        for k, (name, material) in enumerate(presets.items()):
            mesh = shapes.icosphere(5, material=material)
            scene = phongview.Scene.from_mesh((np.zeros((3, 3)), np.array([[0, 1, 2]])),
                                              width=TILE, height=TILE)
            image = renderer.render(scene.with_settings(view="front"), mesh)
            x, y = (k % COLUMNS) * TILE, (k // COLUMNS) * (TILE + LABEL)
            sheet.paste(Image.fromarray(image[..., :3]), (x, y))
            draw.text((x + TILE / 2, y + TILE + LABEL / 2), name, fill=(225, 225, 225),
                      font=font, anchor="mm")
    sheet.save(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "presets.png")
