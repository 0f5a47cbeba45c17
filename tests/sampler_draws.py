"""Draws of a sampler in the renderer's layout, for the sampler tests: each pixel's samples
split over render passes, the lanes of a pass pixel-major (as pbr.renderer lays them out)."""
import numpy as np

from pbr import jit as jt


def pass_draws(sampler, n_pixels, seed, plan, passes, resolution=None):
    """Values (coordinates × pixels × samples) of draws ``plan`` (1: next_1d, 2: next_2d) for
    n_pixels pixels (in a sample window of ``resolution`` = (width, height), None: the
    sampler's default), the samples of each pixel split over ``passes`` render passes."""
    n = sampler.sample_count
    bounds = np.linspace(0, n, passes + 1).astype(int)
    out = np.zeros((sum(plan), n_pixels, n), dtype=np.float32)
    for a, b in zip(bounds[:-1], bounds[1:]):
        chunk = b - a
        pixel = jt.uints(np.repeat(np.arange(n_pixels), chunk))
        sample = jt.uints(np.tile(np.arange(a, b), n_pixels))
        st = sampler.rng(n_pixels * chunk, seed, 0, pixel=pixel, sample=sample, resolution=resolution)
        row = 0
        for k in plan:
            v = st.next_1d() if k == 1 else st.next_2d()
            for c in ([v] if k == 1 else [v.x, v.y]):
                out[row, :, a:b] = np.array(c).reshape(n_pixels, chunk)
                row += 1
    return out


def window_draws(sampler, width, height, seed, plan, passes):
    """pass_draws for every pixel of a width × height sample window."""
    return pass_draws(sampler, width * height, seed, plan, passes, resolution=(width, height))
