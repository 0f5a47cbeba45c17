"""pbr.warp against Mitsuba's mi.warp (mapping, density, inverse) and the chi^2 test."""
import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

from pbr import jit as jt
from pbr import warp
from pbr.chi2 import ChiSquareTest, PlanarDomain, SphericalDomain

mi.set_variant("llvm_ad_rgb")

ATOL = 1e-5  # float32 evaluation of the same formulas; sqrt near the horizon amplifies ~1e-7 to ~1e-6
CUTOFFS = (-0.5, 0.3, 0.95)


def uniform_samples(n=20_000, seed=3):
    """Random points of [0,1]^2 plus the corners, edge midpoints and centre."""
    u = np.random.default_rng(seed).random((2, n)).astype(np.float32)
    special = np.array([[0, 0, 1, 1, 0.5, 0.5, 0, 1, 0.5],
                        [0, 1, 0, 1, 0.5, 0, 0.5, 0.5, 1]], dtype=np.float32)
    return np.concatenate([u, special], axis=1)


# name -> (pbr mapping, Mitsuba mapping), both taking only the sample
MAPPINGS = {
    "square_to_uniform_disk": (warp.square_to_uniform_disk, mi.warp.square_to_uniform_disk),
    "square_to_uniform_disk_concentric": (warp.square_to_uniform_disk_concentric,
                                          mi.warp.square_to_uniform_disk_concentric),
    "square_to_uniform_sphere": (warp.square_to_uniform_sphere, mi.warp.square_to_uniform_sphere),
    "square_to_uniform_hemisphere": (warp.square_to_uniform_hemisphere,
                                     mi.warp.square_to_uniform_hemisphere),
    "square_to_cosine_hemisphere": (warp.square_to_cosine_hemisphere,
                                    mi.warp.square_to_cosine_hemisphere),
    "square_to_uniform_triangle": (warp.square_to_uniform_triangle,
                                   mi.warp.square_to_uniform_triangle),
}
for c in CUTOFFS:
    MAPPINGS[f"square_to_uniform_cone({c})"] = (
        lambda u, c=c: warp.square_to_uniform_cone(u, c),
        lambda u, c=c: mi.warp.square_to_uniform_cone(u, c))


@pytest.mark.parametrize("name", MAPPINGS)
def test_mapping_matches_mitsuba(name):
    ours, theirs = MAPPINGS[name]
    u = uniform_samples()
    a = ours(jt.Array2f(u)).numpy()
    b = np.array(theirs(mi.Point2f(u)))
    assert a.shape == b.shape
    assert np.all(np.isfinite(a)), name
    np.testing.assert_allclose(a, b, rtol=0, atol=ATOL, err_msg=name)


# name -> (pbr pdf, Mitsuba pdf, pbr mapping giving points of the support)
PDFS = {
    "disk": (warp.square_to_uniform_disk_pdf, mi.warp.square_to_uniform_disk_pdf,
             warp.square_to_uniform_disk),
    "disk_concentric": (warp.square_to_uniform_disk_concentric_pdf,
                        mi.warp.square_to_uniform_disk_concentric_pdf,
                        warp.square_to_uniform_disk_concentric),
    "sphere": (warp.square_to_uniform_sphere_pdf, mi.warp.square_to_uniform_sphere_pdf,
               warp.square_to_uniform_sphere),
    "hemisphere": (warp.square_to_uniform_hemisphere_pdf, mi.warp.square_to_uniform_hemisphere_pdf,
                   warp.square_to_uniform_hemisphere),
    "cosine_hemisphere": (warp.square_to_cosine_hemisphere_pdf,
                          mi.warp.square_to_cosine_hemisphere_pdf,
                          warp.square_to_cosine_hemisphere),
    "triangle": (warp.square_to_uniform_triangle_pdf, mi.warp.square_to_uniform_triangle_pdf,
                 warp.square_to_uniform_triangle),
}
for c in CUTOFFS:
    PDFS[f"cone({c})"] = (lambda v, c=c: warp.square_to_uniform_cone_pdf(v, c),
                          lambda v, c=c: mi.warp.square_to_uniform_cone_pdf(v, c),
                          lambda u, c=c: warp.square_to_uniform_cone(u, c))


@pytest.mark.parametrize("name", PDFS)
def test_pdf_matches_mitsuba_on_support(name):
    ours, theirs, mapping = PDFS[name]
    p = mapping(jt.Array2f(uniform_samples()))
    a = ours(p).numpy()
    mi_type = mi.Vector3f if isinstance(p, jt.Array3f) else mi.Point2f
    b = np.array(theirs(mi_type(p.numpy())))
    b = np.broadcast_to(b, a.shape)
    np.testing.assert_allclose(a, b, rtol=1e-6, atol=0, err_msg=name)  # same float32 formula
    assert np.all(a[:-9] > 0), name  # random points are interior (the special ones may be on the rim)


def test_pdfs_vanish_off_support():
    below = jt.Array3f(0.6, 0.0, -0.8)
    assert warp.square_to_uniform_hemisphere_pdf(below)[0] == 0
    assert warp.square_to_cosine_hemisphere_pdf(below)[0] == 0
    assert warp.square_to_uniform_cone_pdf(jt.Array3f(0.8, 0, 0.6), 0.7)[0] == 0
    assert warp.square_to_uniform_cone_pdf(jt.Array3f(0.6, 0, 0.8), 0.7)[0] > 0
    assert warp.square_to_uniform_disk_pdf(jt.Array2f(0.8, 0.7))[0] == 0
    for p in [(-0.1, 0.5), (0.5, -0.1), (0.6, 0.5)]:
        assert warp.square_to_uniform_triangle_pdf(jt.Array2f(*p))[0] == 0, p


# name -> (pbr inverse, Mitsuba inverse, pbr mapping)
INVERSES = {
    "disk": (warp.uniform_disk_to_square, mi.warp.uniform_disk_to_square,
             warp.square_to_uniform_disk),
    "disk_concentric": (warp.uniform_disk_to_square_concentric,
                        mi.warp.uniform_disk_to_square_concentric,
                        warp.square_to_uniform_disk_concentric),
    "sphere": (warp.uniform_sphere_to_square, mi.warp.uniform_sphere_to_square,
               warp.square_to_uniform_sphere),
    "hemisphere": (warp.uniform_hemisphere_to_square, mi.warp.uniform_hemisphere_to_square,
                   warp.square_to_uniform_hemisphere),
    "cosine_hemisphere": (warp.cosine_hemisphere_to_square, mi.warp.cosine_hemisphere_to_square,
                          warp.square_to_cosine_hemisphere),
}


@pytest.mark.parametrize("name", INVERSES)
def test_inverse_roundtrip_and_matches_mitsuba(name):
    inverse, mi_inverse, mapping = INVERSES[name]
    # Stay off the seams (phi = 0 and the square's centre lines) where the inverse
    # legitimately jumps between u = 0 and u = 1.
    u = np.random.default_rng(5).uniform(0.01, 0.99, (2, 5000)).astype(np.float32)
    p = mapping(jt.Array2f(u))
    back = inverse(p).numpy()
    # 1e-4: atan2/sqrt in float32 near the disk's rim and the poles lose ~3 digits.
    np.testing.assert_allclose(back, u, rtol=0, atol=1e-4, err_msg=name)
    mi_type = mi.Vector3f if isinstance(p, jt.Array3f) else mi.Point2f
    np.testing.assert_allclose(back, np.array(mi_inverse(mi_type(p.numpy()))),
                               rtol=0, atol=ATOL, err_msg=name)


def test_cone_accepts_per_lane_cutoff():
    u = uniform_samples(1000)
    cos_cutoff = np.linspace(-0.9, 0.99, u.shape[1]).astype(np.float32)
    v = warp.square_to_uniform_cone(jt.Array2f(u), jt.Float(cos_cutoff)).numpy()
    assert np.all(v[2] >= cos_cutoff - 1e-6)
    np.testing.assert_allclose(np.linalg.norm(v, axis=0), 1, atol=1e-5)


def test_warp_inside_symbolic_loop():
    """Traced in a symbolic loop, the warp gives the same values as evaluated directly."""
    u = jt.Array2f(uniform_samples(1000))
    direct = warp.square_to_cosine_hemisphere(u) * 3

    def body(i, acc):
        return i + 1, acc + warp.square_to_cosine_hemisphere(u)

    _, acc = dr.while_loop((dr.zeros(jt.UInt32, dr.width(u)), dr.zeros(jt.Array3f, dr.width(u))),
                           lambda i, acc: i < 3, body, mode="symbolic")
    np.testing.assert_allclose(acc.numpy(), direct.numpy(), rtol=0, atol=1e-6)


# --- chi^2 goodness of fit of every warp against its own pdf -----------------------

CHI2_CASES = {
    "disk": (PlanarDomain(), warp.square_to_uniform_disk, warp.square_to_uniform_disk_pdf),
    "disk_concentric": (PlanarDomain(), warp.square_to_uniform_disk_concentric,
                        warp.square_to_uniform_disk_concentric_pdf),
    "triangle": (PlanarDomain(((0, 0), (1, 1))), warp.square_to_uniform_triangle,
                 warp.square_to_uniform_triangle_pdf),
    "sphere": (SphericalDomain(), warp.square_to_uniform_sphere, warp.square_to_uniform_sphere_pdf),
    "hemisphere": (SphericalDomain(), warp.square_to_uniform_hemisphere,
                   warp.square_to_uniform_hemisphere_pdf),
    "cosine_hemisphere": (SphericalDomain(), warp.square_to_cosine_hemisphere,
                          warp.square_to_cosine_hemisphere_pdf),
}
for c in CUTOFFS:
    CHI2_CASES[f"cone({c})"] = (SphericalDomain(),
                                lambda u, c=c: warp.square_to_uniform_cone(u, c),
                                lambda v, c=c: warp.square_to_uniform_cone_pdf(v, c))


@pytest.mark.parametrize("name", CHI2_CASES)
def test_warp_chi2(name):
    domain, sample, pdf = CHI2_CASES[name]
    test = ChiSquareTest(domain, sample, pdf, sample_count=1_000_000)
    assert test.run(test_count=len(CHI2_CASES)), "\n".join(test.messages)
