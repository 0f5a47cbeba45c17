"""Write sky.exr, the environment of the emitter_envmap scene: a 64×32 latitude-longitude
map (v = 0 at the zenith, +Y up; u = 0 looking along −Z, as Mitsuba's envmap).

Above the horizon a sky from deep blue at the zenith to pale at the horizon, below it a
darker brownish ground, a 3×2-texel 'sun' of radiance ~40 at u ≈ 0.3, v ≈ 0.25, and a
red patch on the horizon at u ≈ 0.75 (so that a flipped u or v is visible in the image).

    python reference_scenes/emitter_envmap/make_envmap.py
"""
from pathlib import Path

import numpy as np

from pbr.image import write_exr

WIDTH, HEIGHT = 64, 32


def sky() -> np.ndarray:
    v = (np.arange(HEIGHT) + 0.5)[:, None] / HEIGHT * np.ones((1, WIDTH))
    u = (np.arange(WIDTH) + 0.5)[None, :] / WIDTH * np.ones((HEIGHT, 1))
    img = np.empty((HEIGHT, WIDTH, 3), np.float32)
    up = v < 0.5
    t = np.clip(v / 0.5, 0.0, 1.0)                       # 0 at the zenith, 1 at the horizon
    zenith, horizon = np.array([0.15, 0.3, 0.9]), np.array([0.8, 0.85, 0.95])
    img[up] = ((1 - t[up, None]) * zenith + t[up, None] * horizon)
    img[~up] = np.array([0.25, 0.2, 0.15]) * (1.0 + 0.3 * np.cos(2 * np.pi * u[~up]))[:, None]
    img[7:9, 18:21] = [40.0, 36.0, 30.0]                 # the sun
    img[14:17, 46:50] = [2.0, 0.15, 0.1]                 # a red patch on the horizon
    return img


if __name__ == "__main__":
    write_exr(Path(__file__).with_name("sky.exr"), sky())
