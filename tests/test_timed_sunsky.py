"""pbr's timed_sunsky against Mitsuba 3.9.1's (in llvm_ad_rgb: see MitsubaTimed): eval,
pdf_direction and sample_direction for random directions and reference points, at one time
for every query and at a time per query (the sun placed by each time's day and hour, the
per-elevation tables read as linear textures), the χ² test of its sampling, and the sensor's
shutter: an instant is the time of queries without one, an interval gives each camera ray a
time (a render over it against Mitsuba's)."""
from __future__ import annotations

import math

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.chi2 import ChiSquareTest, SphericalDomain
from pbr.errors import SceneError
from pbr.interaction import DirectionSample
from emitter_queries import direction_sample, interaction, miss
from test_sunsky import (ROTATION, SPHERE, arr, assert_close, near_sun_directions, pdf_func, reference_points,
                         rim_distance, rtol, sample_func, transform, unit_directions)

# (case parameters, times): each time in its case's [shutter_open, shutter_close)
CASES = {
    "default": ({}, [0.0, 0.37, 0.8141]),
    "hazy_rotated_complex": ({"turbidity": 7.3, "albedo": {"type": "rgb", "value": [0.1, 0.5, 0.9]},
                              "complex_sun": True, "to_world": transform(ROTATION)}, [0.52, 0.1]),
    "cape_town_window": ({"latitude": -33.9, "longitude": 18.4, "timezone": 2.0, "window_start_time": 9.5,
                          "window_end_time": 15.0, "start_year": 2024, "start_month": 3, "start_day": 20,
                          "end_month": 9, "end_day": 22, "shutter_open": 2.0, "shutter_close": 5.0,
                          "sun_scale": 0.5, "sky_scale": 2.0}, [3.1, 4.99]),
    "wide_sun_sky_only": ({"sun_aperture": 5.0, "sky_scale": 0.0, "turbidity": 1.0, "albedo": 1.0}, [0.45]),
}
TIMED = [(c, t) for c, (_, ts) in CASES.items() for t in ts]
N_LANES = 4000


class MitsubaTimed:
    """Mitsuba's timed_sunsky in a scene with SPHERE, queried at ``time`` in llvm_ad_rgb (its
    scalar_rgb timed_sunsky returns one radiance for every direction; its llvm_ad_rgb one
    agrees with its sunsky at the same date and hour)."""

    def __init__(self, params, time):
        self.time = np.asarray(time, np.float32)
        p = dict(params)
        if "to_world" in p:
            p["to_world"] = mi.ScalarTransform4f(p["to_world"])
        mi.set_variant("llvm_ad_rgb")
        self.scene = mi.load_dict({"type": "scene", "light": p, "ball": SPHERE})
        self.emitter = self.scene.emitters()[0]

    def _times(self, n):
        """The time of each of n queries: one for all, or one per query."""
        return mi.Float(np.broadcast_to(self.time, (n,)).copy())

    def _it(self, p):
        it = dr.zeros(mi.Interaction3f, len(p))
        it.p, it.time = mi.Point3f(p.T), self._times(len(p))
        return it

    def eval(self, d):
        si = dr.zeros(mi.SurfaceInteraction3f, len(d))
        si.wi, si.time = mi.Vector3f(-d.T), self._times(len(d))
        return np.array(self.emitter.eval(si)).T

    def pdf_direction(self, p, d):
        ds = dr.zeros(mi.DirectionSample3f, len(d))
        ds.d, ds.time = mi.Vector3f(d.T), self._times(len(d))
        return np.array(self.emitter.pdf_direction(self._it(p), ds))

    def sample_direction(self, p, u):
        ds, w = self.emitter.sample_direction(self._it(p), mi.Point2f(u.T))
        return np.array(ds.d).T, np.array(ds.pdf), np.array(w).T


def pair(case, time):
    params = {"type": "timed_sunsky", **CASES[case][0]}
    pe = pbr.load_dict({"type": "scene", "light": params, "ball": SPHERE}).emitters[0]
    pe.at_time(time)
    return pe, MitsubaTimed(params, time)


def directions(pe):
    d = np.concatenate([unit_directions(), near_sun_directions(pe, 1000)])
    return d[np.abs(rim_distance(pe, d)) > 1e-6]


@pytest.mark.parametrize("case, time", TIMED)
def test_timed_sunsky_eval_matches_mitsuba(case, time):
    pe, me = pair(case, time)
    assert pe.sun_theta < 0.5 * math.pi, "the cases have the sun up"
    d = directions(pe)
    got, ref = arr(pe.eval(miss(d))).T, me.eval(d)
    assert_close("eval", got, ref, rtol(pe, d, 2e-5), 1e-7)
    if pe.sun_scale > 0:
        inside = rim_distance(pe, d) > 0
        assert inside.sum() > 300 and np.median(ref[inside].sum(1)) > 10 * np.median(ref[~inside].sum(1))


@pytest.mark.parametrize("case, time", TIMED)
def test_timed_sunsky_pdf_direction_matches_mitsuba(case, time):
    pe, me = pair(case, time)
    d = directions(pe)
    p, _ = reference_points(n=len(d))
    assert_close("pdf_direction", pe.pdf_direction(interaction(p), direction_sample(d)),
                 me.pdf_direction(p, d), 2e-5)


@pytest.mark.parametrize("case, time", TIMED)
def test_timed_sunsky_sample_direction_matches_mitsuba(case, time):
    pe, me = pair(case, time)
    p, u = reference_points()
    ds, w = pe.sample_direction(interaction(p), jt.Array2f(*u.T))
    md, mpdf, mw = me.sample_direction(p, u)
    keep = np.abs(rim_distance(pe, md)) > 1e-6
    assert_close("ds.d", arr(ds.d).T, md, 0.0, 1e-4)
    assert_close("ds.pdf", arr(ds.pdf)[keep], mpdf[keep], 1e-4)
    assert_close("weight", arr(w).T[keep], mw[keep], rtol(pe, md, 1e-4)[keep], 1e-6)


# --------------------------------------------------------------- a time per query

def lane_times(case, n, seed=3):
    """n times spread over the case's [shutter_open, shutter_close), the first at shutter_open
    (over a year of 7:00-19:00 windows the sun is down for some: those query black)."""
    params = CASES[case][0]
    t0, t1 = params.get("shutter_open", 0.0), params.get("shutter_close", 1.0)
    t = t0 + (t1 - t0) * np.random.default_rng(seed).random(n)
    t[0] = t0
    return t.astype(np.float32)


def lane_suns(pe, times):
    """World directions (n, 3) of pbr's sun at each time."""
    sun = pe._lane_state(jt.Float(times))
    theta, phi = arr(sun.theta), arr(sun.phi)
    local = np.stack([np.cos(phi) * np.sin(theta), np.sin(phi) * np.sin(theta), np.cos(theta)], 1)
    return local @ np.asarray(pe.to_world).T, theta


def lane_directions(pe, suns, seed=11):
    """Per lane: a random direction, or (odd lanes) one within 1.5 α of that lane's sun; the
    lanes on a sun cone's rim (within 1e-6 of its cosine) left out as in the tests above."""
    n = len(suns)
    rng = np.random.default_rng(seed)
    d = unit_directions(n, seed)
    r = 1.5 * pe.half_aperture * np.sqrt(rng.random(n))
    phi = 2 * np.pi * rng.random(n)
    a = np.where(np.abs(suns[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    t1 = np.cross(suns, a)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(suns, t1)
    near = np.cos(r)[:, None] * suns + (np.sin(r) * np.cos(phi))[:, None] * t1 + (np.sin(r) * np.sin(phi))[:, None] * t2
    d[1::2] = near[1::2]
    keep = np.abs(np.sum(d * suns, 1) - pe.cos_cutoff) > 1e-6
    return d.astype(np.float32), keep


def lane_pair(case, n=N_LANES):
    params = {"type": "timed_sunsky", **CASES[case][0]}
    pe = pbr.load_dict({"type": "scene", "light": params, "ball": SPHERE}).emitters[0]
    times = lane_times(case, n)
    return pe, MitsubaTimed(params, times), times


def lane_rtol(pe, d, suns, base):
    """rtol() with each lane's own sun (complex_sun's limb darkening on the disk)."""
    tol = np.full(len(d), base)
    if pe.complex_sun:
        gamma = np.arccos(np.clip(np.sum(d.astype(np.float64) * suns, 1), -1, 1))
        r2 = (np.sin(gamma) / math.sin(pe.half_aperture)) ** 2
        disk = r2 < 1
        tol[disk] += 1e-4 * r2[disk] / np.maximum(1 - r2[disk], 1e-3)
    return tol[:, None]


@pytest.mark.parametrize("case", CASES)
def test_timed_sunsky_eval_per_query_time_matches_mitsuba(case):
    pe, me, times = lane_pair(case)
    suns, theta = lane_suns(pe, times)
    d, keep = lane_directions(pe, suns)
    got, ref = arr(pe.eval(miss(d, times))).T, me.eval(d)
    # with the sun near the horizon its blue channel is a difference of terms 5e4 times
    # larger (its red): rounding there is a float32 ulp of the lane's largest channel
    atol = 1e-7 + 1e-7 * np.abs(ref).max(1, keepdims=True)
    assert_close("eval", got[keep], ref[keep], lane_rtol(pe, d, suns, 2e-5)[keep], atol[keep])
    up = theta < 0.5 * math.pi
    if case == "default":       # Tokyo, 7:00-19:00 over a year: the sun is down at some times
        assert 0.2 < up.mean() < 0.95
    assert not np.any(ref[~up])
    if pe.sky_scale > 0:
        above = (d @ np.asarray(pe.to_world))[:, 2] > 0.1      # local z
        assert np.all(np.abs(ref[up & above]).sum(1) > 0)


@pytest.mark.parametrize("case", CASES)
def test_timed_sunsky_pdf_direction_per_query_time_matches_mitsuba(case):
    pe, me, times = lane_pair(case)
    suns, _ = lane_suns(pe, times)
    d, keep = lane_directions(pe, suns)
    p, _ = reference_points(n=len(d))
    got = arr(pe.pdf_direction(interaction(p, times), direction_sample(d)))
    assert_close("pdf_direction", got[keep], me.pdf_direction(p, d)[keep], 2e-5)


@pytest.mark.parametrize("case", CASES)
def test_timed_sunsky_sample_direction_per_query_time_matches_mitsuba(case):
    pe, me, times = lane_pair(case)
    suns, _ = lane_suns(pe, times)
    p, u = reference_points(n=len(times))
    ds, w = pe.sample_direction(interaction(p, times), jt.Array2f(*u.T))
    md, mpdf, mw = me.sample_direction(p, u)
    keep = np.abs(np.sum(md * suns, 1) - pe.cos_cutoff) > 1e-6
    assert_close("ds.d", arr(ds.d).T, md, 0.0, 1e-4)
    assert_close("ds.pdf", arr(ds.pdf)[keep], mpdf[keep], 1e-4)
    assert_close("weight", arr(w).T[keep], mw[keep], lane_rtol(pe, md, suns, 1e-4)[keep], 1e-6)
    assert np.count_nonzero(mpdf) > 0.2 * len(mpdf)


def test_times_differ():
    """Power: the same direction at two times of one case has different radiance (the sun
    moved), so the value tests above see the time."""
    pe, _ = pair("default", 0.37)
    d = unit_directions(200)
    a = arr(pe.eval(miss(d)))
    pe.at_time(0.8141)
    assert np.abs(arr(pe.eval(miss(d))) - a).max() > 0.1 * np.abs(a).max()


def test_sun_below_the_horizon_is_black():
    params = {"type": "timed_sunsky", "window_start_time": 21.0, "window_end_time": 22.0}
    with pytest.warns(UserWarning, match="below the horizon"):
        pe = pbr.load_dict({"type": "scene", "light": params, "ball": SPHERE}).emitters[0]
    me = MitsubaTimed(params, 0.0)
    d = unit_directions(200)
    assert not np.any(arr(pe.eval(miss(d)))) and not np.any(me.eval(d))
    p, u = reference_points(n=200)
    ds, w = pe.sample_direction(interaction(p), jt.Array2f(*u.T))
    assert not np.any(arr(ds.pdf)) and not np.any(arr(w))


CHI2_CASES = [("default", 0.37), ("cape_town_window", 3.1)]


@pytest.mark.parametrize("case, time", CHI2_CASES)
def test_timed_sunsky_chi2(case, time):
    """The sun widened to 20° (the real one is below the grid's resolution; the same code)."""
    params = {"type": "timed_sunsky", **CASES[case][0], "sun_aperture": 20.0}
    pe = pbr.load_dict({"type": "scene", "light": params, "ball": SPHERE}).emitters[0]
    pe.at_time(time)
    test = ChiSquareTest(SphericalDomain(), sample_func(pe), pdf_func(pe), sample_count=500_000, res=64,
                         defective=True)
    assert test.run(test_count=len(CHI2_CASES)), "\n".join(test.messages)
    assert test.missing < 10


def test_timed_sunsky_chi2_with_a_time_per_sample():
    """Samples at a time per lane, one of K times (lane i at times[i mod K]), in one kernel:
    their density is the average of the K times' pdf_direction, (1/K) Σ p_k (0 for the
    times with the sun down, whose samples fail: defective). The sun widened to 20°."""
    params = {"type": "timed_sunsky", **CASES["default"][0], "sun_aperture": 20.0}
    pe = pbr.load_dict({"type": "scene", "light": params, "ball": SPHERE}).emitters[0]
    times = np.float32([0.0301, 0.11, 0.3, 0.37, 0.5, 0.64, 0.8141, 0.97])     # 0.0301: 11 Jan, 18:53
    assert sum(pe._lane_state(jt.Float(times)).theta.numpy() > 0.5 * math.pi) == 1

    def sample(u):
        n = dr.width(u)
        lane_times = jt.Float(times[np.arange(n) % len(times)])
        ds, _ = pe.sample_direction(interaction(np.zeros((n, 3), np.float32), lane_times.numpy()), u)
        return dr.select(ds.pdf > 0, ds.d, jt.Array3f(0.0))

    def pdf(v):
        n = dr.width(v)
        total = dr.zeros(jt.Float, n)
        for t in times:
            it = interaction(np.zeros((n, 3), np.float32), np.full(n, t, np.float32))
            total += pe.pdf_direction(it, DirectionSample(dr.zeros(jt.Array3f, n), dr.zeros(jt.Array3f, n), v,
                                                          dr.ones(jt.Float, n), dr.zeros(jt.Float, n),
                                                          dr.zeros(jt.Bool, n), dr.zeros(jt.UInt32, n)))
        return total / len(times)

    test = ChiSquareTest(SphericalDomain(), sample, pdf, sample_count=500_000, res=64, defective=True)
    assert test.run(), "\n".join(test.messages)
    assert test.missing >= 500_000 // len(times)     # every lane of the sun-down time fails


def scene_with_sensor(shutter_open, shutter_close, light=None):
    return {"type": "scene", "light": light or {"type": "timed_sunsky"}, "ball": SPHERE,
            "sensor": {"type": "perspective", "shutter_open": shutter_open, "shutter_close": shutter_close,
                       "film": {"type": "hdrfilm", "width": 4, "height": 4}}}


def test_the_render_sees_the_sensors_shutter_open():
    pe = pbr.load_dict(scene_with_sensor(0.37, 0.37)).emitters[0]
    ref, _ = pair("default", 0.37)
    assert pe.time == 0.37 and (pe.sun_theta, pe.sun_phi) == (ref.sun_theta, ref.sun_phi)


CAMERA = [[-1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, -1.0, 5.0], [0, 0, 0, 1.0]]   # at z = 5, looking down


def plane_scene(shutter_open, shutter_close, spp, fog=False, tf=np.asarray):
    """An unoccluded diffuse plane (z = 0, facing the sky's zenith) filling an 8×8
    orthographic view under timed_sunsky; with ``fog``, under a homogeneous slab (z in
    [0, 0.5], null boundary) and volpath. Every pixel sees the same distribution of paths
    (the plane and slab are 40 wide, the view 2), so the pixels' spread gives the image
    mean's standard error."""
    scene = {"type": "scene", "integrator": {"type": "path", "max_depth": 2},
             "light": {"type": "timed_sunsky", "window_start_time": 6.0, "window_end_time": 18.0},
             "plane": {"type": "rectangle", "to_world": tf(transform([[40.0, 0, 0], [0, 40.0, 0], [0, 0, 1.0]])),
                       "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.5, 0.5, 0.5]}}},
             "sensor": {"type": "orthographic", "shutter_open": shutter_open, "shutter_close": shutter_close,
                        "to_world": tf(CAMERA), "sampler": {"type": "independent", "sample_count": spp},
                        "film": {"type": "hdrfilm", "width": 8, "height": 8, "rfilter": {"type": "box"}}}}
    if fog:
        scene["integrator"] = {"type": "volpath", "max_depth": 4}
        slab = np.diag([40.0, 40.0, 0.25, 1.0])
        slab[2, 3] = 0.25
        scene["fog"] = {"type": "cube", "to_world": tf(slab), "bsdf": {"type": "null"},
                        "interior": {"type": "homogeneous", "sigma_t": 1.0, "albedo": 0.8}}
    return scene


def mean_and_error(image):
    px = arr(image).reshape(-1, 3)
    return px.mean(0), px.std(0, ddof=1) / math.sqrt(len(px))


@pytest.mark.parametrize("fog", [False, True], ids=["path", "volpath_fog"])
def test_a_render_over_the_shutter_interval_matches_mitsuba(fog):
    """The sensor's shutter open over the emitter's [0, 1]: each camera ray at its own time,
    kept along its path (through the fog's collisions, with volpath), so the image averages
    the year's 6:00-18:00 sun and sky (Mitsuba's render, in evaluated mode: its symbolic
    timed_sunsky render fails), and not the instant's."""
    spp = 256
    pbr_mean, pbr_err = mean_and_error(pbr.render(pbr.load_dict(plane_scene(0.0, 1.0, spp, fog)), seed=3))
    scene = plane_scene(0.0, 1.0, spp, fog, lambda m: mi.ScalarTransform4f(np.asarray(m)))
    mi_mean, mi_err = mean_and_error(mitsuba_render_evaluated(scene, 5))
    err = np.sqrt(pbr_err ** 2 + mi_err ** 2)
    assert np.all(np.abs(pbr_mean - mi_mean) < 3 * err), (pbr_mean, mi_mean, err)
    # power: the instant 0.47 (21 June, 12:36) is twice as bright as the year's average
    instant, _ = mean_and_error(pbr.render(pbr.load_dict(plane_scene(0.47, 0.47, 16, fog)), seed=3))
    assert np.all(instant - mi_mean > 10 * err), (instant, mi_mean, err)


def test_methods_without_a_time_are_refused_under_a_shutter_interval():
    pe = pbr.load_dict(plane_scene(0.0, 1.0, 4)).emitters[0]
    with pytest.raises(SceneError, match="query without a time"):
        pe.eval(miss(unit_directions(8)))


def test_a_sensor_shutter_unlike_the_emitters_warns():
    with pytest.warns(UserWarning, match="shutter is open from 0.0 to 2.0"):
        pbr.load_dict(scene_with_sensor(0.0, 2.0))


@pytest.mark.parametrize("extra, message", [
    ({"shutter_open": 1.0, "shutter_close": 1.0}, "must be less than shutter_close"),
    ({"window_start_time": 12.0, "window_end_time": 8.0}, "after window_end_time"),
    ({"window_end_time": 25.0}, "window_end_time"),
    ({"start_year": 2026, "end_year": 2025}, "after the end date"),
    ({"turbidity": 11.0}, "turbidity"),
])
def test_bad_input(extra, message):
    with pytest.raises(SceneError, match=message):
        pbr.load_dict({"type": "timed_sunsky", **extra})


def test_the_tables_are_timed_sunskys():
    """Power: sunsky at the same instant (the same sun) has exact-elevation tables, not the
    textures' (read half a texel apart): its pdf is off Mitsuba's timed_sunsky by far more
    than the tolerance above, so the value tests see which tables are used."""
    pe, me = pair("default", 0.37)
    t = pe.date_time(0.37)
    sunsky = pbr.load_dict({"type": "scene", "ball": SPHERE, "light": {
        "type": "sunsky", "year": 2025, "month": 5, "day": t.day - 120, "hour": t.hour}}).emitters[0]
    assert (sunsky.sun_theta, sunsky.sun_phi) == (pe.sun_theta, pe.sun_phi)      # 136th day: 16 May
    d = directions(pe)
    p, _ = reference_points(n=len(d))
    ref = me.pdf_direction(p, d)
    other = arr(sunsky.pdf_direction(interaction(p), direction_sample(d)))
    up = ref > 0
    assert np.max(np.abs(other[up] - ref[up]) / ref[up]) > 50 * 2e-5


@pytest.mark.slow
def test_the_year_reference_rejects_the_instant():
    """Power of reference_scenes/emitter_timed_sunsky_year (Mitsuba's average over a year,
    which pbr's render passes in tests/test_reference_scenes.py): the same scene at the
    instant 0.37 (emitter_timed_sunsky) fails its Z-test."""
    from pbr.compare import compare
    from pbr.reference import REFERENCE_SCENES
    from test_reference_scenes import render_with_variance
    scene = pbr.load_file(str(REFERENCE_SCENES / "emitter_timed_sunsky" / "scene.xml"))
    r = render_with_variance(scene, 64, seed=7)
    assert not compare(r.mean, r.spp, REFERENCE_SCENES / "emitter_timed_sunsky_year", image_var=r.var).passed


def mitsuba_render_evaluated(scene, seed):
    """Mitsuba's render of the dict ``scene`` in llvm_ad_rgb with evaluated loops and calls
    (its symbolic timed_sunsky render fails)."""
    mi.set_variant("llvm_ad_rgb")
    flags = (dr.JitFlag.SymbolicLoops, dr.JitFlag.SymbolicCalls)
    old = [dr.flag(f) for f in flags]
    try:
        for f in flags:
            dr.set_flag(f, False)
        return mi.render(mi.load_dict(scene), seed=seed)
    finally:
        for f, v in zip(flags, old):
            dr.set_flag(f, v)


def test_the_light_tracer_over_the_shutter_interval_matches_mitsubas():
    """ptracer: each light path at a time in the shutter (drawn before its emitter, and for
    the emitters seen directly, as Mitsuba's), its rays from timed_sunsky's sample_ray at that
    time. A 2×2 plane filling a perspective view (so the sky's rays, from the scene's
    bounding disk, mostly reach it), direct light only."""
    def scene(tf=np.asarray):
        sc = plane_scene(0.0, 1.0, 1024, tf=tf)
        sc["plane"]["to_world"] = tf(np.eye(4))
        sc["sensor"].update(type="perspective", fov=20)
        sc["integrator"] = {"type": "ptracer", "max_depth": 2}
        return sc
    pbr_mean, pbr_err = mean_and_error(pbr.render(pbr.load_dict(scene()), seed=3))
    mi_mean, mi_err = mean_and_error(mitsuba_render_evaluated(scene(lambda m: mi.ScalarTransform4f(np.asarray(m))), 5))
    err = np.sqrt(pbr_err ** 2 + mi_err ** 2)
    assert np.all(np.abs(pbr_mean - mi_mean) < 3 * err), (pbr_mean, mi_mean, err)
    assert np.all(err < 0.02 * mi_mean)
