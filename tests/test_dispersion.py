"""Dispersion (pbr.spectral.dispersion), which Mitsuba lacks: the glasses' indices against their
catalogue values; the parameters and their refusals; RGB and mono at n_d, existing IORs
unchanged; a prism's deviation through the BSDF's sampled directions against Snell's law;
a rendered prism whose transmitted spectrum lands where the closed form puts it; a constant
Cauchy IOR (B = 0), which takes the termination path, rendering the expectation of the plain
IOR (path, direct; volpath and volpathmis around a medium); volpath and volpathmis rendering
dispersive glass as path does; and a χ² test of the rough interface sampled at a dispersed η."""
import math

import pbr  # noqa: I001  (first: it picks Dr.Jit's LLVM library)
import drjit as dr
import numpy as np
import pytest

from pbr import jit as jt
from pbr.bsdfs.base import BSDFContext, BSDFFlags
from pbr.chi2 import ChiSquareTest, SphericalDomain
from pbr.core.transform import Transform
from pbr.errors import SceneError
from pbr.frame import Frame
from pbr.interaction import SurfaceInteraction
from pbr.ray import Ray
from pbr.spectral import dispersion
from pbr.spectral.wavelengths import terminate_secondary

SF11 = dispersion.DispersiveIOR("sellmeier", dispersion.GLASSES["glass-sf11"])


def n_of(glass, nm):
    return dispersion.DispersiveIOR("sellmeier", dispersion.GLASSES[glass]).n(nm)


# -- the glasses ----------------------------------------------------------------------------

@pytest.mark.parametrize("glass, nm, n", [
    # Schott catalogue: n_d (587.56 nm), n_F (486.13 nm), n_C (656.27 nm)
    ("glass-bk7", 587.5618, 1.51680), ("glass-bk7", 486.1327, 1.52238), ("glass-bk7", 656.2725, 1.51432),
    ("glass-sf11", 587.5618, 1.78472),
    # Malitson (1965): n_d, n_F, n_C of fused silica
    ("glass-fused-silica", 587.5618, 1.45846), ("glass-fused-silica", 486.1327, 1.46313),
    ("glass-fused-silica", 656.2725, 1.45637),
])
def test_glass_indices_match_catalogue(glass, nm, n):
    assert n_of(glass, nm) == pytest.approx(n, abs=1.5e-5)


@pytest.mark.parametrize("glass, abbe", [("glass-bk7", 64.17), ("glass-sf11", 25.7), ("glass-fused-silica", 67.8)])
def test_glass_abbe_numbers(glass, abbe):
    """ν_d = (n_d − 1)/(n_F − n_C), the catalogues' dispersion figure (glass codes 517642, 785257)."""
    nd, nf, nc = (n_of(glass, nm) for nm in (587.5618, 486.1327, 656.2725))
    assert (nd - 1) / (nf - nc) == pytest.approx(abbe, abs=0.1)


def test_cauchy_formula_and_jit_evaluation():
    ior = dispersion.DispersiveIOR("cauchy", (1.5, 0.0042, 1e-4), 1.000277)
    nm = np.array([400.0, 550.0, 700.0])
    lam = nm / 1000
    assert np.allclose(ior.n(nm), 1.5 + 0.0042 / lam ** 2 + 1e-4 / lam ** 4, rtol=0, atol=1e-14)
    jit = np.asarray(ior.eta(jt.Float(nm.astype(np.float32))))
    assert np.allclose(jit, ior.n(nm) / 1.000277, rtol=2e-7)
    jit_sf11 = np.asarray(SF11.n(jt.Float(nm.astype(np.float32))))
    assert np.allclose(jit_sf11, SF11.n(nm), rtol=2e-7)


# -- parameters -----------------------------------------------------------------------------

def bsdf(mode, **params):
    return pbr.load_dict({"type": params.pop("type", "dielectric"), **params}, mode=mode)


@pytest.mark.parametrize("plugin", ["dielectric", "roughdielectric", "thindielectric"])
@pytest.mark.parametrize("mode", ["rgb", "mono"])
def test_rgb_and_mono_take_n_d(plugin, mode):
    b = bsdf(mode, type=plugin, int_ior="glass-sf11", ext_ior=1.000277)
    want = float(np.float32(np.float32(SF11.n_d) / np.float32(1.000277)))
    assert b.eta == pytest.approx(want, rel=1e-7) and b.dispersion is None
    assert not b.flags & BSDFFlags.Dispersive
    c = bsdf(mode, type=plugin, cauchy_a=1.6, cauchy_b=0.01)
    assert c.eta == pytest.approx(float(np.float32(1.6 + 0.01 / 0.5875618 ** 2)) / float(np.float32(1.000277)), rel=1e-6)


@pytest.mark.parametrize("plugin", ["dielectric", "roughdielectric", "thindielectric"])
@pytest.mark.parametrize("mode", ["rgb", "mono", "spectral"])
def test_numeric_and_preset_iors_are_unchanged(plugin, mode):
    """A number or a Mitsuba preset ('bk7' = 1.5046 stays it): the same η, no dispersion."""
    for int_ior, want in ((1.33, np.float32(1.33) / np.float32(1.000277)),
                          ("bk7", np.float32(1.5046) / np.float32(1.000277))):
        b = bsdf(mode, type=plugin, int_ior=int_ior)
        assert b.eta == float(np.float32(want)) and b.dispersion is None
        assert not b.flags & BSDFFlags.Dispersive


def test_spectral_mode_disperses_and_flags():
    for plugin in ("dielectric", "roughdielectric"):
        b = bsdf("spectral", type=plugin, int_ior="Glass-BK7")
        assert b.dispersion.formula == "sellmeier" and b.flags & BSDFFlags.Dispersive
    thin = bsdf("spectral", type="thindielectric", sellmeier_b1=1.0, sellmeier_c1=0.01)
    assert thin.dispersion is not None and not thin.flags & BSDFFlags.Dispersive   # no direction depends on λ


@pytest.mark.parametrize("params, message", [
    ({"int_ior": "glass-nope"}, "no dispersive glass named 'glass-nope'"),
    ({"int_ior": 1.5, "cauchy_a": 1.5}, "give the interior IOR one way only"),
    ({"int_ior": "glass-bk7", "cauchy_a": 1.5}, "one way only"),
    ({"cauchy_a": 1.5, "sellmeier_b1": 1.0}, "one way only"),
    ({"cauchy_b": 0.01}, "needs 'cauchy_a'"),
    ({"sellmeier_b1": 1.0, "sellmeier_c1": 0.3}, "no real positive n at"),      # pole at 548 nm
    ({"cauchy_a": -1.0}, "no real positive n"),
])
def test_bad_dispersion_is_refused(params, message):
    for mode in ("rgb", "spectral"):
        with pytest.raises(SceneError, match=message):
            bsdf(mode, **params)


# -- a prism through the BSDF's sampled directions ------------------------------------------

def face_si(normal, d, nm):
    """Interaction on a face of outward normal ``normal`` (world), hit by direction ``d``."""
    n = len(nm)
    frame = Frame.from_normal(jt.Array3f(*[dr.zeros(jt.Float, n) + c for c in normal]))
    wi = frame.to_local(-d)
    z3 = dr.zeros(jt.Array3f, n)
    si = SurfaceInteraction(t=dr.zeros(jt.Float, n), p=z3, n=frame.n, sh_frame=frame, uv=dr.zeros(jt.Array2f, n),
                            dp_du=frame.s, wi=wi, shape=dr.zeros(jt.UInt32, n), prim=dr.zeros(jt.UInt32, n))
    w = jt.Float(np.asarray(nm, np.float32))
    si.wavelengths = jt.Array4f(w, w + 13.0, w + 29.0, w + 41.0)    # secondaries: anything
    return si, frame


def refract_through(b, normal, d, nm):
    """World direction of the transmitted sample at a face (sample1 near 1 picks refraction)."""
    si, frame = face_si(normal, d, nm)
    n = len(nm)
    bs, w = b.sample(BSDFContext(), si, dr.full(jt.Float, 0.9999, n), dr.full(jt.Array2f, 0.5, n))
    assert np.all(np.asarray(bs.sampled_type) == int(BSDFFlags.DeltaTransmission))
    return frame.to_world(bs.wo)


def prism_deviation(n, apex, theta1):
    """δ = θ1 + θ4 − A of a prism of apex A (Snell at both faces), radians."""
    theta2 = np.arcsin(np.sin(theta1) / n)
    return theta1 + np.arcsin(n * np.sin(apex - theta2)) - apex


def test_prism_deviation_follows_snell_per_wavelength():
    """Two refractions by the dispersive dielectric's sample(), composed in world space through
    a 60° SF11 prism, deviate a ray by Snell's δ(λ) of n(λ), at 9 wavelengths (a non-dispersive
    interface would give one δ: the spread is 5.6°)."""
    b = bsdf("spectral", int_ior="glass-sf11", ext_ior=1.0)
    apex, theta1 = math.radians(60), math.radians(70)
    nm = np.linspace(400, 720, 9)
    n1 = (-math.cos(apex / 2), math.sin(apex / 2), 0.0)          # left face, outward
    n2 = (math.cos(apex / 2), math.sin(apex / 2), 0.0)           # right face, outward
    phi = -apex / 2 + theta1                                     # incident direction (angle in xy)
    d0 = jt.Array3f(math.cos(phi), math.sin(phi), 0.0) + dr.zeros(jt.Array3f, len(nm))
    d1 = refract_through(b, n1, d0, nm)
    d2 = refract_through(b, n2, d1, nm)
    delta = np.arccos(np.clip(np.asarray(dr.dot(d0, d2), np.float64), -1, 1))
    want = prism_deviation(SF11.n(nm), apex, theta1)
    assert np.allclose(delta, want, atol=2e-5), np.degrees(delta - want)
    assert np.degrees(want[0] - want[-1]) > 5


# -- a rendered prism -------------------------------------------------------------------------

APEX, THETA1, R = math.radians(60), math.radians(70), 200.0
P0, P1, P2 = np.array([-1.0, 0.0]), np.array([1.0, 0.0]), np.array([0.0, math.sqrt(3.0)])


def snell2(d, normal, eta):
    """Refracted unit direction (2D) of d through a face of unit normal ``normal`` (pointing
    against d), relative IOR eta = n_t / n_i; and the Fresnel reflectance."""
    cos_i = -float(np.dot(d, normal))
    sin_t2 = (1 - cos_i ** 2) / eta ** 2
    cos_t = math.sqrt(1 - sin_t2)
    rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t)
    rp = (cos_t - eta * cos_i) / (cos_t + eta * cos_i)
    return d / eta + (cos_i / eta - cos_t) * normal, (rs * rs + rp * rp) / 2


def hit_segment(o, d, a, b):
    """o + t d on the segment a–b."""
    m = np.array([d, a - b]).T
    t, _ = np.linalg.solve(m, a - o)
    return o + t * d


def prism_closed_form(n):
    """(exit point, exit direction, transmittance (1 − F1)(1 − F2)) of the ray entering the
    left face's midpoint at θ1, for the prism's index n."""
    n1 = np.array([-math.cos(APEX / 2), math.sin(APEX / 2)])
    n2 = np.array([math.cos(APEX / 2), math.sin(APEX / 2)])
    phi = -APEX / 2 + THETA1
    d0 = np.array([math.cos(phi), math.sin(phi)])
    entry = (P0 + P2) / 2
    d1, f1 = snell2(d0, n1, n)
    exit_ = hit_segment(entry, d1, P1, P2)
    d2, f2 = snell2(d1, -n2, 1 / n)
    return entry, d0, exit_, d2, (1 - f1) * (1 - f2)


def write_prism(path):
    v = [(*p, z) for z in (-2.0, 2.0) for p in (P0, P1, P2)]
    faces = [(1, 3, 2), (4, 5, 6), (1, 2, 5), (1, 5, 4), (2, 3, 6), (2, 6, 5), (3, 1, 4), (3, 4, 6)]
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in v) + "".join(f"f {a} {b} {c}\n" for a, b, c in faces))


@pytest.mark.parametrize("integrator", ["path", "volpath", "volpathmis"])
def test_rendered_prism_spectrum_lands_where_snell_puts_it(tmp_path, integrator):
    """A collimated ray through a 60° SF11 prism, followed by the integrator (path, and volpath
    and volpathmis, which are path where there is no medium) at one
    wavelength per lane (lane 0; the rest terminate), reaches a distant strip of light (1 at
    every wavelength, 200 units away, 1° wide) exactly for the wavelengths whose closed-form
    exit ray hits the strip, with mean radiance 4 (1 − F1)(1 − F2) there (the 4 of the
    termination) within 3 standard errors, and 0 elsewhere; the secondary lanes carry 0."""
    write_prism(tmp_path / "prism.obj")
    centre = prism_closed_form(SF11.n(560.0))
    exit_c, dir_c = centre[2], centre[3]
    half = R * math.tan(math.radians(0.5))
    light_at = exit_c + R * dir_c
    scene = pbr.load_dict({
        "type": "scene", "integrator": {"type": integrator, "max_depth": 3},     # the two refractions only
        "sensor": {"type": "orthographic", "film": {"type": "hdrfilm", "width": 2, "height": 2}},
        "prism": {"type": "obj", "filename": str(tmp_path / "prism.obj"), "face_normals": True,
                  "bsdf": {"type": "dielectric", "int_ior": "glass-sf11", "ext_ior": 1.0}},
        "strip": {"type": "rectangle",
                  "to_world": Transform.lookat([*light_at, 0.0], [*exit_c, 0.0], [0, 0, 1]) @ Transform.scale([half, 50, 1]),
                  "emitter": {"type": "area", "radiance": {"type": "uniform", "value": 1.0}}},
    }, mode="spectral")
    nm = np.arange(420.0, 700.0, 2.0)
    m = 192
    lam = np.repeat(nm, m).astype(np.float32)
    entry, d0 = centre[0], centre[1]
    o = entry - 3 * d0
    k = lam.size
    ray = Ray(o=jt.Array3f(float(o[0]), float(o[1]), 0.0) + dr.zeros(jt.Array3f, k),
              d=jt.Array3f(float(d0[0]), float(d0[1]), 0.0) + dr.zeros(jt.Array3f, k),
              maxt=dr.full(jt.Float, dr.largest(jt.Float), k), wavelengths=jt.Array4f(jt.Float(lam), 500.0, 600.0, 650.0))
    rng = scene.sensors[0].sampler.rng(k, 7, 0)
    L, _ = scene.integrator.sample(scene, rng, ray, True)
    L = np.array([np.asarray(L[i]) for i in range(4)]).reshape(4, nm.size, m)
    assert np.all(L[1:] == 0)
    mean = L[0].mean(axis=1)
    inside = outside = 0
    for i, w in enumerate(nm):
        _, _, ex, d2, t = prism_closed_form(SF11.n(w))
        # where the exit ray meets the strip's line, across it
        tangent = np.array([-dir_c[1], dir_c[0]])
        s = float(np.dot(ex + d2 * (np.dot(light_at - ex, dir_c) / np.dot(d2, dir_c)) - light_at, tangent))
        if abs(abs(s) - half) < 1e-3 * half:
            continue
        if abs(s) < half:
            se = 4 * math.sqrt(t * (1 - t) / m)
            assert abs(mean[i] - 4 * t) < 3 * se, (w, mean[i], 4 * t, se)
            inside += 1
        else:
            assert mean[i] == 0, (w, mean[i])
            outside += 1
    assert inside >= 10 and outside >= 80, (inside, outside)


# -- termination keeps the expectation ------------------------------------------------------

def test_terminate_secondary_once():
    beta = jt.Array4f(0.5, 0.25, 0.2, 0.1) + dr.zeros(jt.Array4f, 3)
    here = jt.Bool([True, True, False])
    done = jt.Bool([False, True, False])
    out, terminated = terminate_secondary(beta, here, done)
    got = np.array([np.asarray(out[i]) for i in range(4)]).T
    assert np.allclose(got, [[2.0, 0, 0, 0], [0.5, 0.25, 0.2, 0.1], [0.5, 0.25, 0.2, 0.1]])
    assert np.asarray(terminated).tolist() == [True, True, False]


def glass_scene(glass: dict, integrator="path", shape="sphere"):
    return {
        "type": "scene", "integrator": {"type": integrator, **({"max_depth": 6} if integrator == "path" else {})},
        "sensor": {"type": "perspective", "fov": 22, "to_world": Transform.lookat([0, 0, 4], [0, 0, 0], [0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": 12, "height": 12}},
        "glass": ({"type": "sphere", "radius": 0.7, "bsdf": glass} if shape == "sphere" else
                  {"type": "rectangle", "to_world": Transform.rotate([1, 0, 0], 30), "bsdf": glass}),
        **({} if shape != "sphere" else {"wall": {"type": "rectangle", "to_world": Transform.translate([0, 0, -1.5]) @ Transform.scale([3, 3, 3]),
                 "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.8, 0.25, 0.1]}}}}),
        "env": {"type": "constant", "radiance": {"type": "rgb", "value": [0.2, 0.4, 0.9]}},
    }


def mean_and_se(d, seeds, spp):
    scene = pbr.load_dict(d, mode="spectral")
    means = np.array([np.asarray(pbr.render(scene, spp=spp, seed=s))[2:10, 2:10, :3].mean(axis=(0, 1))
                      for s in seeds])
    return means.mean(axis=0), means.std(axis=0, ddof=1) / math.sqrt(len(seeds))


@pytest.mark.parametrize("plugin, extra, integrator, shape", [
    ("dielectric", {}, "path", "sphere"),
    ("roughdielectric", {"alpha": 0.2, "distribution": "ggx"}, "path", "sphere"),
    ("roughdielectric", {"alpha": 0.2, "distribution": "ggx"}, "direct", "rectangle"),
])
def test_constant_cauchy_renders_the_plain_expectation(plugin, extra, integrator, shape):
    """n = A + 0/λ² is dispersive by form: it terminates the secondary wavelengths at the glass.
    Its render's mean over the sphere agrees with int_ior = A's within 3 standard errors per
    channel (8 independent renders each), and the standard error is below 2 % of it."""
    seeds = range(8)
    plain, se_p = mean_and_se(glass_scene({"type": plugin, "int_ior": 1.5, **extra}, integrator, shape), seeds, 256)
    cauchy, se_c = mean_and_se(glass_scene({"type": plugin, "cauchy_a": 1.5, "cauchy_b": 0.0, **extra},
                                           integrator, shape), seeds, 256)
    se = np.sqrt(se_p ** 2 + se_c ** 2)
    assert np.all(se < 0.02 * plain), (se, plain)
    assert np.all(np.abs(plain - cauchy) < 3 * se), (plain, cauchy, se)


def medium_scene(glass: dict, integrator: str, **options):
    """glass_scene's sphere filled with a chromatic fog (σt and albedo different per channel)."""
    d = glass_scene(glass)
    d["integrator"] = {"type": integrator, "max_depth": 8, **options}
    d["fog"] = {"type": "homogeneous", "sigma_t": {"type": "rgb", "value": [0.2, 0.5, 1.0]}, "scale": 2.0,
                "albedo": {"type": "rgb", "value": [0.9, 0.6, 0.3]}}
    d["glass"]["interior"] = {"type": "ref", "id": "fog"}
    return d


@pytest.mark.parametrize("integrator, options", [
    ("volpath", {}), ("volpathmis", {}), ("volpathmis", {"use_spectral_mis": False})])
def test_constant_cauchy_around_a_medium_renders_the_plain_expectation(integrator, options):
    """volpath and volpathmis terminate at the glass and then track the fog inside on λ₀ alone:
    a constant Cauchy IOR renders the plain IOR's expectation within 3 standard errors per
    channel (8 renders each). (Weighting volpathmis's terminated paths by the 4 channels'
    spectral MIS instead of channel 0's own ratio is off by 50 standard errors here.)"""
    seeds = range(8)
    plain, se_p = mean_and_se(medium_scene({"type": "dielectric", "int_ior": 1.5}, integrator, **options), seeds, 128)
    cauchy, se_c = mean_and_se(medium_scene({"type": "dielectric", "cauchy_a": 1.5, "cauchy_b": 0.0}, integrator,
                                            **options), seeds, 128)
    se = np.sqrt(se_p ** 2 + se_c ** 2)
    assert np.all(se < 0.03 * plain), (se, plain)
    assert np.all(np.abs(plain - cauchy) < 3 * se), (plain, cauchy, se)


@pytest.mark.parametrize("integrator", ["volpath", "volpathmis"])
def test_volumetric_integrators_render_dispersive_glass_as_path(integrator):
    """Without media, an SF11 sphere (truly dispersive) renders path's expectation within 3
    standard errors per channel."""
    glass = {"type": "dielectric", "int_ior": "glass-sf11"}
    seeds = range(8)
    want, se_w = mean_and_se(glass_scene(glass), seeds, 128)
    d = glass_scene(glass)
    d["integrator"] = {"type": integrator, "max_depth": 6}
    got, se_g = mean_and_se(d, seeds, 128)
    se = np.sqrt(se_w ** 2 + se_g ** 2)
    assert pbr.load_dict(d, mode="spectral").integrator.follows_dispersion
    assert np.all(se < 0.03 * want), (se, want)
    assert np.all(np.abs(want - got) < 3 * se), (want, got, se)


def test_integrators_that_do_not_terminate_refuse_dispersion():
    """Only integrators that terminate the secondary wavelengths (follows_dispersion) render a
    dispersive scene; another is refused."""
    from pbr.integrators.base import Integrator

    class Plain(Integrator):
        def sample(self, scene, rng, ray, active=True):
            raise AssertionError("not reached")

    scene = pbr.load_dict(glass_scene({"type": "dielectric", "int_ior": "glass-bk7"}), mode="spectral")
    assert scene.integrator.follows_dispersion
    with pytest.raises(SceneError, match="does not terminate the secondary"):
        Plain().sample_channels(scene, None, None, None)


def test_thin_sheet_weighs_each_wavelength():
    """thindielectric in spectral mode: a lobe chosen with the mean R̄' and weighted R'(λ)/R̄'
    (or (1 − R'(λ))/(1 − R̄')): the expected weight at each wavelength is R'(λ) resp. 1 − R'(λ)."""
    b = bsdf("spectral", type="thindielectric", int_ior="glass-sf11", ext_ior=1.0)
    n = 200_000
    cos = 0.3
    wi = np.repeat(np.array([[math.sqrt(1 - cos * cos)], [0.0], [cos]], np.float32), n, axis=1)
    si, _ = face_si((0.0, 0.0, 1.0), -jt.Array3f(wi), np.full(n, 450.0))
    bs, w = b.sample(BSDFContext(), si, jt.Float(np.random.default_rng(3).random(n, dtype=np.float32)),
                     dr.full(jt.Array2f, 0.5, n))
    w = np.array([np.asarray(w[i]) for i in range(4)])
    refl = np.asarray(bs.sampled_type) == int(BSDFFlags.DeltaReflection)
    from pbr.bsdfs.fresnel import fresnel
    for k, lam in enumerate((450.0, 463.0, 479.0, 491.0)):
        r = float(np.asarray(fresnel(jt.Float(cos), jt.Float(SF11.n(lam)))[0])[0])
        sheet = 2 * r / (1 + r)
        est_r = np.where(refl, w[k], 0).mean()
        assert abs(est_r - sheet) < 4 * np.where(refl, w[k], 0).std() / math.sqrt(n)
        assert np.allclose(np.where(refl, w[k], 0).max(), w[k][refl].min(), rtol=1e-6)   # one weight per lobe


# -- χ² of the rough interface at a dispersed η -----------------------------------------------

@pytest.mark.parametrize("cos_i", [0.6, -0.4])
def test_rough_dispersive_sampling_chi2(cos_i):
    """sample() against pdf() at the primary wavelength 450 nm (SF11: η = 1.8065, not n_d)."""
    b = bsdf("spectral", type="roughdielectric", int_ior="glass-sf11", ext_ior=1.0, distribution="ggx", alpha=0.3)
    wi = np.array([math.sqrt(1 - cos_i * cos_i), 0.0, cos_i], np.float32)
    ctx = BSDFContext()

    def local(n):
        si, _ = face_si((0.0, 0.0, 1.0), -jt.Array3f(*[dr.zeros(jt.Float, n) + float(c) for c in wi]),
                        np.full(n, 450.0))
        return si

    def sample(u):
        s1, s2 = u
        s2 = dr.clip(s2, 2.0 ** -24, 1.0 - 2.0 ** -24)
        bs, w = b.sample(ctx, local(dr.width(s1)), s1, s2)
        return dr.select(dr.max(w) > 0, bs.wo, jt.Array3f(0, 0, 0))

    test = ChiSquareTest(SphericalDomain(), sample, lambda wo: b.pdf(ctx, local(dr.width(wo)), wo),
                         sample_dim=3, sample_count=150_000, res=41, defective=True)
    assert test.run(test_count=2), "\n".join(test.messages)


# -- one kind per formula -----------------------------------------------------------------------

def spheres(bsdf_of) -> dict:
    """10 spheres in front of a wall, sphere i of BSDF bsdf_of(i)."""
    d = {"type": "scene", "integrator": {"type": "path", "max_depth": 5},
         "sensor": {"type": "perspective", "fov": 40, "to_world": Transform.lookat([0, 0, 5], [0, 0, 0], [0, 1, 0]),
                    "film": {"type": "hdrfilm", "width": 16, "height": 16}},
         "env": {"type": "constant", "radiance": {"type": "rgb", "value": [0.2, 0.4, 0.9]}},
         "wall": {"type": "rectangle", "to_world": Transform.translate([0, 0, -1.5]) @ Transform.scale([4, 4, 4]),
                  "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.8, 0.25, 0.1]}}}}
    for i in range(10):
        d[f"ball{i}"] = {"type": "sphere", "center": [-1.8 + 0.9 * (i % 5), -0.5 + 1.0 * (i // 5), 0],
                         "radius": 0.4, "bsdf": bsdf_of(i)}
    return d


@pytest.mark.parametrize("bsdf_of", [
    lambda i: {"type": "dielectric", "int_ior": "glass-bk7"},
    lambda i: {"type": "roughdielectric", "int_ior": "glass-sf11", "alpha": 0.1},
    # one formula, other coefficients (and exteriors): gathered
    lambda i: {"type": "dielectric", "cauchy_a": 1.4 + 0.03 * i, "cauchy_b": 0.004 + 0.001 * i, "cauchy_c": 1e-4 * i},
    lambda i: {"type": "dielectric", "int_ior": ["glass-bk7", "glass-sf11"][i % 2], "ext_ior": 1.0 + 0.1 * i},
], ids=["bk7", "rough-sf11", "cauchy", "sellmeier"])
def test_dispersive_bsdfs_of_one_formula_are_one_kind(monkeypatch, bsdf_of):
    """10 dispersive spheres are one BSDF kind (with the wall's diffuse: 2), the coefficients
    and 1/exterior gathered; the image equals per-instance dispatch's (11 kinds) bit for bit."""
    import pbr.scene.scene as scene_module
    from pbr.kinds import KindTable
    by_kind = pbr.load_dict(spheres(bsdf_of), mode="spectral")
    assert len(by_kind.bsdf_kinds) == 2
    image = np.asarray(pbr.render(by_kind, spp=4, seed=3))
    monkeypatch.setattr(scene_module, "group_by_kind", lambda objs, opaque=False, ad=None: (
        [KindTable([o], opaque, ad) for o in objs], list(range(len(objs))), [0] * len(objs)))
    by_instance = pbr.load_dict(spheres(bsdf_of), mode="spectral")
    assert len(by_instance.bsdf_kinds) == 11
    assert image.mean() > 0
    np.testing.assert_array_equal(image, np.asarray(pbr.render(by_instance, spp=4, seed=3)))


def test_formulas_are_kinds_of_their_own():
    """A Cauchy and a Sellmeier interior run other code: two kinds."""
    scene = pbr.load_dict(spheres(lambda i: {"type": "dielectric", "cauchy_a": 1.5} if i % 2 else
                                  {"type": "dielectric", "int_ior": "glass-bk7"}), mode="spectral")
    assert len(scene.bsdf_kinds) == 3


# -- pbr.traverse --------------------------------------------------------------------------------

@pytest.mark.parametrize("plugin", ["dielectric", "roughdielectric", "thindielectric"])
def test_traverse_refuses_editing_a_dispersive_eta(plugin):
    """In spectral mode n(λ) is rendered, not eta: an edit of eta would be silently ignored, so
    update() refuses it, naming the key (writing the value back is no edit). In RGB eta is n_d,
    which is rendered: the edit goes through. Rendering through the traversed (opaque) kind,
    its coefficients kernel inputs, gives the image of the loaded scene."""
    from pbr.errors import ParameterError
    glass = {"type": plugin, "int_ior": "glass-sf11", **({"alpha": 0.2} if plugin == "roughdielectric" else {})}
    scene = pbr.load_dict(glass_scene(glass), mode="spectral")
    before = np.asarray(pbr.render(scene, spp=2, seed=1))
    params = pbr.traverse(scene)
    params["glass.bsdf.eta"] = params["glass.bsdf.eta"]
    params.update()
    after = np.asarray(pbr.render(scene, spp=2, seed=1))
    if plugin == "roughdielectric":     # its opaque 1/η: the last bit, as with a plain IOR
        np.testing.assert_allclose(after, before, rtol=1e-6, atol=1e-7)
    else:
        np.testing.assert_array_equal(after, before)
    params["glass.bsdf.eta"] = 1.7
    with pytest.raises(ParameterError, match=r"'glass\.bsdf\.eta': the interior IOR is dispersive"):
        params.update()
    assert scene.bsdfs[0].eta == pytest.approx(1.78423, abs=1e-5)
    rgb = pbr.load_dict(glass_scene(glass), mode="rgb")
    params = pbr.traverse(rgb)
    params["glass.bsdf.eta"] = 1.7
    params.update()
    assert rgb.bsdfs[0].eta == pytest.approx(1.7)


@pytest.mark.parametrize("mode", ["rgb", "mono", "spectral"])
def test_xml_scene_with_dispersive_glass_renders(tmp_path, mode):
    """The parameters as XML: a named glass, a Cauchy and a Sellmeier interior load and render
    finitely in every mode."""
    xml = tmp_path / "glass.xml"
    xml.write_text("""<scene version="3.0.0">
  <sensor type="perspective"><float name="fov" value="30"/>
    <transform name="to_world"><lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm"><integer name="width" value="6"/><integer name="height" value="6"/></film>
  </sensor>
  <shape type="sphere"><point name="center" x="-0.6" y="0" z="0"/><float name="radius" value="0.4"/>
    <bsdf type="dielectric"><string name="int_ior" value="glass-sf11"/></bsdf></shape>
  <shape type="sphere"><point name="center" x="0.6" y="0" z="0"/><float name="radius" value="0.4"/>
    <bsdf type="roughdielectric"><float name="cauchy_a" value="1.45"/><float name="cauchy_b" value="0.0036"/>
    </bsdf></shape>
  <shape type="rectangle"><bsdf type="thindielectric"><float name="sellmeier_b1" value="1.04"/>
    <float name="sellmeier_c1" value="0.006"/></bsdf>
    <transform name="to_world"><translate z="1"/></transform></shape>
  <emitter type="constant"/>
</scene>
""")
    scene = pbr.load_file(str(xml), mode=mode)
    img = np.asarray(pbr.render(scene, spp=4))
    assert np.all(np.isfinite(img)) and img.mean() > 0
    flagged = [bool(b.flags & BSDFFlags.Dispersive) for b in scene.bsdfs]
    assert flagged == ([True, True, False] if mode == "spectral" else [False, False, False])
