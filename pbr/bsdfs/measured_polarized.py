"""Measured polarized reflectance, as Mitsuba's `measured_polarized` renders it in its RGB
variants: the pBRDF data set of Baek et al. 2020, "Image-Based Acquisition and Modeling of
Polarimetric Reflectance", at one wavelength, unpolarized (the Mueller matrix's intensity
element M00, the same in R, G and B). One-sided (black from the back), isotropic.

============ ====== ========== =============================================================
Parameter    Type   Default    Meaning
============ ====== ========== =============================================================
filename     string (required) the ``.pbsdf`` tensor file (pbr.io.tensorfile) of a pBRDF
wavelength   float  −1         the wavelength (nm) rendered, > 0; interpolated linearly
                               between the file's, clamped to their range (the data set's:
                               450 to 650). −1 (all wavelengths: M00 at each of the path's)
                               needs spectral mode, as Mitsuba's spectral variants; in RGB
                               and mono mode loading fails without a wavelength
alpha_sample float  0.1        GGX roughness α of the sampling proxy, >= 0 (clamped to
                               1e-4); any value renders correctly, a close one with less
                               noise
============ ====== ========== =============================================================

The file holds the pBRDF ``M`` (float32, shape (N_φd, N_θd, N_θh, N_λ, 4, 4): Mueller
matrices in C order) on the grid of the Rusinkiewicz angles ``phi_d``, ``theta_d``,
``theta_h`` (float32, rank 2, radians; the N values are those of the first row) and the
wavelengths ``wvls`` (uint16, rank 1, nm; at most 5, all Mitsuba reads). Invalid
configurations are NaN in the data set; a NaN that the interpolation touches makes the
value NaN, as in Mitsuba's RGB variants (its polarized ones zero such values), and the
film drops the sample.

With light arriving along −ŵo and leaving along ŵi (ŵo = wo, ŵi = wi for radiance, swapped
for importance), both are rotated about the normal by −φ(ŵi) and then

    h = (ŵo + ŵi)/|ŵo + ŵi|,  θh = acos h_z,  θd = acos(h·ŵo),
    φd = atan2(b·p, t·p),  b = n×h/|n×h|,  t = b×h/|b×h|,  p = ŵo − (ŵo·h)h normalised;

    f(wi, wo) cos θo = max(0, M00(φd, θd, θh, λ)) cos θo,

M00 interpolated multilinearly (Mitsuba's Marginal2D<4>). Sampling draws the cosine
hemisphere with probability 0.1, else reflects wi about a GGX visible normal of
α = ``alpha_sample``; the mixture's density is

    pdf(wo) = 0.1 cos θo/π + 0.9 D_wi(h)/(4 wo·h),  h = (wi + wo)/|wi + wo|.

Differences from Mitsuba:

- pbr refuses files Mitsuba takes and misreads: more than five wavelengths (it copies five
  into a fixed array), an ``M`` of the wrong shape whose last two extents are not 4 × 4 (a
  misplaced parenthesis in its check lets those through), grids that do not increase (its
  binary search assumes they do) and infinite values; and a wavelength <= 0 or a negative
  ``alpha_sample``, which it clamps.
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..core.spectrum import ALL_MODES
from ..distribution2d import MarginalContinuous2D
from ..errors import SceneError
from ..io.tensorfile import read_tensor_file, typed_field
from ..registry import register
from .base import BSDF, BSDFFlags, BSDFSample, TransportMode, has_flag
from .microfacet import GGX, MicrofacetDistribution

COSINE_WEIGHT = 0.1            # Mitsuba's COSINE_HEMISPHERE_PDF_WEIGHT
MICROFACET_WEIGHT = float(np.float32(1) - np.float32(COSINE_WEIGHT))
TWO_PI = float(2 * np.float32(np.pi))
MAX_WAVELENGTHS = 5            # measured_polarized.cpp copies five values of 'wvls'

#: field -> (dtype, rank), as measured_polarized.cpp checks them
FIELDS = {"phi_d": ("float32", 2), "theta_d": ("float32", 2), "theta_h": ("float32", 2),
          "wvls": ("uint16", 1), "M": ("float32", 6)}
ANGLES = ("phi_d", "theta_d", "theta_h")


@dataclass
class PolarizedData:
    """The grid and pBRDF of a .pbsdf file, checked (read_measured_polarized)."""
    params: list               # [φd, θd, θh, λ] grid values, float32
    mueller: np.ndarray        # (N_φd, N_θd, N_θh, N_λ, 4, 4) float32


def _grid(a, name, where):
    """A grid axis: finite and strictly increasing (the interpolation's binary search)."""
    if len(a) < 1 or not np.all(np.isfinite(a)) or np.any(np.diff(a) <= 0):
        raise SceneError(f"field '{name}' {a.tolist()} must be non-empty, finite and increasing", where)
    return a


def read_measured_polarized(path) -> PolarizedData:
    """The grid and pBRDF of a .pbsdf file; SceneError naming the file for what Mitsuba's
    measured_polarized.cpp rejects and for what its lookups assume (increasing grids, at
    most five wavelengths, no infinite values)."""
    where = str(path)
    f = read_tensor_file(path)
    a = {name: typed_field(f, name, FIELDS, "pBRDF file", where) for name in FIELDS}
    sizes = [a[name].shape[1] for name in ANGLES] + [a["wvls"].shape[0]]
    if a["M"].shape != (*sizes, 4, 4):
        raise SceneError(f"field 'M' has shape {list(a['M'].shape)}, expected {[*sizes, 4, 4]} "
                         f"(phi_d, theta_d, theta_h, wvls extents, then a 4 x 4 Mueller matrix)", where)
    if not 1 <= sizes[3] <= MAX_WAVELENGTHS:
        raise SceneError(f"field 'wvls' has {sizes[3]} wavelengths, Mitsuba reads 1 to {MAX_WAVELENGTHS}", where)
    if np.any(np.isinf(a["M"])):
        raise SceneError("field 'M' has infinite values (NaN marks invalid configurations)", where)
    params = [_grid(a[name].reshape(-1)[:n], name, where) for name, n in zip(ANGLES, sizes)]
    params.append(_grid(a["wvls"].astype(np.float32), "wvls", where))
    return PolarizedData(params, a["M"])


def rotate_z(v, angle):
    """v rotated by ``angle`` about +z (Rodrigues' formula, in Mitsuba's operation order):
    v cos + z (v·z)(1 − cos) + sin z × v."""
    s, c = dr.sincos(angle)
    return jt.Array3f(v.x * c - s * v.y, v.y * c + s * v.x, v.z * c + v.z * (1.0 - c))


def rusinkiewicz(i, o):
    """(φd, θh, θd) of the pair (i, o), with the formulas of the module docstring."""
    h = dr.normalize(i + o)
    n = jt.Array3f(0.0, 0.0, 1.0)
    b = dr.normalize(dr.cross(n, h))
    t = dr.normalize(dr.cross(b, h))
    theta_d, theta_h = dr.safe_acos(dr.dot(h, i)), dr.safe_acos(dr.dot(n, h))
    i_prj = dr.normalize(i - dr.dot(i, h) * h)
    cos_phi_d = dr.clip(dr.dot(t, i_prj), -1.0, 1.0)
    sin_phi_d = dr.clip(dr.dot(b, i_prj), -1.0, 1.0)
    return dr.atan2(sin_phi_d, cos_phi_d), theta_h, theta_d


def azimuth(v):
    """φ of v in [0, 2π)."""
    p = dr.atan2(v.y, v.x)
    return dr.select(p < 0, p + TWO_PI, p)


@register("bsdf", "measured_polarized")
class MeasuredPolarized(BSDF):
    flags = int(BSDFFlags.GlossyReflection | BSDFFlags.FrontSide)
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.alpha_sample = props.get_float("alpha_sample", 0.1, min=0.0)
        wavelength = props.get_float("wavelength", -1.0)
        if wavelength == -1.0 and not self.mode.is_spectral:
            props.error(f"in {self.mode.name} mode the measured polarized BSDF renders one wavelength, which "
                        "the 'wavelength' parameter must give (all wavelengths need spectral mode, as "
                        "Mitsuba's spectral variants)")
        if wavelength <= 0 and wavelength != -1.0:
            props.error(f"'wavelength' must be > 0 (nm), got {wavelength}")
        self.wavelength = wavelength
        self.filename = props.get_path("filename")
        try:
            d = read_measured_polarized(self.filename)
        except SceneError as e:
            props.error(f"{e.location}: {e.detail}")
        # eval at the Mueller grid's corner (0, 0) reads its patch M00, M01, M10, M11 (the
        # last three with weight 0, but a NaN among them makes the value NaN)
        self.m00 = MarginalContinuous2D(np.ascontiguousarray(d.mueller[..., :2, :2]), d.params,
                                        normalize=False, sampling=False, what="M")

    def _enabled(self, ctx) -> bool:
        return bool(has_flag(ctx.type_mask, BSDFFlags.GlossyReflection))

    def _distribution(self):
        return MicrofacetDistribution(GGX, self.alpha_sample, self.alpha_sample, True, True)

    def eval(self, ctx, si, wo, active=True):
        active = active & (si.wi.z > 0) & (wo.z > 0)
        if not self._enabled(ctx):
            return dr.zeros(self.mode.Spectrum, dr.width(wo))
        radiance = ctx.mode == TransportMode.Radiance
        wo_hat, wi_hat = (wo, si.wi) if radiance else (si.wi, wo)
        phi_std = -azimuth(wi_hat)
        phi_d, theta_h, theta_d = rusinkiewicz(rotate_z(wo_hat, phi_std), rotate_z(wi_hat, phi_std))
        if self.wavelength == -1.0:        # spectral mode: M00 at each of the path's wavelengths
            lam = [si.wavelengths[k] for k in range(4)]
        else:
            lam = [dr.full(jt.Float, self.wavelength, dr.width(phi_d))]
        value = self.mode.Spectrum(*(dr.maximum(0.0, self.m00.eval(jt.Array2f(0.0, 0.0),
                                                                   [phi_d, theta_d, theta_h, w], active))
                                     for w in lam))
        return dr.select(active, value * wo.z, 0.0)

    def pdf(self, ctx, si, wo, active=True):
        if not self._enabled(ctx):
            return dr.zeros(jt.Float, dr.width(wo))
        h = dr.normalize(wo + si.wi)
        pdf_cosine = warp.square_to_cosine_hemisphere_pdf(wo)
        pdf_microfacet = self._distribution().pdf(si.wi, h) / (4.0 * dr.dot(wo, h))
        pdf = pdf_cosine * COSINE_WEIGHT + pdf_microfacet * MICROFACET_WEIGHT
        return dr.select(active & (si.wi.z > 0) & (wo.z > 0), pdf, 0.0)

    def sample(self, ctx, si, sample1, sample2, active=True):
        n = dr.width(si.wi)
        active = (jt.Bool(active) | dr.zeros(jt.Bool, n)) & (si.wi.z > 0)
        if not self._enabled(ctx):
            active = dr.zeros(jt.Bool, n)
        cosine = active & (sample1 < COSINE_WEIGHT)
        microfacet = active & ~cosine
        m, _ = self._distribution().sample(si.wi, sample2)
        wo = dr.select(cosine, warp.square_to_cosine_hemisphere(sample2), dr.zeros(jt.Array3f, n))
        wo = dr.select(microfacet, dr.fma(m, 2.0 * dr.dot(si.wi, m), -si.wi), wo)   # wi reflected about m
        pdf = self.pdf(ctx, si, wo, active)
        value = self.eval(ctx, si, wo, active)
        bs = BSDFSample(wo=wo, pdf=pdf, eta=dr.full(jt.Float, 1.0, n),
                        sampled_type=dr.full(jt.UInt32, int(BSDFFlags.GlossyReflection), n),
                        sampled_component=dr.zeros(jt.UInt32, n))
        return bs, dr.select(active & (pdf > 0), value / pdf, 0.0)

    def __repr__(self):
        return f"MeasuredPolarized({self.filename!r}, wavelength={self.wavelength})"
