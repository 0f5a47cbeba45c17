"""Smooth BSDFs (dielectric, thindielectric, conductor, plastic) against Mitsuba's plugins
of the same name and parameters, and against the physics of their delta lobes.

Also the helpers that test_bsdf_rough.py shares: local interactions for both renderers,
a checkerboard texture with Mitsuba's semantics, and flag conversion.
"""
import math

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.bsdfs.base import BSDFContext, BSDFFlags, TransportMode
from pbr.bsdfs.fresnel import fresnel, fresnel_conductor
from pbr.chi2 import ChiSquareTest, SphericalDomain
from pbr.frame import Frame
from pbr.interaction import SurfaceInteraction
from pbr.textures.base import Texture

mi.set_variant("llvm_ad_rgb")

# Same float32 formulas on the same inputs: 1e-4 relative + 1e-6 absolute.
RTOL, ATOL = 1e-4, 1e-6


# -- shared helpers ----------------------------------------------------------------------

def unit_vectors(n, seed, upper=False):
    v = np.random.default_rng(seed).normal(size=(3, n))
    v /= np.linalg.norm(v, axis=0)
    if upper:
        v[2] = np.abs(v[2])
    return v.astype(np.float32)


def direction(cos_theta, phi=0.7):
    s = math.sqrt(max(0.0, 1.0 - cos_theta ** 2))
    return [s * math.cos(phi), s * math.sin(phi), cos_theta]


GRAZING = (0.05, -0.05, 1.0, -1.0, 0.5, -0.5)


def test_directions(n, seed):
    """Random directions over the sphere, plus grazing (|cos θ| = 0.05) and normal ones."""
    extra = np.array([direction(c) for c in GRAZING], np.float32).T
    return np.concatenate([unit_vectors(n, seed), extra], axis=1)


test_directions.__test__ = False     # a helper, not a test


def local_si(wi, uv=None) -> SurfaceInteraction:
    """pbr interaction whose shading frame is the world frame, with direction wi (3, n)."""
    n = wi.shape[1]
    uv = np.zeros((2, n), np.float32) if uv is None else uv
    frame = Frame(jt.Array3f(1, 0, 0), jt.Array3f(0, 1, 0), jt.Array3f(0, 0, 1))
    zeros3 = dr.zeros(jt.Array3f, n)
    return SurfaceInteraction(t=dr.zeros(jt.Float, n), p=zeros3, n=jt.Array3f(0, 0, 1), sh_frame=frame,
                              uv=jt.Array2f(uv), dp_du=jt.Array3f(1, 0, 0), wi=jt.Array3f(wi),
                              shape=dr.zeros(jt.UInt32, n), prim=dr.zeros(jt.UInt32, n))


def mitsuba_si(wi, uv=None):
    n = wi.shape[1]
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.wi = mi.Vector3f(wi)
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    si.n = mi.Normal3f(0, 0, 1)
    si.uv = mi.Point2f(np.zeros((2, n), np.float32) if uv is None else uv)
    return si


def contexts(mode="radiance", mask=None):
    """(pbr, Mitsuba) BSDF contexts: transport mode and lobe mask given by flag names."""
    p_mode = TransportMode.Radiance if mode == "radiance" else TransportMode.Importance
    m_mode = mi.TransportMode.Radiance if mode == "radiance" else mi.TransportMode.Importance
    if mask is None:
        return BSDFContext(p_mode), mi.BSDFContext(m_mode)
    p_mask = m_mask = 0
    for name in mask:
        p_mask |= int(getattr(BSDFFlags, name))
        m_mask |= int(getattr(mi.BSDFFlags, name))
    return BSDFContext(p_mode, p_mask), mi.BSDFContext(m_mode, m_mask, None)


ATOMIC_FLAGS = ("Null", "DiffuseReflection", "DiffuseTransmission", "GlossyReflection",
                "GlossyTransmission", "DeltaReflection", "DeltaTransmission", "Anisotropic",
                "SpatiallyVarying", "NonSymmetric", "FrontSide", "BackSide")


def pbr_flags(mitsuba_flags: int) -> int:
    """Mitsuba's flag word written with pbr's bit values (matched by name)."""
    out = 0
    for name in ATOMIC_FLAGS:
        if int(mitsuba_flags) & int(getattr(mi.BSDFFlags, name)):
            out |= int(getattr(BSDFFlags, name))
    return out


class Checker(Texture):
    """Mitsuba's `checkerboard` (identity to_uv): color0 where frac(u) > ½ equals
    frac(v) > ½ — and, as Mitsuba's eval_1 has it, the opposite squares for scalars."""

    def __init__(self, color0, color1):
        self.c0, self.c1 = ([float(x) for x in np.broadcast_to(np.asarray(c, float), 3)] for c in (color0, color1))

    def _first(self, si):
        f = si.uv - dr.floor(si.uv)
        return (f.x > 0.5) == (f.y > 0.5)

    def eval(self, si, active=True):
        return dr.select(self._first(si), jt.Spectrum(*self.c0), jt.Spectrum(*self.c1))

    def eval_1(self, si, active=True):
        return dr.select(self._first(si), float(np.mean(self.c1)), float(np.mean(self.c0)))

    def mean(self):
        return 0.5 * (np.mean(self.c0) + np.mean(self.c1))

    @staticmethod
    def mitsuba(color0, color1):
        def tex(c):
            return {"type": "rgb", "value": list(np.broadcast_to(np.asarray(c, float), 3))}
        return {"type": "checkerboard", "color0": tex(color0), "color1": tex(color1)}


def random_uv(n, seed):
    return np.random.default_rng(seed).uniform(-2, 2, (2, n)).astype(np.float32)


def arr(x, shape):
    return np.broadcast_to(np.asarray(x, np.float64), shape)


def run_sample(ours, theirs, wi, s1, s2, uv=None, mode="radiance", mask=None):
    """Both plugins' sample() for the same inputs -> two dicts of numpy arrays."""
    n = wi.shape[1]
    pc, mc = contexts(mode, mask)
    bs, w = ours.sample(pc, local_si(wi, uv), jt.Float(s1), jt.Array2f(s2))
    mbs, mw = theirs.sample(mc, mitsuba_si(wi, uv), mi.Float(s1), mi.Point2f(s2))
    a = dict(wo=arr(bs.wo, (3, n)), w=arr(w, (3, n)), pdf=arr(bs.pdf, n), eta=arr(bs.eta, n),
             type=arr(bs.sampled_type, n).astype(np.int64), comp=arr(bs.sampled_component, n))
    b = dict(wo=arr(mbs.wo, (3, n)), w=arr(mw, (3, n)), pdf=arr(mbs.pdf, n), eta=arr(mbs.eta, n),
             type=np.array([pbr_flags(t) for t in arr(mbs.sampled_type, n).astype(np.int64)]),
             comp=arr(mbs.sampled_component, n))
    return a, b


def assert_samples_match(a, b, wo_atol=1e-5, rel_slack=None):
    """Same lanes succeed (nonzero weight); on them the same wo, weight, pdf, eta, lobe.
    wo to 1e-5 (as test_warp.py: pbr.warp and mi.warp differ by an ulp, which the sqrt
    of the cosine-hemisphere map amplifies near the horizon). ``rel_slack``: optional
    per-lane extra relative tolerance (ill-conditioned lanes)."""
    ok_a, ok_b = np.any(a["w"] != 0, axis=0), np.any(b["w"] != 0, axis=0)
    assert np.array_equal(ok_a, ok_b), f"{np.sum(ok_a != ok_b)} lanes succeed in only one renderer"
    assert ok_a.any()
    rtol = RTOL if rel_slack is None else RTOL + rel_slack[ok_a]
    for key in ("w", "pdf"):
        x, y = a[key][..., ok_a], b[key][..., ok_a]
        bad = np.abs(x - y) > rtol * np.abs(y) + ATOL
        assert not bad.any(), f"{key}: {np.sum(bad)} lanes differ, e.g. {x[..., np.argmax(bad.reshape(-1, ok_a.sum()).any(0))]} vs {y[..., np.argmax(bad.reshape(-1, ok_a.sum()).any(0))]}"
    np.testing.assert_allclose(a["wo"][:, ok_a], b["wo"][:, ok_a], atol=wo_atol, err_msg="wo")
    np.testing.assert_allclose(a["eta"][ok_a], b["eta"][ok_a], rtol=1e-6, err_msg="eta")
    np.testing.assert_array_equal(a["type"][ok_a], b["type"][ok_a], err_msg="sampled_type")
    np.testing.assert_array_equal(a["comp"][ok_a], b["comp"][ok_a], err_msg="sampled_component")


def eval_pdf_both(ours, theirs, wi, wo, uv=None, mode="radiance", mask=None):
    pc, mc = contexts(mode, mask)
    n = wi.shape[1]
    f_a = arr(ours.eval(pc, local_si(wi, uv), jt.Array3f(wo)), (3, n))
    p_a = arr(ours.pdf(pc, local_si(wi, uv), jt.Array3f(wo)), n)
    f_ep, p_ep = ours.eval_pdf(pc, local_si(wi, uv), jt.Array3f(wo))
    np.testing.assert_array_equal(arr(f_ep, (3, n)), f_a, err_msg="eval_pdf()[0] != eval()")
    np.testing.assert_array_equal(arr(p_ep, n), p_a, err_msg="eval_pdf()[1] != pdf()")
    f_b = arr(theirs.eval(mc, mitsuba_si(wi, uv), mi.Vector3f(wo)), (3, n))
    p_b = arr(theirs.pdf(mc, mitsuba_si(wi, uv), mi.Vector3f(wo)), n)
    return f_a, p_a, f_b, p_b


def sample_both(d, seed, mode="radiance"):
    """pbr's and Mitsuba's sample() for the BSDF dict d at 20 000 incident directions (seed
    `seed`) with the same samples (seed `seed` + 1): wi, pbr's samples, Mitsuba's."""
    wi = test_directions(20_000, seed)
    s1, s2 = uniforms(wi.shape[1], seed + 1)
    a, b = run_sample(pbr.load_dict(d), mi.load_dict(d), wi, s1, s2, mode=mode)
    return wi, a, b


def assert_flags_match(d):
    """pbr's flags for the BSDF dict d are Mitsuba's."""
    assert pbr.load_dict(d).flags == pbr_flags(mi.load_dict(d).flags())


def assert_eval_pdf_close(f_a, p_a, f_b, p_b, nonzero=True):
    """pbr's eval and pdf values (f_a, p_a) are Mitsuba's (f_b, p_b) within RTOL, ATOL; with
    nonzero, some of pbr's eval and some of its pdf values are > 0 (the check sees the lobe)."""
    np.testing.assert_allclose(f_a, f_b, rtol=RTOL, atol=ATOL, err_msg="eval")
    np.testing.assert_allclose(p_a, p_b, rtol=RTOL, atol=ATOL, err_msg="pdf")
    if nonzero:
        assert np.any(f_a > 0) and np.any(p_a > 0)


def uniforms(n, seed):
    rng = np.random.default_rng(seed)
    return rng.random(n).astype(np.float32), rng.random((2, n)).astype(np.float32)


# -- the smooth plugins against Mitsuba --------------------------------------------------

SMOOTH = [
    {"type": "dielectric"},
    {"type": "dielectric", "int_ior": "water", "ext_ior": "air"},
    {"type": "dielectric", "int_ior": 1.2, "ext_ior": "diamond"},
    {"type": "dielectric", "specular_reflectance": {"type": "rgb", "value": [0.9, 0.5, 0.1]},
     "specular_transmittance": {"type": "rgb", "value": [0.2, 0.7, 1.0]}},
    {"type": "thindielectric"},
    {"type": "thindielectric", "int_ior": "diamond", "specular_transmittance": 0.6},
    {"type": "conductor"},
    {"type": "conductor", "material": "Au"},
    {"type": "conductor", "eta": {"type": "rgb", "value": [0.2, 0.9, 1.1]}, "k": 3.0,
     "specular_reflectance": {"type": "rgb", "value": [1.0, 0.8, 0.6]}},
    {"type": "plastic"},
    {"type": "plastic", "nonlinear": True, "diffuse_reflectance": {"type": "rgb", "value": [0.8, 0.2, 0.1]},
     "int_ior": 1.9},
    {"type": "plastic", "specular_reflectance": 0.5, "diffuse_reflectance": 0.9, "ext_ior": "water"},
]


def label(d):
    return "-".join(f"{k}={v if not isinstance(v, dict) else v.get('value', v['type'])}" if k != "type" else v
                    for k, v in d.items())


@pytest.mark.parametrize("d", SMOOTH, ids=label)
def test_flags_match_mitsuba(d):
    assert_flags_match(d)


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["radiance", "importance"])
@pytest.mark.parametrize("d", SMOOTH, ids=label)
def test_sample_matches_mitsuba(d, mode):
    _, a, b = sample_both(d, 1, mode)
    assert_samples_match(a, b)


MASKS = {"dielectric": [("DeltaReflection",), ("DeltaTransmission",)],
         "thindielectric": [("DeltaReflection",), ("Null",)],
         "conductor": [("DeltaReflection",), ("DiffuseReflection",)],
         "plastic": [("DeltaReflection",), ("DiffuseReflection",)]}


@pytest.mark.parametrize("plugin, mask", [(p, m) for p, ms in MASKS.items() for m in ms])
def test_one_lobe_contexts_match_mitsuba(plugin, mask):
    """With one lobe masked out, the other is sampled with probability 1, weighted by its
    Fresnel factor (dielectrics) -- or nothing is sampled."""
    d = {"type": plugin}
    wi = test_directions(5000, 3)
    s1, s2 = uniforms(wi.shape[1], 4)
    ours, theirs = pbr.load_dict(d), mi.load_dict(d)
    a, b = run_sample(ours, theirs, wi, s1, s2, mask=mask)
    if plugin == "conductor" and mask == ("DiffuseReflection",):
        assert not np.any(a["w"]) and not np.any(b["w"])
        return
    assert_samples_match(a, b)
    if plugin == "plastic":
        f_a, p_a, f_b, p_b = eval_pdf_both(ours, theirs, wi, unit_vectors(wi.shape[1], 5), mask=mask)
        np.testing.assert_allclose(f_a, f_b, rtol=RTOL, atol=ATOL)
        np.testing.assert_allclose(p_a, p_b, rtol=RTOL, atol=ATOL)


TEXTURED = [
    ("dielectric", {}, "specular_transmittance", ([0.9, 0.2, 0.4], [0.1, 0.8, 0.3])),
    ("dielectric", {}, "specular_reflectance", ([0.9, 0.2, 0.4], [0.1, 0.8, 0.3])),
    ("thindielectric", {}, "specular_reflectance", (0.3, 0.9)),
    ("conductor", {}, "eta", ([0.2, 0.9, 1.0], [0.95, 0.3, 0.1])),   # (checker colours lie in [0, 1])
    ("conductor", {}, "specular_reflectance", ([1.0, 0.5, 0.2], 0.7)),
    ("plastic", {}, "diffuse_reflectance", ([0.9, 0.2, 0.4], [0.1, 0.8, 0.3])),
    ("plastic", {"nonlinear": True}, "diffuse_reflectance", ([0.9, 0.2, 0.4], [0.1, 0.8, 0.3])),
]


def textured_pair(plugin, extra, name, colors):
    """The plugin with parameter ``name`` given by a checkerboard, in both renderers."""
    theirs = mi.load_dict({"type": plugin, **extra, name: Checker.mitsuba(*colors)})
    d = {"type": plugin, **extra}
    if plugin == "conductor" and name == "eta":
        d["eta"] = 0.0                   # then replaced by the texture
    ours = pbr.load_dict(d)
    setattr(ours, name, Checker(*colors))
    if plugin == "plastic":              # the lobe-sampling weight uses the texture's mean
        from pbr.bsdfs.plastic import specular_sampling_weight
        ours.specular_weight = specular_sampling_weight(ours.diffuse_reflectance, ours.specular_reflectance)
    return ours, theirs


@pytest.mark.parametrize("plugin, extra, name, colors", TEXTURED, ids=lambda x: str(x) if isinstance(x, str) else "")
def test_textured_parameters_are_evaluated_at_si(plugin, extra, name, colors):
    """A checkerboard parameter gives Mitsuba's values at each lane's uv."""
    ours, theirs = textured_pair(plugin, extra, name, colors)
    wi = test_directions(20_000, 6)
    uv = random_uv(wi.shape[1], 7)
    s1, s2 = uniforms(wi.shape[1], 8)
    a, b = run_sample(ours, theirs, wi, s1, s2, uv=uv)
    assert_samples_match(a, b)
    # and the texture matters: the two squares give different weights
    first = np.asarray(Checker(*colors)._first(local_si(wi, uv)))
    ok = np.any(a["w"] != 0, axis=0)
    if plugin != "plastic":
        assert not np.allclose(a["w"][:, ok & first].mean(axis=1), a["w"][:, ok & ~first].mean(axis=1), rtol=1e-3)
    f_a, p_a, f_b, p_b = eval_pdf_both(ours, theirs, wi, unit_vectors(wi.shape[1], 9), uv=uv)
    np.testing.assert_allclose(f_a, f_b, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(p_a, p_b, rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize("d", [x for x in SMOOTH if x["type"] == "plastic"], ids=label)
def test_plastic_eval_pdf_match_mitsuba(d):
    wi = test_directions(20_000, 10)
    wo = test_directions(20_000, 11)
    f_a, p_a, f_b, p_b = eval_pdf_both(pbr.load_dict(d), mi.load_dict(d), wi, wo)
    np.testing.assert_allclose(f_a, f_b, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(p_a, p_b, rtol=RTOL, atol=ATOL)
    assert np.any(f_a > 0)


@pytest.mark.parametrize("d", [x for x in SMOOTH if x["type"] != "plastic"], ids=label)
def test_delta_bsdfs_eval_to_zero(d):
    wi, wo = test_directions(1000, 12), test_directions(1000, 13)
    wo[:, :500] = wi[:, :500] * np.array([[-1], [-1], [1]], np.float32)   # the mirror directions too
    f_a, p_a, f_b, p_b = eval_pdf_both(pbr.load_dict(d), mi.load_dict(d), wi, wo)
    assert not f_a.any() and not p_a.any() and not f_b.any() and not p_b.any()


# -- physics of the delta lobes ------------------------------------------------------------

def fixed_wi(cos_theta, n):
    return np.repeat(np.array(direction(cos_theta), np.float32)[:, None], n, axis=1)


def binomial_ok(k, n, p, sigmas=5.0):
    return abs(k - n * p) <= sigmas * math.sqrt(n * p * (1 - p)) + 1e-9


@pytest.mark.parametrize("mode", ["radiance", "importance"])
@pytest.mark.parametrize("cos_i", [1.0, 0.5, 0.05, -0.05, -0.5, -0.9])
def test_dielectric_picks_reflection_with_fresnel_probability(cos_i, mode):
    eta = 1.5046 / 1.000277
    n = 200_000
    wi = fixed_wi(cos_i, n)
    s1, s2 = uniforms(n, 14)
    pc, _ = contexts(mode)
    bs, w = pbr.load_dict({"type": "dielectric"}).sample(pc, local_si(wi), jt.Float(s1), jt.Array2f(s2))
    F, cos_t, eta_it, eta_ti = (float(np.asarray(x)[0]) for x in fresnel(jt.Float(cos_i), eta))
    refl = np.asarray(bs.sampled_type) == int(BSDFFlags.DeltaReflection)
    # 5σ binomial bound on the count of reflections (certain under total internal reflection)
    assert binomial_ok(refl.sum(), n, F), f"{refl.mean()} reflected, Fresnel {F}"
    if cos_i == -0.5:
        assert F == 1.0 and refl.all()           # beyond the critical angle from inside
    wo, w, pdf, bs_eta = np.asarray(bs.wo), np.asarray(w), np.asarray(bs.pdf), np.asarray(bs.eta)
    # reflection: the mirror direction, eta 1, pdf F, weight 1
    np.testing.assert_allclose(wo[:, refl], wi[:, refl] * np.array([[-1], [-1], [1]]), atol=1e-7)
    assert np.all(bs_eta[refl] == 1) and np.allclose(pdf[refl], F) and np.allclose(w[:, refl], 1)
    t = ~refl
    if t.any():
        # refraction: Snell's law, the other side, eta = η_t/η_i (1/η from inside)
        sin_t = np.hypot(wo[0, t], wo[1, t])
        np.testing.assert_allclose(sin_t, math.sqrt(1 - cos_i ** 2) * eta_ti, rtol=1e-5)
        assert np.all(np.sign(wo[2, t]) == -np.sign(cos_i))
        np.testing.assert_allclose(np.linalg.norm(wo[:, t], axis=0), 1.0, atol=1e-6)
        np.testing.assert_allclose(bs_eta[t], eta if cos_i > 0 else 1 / eta, rtol=1e-6)
        np.testing.assert_allclose(pdf[t], 1 - F, rtol=1e-5)
        # radiance is compressed by (η_i/η_t)² across the interface; importance is not
        np.testing.assert_allclose(w[:, t], eta_ti ** 2 if mode == "radiance" else 1.0, rtol=1e-5)
    # importance mode conserves energy exactly: E[weight] = F + (1 − F) = 1
    if mode == "importance":
        assert np.all(np.asarray(w) == 1.0)


@pytest.mark.parametrize("cos_i", [1.0, 0.3, 0.05, -0.3])
def test_thindielectric_reflects_the_sheet_reflectance(cos_i):
    n = 200_000
    wi = fixed_wi(cos_i, n)
    s1, s2 = uniforms(n, 15)
    bs, w = pbr.load_dict({"type": "thindielectric"}).sample(BSDFContext(), local_si(wi), jt.Float(s1), jt.Array2f(s2))
    R = float(np.asarray(fresnel(jt.Float(abs(cos_i)), 1.5046 / 1.000277)[0])[0])
    R_sheet = 2 * R / (1 + R)                 # R + T² R / (1 − R²) with T = 1 − R
    refl = np.asarray(bs.sampled_type) == int(BSDFFlags.DeltaReflection)
    assert binomial_ok(refl.sum(), n, R_sheet)
    wo = np.asarray(bs.wo)
    np.testing.assert_array_equal(wo[:, ~refl], -wi[:, ~refl])        # straight through
    assert np.all(np.asarray(bs.sampled_type)[~refl] == int(BSDFFlags.Null))
    assert np.all(np.asarray(bs.eta) == 1.0) and np.all(np.asarray(w) == 1.0)


def test_conductor_is_a_one_sided_mirror():
    wi = test_directions(5000, 16)
    s1, s2 = uniforms(wi.shape[1], 17)
    bs, w = pbr.load_dict({"type": "conductor"}).sample(BSDFContext(), local_si(wi), jt.Float(s1), jt.Array2f(s2))
    w, wo, pdf = np.asarray(w), np.asarray(bs.wo), np.asarray(bs.pdf)
    front = wi[2] > 0
    np.testing.assert_allclose(w[:, front], 1.0, atol=1e-6)        # η = 0, k = 1 reflects all
    assert not w[:, ~front].any() and not pdf[~front].any()        # nothing from behind
    np.testing.assert_array_equal(wo[:, front], wi[:, front] * np.array([[-1], [-1], [1]], np.float32))


def test_conductor_weight_is_the_conductor_fresnel_term():
    wi = test_directions(5000, 18)
    wi = wi[:, wi[2] > 0]
    s1, s2 = uniforms(wi.shape[1], 19)
    bsdf = pbr.load_dict({"type": "conductor", "material": "Cu"})
    _, w = bsdf.sample(BSDFContext(), local_si(wi), jt.Float(s1), jt.Array2f(s2))
    eta, k = bsdf.eta.value, bsdf.k.value
    expected = np.stack([np.asarray(fresnel_conductor(jt.Float(wi[2]), float(eta[c]), float(k[c]))) for c in range(3)])
    np.testing.assert_allclose(np.asarray(w), expected, rtol=1e-6)


# -- plastic: lobe probabilities (χ²) and energy ---------------------------------------------

def sample_directions(bsdf, wi, ctx=BSDFContext()):
    """χ² sampler: the sampled direction of non-delta samples; failed and delta samples
    give the null point (counted in the 'no sample' cell)."""
    def sample(u):
        s1, s2 = u
        n = dr.width(s1)
        si = local_si(np.repeat(np.asarray(wi, np.float32)[:, None], n, axis=1))
        bs, w = bsdf.sample(ctx, si, s1, s2)
        keep = (dr.max(w) > 0) & ((bs.sampled_type & int(BSDFFlags.Delta)) == 0)
        return dr.select(keep, bs.wo, jt.Array3f(0, 0, 0))
    return sample


def pdf_of(bsdf, wi, ctx=BSDFContext()):
    def pdf(wo):
        n = dr.width(wo)
        return bsdf.pdf(ctx, local_si(np.repeat(np.asarray(wi, np.float32)[:, None], n, axis=1)), wo)
    return pdf


PLASTIC_CHI2 = [{"type": "plastic"},
                {"type": "plastic", "diffuse_reflectance": 0.1, "int_ior": 2.0}]


@pytest.mark.parametrize("cos_i", [0.9, 0.3, 0.05])
@pytest.mark.parametrize("d", PLASTIC_CHI2, ids=label)
def test_plastic_sampling_chi2(d, cos_i):
    """Diffuse samples follow pdf(); the delta samples fill the 'no sample' cell with the
    expected share 1 − ∫pdf = the specular probability."""
    bsdf = pbr.load_dict(d)
    wi = direction(cos_i)
    test = ChiSquareTest(SphericalDomain(), sample_directions(bsdf, wi), pdf_of(bsdf, wi),
                         sample_dim=3, sample_count=200_000, res=41, defective=True)
    assert test.run(test_count=len(PLASTIC_CHI2) * 3), "\n".join(test.messages)


@pytest.mark.parametrize("rho", [1.0, 0.8])
@pytest.mark.parametrize("d", [{"type": "plastic"}, {"type": "plastic", "int_ior": 2.0}, {"type": "plastic", "nonlinear": True}], ids=label)
def test_plastic_albedo(d, rho):
    """Mean sample weight (the albedo) over 400k samples: ≤ 1 within 5σ of noise for
    ρ < 1; for a white base (ρ = 1) the coating's internal-reflection series makes it
    1 up to the error of the F_dr fit (< 1 %)."""
    bsdf = pbr.load_dict({**d, "diffuse_reflectance": rho})
    n = 400_000
    for cos_i in (1.0, 0.5, 0.05):
        wi = fixed_wi(cos_i, n)
        s1, s2 = uniforms(n, 20)
        _, w = bsdf.sample(BSDFContext(), local_si(wi), jt.Float(s1), jt.Array2f(s2))
        w = np.asarray(w)[0].astype(np.float64)
        mean, err = w.mean(), w.std() / math.sqrt(n)
        if rho < 1:
            assert mean <= 1 + 5 * err, f"albedo {mean} ± {err} at cos θi = {cos_i}"
        else:
            assert mean == pytest.approx(1.0, abs=1e-2 + 5 * err), f"albedo {mean} at cos θi = {cos_i}"
