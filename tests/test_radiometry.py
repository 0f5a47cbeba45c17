"""Analytic radiometry: meter readings against closed forms, each within three standard errors.

Every measurement is ``pbr.measure.measure`` (mean ± standard error from the per-sample
variance). The sampling noise of a test is its standard error se; a reading passes when
|reading − closed form| ≤ 3 se + 1e-5·|closed form|, the second term being float32 rounding
(of positions and of the film's sums, see pbr.measure.BATCH_SPP) for readings without
noise. Lights are coloured, L ∝ (1, 2, 3)·c: the channels share their rays, so each
reading is one test in three channels. Seeds are fixed, so the results are reproducible.
"""
import math

import numpy as np
import pytest

import pbr
from pbr import registry
from pbr.measure import K_M, measure, radiant_power
from pbr.core.transform import Transform

PIXEL = {"type": "hdrfilm", "width": 1, "height": 1, "rfilter": {"type": "box"}}
COLOUR = np.array([1.0, 2.0, 3.0])
ROUNDING = 1e-5
BLACK = {"type": "diffuse", "reflectance": 0.0}


def assert_reads(m, expected):
    expected = np.asarray(expected, dtype=np.float64)
    err = np.abs(m.rgb - expected)
    assert np.all(err <= 3 * m.rgb_stderr + ROUNDING * np.abs(expected)), \
        f"{m}\nexpected {expected}, z = {m.z(expected)}"


def emitter(L):
    return {"type": "area", "radiance": {"type": "rgb", "value": list(map(float, L))}}


def meter_at(p, normal, size=1e-3):
    """A tiny disk at p facing ``normal`` carrying an irradiance meter: its area-averaged
    irradiance is the irradiance at p up to O(size²) (the linear terms average out)."""
    pose = Transform.lookat(p, np.asarray(p, float) + normal) @ Transform.scale([size, size, 1.0])
    return {"type": "disk", "to_world": pose, "bsdf": BLACK,
            "sensor": {"type": "irradiancemeter", "film": PIXEL}}


def scene_with(*shapes, integrator="direct", **more):
    d = {"type": "scene", "integrator": {"type": integrator}, **more}
    d.update({f"shape{i}": s for i, s in enumerate(shapes)})
    return pbr.load_dict(d)


def facing_down(center, half_x, half_y):
    """Rectangle [c ± half_x] × [c ± half_y] in the plane z = c.z, normal −z."""
    return (Transform.translate(center) @ Transform.rotate([1, 0, 0], 180)
            @ Transform.scale([half_x, half_y, 1.0]))


# ---------------------------------------------------------------- closed forms

def disk_on_axis(L, r, h):
    """E = π L r² / (r² + h²): a Lambertian disk of radius r seen from its axis at height h."""
    return math.pi * L * r * r / (r * r + h * h)


def corner_form_factor(a, b):
    """Form factor from a point to a parallel rectangle [0,a]×[0,b] at unit height, one corner
    straight above the point (Howell's catalogue, C-11):
    F = 1/(2π) [ a/√(1+a²) atan(b/√(1+a²)) + b/√(1+b²) atan(a/√(1+b²)) ]."""
    sa, sb = math.sqrt(1 + a * a), math.sqrt(1 + b * b)
    return (a / sa * math.atan(b / sa) + b / sb * math.atan(a / sb)) / (2 * math.pi)


def rectangle_irradiance(L, x, y, h):
    """E = π L F at a point facing a parallel rectangle [x0,x1]×[y0,y1] at height h above
    it, given as offsets from the point. F by inclusion–exclusion of corner rectangles,
    G(x, y) = sign(x) sign(y) F(|x|/h, |y|/h) being the form factor of [0,x]×[0,y]."""
    def g(u, v):
        return math.copysign(1, u) * math.copysign(1, v) * corner_form_factor(abs(u) / h, abs(v) / h)
    (x0, x1), (y0, y1) = x, y
    return math.pi * L * (g(x1, y1) - g(x0, y1) - g(x1, y0) + g(x0, y0))


def sphere_irradiance(L, rho, r, theta):
    """E = π L (ρ/r)² cos θ: a Lambertian sphere of radius ρ at distance r, seen at angle θ
    from the normal, entirely above the horizon (θ + asin(ρ/r) ≤ 90°). It is the
    inverse-square and cosine law of a point source of intensity I = π ρ² L."""
    assert theta + math.asin(rho / r) <= math.pi / 2
    return math.pi * L * (rho / r) ** 2 * math.cos(theta)


def test_closed_forms_agree_with_each_other():
    """The rectangle formula of a square vs the same square's inscribed-disk bounds, and the
    corner form factor's limits: a → ∞, b → ∞ gives 1/4 (a quadrant of the hemisphere)."""
    assert corner_form_factor(1e6, 1e6) == pytest.approx(0.25, rel=1e-5)
    square = rectangle_irradiance(1.0, (-1, 1), (-1, 1), 2.0)
    assert disk_on_axis(1.0, 1.0, 2.0) < square < disk_on_axis(1.0, math.sqrt(2), 2.0)


# ---------------------------------------------------------------- disk and rectangle lights

@pytest.mark.parametrize("r, h", [(1.0, 2.0), (0.5, 0.25), (2.0, 1.0), (0.3, 3.0)])
def test_disk_on_axis(r, h):
    light = {"type": "disk", "to_world": Transform.lookat([0, 0, h], [0, 0, 0]) @ Transform.scale(r),
             "emitter": emitter(COLOUR)}
    scene = scene_with(light, meter_at([0, 0, 0], [0, 0, 1]))
    m = measure(scene, spp=1 << 19, seed=1)
    assert m.quantity == "irradiance"
    assert_reads(m, disk_on_axis(COLOUR, r, h))


@pytest.mark.parametrize("point", [(0.0, 0.0), (0.3, -0.2), (1.0, 0.5), (2.5, 0.0), (-1.7, -1.2)])
def test_rectangle_form_factor(point):
    """A 2 × 1 rectangle light at height 1, meters in the plane below it, inside and outside
    its shadow line."""
    half_x, half_y, h = 1.0, 0.5, 1.0
    light = {"type": "rectangle", "to_world": facing_down([0, 0, h], half_x, half_y),
             "emitter": emitter(COLOUR)}
    px, py = point
    scene = scene_with(light, meter_at([px, py, 0], [0, 0, 1]))
    m = measure(scene, spp=1 << 19, seed=2)
    expected = rectangle_irradiance(COLOUR, (-half_x - px, half_x - px), (-half_y - py, half_y - py), h)
    assert_reads(m, expected)


# ---------------------------------------------------------------- inverse-square and cosine laws

SPHERE_CASES = [(r, t) for r in (1.0, 1.5, 2.0, 3.0) for t in (0.0, 45.0)] + [(1.0, 60.0), (3.0, 75.0)]


@pytest.mark.slow
@pytest.mark.parametrize("r, theta", SPHERE_CASES)
def test_inverse_square_and_cosine_law_of_a_small_sphere(r, theta):
    """A sphere light of radius 0.5 at the origin, meters at distance r whose normal makes an
    angle θ with the direction to the centre."""
    rho, t = 0.5, math.radians(theta)
    p = np.array([0.0, 0.0, -r])
    normal = [math.sin(t), 0.0, math.cos(t)]                 # tilted away from +z (to the light)
    light = {"type": "sphere", "radius": rho, "emitter": emitter(COLOUR)}
    m = measure(scene_with(light, meter_at(p, normal)), spp=1 << 19, seed=3)
    assert_reads(m, sphere_irradiance(COLOUR, rho, r, t))


def point_light_plate(I, light_pos):
    """A white Lambertian plate z = 0 (reflectance 1) and a radiance meter looking straight
    down at its origin: it reads L = E/π, E the irradiance there (the direct integrator's
    emitter sample of a point light is exact: no noise)."""
    plate = {"type": "rectangle", "to_world": Transform.scale([50.0, 50.0, 1.0]),
             "bsdf": {"type": "diffuse", "reflectance": 1.0}}
    return pbr.load_dict({
        "type": "scene", "integrator": {"type": "direct"}, "plate": plate,
        "meter": {"type": "radiancemeter", "origin": [0.0, 0.0, 1.0], "direction": [0.0, 0.0, -1.0],
                  "film": PIXEL},
        "light": {"type": "point", "position": list(map(float, light_pos)),
                  "intensity": {"type": "rgb", "value": list(map(float, I))}}})


@pytest.mark.parametrize("r", [0.5, 1.0, 2.0, 4.0, 8.0])
@pytest.mark.parametrize("theta", [0.0, 30.0, 60.0, 85.0])
def test_point_light_inverse_square_and_cosine_law(r, theta):
    """E = I cos θ / r² at many distances and angles, read off a white plate."""
    t, phi = math.radians(theta), 0.7
    pos = r * np.array([math.sin(t) * math.cos(phi), math.sin(t) * math.sin(phi), math.cos(t)])
    m = measure(point_light_plate(COLOUR, pos), spp=64, seed=4)
    E = COLOUR * math.cos(t) / r ** 2
    assert_reads(m, E / math.pi)


@pytest.mark.parametrize("spp", [64, 1 << 18])
def test_noise_free_readings_have_zero_standard_error(spp):
    """Every sample of the plate reading is the same value (a point light's one sample is
    exact); the float32 film's rounding of m₂ − x̄² must not pass for variance. At 2^18
    samples the film's sums themselves round by about 7e-5 (pbr.measure.BATCH_SPP)."""
    m = measure(point_light_plate(0.37 * COLOUR, [0.4, -0.3, 1.9]), spp=spp, seed=9)
    E = 0.37 * COLOUR * 1.9 / np.linalg.norm([0.4, -0.3, 1.9]) ** 3
    assert np.all(m.rgb_stderr == 0) and m.Y_stderr == 0, m
    np.testing.assert_allclose(m.rgb, E / math.pi, rtol=ROUNDING if spp <= 64 else 2e-4)


def test_point_light_behind_the_plate_gives_nothing():
    m = measure(point_light_plate(COLOUR, [0.3, 0.0, -1.0]), spp=16, seed=5)
    assert np.all(m.rgb == 0)


# ---------------------------------------------------------------- radiance along a ray

@pytest.mark.parametrize("distance", [0.01, 1.0, 10.0, 1000.0])
@pytest.mark.parametrize("tilt", [0.0, 60.0])
def test_radiance_is_invariant_along_a_ray(distance, tilt):
    """A radiance meter at any distance from a uniform Lambertian emitter, looking at it from
    any direction, reads its radiance L (noise-free: every sample sees L)."""
    light = {"type": "rectangle", "to_world": Transform.scale([1e4, 1e4, 1.0]), "emitter": emitter(COLOUR)}
    t = math.radians(tilt)
    d = np.array([math.sin(t), 0.0, -math.cos(t)])
    meter = {"type": "radiancemeter", "origin": list(-d * distance), "direction": list(d), "film": PIXEL}
    m = measure(pbr.load_dict({"type": "scene", "integrator": {"type": "direct"}, "light": light,
                               "meter": meter}), spp=64)
    assert m.quantity == "radiance"
    assert_reads(m, COLOUR)


# ---------------------------------------------------------------- power and photometry

@pytest.mark.slow
def test_power_of_a_disk_light_through_an_enclosing_sphere():
    """Φ = π L A leaves a one-sided disk light; a black sphere of radius R around it, its
    normals inwards, receives all of it: Ē · 4π R² = Φ."""
    L, r, R = COLOUR, 0.3, 2.0
    light = {"type": "disk", "to_world": Transform.rotate([1, 0, 0], 30) @ Transform.scale(r),
             "emitter": emitter(L)}
    shell = {"type": "sphere", "radius": R, "flip_normals": True, "bsdf": BLACK,
             "sensor": {"type": "irradiancemeter", "film": PIXEL}}
    scene = scene_with(light, shell)
    phi = radiant_power(scene.shapes[0].emitter)
    np.testing.assert_allclose(phi.rgb, math.pi * L * math.pi * r * r, rtol=1e-6)
    m = measure(scene, spp=1 << 19, seed=6)
    area = 4 * math.pi * R * R
    assert np.all(np.abs(m.rgb * area - phi.rgb) <= 3 * m.rgb_stderr * area + ROUNDING * phi.rgb), (m, phi)
    assert phi.photometric == pytest.approx(K_M * phi.Y) and phi.photometric_unit == "lm"


def test_power_of_a_point_light_through_an_enclosing_sphere():
    """Φ = 4π I: facing the light at distance R the irradiance is E = I/R² (read off a white
    plate, L = E/π), so a sphere of radius R around it receives E · 4π R² = Φ."""
    I = COLOUR
    phi = radiant_power(point_light_plate(I, [0.0, 0.0, 2.0]).emitters[0])
    np.testing.assert_allclose(phi.rgb, 4 * math.pi * I, rtol=1e-6)
    m = measure(point_light_plate(I, [0.0, 0.0, 2.0]), spp=16)
    np.testing.assert_allclose(math.pi * m.rgb * 4 * math.pi * 2.0 ** 2, phi.rgb, rtol=ROUNDING)


@pytest.mark.slow
def test_photometric_units():
    """1 W/(m²·sr) of white (R = G = B) light is 683 cd/m²; its irradiance in lux is 683 E."""
    white = {"type": "rectangle", "to_world": Transform.scale([1e4, 1e4, 1.0]), "emitter": emitter([1, 1, 1])}
    rm = {"type": "radiancemeter", "origin": [0, 0, 1.0], "direction": [0, 0, -1.0], "film": PIXEL}
    m = measure(pbr.load_dict({"type": "scene", "integrator": {"type": "direct"}, "light": white,
                               "meter": rm}), spp=16)
    assert m.luminance == pytest.approx(683.0, rel=1e-5) and m.photometric_unit == "cd/m²"
    with pytest.raises(ValueError, match="not irradiance"):
        m.illuminance
    light = {"type": "disk", "to_world": Transform.lookat([0, 0, 1.0], [0, 0, 0]), "emitter": emitter([1, 1, 1])}
    e = measure(scene_with(light, meter_at([0, 0, 0], [0, 0, 1])), spp=1 << 16, seed=7)
    assert e.illuminance == pytest.approx(K_M * e.Y) and e.photometric_unit == "lx"
    assert abs(e.illuminance - K_M * disk_on_axis(1.0, 1.0, 1.0)) <= 3 * e.photometric_stderr


def test_measure_errors():
    light = {"type": "rectangle", "emitter": emitter([1, 1, 1])}
    gaussian = {"type": "radiancemeter", "film": {**PIXEL, "rfilter": {"type": "gaussian"}}}
    with pytest.warns(UserWarning):
        scene = pbr.load_dict({"type": "scene", "light": light, "meter": gaussian})
    with pytest.raises(ValueError, match="box reconstruction filter"):
        measure(scene, spp=4)
    scene = pbr.load_dict({"type": "scene", "light": light,
                           "meter": {"type": "radiancemeter", "film": PIXEL}})
    with pytest.raises(ValueError, match="spp >= 2"):
        measure(scene, spp=1)
    with pytest.raises(IndexError, match="sensor index 3"):
        measure(scene, sensor=3, spp=4)


@pytest.mark.slow
def test_standard_error_matches_the_spread_of_repeated_measurements():
    """The reported se is the scatter of independent measurements: 24 seeds of a noisy reading
    (a meter under a disk light, hit with probability 1/5), their sample std within the χ²
    bounds for 23 degrees of freedom at 99.9 % (0.57 … 1.49 of se)."""
    light = {"type": "disk", "to_world": Transform.lookat([0, 0, 2.0], [0, 0, 0]), "emitter": emitter([1, 1, 1])}
    scene = scene_with(light, meter_at([0, 0, 0], [0, 0, 1]))
    ms = [measure(scene, spp=4096, seed=s) for s in range(24)]
    values = np.array([m.Y for m in ms])
    se = np.mean([m.Y_stderr for m in ms])
    ratio = values.std(ddof=1) / se
    assert 0.57 < ratio < 1.49, ratio
    # the seeds give different samples (an estimate is a hit count, so two seeds share one now
    # and then: about 1 % of pairs at 4096 samples of p = 1/5)
    assert len(np.unique(values)) >= 20, values


# ---------------------------------------------------------------- white furnace

DIFFUSE_WHITE = {"type": "diffuse", "reflectance": 1.0}
MIRROR = {"type": "conductor", "material": "none"}
# An energy-conserving configuration of each BSDF (albedo 1 from every direction), or the
# reason why it has none.
FURNACE = {
    "diffuse": DIFFUSE_WHITE,
    "twosided": {"type": "twosided", "bsdf": DIFFUSE_WHITE},
    "conductor": MIRROR,
    "dielectric": {"type": "dielectric", "int_ior": 1.5},
    "thindielectric": {"type": "thindielectric", "int_ior": 1.5},
    "null": {"type": "null"},
    "retarder": {"type": "retarder"},       # (RGB: no polarization state, all passes)
    "polarizer": "passes half of unpolarized light",
    "circular": "passes half of unpolarized light",
    # two-sided inside: a ray let through meets the sphere's inside, where a one-sided
    # diffuse absorbs all (Mitsuba too: test_one_sided_mask_absorbs_as_mitsubas)
    "mask": {"type": "mask", "opacity": 0.3, "bsdf": {"type": "twosided", "bsdf": DIFFUSE_WHITE}},
    "blendbsdf": {"type": "blendbsdf", "weight": 0.3, "bsdf_0": DIFFUSE_WHITE, "bsdf_1": MIRROR},
    # pbrt-v4's layered BSDFs: a smooth coat over a white base through a non-absorbing slab;
    # a slab of scatterers over a mirror (η + ik = 0 + 1.5i: relative to the coat 0 + 1i)
    "coateddiffuse": {"type": "coateddiffuse", "reflectance": 1.0, "albedo": 1.0, "thickness": 0.3,
                      "g": 0.3, "maxdepth": 400},
    "coatedconductor": {"type": "coatedconductor", "conductor_eta": 0.0, "conductor_k": 1.5,
                        "albedo": 1.0, "thickness": 0.5, "g": -0.3, "maxdepth": 400},
    "plastic": "Mitsuba's fitted internal diffuse Fresnel reflectance gives albedo ≈ 1.001, not 1",
    "roughconductor": "single-scattering microfacet model: energy lost to masking",
    "roughdielectric": "single-scattering microfacet model: energy lost to masking",
    "roughplastic": "single-scattering microfacet coating: energy lost to masking",
    "principled": "microfacet lobes (single scattering) lose energy",
    "principledthin": "microfacet lobes (single scattering) lose energy",
    "phong": "the cosine-lobe normalisation ignores the horizon: albedo < 1",
    "pplastic": "single-scattering microfacet coating: energy lost to masking",
    "hair": "absorbing fibres with a fitted lobe model",
    "measured": "tabulated measured reflectance",
    "measured_polarized": "tabulated measured reflectance (white: its test's furnace, M00 = 1/π)",
    "bumpmap": "perturbed shading normals are not energy-conserving",
    "normalmap": "perturbed shading normals are not energy-conserving",
}


def test_every_bsdf_is_classified_for_the_furnace():
    missing = sorted(set(registry.names("bsdf")) - set(FURNACE))
    assert not missing, (f"BSDFs {missing}: add an energy-conserving configuration, or the "
                         "reason there is none, to FURNACE in tests/test_radiometry.py")


# (the BSDFs with an energy-conserving configuration; test_every_bsdf_is_classified_for_the_
# furnace makes sure that every other one is classified, with its reason)
@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in registry.names("bsdf") if isinstance(FURNACE.get(n), dict)])
def test_white_furnace(name):
    """A sphere of an energy-conserving BSDF in a uniform environment of radiance 1 vanishes:
    every pixel is 1 (unbounded depth; Russian roulette is unbiased)."""
    m = measure(pbr.load_dict(furnace_dict(FURNACE[name])), spp=64, seed=8)
    assert_reads(m, [1.0, 1.0, 1.0])


def furnace_dict(bsdf):
    return {"type": "scene", "integrator": {"type": "path", "max_depth": -1},
            "env": {"type": "constant", "radiance": {"type": "rgb", "value": 1.0}},
            "ball": {"type": "sphere", "radius": 1.0, "bsdf": bsdf},
            "camera": {"type": "perspective", "fov": 35.0,
                       "to_world": Transform.lookat([0.0, -1.0, 3.5], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
                       "film": {"type": "hdrfilm", "width": 16, "height": 16, "rfilter": {"type": "box"}}}}


@pytest.mark.slow
def test_one_sided_mask_absorbs_as_mitsubas():
    """Why FURNACE's mask wraps a two-sided diffuse: with a one-sided one, light let through
    the mask meets the sphere's inside and is absorbed, so the furnace reads below 1 (~0.87),
    in Mitsuba (256 spp; its standard error from the spread of its pixels, an upper bound)
    as in pbr."""
    import mitsuba as mi
    d = furnace_dict({"type": "mask", "opacity": 0.3, "bsdf": DIFFUSE_WHITE})
    m = measure(pbr.load_dict(d), spp=64, seed=8)
    previous = mi.variant()
    mi.set_variant("llvm_ad_rgb")
    try:
        d["camera"]["to_world"] = mi.ScalarTransform4f(d["camera"]["to_world"].matrix.tolist())
        img = np.array(mi.render(mi.load_dict(d), spp=256, seed=8), dtype=np.float64)[..., :3].reshape(-1, 3)
    finally:
        if previous is not None:
            mi.set_variant(previous)
    theirs, se = img.mean(axis=0), img.std(axis=0) / math.sqrt(len(img))
    print(f"one-sided mask furnace: pbr {m.rgb} ± {m.rgb_stderr}, Mitsuba {theirs} ± {se}")
    assert np.all(theirs < 1 - 10 * se), (theirs, se)
    assert np.all(np.abs(m.rgb - theirs) <= 3 * np.hypot(m.rgb_stderr, se)), (m, theirs, se)
