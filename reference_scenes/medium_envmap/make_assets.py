"""Write the assets of the medium_envmap scene (pbr's own code, no downloads):

* cloud.vol -- a 32³ density grid in [0, 1] from pbr.volumes.procedural.cloud (seed 3),
  bounding box [0, 1]³ (the scene's gridvolume to_world places it);
* sky.exr   -- a 64×32 latitude-longitude sky: blue at the zenith, pale at the horizon,
  a dark ground and a bright 'sun' of radiance ~30 (u ≈ 0.3, v ≈ 0.2).

    python reference_scenes/medium_envmap/make_assets.py
"""
from pathlib import Path

import numpy as np

from pbr.image import write_exr
from pbr.io.vol import write_vol
from pbr.volumes.procedural import cloud

HERE = Path(__file__).parent


def sky(width=64, height=32) -> np.ndarray:
    v = (np.arange(height) + 0.5)[:, None] / height * np.ones((1, width))
    img = np.empty((height, width, 3), np.float32)
    up = v < 0.5
    t = np.clip(v / 0.5, 0.0, 1.0)
    zenith, horizon = np.array([0.2, 0.35, 0.9]), np.array([0.85, 0.85, 0.9])
    img[up] = (1 - t[up, None]) * zenith + t[up, None] * horizon
    img[~up] = [0.2, 0.17, 0.14]
    img[5:8, 18:21] = [30.0, 27.0, 22.0]
    return img


if __name__ == "__main__":
    write_vol(HERE / "cloud.vol", cloud((32, 32, 32), seed=3))
    write_exr(HERE / "sky.exr", sky())
