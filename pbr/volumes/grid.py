"""Grid volume from a Mitsuba .vol file (Mitsuba's ``gridvolume``).

=============  =========  ==========  ==================================================
Parameter      Type       Default     Meaning
=============  =========  ==========  ==================================================
filename       string     (required)  the .vol file (pbr.io.vol): 1, 3 or 6 channels
filter_type    string     trilinear   ``trilinear`` or ``nearest`` lookups
wrap_mode      string     clamp       ``clamp``, ``repeat`` or ``mirror`` outside [0, 1]^3
use_grid_bbox  boolean    false       map the file's bounding box (instead of the unit
                                      cube) onto the grid
raw            boolean    false       no colour processing of 3-channel data (RGB
                                      renders do none either way)
accel          boolean    true        hardware texture lookups (CUDA; no effect here)
max_value      float      data max    the value max() reports (a medium's majorant)
to_world       transform  identity    places the unit cube the grid fills
=============  =========  ==========  ==================================================

Coordinates, as Mitsuba's Dr.Jit Texture3f lookup: a world point p goes to the unit cube
by ``to_local`` (``to_world``⁻¹, then with ``use_grid_bbox`` the map of the file's box
onto the cube); cell (x, y, z) of an (xres, yres, zres) grid is centred at
((x + ½)/xres, (y + ½)/yres, (z + ½)/zres). Trilinear lookups blend the eight nearest
centres, nearest lookups take the cell that contains the point; outside the cube the
wrap mode applies (clamp: the value of the nearest boundary cell).

``eval`` gives one channel as grey and three as RGB; ``eval_1`` one channel, the
luminance of three or the mean of six; ``eval_3`` three channels, ``eval_6`` six.

Spectral mode, as Mitsuba's spectral variants: one channel is a uniform spectrum; three
(unless ``raw``) are upsampled per cell at load, each cell's colour c stored as the model
coefficients of c / f with f = 2 max(c) beside f (pbr.textures.modal.upsample_scaled); a
trilinear lookup evaluates the eight cells' spectra at the path's wavelengths, weights them, and multiplies
by the weighted f's; ``max()`` is then the largest f. Such a grid refuses ``eval_1`` and
``eval_3``, and a raw one ``eval``. Mono mode: three channels are the luminance.
"""
from __future__ import annotations

import dataclasses
import importlib

import drjit as dr
import numpy as np

from ..color import LUMINANCE
from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..errors import SceneError
from ..io.vol import read_vol
from ..registry import register
from ..spectral import srgb_model
from ..textures import modal
from .base import Volume, luminance

FILTERS = {"trilinear": dr.FilterMode.Linear, "nearest": dr.FilterMode.Nearest}
WRAPS = {"clamp": dr.WrapMode.Clamp, "repeat": dr.WrapMode.Repeat, "mirror": dr.WrapMode.Mirror}


def _texture3f():
    return importlib.import_module(f"drjit.{jt.backend}.ad").Texture3f


@register("volume", "gridvolume")
class GridVolume(Volume):
    modes = ALL_MODES

    def __init__(self, props):
        super().__init__(props.get_transform("to_world").matrix)
        self.mode = props.mode
        self.filter_type = props.get_string("filter_type", "trilinear", choices=tuple(FILTERS))
        self.wrap_mode = props.get_string("wrap_mode", "clamp", choices=tuple(WRAPS))
        self.raw = props.get_bool("raw", False)
        self.accel = props.get_bool("accel", True)
        self.filename = props.get_path("filename")
        self.location = f"{props.location} (file {self.filename})"
        try:
            grid = read_vol(self.filename)
        except SceneError as e:
            props.error(f"{e.location}: {e.detail}")
        self.grid = grid
        self.fixed_max = props.get_float("max_value") if props.has("max_value") else None
        self.set_data(grid.data)
        if props.get_bool("use_grid_bbox", False):
            self._set_to_local(grid.bbox_matrix().astype(np.float32) @ self.to_local.astype(np.float32))

    def set_data(self, data: np.ndarray) -> None:
        """The (Z, Y, X, C) values, their statistics and lookup texture (also pbr.traverse's
        'data'; as Mitsuba's parameters_changed, a given max_value stays)."""
        self.grid = dataclasses.replace(self.grid, data=data)    # (a new grid: a failed update restores)
        self.channel_count = self.grid.channel_count
        self._max_per_channel = self.grid.max_per_channel().astype(np.float64)
        self._min_per_channel = self.grid.min_per_channel().astype(np.float64)
        self._mean = float(np.mean(self._scalar_field(data)))
        self._max = self.grid.max() if self.fixed_max is None else self.fixed_max
        #: spectral mode's 3-channel grid: cells of (coefficients, scale)
        self.upsampled = self.mode.is_spectral and self.channel_count == 3 and not self.raw
        if self.upsampled:
            data, largest = modal.upsample_scaled(data)
            self._max = largest if self.fixed_max is None else self.fixed_max
        self.texture = _texture3f()(jt.TensorXf(data), self.accel, self.accel,
                                    FILTERS[self.filter_type], WRAPS[self.wrap_mode])

    def _scalar_field(self, data: np.ndarray) -> np.ndarray:
        """What eval_1 gives at each cell (its mean over the grid is mean())."""
        if self.channel_count == 1:
            return data[..., 0]
        if self.channel_count == 3:
            return data @ np.array(LUMINANCE)
        return data.mean(axis=-1)

    def _lookup(self, it, active):
        return self.texture.eval(self.local_point(it.p), active)

    def eval(self, it, active=True):
        spectrum = self.mode.Spectrum
        if self.channel_count == 1:
            v = self._lookup(it, active)[0]
            return spectrum(v, v, v) if self.mode.is_rgb else spectrum(v)
        if self.channel_count == 3:
            if self.mode.is_mono:
                return spectrum(luminance(self._lookup(it, active)))
            if self.mode.is_spectral:
                if not self.upsampled:
                    raise ValueError(f"{self.location}: gridvolume queried for a spectrum, but its "
                                     f"conversion into spectra was disabled (raw=true)")
                return self._eval_upsampled(it, active)
            return spectrum(*self._lookup(it, active))
        raise ValueError(f"{self.location}: gridvolume queried for a colour, but it has "
                         f"{self.channel_count} channels (1 or 3 needed)")

    def _eval_upsampled(self, it, active):
        """The spectrum of an upsampled grid at it.p and it.wavelengths: the cells' spectra
        and scales weighted trilinearly (the nearest cell's, nearest), Mitsuba's
        interpolate_spectral."""
        def spectrum_of(c):
            return srgb_model.srgb_model_eval_jit(jt.Array3f(c[0], c[1], c[2]), it.wavelengths)
        p = self.local_point(it.p)
        if self.texture.filter_mode() != dr.FilterMode.Linear:
            c = self.texture.eval(p, active)
            return c[3] * spectrum_of(c)
        cells = self.texture.eval_fetch(p, active)
        xres, yres, zres = self.grid.size
        q = jt.Array3f(dr.fma(p.x, xres, -0.5), dr.fma(p.y, yres, -0.5), dr.fma(p.z, zres, -0.5))
        w1 = q - jt.Array3f(dr.floor(q))
        w0 = 1.0 - w1

        def blend(v):          # v: the eight corners, x fastest (d000, d100, d010, ..., d111)
            v00, v01 = dr.fma(w0.x, v[0], w1.x * v[1]), dr.fma(w0.x, v[4], w1.x * v[5])
            v10, v11 = dr.fma(w0.x, v[2], w1.x * v[3]), dr.fma(w0.x, v[6], w1.x * v[7])
            v0, v1 = dr.fma(w0.y, v00, w1.y * v10), dr.fma(w0.y, v01, w1.y * v11)
            return dr.fma(w0.z, v0, w1.z * v1)
        return blend([spectrum_of(c) for c in cells]) * blend([c[3] for c in cells])

    def eval_1(self, it, active=True):
        if self.upsampled:
            raise ValueError(f"{self.location}: gridvolume queried for a scalar, but its 3 channels "
                             f"are converted into spectra (raw=false)")
        v = self._lookup(it, active)
        if self.channel_count == 1:
            return v[0]
        if self.channel_count == 3:
            return luminance(v)
        return sum(v[1:], v[0]) / 6.0

    def eval_3(self, it, active=True):
        if self.channel_count != 3:
            raise ValueError(f"{self.location}: gridvolume queried for 3 channels, but it has "
                             f"{self.channel_count}")
        if self.upsampled:
            raise ValueError(f"{self.location}: gridvolume queried for 3 channels, but they are "
                             f"converted into spectra (raw=false)")
        return jt.Array3f(*self._lookup(it, active))

    def eval_6(self, it, active=True):
        if self.channel_count != 6:
            raise ValueError(f"{self.location}: gridvolume queried for 6 channels, but it has "
                             f"{self.channel_count}")
        return list(self._lookup(it, active))

    def max(self) -> float:
        return float(self._max)

    def max_per_channel(self) -> np.ndarray:
        return self._max_per_channel.copy()

    def min_per_channel(self) -> np.ndarray:
        return self._min_per_channel.copy()

    def mean(self) -> float:
        return self._mean

    def resolution(self) -> tuple[int, int, int]:
        return self.grid.size

    def __repr__(self):
        x, y, z = self.grid.size
        return (f"GridVolume({self.filename!r}, {x}x{y}x{z}x{self.channel_count}, "
                f"{self.filter_type}, max={self._max:g})")
