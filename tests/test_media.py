"""Media (homogeneous, heterogeneous) against Mitsuba 3.9.1: sample_interaction, coefficients,
majorant, transmittance, extent; the free-flight sampling's chi^2 test; bad input."""
import math

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.chi2 import ChiSquareTest, PlanarDomain
from pbr.errors import SceneError
from pbr.io.vol import write_vol
from pbr.ray import Ray

mi.set_variant("llvm_ad_rgb")

RTOL, ATOL = 1e-4, 1e-5   # float32 distances (log, slab test) computed in different orders


@pytest.fixture(scope="module")
def vols(tmp_path_factory):
    d = tmp_path_factory.mktemp("media_grids")
    rng = np.random.default_rng(11)
    z, y, x = np.meshgrid(*(np.linspace(-1, 1, k) for k in (6, 7, 8)), indexing="ij")
    blob = np.exp(-3 * (x ** 2 + y ** 2 + z ** 2)) + 0.1 * rng.uniform(0, 1, x.shape)
    write_vol(d / "density.vol", blob)
    write_vol(d / "density_rgb.vol", np.stack([blob, 0.5 * blob, 2 * blob], axis=-1), (-1, -0.5, 0), (1, 0.5, 2))
    write_vol(d / "albedo.vol", rng.uniform(0.2, 0.95, (4, 4, 4, 3)))
    write_vol(d / "sggx.vol", np.broadcast_to([1.0, 0.35, 0.32, 0.52, 0.44, 0.2], (2, 2, 2, 6)))
    write_vol(d / "negative.vol", blob - 0.5)
    write_vol(d / "bright.vol", 1 + blob)
    return d


def configs(vols):
    grid = {"type": "gridvolume", "filename": str(vols / "density.vol")}
    return {
        "homogeneous_default": {"type": "homogeneous"},
        "homogeneous_rgb": {"type": "homogeneous", "sigma_t": {"type": "rgb", "value": [0.5, 1.0, 0.25]},
                            "albedo": {"type": "rgb", "value": [0.9, 0.5, 0.7]}, "scale": 2.5,
                            "phase": {"type": "hg", "g": 0.6}},
        "homogeneous_albedo_grid": {"type": "homogeneous", "sigma_t": 1.5,
                                    "albedo": {"type": "gridvolume", "filename": str(vols / "albedo.vol")}},
        "homogeneous_sggx": {"type": "homogeneous", "sigma_t": 2.0, "albedo": 0.8,
                             "phase": {"type": "sggx", "S": {"type": "gridvolume",
                                                              "filename": str(vols / "sggx.vol")}}},
        "heterogeneous_grid": {"type": "heterogeneous", "sigma_t": grid, "albedo": 0.9, "scale": 4.0},
        "heterogeneous_rgb": {"type": "heterogeneous", "scale": 1.5,
                              "sigma_t": {"type": "gridvolume", "filename": str(vols / "density_rgb.vol"),
                                          "use_grid_bbox": True},
                              "albedo": {"type": "gridvolume", "filename": str(vols / "albedo.vol")}},
        "heterogeneous_to_world": {"type": "heterogeneous", "sigma_t": dict(
            grid, to_world=mi.ScalarTransform4f().translate([-0.5, 0.2, 0.1]).rotate([0, 0, 1], 25).scale(1.5),
            filter_type="nearest"), "albedo": {"type": "rgb", "value": [0.3, 0.6, 0.9]}},
        "heterogeneous_const": {"type": "heterogeneous", "sigma_t": 1.5, "albedo": 0.7},
        "heterogeneous_max_value": {"type": "heterogeneous", "sigma_t": dict(grid, max_value=3.0)},
        "heterogeneous_sggx": {"type": "heterogeneous", "sigma_t": grid, "albedo": 0.8,
                               "phase": {"type": "sggx", "S": {"type": "gridvolume",
                                                                "filename": str(vols / "sggx.vol")}}},
    }


NAMES = ["homogeneous_default", "homogeneous_rgb", "homogeneous_albedo_grid", "homogeneous_sggx",
         "heterogeneous_grid", "heterogeneous_rgb", "heterogeneous_to_world", "heterogeneous_const",
         "heterogeneous_max_value", "heterogeneous_sggx"]


def rays(n=4000, seed=0):
    """Rays from around the unit cube through it (and some missing it), maxt partly finite."""
    rng = np.random.default_rng(seed)
    o = rng.uniform(-1.5, 2.5, (3, n)).astype(np.float32)
    target = rng.uniform(-0.2, 1.2, (3, n))
    d = target - o
    d = (d / np.linalg.norm(d, axis=0)).astype(np.float32)
    maxt = np.where(rng.uniform(size=n) < 0.5, np.float32(np.finfo(np.float32).max),
                    rng.uniform(0.1, 4.0, n)).astype(np.float32)
    ours = Ray(jt.Array3f(o), jt.Array3f(d), jt.Float(maxt))
    theirs = mi.Ray3f(mi.Point3f(o), mi.Vector3f(d))
    theirs.maxt = mi.Float(maxt)
    return ours, theirs, rng


def spectrum(a, n):
    a = np.array(a, dtype=np.float64)
    return np.broadcast_to(a.reshape(3, -1) if a.size % 3 == 0 and a.size > 1 else a, (3, n))


def floats(a, n):
    return np.broadcast_to(np.array(a).reshape(-1), (n,))


@pytest.mark.parametrize("name", NAMES)
def test_sample_interaction_matches_mitsuba(vols, name):
    d = configs(vols)[name]
    ours, theirs = pbr.load_dict(d), mi.load_dict(d)
    assert ours.is_homogeneous == theirs.is_homogeneous()
    assert ours.has_spectral_extinction == theirs.has_spectral_extinction()
    assert ours.use_emitter_sampling() == theirs.use_emitter_sampling()
    a_ray, b_ray, rng = rays()
    n = dr.width(a_ray.d)
    u = rng.uniform(0, 1, n).astype(np.float32)
    channel = rng.integers(0, 3, n).astype(np.uint32)
    a = ours.sample_interaction(a_ray, jt.Float(u), jt.UInt32(channel))
    b = theirs.sample_interaction(b_ray, mi.Float(u), mi.UInt32(channel), True)

    at, bt = a.t.numpy(), floats(b.t, n)
    valid = np.isfinite(bt)
    assert 0.2 < valid.mean() < 0.98, valid.mean()          # both outcomes are exercised
    agree = np.isfinite(at) == valid
    assert agree.mean() > 0.999, agree.mean()                # t ~ maxt may round either way
    both = agree & valid
    np.testing.assert_allclose(at[both], bt[both], rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(a.mint.numpy()[agree], floats(b.mint, n)[agree], rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(a.p.numpy()[:, both], spectrum(b.p, n)[:, both], rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(a.wi.numpy(), spectrum(b.wi, n), atol=0)
    np.testing.assert_allclose(a.combined_extinction.numpy(), spectrum(b.combined_extinction, n), rtol=1e-6)
    # coefficients at the collisions (float32 lookups at points that differ by ~1e-6)
    for field in ("sigma_s", "sigma_n", "sigma_t"):
        ours_c, theirs_c = getattr(a, field).numpy()[:, both], spectrum(getattr(b, field), n)[:, both]
        np.testing.assert_allclose(ours_c, theirs_c, rtol=1e-3, atol=1e-4, err_msg=field)
    # the majorant and the transmittance/pdf pair
    np.testing.assert_allclose(ours.get_majorant(a).numpy(), spectrum(theirs.get_majorant(b), n), rtol=1e-6)
    si_t = rng.uniform(0, 3, n).astype(np.float32)
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.t = mi.Float(si_t)
    tr, pdf = ours.transmittance_eval_pdf(a, jt.Float(si_t))
    mtr, mpdf = theirs.transmittance_eval_pdf(b, si, True)
    np.testing.assert_allclose(tr.numpy()[:, agree], spectrum(mtr, n)[:, agree], rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(pdf.numpy()[:, agree], spectrum(mpdf, n)[:, agree], rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize("name", NAMES)
def test_scattering_coefficients_at_points(vols, name):
    """get_scattering_coefficients at the same points (random, inside and around the extent)."""
    d = configs(vols)[name]
    ours, theirs = pbr.load_dict(d), mi.load_dict(d)
    a_ray, b_ray, rng = rays(3000, seed=3)
    a = ours.sample_interaction(a_ray, jt.Float(np.full(3000, 0.3, np.float32)), jt.UInt32(0))
    b = theirs.sample_interaction(b_ray, mi.Float(np.full(3000, 0.3, np.float32)), mi.UInt32(0), True)
    p = rng.uniform(-0.5, 1.5, (3, 3000)).astype(np.float32)
    a.p, b.p = jt.Array3f(p), mi.Point3f(p)
    ac = ours.get_scattering_coefficients(a, jt.Bool(np.ones(3000, bool)))
    bc = theirs.get_scattering_coefficients(b, True)
    for name_c, x, y in zip(("sigma_s", "sigma_n", "sigma_t"), ac, bc):
        np.testing.assert_allclose(x.numpy(), spectrum(y, 3000), rtol=2e-5, atol=2e-6, err_msg=name_c)


@pytest.mark.parametrize("name", ["heterogeneous_grid", "heterogeneous_rgb", "heterogeneous_to_world",
                                  "heterogeneous_const"])
def test_intersect_aabb_matches_mitsuba(vols, name):
    d = configs(vols)[name]
    ours, theirs = pbr.load_dict(d), mi.load_dict(d)
    a_ray, b_ray, _ = rays(seed=5)
    hit, mint, maxt = ours.intersect_aabb(a_ray)
    mhit, mmint, mmaxt = theirs.intersect_aabb(b_ray)
    hit, mhit = hit.numpy(), np.array(mhit)
    assert (hit == mhit).mean() > 0.999 and 0.2 < hit.mean() < 0.95
    both = hit & mhit
    np.testing.assert_allclose(mint.numpy()[both], np.array(mmint)[both], rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(maxt.numpy()[both], np.array(mmaxt)[both], rtol=1e-5, atol=1e-5)


def test_majorant_values(vols):
    """Heterogeneous: scale x grid max (or max_value), every channel; homogeneous: scale x sigma_t."""
    c = configs(vols)
    grid_max = float(np.fromfile(vols / "density.vol", dtype="<f4", offset=48).max())
    for name, expected in (("heterogeneous_grid", 4.0 * grid_max), ("heterogeneous_max_value", 3.0),
                           ("heterogeneous_const", 1.5), ("homogeneous_rgb", [1.25, 2.5, 0.625])):
        m = pbr.load_dict(c[name])
        mei = m.sample_interaction(rays(10)[0], jt.Float(0.5), jt.UInt32(0))
        np.testing.assert_allclose(m.get_majorant(mei).numpy(), spectrum(expected, 10), rtol=1e-6)


class SegmentDomain(PlanarDomain):
    """(t, v) with t the sampled distance; t = inf (no collision before maxt) is the null point."""

    def is_null(self, p):
        return ~dr.isfinite(p.x)


@pytest.mark.parametrize("name,channel", [("homogeneous_rgb", 0), ("homogeneous_rgb", 1),
                                          ("homogeneous_rgb", 2), ("heterogeneous_grid", 0),
                                          ("heterogeneous_rgb", 2)])
def test_free_flight_sampling_chi2(vols, name, channel):
    """Distances are exponential in the majorant of the chosen channel, from mint to maxt:
    pdf(t) = m exp(-m (t - mint)) on [mint, maxt], the rest of the mass 'no collision'."""
    medium = pbr.load_dict(configs(vols)[name])
    o, dvec, maxt = (-0.5, 0.4, 0.55), (1.0, 0.1, 0.05), 1.2
    dvec = tuple(float(c) for c in np.array(dvec) / np.linalg.norm(dvec))
    ray = Ray(jt.Array3f(*o), jt.Array3f(*dvec), jt.Float(maxt))
    hit, near, far = medium.intersect_aabb(ray)
    mint = max(0.0, float(near.numpy()[0]))
    end = min(maxt, float(far.numpy()[0]))
    assert hit.numpy()[0] and end > mint
    m = float(medium.get_majorant(medium.sample_interaction(ray, jt.Float(0.5), jt.UInt32(channel)))
              .numpy()[channel, 0])
    assert 0.3 < m * (end - mint) < 5        # both collisions and escapes are common

    def sample(u):
        n = dr.width(u)
        r = Ray(jt.Array3f(*o) + dr.zeros(jt.Array3f, n), jt.Array3f(*dvec) + dr.zeros(jt.Array3f, n),
                dr.full(jt.Float, maxt, n))
        mei = medium.sample_interaction(r, u.x, dr.full(jt.UInt32, channel, n))
        return jt.Array2f(mei.t, u.y)

    def pdf(p):
        t = p.x
        inside = (t >= mint) & (t <= end)
        return dr.select(inside, m * dr.exp(-m * (t - mint)), 0.0)

    test = ChiSquareTest(SegmentDomain(((mint, 0.0), (end, 1.0))), sample, pdf, sample_count=500_000,
                         res=40, defective=True)
    assert test.run(test_count=5), "\n".join(test.messages)
    escaped = test.missing / test.sample_count
    expected = math.exp(-m * (end - mint))
    assert abs(escaped - expected) < 3 * math.sqrt(expected * (1 - expected) / test.sample_count) + 1e-4


def test_sigma_a_sigma_s_equal_sigma_t_albedo():
    a = pbr.load_dict({"type": "homogeneous", "sigma_a": {"type": "rgb", "value": [0.2, 0.5, 1.0]},
                       "sigma_s": {"type": "rgb", "value": [0.8, 0.5, 0.0]}})
    b = mi.load_dict({"type": "homogeneous", "sigma_t": 1.0, "albedo": {"type": "rgb", "value": [0.8, 0.5, 0.0]}})
    ray, mray, _ = rays(200)
    mei = a.sample_interaction(ray, jt.Float(0.4), jt.UInt32(0))
    mmei = b.sample_interaction(mray, mi.Float(0.4), mi.UInt32(0), True)
    for x, y in zip(a.get_scattering_coefficients(mei), b.get_scattering_coefficients(mmei, True)):
        np.testing.assert_allclose(x.numpy(), spectrum(y, 200), rtol=1e-6)


def test_default_phase_is_isotropic_and_nested_phase_is_used(vols):
    assert type(pbr.load_dict({"type": "homogeneous"}).phase_function()).__name__ == "IsotropicPhase"
    m = pbr.load_dict(configs(vols)["homogeneous_rgb"])
    assert type(m.phase_function()).__name__ == "HGPhase" and m.phase.g_value == 0.6


def test_xml_medium(tmp_path, vols):
    (tmp_path / "m.xml").write_text(f"""<medium version="3.0.0" type="heterogeneous">
        <volume type="gridvolume" name="sigma_t"><string name="filename" value="{vols / 'density.vol'}"/></volume>
        <rgb name="albedo" value="0.9, 0.8, 0.7"/>
        <float name="scale" value="2"/>
        <phase type="blendphase"><float name="weight" value="0.25"/>
            <phase type="isotropic"/><phase type="hg"><float name="g" value="0.3"/></phase></phase>
    </medium>""")
    ours, theirs = pbr.load_file(tmp_path / "m.xml"), mi.load_file(str(tmp_path / "m.xml"))
    a_ray, b_ray, _ = rays(500)
    a = ours.sample_interaction(a_ray, jt.Float(0.5), jt.UInt32(1))
    b = theirs.sample_interaction(b_ray, mi.Float(0.5), mi.UInt32(1), True)
    ok = np.isfinite(a.t.numpy()) & np.isfinite(np.array(b.t))
    np.testing.assert_allclose(a.sigma_s.numpy()[:, ok], np.array(b.sigma_s)[:, ok], rtol=1e-3, atol=1e-4)
    assert ours.phase.flags == theirs.phase_function().flags()


BAD = {
    "negative_sigma_t": ({"type": "homogeneous", "sigma_t": -1.0}, "'sigma_t' must be >= 0"),
    "nan_sigma_t": ({"type": "homogeneous", "sigma_t": float("nan")}, "finite"),
    "albedo_above_1": ({"type": "homogeneous", "albedo": 1.2}, "must lie in [0, 1]"),
    "albedo_rgb_above_1": ({"type": "heterogeneous", "albedo": {"type": "rgb", "value": [0.5, 1.1, 0.5]}},
                           "[0, 1]"),
    "negative_sigma_a": ({"type": "homogeneous", "sigma_a": -0.1, "sigma_s": 1.0}, "'sigma_a' must be >= 0"),
    "mixed_forms": ({"type": "homogeneous", "sigma_a": 0.1, "sigma_s": 1.0, "albedo": 0.5}, "not both"),
    "negative_scale": ({"type": "heterogeneous", "scale": -1.0}, "'scale' must be >= 0"),
    "two_phases": ({"type": "homogeneous", "a": {"type": "isotropic"}, "b": {"type": "rayleigh"}},
                   "single phase function"),
}


@pytest.mark.parametrize("case", BAD)
def test_bad_input(case):
    d, message = BAD[case]
    with pytest.raises(SceneError) as e:
        pbr.load_dict(d)
    assert message in str(e.value) and d["type"] in str(e.value), str(e.value)


@pytest.mark.parametrize("file,message", [("negative.vol", "'sigma_t' must be >= 0"),
                                          ("bright.vol", "must lie in [0, 1]")])
def test_bad_grid_values_name_the_file_and_medium(vols, file, message):
    name = "sigma_t" if file == "negative.vol" else "albedo"
    d = {"type": "heterogeneous", name: {"type": "gridvolume", "filename": str(vols / file)}}
    with pytest.raises(SceneError) as e:
        pbr.load_dict(d)
    text = str(e.value)
    assert message in text and str(vols / file) in text and "heterogeneous" in text, text


def test_homogeneous_rejects_spatially_varying_sigma_t(vols):
    with pytest.raises(SceneError, match="heterogeneous"):
        pbr.load_dict({"type": "homogeneous",
                       "sigma_t": {"type": "gridvolume", "filename": str(vols / "density.vol")}})


@dr.syntax
def ratio_tracking(medium, o, d, maxt, rng):
    """Ratio-tracking transmittance along o + t d, t in [0, maxt], against channel 0's majorant:
    the API as a volumetric integrator uses it, inside a symbolic loop."""
    tr = dr.full(jt.Float, 1.0, dr.width(o))
    active = dr.full(jt.Bool, True, dr.width(o))
    while active:
        mei = medium.sample_interaction(Ray(o, d, maxt), rng.next_float32(), jt.UInt32(0), active)
        active &= mei.is_valid()
        if active:
            tr *= mei.sigma_n[0] / mei.combined_extinction[0]
            maxt -= mei.t
            o = jt.Array3f(mei.p)
    return tr


@pytest.mark.parametrize("name", ["heterogeneous_grid", "heterogeneous_to_world", "homogeneous_rgb"])
def test_ratio_tracking_in_symbolic_loop_gives_beer_lambert(vols, name):
    """E[ratio tracking] = exp(-integral of sigma_t), the integral by fine quadrature of the volume
    (homogeneous: no null collisions, so the estimate is 0 or 1 with mean exp(-sigma_t L))."""
    medium = pbr.load_dict(configs(vols)[name])
    o, d, length = np.array([-0.3, 0.45, 0.5]), np.array([1.0, 0.15, -0.05]), 1.6
    d /= np.linalg.norm(d)
    n = 200_000
    rng = jt.PCG32(n, dr.arange(jt.UInt64, n))
    origin = jt.Array3f(*(float(c) for c in o)) + dr.zeros(jt.Array3f, n)
    direction = jt.Array3f(*(float(c) for c in d)) + dr.zeros(jt.Array3f, n)
    tr = ratio_tracking(medium, origin, direction, dr.full(jt.Float, length, n), rng).numpy()

    _, near, far = medium.intersect_aabb(Ray(jt.Array3f(*(float(c) for c in o)),
                                             jt.Array3f(*(float(c) for c in d)), jt.Float(length)))
    t0, t1 = max(0.0, float(near.numpy()[0])), min(length, float(far.numpy()[0]))
    t = np.linspace(t0, t1, 200_001)
    p = o[:, None] + d[:, None] * t[None, :]
    mei = medium.sample_interaction(Ray(jt.Array3f(p.astype(np.float32)), jt.Array3f(d.astype(np.float32)),
                                        jt.Float(0.0)), jt.Float(0.5), jt.UInt32(0))
    mei.p = jt.Array3f(p.astype(np.float32))
    sigma_t = medium.get_scattering_coefficients(mei, jt.Bool(np.ones(t.size, bool)))[2].numpy()[0]
    tau = float(np.trapezoid(sigma_t, t))
    expected = math.exp(-tau)
    assert 0.02 < expected < 0.98, expected     # a test that can see both collisions and escapes
    stderr = tr.std() / math.sqrt(n)
    assert abs(tr.mean() - expected) < 3 * stderr, (tr.mean(), expected, stderr)


def test_medium_table_dispatches_by_index(vols):
    """MediumTable calls each lane's medium (and its phase function) by index; INVALID lanes get
    no collision and zero phase values; the results equal direct calls lane by lane."""
    from pbr.media.table import MediumTable
    from pbr.phase.base import PhaseFunctionContext
    c = configs(vols)
    media = [pbr.load_dict(c[k]) for k in ("homogeneous_rgb", "heterogeneous_grid", "heterogeneous_sggx")]
    table = MediumTable(media)
    ray, _, rng = rays(3000, seed=9)
    n = 3000
    index = rng.integers(0, 4, n).astype(np.uint32)
    index[index == 3] = 0xFFFFFFFF
    u = jt.Float(rng.uniform(0, 1, n).astype(np.float32))
    u2 = jt.Array2f(rng.uniform(0, 1, (2, n)).astype(np.float32))
    mei = table.sample_interaction(jt.UInt32(index), ray, u, 1)
    wo, w, pdf = table.phase_sample(PhaseFunctionContext(), mei, u, u2)
    val, pdf_eval = table.phase_eval_pdf(PhaseFunctionContext(), mei, wo)
    for i, m in enumerate(media):
        lanes = index == i
        ref = m.sample_interaction(ray, u, jt.UInt32(1))
        assert np.all(mei.medium.numpy()[lanes] == i)
        np.testing.assert_array_equal(mei.t.numpy()[lanes], ref.t.numpy()[lanes])
        np.testing.assert_array_equal(mei.sigma_t.numpy()[:, lanes], ref.sigma_t.numpy()[:, lanes])
        rwo, _, rpdf = m.phase.sample(PhaseFunctionContext(), ref, u, u2)
        np.testing.assert_array_equal(wo.numpy()[:, lanes], rwo.numpy()[:, lanes])
        np.testing.assert_array_equal(pdf.numpy()[lanes], rpdf.numpy()[lanes])
        assert table.is_homogeneous(jt.UInt32(index)).numpy()[lanes].all() == m.is_homogeneous
    none = index == 0xFFFFFFFF
    assert np.all(np.isinf(mei.t.numpy()[none])) and np.all(mei.medium.numpy()[none] == 0xFFFFFFFF)
    assert np.all(pdf_eval.numpy()[none] == 0) and np.all(val.numpy()[:, none] == 0)
    np.testing.assert_allclose(pdf_eval.numpy()[~none], pdf.numpy()[~none], rtol=2e-3, atol=1e-6)
