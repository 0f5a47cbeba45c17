"""The sunsky emitter against Mitsuba 3.9.1's ``sunsky``, value by value; χ² tests of its
sampling; parameter errors.

The oracle is Mitsuba's ``scalar_rgb`` variant: in this environment Mitsuba's ``llvm_ad_rgb``
sunsky aborts while it is constructed (LLVM: "Cannot select: fmaximum", in the width-1 kernel
of the atan2 that computes the sun's angles), so every Mitsuba value here comes from the scalar
build, one direction at a time, under ``scalar_mitsuba()``. Both are float32; the scalar
build contracts a·b + c into FMAs (Dr.Jit does not), which moves Mitsuba's solar position by
~3e-6 rad and its sky mixture's inverse CDFs in the last bits. Hence:

* the sun's position (place and time) is compared on its own, to 1e-4 in the direction (1/47
  of the sun's radius): the mean longitude 4.895 + 0.0172 n, n the days since 2000, is ~150
  rad in 2024, where one float32 ulp is 1.5e-5 rad, and FMA or not moves it by an ulp or two;
* the radiance, sampling and densities are compared with the sun given as ``sun_direction``
  (identical angles on both sides): eval and pdf to 2e-5 relative, sampled directions to 1e-4
  (the truncated normal's erfinv amplifies rounding near its tails), densities and weights to
  1e-4; directions within 1e-6 of the sun cone's rim are left out (the cone test
  dot(sun, d) ≥ cos α may flip on rounding);
* ``complex_sun``'s limb darkening √(1 − sin²γ / sin²α) is ill-conditioned towards the rim:
  on the disk the tolerance grows as its condition number (see ``rtol``);
* place and time end to end (a low sun, where the sky is most sensitive to the sun's angles):
  eval to 5e-4, pdf_direction to 5e-4.
"""
import contextlib
import math

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import pbr
from emitter_queries import direction_sample, interaction, miss
from pbr import jit as jt
from pbr.chi2 import ChiSquareTest, SphericalDomain
from pbr.emitters.sunsky import sph_to_dir_np
from pbr.errors import SceneError
from pbr.interaction import DirectionSample, Interaction

N = 2000
SPHERE = {"type": "sphere", "center": [0.2, 0.0, 0.1], "radius": 1.5}
ROTATION = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]   # local Z up → world Y up


def transform(rows):
    m = np.eye(4)
    m[:3, :3] = rows
    return m


# --------------------------------------------------------------------------- helpers

@contextlib.contextmanager
def scalar_mitsuba():
    """Mitsuba's scalar_rgb variant for the block; the previous variant (if any) afterwards."""
    old = mi.variant()
    mi.set_variant("scalar_rgb")
    try:
        yield
    finally:
        if old is not None:
            mi.set_variant(old)


class MitsubaSunsky:
    """Mitsuba's sunsky in a scene with SPHERE (so that both have the same bounding sphere),
    evaluated one direction at a time in scalar_rgb."""

    def __init__(self, params):
        with scalar_mitsuba():
            p = dict(params)
            if "to_world" in p:
                p["to_world"] = mi.ScalarTransform4f(p["to_world"])
            self.scene = mi.load_dict({"type": "scene", "light": p, "ball": SPHERE})
            self.emitter = self.scene.emitters()[0]

    def sun_direction(self):
        with scalar_mitsuba():
            return np.array(mi.traverse(self.emitter)["sun_direction"], np.float64)

    def eval(self, d):
        with scalar_mitsuba():
            out = []
            for v in d:
                si = mi.SurfaceInteraction3f()
                si.wi = mi.Vector3f(*map(float, -v))
                out.append(np.array(self.emitter.eval(si)))
            return np.array(out)

    def pdf_direction(self, p, d):
        with scalar_mitsuba():
            out = []
            for pp, v in zip(p, d):
                it = mi.Interaction3f()
                it.p = mi.Point3f(*map(float, pp))
                ds = mi.DirectionSample3f()
                ds.time, ds.d = 0.0, mi.Vector3f(*map(float, v))
                out.append(self.emitter.pdf_direction(it, ds))
            return np.array(out)

    def sample_direction(self, p, u):
        with scalar_mitsuba():
            d, dist, pdf, w = [], [], [], []
            for pp, uu in zip(p, u):
                it = mi.Interaction3f()
                it.p = mi.Point3f(*map(float, pp))
                ds, weight = self.emitter.sample_direction(it, mi.Point2f(float(uu[0]), float(uu[1])))
                d.append(np.array(ds.d)), dist.append(ds.dist), pdf.append(ds.pdf)
                w.append(np.array(weight))
            return np.array(d), np.array(dist), np.array(pdf), np.array(w)


def pbr_sunsky(params):
    return pbr.load_dict({"type": "scene", "light": params, "ball": SPHERE}).emitters[0]


def arr(x):
    return np.array(x, dtype=np.float64)


def assert_close(name, a, b, rtol, atol=0.0):
    a, b = np.broadcast_arrays(arr(a), arr(b))
    if a.size == 0:
        return
    err = np.abs(a - b) - (atol + rtol * np.abs(b))
    worst = np.unravel_index(np.argmax(err), err.shape)
    assert err.max() <= 0, f"{name}: pbr {a[worst]} vs Mitsuba {b[worst]} at {worst}"


def unit_directions(n=N, seed=5):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)


def reference_points(seed=1, n=N):
    rng = np.random.default_rng(seed)
    return (rng.normal(size=(n, 3)) * 2.0).astype(np.float32), rng.random((n, 2)).astype(np.float32)


def world_sun(pe):
    return np.asarray(pe.to_world) @ sph_to_dir_np(pe.sun_theta, pe.sun_phi)


def rim_distance(pe, d):
    """dot(sun, d) − cos α for world directions d: ~0 on the sun cone's rim."""
    return d @ world_sun(pe) - pe.cos_cutoff


def near_sun_directions(pe, n=N, seed=7, spread=1.5):
    """Directions within spread·α of the sun (half of them on the disk)."""
    rng = np.random.default_rng(seed)
    r = spread * pe.half_aperture * np.sqrt(rng.random(n))
    phi = 2 * np.pi * rng.random(n)
    local = np.stack([np.sin(r) * np.cos(phi), np.sin(r) * np.sin(phi), np.cos(r)], 1)
    s = world_sun(pe).astype(np.float64)
    a = np.array([1.0, 0, 0]) if abs(s[0]) < 0.9 else np.array([0, 1.0, 0])
    t1 = np.cross(s, a)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(s, t1)
    return (local[:, :1] * t1 + local[:, 1:2] * t2 + local[:, 2:] * s).astype(np.float32)


# --------------------------------------------------------------------- the sun's position

TIMES = {
    "default_tokyo": {},
    "winter_morning": {"month": 1, "day": 3, "hour": 7.5},
    "cape_town": {"latitude": -33.9, "longitude": 18.4, "timezone": 2.0, "year": 2024, "month": 3,
                  "day": 21, "hour": 11.25, "minute": 17.0, "second": 30.0},
    "reykjavik_rotated": {"latitude": 64.1, "longitude": -21.9, "timezone": 0.0, "month": 6,
                          "day": 21, "hour": 23.0, "to_world": transform(ROTATION)},
}


@pytest.mark.parametrize("case", TIMES)
def test_sun_position_matches_mitsuba(case):
    params = {"type": "sunsky", **TIMES[case]}
    pe, me = pbr_sunsky(params), MitsubaSunsky(params)
    assert_close("sun direction", world_sun(pe), me.sun_direction(), 0.0, 1e-4)


def test_low_sun_end_to_end_matches_mitsuba():
    params = {"type": "sunsky", "turbidity": 7.3, **TIMES["winter_morning"]}
    pe, me = pbr_sunsky(params), MitsubaSunsky(params)
    d = unit_directions(500)
    assert_close("eval", arr(pe.eval(miss(d))).T, me.eval(d), 5e-4, 1e-7)
    p, _ = reference_points(n=500)
    pdf = pe.pdf_direction(interaction(p), direction_sample(d))
    assert_close("pdf_direction", pdf, me.pdf_direction(p, d), 5e-4)


# ----------------------------------------------------------------- radiance and sampling

SUN = [0.3, -0.2, 0.4]
CASES = {
    "plain": {"sun_direction": SUN},
    "hazy_coloured_ground": {"sun_direction": [0.55216736, -0.82734454, 0.10301517], "turbidity": 7.3,
                             "albedo": {"type": "rgb", "value": [0.1, 0.5, 0.9]}},
    "clear_white_ground_high_sun": {"sun_direction": [0.05, 0.1, 1.0], "turbidity": 1.0, "albedo": 1.0},
    "wide_sun_scaled": {"sun_direction": SUN, "sun_aperture": 5.0, "sun_scale": 0.5, "sky_scale": 2.0,
                        "turbidity": 10.0, "albedo": 0.0},
    "complex_sun": {"sun_direction": SUN, "complex_sun": True, "turbidity": 4.5},
    "rotated": {"sun_direction": [0.2, 0.5, 0.3], "to_world": transform(ROTATION)},
    "sky_only": {"sun_direction": SUN, "sun_scale": 0.0},
    "sun_only": {"sun_direction": SUN, "sky_scale": 0.0},
}


def rtol(pe, d, base):
    """Relative tolerance per direction: ``base``, and on complex_sun's disk the conditioning
    of its limb darkening: cos ψ = √(1 − r²), r = sin γ / sin α, and γ = 2 asin(|s − d|/2) is
    off by ~3e-5 relative (float32 unit vectors, |s − d| ~ 5e-3), so cos ψ is off by
    ~3e-5 r² / (1 − r²) (1e-4 at r = 0.9, 1e-3 at r = 0.99)."""
    tol = np.full(len(d), base)
    if pe.complex_sun:
        gamma = np.arccos(np.clip(d.astype(np.float64) @ world_sun(pe), -1, 1))
        r2 = (np.sin(gamma) / math.sin(pe.half_aperture)) ** 2
        disk = r2 < 1
        tol[disk] += 1e-4 * r2[disk] / np.maximum(1 - r2[disk], 1e-3)
    return tol[:, None]


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES)
def test_sunsky_eval_matches_mitsuba(case):
    params = {"type": "sunsky", **CASES[case]}
    pe, me = pbr_sunsky(params), MitsubaSunsky(params)
    assert pe.is_environment()
    d = np.concatenate([unit_directions(), near_sun_directions(pe, 1000)])
    d = d[np.abs(rim_distance(pe, d)) > 1e-6]
    got, ref = arr(pe.eval(miss(d))).T, me.eval(d)
    assert_close("eval", got, ref, rtol(pe, d, 2e-5), 1e-7)
    if CASES[case].get("sun_scale", 1.0) > 0:
        inside = rim_distance(pe, d) > 0
        assert inside.sum() > 300, "the disk must be hit"
        assert np.median(ref[inside].sum(1)) > 10 * np.median(ref[~inside].sum(1)), "the sun is bright"


@pytest.mark.parametrize("case", CASES)
def test_sunsky_pdf_direction_matches_mitsuba(case):
    params = {"type": "sunsky", **CASES[case]}
    pe, me = pbr_sunsky(params), MitsubaSunsky(params)
    d = np.concatenate([unit_directions(), near_sun_directions(pe, 1000)])
    d = d[np.abs(rim_distance(pe, d)) > 1e-6]
    p, _ = reference_points(n=len(d))
    pdf = pe.pdf_direction(interaction(p), direction_sample(d))
    assert_close("pdf_direction", pdf, me.pdf_direction(p, d), 2e-5)


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES)
def test_sunsky_sample_direction_matches_mitsuba(case):
    params = {"type": "sunsky", **CASES[case]}
    pe, me = pbr_sunsky(params), MitsubaSunsky(params)
    p, u = reference_points()
    ds, w = pe.sample_direction(interaction(p), jt.Array2f(*u.T))
    md, mdist, mpdf, mw = me.sample_direction(p, u)
    d = arr(ds.d).T
    keep = np.abs(rim_distance(pe, md)) > 1e-6
    assert_close("ds.d", d, md, 0.0, 1e-4)
    assert_close("ds.dist", ds.dist, mdist, 1e-6)
    assert_close("ds.p", arr(ds.p).T, p + md * mdist[:, None], 0.0, 1e-4 * mdist.max())
    assert_close("ds.n", arr(ds.n).T, -md, 0.0, 1e-4)
    assert_close("ds.pdf", arr(ds.pdf)[keep], mpdf[keep], 1e-4)
    assert_close("weight", arr(w).T[keep], mw[keep], rtol(pe, md, 1e-4)[keep], 1e-6)
    assert not np.any(arr(ds.delta))
    # ds.pdf is the density pdf_direction gives at the sampled direction
    assert_close("pdf round trip", arr(pe.pdf_direction(interaction(p), ds))[keep], arr(ds.pdf)[keep], 1e-4)


@pytest.mark.slow
@pytest.mark.parametrize("case", ["plain", "complex_sun", "rotated", "sun_only"])
def test_sunsky_sample_ray_matches_mitsuba(case):
    """Light tracing's first segment: origin on the bounding sphere's disk, direction, weight."""
    params = {"type": "sunsky", **CASES[case]}
    pe, me = pbr_sunsky(params), MitsubaSunsky(params)
    rng = np.random.default_rng(4)
    u2, u3 = rng.random((500, 2)).astype(np.float32), rng.random((500, 2)).astype(np.float32)
    ray, w = pe.sample_ray(jt.Float(0.5), jt.Array2f(*u2.T), jt.Array2f(*u3.T))
    with scalar_mitsuba():
        o, d, mw = [], [], []
        for a, b in zip(u2, u3):
            r, weight = me.emitter.sample_ray(0.0, 0.5, mi.Point2f(*map(float, a)), mi.Point2f(*map(float, b)))
            o.append(np.array(r.o)), d.append(np.array(r.d)), mw.append(np.array(weight))
    o, d, mw = map(np.array, (o, d, mw))
    assert_close("ray.o", arr(ray.o).T, o, 0.0, 1e-4 * pe.bsphere[1])
    assert_close("ray.d", arr(ray.d).T, d, 0.0, 1e-4)
    keep = np.abs(rim_distance(pe, -d)) > 1e-6
    assert_close("weight", arr(w).T[keep], mw[keep], rtol(pe, -d, 1e-4)[keep], 1e-6)


def test_sun_below_the_horizon_is_black():
    with pytest.warns(UserWarning, match="below the horizon"):
        pe = pbr_sunsky({"type": "sunsky", "sun_direction": [0.3, 0.2, -0.1]})
    me = MitsubaSunsky({"type": "sunsky", "sun_direction": [0.3, 0.2, -0.1]})
    d = unit_directions(200)
    assert_close("eval", arr(pe.eval(miss(d))).T, me.eval(d), 0.0)
    assert not np.any(arr(pe.eval(miss(d))))
    p, u = reference_points(n=200)
    ds, w = pe.sample_direction(interaction(p), jt.Array2f(*u.T))
    assert not np.any(arr(ds.pdf)) and not np.any(arr(w))


# ------------------------------------------------------------------------------- χ²

# The real sun (0.27°) is below the χ² grid's resolution, where the pdf's quadrature cannot
# integrate it: the χ² cases widen it (the same code); test_default_sun_is_sampled_its_share
# checks the real one.
CHI2_CASES = {
    "wide_sun": {"sun_direction": SUN, "sun_aperture": 20.0},
    "low_wide_sun": {"sun_direction": [0.55216736, -0.82734454, 0.10301517], "sun_aperture": 12.0,
                     "turbidity": 7.3},
    "rotated_sky_only": {"sun_direction": [0.2, 0.5, 0.3], "to_world": transform(ROTATION), "sun_scale": 0.0},
}


def pdf_func(pe):
    def pdf(v):
        n = dr.width(v)
        it = Interaction(dr.zeros(jt.Array3f, n), dr.zeros(jt.Array3f, n))
        return pe.pdf_direction(it, DirectionSample(dr.zeros(jt.Array3f, n), dr.zeros(jt.Array3f, n), v,
                                                    dr.ones(jt.Float, n), dr.zeros(jt.Float, n),
                                                    dr.zeros(jt.Bool, n), dr.zeros(jt.UInt32, n)))
    return pdf


def sample_func(pe):
    def sample(u):
        ds, _ = pe.sample_direction(interaction(np.zeros((dr.width(u), 3), np.float32)), u)
        return dr.select(ds.pdf > 0, ds.d, jt.Array3f(0.0))    # below the horizon: failed
    return sample


@pytest.mark.parametrize("case", CHI2_CASES)
def test_sunsky_chi2(case):
    pe = pbr_sunsky({"type": "sunsky", **CHI2_CASES[case]})
    # defective: a sky sample at the horizon (cos θ ~ 5e-8) can get θ = float32(π/2), whose
    # cosine is −4e-8: pdf 0 and weight 0 there, as in Mitsuba (1 in 500 000 here)
    test = ChiSquareTest(SphericalDomain(), sample_func(pe), pdf_func(pe), sample_count=500_000, res=64,
                         defective=True)
    assert test.run(test_count=len(CHI2_CASES)), "\n".join(test.messages)
    assert test.missing < 10


def test_default_sun_is_sampled_its_share():
    """With the real sun (too small for the χ² grid): a fraction 1 − w_sky of the samples come
    from its cone, uniformly: t = (1 − s·d)/(1 − cos α) is uniform on [0, 1] (mean ½, variance
    1/12, within three standard errors), and the azimuth about s is uniform (mean cos and sin 0)."""
    pe = pbr_sunsky({"type": "sunsky", "sun_direction": SUN})
    n = 400_000
    u = np.random.default_rng(3).random((n, 2)).astype(np.float32)
    ds, _ = pe.sample_direction(interaction(np.zeros((n, 3), np.float32)), jt.Array2f(*u.T))
    d = arr(ds.d).T[u[:, 0] >= pe.sky_weight]
    d /= np.linalg.norm(d, axis=1, keepdims=True)   # the float32 sun vector's norm is 1 ± 1e-7,
    m = len(d)                                       # 1 % of 1 − cos α: angles from unit vectors
    assert abs(m / n - (1 - pe.sky_weight)) < 3 * math.sqrt(pe.sky_weight * (1 - pe.sky_weight) / n)
    s = world_sun(pe).astype(np.float64)
    s /= np.linalg.norm(s)
    t = (1 - d @ s) / (1 - pe.cos_cutoff)
    assert t.min() > -0.03 and t.max() < 1.03               # float32 directions: ±6e-8 in s·d
    assert abs(t.mean() - 0.5) < 3 * math.sqrt(1 / 12 / m)
    assert abs(t.var() - 1 / 12) < 3 * math.sqrt(1 / 180 / m)  # Var of (t − ½)² is 1/180
    e1 = np.cross(s, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(s, e1)
    phi = np.arctan2(d @ e2, d @ e1)
    assert abs(np.cos(phi).mean()) < 3 * math.sqrt(0.5 / m)
    assert abs(np.sin(phi).mean()) < 3 * math.sqrt(0.5 / m)


def test_chi2_rejects_a_wrong_sunsky_pdf():
    """Power: the sky mixture without its truncated normal's normalisation must fail."""
    pe = pbr_sunsky({"type": "sunsky", "sun_direction": SUN, "sun_aperture": 20.0})
    right = pdf_func(pe)

    def wrong(v):
        return right(v) * (1.0 + 0.3 * v.z)
    test = ChiSquareTest(SphericalDomain(), sample_func(pe), wrong, sample_count=200_000, res=48)
    assert not test.run(), "a pdf off by (1 + 0.3 cos θ) must be rejected"


# ----------------------------------------------------------------------------- bad input

BAD = [
    ({"turbidity": 0.5}, r"'turbidity' must be >= 1.0, got 0.5"),
    ({"turbidity": 10.5}, r"'turbidity' must be <= 10.0, got 10.5"),
    ({"albedo": 1.5}, r"albedo values must be in \[0, 1\], got \[1.5, 1.5, 1.5\]"),
    ({"albedo": {"type": "rgb", "value": [0.2, -0.1, 0.3]}}, r"albedo values must be in \[0, 1\]"),
    ({"sun_scale": -1.0}, r"'sun_scale' must be >= 0.0, got -1.0"),
    ({"sky_scale": -0.5}, r"'sky_scale' must be >= 0.0, got -0.5"),
    ({"sun_aperture": 0.0}, r"invalid sun aperture angle 0.0"),
    ({"sun_aperture": 180.0}, r"invalid sun aperture angle 180.0"),
    ({"sun_direction": [0.0, 0.0, 1.0], "hour": 12.0}, r"either 'sun_direction' or the time and location \(hour\)"),
    ({"sun_direction": [0.0, 0.0, 0.0]}, r"'sun_direction' must be a nonzero vector, got \[0.0, 0.0, 0.0\]"),
    ({"month": 13}, r"'month' must be in 1…12, got 13"),
    ({"month": 2, "day": 30, "year": 2023}, r"'day' must be in 1…28 for month 2 of 2023, got 30"),
    ({"day": 0}, r"'day' must be in 1…31 for month 7 of 2010, got 0"),
    ({"to_world": np.diag([2.0, 2.0, 2.0, 1.0])}, r"to_world of a sunsky must be a rotation"),
    ({"albedo": {"type": "checkerboard"}}, r"'albedo' must not vary spatially"),
]


@pytest.mark.slow
def test_horizon_sun_and_sky_have_negative_channels_as_in_mitsuba():
    """With the sun at the horizon its reddened light, and the sky beside it, lie outside
    Rec.709's gamut: negative blue (and green) in Mitsuba's RGB sunsky as in pbr, with a
    positive luminance (tests/test_emitter_properties.py allows those negative weights)."""
    params = {"type": "sunsky", "sun_direction": [1.0, 0.0, 1e-3]}
    pe, me = pbr_sunsky(params), MitsubaSunsky(params)
    d = np.array([[1.0, 0.0, 1e-3], [-0.284423292, -0.95869875, 2.61218636e-4]])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    got, ref = arr(pe.eval(miss(d))).T, me.eval(d)
    assert_close("eval", got, ref, 1e-4, 1e-4 * np.abs(ref).max(axis=1, keepdims=True))   # (cancellation)
    assert (ref[:, 2] < 0).all() and (got[:, 2] < 0).all(), (got, ref)
    assert (ref @ [0.212671, 0.715160, 0.072169] > 0).all(), ref


@pytest.mark.slow
def test_apertures_whose_cone_is_empty_in_float32_are_refused():
    """Below ~0.028° cos(α/2) rounds to 1 in float32: Mitsuba's sun is inf there; pbr
    refuses the aperture and takes 0.03° as Mitsuba does."""
    for aperture in (0.01, 0.027):
        with pytest.raises(SceneError, match=rf"sun aperture angle {aperture} is too small"):
            pbr_sunsky({"type": "sunsky", "sun_direction": [0.0, 0.0, 1.0], "sun_aperture": aperture})
    zenith = np.array([[0.0, 0.0, 1.0]])
    assert np.isinf(MitsubaSunsky({"type": "sunsky", "sun_direction": [0.0, 0.0, 1.0],
                                   "sun_aperture": 0.01}).eval(zenith)).all()
    params = {"type": "sunsky", "sun_direction": [0.0, 0.0, 1.0], "sun_aperture": 0.03}
    assert_close("eval", arr(pbr_sunsky(params).eval(miss(zenith))).T, MitsubaSunsky(params).eval(zenith), 1e-4)


@pytest.mark.parametrize("extra,message", BAD, ids=[m.split(",")[0][:40] for _, m in BAD])
def test_sunsky_bad_input(extra, message):
    with pytest.raises(SceneError, match=message) as e:
        pbr.load_dict({"type": "scene", "light": {"type": "sunsky", **extra}})
    assert "light" in str(e.value)        # the element


def test_sunsky_bad_input_names_the_file(tmp_path):
    path = tmp_path / "scene.xml"
    path.write_text('<scene version="3.0.0">\n  <emitter type="sunsky">\n'
                    '    <float name="turbidity" value="12"/>\n  </emitter>\n</scene>\n')
    with pytest.raises(SceneError, match=r"scene.xml:3.*'turbidity' must be <= 10.0, got 12"):
        pbr.load_file(str(path))


def test_mitsuba_refuses_what_pbr_refuses_and_accepts_bad_dates():
    """Where Mitsuba refuses (range checks), pbr refuses; Mitsuba computes a sun for month 13,
    which pbr refuses (a documented difference)."""
    with scalar_mitsuba():
        for extra in ({"turbidity": 0.5}, {"albedo": 1.5}, {"sun_scale": -1.0}, {"sun_aperture": 0.0},
                      {"albedo": {"type": "checkerboard"}},
                      {"sun_direction": [0.0, 0.0, 1.0], "hour": 12.0}):
            with pytest.raises(RuntimeError):
                mi.load_dict({"type": "sunsky", **extra})
        mi.load_dict({"type": "sunsky", "month": 13})
