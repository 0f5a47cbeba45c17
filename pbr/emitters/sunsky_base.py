"""What Mitsuba's ``sunsky`` and ``timed_sunsky`` share (its BaseSunskyEmitter): the radiance
of the Hosek–Wilkie sky and sun for a sun position, and its sampling. pbr.emitters.sunsky and
pbr.emitters.timed_sunsky differ in how they place the sun and collapse the model's tables
for it (SunState, from ``_sun(time)``: one for every query for sunsky, one per lane from the
query's time for timed_sunsky); see their docstrings.
"""
from __future__ import annotations

import math
import types
from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..frame import Frame
from ..interaction import DirectionSample
from ..ray import RAY_EPSILON, Ray
from . import sunsky_model as model
from . import sunsky_spectral as spectral
from .base import Emitter, EmitterFlags
from .sunsky_data import rgb_tables, spectral_tables
from .sunsky_sampling import SkyMixture, safe_sqrt

f32 = np.float32


def unit_angle_z(v):
    """Angle between v and +z, accurate near both poles (Dr.Jit's unit_angle_z)."""
    xy2 = dr.square(v.x) + dr.square(v.y)
    up = 2.0 * dr.asin(0.5 * dr.sqrt(xy2 + dr.square(v.z - 1.0)))
    down = math.pi - 2.0 * dr.asin(0.5 * dr.sqrt(xy2 + dr.square(v.z + 1.0)))
    return dr.select(v.z >= 0, up, down)


ATAN_COEFFICIENTS = (0.99999934166683966009, -0.33326497518773606976, 0.19881342388439013552,
                     -0.13486708938456973185, 0.083863120428809689910, -0.037006525670417265220,
                     0.0078613793713198150252)


def atan2(y, x):
    """Dr.Jit's float32 atan2 (minimax atan(√z)/√z in z = (min/max)², Horner instead of Estrin:
    within an ulp or two), with min/max written as selects: LLVM 23 aborts on the
    llvm.maximum of dr.atan2 in some of this emitter's kernels ("Cannot select: fmaximum")."""
    ax, ay = dr.abs(x), dr.abs(y)
    steep = ay > ax
    lo, hi = dr.select(steep, ax, ay), dr.select(steep, ay, ax)
    ratio = lo / hi
    z = dr.square(ratio)
    t = jt.Float(ATAN_COEFFICIENTS[-1])
    for c in reversed(ATAN_COEFFICIENTS[:-1]):
        t = dr.fma(t, z, c)
    t = t * ratio
    t = dr.select(steep, 0.5 * math.pi - t, t)
    t = dr.select(x < 0, math.pi - t, t)
    r = dr.select(y < 0, -t, t)
    return dr.select(hi != 0, r, 0.0)


def dir_to_sph(v):
    """(θ, φ) of a unit vector: θ from +z, φ = atan2(y, x)."""
    return unit_angle_z(v), atan2(v.y, v.x)


def sph_to_dir_np(theta: float, phi: float) -> np.ndarray:
    st, ct = np.sin(f32(theta)), np.cos(f32(theta))
    sp, cp = np.sin(f32(phi)), np.cos(f32(phi))
    return np.array([cp * st, sp * st, ct], np.float32)


def dir_to_sph_np(v: np.ndarray) -> tuple[float, float]:
    v = v.astype(np.float32)
    if v[2] >= 0:
        theta = f32(2) * np.arcsin(f32(0.5) * np.sqrt(v[0] ** 2 + v[1] ** 2 + (v[2] - f32(1)) ** 2))
    else:
        theta = f32(math.pi) - f32(2) * np.arcsin(f32(0.5) * np.sqrt(v[0] ** 2 + v[1] ** 2 + (v[2] + f32(1)) ** 2))
    return float(theta), float(np.arctan2(v[1], v[0]))


@dataclass
class SunskyModelData:
    """The model collapsed for one sun position: sky coefficients (3, 9) and mean radiance
    (3,), the sky mixture's 5 weights, the probability of sampling the sky, and the sun's
    RGB irradiance (Mitsuba's spectrum_to_srgb without the CIE Y normalisation)."""
    sky_params: np.ndarray
    sky_radiance: np.ndarray
    mixture_weights: np.ndarray
    sky_weight: float
    sun_irradiance_rgb: np.ndarray


@dataclass
class SunState:
    """The sun's position and the model collapsed for it, as floats (one sun) or jt.Floats (a
    sun per lane): zenith θ and azimuth φ, the unit direction (jt.Array3f), the sky's 9
    coefficients and mean radiance per channel, its sampling mixture, the probability of
    sampling the sky, and the sun disk's RGB radiance (jt.Spectrum, before sun_factor)."""
    theta: object
    phi: object
    dir: object
    sky_params: list
    sky_radiance: list
    mixture: SkyMixture
    sky_weight: object
    sun_radiance: object


def ratio_or_x(x, w):
    """x / w, or x where w is 0 (the strategy is then never picked)."""
    return dr.select(w > 0, x / w, x)


class SunskyBase(Emitter):
    flags = int(EmitterFlags.Infinite | EmitterFlags.SpatiallyVarying)
    #: mono: declared so that the refusal gives Mitsuba's reason (_read_shared); spectral mode
    #: (Mitsuba's 11-channel model) is not yet supported, and the loader refuses it
    modes = ("rgb", "mono")

    def _read_shared(self, props):
        """The parameters both plugins take: scales, turbidity, aperture, complex_sun, albedo,
        to_world (-> its rotation part)."""
        if props.mode.is_mono:
            props.error("Mitsuba's sun and sky model renders in spectral or RGB modes only ('Unsupported "
                        "spectrum type, can only render in Spectral or RGB modes!'): load the scene with "
                        "mode='rgb'")
        self.mode = props.mode
        self._read_common(props)
        self.sun_scale = props.get_float("sun_scale", 1.0, min=0.0)
        self.sky_scale = props.get_float("sky_scale", 1.0, min=0.0)
        self.turbidity = props.get_float("turbidity", 3.0, min=1.0, max=10.0)
        aperture = props.get_float("sun_aperture", 0.5358)
        self.half_aperture = float(f32(0.5 * aperture) * f32(math.pi / 180))
        if not 0.0 < self.half_aperture < 0.5 * math.pi:
            props.error(f"invalid sun aperture angle {aperture}: must be in ]0, 180[ degrees")
        # float32 as in Mitsuba: 1 − cos α (~3e-6) is held to a few percent, and the sun's
        # cone density 1/(2π(1 − cos α)) and the cone test follow that value
        self.cos_cutoff = float(np.cos(f32(self.half_aperture)))
        if self.cos_cutoff == 1.0:
            props.error(f"sun aperture angle {aperture} is too small: cos of its half rounds to 1 "
                        f"in float32, so the sun's cone is empty (Mitsuba's sun is then inf); "
                        f"it must be at least 0.028 degrees")
        self.sun_pdf = float(f32(1 / (2 * math.pi)) / (f32(1) - f32(self.cos_cutoff)))
        self.complex_sun = props.get_bool("complex_sun", False)
        self.albedo = self._read_albedo(props)
        r = props.get_transform("to_world").matrix[:3, :3]
        if np.abs(r @ r.T - np.eye(3)).max() > 1e-3:
            props.error(f"to_world of a sunsky must be a rotation, got linear part {r.tolist()}")
        self.to_world, self.to_local = r.tolist(), r.T.tolist()
        tables = self.tables()
        # complex_sun's polynomial coefficients at this turbidity, (45, 3, 4, 6) flattened (in
        # spectral mode (45, 11, 4), with the limb darkening apart: sunsky_spectral)
        self.sun_table = jt.Float(model.take_interp(tables["sun_rad"], f32(self.turbidity) - f32(1)).reshape(-1))
        if self.mode.is_spectral:
            self.sun_ld = jt.floats(tables["sun_ld"].reshape(-1))
        self.bsphere = (np.zeros(3), 1.0)   # Mitsuba's default until set_scene
        # The sun's RGB radiance: (irradiance / the real sun's solid angle) · area ratio, in units
        # of Mitsuba's RGB variants (SPEC_TO_RGB_SUN_CONV and the CIE Y normalisation)
        ratio = model.area_ratio(self.half_aperture)
        self.sun_solid_angle = float(f32(2 * math.pi) * (f32(1) - np.cos(f32(model.SUN_HALF_APERTURE))))
        self.sun_factor = float(self.sun_scale * ratio * model.SPEC_TO_RGB_SUN_CONV * model.CIE_Y_NORMALIZATION)
        if self.mode.is_spectral:          # radiance per nm: the scale and the area ratio only
            self.sun_factor = float(self.sun_scale * ratio)
        return r

    def tables(self) -> dict:
        """The model's tables of the mode: RGB, or the 11 channels of spectral mode."""
        return spectral_tables() if self.mode.is_spectral else rgb_tables()

    def _set_sun(self, theta: float, phi: float, model_data: "SunskyModelData") -> None:
        """The sun at (θ, φ) in the emitter's frame, with the model's coefficients for it."""
        self.sun_theta, self.sun_phi = theta, phi
        self.sun_dir = sph_to_dir_np(theta, phi)
        self.sky_params, self.sky_radiance = model_data.sky_params, model_data.sky_radiance
        self.mixture = SkyMixture(model_data.mixture_weights)
        self.sky_weight = model_data.sky_weight
        self.sun_radiance = model_data.sun_irradiance_rgb / self.sun_solid_angle
        if self.mode.is_spectral:          # per-channel tables, gathered at the path's wavelengths
            self.sun_state = SunState(
                theta, phi, jt.Array3f(*(float(c) for c in self.sun_dir)),
                jt.floats(np.asarray(self.sky_params, np.float32).reshape(-1)),
                jt.floats(np.asarray(self.sky_radiance, np.float32)), self.mixture, self.sky_weight,
                jt.floats(np.asarray(model_data.sun_irradiance_rgb, np.float32) / f32(self.sun_solid_angle)))
            return
        self.sun_state = SunState(
            theta, phi, jt.Array3f(*(float(c) for c in self.sun_dir)),
            [[float(v) for v in row] for row in self.sky_params], [float(v) for v in self.sky_radiance],
            self.mixture, self.sky_weight, jt.Spectrum(*(float(c) for c in self.sun_radiance)))

    def _sun(self, time) -> SunState:
        """The sun a query at ``time`` (jt.Float or None) sees: sunsky's is fixed."""
        return self.sun_state

    # ------------------------------------------------------------------ parameters
    def _read_albedo(self, props) -> np.ndarray:
        if self.mode.is_spectral:
            return self._spectral_albedo(props)
        if props.kind("albedo") == "object":
            tex = props.get_texture("albedo")
            if not getattr(tex, "is_constant", False) or not hasattr(tex, "value"):
                props.error("'albedo' must not vary spatially: give an rgb, spectrum or float")
            albedo = np.asarray(tex.value, dtype=np.float64)
        else:
            albedo = props.get_color("albedo", 0.3, emissive=False, unbounded=True)
        if np.any((albedo < 0) | (albedo > 1)):
            props.error(f"albedo values must be in [0, 1], got {albedo.tolist()}")
        return albedo.astype(np.float32)

    def _spectral_albedo(self, props) -> np.ndarray:
        """The albedo (a reflectance spectrum) at the model's 11 wavelengths, as Mitsuba's
        extract_albedo evaluates it in spectral variants."""
        tex = props.get_texture("albedo", 0.3, emissive=False)
        if not getattr(tex, "is_constant", False):
            props.error("'albedo' must not vary spatially: give an rgb, spectrum or float")
        value = tex.eval(types.SimpleNamespace(wavelengths=jt.floats(spectral.channel_wavelengths())))
        value = value[0] if isinstance(value, jt.Array4f) else value
        albedo = np.broadcast_to(np.array(value, dtype=np.float32).reshape(-1), (spectral.CHANNELS,)).copy()
        if np.any((albedo < 0) | (albedo > 1)):
            props.error(f"albedo values must be in [0, 1], got {albedo.tolist()}")
        return albedo

    def set_scene(self, scene) -> None:
        center, radius = scene.bounding_sphere()
        self.bsphere = (np.asarray(center, dtype=np.float64),
                        max(RAY_EPSILON, radius * (1.0 + RAY_EPSILON)))

    # ------------------------------------------------------------------ radiance
    def _apply(self, m, v):
        return jt.Array3f(*(m[i][0] * v.x + m[i][1] * v.y + m[i][2] * v.z for i in range(3)))

    def _hit_sun(self, sun: SunState, local):
        return dr.dot(sun.dir, local) >= self.cos_cutoff

    def _radiance(self, sun: SunState, local, hit_sun, active=True, wavelengths=None):
        """Sky + sun radiance arriving from the local (Z-up) direction ``local`` (at the path's
        wavelengths in spectral mode: sunsky_spectral)."""
        cos_theta = local.z
        gamma = dr.unit_angle(sun.dir, local)
        active = active & (cos_theta >= 0.0) & (sun.dir.z >= 0.0)
        hit_sun = hit_sun & active
        if self.mode.is_spectral:
            return spectral.radiance(self, sun, cos_theta, gamma, hit_sun, wavelengths, active)
        out = dr.zeros(jt.Spectrum, dr.width(cos_theta))
        if self.sky_scale > 0:
            out = model.eval_sky(cos_theta, gamma, sun.sky_params, sun.sky_radiance) \
                * float(self.sky_scale * model.CIE_Y_NORMALIZATION)
        if self.sun_scale > 0:
            if self.complex_sun:
                sun_rgb = model.eval_complex_sun(self.sun_table, cos_theta, gamma, self.half_aperture, hit_sun)
            else:
                sun_rgb = dr.select(hit_sun, sun.sun_radiance, 0.0)
            out = out + sun_rgb * self.sun_factor
        return jt.Spectrum(dr.select(active, out, 0.0))

    def eval(self, si, active=True):
        sun = self._sun(getattr(si, "time", None))
        local = dr.normalize(self._apply(self.to_local, -si.wi))
        return self._radiance(sun, local, self._hit_sun(sun, local), active, getattr(si, "wavelengths", None))

    # ------------------------------------------------------------------ sampling
    def _pdfs(self, sun: SunState, local, hit_sun, active):
        """(sky density, sun density) at the local direction."""
        active = active & (local.z >= 0.0)
        theta, phi = dir_to_sph(local)
        sky = sun.mixture.pdf(theta, phi, sun.phi, active)
        return sky, dr.select(hit_sun & active, self.sun_pdf, 0.0)

    def _sample_local(self, sun: SunState, sample):
        """(local direction, whether the sky drew it) for a uniform sample: the sky's mixture
        with probability w_sky, else the sun's cone (the sample's x rescaled to each part)."""
        w = sun.sky_weight
        pick_sky = sample.x < w
        sky_dir = sun.mixture.sample(jt.Array2f(ratio_or_x(sample.x, w), sample.y), sun.phi)
        sun_dir = self._sample_sun(sun, jt.Array2f(ratio_or_x(sample.x - w, 1.0 - w), sample.y))
        return dr.select(pick_sky, sky_dir, sun_dir), pick_sky

    def _sample_sun(self, sun: SunState, sample):
        """Uniform in the sun's cone (Mitsuba's square_to_uniform_cone, concentric disk: with
        k = 1 − cos α, z = 1 − k|p|², the disk point scaled by √(k (2 − k|p|²)); the clamp as a
        select, see atan2)."""
        k = 1.0 - self.cos_cutoff
        p = warp.square_to_uniform_disk_concentric(sample)
        pn = dr.squared_norm(p)
        cone = jt.Array3f(p.x, p.y, self.cos_cutoff + k * (1.0 - pn)) \
            * jt.Array3f(*([safe_sqrt(k * (2.0 - k * pn))] * 2), 1.0)
        return Frame.from_normal(sun.dir).to_world(cone)

    def sample_direction(self, it, sample, active=True):
        sun = self._sun(getattr(it, "time", None))
        active = active & (sun.theta <= 0.5 * math.pi)
        local, _ = self._sample_local(sun, sample)
        d = self._apply(self.to_world, local)
        # the density and radiance of the direction as pdf_direction and eval see it (d taken
        # back to the local frame), whichever strategy drew it: Mitsuba counts every sun
        # sample as inside the cone, but on its rim the cone test rounds either way, and
        # there its ds.pdf (with the sun's 1/(2π(1 − cos α))) is not pdf_direction's
        local = dr.normalize(self._apply(self.to_local, d))
        active = active & (local.z >= 0.0)

        center, radius = self.bsphere
        c = jt.Array3f(*(float(x) for x in center))
        to_point = dr.norm(it.p - c)
        dist = 2.0 * dr.select(to_point > radius, to_point, radius)   # a select: see atan2
        hit_sun = self._hit_sun(sun, local)
        sky_pdf, sun_pdf = self._pdfs(sun, local, hit_sun, active)
        pdf = dr.lerp(sun_pdf, sky_pdf, sun.sky_weight)
        n = dr.width(pdf)
        ds = DirectionSample(dr.fma(d, dist, it.p), -d, d, dist, pdf, dr.zeros(jt.Bool, n),
                             self.index_lanes(n))
        weight = self._radiance(sun, local, hit_sun, active, getattr(it, "wavelengths", None)) / pdf
        weight = dr.select(dr.isfinite(weight), weight, 0.0)
        return ds, self.mode.Spectrum(weight)

    def sample_ray(self, sample1, sample2, sample3, active=True, time=None):
        """A ray into the scene (Mitsuba's sunsky sample_ray): its direction −d, d sampled as in
        sample_direction (sample3), its origin on the disk of radius r through the bounding
        sphere's centre, perpendicular to d, pushed back by r along d (sample2); weight
        L / (p(d) · 1/(π r²))."""
        sun = self._sun(time)
        active = active & (sun.theta <= 0.5 * math.pi)
        offset = warp.square_to_uniform_disk_concentric(sample2)
        local, pick_sky = self._sample_local(sun, sample3)
        active = active & (local.z >= 0.0)
        d_world = self._apply(self.to_world, -local)
        hit_sun = ~pick_sky | self._hit_sun(sun, local)
        sky_pdf, sun_pdf = self._pdfs(sun, local, hit_sun, active)
        center, radius = self.bsphere
        pdf = dr.lerp(sun_pdf, sky_pdf, sun.sky_weight) * (1.0 / (math.pi * radius * radius))
        active = active & (pdf > 0.0)
        weight = self._radiance(sun, local, hit_sun, active) / pdf
        weight = dr.select(dr.isfinite(weight), weight, 0.0)
        perpendicular = Frame.from_normal(d_world).to_world(jt.Array3f(offset.x, offset.y, 0.0))
        origin = jt.Array3f(*(float(c) for c in center)) + (perpendicular - d_world) * float(radius)
        n = dr.width(weight)
        return Ray(origin, d_world, dr.full(jt.Float, dr.largest(jt.Float), n), time), jt.Spectrum(weight)

    def pdf_direction(self, it, ds, active=True):
        """The density at ds.d for the sun at the reference point's time (Mitsuba reads
        ds.time, which its integrators set to it.time)."""
        sun = self._sun(getattr(it, "time", None))
        active = active & (sun.theta <= 0.5 * math.pi)
        local = dr.normalize(self._apply(self.to_local, ds.d))
        sky_pdf, sun_pdf = self._pdfs(sun, local, self._hit_sun(sun, local), active)
        return dr.select(active, dr.lerp(sun_pdf, sky_pdf, sun.sky_weight), 0.0)

    def __repr__(self):
        return (f"{type(self).__name__}(turbidity={self.turbidity}, albedo={self.albedo.tolist()}, "
                f"sun θ={math.degrees(self.sun_theta):.3f}°, φ={math.degrees(self.sun_phi):.3f}°)")
