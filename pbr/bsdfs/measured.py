"""Measured reflectance, as Mitsuba's `measured`: the RGL material format of Dupuy & Jakob
2018, "An Adaptive Parameterization for Efficient Material Acquisition and Rendering".
One-sided (black from the back). RGB files in RGB mode, spectral files in spectral mode, as
Mitsuba's variants (each refuses the other kind; its mono variants refuse both, and so does
pbr's mono mode).

=========== ====== ========== ==============================================================
Parameter   Type   Default    Meaning
=========== ====== ========== ==============================================================
filename    string (required) the ``.bsdf`` tensor file (pbr.io.tensorfile) of an RGB
                              measurement (RGB mode) or a spectral one (spectral mode)
=========== ====== ========== ==============================================================

The file tabulates, for a grid of incident directions (θi at ``theta_i``, φi at ``phi_i``),
functions of the microfacet normal m in unit coordinates u_m = (√(2θm/π), (φm + π)/2π)
(φm − φi for isotropic files, whose ``phi_i`` has at most 2 values):

* ``vndf``: the visible normals' density in u_m, a 2-D warp s ∈ [0, 1]² ↦ u_m per (φi, θi)
  (distribution2d.MarginalContinuous2D, interpolated between the incident directions);
* ``luminance``: a density on s that is sampled first (s ↦ s'), before the warp;
* ``rgb``: the reflectance over s, f·cos θo = rgb(s) (× D(m) / (4 σ(wi)) when ``jacobian``
  is 1, with ``ndf`` = D in u_m and ``sigma`` = σ, the projected area, in u_wi).

Sampling reflects wi about m; the density of wo is

    pdf(wo) = p_vndf(u_m) p_lum(s) / (2π² u_m,x sin θm · 4 (wi·m)),

the first factor of the denominator dω_m/du_m, the second dωo/dω_m. Anisotropic files
whose ``phi_i`` covers 2π/k (k = 2, 4) are mirrored into that range first.

A spectral file has ``spectra`` (one slice per wavelength of ``wavelengths``, nm) instead of
``rgb``: f·cos θo at λ interpolates it linearly in λ, as in φi and θi (Mitsuba's
``m_spectra.eval`` with λₖ as the third parameter), at each of the path's wavelengths.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from ..distribution2d import MarginalContinuous2D
from ..errors import SceneError
from ..core.spectrum import ALL_MODES
from ..io.tensorfile import read_tensor_file, typed_field
from ..registry import register
from .base import BSDF, BSDFContext, BSDFFlags, BSDFSample, has_flag

PI = float(np.float32(math.pi))
HALF_PI = float(np.float32(math.pi) / np.float32(2))
TWO_OVER_PI = float(np.float32(2) / np.float32(math.pi))
INV_TWO_PI = float(np.float32(1 / (2 * math.pi)))
TWO_PI_SQUARED = float(np.float32(2) * np.square(np.float32(math.pi)))

#: field -> (dtype, rank), as measured.cpp checks them
FIELDS = {"theta_i": ("float32", 1), "phi_i": ("float32", 1), "ndf": ("float32", 2),
          "sigma": ("float32", 2), "vndf": ("float32", 4), "luminance": ("float32", 4),
          "rgb": ("float32", 5), "description": ("uint8", 1), "jacobian": ("uint8", 1),
          "spectra": ("float32", 5), "wavelengths": ("float32", 1)}
#: the value table of a file, and its third parameter's grid, by format
_SPECTRAL = ("spectra", "wavelengths")


def elevation(d):
    """θ of a unit vector, stably near the pole: 2 asin(|d − z|/2) (= acos d.z)."""
    dist = dr.sqrt(dr.square(d.x) + dr.square(d.y) + dr.square(d.z - 1.0))
    return 2.0 * dr.safe_asin(0.5 * dist)


def theta2u(theta):
    return dr.sqrt(theta * TWO_OVER_PI)


def phi2u(phi):
    return (phi + PI) * INV_TWO_PI


def wo_per_u_m(u_x, sin_theta_m, wi, m):
    """dωo/du_m = dω_m/du_m · dωo/dω_m = 2π² u_x sin θm · 4 (wi·m), the first factor
    floored at 1e-6 (as Mitsuba) at the pole."""
    return dr.maximum(TWO_PI_SQUARED * u_x * sin_theta_m, 1e-6) * 4.0 * dr.dot(wi, m)


def mulsign_neg(a, b):
    """a · −sign(b), the sign taken from b's sign bit (Dr.Jit's mulsign_neg)."""
    return -dr.mulsign(a, b)


@dataclass
class MeasuredData:
    """The tables of a measured file, checked (read_measured)."""
    theta_i: np.ndarray
    phi_i: np.ndarray
    fields: dict
    description: str
    jacobian: bool
    #: the reflectance table ('rgb' or 'spectra') and its third parameter's nodes (0, 1, 2 or λ)
    values: np.ndarray = None
    nodes: np.ndarray = None


def _check_field(fields, name, where):
    a = typed_field(fields, name, FIELDS, "measured BSDF file", where)
    if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
        raise SceneError(f"field '{name}' has NaN or infinite values", where)
    return a


def _check_shapes(f, where, table="rgb", channels=3):
    """The extents measured.cpp requires, and the grids at least 2 x 2."""
    n_phi, n_theta = len(f["phi_i"]), len(f["theta_i"])
    expect = {"vndf": (n_phi, n_theta), "luminance": (n_phi, n_theta), table: (n_phi, n_theta, channels),
              "jacobian": (1,)}
    for name, lead in expect.items():
        if f[name].shape[:len(lead)] != lead:
            raise SceneError(f"field '{name}' has shape {list(f[name].shape)}, expected it to start "
                             f"with {list(lead)} (phi_i has {n_phi} values, theta_i {n_theta})", where)
    if f["luminance"].shape[2:] != f[table].shape[3:]:
        raise SceneError(f"fields 'luminance' {list(f['luminance'].shape)} and '{table}' "
                         f"{list(f[table].shape)} must share the last two extents", where)
    if f[table].shape[3] != f[table].shape[4]:
        raise SceneError(f"field '{table}' has shape {list(f[table].shape)}: its last two extents "
                         f"must be equal", where)
    for name in ("ndf", "sigma", "vndf", "luminance", table):
        if min(f[name].shape[-2:]) < 2:
            raise SceneError(f"field '{name}' has shape {list(f[name].shape)}: its grid must be "
                             f"at least 2 x 2", where)
    for name in ("theta_i", "phi_i"):
        if len(f[name]) < 1 or np.any(np.diff(f[name]) <= 0):
            raise SceneError(f"field '{name}' {f[name].tolist()} must be non-empty and increasing", where)


def read_measured(path, spectral: bool = False) -> MeasuredData:
    """The tables of a measured file, RGB (``spectral`` False) or spectral; SceneError naming
    the file for anything Mitsuba's measured.cpp rejects, and for what its lookups assume:
    finite values, increasing θi, φi and wavelength grids, VNDF and luminance slices of
    positive mass (else it normalises to NaN)."""
    where = str(path)
    f = read_tensor_file(path)
    is_spectral = "wavelengths" in f
    if is_spectral and not spectral:
        raise SceneError("a spectral measurement ('wavelengths', 'spectra') needs spectral mode "
                         "(Mitsuba: 'Measurements in spectral format require the use of a spectral "
                         "variant'); load the scene with mode='spectral', or use the RGB file", where)
    if spectral and not is_spectral:
        raise SceneError("an RGB measurement needs RGB mode (Mitsuba: 'Measurements in RGB format "
                         "require the use of a RGB variant'); use the spectral version of the file", where)
    table, grid = _SPECTRAL if is_spectral else ("rgb", None)
    for name in FIELDS:
        if name not in (_SPECTRAL if not is_spectral else ("rgb",)):
            _check_field(f, name, where)
    nodes = np.arange(3, dtype=np.float32) if grid is None else f[grid]
    if grid is not None and (len(nodes) < 2 or np.any(np.diff(nodes) <= 0)):
        raise SceneError(f"field 'wavelengths' {nodes.tolist()} must have at least 2 increasing values", where)
    _check_shapes(f, where, table, len(nodes))
    for name in ("vndf", "luminance"):
        if np.any(f[name] < 0) or not np.all(f[name].sum(axis=(2, 3)) > 0):
            raise SceneError(f"field '{name}' must be >= 0 with a positive sum in every slice", where)
    description = bytes(f["description"]).decode("utf-8", errors="replace")
    return MeasuredData(f["theta_i"], f["phi_i"], f, description, bool(f["jacobian"][0]), f[table], nodes)


@dataclass
class _Lookup:
    """The incident direction and half vector of an (wi, wo) pair in the file's coordinates."""
    wi: object        # jt.Array3f, mirrored
    m: object         # jt.Array3f
    params: list      # [φi, θi]
    u_wi: object      # jt.Array2f
    u_m: object       # jt.Array2f


@register("bsdf", "measured")
class Measured(BSDF):
    flags = int(BSDFFlags.GlossyReflection | BSDFFlags.FrontSide)
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.filename = props.get_path("filename")
        if self.mode.is_mono:
            props.error("Mitsuba's mono variants refuse both RGB and spectral measurements "
                        "('Measurements in RGB format require the use of a RGB variant'): load the "
                        "scene with mode='rgb' (an RGB file) or mode='spectral' (a spectral file)")
        try:
            d = read_measured(self.filename, spectral=self.mode.is_spectral)
        except SceneError as e:
            props.error(f"{e.location}: {e.detail}")
        self.description = d.description
        self.isotropic = len(d.phi_i) <= 2
        self.jacobian = d.jacobian
        # Mitsuba leaves m_reduction unset for isotropic files; 0: no mirroring
        self.reduction = 0 if self.isotropic else int(np.rint(2 * np.pi / float(d.phi_i[-1] - d.phi_i[0])))
        f, params = d.fields, [d.phi_i, d.theta_i]
        self.ndf = MarginalContinuous2D(f["ndf"], normalize=False, sampling=False, what="ndf")
        self.sigma = MarginalContinuous2D(f["sigma"], normalize=False, sampling=False, what="sigma")
        self.vndf = MarginalContinuous2D(f["vndf"], params, what="vndf")
        self.luminance = MarginalContinuous2D(f["luminance"], params, what="luminance")
        self.spectra = MarginalContinuous2D(d.values, params + [d.nodes], normalize=False, sampling=False,
                                            what="spectra" if self.mode.is_spectral else "rgb")

    def _mirror(self, wi, v):
        """Both directions mirrored as the file's φi range asks (identity without reduction)."""
        if self.reduction < 2:
            return wi, v
        sy = wi.y
        sx = wi.x if self.reduction == 4 else sy
        mirror = (lambda a: jt.Array3f(mulsign_neg(a.x, sx), mulsign_neg(a.y, sy), a.z))
        return mirror(wi), (None if v is None else mirror(v))

    def _lookup(self, wi, wo) -> _Lookup:
        wi, wo = self._mirror(wi, wo)
        m = dr.normalize(wo + wi)
        theta_i, phi_i = elevation(wi), dr.atan2(wi.y, wi.x)
        phi_m = dr.atan2(m.y, m.x)
        u_m = jt.Array2f(theta2u(elevation(m)), phi2u(phi_m - phi_i if self.isotropic else phi_m))
        u_m.y = u_m.y - dr.floor(u_m.y)
        return _Lookup(wi, m, [phi_i, theta_i], jt.Array2f(theta2u(theta_i), phi2u(phi_i)), u_m)

    def _value(self, sample, g: _Lookup, active, wavelengths=None):
        """f·cos θo at the warp's sample point: the RGB table (or the spectra at the path's
        wavelengths), times D/(4σ) with a Jacobian."""
        third = [float(c) for c in range(3)] if wavelengths is None else [wavelengths[k] for k in range(4)]
        spec = self.mode.Spectrum(*(self.spectra.eval(sample, g.params + [c], active) for c in third))
        if self.jacobian:
            spec = spec * (self.ndf.eval(g.u_m, (), active) / (4.0 * self.sigma.eval(g.u_wi, (), active)))
        return spec

    def _enabled(self, ctx: BSDFContext) -> bool:
        return bool(has_flag(ctx.type_mask, BSDFFlags.GlossyReflection))

    def eval(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[0]

    def pdf(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[1]

    def eval_pdf(self, ctx, si, wo, active=True):
        active = active & (si.wi.z > 0) & (wo.z > 0)
        if not self._enabled(ctx):
            return dr.zeros(self.mode.Spectrum, dr.width(wo)), dr.zeros(jt.Float, dr.width(wo))
        g = self._lookup(si.wi, wo)
        sample, vndf_pdf = self.vndf.invert(g.u_m, g.params, active)
        value = self._value(sample, g, active, getattr(si, "wavelengths", None))
        lum_pdf = self.luminance.eval(sample, g.params, active)
        sin_theta_m = dr.safe_sqrt(dr.fma(g.m.x, g.m.x, dr.square(g.m.y)))
        jacobian = wo_per_u_m(g.u_m.x, sin_theta_m, g.wi, g.m)
        return dr.select(active, value, 0.0), dr.select(active, vndf_pdf * lum_pdf / jacobian, 0.0)

    def sample(self, ctx, si, sample1, sample2, active=True):
        n = dr.width(si.wi)
        active = (jt.Bool(active) | dr.zeros(jt.Bool, n)) & (si.wi.z > 0)
        if not self._enabled(ctx):
            active = dr.zeros(jt.Bool, n)
        wi, _ = self._mirror(si.wi, None)
        theta_i, phi_i = elevation(wi), dr.atan2(wi.y, wi.x)
        params = [phi_i, theta_i]
        s, lum_pdf = self.luminance.sample(jt.Array2f(sample2.y, sample2.x), params, active)
        u_m, vndf_pdf = self.vndf.sample(s, params, active)
        phi_m, theta_m = (2.0 * u_m.y - 1.0) * PI, dr.square(u_m.x) * HALF_PI
        if self.isotropic:
            phi_m = phi_m + phi_i
        sin_phi, cos_phi = dr.sincos(phi_m)
        sin_theta, cos_theta = dr.sincos(theta_m)
        m = jt.Array3f(cos_phi * sin_theta, sin_phi * sin_theta, cos_theta)
        jacobian = wo_per_u_m(u_m.x, sin_theta, wi, m)
        wo = dr.fma(m, 2.0 * dr.dot(m, wi), -wi)          # reflect wi about m
        pdf = vndf_pdf * lum_pdf / jacobian
        g = _Lookup(wi, m, params, jt.Array2f(theta2u(theta_i), phi2u(phi_i)), u_m)
        value = self._value(s, g, active, getattr(si, "wavelengths", None))
        _, wo = self._mirror(si.wi, wo)                   # back, by the signs of the true wi
        active &= wo.z > 0
        bs = BSDFSample(wo=wo, pdf=dr.select(active, pdf, 0.0), eta=dr.full(jt.Float, 1.0, n),
                        sampled_type=dr.full(jt.UInt32, int(BSDFFlags.GlossyReflection), n),
                        sampled_component=dr.zeros(jt.UInt32, n))
        return bs, dr.select(active, value / pdf, 0.0)

    def __repr__(self):
        return f"Measured({self.filename!r}, {self.description!r})"
