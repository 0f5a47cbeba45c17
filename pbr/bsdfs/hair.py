"""Hair and fur, as Mitsuba's `hair`: Chiang et al. 2016, "A Practical and Controllable Hair
and Fur Model for Production Path Tracing" -- a near-field fiber model whose one
interaction stands for the whole walk through the fiber (entry and exit at one point).

====================== ============== ======== ==============================================
Parameter              Type           Default  Meaning
====================== ============== ======== ==============================================
eumelanin              float          1.3      eumelanin concentration (not with sigma_a)
pheomelanin            float          0.2      pheomelanin concentration (not with sigma_a)
sigma_a                texture        --       absorption coefficient σa per unit of the
                                               fiber's radius (unbounded); replaces the
                                               pigments
scale                  float          1        factor on sigma_a
int_ior                float / string amber    interior index of refraction (> 0 or a
                                               preset name)
ext_ior                float / string air      exterior index of refraction; must differ
                                               from int_ior
longitudinal_roughness float          0.3      β_m, in [0, 1]
azimuthal_roughness    float          0.3      β_n, in [0, 1]
scale_tilt             float          2        tilt α of the cuticle scales, in degrees
====================== ============== ======== ==============================================

The local frame is the fiber's: y along the fiber (a curve's shading frame has s = ∂p/∂u
around it, t = n × s along it), θ the angle to the normal plane (sin θ = w.y), φ = atan2(w.z,
w.x) the azimuth in it, and the offset h = sin γi across the fiber from wi's azimuth γi. With
η' = sqrt(η² − sin²θi)/cos θi, sin γt = h/η' and the transmittance of one chord
T = exp(−σa · 2 cos γt / cos θt), segment p (R, TT, TRT, and the rest summed) carries

    A_0 = F,   A_1 = (1 − F)² T,   A_2 = A_1 T F,   A_3 = A_2 F T / (1 − T F)

with F the Fresnel reflectance at cos θi cos γi, and

    f(wi, wo) |cos θo| = Σ_{p<3} M_p(θi', θo) · 2π A_p N_p(Δφ) + M_3(θi, θo) A_3

M_p: the rough-fiber lobe of variance v_p (v_0 from β_m, v_1 = v_0/4, v_2 = v_3 = 4 v_0)
about wi tilted by the scales (θi' = θi − 2α, θi + α, θi + 4α); N_p: a logistic of scale
s(β_n) trimmed to [−π, π] about Φ_p = 2p γt − 2γi + pπ. Sampling picks p with probability
luminance(A_p) / Σ luminance(A_q) from sample1, reuses the rest of it for Δφ, and draws θo
from sample2 (Mitsuba's order, so the same samples give the same directions). As in
Mitsuba, the last segment (p = 3) samples sin θo = 0, not M_3, while pdf() counts M_3.

In spectral mode, as Mitsuba's: sigma_a is an (unbounded) spectrum, the pigments' absorptions
the spectra of their colours' Jakob–Hanika coefficients (clamped to [0, 1] by the fetch), and
the segment choice weighs luminance(A_p) = (1/4) Σₖ ȳ(λₖ) A_p(λₖ). Mono mode takes sigma_a's
luminance and refuses the pigments, which Mitsuba's mono variants cannot evaluate.
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from ..color import LUMINANCE
from ..core.spectrum import ALL_MODES
from ..kinds import components
from ..registry import register
from ..spectral import cie
from ..spectral.srgb_model import srgb_model_eval_jit, srgb_model_fetch
from ..warp import square_to_rough_fiber_pdf
from .base import BSDF, BSDFContext, BSDFFlags, BSDFSample, has_flag
from .fresnel import fresnel
from .ior import relative_ior

#: Segments traced one by one (R, TT, TRT); the rest are summed in segment P_MAX.
P_MAX = 3
#: σa of unit concentrations per unit radius (d'Eon et al. 2011), linear RGB.
EUMELANIN_SIGMA_A = (0.419, 0.697, 1.37)
PHEOMELANIN_SIGMA_A = (0.187, 0.4, 1.05)
FIBER_AXIS = (0.0, 1.0, 0.0)


@dataclass
class FiberAngles:
    """A direction wi in the fiber's frame."""
    gamma_i: object      # azimuth of wi about the fiber relative to the normal, γi
    h: object            # offset across the fiber, sin γi
    sin_theta_i: object
    cos_theta_i: object
    sin_phi_i: object
    cos_phi_i: object
    phi_i: object


def luminance(c):
    """Y of linear RGB, as Mitsuba's luminance() (products summed, no fused multiply-add)."""
    return c[0] * LUMINANCE[0] + c[1] * LUMINANCE[1] + c[2] * LUMINANCE[2]


def fiber_gamma(w):
    """γ: the angle between the normal (z) and w projected into the normal plane, signed
    by −x (0 for w along the fiber)."""
    proj = dr.safe_sqrt(dr.square(w.x) + dr.square(w.z))
    g = dr.select(proj != 0, dr.safe_acos(w.z / proj), 0.0)
    return dr.select(w.x < 0, g, -g)


def fiber_angles(w) -> FiberAngles:
    gamma_i = fiber_gamma(w)
    sin_theta = jt.Float(w.y)
    phi = dr.atan2(w.z, w.x)
    sin_phi, cos_phi = dr.sincos(phi)
    return FiberAngles(gamma_i, dr.sin(gamma_i), sin_theta, dr.safe_sqrt(dr.fma(-sin_theta, sin_theta, 1.0)),
                       sin_phi, cos_phi, phi)


def logistic(x, s):
    """The logistic density e^(−|x|/s) / (s (1 + e^(−|x|/s))²)."""
    e = dr.exp(-dr.abs(x) / s)
    return e / (s * dr.square(1.0 + e))


def logistic_cdf(x, s):
    return 1.0 / (1.0 + dr.exp(-x / s))


def trimmed_logistic_sample(u, s):
    """Inverse CDF of the logistic restricted to [−π, π]."""
    lo = logistic_cdf(-dr.pi, s)
    k = logistic_cdf(dr.pi, s) - lo
    x = -s * dr.log(1.0 / (u * k + lo) - 1.0)
    return dr.clip(x, -dr.pi, dr.pi)


def choose_segment(u, lobe_pdf):
    """(p, u rescaled to [0, 1]): p the first segment whose cumulative probability exceeds
    u, in Mitsuba's order of subtractions."""
    p = dr.zeros(jt.UInt32, dr.width(u))
    rest = u / lobe_pdf[0]
    for i in range(P_MAX):
        later = lobe_pdf[i] < u
        u = u - lobe_pdf[i]
        p = dr.select(later, i + 1, p)
        rest = dr.select(later, u / lobe_pdf[i + 1], rest)
    return p, dr.clip(rest, 0.0, 1.0)


def fiber_constants(beta_m: float, beta_n: float, alpha_deg: float):
    """(v_0..v_2, s, sin 2^k α, cos 2^k α for k = 0..2) in float32, as Mitsuba's update()."""
    f32 = jt.Float
    beta_m, beta_n = f32(beta_m), f32(beta_n)
    sin_a = [dr.sin(dr.deg2rad(f32(alpha_deg)))]
    cos_a = [dr.safe_sqrt(1.0 - dr.square(sin_a[0]))]
    for i in range(1, 3):
        sin_a.append(2.0 * cos_a[i - 1] * sin_a[i - 1])
        cos_a.append(dr.square(cos_a[i - 1]) - dr.square(sin_a[i - 1]))
    s = dr.sqrt(f32(dr.pi) / 8.0) * (0.265 * beta_n + 1.194 * dr.square(beta_n)
                                     + 5.372 * dr.power(beta_n, 22))
    v0 = dr.square(0.726 * beta_m + 0.812 * dr.square(beta_m) + 3.7 * dr.power(beta_m, 20))

    def vec(xs):
        return np.array([x.numpy()[0] for x in xs], np.float32)
    return vec([v0, 0.25 * v0, 4.0 * v0]), float(s.numpy()[0]), vec(sin_a), vec(cos_a)


@register("bsdf", "hair")
class Hair(BSDF):
    flags = int(BSDFFlags.Glossy | BSDFFlags.Anisotropic | BSDFFlags.NonSymmetric | BSDFFlags.FrontSide
                | BSDFFlags.Null | BSDFFlags.BackSide)
    kind_params = ("eta", "eumelanin", "pheomelanin", "scale", "v", "s", "sin_2k_alpha", "cos_2k_alpha")
    kind_ignore = ("id", "longitudinal_roughness", "azimuthal_roughness", "scale_tilt")   # (v, s, ... of them)
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.longitudinal_roughness = props.get_float("longitudinal_roughness", 0.3, min=0.0, max=1.0)
        self.azimuthal_roughness = props.get_float("azimuthal_roughness", 0.3, min=0.0, max=1.0)
        self.scale_tilt = props.get_float("scale_tilt", 2.0)
        self.eta = relative_ior(props, "amber", "air")
        if self.eta == 1.0:
            props.error("'int_ior' and 'ext_ior' must differ")
        if props.has("sigma_a") and (props.has("eumelanin") or props.has("pheomelanin")):
            props.error("give either 'sigma_a' or the pigments 'eumelanin'/'pheomelanin', not both")
        self.eumelanin = props.get_float("eumelanin", 1.3)
        self.pheomelanin = props.get_float("pheomelanin", 0.2)
        self.sigma_a = props.get_texture("sigma_a", None, unbounded=True)
        if self.sigma_a is None and self.mode.is_mono:
            props.error("the pigments (eumelanin, pheomelanin) are RGB absorptions upsampled to spectra, "
                        "which Mitsuba's mono variants cannot evaluate ('srgb_model_eval(): invoked for a "
                        "non-spectral color type'): give 'sigma_a' in mono mode")
        self.scale = props.get_float("scale", 1.0)
        self.set_fiber()

    def set_fiber(self) -> None:
        """The model's constants of the roughnesses and the scale tilt (also pbr.traverse's)."""
        self.v, self.s, self.sin_2k_alpha, self.cos_2k_alpha = fiber_constants(
            self.longitudinal_roughness, self.azimuthal_roughness, self.scale_tilt)

    # -- the model's parts ---------------------------------------------------------------

    def variances(self) -> list:
        v = components(self.v)
        return [v[0], v[1], v[2], v[2]]

    def absorption(self, si, active):
        """σa: scale · sigma_a, or the pigments' concentrations times their absorptions (in
        spectral mode the spectra of the absorptions' Jakob–Hanika coefficients, the colours
        clamped to [0, 1] by the fetch, as Mitsuba's)."""
        if self.sigma_a is not None:
            return self.scale * self.mode.Spectrum(self.sigma_a.eval(si, active))
        if self.mode.is_spectral:
            def pigment(sigma_a):
                coeffs = srgb_model_fetch(np.array(sigma_a, np.float32)).astype(np.float32)
                return srgb_model_eval_jit(jt.Array3f(*(float(c) for c in coeffs)), si.wavelengths)
            return self.eumelanin * pigment(EUMELANIN_SIGMA_A) + self.pheomelanin * pigment(PHEOMELANIN_SIGMA_A)
        return (self.eumelanin * jt.Spectrum(*EUMELANIN_SIGMA_A)
                + self.pheomelanin * jt.Spectrum(*PHEOMELANIN_SIGMA_A))

    def azimuthal_ior(self, sin_theta_i, cos_theta_i):
        """η' = sqrt(η² − sin²θi) / cos θi: Snell's law in the normal plane."""
        return dr.safe_sqrt(dr.square(jt.Float(self.eta)) - dr.square(sin_theta_i)) / cos_theta_i

    def attenuation(self, si, sin_theta_i, cos_theta_i, h, active) -> list:
        """A_0..A_3 (see the module docstring)."""
        sin_theta_t = sin_theta_i / self.eta
        cos_theta_t = dr.safe_sqrt(1.0 - dr.square(sin_theta_t))
        sin_gamma_t = h / self.azimuthal_ior(sin_theta_i, cos_theta_i)
        cos_gamma_t = dr.safe_sqrt(1.0 - dr.square(sin_gamma_t))
        T = dr.exp(-self.absorption(si, active) * (2.0 * cos_gamma_t / cos_theta_t))
        f = fresnel(cos_theta_i * dr.safe_sqrt(1.0 - dr.square(h)), self.eta)[0]
        a = [self.mode.Spectrum(f), dr.square(1.0 - f) * T]
        for _ in range(2, P_MAX):
            a.append(a[-1] * T * f)
        a.append(a[-1] * f * T / (1.0 - T * f))
        return a

    def segment_pdf(self, si, angles: FiberAngles, active) -> list:
        """Probabilities of the segments: luminance(A_p) / Σ luminance(A_q) (with Mitsuba's
        unsigned sin θi = sqrt(1 − cos²θi))."""
        sin_theta_i = dr.safe_sqrt(1.0 - angles.cos_theta_i * angles.cos_theta_i)
        lum = [self.luminance(a, si) for a in self.attenuation(si, sin_theta_i, angles.cos_theta_i, angles.h, active)]
        total = lum[0]
        for x in lum[1:]:
            total = total + x
        return [x / total for x in lum]

    def luminance(self, a, si):
        """Mitsuba's luminance of A_p in the mode: RGB's Y, the value (mono), or
        (1/4) Σₖ ȳ(λₖ) A_p(λₖ) (spectral)."""
        if self.mode.is_spectral:
            return cie.luminance(a, si.wavelengths)
        return a.x if self.mode.is_mono else luminance(a)

    def tilted(self, angles: FiberAngles, p: int):
        """(sin θi', |cos θi'|): θi rotated by the scales' tilt, −2α, α, 4α for p = 0, 1, 2."""
        k, sign = ((1, -1.0), (0, 1.0), (2, 1.0))[p]
        sin_a, cos_a = components(self.sin_2k_alpha)[k], components(self.cos_2k_alpha)[k]
        s, c = angles.sin_theta_i, angles.cos_theta_i
        return s * cos_a + sign * (c * sin_a), dr.abs(c * cos_a - sign * (s * sin_a))

    def longitudinal(self, sin_theta_i, cos_theta_i, angles: FiberAngles, wo, v):
        """M_p(θi, θo) for the lobe of variance v about the direction of angle θi."""
        wi = jt.Array3f(cos_theta_i * angles.cos_phi_i, sin_theta_i, cos_theta_i * angles.sin_phi_i)
        return square_to_rough_fiber_pdf(wo, wi, jt.Array3f(*FIBER_AXIS), 1.0 / jt.Float(v))

    def azimuthal(self, delta_phi, p, gamma_i, gamma_t):
        """N_p(Δφ): the trimmed logistic about Φ_p = 2p γt − 2γi + pπ."""
        s = jt.Float(self.s)
        phi = delta_phi - (2.0 * p * gamma_t - 2.0 * gamma_i + p * dr.pi)
        phi = dr.fma(-dr.trunc(phi / dr.two_pi), dr.two_pi, phi)     # fmod(φ, 2π)
        phi = dr.select(phi < dr.pi, phi + dr.two_pi, phi)             # then into [−π, π]
        phi = dr.select(phi > dr.pi, phi - dr.two_pi, phi)
        return logistic(phi, s) / (logistic_cdf(dr.pi, s) - logistic_cdf(-dr.pi, s))

    def lobe_sum(self, angles: FiberAngles, wo, delta_phi, gamma_t, weights: list):
        """Σ_{p<3} M_p · 2π w_p N_p(Δφ) + M_3 w_3, for weights A_p or their probabilities."""
        v = self.variances()
        total = 0.0
        for p in range(P_MAX):
            sin_ip, cos_ip = self.tilted(angles, p)
            total = total + (self.longitudinal(sin_ip, cos_ip, angles, wo, v[p]) * dr.two_pi * weights[p]
                             * self.azimuthal(delta_phi, p, angles.gamma_i, gamma_t))
        m3 = self.longitudinal(angles.sin_theta_i, angles.cos_theta_i, angles, wo, v[P_MAX])
        return total + m3 * weights[P_MAX]

    def gamma_t(self, angles: FiberAngles):
        return dr.safe_asin(angles.h / self.azimuthal_ior(angles.sin_theta_i, angles.cos_theta_i))

    # -- the BSDF interface --------------------------------------------------------------

    def eval(self, ctx: BSDFContext, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[0]

    def pdf(self, ctx: BSDFContext, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[1]

    def eval_pdf(self, ctx: BSDFContext, si, wo, active=True):
        n = dr.width(wo)
        if not has_flag(ctx.type_mask, BSDFFlags.Glossy):
            return dr.zeros(self.mode.Spectrum, n), dr.zeros(jt.Float, n)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        angles = fiber_angles(si.wi)
        gamma_t = self.gamma_t(angles)
        delta_phi = dr.atan2(wo.z, wo.x) - angles.phi_i
        a = self.attenuation(si, angles.sin_theta_i, angles.cos_theta_i, angles.h, active)
        value = self.lobe_sum(angles, wo, delta_phi, gamma_t, a)
        pdf = self.lobe_sum(angles, wo, delta_phi, gamma_t, self.segment_pdf(si, angles, active))
        value = dr.select(dr.isnan(value) | dr.isinf(value), 0.0, value)
        pdf = dr.select(dr.isnan(pdf) | dr.isinf(pdf), 0.0, pdf)
        return dr.select(active, value, 0.0), dr.select(active, pdf, 0.0)

    def sample(self, ctx: BSDFContext, si, sample1, sample2, active=True):
        n = dr.width(si.wi)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        if not has_flag(ctx.type_mask, BSDFFlags.Glossy):
            active = dr.zeros(jt.Bool, n)
        angles = fiber_angles(si.wi)
        lobe_pdf = self.segment_pdf(si, angles, active)
        p, u_phi = choose_segment(jt.Float(sample1), lobe_pdf)

        # θo about θi' (tilted by the scales; 0 for p = 3, as Mitsuba has it)
        sin_ip, cos_ip = dr.zeros(jt.Float, n), dr.zeros(jt.Float, n)
        for j in range(P_MAX):
            s_j, c_j = self.tilted(angles, j)
            sin_ip, cos_ip = dr.select(p == j, s_j, sin_ip), dr.select(p == j, c_j, cos_ip)
        v = self.variances()
        v_p = dr.select(p == 0, v[0], dr.select(p == 1, v[1], dr.select(p == 2, v[2], v[3])))
        u = jt.Array2f(sample2)
        cos_theta = 1.0 + v_p * dr.log(u.x + (1.0 - u.x) * dr.exp(-2.0 / v_p))
        cos_theta = dr.clip(cos_theta, -1.0, 1.0)       # exp(−2/v) underflows for small v
        sin_theta = dr.safe_sqrt(1.0 - dr.square(cos_theta))
        sin_theta_o = -cos_theta * sin_ip + sin_theta * dr.cos(dr.two_pi * u.y) * cos_ip
        cos_theta_o = dr.safe_sqrt(1.0 - dr.square(sin_theta_o))

        # Δφ about Φ_p for p < 3, uniform for the rest
        gamma_t = self.gamma_t(angles)
        pf = jt.Float(p)
        perfect = 2.0 * pf * gamma_t - 2.0 * angles.gamma_i + pf * dr.pi
        logistic_phi = perfect + trimmed_logistic_sample(u_phi, jt.Float(self.s))
        delta_phi = dr.select(p < P_MAX, logistic_phi, dr.two_pi * u_phi)
        sin_phi_o, cos_phi_o = dr.sincos(angles.phi_i + delta_phi)
        wo = jt.Array3f(cos_theta_o * cos_phi_o, sin_theta_o, cos_theta_o * sin_phi_o)

        pdf = self.lobe_sum(angles, wo, delta_phi, gamma_t, lobe_pdf)
        pdf = dr.select(dr.isnan(pdf) | dr.isinf(pdf), 0.0, pdf)
        bs = BSDFSample(wo=dr.normalize(wo), pdf=dr.select(active, pdf, 0.0), eta=dr.full(jt.Float, 1.0, n),
                        sampled_type=dr.full(jt.UInt32, int(BSDFFlags.Glossy), n),
                        sampled_component=dr.zeros(jt.UInt32, n))
        value = self.eval(ctx, si, bs.wo, active)
        ok = active & (pdf > 0)
        return bs, dr.select(ok, value / dr.select(ok, pdf, 1.0), 0.0)

    def albedo(self, si, active=True):
        """Mitsuba's default for non-diffuse BSDFs: π·f(wi, +z)·cos."""
        up = dr.zeros(jt.Array3f, dr.width(si.wi))
        up.z = 1.0
        return self.eval(BSDFContext(), si, up, active) * dr.pi
