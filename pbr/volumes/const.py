"""Constant volume (Mitsuba's ``constvolume``).

=========  =======================  ========  ===========================================
Parameter  Type                     Default   Meaning
=========  =======================  ========  ===========================================
value      float, rgb or spectrum   1.0       the value everywhere (unbounded: any >= 0
                                              or negative number; media check their own)
to_world   transform                identity  places the unit cube that is the volume's
                                              bounding box (heterogeneous media end there)
=========  =======================  ========  ===========================================

As in Mitsuba 3.9.1: ``eval`` gives the value, ``eval_1`` its channel mean, ``max``
its largest channel; the bounding box is to_world([0, 1]^3) although the value does
not depend on the point, which is why a heterogeneous medium with constvolume
densities ends at that box. Mitsuba wraps a plain float/rgb/spectrum parameter of a
medium or phase function in one of these (see Properties.get_volume).

In spectral and mono mode the value is the mode's spectrum (pbr.textures.modal), evaluated at
``it.wavelengths``; ``max`` and ``eval_1`` are then its mean (Mitsuba's srgb ``max()`` is
srgb_model_mean), as Mitsuba's.
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..errors import SceneError
from ..kinds import Batchable, components
from ..registry import register
from .base import Volume


@register("volume", "constvolume")
class ConstVolume(Volume, Batchable):
    is_constant = True
    modes = ALL_MODES
    # eval and eval_1 read these: in a kind of media, gathered per lane (and, in spectral and
    # mono mode, ``texture``'s own parameters)
    kind_params = ("_rgb", "_mean")
    kind_ignore = ("id", "value", "location", "uniform")

    def __init__(self, props=None, *, value=None, location: str = ""):
        if props is not None:
            super().__init__(props.get_transform("to_world").matrix)
            value = props.get_texture("value", 1.0, unbounded=True)
            location = props.location
            if not getattr(value, "is_constant", False):
                props.error(f"constvolume: 'value' must be a float, rgb or spectrum, got the "
                            f"spatially varying texture {type(value).__name__}")
        else:
            super().__init__()
        self.uniform = bool(getattr(value, "uniform", False))   # given as one number (pbr.traverse)
        self.location = location
        mode = getattr(value, "mode", None)
        #: the mode's spectrum (pbr.textures.modal) outside RGB mode, else None
        self.texture = value if mode is not None and not mode.is_rgb else None
        self.set_value(np.asarray(value.value, dtype=np.float64))

    def set_value(self, value: np.ndarray) -> None:
        """The (3,) RGB value (other modes: as given) and what eval reads of it (also
        pbr.traverse's)."""
        self.value = value
        self._rgb = None if self.texture is not None else self.value.astype(np.float32).astype(np.float64)
        self._mean = self.mean()

    @classmethod
    def of(cls, texture, location: str = "") -> "ConstVolume":
        """The constvolume Mitsuba makes of a constant texture parameter."""
        if not getattr(texture, "is_constant", False):
            raise SceneError(f"a spatially varying texture ({type(texture).__name__}) cannot be "
                             f"used as a volume: give a volume plugin (gridvolume) instead", location)
        return cls(value=texture, location=location)

    def eval(self, it, active=True):
        n = dr.width(it.p)
        if self.texture is not None:
            return self.texture.eval(it, active) + dr.zeros(self.texture.mode.Spectrum, n)
        return jt.Spectrum(*(c + dr.zeros(jt.Float, n) for c in components(self._rgb)))

    def eval_1(self, it, active=True):
        return jt.Float(self._mean) + dr.zeros(jt.Float, dr.width(it.p))

    def max(self) -> float:
        if self.texture is not None:
            return float(np.float32(self.texture.mean()))
        return float(np.float32(self.value.max()))

    def max_per_channel(self) -> np.ndarray:
        return self.value.copy()

    def min_per_channel(self) -> np.ndarray:
        return self.value.copy()

    def mean(self) -> float:
        if self.texture is not None:
            return float(np.float32(self.texture.mean()))
        return float(np.float32(self.value.astype(np.float32).mean(dtype=np.float32)))

    def __repr__(self):
        return f"ConstVolume({self.value.tolist()})"
