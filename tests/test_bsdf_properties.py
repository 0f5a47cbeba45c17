"""Property-based tests of every BSDF plugin (issue 12, item 5): for random and extreme
parameters (roughness near 0 and 1, η near 1 and below 1, zero albedo, anisotropy) and
random directions, grazing ones and ones below the horizon included, sample(), eval()
and pdf() give no NaN or Inf, nonnegative values, and a weight equal to eval/pdf of the
sampled direction wherever that direction is not a delta lobe's and its pdf is positive.

Hypothesis draws the parameters (derandomized, a bounded number of examples per plugin,
so CI runs the same cases every time); each example evaluates a batch of directions:
random ones from a drawn seed plus fixed extremes (normal, grazing at |cos θ| = 1e-3 and
1e-6, exactly tangent, below the surface), with random numbers that include 0 and 1 − 2⁻²⁴.
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

import drjit as dr
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from PIL import Image

import pbr
from pbr import jit as jt
from pbr.bsdfs.base import BSDFContext, BSDFFlags, TransportMode
from pbr.errors import SceneError
from pbr.frame import Frame
from pbr.interaction import SurfaceInteraction
from pbr.io.tensorfile import write_tensor_file
from pbr.registry import names

EXAMPLES = 40          # per plugin; each example evaluates one batch of directions
# the layered BSDFs trace (and compile) a random-walk loop per parameter set, ~4 s each
LAYERED_EXAMPLES = {"coateddiffuse": 10, "coatedconductor": 10}
# (no shrinking: a failure reports the derandomized example as drawn, without minutes of search)
SETTINGS = settings(phases=[Phase.explicit, Phase.generate], report_multiple_bugs=False, derandomize=True,
                    max_examples=EXAMPLES, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

# cos θ of the fixed directions: normal, grazing, tangent, just below and well below
EXTREME_COS = (1.0, 0.5, 1e-3, 1e-6, 0.0, -1e-6, -1e-3, -0.5, -1.0)
N_RANDOM = 160


def _direction(cos_theta, phi):
    s = np.sqrt(np.maximum(0.0, 1.0 - cos_theta ** 2))
    return np.stack([s * np.cos(phi), s * np.sin(phi), cos_theta])


def directions(rng):
    """(3, n) float32 unit vectors: uniform on the sphere, then the extremes at a random φ."""
    v = rng.normal(size=(3, N_RANDOM))
    v /= np.linalg.norm(v, axis=0)
    c = np.array(EXTREME_COS)
    ext = _direction(c, rng.uniform(0, 2 * np.pi, len(c)))
    return np.concatenate([v, ext], axis=1).astype(np.float32)


def uniforms(rng, n):
    """Random numbers in [0, 1), some exactly 0 and 1 − 2⁻²⁴ (the ends samplers can return)."""
    u = rng.random((3, n)).astype(np.float32)
    ends = np.float32([0.0, 1.0 - 2 ** -24])
    k = rng.integers(0, 3, (3, n))
    return np.where(k == 0, ends[rng.integers(0, 2, (3, n))], u)


def local_si(wi, rng) -> SurfaceInteraction:
    """An interaction whose shading frame is the world frame, with wi (3, n) and random uv."""
    n = wi.shape[1]
    frame = Frame(jt.Array3f(1, 0, 0), jt.Array3f(0, 1, 0), jt.Array3f(0, 0, 1))
    z3 = dr.zeros(jt.Array3f, n)
    uv = rng.uniform(-2, 2, (2, n)).astype(np.float32)
    return SurfaceInteraction(t=dr.ones(jt.Float, n), p=z3, n=jt.Array3f(0, 0, 1), sh_frame=frame,
                              uv=jt.Array2f(uv), dp_du=jt.Array3f(1, 0, 0) + z3, wi=jt.Array3f(wi),
                              shape=dr.zeros(jt.UInt32, n), prim=dr.zeros(jt.UInt32, n),
                              dp_dv=jt.Array3f(0, 1, 0) + z3)


# -- parameter strategies ------------------------------------------------------------------

def near(*values, lo, hi):
    """Floats in [lo, hi], with the given extremes drawn often."""
    return st.one_of(st.sampled_from(values), st.floats(lo, hi, allow_nan=False, allow_infinity=False))


ALPHA = near(1e-4, 1e-3, 0.01, 0.999, 1.0, lo=1e-4, hi=1.0)
ALBEDO = near(0.0, 1.0, 1e-6, lo=0.0, hi=1.0).map(lambda x: x if x >= 1e-30 else 0.0)
# (no values in (0, 1e-30): products with them reach float32's subnormals, which the
# LLVM backend flushes to zero, so eval = opacity·f can vanish where the weight does not)
UNIT = near(0.0, 1.0, 1e-6, 1.0 - 1e-6, lo=0.0, hi=1.0).map(lambda x: x if x >= 1e-30 else 0.0)
# η = int_ior / ext_ior: near 1 from both sides, below 1 (leaving a denser medium), large
ETA = near(1.0 + 1e-4, 1.0 - 1e-4, 1.0 + 1e-6, 0.2, 0.5, 0.9, 1.5, 2.4, 3.5, 3.846, lo=0.2, hi=5.0)
ETA_NOT_1 = ETA.filter(lambda e: np.float32(e) != np.float32(1.0))
DISTRIBUTION = st.sampled_from(["beckmann", "ggx"])


def rgb(values):
    return st.lists(values, min_size=3, max_size=3).map(lambda v: {"type": "rgb", "value": v})


@st.composite
def roughness(draw):
    if draw(st.booleans()):
        return {"alpha": draw(ALPHA)}
    return {"alpha_u": draw(ALPHA), "alpha_v": draw(ALPHA)}            # anisotropic


@st.composite
def iors(draw, differ=False):
    eta = draw(ETA_NOT_1 if differ else ETA)
    ext = draw(st.sampled_from([1.0, 1.333, 2.0]))
    return {"int_ior": float(np.float32(eta * ext)), "ext_ior": ext}


CONDUCTOR_IOR = st.one_of(
    st.builds(lambda m: {"material": m}, st.sampled_from(["Au", "Cu", "Al", "none"])),
    st.builds(lambda e, k: {"eta": e, "k": k}, near(0.0, 1e-3, 1.0, lo=0.0, hi=5.0),
              near(0.0, 1e-3, lo=0.0, hi=8.0)))


def diffuse(draw):
    return {"type": "diffuse", "reflectance": draw(rgb(ALBEDO))}


@st.composite
def bsdf_dict(draw, plugin, maps):
    """A random parameter set of one plugin (nested plugins get random children)."""
    leaf = draw(st.sampled_from(["diffuse", "roughconductor", "dielectric", "roughdielectric",
                                 "roughplastic", "principled"]))

    def child():
        return draw(bsdf_dict(leaf, maps))

    if plugin == "diffuse":
        return diffuse(draw)
    if plugin == "conductor":
        return {"type": "conductor", "specular_reflectance": draw(rgb(ALBEDO)), **draw(CONDUCTOR_IOR)}
    if plugin == "roughconductor":
        return {"type": "roughconductor", "distribution": draw(DISTRIBUTION), **draw(roughness()),
                "sample_visible": draw(st.booleans()), **draw(CONDUCTOR_IOR),
                "specular_reflectance": draw(rgb(ALBEDO))}
    if plugin in ("dielectric", "thindielectric"):
        return {"type": plugin, **draw(iors()), "specular_reflectance": draw(ALBEDO),
                "specular_transmittance": draw(rgb(ALBEDO))}
    if plugin == "roughdielectric":
        return {"type": plugin, "distribution": draw(DISTRIBUTION), **draw(roughness()),
                "sample_visible": draw(st.booleans()), **draw(iors(differ=True)),
                "specular_reflectance": draw(ALBEDO), "specular_transmittance": draw(rgb(ALBEDO))}
    if plugin == "plastic":
        return {"type": plugin, **draw(iors()), "diffuse_reflectance": draw(rgb(ALBEDO)),
                "specular_reflectance": draw(ALBEDO), "nonlinear": draw(st.booleans())}
    if plugin == "roughplastic":
        return {"type": plugin, "distribution": draw(DISTRIBUTION), "alpha": draw(ALPHA),
                **draw(iors(differ=True)), "diffuse_reflectance": draw(rgb(ALBEDO)),
                "specular_reflectance": draw(ALBEDO), "nonlinear": draw(st.booleans()),
                "sample_visible": draw(st.booleans())}
    if plugin == "phong":
        kd, ks = draw(ALBEDO), draw(ALBEDO)
        return {"type": plugin, "exponent": draw(near(0.0, 1e-3, 1.0, 1e4, lo=0.0, hi=1e4)),
                "diffuse_reflectance": kd * 0.5, "specular_reflectance": ks * 0.5}
    if plugin in ("principled", "principledthin"):
        d = {"type": plugin, "base_color": draw(rgb(ALBEDO)), "roughness": draw(UNIT),
             "anisotropic": draw(UNIT), "spec_tint": draw(UNIT), "sheen": draw(UNIT),
             "sheen_tint": draw(UNIT), "spec_trans": draw(UNIT), "eta": draw(ETA)}
        if plugin == "principled":
            d.update(metallic=draw(UNIT), clearcoat=draw(UNIT), clearcoat_gloss=draw(UNIT))
        else:
            d.update(diff_trans=draw(near(0.0, 2.0, lo=0.0, hi=2.0)), flatness=draw(UNIT))
        return d
    if plugin in ("coateddiffuse", "coatedconductor"):
        d = {"type": plugin, "thickness": draw(near(0.0, 1e-3, 0.01, 1.0, lo=0.0, hi=2.0)),
             "albedo": draw(rgb(ALBEDO)), "g": draw(near(0.0, -0.9, 0.9, lo=-0.99, hi=0.99)),
             "maxdepth": draw(st.integers(1, 12)), "nsamples": draw(st.integers(1, 2)),
             "remaproughness": draw(st.booleans())}
        rough = near(0.0, 1e-4, 0.01, 1.0, lo=0.0, hi=1.0)
        if plugin == "coateddiffuse":
            d.update(reflectance=draw(rgb(ALBEDO)), roughness=draw(rough), eta=draw(ETA))
            if draw(st.booleans()):
                d.update(uroughness=draw(rough), vroughness=draw(rough))
            return d
        d.update(interface_roughness=draw(rough), conductor_roughness=draw(rough), interface_eta=draw(ETA))
        if draw(st.booleans()):
            d.update(conductor_uroughness=draw(rough), conductor_vroughness=draw(rough))
        return {**d, **draw(st.one_of(st.just({}), st.builds(lambda r: {"reflectance": r}, rgb(ALBEDO)),
                                      st.builds(lambda m: {"material": m}, st.sampled_from(["Au", "Al"])),
                                      st.builds(lambda e, k: {"conductor_eta": e, "conductor_k": k},
                                                near(0.0, 1.0, lo=0.0, hi=5.0), near(0.0, lo=0.0, hi=8.0))))}
    if plugin == "pplastic":
        d = {"type": plugin, "distribution": draw(DISTRIBUTION), **draw(roughness()),
             "sample_visible": draw(st.booleans()), "diffuse_reflectance": draw(rgb(ALBEDO)),
             "specular_reflectance": draw(ALBEDO)}
        return {**d, **(draw(iors(differ=True)) if draw(st.booleans()) else {"eta": draw(ETA)})}
    if plugin == "hair":
        rough = near(0.0, 1e-3, 1.0, lo=0.0, hi=1.0)
        d = {"type": plugin, "longitudinal_roughness": draw(rough), "azimuthal_roughness": draw(rough),
             "scale_tilt": draw(near(0.0, 2.0, -10.0, lo=-10.0, hi=10.0)), **draw(iors(differ=True))}
        if draw(st.booleans()):
            return {**d, "sigma_a": draw(rgb(near(0.0, 1e-3, 20.0, lo=0.0, hi=20.0)))}
        return {**d, "eumelanin": draw(near(0.0, 8.0, lo=0.0, hi=8.0)),
                "pheomelanin": draw(near(0.0, 8.0, lo=0.0, hi=8.0))}
    if plugin == "null":
        return {"type": "null"}
    if plugin in ("polarizer", "retarder", "circular"):
        return {"type": plugin, "transmittance": draw(rgb(ALBEDO))}
    if plugin == "mask":
        return {"type": "mask", "opacity": draw(UNIT), "bsdf": child()}
    if plugin == "blendbsdf":
        return {"type": "blendbsdf", "weight": draw(UNIT), "a": child(), "b": child()}
    if plugin == "twosided":
        two = draw(st.booleans())
        return {"type": "twosided", "a": child(), **({"b": child()} if two else {})}
    if plugin == "normalmap":
        return {"type": "normalmap", "bsdf": child(), "flip_invalid_normals": draw(st.booleans()),
                "use_shadowing_function": draw(st.booleans()),
                "normalmap": {"type": "bitmap", "filename": str(maps / "normals.png"), "raw": True}}
    if plugin == "bumpmap":
        return {"type": "bumpmap", "bsdf": child(), "scale": draw(near(0.0, 1e-3, 10.0, lo=-10.0, hi=10.0)),
                "flip_invalid_normals": draw(st.booleans()), "use_shadowing_function": draw(st.booleans()),
                "height": {"type": "bitmap", "filename": str(maps / "height.png"), "raw": True}}
    if plugin == "measured":
        return {"type": "measured", "filename": str(maps / draw(st.sampled_from(list(MEASURED_FILES))))}
    if plugin == "measured_polarized":
        return {"type": plugin, "filename": str(maps / "measured_polarized.pbsdf"),
                "wavelength": draw(near(450.0, 650.0, 500.0, lo=300.0, hi=800.0)),
                "alpha_sample": draw(near(0.0, 1e-4, 1.0, lo=0.0, hi=1.0))}
    raise AssertionError(f"no strategy for BSDF plugin {plugin!r}: add one")


# measured BSDF files the maps fixture writes (tools/make_measured_example.py): isotropic, and
# anisotropic over a quarter turn of φi (mirrored lookups)
MEASURED_FILES = {
    "measured_iso.bsdf": dict(theta_i=np.radians([0, 30, 60, 85]), phi_i=[0.0], alpha=(0.3, 0.3), res=8),
    "measured_aniso.bsdf": dict(theta_i=np.radians([0, 30, 60, 85]), phi_i=np.linspace(-np.pi, -np.pi / 2, 3),
                                alpha=(0.05, 0.3), res=8),
}


@pytest.fixture(scope="module")
def maps(tmp_path_factory):
    """A normal map with normals up to tangent (and a few pointing down), a height map and
    the measured and measured polarized BSDF files."""
    d = tmp_path_factory.mktemp("maps")
    rng = np.random.default_rng(3)
    n = rng.normal(size=(5, 7, 3))
    n[0, 0], n[0, 1], n[1, 0] = (1, 0, 0), (0, 0, -1), (0, 0, 0)        # tangent, down, invalid
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
    Image.fromarray(np.round((n + 1) * 127.5).astype(np.uint8)).save(d / "normals.png")
    h = rng.integers(0, 256, (5, 7)).astype(np.uint8)
    h[2, 3], h[2, 4] = 0, 255                                             # a steep step
    Image.fromarray(h).save(d / "height.png")
    spec = importlib.util.spec_from_file_location(
        "make_measured_example", Path(__file__).resolve().parent.parent / "tools" / "make_measured_example.py")
    make_measured_example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_measured_example)
    for name, kw in MEASURED_FILES.items():
        make_measured_example.write_example(d / name, **kw)
    # a pBRDF (tests/test_bsdf_measured_polarized.py) of random intensities, none NaN
    axes = {"phi_d": (-np.pi, np.pi, 7), "theta_d": (0, np.pi / 2, 5), "theta_h": (0, np.pi / 2, 6)}
    write_tensor_file(d / "measured_polarized.pbsdf", {
        **{k: np.linspace(*v).astype(np.float32)[None] for k, v in axes.items()},
        "wvls": np.array([450, 500, 550, 600, 650], np.uint16),
        "M": (rng.random((7, 5, 6, 5, 4, 4)) + 0.01).astype(np.float32)})
    return d


# -- the checks ----------------------------------------------------------------------------

def np3(x, n):
    return np.broadcast_to(np.asarray(x, np.float64), (3, n))


def np1(x, n):
    return np.broadcast_to(np.asarray(x, np.float64), (n,))


def evaluate(bsdf, mode, seed):
    """sample(), eval() and pdf() of the sampled direction and of an independent one."""
    rng = np.random.default_rng(seed)
    wi = directions(rng)
    n = wi.shape[1]
    wo = directions(rng)[:, rng.permutation(n)]
    u = uniforms(rng, n)
    ctx = BSDFContext(mode)
    si = local_si(wi, rng)
    bs, weight = bsdf.sample(ctx, si, jt.Float(u[0]), jt.Array2f(u[1:]))
    f_s, p_s = bsdf.eval_pdf(ctx, si, bs.wo)
    f, p = bsdf.eval(ctx, si, jt.Array3f(wo)), bsdf.pdf(ctx, si, jt.Array3f(wo))
    f_ep, p_ep = bsdf.eval_pdf(ctx, si, jt.Array3f(wo))
    # the frame the nested BSDF sees (normalmap, bumpmap): its cosines condition the ratio
    n_local = bsdf.frames(si, True)[0].n if hasattr(bsdf, "frames") else jt.Array3f(0, 0, 1)
    dr.eval(bs.wo, bs.pdf, bs.sampled_type, weight, f_s, p_s, f, p, f_ep, p_ep, n_local)
    n_local = np3(n_local, n)
    wo_s = np3(bs.wo, n)
    cos_min = np.minimum(np.minimum(np.abs(wi[2]), np.abs(wo_s[2])),
                         np.minimum(np.abs(np.sum(wi * n_local, axis=0)), np.abs(np.sum(wo_s * n_local, axis=0))))
    return dict(wi=wi, wo_s=wo_s, cos_min=cos_min, pdf_s=np1(bs.pdf, n), w=np3(weight, n),
                type=np1(bs.sampled_type, n).astype(np.int64), f_s=np3(f_s, n), p_s=np1(p_s, n),
                f=np3(f, n), p=np1(p, n), f_ep=np3(f_ep, n), p_ep=np1(p_ep, n), n_local=n_local)


# |w − f/p| ≤ RTOL·f/p + ATOL where w, f and p are float32 results of the same formulas
# in a different order (sample() builds wo from m, eval() rebuilds m = normalize(wi + wo)
# and the terms that depend on it): on the lanes checked the relative difference is below
# 6e-5 in all but one of 248 examples (a lane at 3.7e-4: G1 of a wo at cos θo ≈ 0.01 under
# α ≈ 1); RTOL leaves a factor 2.7 above that.
RTOL, ATOL = 1e-3, 1e-6
COS_MIN = 1e-2         # the ratio is checked where |cos θi|, |cos θo| ≥ this (in the shading
                       # frame and, for normalmap and bumpmap, in the perturbed one)


def weight_is_eval_over_pdf(d) -> bool:
    """False for a roughdielectric without visible sampling (also nested): as Mitsuba 3.9.1,
    its weight G |wi·m|/(|cos θi| cos θm) leaves out D(m)/D'(m), D' the widened sampling
    distribution (test_bsdf_rough.test_roughdielectric_plain_sampling_weight_is_mitsubas).
    False for the layered BSDFs: their weight is the sampled walk's f/p and eval, pdf are
    independent estimates (tests/test_bsdf_layered.py checks them in expectation)."""
    if d.get("type") == "roughdielectric" and d.get("sample_visible") is False:
        return False
    if d.get("type") in ("coateddiffuse", "coatedconductor"):
        return False
    return all(weight_is_eval_over_pdf(v) for v in d.values() if isinstance(v, dict))


def sharpest_alpha(d) -> float:
    """The smallest microfacet roughness α in d or its children (principled: α = roughness²,
    and its clearcoat lobe's α = lerp(0.1, 0.001, clearcoat_gloss) where clearcoat > 0;
    hair: its lobes' widths in radians)."""
    alphas = [float(d[k]) for k in ("alpha", "alpha_u", "alpha_v") if k in d]
    if d.get("type", "").startswith("principled") and "roughness" in d:
        alphas.append(float(d["roughness"]) ** 2)
    def upper(v):          # a texture's largest possible value: 1 (weights are in [0, 1])
        return float(v) if isinstance(v, (int, float)) else 1.0
    if d.get("type", "").startswith("principled") and upper(d.get("clearcoat", 0.0)) > 0:
        alphas.append(0.1 + (0.001 - 0.1) * upper(d.get("clearcoat_gloss", 0.0)))
    if d.get("type") == "hair":      # its lobes' widths: √v_TT in θ, the logistic's scale s in φ
        b_m, b_n = float(d.get("longitudinal_roughness", 0.3)), float(d.get("azimuthal_roughness", 0.3))
        alphas += [0.5 * (0.726 * b_m + 0.812 * b_m ** 2 + 3.7 * b_m ** 20),
                   np.sqrt(np.pi / 8) * (0.265 * b_n + 1.194 * b_n ** 2 + 5.372 * b_n ** 22)]
    alphas += [sharpest_alpha(v) for v in d.values() if isinstance(v, dict)]
    return min(alphas, default=1.0)


# eval/pdf rebuild the half vector m = normalize(wi + wo) in float32, off the sampled one by
# ~1e-7/|wi + wo| rad; D(m) changes by 2 tan θm/α² per radian (Beckmann; GGX alike), which
# for α below 1e-2, m in the lobe's tail (tan θm ≈ 4α at u = 1 − 2⁻²⁴) and small |wi + wo|
# (or a perturbed frame's rounding) exceeds RTOL.
ALPHA_MIN = 1e-2


def measured_in(d) -> bool:
    return d.get("type") == "measured" or any(measured_in(v) for v in d.values() if isinstance(v, dict))


# A measured BSDF looks eval/pdf up at the azimuth φm of the rebuilt half vector, whose float32
# rounding error, 1e-7/sin θm rad, moves the lookup across its tables near the pole: the ratio
# is checked where sin θm >= 1e-3 (tests/test_bsdf_measured.py samples near the pole against
# Mitsuba).
MEASURED_SIN_THETA_M_MIN = 1e-3


def check(r, label, ratio=True, counts=None, min_sin_theta_m=0.0):
    ok = (r["w"].max(axis=0) > 0) | (r["pdf_s"] > 0)
    for key in ("wo_s", "pdf_s", "w", "f_s", "p_s", "f", "p"):
        # a failed sample (weight 0, pdf 0) ends the path: its wo is never used
        bad = ~np.isfinite(r[key]) & (ok if key == "wo_s" else True)
        assert not bad.any(), f"{label}: {key} is not finite at lane {np.argwhere(bad)[0][-1]}: " \
                              f"wi = {r['wi'][:, np.argwhere(bad)[0][-1]]}"
    for key in ("pdf_s", "w", "f_s", "p_s", "f", "p"):
        bad = r[key] < 0
        assert not bad.any(), f"{label}: {key} < 0 at lane {np.argwhere(bad)[0][-1]}: {r[key][bad].min()}"
    np.testing.assert_array_equal(r["f_ep"], r["f"], err_msg=f"{label}: eval_pdf()[0] != eval()")
    np.testing.assert_array_equal(r["p_ep"], r["p"], err_msg=f"{label}: eval_pdf()[1] != pdf()")
    wo_len = np.linalg.norm(r["wo_s"], axis=0)
    # |wo| = 1 to 1e-4: refraction at η = 5 scales rounding by η, and bumpmap's Gram–Schmidt
    # frame loses orthogonality by ε/sin(angle of n' to ∂p/∂u) on steep bumps (scale 10)
    assert np.allclose(wo_len[ok], 1.0, atol=1e-4), f"{label}: sampled wo not unit: {wo_len[ok].min()}"
    delta = (r["type"] & int(BSDFFlags.Delta)) != 0
    smooth = (r["w"].max(axis=0) > 0) & ~delta & (r["p_s"] > 0)
    smooth &= r["cos_min"] >= COS_MIN
    if min_sin_theta_m > 0:
        m = r["wi"] + r["wo_s"]
        sin_m = np.linalg.norm(np.cross(m, r["n_local"], axis=0), axis=0)
        smooth &= sin_m >= min_sin_theta_m * np.linalg.norm(m, axis=0)
    check_ratio = ratio
    ratio = r["f_s"][:, smooth] / r["p_s"][smooth]
    w = r["w"][:, smooth]
    err = np.abs(w - ratio) - (RTOL * ratio + ATOL)
    if err.size and check_ratio:
        k = np.unravel_index(np.argmax(err), err.shape)
        assert err.max() <= 0, f"{label}: weight {w[k]} != eval/pdf {ratio[k]} (lane wi {r['wi'][:, smooth][:, k[1]]}, " \
                               f"wo {r['wo_s'][:, smooth][:, k[1]]})"
    if counts is not None:
        counts["delta_lanes"] += check_delta(r, label)
    return int(smooth.sum()) if check_ratio else 0


DELTA_ATOL = 1e-4       # float32 directions, and a perturbed frame's rounding (see |wo| above)


def check_delta(r, label) -> int:
    """Where a delta lobe was sampled (weight > 0): wo is the mirror of wi about the normal
    of the frame the lobe sees (DeltaReflection), or lies in the plane of wi and that normal
    on the far side with its tangential part reversed (DeltaTransmission: refraction; Null:
    wo = −wi). -> the number of lanes checked."""
    wi, wo, n = r["wi"], r["wo_s"], r["n_local"]
    delta = ((r["type"] & int(BSDFFlags.Delta)) != 0) & (r["w"].max(axis=0) > 0)
    cos_i, cos_o = np.sum(wi * n, axis=0), np.sum(wo * n, axis=0)
    reflect = delta & ((r["type"] & int(BSDFFlags.DeltaReflection)) != 0)
    mirror = 2 * cos_i * n - wi
    err = np.linalg.norm(wo - mirror, axis=0)
    assert (err[reflect] <= DELTA_ATOL).all(), f"{label}: a delta reflection is off the mirror direction by " \
                                                 f"{err[reflect].max()}"
    through = delta & ~reflect
    coplanar = np.abs(np.sum(np.cross(wi, n, axis=0) * wo, axis=0))
    tangential = np.sum((wi - cos_i * n) * (wo - cos_o * n), axis=0)
    assert (coplanar[through] <= DELTA_ATOL).all(), f"{label}: a delta transmission leaves the plane of wi and n"
    assert (tangential[through] <= DELTA_ATOL).all(), f"{label}: a delta transmission keeps wi's tangential side"
    assert (cos_i * cos_o)[through].max(initial=0) <= DELTA_ATOL, f"{label}: a delta transmission stays on wi's side"
    null = delta & (r["type"] == int(BSDFFlags.Null))
    assert np.allclose(wo[:, null], -wi[:, null], atol=DELTA_ATOL), f"{label}: a null lobe's wo is not −wi"
    return int(delta.sum())


def plugins():
    import pbr.plugins  # noqa: F401  (registers every plugin)
    return names("bsdf")


@pytest.mark.slow
@pytest.mark.parametrize("plugin", plugins())
def test_bsdf_properties(plugin, maps):
    counts = {"checked": 0, "refused": 0, "ratio_lanes": 0, "delta_lanes": 0}

    examples = LAYERED_EXAMPLES.get(plugin, EXAMPLES)

    @settings(SETTINGS, max_examples=examples)
    @given(d=bsdf_dict(plugin, maps), seed=st.integers(0, 2 ** 32 - 1),
           mode=st.sampled_from([TransportMode.Radiance, TransportMode.Importance]))
    def run(d, seed, mode):
        try:
            bsdf = pbr.load_dict(d)
        except SceneError as e:       # a refused parameter set must be refused by name
            assert e.location and e.detail, e
            counts["refused"] += 1
            return
        counts["ratio_lanes"] += check(evaluate(bsdf, mode, seed), f"{d} ({mode.name}, seed {seed})",
                                       ratio=weight_is_eval_over_pdf(d) and sharpest_alpha(d) >= ALPHA_MIN,
                                       counts=counts,
                                       min_sin_theta_m=MEASURED_SIN_THETA_M_MIN if measured_in(d) else 0.0)
        counts["checked"] += 1

    run()
    # the examples mostly load (plastic refuses η > 3.8469); the ratio is tested somewhere, or
    # for BSDFs of delta lobes only, the sampled delta directions
    assert counts["checked"] >= 0.75 * examples, counts
    if plugin in ("conductor", "dielectric", "thindielectric", "null", "polarizer", "retarder", "circular"):
        assert counts["delta_lanes"] > 0, counts
    elif plugin in ("coateddiffuse", "coatedconductor"):     # no ratio to check (see above)
        assert counts["checked"] > 0, counts
    else:
        assert counts["ratio_lanes"] > 0, counts


# -- the fixes these tests found, one case each -------------------------------------------

def _one(bsdf, wi, s1, s2, mode=TransportMode.Radiance):
    """sample() of one lane: (wo, pdf, weight) as numpy arrays."""
    si = local_si(np.asarray(wi, np.float32).reshape(3, 1), np.random.default_rng(0))
    bs, w = bsdf.sample(BSDFContext(mode), si, jt.Float([s1]), jt.Array2f([s2[0]], [s2[1]]))
    return np.asarray(bs.wo).ravel(), float(np.asarray(bs.pdf)[0]), np.asarray(w).ravel()


def test_blend_of_weight_zero_with_sample_zero_is_finite():
    """sample1 = 0 ≤ w = 0 picks BSDF 1, whose weight in the mix is 0: it was 0/0."""
    glass = {"type": "dielectric", "int_ior": 1.0001}
    bsdf = pbr.load_dict({"type": "blendbsdf", "weight": 0.0, "a": glass, "b": glass})
    _, pdf, w = _one(bsdf, [0.3, 0.2, -0.93], 0.0, (0.5, 0.5))
    assert np.isfinite(w).all() and np.isfinite(pdf)


def test_conductor_fresnel_at_zero_ior_and_matched_ior():
    from pbr.bsdfs.fresnel import fresnel_conductor
    cos = jt.Float([1.0, 0.5, 1e-3, 0.0])
    np.testing.assert_allclose(np.asarray(fresnel_conductor(cos, jt.Float(0.0), jt.Float(0.0)))[0], 1.0)  # was NaN
    f = np.asarray(fresnel_conductor(cos, jt.Float(1.0), jt.Float(0.0)))     # was -5e-8 at cos 1, NaN at 0
    assert (f >= 0).all() and f[0] < 1e-7 and f[3] == 1.0


def test_roughdielectric_reflection_through_the_surface_fails():
    """Visible normals for sample2.x = 0 give m ⟂ wi: 'reflected' wo = −wi lies across the
    surface; Mitsuba 3.9.1 weighs it as a reflection, pbr rejects it."""
    d = {"type": "roughdielectric", "distribution": "ggx", "alpha_u": 0.01, "alpha_v": 0.72,
         "int_ior": 5.2468, "ext_ior": 2.0}
    wo, pdf, w = _one(pbr.load_dict(d), [0.89006597, 0.16162097, -0.42621735], 0.9896547, (0.0, 0.5001006),
                      TransportMode.Importance)
    assert (w == 0).all() and pdf == 0


def test_plastic_refuses_what_it_cannot_render():
    for d, match in (({"int_ior": 1e-46}, r"'int_ior' = 1e-46 is 0.0 in single precision"),
                     ({"int_ior": 1e39}, r"'int_ior' = 1e\+39 is inf in single precision"),
                     ({"int_ior": 1e25, "ext_ior": 1e-25}, r"η² over- or underflows"),
                     ({"int_ior": 4.0}, r"int_ior / ext_ior = 3.99889 is outside .* F_dr\(1/η\) = 1.01 >= 1")):
        with pytest.raises(SceneError, match=match):
            pbr.load_dict({"type": "plastic", **d})
    pbr.load_dict({"type": "plastic", "int_ior": 3.846})


@pytest.mark.parametrize("plugin", ["plastic", "roughplastic"])
def test_plastic_without_specular_weight_under_total_internal_reflection_is_finite(plugin):
    """specular_reflectance 0 (sampling weight w_s = 0) and F = 1 (η < 1, grazing): P(specular)
    = 0/0; and a black base with no specular: w_s = 0/0."""
    for extra in ({"diffuse_reflectance": 0.5}, {"diffuse_reflectance": 0.0}):
        bsdf = pbr.load_dict({"type": plugin, "int_ior": 1.0, "ext_ior": 1.333, "specular_reflectance": 0.0,
                              **extra})
        for s1 in (0.0, 0.5):
            _, pdf, w = _one(bsdf, [0.999, 0.0, 0.0447], s1, (0.3, 0.6))
            assert np.isfinite(w).all() and np.isfinite(pdf) and (w >= 0).all()
