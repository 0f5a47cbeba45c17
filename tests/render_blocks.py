"""Independent renders and their block means, for tests that compare images whose pixels are
correlated (a light path splats into many pixels): the statistics run over the k renders'
means of a grid of blocks, which are near normal.
"""
import numpy as np

from pbr.renderer import render

import mitsuba as mi  # noqa: E402  (after pbr, which picks the LLVM library)


def renders(scene, integrator, spp, k, seed):
    """k independent pbr renders of spp samples, seeds seed .. seed + k − 1: (k, H, W, 3)."""
    return np.stack([np.asarray(render(scene, spp=spp, seed=seed + i, integrator=integrator, progress=False),
                                dtype=np.float64)[..., :3] for i in range(k)])


def mitsuba_renders(mi_scene, spp, k, seed, integrator=None):
    """The same k renders by Mitsuba: (k, H, W, 3)."""
    return np.stack([np.array(mi.render(mi_scene, spp=spp, seed=seed + i, integrator=integrator),
                              dtype=np.float64)[..., :3] for i in range(k)])


def block_means(img, blocks):
    """(..., rows, cols, 3) means over a grid of blocks = (rows, cols) of an (..., H, W, 3) image."""
    h, w = img.shape[-3:-1]
    rows = np.linspace(0, h, blocks[0] + 1).astype(int)
    cols = np.linspace(0, w, blocks[1] + 1).astype(int)
    return np.stack([np.stack([img[..., r0:r1, c0:c1, :].mean(axis=(-3, -2))
                               for c0, c1 in zip(cols[:-1], cols[1:])], axis=-2)
                     for r0, r1 in zip(rows[:-1], rows[1:])], axis=-3)
