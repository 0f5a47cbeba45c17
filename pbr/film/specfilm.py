"""Spectral film: the radiance weighted by sensor response functions, one channel each, as
Mitsuba's ``specfilm`` (src/films/specfilm.cpp). Spectral mode only.

================ ========== ======== ======================================================
Parameter        Type       Default  Meaning
================ ========== ======== ======================================================
width, height    integer    768, 576 film size in pixels, >= 1
crop_offset_x,   integer    --       the crop window, as hdrfilm's
crop_offset_y,
crop_width,
crop_height
component_format string     float16  float16, float32 or uint32 (any case)
sample_border    boolean    false    also sample the filter's border around the crop window
(any name)       spectrum   --       a sensor response function (SRF) w_j(λ), given as
                                     wavelength:value pairs: channel ``name`` of the image;
                                     at least one
(rfilter)        rfilter    gaussian the reconstruction filter (at most one)
================ ========== ======== ======================================================

Channel j of a pixel is ∫ w_j(λ) L(λ) dλ. The camera's wavelengths are drawn from the sum of
the SRFs, W(λ) = Σ_j w_j(λ) (``Sensor::sample_wavelengths`` with the film's response): W is
tabulated at n = ceil((λmax − λmin)/r + 1) points evenly spaced over the union of the SRFs'
ranges, r the finest spacing of their pairs, and sampled by its piecewise-linear density
(the 4 wavelengths from u + k/4), each with weight ∫W. A sample of value L (times the ray's
weight) adds to channel j

    (1/4) Σ_k w_j(λ_k) L(λ_k) / W(λ_k)          (1 / W taken as 1 where W = 0),

so that dividing by the density cancels: the channels share one set of wavelengths
(Mitsuba's "combined distribution", less spectral noise than one per channel). The channels
keep the order in which the SRFs are given. The integrator must return the radiance alone
(its channels R, G, B: path, volpath, ...), as the film replaces them by the bands.
"""
from __future__ import annotations

import math
import types

import drjit as dr
import numpy as np

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..continuous_distribution import ContinuousDistribution
from ..registry import register
from ..spectral.wavelengths import sample_shifted
from .hdrfilm import HDRFilm


def _response(srf, wavelength):
    """A response's value at one wavelength per lane (jt.Float)."""
    return srf.eval(types.SimpleNamespace(wavelengths=jt.Array1f(wavelength)))[0]


@register("film", "specfilm")
class SpecFilm(HDRFilm):
    modes = ALL_MODES         # refused below outside spectral mode, as Mitsuba's

    def __init__(self, props):
        if not props.mode.is_spectral:
            props.error(f"specfilm can only be used in spectral mode (as Mitsuba's spectral variants), "
                        f"not in {props.mode.name} mode")
        names = [n for n in props.names() if props.kind(n) == "spectrum"]
        self.bands = []
        for name in names:
            srf = props.get_texture(name)
            if not hasattr(srf, "nodes"):
                props.error(f"specfilm: the response '{name}' must be wavelength:value pairs")
            self.bands.append((name, srf))
        if not self.bands:
            props.error("specfilm: at least one sensor response function (a <spectrum> of "
                        "wavelength:value pairs) is needed")
        super().__init__(props)
        self.band_names = tuple(name for name, _ in self.bands)
        self.srf = self._combined_response(props)

    def _combined_response(self, props) -> ContinuousDistribution:
        """W = Σ_j w_j tabulated on the union of their ranges at their finest spacing."""
        lo, hi, resolution = math.inf, -math.inf, math.inf
        for _, srf in self.bands:
            nodes = np.asarray(srf.nodes, dtype=np.float32)
            lo, hi = min(lo, float(nodes[0])), max(hi, float(nodes[-1]))
            resolution = min(resolution, float(np.min(np.diff(nodes))))
        n = int(math.ceil(float(np.float32(np.float32(hi - lo) / np.float32(resolution) + np.float32(1)))))
        grid = jt.Float(np.linspace(lo, hi, n, dtype=np.float32))
        total = dr.zeros(jt.Float, n)
        for _, srf in self.bands:
            total = total + _response(srf, grid)
        try:
            return ContinuousDistribution((lo, hi), np.asarray(total, np.float32), "specfilm's responses")
        except ValueError as e:
            props.error(str(e))

    # ------------------------------------------------------------------ the renderer's hooks

    def sample_wavelengths(self, mode, sample):
        """(λ, weights ∫W) of 4 wavelengths drawn from W: Sensor::sample_wavelengths."""
        u = sample_shifted(sample)
        wavelengths = jt.Array4f(*[self.srf.sample(u[k]) for k in range(4)])
        return wavelengths, jt.Array4f(self.srf.integral)

    def channels_for(self, integrator) -> tuple:
        if list(integrator.channels()) != ["R", "G", "B"]:
            raise ValueError(f"specfilm replaces the radiance channels by its bands; the integrator "
                             f"{type(integrator).__name__} gives {integrator.channels()}")
        return self.band_names

    def sample_values(self, integrator, scene, rng, ray, weight) -> list:
        """The bands of one sample: (1/4) Σ_k w_j(λ_k) L(λ_k) weight_k / W(λ_k)."""
        L, _ = integrator.sample(scene, rng, ray, True)
        value = L * weight
        wavelengths = ray.wavelengths
        inv = []
        for k in range(4):
            w = self.srf.eval_pdf(wavelengths[k])
            inv.append(value[k] * dr.select(w != 0, dr.rcp(w), 1.0))
        out = []
        for _, srf in self.bands:
            acc = dr.zeros(jt.Float, dr.width(wavelengths[0]))
            for k in range(4):
                acc = dr.fma(_response(srf, wavelengths[k]), inv[k], acc)
            out.append(acc * 0.25)
        return out

    def __repr__(self):
        return f"SpecFilm({self.size[0]}x{self.size[1]}, bands={list(self.band_names)})"
