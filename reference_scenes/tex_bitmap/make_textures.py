"""Writes this scene's small textures (run from anywhere; needs numpy, Pillow and OpenEXR):

* pattern.png -- 16 x 12 RGB, 8-bit sRGB-encoded: red ramps along x, green along y, blue a
  checker of 4 x 4 texels, so that orientation, filtering and wrapping show.
* pattern.exr -- 8 x 8 RGB float32 (linear): smooth colour waves and one bright texel
  row, values in [0.05, 0.95].
* grey.png    -- 8 x 8 grey, 8-bit, read raw: a diagonal ramp.
"""
from pathlib import Path

import numpy as np
import OpenEXR
from PIL import Image

HERE = Path(__file__).resolve().parent


def pattern_png():
    y, x = np.mgrid[0:12, 0:16]
    r = x / 15
    g = y / 11
    b = ((x // 4 + y // 4) % 2) * 0.9 + 0.05
    return np.round(np.stack([r, g, b], -1) * 255).astype(np.uint8)


def pattern_exr():
    y, x = np.mgrid[0:8, 0:8].astype(np.float32)
    r = 0.5 + 0.45 * np.sin(0.9 * x)
    g = 0.5 + 0.45 * np.cos(0.7 * y + 0.3 * x)
    b = np.full_like(r, 0.2)
    b[2] = 0.95
    return np.stack([r, g, b], -1).astype(np.float32)


def grey_png():
    y, x = np.mgrid[0:8, 0:8]
    return np.round((x + y) / 14 * 230 + 10).astype(np.uint8)


if __name__ == "__main__":
    Image.fromarray(pattern_png(), "RGB").save(HERE / "pattern.png")
    Image.fromarray(grey_png(), "L").save(HERE / "grey.png")
    rgb = pattern_exr()
    channels = {c: np.ascontiguousarray(rgb[:, :, k]) for k, c in enumerate("RGB")}
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, channels) as f:
        f.write(str(HERE / "pattern.exr"))
