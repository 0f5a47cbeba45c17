"""Writes this scene's height map (run from anywhere; needs numpy and Pillow):

* height.png -- 64 x 64 grey, 8-bit, read raw (values in [0, 1]): a product of sines with
  4 periods along u and 3 along v plus a weaker diagonal ripple, so that both partial
  derivatives vary and neither is symmetric; smooth enough that bilinear gradients are
  well defined.
"""
from pathlib import Path

import numpy as np
from PIL import Image

HERE = Path(__file__).resolve().parent
SIZE = 64


def height() -> np.ndarray:
    y, x = (np.mgrid[0:SIZE, 0:SIZE] + 0.5) / SIZE       # texel centres in [0, 1]
    h = 0.5 + 0.35 * np.sin(2 * np.pi * 4 * x) * np.sin(2 * np.pi * 3 * y) \
        + 0.1 * np.cos(2 * np.pi * 2 * (x + y))
    return np.round(np.clip(h, 0.0, 1.0) * 255).astype(np.uint8)


if __name__ == "__main__":
    Image.fromarray(height(), "L").save(HERE / "height.png")
