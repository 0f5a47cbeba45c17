"""volpath and volpathmis against closed forms: Beer–Lambert transmittance, the white furnace,
single scattering in a slab, constvolume heterogeneous = homogeneous; volpath on surfaces
against path's Mitsuba references; media attached to the scene, and a medium without a
boundary refused.

Estimates are means of independent samples (one ray per lane); each is checked within
three standard errors of the closed form, the standard error from the samples' spread.
"""
import math

import drjit as dr
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.errors import SceneError
from pbr.ray import Ray
from pbr.samplers.independent import IndependentSampler
from pbr.core.transform import Transform

INTEGRATORS = ["volpath", "volpathmis"]


def radiance_samples(scene, o, d, n=1 << 18, seed=0, integrator=None):
    """(n, 3) numpy array: n independent estimates of the radiance along the ray (o, d)."""
    rng = IndependentSampler.rng(n, seed, 0)
    o, d = (jt.Array3f(*(float(c) for c in v)) for v in (o, d))
    ray = Ray(dr.zeros(jt.Array3f, n) + o, dr.zeros(jt.Array3f, n) + d,
              dr.full(jt.Float, dr.largest(jt.Float), n))
    L, _ = (integrator or scene.integrator).sample(scene, rng, ray, True)
    dr.eval(L)
    return np.stack([np.asarray(L[i], dtype=np.float64) for i in range(3)], axis=1)


def within_3_se(samples, expected):
    mean = samples.mean(0)
    se = samples.std(0, ddof=1) / math.sqrt(len(samples))
    ok = np.abs(mean - expected) <= 3 * se + 1e-7 * np.abs(expected)
    return bool(np.all(ok)), mean, se


def mitsuba_radiance(objects, integrator, o, d, pixels=256, spp=512, seed=0):
    """Mitsuba's estimates of the radiance along (o, d): a radiancemeter whose film has
    ``pixels`` pixels, each the mean of ``spp`` samples of that ray -> (pixels, 3) array
    of independent readings (their spread gives the standard error)."""
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    meter = {"type": "radiancemeter", "origin": [float(c) for c in o], "direction": [float(c) for c in d],
             "film": {"type": "hdrfilm", "width": pixels, "height": 1, "rfilter": {"type": "box"}}}
    scene = mi.load_dict({"type": "scene", "integrator": dict(integrator), "sensor": meter, **objects})
    return np.asarray(mi.render(scene, spp=spp, seed=seed), np.float64)[0, :, :3]


def agree_within_3_se(a, b):
    """Means of two sets of independent estimates agree within 3 standard errors of their difference."""
    se = np.sqrt(a.var(0, ddof=1) / len(a) + b.var(0, ddof=1) / len(b))
    return bool(np.all(np.abs(a.mean(0) - b.mean(0)) <= 3 * se)), a.mean(0), b.mean(0), se


def slab(medium, thickness=1.0, z0=2.0, bsdf=None):
    """A null-bounded slab z0 <= z <= z0 + thickness, 20 wide, holding ``medium``."""
    return {"type": "cube", "bsdf": bsdf or {"type": "null"}, "interior": medium,
            "to_world": Transform.translate([0, 0, z0 + thickness / 2]) @ Transform.scale([10, 10, thickness / 2])}


def scene_of(integrator, *objects, max_depth=-1, rr_depth=5, **extra):
    d = {"type": "scene", "integrator": {"type": integrator, "max_depth": max_depth, "rr_depth": rr_depth}}
    for i, o in enumerate(objects):
        d[f"obj{i}"] = o
    d.update(extra)
    return pbr.load_dict(d)


ENV = {"type": "constant", "radiance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}}


# --------------------------------------------------------------------------- Beer–Lambert
@pytest.mark.slow
@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("tau", [0.01, 0.1, 0.5, 1.0, 2.0, 5.0, 10.0])
def test_beer_lambert_slab(integrator, tau):
    """A purely absorbing slab of optical depth τ in front of a unit environment: L = exp(-τ)."""
    scene = scene_of(integrator, ENV, slab({"type": "homogeneous", "sigma_t": tau, "albedo": 0.0}))
    n = 1 << 20 if tau >= 5 else 1 << 18
    x = radiance_samples(scene, (0, 0, 0), (0, 0, 1), n=n, seed=int(tau * 100))
    ok, mean, se = within_3_se(x, math.exp(-tau))
    assert ok, (mean, math.exp(-tau), se)
    assert np.all(se > 0) or tau < 0.05     # the estimator is not a constant (it samples collisions)


@pytest.mark.slow
@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_beer_lambert_spectral(integrator):
    """σt = (0.2, 1, 3): one channel's majorant is sampled, all three get exp(-τ_c)."""
    tau = np.array([0.2, 1.0, 3.0])
    medium = {"type": "homogeneous", "sigma_t": {"type": "rgb", "value": tau.tolist()}, "albedo": 0.0}
    scene = scene_of(integrator, ENV, slab(medium))
    x = radiance_samples(scene, (0, 0, 0), (0, 0, 1), n=1 << 19, seed=3)
    ok, mean, se = within_3_se(x, np.exp(-tau))
    assert ok, (mean, np.exp(-tau), se)


@pytest.mark.slow
@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_beer_lambert_heterogeneous_constvolume(integrator):
    """A heterogeneous medium of constant density (constvolume σt over the slab's box) is
    sampled by delta tracking against its majorant: still exp(-τ)."""
    tau = 1.5
    box = Transform.translate([-10, -10, 2.0]) @ Transform.scale([20, 20, 1.0])
    medium = {"type": "heterogeneous", "albedo": 0.0,
              "sigma_t": {"type": "constvolume", "value": tau, "to_world": box}}
    scene = scene_of(integrator, ENV, slab(medium))
    x = radiance_samples(scene, (0, 0, 0), (0, 0, 1), seed=5)
    ok, mean, se = within_3_se(x, math.exp(-tau))
    assert ok, (mean, math.exp(-tau), se)


def test_beer_lambert_power():
    """The 3-σ check rejects a transmittance 2 % off (so the tests above can fail)."""
    scene = scene_of("volpath", ENV, slab({"type": "homogeneous", "sigma_t": 1.0, "albedo": 0.0}))
    x = radiance_samples(scene, (0, 0, 0), (0, 0, 1), n=1 << 18, seed=1)
    assert within_3_se(x, math.exp(-1.0))[0]
    assert not within_3_se(x, 1.02 * math.exp(-1.0))[0]


# ------------------------------------------------------------------------- white furnace
def cloud_volume(tmp_path):
    from pbr.io.vol import write_vol
    from pbr.volumes.procedural import cloud
    path = tmp_path / "cloud.vol"
    write_vol(path, cloud((16, 16, 16), seed=1), (-1, -1, -1), (1, 1, 1))
    return str(path)


FURNACE_MEDIA = {
    "isotropic": lambda tmp: {"type": "homogeneous", "sigma_t": 2.0, "albedo": 1.0},
    "hg": lambda tmp: {"type": "homogeneous", "sigma_t": 3.0, "albedo": 1.0,
                       "phase": {"type": "hg", "g": 0.7}},
    "grid": lambda tmp: {"type": "heterogeneous", "albedo": 1.0, "scale": 6.0,
                         "sigma_t": {"type": "gridvolume", "filename": cloud_volume(tmp)}},
}


@pytest.mark.slow
@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("medium", sorted(FURNACE_MEDIA))
def test_white_furnace(integrator, medium, tmp_path):
    """An albedo-1 medium in a uniform environment Le neither adds nor removes light: L = Le
    along every ray (through the medium or not), whatever its density and phase function.

    volpathmis runs without Russian roulette here (rr_depth 1000; the paths end by leaving
    the ball): like Mitsuba 3.9.1's, it divides the unidirectional ratio p_over_f by the
    survival probability q but not the emitter-sampling one, so its MIS weights no longer
    sum to one once roulette starts: in this furnace Mitsuba's volpathmis gives 0.9955 Le
    (rr_depth 5, 6 × 2^18 samples, standard error 0.0004) and pbr's the same."""
    Le = np.array([0.5, 1.0, 2.0])
    env = {"type": "constant", "radiance": {"type": "rgb", "value": Le.tolist()}}
    ball = {"type": "sphere", "radius": 1.0, "center": [0, 0, 0], "bsdf": {"type": "null"},
            "interior": FURNACE_MEDIA[medium](tmp_path)}
    scene = scene_of(integrator, env, ball, rr_depth=1000 if integrator == "volpathmis" else 5)
    for k, d in enumerate([(0, 0, 1), (0.3, 0.1, 1)]):
        d = np.array(d) / np.linalg.norm(d)
        x = radiance_samples(scene, (0, 0, -3), d, n=1 << 17, seed=10 + k)
        ok, mean, se = within_3_se(x, Le)
        assert ok, (d, mean, Le, se)
        assert np.all(np.abs(mean / Le - 1) < 0.02)


# ---------------------------------------------------------------------- single scattering
@pytest.mark.slow
@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("g", [0.0, 0.3])
def test_single_scattering_slab(integrator, g):
    """A slab 0 <= z <= h (σt, albedo a, HG g) lit by a directional light of irradiance E
    travelling along +z; a ray from below looking along +z sees, with max_depth 2 (one
    scattering event), L = a σt E p(π) (1 - exp(-2 σt h)) / (2 σt), with the HG value in
    the backward direction p(π) = (1 - g²) / (4π (1 + g)³)."""
    sigma_t, albedo, h, E = 1.5, 0.8, 0.4, 2.0
    medium = {"type": "homogeneous", "sigma_t": sigma_t, "albedo": albedo, "phase": {"type": "hg", "g": g}}
    light = {"type": "directional", "direction": [0, 0, 1], "irradiance": E}
    scene = scene_of(integrator, light, slab(medium, thickness=h, z0=1.0), max_depth=2)
    x = radiance_samples(scene, (0, 0, 0), (0, 0, 1), n=1 << 19, seed=7)
    p = (1 - g * g) / (4 * math.pi * (1 + g) ** 3)
    expected = albedo * sigma_t * E * p * (1 - math.exp(-2 * sigma_t * h)) / (2 * sigma_t)
    ok, mean, se = within_3_se(x, expected)
    assert ok, (mean, expected, se)


# ----------------------------------------------------- constvolume heterogeneous = homogeneous
@pytest.mark.slow
@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_constvolume_heterogeneous_equals_homogeneous(integrator):
    """A scattering ball lit by a point light and an environment: the heterogeneous medium with
    constvolume σt = 2 (its box enclosing the ball) and the homogeneous σt = 2 agree within
    three standard errors of their difference, in every channel."""
    box = Transform.translate([-1, -1, -1]) @ Transform.scale(2)
    common = {"albedo": {"type": "rgb", "value": [0.9, 0.7, 0.5]}, "phase": {"type": "hg", "g": 0.4}}
    media = {"homogeneous": {"type": "homogeneous", "sigma_t": 2.0, **common},
             "heterogeneous": {"type": "heterogeneous", **common,
                               "sigma_t": {"type": "constvolume", "value": 2.0, "to_world": box}}}
    out = {}
    for k, m in media.items():
        ball = {"type": "sphere", "radius": 1.0, "bsdf": {"type": "null"}, "interior": m}
        light = {"type": "point", "position": [2, 2, -2], "intensity": 5.0}
        scene = scene_of(integrator, ENV, light, ball)
        out[k] = radiance_samples(scene, (0, 0, -3), (0.1, 0.05, 1) / np.linalg.norm([0.1, 0.05, 1]),
                                  n=1 << 18, seed=11 if k == "homogeneous" else 12)
    a, b = out["homogeneous"], out["heterogeneous"]
    se = np.sqrt(a.var(0, ddof=1) / len(a) + b.var(0, ddof=1) / len(b))
    assert np.all(np.abs(a.mean(0) - b.mean(0)) <= 3 * se), (a.mean(0), b.mean(0), se)
    assert np.all(a.mean(0) > 0.05)


# ---------------------------------------------------------------- volpath on surfaces = path
SURFACE_SCENES = ["sphere_small_light", "bsdf_dielectric", "emitter_spot", "twosided"]


@pytest.mark.slow
@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("name", SURFACE_SCENES)
def test_surface_scene_matches_path_reference(integrator, name):
    """On a scene without media, volpath/volpathmis with path's max_depth pass the Z-test and
    the block-mean test against the Mitsuba reference rendered with path. volpath is path
    on surfaces, estimator for estimator, so the Z-test takes the reference's variance, as
    for path; volpathmis weighs emission by the balance heuristic (path: the power
    heuristic), so its per-pixel test takes the larger of the two per-sample variances:
    pbr's own (64 samples miss rare caustic paths, so alone it is too small there) and the
    reference's (path's)."""
    from pbr.reference import REFERENCE_SCENES
    from pbr.integrators.base import UNBOUNDED
    from test_reference_scenes import check, render_with_variance, spp_for
    scene = pbr.load_file(str(REFERENCE_SCENES / name / "scene.xml"))
    path = scene.integrator
    assert type(path).__name__ == "PathIntegrator"
    integ = pbr.load_dict({"type": integrator, "rr_depth": path.rr_depth, "hide_emitters": path.hide_emitters,
                           "max_depth": -1 if path.max_depth == UNBOUNDED else path.max_depth})
    mean, var, raw, spp, _ = render_with_variance(scene, spp_for(name), seed=7, integrator=integ)
    assert np.all(np.isfinite(raw))
    pixel_var = None
    if integrator == "volpathmis":
        from pbr.compare import PixelVariance
        from pbr.reference import load_reference
        ref_var = load_reference(REFERENCE_SCENES / name).var_xyz
        pixel_var = PixelVariance(sample_var=np.maximum(var, ref_var), inv_neff=np.full(var.shape[:2], 1.0 / spp))
    result = check(name, mean, spp, var, label=f"_{integrator}", pixel_var=pixel_var)
    assert result.passed, str(result)


# ----------------------------------------------------------------------- scene attachment
def test_media_attached_to_shapes_and_sensor():
    fog = {"type": "homogeneous", "id": "fog", "sigma_t": 0.5}
    scene = pbr.load_dict({
        "type": "scene", "fog": fog,
        "sensor": {"type": "perspective", "medium": {"type": "ref", "id": "fog"}},
        "ball": {"type": "sphere", "exterior": {"type": "ref", "id": "fog"},
                 "interior": {"type": "homogeneous", "sigma_t": 3.0}},
        "floor": {"type": "rectangle"},
    })
    assert len(scene.media) == 2
    fog_index = scene.sensors[0].medium.index
    assert scene.sensor_medium() == fog_index
    ball = [s for s in scene.shapes if s.id == "ball"][0]
    assert ball.exterior_medium.index == fog_index and ball.interior_medium.index != fog_index
    # rays hitting the ball from outside: entering gives the interior, leaving the exterior
    ray = Ray(jt.Array3f([0, 0], [0, 0], [-3, -3]), jt.Array3f([0, 0], [0, 0], [1, 1]), jt.Float(1e30))
    si = scene.ray_intersect(ray)
    assert np.all(np.asarray(scene.is_medium_transition(si)))
    into = scene.target_medium(si, jt.Array3f(0, 0, 1))
    out = scene.target_medium(si, jt.Array3f(0, 0, -1))
    assert np.all(np.asarray(into) == ball.interior_medium.index)
    assert np.all(np.asarray(out) == fog_index)


def test_medium_without_boundary_is_refused(tmp_path):
    path = tmp_path / "orphan.xml"
    path.write_text("""<scene version="3.0.0">
    <medium type="homogeneous" id="lost">
        <float name="sigma_t" value="1"/>
    </medium>
    <shape type="sphere"/>
</scene>
""")
    with pytest.raises(SceneError) as e:
        pbr.load_file(str(path))
    msg = str(e.value)
    assert "orphan.xml" in msg and "medium" in msg and "boundary" in msg, msg
    assert ":2" in msg, msg      # the medium's line


def test_two_media_on_a_sensor_are_refused():
    with pytest.raises(SceneError, match="single medium"):
        pbr.load_dict({"type": "scene",
                       "sensor": {"type": "perspective", "a": {"type": "homogeneous"},
                                  "b": {"type": "homogeneous"}}})


@pytest.mark.slow
def test_volpathmis_roulette_as_mitsuba():
    """With Russian roulette, Mitsuba 3.9.1's volpathmis reads slightly below Le in the white
    furnace (roulette rescales p_over_f but not p_over_f_nee); pbr's reproduces that value:
    the two agree within 3 standard errors of their difference, and both lie below Le."""
    objects = {"env": {"type": "constant", "radiance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}},
               "ball": {"type": "sphere", "bsdf": {"type": "null"},
                        "interior": {"type": "homogeneous", "sigma_t": 2.0, "albedo": 1.0}}}
    m = mitsuba_radiance(objects, {"type": "volpathmis"}, (0, 0, -3), (0, 0, 1), pixels=512, spp=1024)
    scene = pbr.load_dict({"type": "scene", "integrator": {"type": "volpathmis"}, **objects})
    p = radiance_samples(scene, (0, 0, -3), (0, 0, 1), n=1 << 19, seed=20)
    ok, pm, mm, se = agree_within_3_se(p, m)
    assert ok, (pm, mm, se)
    for x in (m, p):
        assert np.all(x.mean(0) + 3 * x.std(0, ddof=1) / math.sqrt(len(x)) < 1.0), x.mean(0)


@pytest.mark.slow
@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_hide_emitters_in_the_furnace(integrator):
    """hide_emitters removes what the camera sees without scattering (through null surfaces):
    through the white furnace ball's centre, L = Le (1 - exp(-σt · 2r)); a ray that misses
    the ball sees 0."""
    Le, sigma_t = 1.5, 2.0
    env = {"type": "constant", "radiance": Le}
    ball = {"type": "sphere", "radius": 1.0, "bsdf": {"type": "null"},
            "interior": {"type": "homogeneous", "sigma_t": sigma_t, "albedo": 1.0}}
    scene = pbr.load_dict({"type": "scene", "env": env, "ball": ball,
                           "integrator": {"type": integrator, "hide_emitters": True,
                                          "rr_depth": 1000 if integrator == "volpathmis" else 5}})
    x = radiance_samples(scene, (0, 0, -3), (0, 0, 1), n=1 << 18, seed=4)
    ok, mean, se = within_3_se(x, Le * (1 - math.exp(-2 * sigma_t)))
    assert ok, (mean, Le * (1 - math.exp(-2 * sigma_t)), se)
    miss = radiance_samples(scene, (0, 0, -3), (0, 1, 0), n=1024, seed=5)
    assert np.all(miss == 0)


BOUNDARIES = {
    "null": {"type": "null"},
    "thindielectric": {"type": "thindielectric", "int_ior": 1.5},
    "dielectric": {"type": "dielectric", "int_ior": 1.33},
    "roughdielectric": {"type": "roughdielectric", "alpha": 0.3, "int_ior": 1.33},
}


@pytest.mark.slow
@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("boundary", sorted(BOUNDARIES))
def test_boundaries_against_mitsuba(integrator, boundary):
    """A radiance meter through a ball of coloured, spectrally varying medium behind each kind
    of boundary, lit by a point light and a constant environment: pbr's reading and Mitsuba's
    agree within 3 standard errors of their difference."""
    objects = {"env": {"type": "constant", "radiance": {"type": "rgb", "value": [0.6, 0.7, 0.8]}},
               "light": {"type": "point", "position": [1.5, 2.0, -1.0], "intensity": 6.0},
               "ball": {"type": "sphere", "bsdf": BOUNDARIES[boundary],
                        "interior": {"type": "homogeneous", "scale": 2.0,
                                     "sigma_t": {"type": "rgb", "value": [1.0, 0.5, 0.2]},
                                     "albedo": {"type": "rgb", "value": [0.9, 0.8, 0.6]},
                                     "phase": {"type": "hg", "g": 0.5}}}}
    o, d = (0.0, 0.0, -3.0), np.array([0.15, 0.1, 1.0]) / np.linalg.norm([0.15, 0.1, 1.0])
    integ = {"type": integrator, "max_depth": 8}
    m = mitsuba_radiance(objects, integ, o, d)
    scene = pbr.load_dict({"type": "scene", "integrator": integ, **objects})
    p = radiance_samples(scene, o, d, n=1 << 18, seed=30)
    ok, pm, mm, se = agree_within_3_se(p, m)
    assert ok, (pm, mm, se)
    assert np.all(mm > 0.05)


@pytest.mark.slow
def test_power_denser_medium_fails_reference(tmp_path):
    """medium_spectral with σt 25 % larger must fail against its reference (so the medium
    reference scenes can fail; test_reference_scenes passes the scene as written)."""
    from pbr.reference import REFERENCE_SCENES
    from test_reference_scenes import check, render_with_variance, spp_for
    name = "medium_spectral"
    text = (REFERENCE_SCENES / name / "scene.xml").read_text()
    denser = text.replace('<float name="scale" value="2"/>', '<float name="scale" value="2.5"/>')
    assert denser != text
    (tmp_path / "scene.xml").write_text(denser)
    r = render_with_variance(pbr.load_file(str(tmp_path / "scene.xml")), spp_for(name), seed=7)
    assert not check(name, r.mean, r.spp, r.var, label="_denser").passed
