"""A texture that is the same everywhere: what a plain float, <rgb> or <spectrum> parameter becomes."""
from __future__ import annotations

import numpy as np

from .. import jit as jt
from .base import Texture


class ConstantTexture(Texture):
    is_constant = True

    def __init__(self, value):
        v = np.asarray(value, dtype=np.float64).reshape(-1)
        #: Given as one number (Mitsuba's ``uniform`` spectrum: pbr.traverse shows a Float).
        self.uniform = v.size == 1
        if v.size == 1:
            v = np.repeat(v, 3)
        if v.size != 3:
            raise ValueError(f"constant texture needs 1 or 3 values, got {v.size}")
        if not np.all(np.isfinite(v)):
            raise ValueError(f"constant texture value {v.tolist()} is not finite")
        self.value = v

    def eval(self, si=None, active=True):
        return jt.Spectrum(*(float(c) for c in self.value))

    def eval_1(self, si=None, active=True):
        return jt.Float(float(self.value.mean()))

    def mean(self) -> float:
        return float(self.value.mean())

    def __repr__(self):
        return f"ConstantTexture({self.value.tolist()})"
