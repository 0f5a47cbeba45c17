"""Writes this scene's texture (run from anywhere; needs numpy and Pillow):

* normal.png -- 64 x 64 RGB tangent-space normal map, the 8-bit encoding (n + 1) / 2 of the
  normals of the ripple height field z = 0.04 cos(2π 6 r), r the distance from the centre
  of the uv square: n ∝ (−∂z/∂u, −∂z/∂v, 1).
"""
from pathlib import Path

import numpy as np
from PIL import Image

HERE = Path(__file__).resolve().parent


def texel_centres(width, height):
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(height) + 0.5) / height
    return np.meshgrid(u, v)          # rows are v (row 0 at the top of the file)


def normal_map():
    u, v = texel_centres(64, 64)
    du, dv = u - 0.5, v - 0.5
    r = np.maximum(np.hypot(du, dv), 1e-9)
    dz_dr = -0.04 * 2 * np.pi * 6 * np.sin(2 * np.pi * 6 * r)
    n = np.stack([-dz_dr * du / r, -dz_dr * dv / r, np.ones_like(r)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return np.round((n + 1) / 2 * 255).astype(np.uint8)


if __name__ == "__main__":
    Image.fromarray(normal_map(), "RGB").save(HERE / "normal.png")
