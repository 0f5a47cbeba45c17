"""How a colour becomes a Spectrum in the spectral and mono modes (pbr.spectral.mode): the one
place that says it, for every plugin family, as Mitsuba 3.9's ``Properties::get_texture_impl``
(src/core/properties.cpp) and its ``srgb``, ``d65``, ``uniform`` and ``blackbody`` spectra
(src/spectra/*.cpp) do. RGB mode keeps pbr.textures.constant.ConstantTexture.

=====================  ==================================  =================================
a parameter given as   spectral mode                       mono mode
=====================  ==================================  =================================
float v, reflectance   uniform v                           uniform v
float v, emitter       D65 · upsampled grey v (= v·D65)    uniform v
rgb c, reflectance     upsampled c (Jakob–Hanika)          uniform luminance(c)
rgb c, emitter         D65 · f · upsampled(c / f)          uniform luminance(c)
<spectrum> v           uniform v                           uniform v
<spectrum> λ:v pairs   irregular: linear between pairs     uniform luminance(its sRGB)
absent, default d      emitter: d · D65; else uniform d    uniform d
=====================  ==================================  =================================

with f = 2 max(c) (``D65Spectrum``: the upsampling model takes colours in [0, 1]; a largest
channel of ½ gives a smooth spectrum). "Upsampled" is pbr.spectral.srgb_model's s(λ) of the
colour's coefficients (the colour clamped to [0, 1] first, as ``srgb_model_fetch`` does); D65
is Mitsuba's ``regular`` spectrum of the table values D65ᵢ · scale / ∫D65 ȳ, each rounded to
float32 after a float64 product, interpolated linearly every 5 nm on [360, 830] nm and 0
outside; ``uniform`` is its value at every wavelength; luminance(c) = 0.212671 r + 0.715160 g
+ 0.072169 b in float32.

A measured conductor's IOR (Mitsuba's ``ior_from_file``) is its .spd data as pairs, integrated
to sRGB without D65 and unbounded for mono (``sampled``). An RGB bitmap's texels are upsampled
the same way, once each, at load (upsample_texels), and
a lookup evaluates the spectra of the texels before filtering them (eval_upsampled_bitmap).

Every texture here is a constant (``is_constant``) whose ``value`` is the colour as given
(for the plugins' range checks) and whose leaf parameters a kind gathers per lane (pbr.kinds):
eval(si) reads the lane's wavelengths from ``si.wavelengths``.
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import color
from .. import jit as jt
from ..core.spectrum import CIE_D65_NORMALIZATION, CIE_MAX, CIE_MIN, CIE_SAMPLES, spectrum_list_to_srgb
from ..kinds import Batchable, components, gather
from ..spectral import blackbody, srgb_model
from .base import Texture

#: Mitsuba's luminance() weights, float32.
LUMINANCE = np.array([0.212671, 0.715160, 0.072169], dtype=np.float32)


def luminance32(rgb) -> float:
    """Y of a linear sRGB colour in float32, summed left to right as Mitsuba's luminance()."""
    c = np.asarray(rgb, dtype=np.float32)
    return float(np.float32(np.float32(c[0] * LUMINANCE[0]) + np.float32(c[1] * LUMINANCE[1]))
                 + np.float32(c[2] * LUMINANCE[2]))


class ModalTexture(Batchable, Texture):
    """A constant Spectrum of a mode other than RGB."""
    is_constant = True
    kind_ignore = ("id", "value")

    def __init__(self, mode, value):
        self.id = None
        self.mode = mode
        self.value = np.asarray(value, dtype=np.float64).reshape(-1)   # as given: for checks only

    def eval_1(self, si=None, active=True):
        return jt.Float(self.mean_value)

    def mean(self) -> float:
        return float(self.mean_value)


class UniformSpectrum(ModalTexture):
    """The same value at every wavelength (Mitsuba's ``uniform``; mono mode's every constant)."""
    kind_params = ("level", "mean_value")

    def __init__(self, mode, level: float, value=None):
        super().__init__(mode, level if value is None else value)
        self.level = float(np.float32(level))
        self.mean_value = self.level

    def eval(self, si=None, active=True):
        return self.mode.Spectrum(self.level)

    def eval_1(self, si=None, active=True):
        return jt.Float(self.level)

    def __repr__(self):
        return f"UniformSpectrum({self.level}, {self.mode.name})"


class UpsampledSpectrum(ModalTexture):
    """s(λ) of Jakob–Hanika coefficients, times a D65 table where ``d65`` is one (an emitter's
    colour); ``coeffs`` None: the D65 table alone."""
    kind_params = ("coeffs", "d65", "mean_value")

    def __init__(self, mode, value, coeffs, d65_scale: float | None):
        super().__init__(mode, value)
        self.coeffs = None if coeffs is None else np.asarray(coeffs, dtype=np.float32)
        table = None if d65_scale is None else d65_table(d65_scale)
        self.d65 = None if table is None else jt.floats(table)
        # a reflectance: Mitsuba's srgb mean (srgb_model_mean, 16 wavelengths); with D65 the
        # mean over the visible range (only the light sampler's power weights read it)
        self.mean_value = (float(srgb_model.srgb_model_mean(self.coeffs)) if table is None and coeffs is not None
                           else float(_mean_over_visible(self.coeffs, table)))

    def eval(self, si, active=True):
        wavelengths = si.wavelengths
        if self.coeffs is None:
            return regular_eval(self.d65, wavelengths)
        s = srgb_model.srgb_model_eval_jit(jt.Array3f(*components(self.coeffs)), wavelengths)
        return s if self.d65 is None else regular_eval(self.d65, wavelengths) * s

    def __repr__(self):
        return f"UpsampledSpectrum({self.value.tolist()}, d65={self.d65 is not None})"


class BlackbodySpectrum(ModalTexture):
    """Planck's law B(λ, T) in W·m⁻²·sr⁻¹·nm⁻¹ on [wavelength_min, wavelength_max], 0 outside
    (Mitsuba's ``blackbody`` in spectral variants; pbr.spectral.blackbody)."""
    kind_params = ("temperature", "mean_value")

    def __init__(self, mode, temperature: float, wavelength_range):
        super().__init__(mode, temperature)
        self.temperature = float(temperature)
        self.wavelength_range = tuple(float(w) for w in wavelength_range)
        grid = np.linspace(CIE_MIN, CIE_MAX, 471)
        self.mean_value = float(blackbody.blackbody_radiance(grid, self.temperature, self.wavelength_range).mean())

    def eval(self, si, active=True):
        return blackbody.blackbody_radiance_jit(si.wavelengths, self.temperature, self.wavelength_range)

    def __repr__(self):
        return f"BlackbodySpectrum({self.temperature} K)"


class IrregularSpectrum(ModalTexture):
    """A spectrum of (λᵢ, vᵢ) pairs, linear in between and 0 outside [λ₀, λₙ₋₁] (Mitsuba's
    ``irregular``: IrregularContinuousDistribution::eval_pdf, float32): i is the first node
    with λᵢ ≥ λ (binary search), clamped to [1, n − 1], and v = v_{i−1} + t (vᵢ − v_{i−1}),
    t = (λ − λ_{i−1}) / (λᵢ − λ_{i−1}). Its nodes are compared by identity: each instance is
    a kind of its own."""

    def __init__(self, mode, wavelengths, values):
        nodes = np.asarray(wavelengths, dtype=np.float32)
        y = np.asarray(values, dtype=np.float32)
        super().__init__(mode, y)
        self.count = int(nodes.size)
        self.wavelength_range = (float(nodes[0]), float(nodes[-1]))
        self.nodes, self.values = jt.floats(nodes), jt.floats(y)
        # Mitsuba's: the integral of the piecewise linear spectrum over its own range
        self.mean_value = float(np.trapezoid(y.astype(np.float64), nodes.astype(np.float64))
                                / (float(nodes[-1]) - float(nodes[0])))

    def eval(self, si, active=True):
        wavelengths = si.wavelengths
        return type(wavelengths)(*[self._eval(wavelengths[k]) for k in range(len(wavelengths))])

    def _eval(self, x):
        lo, hi = self.wavelength_range
        active = (x >= lo) & (x <= hi)
        index = _lower_bound(self.nodes, self.count, x, active)
        index = dr.maximum(dr.minimum(index, self.count - 1), 1) - 1
        x0 = dr.gather(jt.Float, self.nodes, index, active)
        x1 = dr.gather(jt.Float, self.nodes, index + 1, active)
        y0 = dr.gather(jt.Float, self.values, index, active)
        y1 = dr.gather(jt.Float, self.values, index + 1, active)
        t = (x - x0) / (x1 - x0)
        return dr.select(active, dr.fma(t, y1 - y0, y0), 0.0)

    def __repr__(self):
        return f"IrregularSpectrum({self.count} nodes on {self.wavelength_range} nm)"


class ScaledSpectrum(ModalTexture):
    """``scale`` times a constant modal spectrum: an emitter given by an amount (lm, cd, nit,
    lx, W) in spectral or mono mode (pbr.emitters.units)."""
    kind_params = ("scale", "mean_value")

    def __init__(self, texture: ModalTexture, scale: float):
        super().__init__(texture.mode, texture.value * scale)
        self.texture = texture
        self.scale = float(scale)
        self.mean_value = texture.mean_value * self.scale

    def eval(self, si, active=True):
        return self.texture.eval(si, active) * self.scale

    def __repr__(self):
        return f"ScaledSpectrum({self.scale:g} × {self.texture!r})"


class RegularSpectrum(ModalTexture):
    """n values evenly spaced on [λ_min, λ_max], linear in between and 0 outside (Mitsuba's
    ``regular``: ContinuousDistribution::eval_pdf, float32): with Δ = (λ_max − λ_min)/(n − 1)
    and t = (λ − λ_min) · (1/Δ), i = clip(⌊t⌋, 0, n − 2) and v = (1 − w) vᵢ + w vᵢ₊₁,
    w = t − i. Its mean is the trapezoidal integral over the range divided by its width."""
    kind_params = ("table", "mean_value")

    def __init__(self, mode, wavelength_range, values):
        y = np.asarray(values, dtype=np.float32)
        super().__init__(mode, y)
        f32 = np.float32
        self.count = int(y.size)
        self.wavelength_range = (float(f32(wavelength_range[0])), float(f32(wavelength_range[1])))
        lo, hi = (f32(w) for w in self.wavelength_range)
        interval = f32((hi - lo) / f32(self.count - 1))
        self.inv_interval = float(f32(1) / interval)
        self.table = jt.floats(y)
        yd = y.astype(np.float64)
        self.mean_value = float(f32(interval) * (yd.sum() - 0.5 * (yd[0] + yd[-1])) / (float(hi) - float(lo)))

    def eval(self, si, active=True):
        wavelengths = si.wavelengths
        lo, hi = self.wavelength_range
        out = []
        for k in range(len(wavelengths)):
            w = wavelengths[k]
            inside = (w >= lo) & (w <= hi)
            t = (w - lo) * self.inv_interval
            i0 = jt.UInt32(dr.clip(jt.Int32(t), 0, self.count - 2))
            v0 = gather(jt.Float, self.table, i0, inside)
            v1 = gather(jt.Float, self.table, i0 + 1, inside)
            w1 = t - jt.Float(i0)
            out.append(dr.select(inside, dr.fma(1.0 - w1, v0, w1 * v1), 0.0))
        return type(wavelengths)(*out)

    def __repr__(self):
        return f"RegularSpectrum({self.count} values on {self.wavelength_range} nm)"


class D65Texture(Texture):
    """scale · D65(λ) times a nested texture's spectrum at the interaction (Mitsuba's ``d65``
    with a child texture in spectral variants: ``m_d65->eval(si) * m_nested_texture->eval(si)``)."""

    def __init__(self, mode, nested, scale: float):
        self.id = None
        self.mode = mode
        self.nested = nested
        self.d65 = jt.floats(d65_table(scale))
        self._mean = float(_mean_over_visible(None, d65_table(scale))) * nested.mean()

    def eval(self, si, active=True):
        return regular_eval(self.d65, si.wavelengths) * self.nested.eval(si, active)

    def eval_1(self, si, active=True):
        raise ValueError("a d65 spectrum times a texture has no scalar value (Mitsuba: eval_1 not implemented)")

    def mean(self) -> float:
        return self._mean

    def __repr__(self):
        return f"D65Texture({self.nested!r})"


def _lower_bound(nodes, count: int, x, active):
    """The first index i in [0, count) with nodes[i] ≥ x (count if none): Dr.Jit's
    binary_search, its ⌊log₂ count⌋ + 1 halvings unrolled."""
    start, end = dr.zeros(jt.UInt32, dr.width(x)), dr.full(jt.UInt32, count, dr.width(x))
    for _ in range(int(np.log2(count)) + 1 if count > 0 else 0):
        middle = (start + end) >> 1
        below = dr.gather(jt.Float, nodes, middle, active) < x
        start = dr.select(below, dr.minimum(middle + 1, end), start)
        end = dr.select(below, end, middle)
    return start


def d65_table(scale: float) -> np.ndarray:
    """float32(D65ᵢ · scale · MI_CIE_D65_NORMALIZATION) at 360, 365, …, 830 nm (D65Spectrum)."""
    d65 = color.cie_5nm()[2].astype(np.float32).astype(np.float64)
    scale = float(np.float32(scale))
    if not scale > 0:
        # Mitsuba's regular spectrum builds a ContinuousDistribution of the values: it throws
        raise ValueError(f"a D65 spectrum of scale {scale} has no probability mass; Mitsuba's "
                         f"spectral variants refuse it (ContinuousDistribution: no probability mass found)")
    return (d65 * scale * CIE_D65_NORMALIZATION).astype(np.float32)


def regular_eval(table, wavelengths):
    """A regular spectrum on [360, 830] nm (95 values, ``table`` a jt.Float or a kind's
    AtlasView) at wavelengths ``jt.Array4f``: ContinuousDistribution::eval_pdf, linear, 0
    outside the range."""
    step = (CIE_SAMPLES - 1) / (CIE_MAX - CIE_MIN)
    out = []
    for k in range(len(wavelengths)):
        w = wavelengths[k]
        inside = (w >= CIE_MIN) & (w <= CIE_MAX)
        t = (w - CIE_MIN) * step
        i0 = jt.UInt32(dr.clip(jt.Int32(t), 0, CIE_SAMPLES - 2))
        v0 = gather(jt.Float, table, i0, inside)
        v1 = gather(jt.Float, table, i0 + 1, inside)
        w1 = t - jt.Float(i0)
        out.append(dr.select(inside, dr.fma(1.0 - w1, v0, w1 * v1), 0.0))
    return type(wavelengths)(*out)


def _mean_over_visible(coeffs, table) -> float:
    """The spectrum's mean over [360, 830] nm at 1 nm (the light sampler's power weights)."""
    grid = np.linspace(CIE_MIN, CIE_MAX, 471, dtype=np.float32)
    s = np.ones_like(grid) if coeffs is None else srgb_model.srgb_model_eval(
        np.broadcast_to(coeffs, (grid.size, 3)), grid)
    if table is not None:
        s = s * np.interp(grid, np.linspace(CIE_MIN, CIE_MAX, CIE_SAMPLES), table)
    return float(np.mean(s))


# -- the table of the module docstring -----------------------------------------------------

def constant(mode, kind: str, value, *, emissive: bool, unbounded: bool, location: str) -> Texture:
    """The texture a parameter becomes in ``mode`` (spectral or mono): ``kind`` 'float', 'rgb'
    (value (3,), already validated), 'spectrum' (a pbr.core.spectrum.Spectrum) or 'default'
    (a float or 3 values: the plugin's default for an absent parameter)."""
    if mode.is_rgb:
        raise ValueError("rgb mode keeps ConstantTexture; pbr.textures.modal is for the others")
    if kind == "default":
        v = np.asarray(value, dtype=np.float64).reshape(-1)
        if v.size == 3 and not np.all(v == v[0]):
            kind, value = "rgb", v
        elif mode.is_spectral and emissive:
            return UpsampledSpectrum(mode, v[:1], None, float(v[0]))
        else:
            return UniformSpectrum(mode, float(v[0]))
    if kind == "spectrum":
        return _of_spectrum(mode, value, emissive=emissive, unbounded=unbounded, location=location)
    rgb = np.asarray(value, dtype=np.float64).reshape(-1)
    if kind == "float":
        if mode.is_mono or not emissive:
            return UniformSpectrum(mode, float(rgb[0]))
        return emitter_rgb(mode, np.repeat(rgb[:1], 3))
    if mode.is_mono:
        return UniformSpectrum(mode, luminance32(rgb), rgb)
    return emitter_rgb(mode, rgb) if emissive else reflectance_rgb(mode, rgb)


def reflectance_rgb(mode, rgb) -> Texture:
    """Mitsuba's ``srgb`` spectrum of a colour: upsampled (spectral), luminance (mono)."""
    if mode.is_mono:
        return UniformSpectrum(mode, luminance32(rgb), rgb)
    return UpsampledSpectrum(mode, rgb, srgb_model.srgb_model_fetch(np.asarray(rgb, np.float32)), None)


def emitter_rgb(mode, rgb, scale: float = 1.0) -> Texture:
    """Mitsuba's ``d65`` spectrum of a colour and scale: D65 · f · scale · upsampled(c / f),
    f = 2 max(c) (spectral); the colour's luminance times scale (mono, as D65 expands there)."""
    c = np.asarray(rgb, dtype=np.float32)
    if mode.is_mono:
        return UniformSpectrum(mode, luminance32(c * np.float32(scale)), rgb)
    factor = np.float32(np.max(c) * np.float32(2))
    if factor != 0:
        c = (c / factor).astype(np.float32)
    scale = np.float32(np.float32(scale) * factor)
    return UpsampledSpectrum(mode, rgb, srgb_model.srgb_model_fetch(c), float(scale))


def d65(mode, scale: float) -> Texture:
    """Mitsuba's ``d65`` spectrum without a colour: scale · D65 (spectral), scale (mono)."""
    if mode.is_mono:
        return UniformSpectrum(mode, scale)
    return UpsampledSpectrum(mode, [scale], None, scale)


def _of_spectrum(mode, spectrum, *, emissive: bool, unbounded: bool, location: str) -> Texture:
    if spectrum.is_uniform:
        return UniformSpectrum(mode, float(spectrum.values[0]))
    return sampled(mode, spectrum.wavelengths, spectrum.values, bounded=not (emissive or unbounded),
                   d65=not emissive)


def sampled(mode, wavelengths, values, *, bounded: bool, d65: bool) -> Texture:
    """A spectrum of (λ, v) pairs: the irregular spectrum itself (spectral), the luminance of
    its sRGB colour (mono: pbr.core.spectrum.spectrum_list_to_srgb, bounded to [0, 1] or not,
    under D65 or not, as Mitsuba's Properties (a reflectance: both) and ior_from_file
    (neither) integrate it)."""
    if mode.is_spectral:
        return IrregularSpectrum(mode, wavelengths, values)
    rgb, _ = spectrum_list_to_srgb(wavelengths, values, bounded=bounded, d65=d65)
    return UniformSpectrum(mode, luminance32(rgb), rgb)


# -- bitmaps ---------------------------------------------------------------------------------

def upsample_texels(texels: np.ndarray, half: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(coefficients, mean of each texel's spectrum) of (H, W, 3) linear RGB texels, as Mitsuba's
    spectral bitmap stores them (``upsample_spectral``; ``half``: in float16 storage, the
    coefficients rounded to half precision) and averages them (srgb_model_mean)."""
    h, w, _ = texels.shape
    coeffs = srgb_model.srgb_model_fetch(texels.reshape(-1, 3)).astype(np.float32)
    if half:
        coeffs = coeffs.astype(np.float16).astype(np.float32)
    means = srgb_model.srgb_model_mean(coeffs).reshape(h, w)
    return coeffs.reshape(h, w, 3), means


def upsample_scaled(texels: np.ndarray) -> tuple[np.ndarray, float]:
    """(cells (..., 4), the largest f) of linear RGB cells (..., 3): the model coefficients of
    c / f beside f = 2 max(c) (a largest channel of ½ gives a smooth spectrum), float32, as
    Mitsuba's spectral envmap and gridvolume store unbounded colours; a cell's spectrum is
    f · s(λ) of its coefficients (the envmap's times D65)."""
    rgb = np.asarray(texels, dtype=np.float32)
    scale = (rgb.max(axis=-1) * np.float32(2)).astype(np.float32)
    # Dr.Jit divides an array by a scalar as a product with its reciprocal
    inv = (np.float32(1) / np.maximum(np.float32(1e-8), scale)).astype(np.float32)
    norm = (rgb * inv[..., None]).astype(np.float32)
    coeffs = srgb_model.srgb_model_fetch(norm.reshape(-1, 3)).reshape(rgb.shape)
    cells = np.concatenate([coeffs, scale[..., None]], axis=-1).astype(np.float32)
    return cells, float(scale.max(initial=np.float32(0)))


def eval_upsampled_bitmap(bitmap, uv, wavelengths, active=True):
    """The spectrum of a bitmap of coefficients (``bitmap.texture``) at uv: bilinear, the four
    texels' spectra weighted after evaluation (the model is not linear in its coefficients);
    nearest, the texel's (Mitsuba's ``interpolate_spectral``)."""
    tex = bitmap.texture
    if tex.filter_mode() != dr.FilterMode.Linear:
        c = tex.eval(uv, active)
        return srgb_model.srgb_model_eval_jit(jt.Array3f(c[0], c[1], c[2]), wavelengths)
    c00, c10, c01, c11 = (srgb_model.srgb_model_eval_jit(jt.Array3f(c[0], c[1], c[2]), wavelengths)
                          for c in tex.eval_fetch(uv, active))
    p = jt.Array2f(dr.fma(uv.x, bitmap.width, -0.5), dr.fma(uv.y, bitmap.height, -0.5))
    w1 = p - dr.floor(p)
    w0 = 1.0 - w1
    c0 = dr.fma(w0.x, c00, w1.x * c10)
    c1 = dr.fma(w0.x, c01, w1.x * c11)
    return dr.fma(w0.y, c0, w1.y * c1)
