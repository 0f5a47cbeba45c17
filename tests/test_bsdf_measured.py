"""The measured BSDF (RGL tensor files) against Mitsuba's `measured` plugin on synthetic files
(tools/make_measured_example.py: a GGX conductor tabulated on the paper's parameterization),
isotropic and anisotropic (with and without mirrored φi ranges): eval, pdf, sample for the
same random numbers, sample() against pdf() (χ²), the 2-D warp against Mitsuba's, and bad
files."""
import importlib.util
import math
import struct
from pathlib import Path

import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.bsdfs.base import BSDFContext
from pbr.chi2 import ChiSquareTest, SphericalDomain
from pbr.distribution2d import MarginalContinuous2D
from pbr.errors import SceneError
from pbr.io.tensorfile import read_tensor_file, write_tensor_file
from test_bsdf_rough import chi2_pdf, chi2_sampler
from test_bsdf_smooth import (assert_eval_pdf_close, assert_samples_match, direction, eval_pdf_both, local_si,
                              pbr_flags, run_sample, test_directions, uniforms)

mi.set_variant("llvm_ad_rgb")

_spec = importlib.util.spec_from_file_location(
    "make_measured_example", Path(__file__).resolve().parent.parent / "tools" / "make_measured_example.py")
make_measured_example = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_measured_example)

THETA_I = np.radians(np.linspace(0, 85, 5))
LAYOUTS = {
    "isotropic": dict(theta_i=THETA_I, phi_i=[0.0], alpha=(0.25, 0.25)),
    "isotropic-2phi": dict(theta_i=THETA_I, phi_i=[-math.pi, math.pi], alpha=(0.4, 0.4), res=12),
    "anisotropic": dict(theta_i=THETA_I, phi_i=np.linspace(-math.pi, math.pi, 5), alpha=(0.1, 0.4)),
    "anisotropic-no-jacobian": dict(theta_i=THETA_I, phi_i=np.linspace(-math.pi, math.pi, 4),
                                    alpha=(0.3, 0.2), jacobian=False),
    "anisotropic-half": dict(theta_i=THETA_I, phi_i=np.linspace(-math.pi, 0, 4), alpha=(0.15, 0.3)),
    "anisotropic-quarter": dict(theta_i=THETA_I, phi_i=np.linspace(-math.pi, -math.pi / 2, 4),
                                alpha=(0.1, 0.4), sample_res=20),
}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("measured")
    return {name: str(make_measured_example.write_example(root / f"{name}.bsdf", **kw))
            for name, kw in LAYOUTS.items()}


def both(path):
    d = {"type": "measured", "filename": path}
    return pbr.load_dict(d), mi.load_dict(d)


# -- the tensor file format ------------------------------------------------------------------

def test_tensor_files_interchange_with_mitsuba(tmp_path):
    """Files pbr writes read back in mitsuba.tensor_io, and files it writes in pbr."""
    fields = {"x": np.linspace(0, 1, 24, dtype=np.float32).reshape(2, 3, 4), "name": "abc",
              "k": np.array([-3, 7], np.int16), "d": np.full((1, 2), 0.25)}
    write_tensor_file(tmp_path / "pbr.bsdf", fields)
    mi.tensor_io.write(str(tmp_path / "mi.bsdf"), **fields)
    for got in (mi.tensor_io.read(str(tmp_path / "pbr.bsdf")), read_tensor_file(tmp_path / "mi.bsdf")):
        assert list(got) == list(fields)
        for name, v in fields.items():
            v = np.frombuffer(v.encode(), np.uint8) if isinstance(v, str) else v
            assert got[name].dtype == v.dtype and got[name].shape == v.shape
            np.testing.assert_array_equal(got[name], v)


# -- the warp --------------------------------------------------------------------------------

def test_marginal_warp_matches_mitsuba():
    """sample, invert and eval of MarginalContinuous2D against Mitsuba's, bit for bit, with
    parameters inside and outside the grid and an all-zero row."""
    rng = np.random.default_rng(5)
    data = rng.random((3, 4, 7, 9)).astype(np.float32) + 0.05
    data[1, 2, 3, :] = 0
    values = [np.array([-1, 0.2, 2.0], np.float32), np.array([0, 0.3, 0.5, 1.5], np.float32)]
    ours, theirs = MarginalContinuous2D(data, values), mi.MarginalContinuous2D2(data, [list(v) for v in values])
    n = 4000
    u = rng.random((2, n)).astype(np.float32)
    p = [rng.uniform(-1.5, 2.5, n).astype(np.float32), rng.uniform(-0.2, 1.8, n).astype(np.float32)]
    pj, pm = [jt.Float(x) for x in p], [mi.Float(x) for x in p]
    for name in ("sample", "invert"):
        (a, pa), (b, pb) = getattr(ours, name)(jt.Array2f(u), pj), getattr(theirs, name)(mi.Point2f(u), pm)
        np.testing.assert_array_equal(np.array(a), np.array(b), err_msg=name)
        np.testing.assert_array_equal(np.array(pa), np.array(pb), err_msg=name)
    np.testing.assert_array_equal(np.array(ours.eval(jt.Array2f(u), pj)), np.array(theirs.eval(mi.Point2f(u), pm)))
    raw = rng.random((4, 3, 5, 6)).astype(np.float32)
    values3 = [values[1], np.array([0, 1, 2], np.float32)]
    ours3 = MarginalContinuous2D(raw, values3, normalize=False, sampling=False)
    theirs3 = mi.MarginalContinuous2D2(raw, [list(v) for v in values3], False, False)
    q = [p[1], rng.uniform(-0.5, 2.5, n).astype(np.float32)]
    np.testing.assert_array_equal(np.array(ours3.eval(jt.Array2f(u), [jt.Float(x) for x in q])),
                                  np.array(theirs3.eval(mi.Point2f(u), [mi.Float(x) for x in q])))


# -- the BSDF against Mitsuba ------------------------------------------------------------------

@pytest.mark.parametrize("layout", ["isotropic", "anisotropic"])
def test_flags_match_mitsuba(files, layout):
    ours, theirs = both(files[layout])
    assert ours.flags == pbr_flags(theirs.flags())


@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_eval_pdf_match_mitsuba(files, layout):
    ours, theirs = both(files[layout])
    wi, wo = test_directions(20_000, 31), test_directions(20_000, 32)
    f_a, p_a, f_b, p_b = eval_pdf_both(ours, theirs, wi, wo)
    assert_eval_pdf_close(f_a, p_a, f_b, p_b, nonzero=False)
    up = (wi[2] > 0) & (wo[2] > 0)
    assert not f_a[:, ~up].any() and not p_a[~up].any()
    assert np.mean(p_a[up] > 0) > 0.9 and np.mean(f_a[:, up] > 0) > 0.9


@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_sample_matches_mitsuba(files, layout):
    """Same weights, pdfs and directions for the same random numbers.

    For isotropic files, wi lies in the quadrant x <= -0, y <= -0 (signed zeros included):
    Mitsuba's measured.cpp leaves m_reduction uninitialised for isotropic files, and in
    3.9.1's build it acts as >= 2, mirroring wi (and back wo) elsewhere. For isotropic data
    that mirroring changes nothing but the rounding (up to 4e-5 in wo where φi crosses
    from π to -π) and, at normal incidence, rotates wo by π; pbr does not mirror."""
    ours, theirs = both(files[layout])
    wi = test_directions(20_000, 33)
    if layout.startswith("isotropic"):
        wi[:2] = -np.abs(wi[:2])
    s1, s2 = uniforms(wi.shape[1], 34)
    edges = np.array([0.0, 2.0 ** -24, 0.5, 1.0 - 2.0 ** -24, 1.0], np.float32)
    s2[:, :1000] = np.random.default_rng(35).choice(edges, (2, 1000))    # the warps' borders
    a, b = run_sample(ours, theirs, wi, s1, s2)
    assert_samples_match(a, b)


def test_masked_lobe_is_black(files):
    """A context without glossy reflection: no value, no pdf, no sample (as Mitsuba)."""
    ours, theirs = both(files["anisotropic"])
    wi, wo = test_directions(2_000, 35), test_directions(2_000, 36)
    f_a, p_a, f_b, p_b = eval_pdf_both(ours, theirs, wi, wo, mask=("DiffuseReflection",))
    s1, s2 = uniforms(wi.shape[1], 37)
    a, b = run_sample(ours, theirs, wi, s1, s2, mask=("DiffuseReflection",))
    assert not (f_a.any() or p_a.any() or a["w"].any() or f_b.any() or p_b.any() or b["w"].any())


def _tabulation_error(tmp_path, res, alpha=(0.2, 0.35)):
    """Median relative error of eval() at a tabulated wi against the analytic GGX conductor
    the file was made from, F(wi·m) D(m) G1(wi) G1(wo) / (4 cos θi), over random wo."""
    gen = make_measured_example
    path = gen.write_example(tmp_path / f"r{res}.bsdf", theta_i=THETA_I, phi_i=np.linspace(-math.pi, math.pi, 5),
                             alpha=alpha, res=res, sample_res=res)
    bsdf = pbr.load_dict({"type": "measured", "filename": str(path)})
    wi = np.array(gen._sph(THETA_I[2], 0.0))[:, None].repeat(4000, axis=1).astype(np.float32)
    wo = test_directions(4000, 38)[:, :4000]
    wo[2] = np.abs(wo[2]) + 0.05
    wo /= np.linalg.norm(wo, axis=0)
    f = np.array(bsdf.eval(BSDFContext(), local_si(wi), jt.Array3f(wo)))
    m = (wi + wo) / np.linalg.norm(wi + wo, axis=0)
    cos_d = np.sum(wi * m, axis=0)
    f0 = np.array([0.95, 0.64, 0.54])[:, None]
    fresnel = f0 + (1 - f0) * (1 - cos_d) ** 5
    g1 = 1 / ((1 + gen._lambda(wi, *alpha)) * (1 + gen._lambda(wo, *alpha)))
    ref = fresnel * gen._ggx_d(m, *alpha) * g1 / (4 * wi[2])
    return float(np.median(np.abs(f - ref) / ref))


def test_reproduces_the_tabulated_material(tmp_path):
    """eval() converges to the material tabulated, at the bilinear tables' second order:
    doubling the resolution cuts the error about 4x (6.4 % -> 1.7 % measured)."""
    coarse, fine = _tabulation_error(tmp_path, 16), _tabulation_error(tmp_path, 32)
    assert coarse < 0.1 and fine < 0.35 * coarse, (coarse, fine)


# -- χ²: sample() follows pdf() --------------------------------------------------------------

CHI2_CASES = [("isotropic", 0.9, 0.0), ("isotropic", 0.3, 1.0), ("isotropic", 0.05, 2.0),
              ("anisotropic", 0.7, 0.4), ("anisotropic-quarter", 0.5, 2.2),
              ("anisotropic-half", 0.2, -1.1)]


@pytest.mark.parametrize("layout, cos_i, phi", CHI2_CASES)
def test_sample_follows_pdf_chi2(files, layout, cos_i, phi):
    bsdf = pbr.load_dict({"type": "measured", "filename": files[layout]})
    wi, ctx = direction(cos_i, phi), BSDFContext()
    test = ChiSquareTest(SphericalDomain(), chi2_sampler(bsdf, wi, ctx), chi2_pdf(bsdf, wi, ctx),
                         sample_dim=3, sample_count=150_000, res=41, defective=True)
    assert test.run(test_count=len(CHI2_CASES)), "\n".join(test.messages)


def test_chi2_rejects_a_pdf_without_the_luminance_warp(files):
    """Power: the pdf of the VNDF warp alone (a uniform luminance table) must fail."""
    bsdf = pbr.load_dict({"type": "measured", "filename": files["isotropic"]})
    wrong = pbr.load_dict({"type": "measured", "filename": files["isotropic"]})
    wrong.luminance = MarginalContinuous2D(np.ones((1, len(THETA_I), 2, 2), np.float32),
                                           [np.zeros(1, np.float32), THETA_I])
    wi, ctx = direction(0.6), BSDFContext()
    test = ChiSquareTest(SphericalDomain(), chi2_sampler(bsdf, wi, ctx), chi2_pdf(wrong, wi, ctx),
                         sample_dim=3, sample_count=150_000, res=41, defective=True)
    assert not test.run()


# -- bad files -------------------------------------------------------------------------------

def _fields():
    return make_measured_example.synthesize(theta_i=THETA_I[:3], phi_i=[0.0], res=4, sample_res=4)


def _patched(raw: bytes, offset: int, data: bytes) -> bytes:
    return raw[:offset] + data + raw[offset + len(data):]


def _without(name):
    f = _fields()
    del f[name]
    return f


def _with(name, value):
    f = _fields()
    f[name] = value
    return f


BAD_FIELDS = {
    "missing vndf": (lambda: _without("vndf"), "no field 'vndf'"),
    "missing jacobian": (lambda: _without("jacobian"), "no field 'jacobian'"),
    "float64 ndf": (lambda: _with("ndf", _fields()["ndf"].astype(np.float64)), "field 'ndf' is float64"),
    "rank-3 sigma": (lambda: _with("sigma", _fields()["sigma"][None]), "field 'sigma' is float32 of shape [1, 4, 4]"),
    "rgb of 2 channels": (lambda: _with("rgb", _fields()["rgb"][:, :, :2]), "field 'rgb' has shape [1, 3, 2, 4, 4]"),
    "vndf for 2 theta_i": (lambda: _with("vndf", _fields()["vndf"][:, :2]), "field 'vndf' has shape [1, 2, 4, 4]"),
    "luminance grid unlike rgb": (lambda: _with("luminance", _fields()["luminance"][..., :3]), "share the last two"),
    "NaN in rgb": (lambda: _with("rgb", _fields()["rgb"] * np.float32("nan")), "'rgb' has NaN"),
    "zero vndf": (lambda: _with("vndf", 0 * _fields()["vndf"]), "'vndf' must be >= 0 with a positive sum"),
    "decreasing theta_i": (lambda: _with("theta_i", _fields()["theta_i"][::-1].copy()),
                           "must be non-empty and increasing"),
    "spectral": (lambda: _with("wavelengths", np.array([400, 500], np.float32)), "spectral measurement"),
}


@pytest.mark.parametrize("case", list(BAD_FIELDS))
def test_bad_fields_are_scene_errors(tmp_path, case):
    make, expected = BAD_FIELDS[case]
    path = tmp_path / "bad.bsdf"
    write_tensor_file(path, make())
    with pytest.raises(SceneError) as e:
        pbr.load_dict({"type": "measured", "filename": str(path)})
    assert str(path) in str(e.value) and expected in str(e.value), str(e.value)


def _good_bytes(tmp_path) -> bytes:
    write_tensor_file(tmp_path / "good.bsdf", _fields())
    return (tmp_path / "good.bsdf").read_bytes()


BAD_BYTES = {
    "bad magic": (lambda raw: b"tensor_fila\0" + raw[12:], "not a tensor file"),
    "empty": (lambda raw: b"", "truncated tensor file: the header"),
    "truncated header": (lambda raw: raw[:40], "truncated tensor file"),
    "truncated data": (lambda raw: raw[:-100], "truncated tensor file: field 'rgb'"),
    "version 2.0": (lambda raw: _patched(raw, 12, bytes([2, 0])), "version 2.0 is not supported"),
    "version 1.1": (lambda raw: _patched(raw, 12, bytes([1, 1])), "version 1.1 is not supported"),
    "dtype code 12": (lambda raw: _patched(raw, 18 + 2 + len("description") + 2, bytes([12])), "unknown dtype code 12"),
    "more fields than stored": (lambda raw: _patched(raw, 14, struct.pack("<I", 1000)), "truncated tensor file"),
}


@pytest.mark.parametrize("case", list(BAD_BYTES))
def test_malformed_files_are_scene_errors(tmp_path, case):
    corrupt, expected = BAD_BYTES[case]
    path = tmp_path / "bad.bsdf"
    path.write_bytes(corrupt(_good_bytes(tmp_path)))
    with pytest.raises(SceneError) as e:
        pbr.load_dict({"type": "measured", "filename": str(path)})
    assert str(path) in str(e.value) and expected in str(e.value), str(e.value)


def test_missing_file_is_a_scene_error(tmp_path):
    with pytest.raises(SceneError, match="nothere.bsdf"):
        pbr.load_dict({"type": "measured", "filename": str(tmp_path / "nothere.bsdf")})
