"""Writes the SDF grids of this scene (run from anywhere): torus.vol, a torus blended with a
sphere (smooth minimum), and blob.vol, a sphere displaced by a low-frequency wave; both on
32³ grids over the unit cube (Mitsuba 3.9.1 needs nx = nz, see tests/test_sdfgrid.py)."""
from pathlib import Path

import numpy as np

from pbr.io.vol import write_vol

HERE = Path(__file__).resolve().parent
N = 32


def grid():
    z, y, x = np.meshgrid(*(np.linspace(0, 1, N),) * 3, indexing="ij")
    return x - 0.5, y - 0.5, z - 0.5


def smooth_min(a, b, k):
    h = np.clip(0.5 + 0.5 * (b - a) / k, 0, 1)
    return b * (1 - h) + a * h - k * h * (1 - h)


def main():
    x, y, z = grid()
    torus = np.hypot(np.hypot(x, z) - 0.28, y) - 0.1
    ball = np.sqrt(x ** 2 + (y - 0.12) ** 2 + z ** 2) - 0.16
    write_vol(HERE / "torus.vol", smooth_min(torus, ball, 0.08)[..., None].astype(np.float32))
    r = np.sqrt(x ** 2 + y ** 2 + z ** 2)
    blob = r - 0.33 - 0.04 * np.sin(9 * x) * np.sin(7 * y + 1) * np.sin(8 * z + 2)
    write_vol(HERE / "blob.vol", blob[..., None].astype(np.float32))


if __name__ == "__main__":
    main()
