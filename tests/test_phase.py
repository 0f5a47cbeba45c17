"""Phase functions against Mitsuba 3.9.1 (sample, eval_pdf value by value) and the chi^2 test."""
import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.chi2 import ChiSquareTest, SphericalDomain
from pbr.errors import SceneError
from pbr.io.vol import write_vol
from pbr.media.interaction import MediumInteraction
from pbr.phase.base import PhaseFunctionContext

mi.set_variant("llvm_ad_rgb")


def sggx_matrices(n, seed, anisotropy=(1.0, 0.15, 0.02)):
    """n random SPD matrices R diag(anisotropy) R^T as rows (S_xx, S_yy, S_zz, S_xy, S_xz, S_yz)."""
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    s = q @ np.diag(anisotropy) @ np.transpose(q, (0, 2, 1))
    return np.stack([s[:, 0, 0], s[:, 1, 1], s[:, 2, 2], s[:, 0, 1], s[:, 0, 2], s[:, 1, 2]], axis=-1)


@pytest.fixture(scope="module")
def grids(tmp_path_factory):
    """.vol files: a 6-channel SGGX grid varying per cell, a uniform one, a blend weight grid."""
    d = tmp_path_factory.mktemp("phase_grids")
    write_vol(d / "sggx.vol", sggx_matrices(4 * 3 * 2, seed=7).reshape(2, 3, 4, 6))
    write_vol(d / "sggx_uniform.vol", np.broadcast_to(sggx_matrices(1, seed=3), (2, 2, 2, 6)))
    write_vol(d / "weight.vol", np.random.default_rng(2).uniform(0, 1, (3, 3, 3)))
    return d


def configs(grids):
    """name -> plugin dict (the same dict loads in pbr and Mitsuba)."""
    return {
        "isotropic": {"type": "isotropic"},
        "hg_0.7": {"type": "hg", "g": 0.7},
        "hg_-0.4": {"type": "hg", "g": -0.4},
        "hg_0": {"type": "hg", "g": 0.0},
        "hg_default": {"type": "hg"},
        "rayleigh": {"type": "rayleigh"},
        "tabphase": {"type": "tabphase", "values": "0.1, 0.5, 2.0, 0.3, 1.2"},
        "tabphase_zeros": {"type": "tabphase", "values": "0 0 1 3 0"},
        "blendphase": {"type": "blendphase", "weight": 0.3,
                       "a": {"type": "isotropic"}, "b": {"type": "hg", "g": 0.8}},
        "blendphase_grid": {"type": "blendphase",
                            "weight": {"type": "gridvolume", "filename": str(grids / "weight.vol")},
                            "first": {"type": "hg", "g": -0.5}, "second": {"type": "rayleigh"}},
        "sggx": {"type": "sggx", "S": {"type": "gridvolume", "filename": str(grids / "sggx.vol")}},
        "sggx_uniform": {"type": "sggx",
                         "S": {"type": "gridvolume", "filename": str(grids / "sggx_uniform.vol")}},
    }


NAMES = ["isotropic", "hg_0.7", "hg_-0.4", "hg_0", "hg_default", "rayleigh", "tabphase",
         "tabphase_zeros", "blendphase", "blendphase_grid", "sggx", "sggx_uniform"]


def random_unit(n, rng):
    v = rng.normal(size=(3, n))
    return (v / np.linalg.norm(v, axis=0)).astype(np.float32)


def interactions(n=5000, seed=0, fixed_wi=None):
    rng = np.random.default_rng(seed)
    wi, wo = random_unit(n, rng), random_unit(n, rng)
    if fixed_wi is not None:
        wi = np.ascontiguousarray(np.repeat(np.array(fixed_wi, dtype=np.float32)[:, None], n, axis=1))
    p = rng.uniform(0, 1, (3, n)).astype(np.float32)
    ours = MediumInteraction.at(jt.Array3f(p), jt.Array3f(wi))
    theirs = dr.zeros(mi.MediumInteraction3f, n)
    theirs.wi = mi.Vector3f(wi)
    theirs.sh_frame = mi.Frame3f(theirs.wi)
    theirs.p = mi.Point3f(p)
    theirs.t = 0
    return ours, theirs, wo, rng


@pytest.mark.parametrize("name", NAMES)
def test_eval_pdf_matches_mitsuba(grids, name):
    d = configs(grids)[name]
    ours, theirs = pbr.load_dict(d), mi.load_dict(d)
    a_mei, b_mei, wo, _ = interactions()
    val, pdf = ours.eval_pdf(PhaseFunctionContext(), a_mei, jt.Array3f(wo))
    mval, mpdf = theirs.eval_pdf(mi.PhaseFunctionContext(), b_mei, mi.Vector3f(wo))
    mpdf = np.broadcast_to(np.array(mpdf), pdf.numpy().shape)
    np.testing.assert_allclose(pdf.numpy(), mpdf, rtol=2e-5, atol=1e-7)
    np.testing.assert_allclose(val.numpy(), np.broadcast_to(np.array(mval), val.numpy().shape),
                               rtol=2e-5, atol=1e-7)
    assert np.all(pdf.numpy() >= 0) and np.any(pdf.numpy() > 0)


@pytest.mark.parametrize("name", NAMES)
def test_sample_matches_mitsuba(grids, name):
    d = configs(grids)[name]
    ours, theirs = pbr.load_dict(d), mi.load_dict(d)
    # sggx: Mitsuba's sampling is right only in an axis-aligned frame (see pbr/phase/sggx.py)
    a_mei, b_mei, _, rng = interactions(seed=1, fixed_wi=(0, 0, 1) if name.startswith("sggx") else None)
    n = dr.width(a_mei.p)
    u1 = rng.uniform(0, 1, n).astype(np.float32)
    u2 = rng.uniform(0, 1, (2, n)).astype(np.float32)
    wo, w, pdf = ours.sample(PhaseFunctionContext(), a_mei, jt.Float(u1), jt.Array2f(u2))
    mwo, mw, mpdf = theirs.sample(mi.PhaseFunctionContext(), b_mei, mi.Float(u1), mi.Point2f(u2))
    wo, mwo = wo.numpy(), np.array(mwo)
    pdf, mpdf = pdf.numpy(), np.broadcast_to(np.array(mpdf), (n,))
    w, mw = w.numpy(), np.broadcast_to(np.array(mw), (3, n))
    # Directions: float32 through sqrt/cbrt near cos = +-1 and the SGGX eigen-solve; 2e-4 covers
    # the ~1e-5 differences of fma order, 1e-3 the sggx normal for nearly singular projections.
    tol = 1e-3 if name.startswith("sggx") else 2e-4
    close = np.all(np.abs(wo - mwo) <= tol, axis=0)
    assert close.mean() > 0.999, (name, np.argwhere(~close)[:5].ravel(), wo[:, ~close][:, :3], mwo[:, ~close][:, :3])
    np.testing.assert_allclose(pdf[close], mpdf[close], rtol=2e-3 if name.startswith("sggx") else 1e-4, atol=1e-6)
    np.testing.assert_allclose(w[:, close], mw[:, close], rtol=2e-3, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(wo, axis=0), 1, atol=1e-5)


@pytest.mark.parametrize("name", NAMES)
def test_eval_equals_pdf_and_sample_weight(grids, name):
    """value == pdf for every model; sample's pdf is eval's pdf at the sampled direction and its
    weight is value / pdf."""
    ph = pbr.load_dict(configs(grids)[name])
    a_mei, _, _, rng = interactions(2000, seed=2)
    n = dr.width(a_mei.p)
    u1 = jt.Float(rng.uniform(0, 1, n).astype(np.float32))
    u2 = jt.Array2f(rng.uniform(0, 1, (2, n)).astype(np.float32))
    wo, w, pdf = ph.sample(PhaseFunctionContext(), a_mei, u1, u2)
    val, pdf_eval = ph.eval_pdf(PhaseFunctionContext(), a_mei, wo)
    np.testing.assert_allclose(val.numpy(), np.broadcast_to(pdf_eval.numpy(), (3, n)), rtol=1e-6)
    np.testing.assert_allclose(pdf.numpy(), pdf_eval.numpy(), rtol=2e-3, atol=1e-6)
    np.testing.assert_allclose(w.numpy(), val.numpy() / pdf_eval.numpy(), rtol=2e-3)


WI = [(0.0, 0.0, 1.0), (0.48, -0.6, 0.64), (-0.8, 0.0, -0.6)]
CHI2_NAMES = ["isotropic", "hg_0.7", "hg_-0.4", "hg_0", "rayleigh", "tabphase", "tabphase_zeros",
              "blendphase", "blendphase_grid", "sggx_uniform"]


@pytest.mark.slow
@pytest.mark.parametrize("wi", WI)
@pytest.mark.parametrize("name", CHI2_NAMES)
def test_sampling_chi2(grids, name, wi):
    ph = pbr.load_dict(configs(grids)[name])
    p = jt.Array3f(0.3, 0.6, 0.45)
    ctx = PhaseFunctionContext()

    def mei(n):
        return MediumInteraction.at(p, jt.Array3f(*wi) + dr.zeros(jt.Array3f, n))

    def sample(u):
        u1, u2 = u
        return ph.sample(ctx, mei(dr.width(u1)), u1, u2)[0]

    def pdf(wo):
        return ph.eval_pdf(ctx, mei(dr.width(wo)), wo)[1]

    test = ChiSquareTest(SphericalDomain(), sample, pdf, sample_dim=3, sample_count=1_000_000, res=61)
    assert test.run(test_count=len(CHI2_NAMES) * len(WI)), "\n".join(test.messages)


def test_mitsuba_sggx_sampling_fails_chi2_off_axis(grids):
    """The deviation documented in pbr/phase/sggx.py: for a tilted wi, Mitsuba's samples do not
    follow its own pdf (pbr's pass the same test in test_sampling_chi2)."""
    ph = mi.load_dict(configs(grids)["sggx_uniform"])
    wi = WI[1]

    def mei(n):
        m = dr.zeros(mi.MediumInteraction3f, n)
        m.wi = mi.Vector3f(*wi)
        m.sh_frame = mi.Frame3f(m.wi)
        m.p = mi.Point3f(0.3, 0.6, 0.45)
        return m

    def sample(u):
        u1, u2 = u
        wo = ph.sample(mi.PhaseFunctionContext(), mei(dr.width(u1)), mi.Float(u1.numpy()),
                       mi.Point2f(u2.numpy()))[0]
        return jt.Array3f(np.array(wo))

    def pdf(wo):
        return jt.Float(np.array(ph.eval_pdf(mi.PhaseFunctionContext(), mei(dr.width(wo)),
                                             mi.Vector3f(wo.numpy()))[1]))

    test = ChiSquareTest(SphericalDomain(), sample, pdf, sample_dim=3, sample_count=200_000, res=41)
    assert not test.run(), "\n".join(test.messages)
    assert test.p_value < 1e-12


def test_blendphase_components(grids):
    """A context naming a component samples and evaluates that phase alone, weighted."""
    ph = pbr.load_dict(configs(grids)["blendphase"])
    mph = mi.load_dict(configs(grids)["blendphase"])
    a_mei, b_mei, wo, _ = interactions(500, seed=4)
    for component in (0, 1):
        ctx = PhaseFunctionContext(component=component)
        mctx = mi.PhaseFunctionContext()
        mctx.component = component
        _, pdf = ph.eval_pdf(ctx, a_mei, jt.Array3f(wo))
        _, mpdf = mph.eval_pdf(mctx, b_mei, mi.Vector3f(wo))
        np.testing.assert_allclose(pdf.numpy(), np.broadcast_to(np.array(mpdf), pdf.numpy().shape), rtol=2e-5)
    assert ph.component_count() == mph.component_count() == 2
    assert ph.flags == mph.flags()


@pytest.mark.parametrize("name", NAMES)
def test_flags_match_mitsuba(grids, name):
    d = configs(grids)[name]
    ours, theirs = pbr.load_dict(d), mi.load_dict(d)
    assert ours.flags == theirs.flags()
    assert ours.component_count() == theirs.component_count()


def test_sggx_projected_area_matches_mitsuba(grids):
    d = configs(grids)["sggx"]
    ours, theirs = pbr.load_dict(d), mi.load_dict(d)
    a_mei, b_mei, _, _ = interactions(2000, seed=5)
    np.testing.assert_allclose(ours.projected_area(a_mei).numpy(), np.array(theirs.projected_area(b_mei)),
                               rtol=1e-5)


BAD = {
    "hg_g_1": ({"type": "hg", "g": 1.0}, "open interval"),
    "hg_g_nan": ({"type": "hg", "g": float("nan")}, "finite"),
    "tab_one_value": ({"type": "tabphase", "values": "1"}, "at least two"),
    "tab_negative": ({"type": "tabphase", "values": "1, -1, 2"}, ">= 0"),
    "tab_zero": ({"type": "tabphase", "values": "0, 0, 0"}, "no probability mass"),
    "tab_text": ({"type": "tabphase", "values": "1, x, 2"}, "'x'"),
    "blend_one": ({"type": "blendphase", "weight": 0.5, "a": {"type": "isotropic"}}, "exactly two"),
    "blend_no_weight": ({"type": "blendphase", "a": {"type": "isotropic"}, "b": {"type": "rayleigh"}},
                        "weight"),
    "sggx_const": ({"type": "sggx", "S": {"type": "constvolume", "value": 0.5}}, "6 channels"),
}


@pytest.mark.parametrize("case", BAD)
def test_bad_parameters(case):
    d, message = BAD[case]
    with pytest.raises(SceneError) as e:
        pbr.load_dict(d)
    assert message in str(e.value) and d["type"] in str(e.value), str(e.value)
