"""Procedural density grids for tests, reference scenes and benchmarks (no downloaded assets).

``cloud`` is smoothed random noise at several scales inside a soft sphere: a
deterministic, puffy, non-negative density in (z, y, x) layout for pbr.io.vol.write_vol.
"""
from __future__ import annotations

import numpy as np


def _blur(a: np.ndarray, sigma: float) -> np.ndarray:
    """Separable Gaussian blur (standard deviation ``sigma`` cells), edges clamped."""
    r = max(1, int(np.ceil(3 * sigma)))
    k = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    k /= k.sum()
    for axis in range(a.ndim):
        pad = [(0, 0)] * a.ndim
        pad[axis] = (r, r)
        p = np.pad(a, pad, mode="edge")
        n = a.shape[axis]
        a = sum(w * np.take(p, np.arange(i, i + n), axis=axis) for i, w in enumerate(k))
    return a


def cloud(res=(48, 48, 48), seed: int = 0, octaves: int = 3, coverage: float = 0.6) -> np.ndarray:
    """float32 density of shape (zres, yres, xres), in [0, 1] with maximum 1: noise blurred at
    scales res/8, res/16, ... (amplitudes 1, 1/2, ...), normalised to [0, 1], times
    sqrt(1 - r²) (r: distance from the centre, 1 at the faces), minus (1 - coverage) / 2,
    clipped at 0 and rescaled so that the densest cell is 1."""
    xres, yres, zres = res
    rng = np.random.default_rng(seed)
    shape = (zres, yres, xres)
    noise = np.zeros(shape)
    for o in range(octaves):
        field = _blur(rng.standard_normal(shape), max(xres, yres, zres) / (8 * 2 ** o))
        noise += field / (field.std() + 1e-12) * 0.5 ** o
    noise = (noise - noise.min()) / (np.ptp(noise) + 1e-12)
    z, y, x = np.meshgrid(*((np.arange(k) + 0.5) / k * 2 - 1 for k in shape), indexing="ij")
    falloff = np.clip(1 - (x ** 2 + y ** 2 + z ** 2), 0, 1)
    d = np.clip(noise * np.sqrt(falloff) - (1 - coverage) * 0.5, 0, None)
    return (d / max(d.max(), 1e-12)).astype(np.float32)
