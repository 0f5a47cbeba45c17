"""Mitsuba's ``scalar_spectral`` variant for the tests of pbr.spectral, and conversions between
pbr's Dr.Jit arrays of 4 wavelengths and numpy."""
import contextlib

import numpy as np

from pbr import jit as jt

import mitsuba  # noqa: E402  (after pbr, which picks the LLVM library)


@contextlib.contextmanager
def scalar_spectral():
    """Mitsuba with the scalar_spectral variant for the block; the previous variant afterwards."""
    old = mitsuba.variant()
    mitsuba.set_variant("scalar_spectral")
    try:
        yield mitsuba
    finally:
        if old is not None:
            mitsuba.set_variant(old)


def array4(a) -> jt.Array4f:
    """jt.Array4f of an (n, 4) array."""
    a = np.asarray(a, dtype=np.float32).reshape(-1, 4)
    return jt.Array4f(*[jt.floats(a[:, k]) for k in range(4)])


def lanes(a) -> np.ndarray:
    """(n, 4) float32 numpy of a jt.Array4f."""
    return np.stack([np.array(a[k], dtype=np.float32) for k in range(4)], axis=1)


def rows(a) -> np.ndarray:
    """(n, 3) float32 numpy of a jt.Array3f (or a triple of jt.Float)."""
    return np.stack([np.array(a[k], dtype=np.float32) for k in range(3)], axis=1)
