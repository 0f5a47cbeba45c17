"""The measured_polarized BSDF (Baek et al. 2020's .pbsdf files) against Mitsuba's plugin in
its RGB variant, on synthetic files pbr writes in the layout measured_polarized.cpp reads:
eval (both transport modes, NaN-marked invalid entries, negative intensities, wavelengths
between, on and outside the grid), pdf and sample for the same random numbers; eval against
the Rusinkiewicz angles for a pBRDF linear in them; a white furnace; sample() against pdf()
(χ²); bad files and a missing wavelength; the reference scene's file against its generator."""
import importlib.util
import math
from pathlib import Path

import pbr  # noqa: I001  (pbr before Mitsuba)
import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

from pbr import jit as jt
from pbr.bsdfs.base import BSDFContext, TransportMode
from pbr.chi2 import ChiSquareTest, SphericalDomain
from pbr.errors import SceneError
from pbr.io.tensorfile import write_tensor_file
from pbr.measure import measure
from test_bsdf_rough import chi2_pdf, chi2_sampler, sampling_slack
from test_bsdf_smooth import (assert_samples_match, direction, eval_pdf_both, local_si, pbr_flags, run_sample,
                              test_directions, uniforms)
from test_radiometry import assert_reads, furnace_dict

mi.set_variant("llvm_ad_rgb")

WVLS = (450, 500, 550, 600, 650)


def _axis(rng, n, lo, hi, regular):
    values = np.linspace(lo, hi, n) if regular or n == 1 else np.sort(rng.uniform(lo, hi, n))
    return values.astype(np.float32)[None]              # rank 2, as the data set stores them


def synthesize(sizes=(13, 7, 9), wvls=WVLS, seed=0, low=0.2, nan=0.0, regular=True):
    """A .pbsdf's fields: random Mueller matrices (M00 uniform in [low, low + 1)) on grids
    over φd ∈ [−π, π], θd, θh ∈ [0, π/2]; a fraction ``nan`` of the entries NaN."""
    rng = np.random.default_rng(seed)
    m = (rng.random((*sizes, len(wvls), 4, 4)) + low).astype(np.float32)
    m[rng.random(m.shape) < nan] = np.nan
    return {"phi_d": _axis(rng, sizes[0], -math.pi, math.pi, regular),
            "theta_d": _axis(rng, sizes[1], 0, math.pi / 2, regular),
            "theta_h": _axis(rng, sizes[2], 0, math.pi / 2, regular),
            "wvls": np.array(wvls, np.uint16), "M": m}


LAYOUTS = {
    "dataset-like": dict(),
    "irregular-nan-negative": dict(sizes=(9, 6, 8), wvls=(450, 560, 600), low=-0.3, nan=0.01, regular=False, seed=1),
    "single-phi-and-wavelength": dict(sizes=(1, 3, 4), wvls=(500,), seed=2),
}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("measured_polarized")
    paths = {}
    for name, kw in LAYOUTS.items():
        paths[name] = str(root / f"{name}.pbsdf")
        write_tensor_file(paths[name], synthesize(**kw))
    return paths


def both(path, wavelength=520.0, alpha=0.3):
    d = {"type": "measured_polarized", "filename": path, "wavelength": wavelength, "alpha_sample": alpha}
    return pbr.load_dict(d), mi.load_dict(d)


# -- against Mitsuba ---------------------------------------------------------------------------

def test_flags_match_mitsuba(files):
    ours, theirs = both(files["dataset-like"])
    assert ours.flags == pbr_flags(theirs.flags())


@pytest.mark.parametrize("mode", ["radiance", "importance"])
@pytest.mark.parametrize("layout, wavelength", [("dataset-like", 520.0), ("dataset-like", 550.0),
                                                ("irregular-nan-negative", 400.0),
                                                ("irregular-nan-negative", 583.5),
                                                ("irregular-nan-negative", 700.0),
                                                ("single-phi-and-wavelength", 610.0)])
def test_eval_pdf_match_mitsuba(files, layout, wavelength, mode):
    """Bit for bit in eval, NaNs where Mitsuba has them; pdf to 1e-6 relative."""
    ours, theirs = both(files[layout], wavelength)
    wi, wo = test_directions(20_000, 41), test_directions(20_000, 42)
    f_a, p_a, f_b, p_b = eval_pdf_both(ours, theirs, wi, wo, mode=mode)
    np.testing.assert_array_equal(f_a, f_b, err_msg="eval")
    np.testing.assert_allclose(p_a, p_b, rtol=1e-6, atol=1e-7, err_msg="pdf")
    up = (wi[2] > 0) & (wo[2] > 0)
    assert not np.any(f_a[:, ~up]) and not p_a[~up].any()
    assert np.mean(f_a[:, up] > 0) > 0.2 and np.all(p_a[up] > 0)
    nan = np.isnan(f_a[:, up])
    assert nan.any() == layout.startswith("irregular")
    if nan.any():                         # and negative intensities clamped to 0
        assert nan.mean() < 0.8 and np.any(f_a[:, up] == 0)


@pytest.mark.parametrize("layout", ["dataset-like", "single-phi-and-wavelength"])
@pytest.mark.parametrize("alpha", [0.05, 0.3])
def test_sample_matches_mitsuba(files, layout, alpha):
    """Same directions, pdfs and weights for the same random numbers (both lobes). The two
    GGX samplers' normals agree to |Δm| <= 1e-5/m_z (test_microfacet.py), so wo = 2(wi·m)m − wi
    to about 4e-5 and weights and pdfs within the rough BSDFs' slack; files with intensities
    away from 0, where a relative error would be magnified."""
    ours, theirs = both(files[layout], 560.0, alpha)
    wi = test_directions(20_000, 43)
    s1, s2 = uniforms(wi.shape[1], 44)
    a, b = run_sample(ours, theirs, wi, s1, s2)
    ggx = {"type": "roughconductor", "distribution": "ggx", "alpha": alpha}
    assert_samples_match(a, b, wo_atol=4e-5, rel_slack=sampling_slack(ggx, wi, a, alpha))
    cosine = (s1 < 0.1) & (wi[2] > 0)
    assert np.any(a["w"][:, cosine] > 0) and np.any(a["w"][:, ~cosine & (wi[2] > 0)] > 0)


def test_sample_with_nan_entries_matches_mitsuba(files):
    ours, theirs = both(files["irregular-nan-negative"], 583.5)
    wi = test_directions(20_000, 45)
    s1, s2 = uniforms(wi.shape[1], 46)
    a, b = run_sample(ours, theirs, wi, s1, s2)
    np.testing.assert_array_equal(np.isnan(a["w"]), np.isnan(b["w"]))
    np.testing.assert_allclose(a["pdf"], b["pdf"], rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(a["wo"], b["wo"], atol=1e-5)


def test_masked_lobe_is_black(files):
    ours, theirs = both(files["dataset-like"])
    wi, wo = test_directions(2_000, 47), test_directions(2_000, 48)
    f_a, p_a, f_b, p_b = eval_pdf_both(ours, theirs, wi, wo, mask=("DiffuseReflection",))
    s1, s2 = uniforms(wi.shape[1], 49)
    a, b = run_sample(ours, theirs, wi, s1, s2, mask=("DiffuseReflection",))
    assert not (f_a.any() or p_a.any() or a["w"].any() or f_b.any() or p_b.any() or b["w"].any())


# -- analytic: a pBRDF linear in its parameters ---------------------------------------------

COEFFS = np.array([0.7, 0.05, 0.2, -0.15, 0.3])      # 1, φd, θd, θh, λ/1000


def _linear_file(path):
    """M00 = c · (1, φd, θd, θh, λ/1000), which multilinear interpolation reproduces; the
    other Mueller elements large, to show they are not read."""
    f = synthesize(sizes=(5, 4, 6), wvls=(450, 550, 650))
    grids = np.meshgrid(f["phi_d"][0], f["theta_d"][0], f["theta_h"][0], f["wvls"] / 1000.0, indexing="ij")
    f["M"][:] = 100.0
    f["M"][..., 0, 0] = COEFFS[0] + sum(c * g for c, g in zip(COEFFS[1:], grids))
    write_tensor_file(path, f)


def _rusinkiewicz(i, o):
    """(φd, θd, θh) in float64, for (3, n) unit vectors."""
    h = (i + o) / np.linalg.norm(i + o, axis=0)
    n = np.array([0.0, 0.0, 1.0])[:, None]
    b = np.cross(n, h, axis=0)
    b /= np.linalg.norm(b, axis=0)
    t = np.cross(b, h, axis=0)
    t /= np.linalg.norm(t, axis=0)
    p = i - np.sum(i * h, axis=0) * h
    return (np.arctan2(np.sum(b * p, axis=0), np.sum(t * p, axis=0)),
            np.arccos(np.clip(np.sum(h * i, axis=0), -1, 1)), np.arccos(np.clip(h[2], -1, 1)))


@pytest.mark.parametrize("mode", [TransportMode.Radiance, TransportMode.Importance])
def test_eval_is_the_intensity_at_the_rusinkiewicz_angles(tmp_path, mode):
    """f cos θo = M00(φd, θd, θh, λ) cos θo with the angles of (wo, wi) for radiance and of
    (wi, wo) for importance (φd differs by π between them), away from the poles of φd."""
    _linear_file(tmp_path / "linear.pbsdf")
    bsdf = pbr.load_dict({"type": "measured_polarized", "filename": str(tmp_path / "linear.pbsdf"),
                          "wavelength": 512.0})
    wi, wo = test_directions(20_000, 50)[:, :20_000], test_directions(20_000, 51)[:, :20_000]
    wi[2], wo[2] = np.abs(wi[2]), np.abs(wo[2])
    f = np.array(bsdf.eval(BSDFContext(mode), local_si(wi), jt.Array3f(wo)))[0]
    i, o = (wo, wi) if mode == TransportMode.Radiance else (wi, wo)
    phi_d, theta_d, theta_h = _rusinkiewicz(i.astype(np.float64), o.astype(np.float64))
    expected = (COEFFS @ np.stack([np.ones_like(phi_d), phi_d, theta_d, theta_h, np.full_like(phi_d, 0.512)])) * wo[2]
    ok = (theta_h > 0.01) & (theta_d > 0.01) & (np.abs(np.abs(phi_d) - math.pi) > 1e-3)
    assert ok.mean() > 0.95
    np.testing.assert_allclose(f[ok], expected[ok], rtol=2e-5, atol=1e-6)


def test_white_furnace(tmp_path):
    """M00 = 1/π (a white Lambertian) in a uniform environment of radiance 1 vanishes, which
    the sampling weights f cos θo/pdf of the cosine and GGX mixture must sum to."""
    f = synthesize(sizes=(3, 4, 5), wvls=(450, 650))
    f["M"][..., 0, 0] = np.float32(1 / math.pi)
    write_tensor_file(tmp_path / "white.pbsdf", f)
    bsdf = {"type": "measured_polarized", "filename": str(tmp_path / "white.pbsdf"), "wavelength": 500.0,
            "alpha_sample": 0.2}
    assert_reads(measure(pbr.load_dict(furnace_dict(bsdf)), spp=256, seed=8), [1.0, 1.0, 1.0])   # ± 0.3 %


# -- χ²: sample() follows pdf() --------------------------------------------------------------

CHI2_CASES = [(0.9, 0.0, 0.1), (0.5, 1.3, 0.3), (0.15, -2.0, 0.5), (0.7, 0.4, 0.02)]


@pytest.mark.parametrize("cos_i, phi, alpha", CHI2_CASES)
def test_sample_follows_pdf_chi2(files, cos_i, phi, alpha):
    bsdf, _ = both(files["dataset-like"], alpha=alpha)
    wi, ctx = direction(cos_i, phi), BSDFContext()
    test = ChiSquareTest(SphericalDomain(), chi2_sampler(bsdf, wi, ctx), chi2_pdf(bsdf, wi, ctx),
                         sample_dim=3, sample_count=150_000, res=41, defective=True)
    assert test.run(test_count=len(CHI2_CASES)), "\n".join(test.messages)


def test_chi2_rejects_the_microfacet_lobe_alone(files):
    """Power: the pdf without its cosine part (renormalised) must fail."""
    bsdf, _ = both(files["dataset-like"], alpha=0.3)
    wi, ctx = direction(0.6, 0.5), BSDFContext()
    full = chi2_pdf(bsdf, wi, ctx)

    def cosine_free(wo):
        return (full(wo) - 0.1 * dr.maximum(wo.z, 0.0) / math.pi) / 0.9
    test = ChiSquareTest(SphericalDomain(), chi2_sampler(bsdf, wi, ctx), cosine_free,
                         sample_dim=3, sample_count=150_000, res=41, defective=True)
    assert not test.run()


# -- bad parameters and files ------------------------------------------------------------------

@pytest.mark.parametrize("extra", [{}, {"wavelength": -1.0}])
def test_a_wavelength_is_required_as_in_mitsuba(files, extra):
    d = {"type": "measured_polarized", "filename": files["dataset-like"], **extra}
    with pytest.raises(SceneError, match="'wavelength' parameter must give"):
        pbr.load_dict(d)
    with pytest.raises(RuntimeError, match="specific wavelength specified by the `wavelength` parameter"):
        mi.load_dict(d)


@pytest.mark.parametrize("extra, expected", [
    ({"wavelength": 0.0}, "'wavelength' must be > 0"),
    ({"wavelength": 500.0, "alpha_sample": -0.1}, "'alpha_sample' must be >= 0")])
def test_bad_parameters_are_scene_errors(files, extra, expected):
    with pytest.raises(SceneError, match=expected):
        pbr.load_dict({"type": "measured_polarized", "filename": files["dataset-like"], **extra})


def _without(name):
    f = synthesize(sizes=(3, 2, 4))
    del f[name]
    return f


def _with(name, make):
    f = synthesize(sizes=(3, 2, 4))
    f[name] = make(f[name])
    return f


#: case -> (fields, what pbr's message says, whether Mitsuba refuses the file too)
BAD_FIELDS = {
    "missing M": (lambda: _without("M"), "no field 'M'", True),
    "missing wvls": (lambda: _without("wvls"), "no field 'wvls'", True),
    "missing theta_h": (lambda: _without("theta_h"), "no field 'theta_h'", True),
    "float32 wvls": (lambda: _with("wvls", lambda a: a.astype(np.float32)), "field 'wvls' is float32", True),
    "rank-1 theta_d": (lambda: _with("theta_d", lambda a: a[0]), "field 'theta_d' is float32 of shape [2]", True),
    "float64 M": (lambda: _with("M", lambda a: a.astype(np.float64)), "field 'M' is float64", True),
    "M for 2 phi_d": (lambda: _with("M", lambda a: a[:2]), "field 'M' has shape [2, 2, 4, 5, 4, 4]", True),
    "3 x 3 Mueller": (lambda: _with("M", lambda a: a[..., :3, :3]), "field 'M' has shape [3, 2, 4, 5, 3, 3]", False),
    "6 wavelengths": (lambda: {**_with("wvls", lambda a: np.arange(450, 750, 50, dtype=np.uint16)),
                               "M": synthesize(sizes=(3, 2, 4), wvls=range(6))["M"]}, "has 6 wavelengths", False),
    "decreasing theta_h": (lambda: _with("theta_h", lambda a: a[:, ::-1].copy()),
                           "must be non-empty, finite and increasing", False),
    "infinite M": (lambda: _with("M", lambda a: np.where(a > 1.1, np.float32("inf"), a)), "infinite values", False),
}


@pytest.mark.parametrize("case", list(BAD_FIELDS))
def test_bad_fields_are_scene_errors(tmp_path, case):
    make, expected, mitsuba_refuses = BAD_FIELDS[case]
    path = tmp_path / "bad.pbsdf"
    write_tensor_file(path, make())
    d = {"type": "measured_polarized", "filename": str(path), "wavelength": 500.0}
    with pytest.raises(SceneError) as e:
        pbr.load_dict(d)
    assert str(path) in str(e.value) and expected in str(e.value), str(e.value)
    if mitsuba_refuses:
        with pytest.raises(RuntimeError):
            mi.load_dict(d)


def test_truncated_file_is_a_scene_error(tmp_path):
    write_tensor_file(tmp_path / "good.pbsdf", synthesize(sizes=(3, 2, 4)))
    path = tmp_path / "bad.pbsdf"
    path.write_bytes((tmp_path / "good.pbsdf").read_bytes()[:-100])
    with pytest.raises(SceneError) as e:
        pbr.load_dict({"type": "measured_polarized", "filename": str(path), "wavelength": 500.0})
    assert str(path) in str(e.value) and "truncated tensor file: field 'M'" in str(e.value), str(e.value)


def test_missing_file_is_a_scene_error(tmp_path):
    with pytest.raises(SceneError, match="nothere.pbsdf"):
        pbr.load_dict({"type": "measured_polarized", "filename": str(tmp_path / "nothere.pbsdf"),
                       "wavelength": 500.0})


def test_reference_scene_file_is_what_its_generator_writes(tmp_path):
    """reference_scenes/bsdf_measured_polarized/glossy.pbsdf is make_pbsdf.py's output now."""
    folder = Path(__file__).resolve().parent.parent / "reference_scenes" / "bsdf_measured_polarized"
    spec = importlib.util.spec_from_file_location("make_pbsdf", folder / "make_pbsdf.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.main(tmp_path / "glossy.pbsdf")
    assert (tmp_path / "glossy.pbsdf").read_bytes() == (folder / "glossy.pbsdf").read_bytes()
