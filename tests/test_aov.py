"""pbr's `aov` integrator (depth, sh_normal, position, albedo) against Mitsuba's on the same scene.

Statistics. With the box filter a pixel's AOV value is the mean of the AOV over uniformly
distributed points of the pixel: both renderers estimate the same pixel integral, and only
pixels that straddle an edge or a curved surface have any sampling noise. Each renderer
renders K independent passes (seeds 0..K-1) of S samples per pixel; from the K pass means
per pixel-channel we take the mean m and its standard error se = sqrt(var_K / K) (var_K the
unbiased variance of the pass means, which are i.i.d., so no assumption on the per-sample
distribution is needed beyond the central limit theorem over S samples). Then

* per pixel-channel, Welch's t = (m_pbr - m_mi) / sqrt(se_pbr^2 + se_mi^2 + floor^2) with
  Welch-Satterthwaite degrees of freedom, two-sided p, Sidak-corrected over all
  pixel-channels at alpha = 0.005;
* per channel, the same test on the image mean (pass means averaged over the pixels), which
  sees a small bias spread over the whole image, Sidak-corrected over channels at
  alpha = 0.005.

floor is float32 rounding, not sampling noise: where a pixel lies inside one flat face both
renderers' passes are (nearly) exactly constant, and the two renderers' intersection
arithmetic differs by a few ulps; floor = 4e-6 * (1 + |m_mi|) is ~30 ulps of float32
(2^-23 ~ 1.2e-7 relative) at the value. The power tests below show that a 0.2 % error in depth
and the geometric normal in place of the shading normal both fail.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

import pbr
from pbr.io import write_ply
from pbr.io.generate import icosphere
from pbr.core.transform import Transform

import mitsuba as mi
mi.set_variant("llvm_ad_rgb")

AOVS = "dd:depth,nn:sh_normal,pp:position,aa:albedo"
LAYERS = {"dd": 1, "nn": 3, "pp": 3, "aa": 3}       # layer -> channels, in AOVS order
WIDTH, HEIGHT = 32, 24
PASSES, PASS_SPP = 16, 32
ALPHA = 0.005       # per family (pixels, image means); 0.01 in all
FLOOR_REL = 4e-6


def scene_dict(ply_path, aovs=AOVS) -> dict:
    """A checkered floor (diffuse, textured albedo), a sphere scaled by to_world (plastic), a
    smooth-normal icosphere PLY (shading normal != geometric normal), a rotated cube
    (roughplastic) and the background (all AOVs 0)."""
    def m(a):
        return a.tolist()
    return {
        "type": "scene",
        "integrator": {"type": "aov", "aovs": aovs},
        "sensor": {"type": "perspective", "fov": 45,
                   "to_world": m(Transform.lookat([0.3, 1.6, 3.8], [0, 0.3, 0], [0, 1, 0]).matrix),
                   "film": {"type": "hdrfilm", "width": WIDTH, "height": HEIGHT, "pixel_format": "rgb",
                            "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent", "sample_count": PASS_SPP}},
        "floor": {"type": "rectangle",
                  "to_world": m(np.diag([2.0, 2.0, 2.0, 1.0]) @ np.array(
                      [[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]], float)),
                  "bsdf": {"type": "diffuse",
                           "reflectance": {"type": "checkerboard",
                                           "color0": {"type": "rgb", "value": [0.8, 0.7, 0.2]},
                                           "color1": {"type": "rgb", "value": [0.1, 0.3, 0.6]},
                                           "to_uv": m(np.diag([5.0, 5.0, 1.0, 1.0]))}}},
        "ball": {"type": "sphere",
                 "to_world": m(np.array([[0.45, 0, 0, -0.8], [0, 0.45, 0, 0.45], [0, 0, 0.45, 0.2],
                                         [0, 0, 0, 1]])),
                 "bsdf": {"type": "plastic",
                          "diffuse_reflectance": {"type": "rgb", "value": [0.2, 0.5, 0.3]}}},
        "blob": {"type": "ply", "filename": str(ply_path),
                 "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.7, 0.3, 0.3]}}},
        "box": {"type": "cube",
                "to_world": m(np.array([[0.26, 0, 0.15, 0.9], [0, 0.3, 0, 0.3], [-0.15, 0, 0.26, -0.6],
                                        [0, 0, 0, 1]])),
                "bsdf": {"type": "roughplastic", "alpha": 0.2,
                         "diffuse_reflectance": {"type": "rgb", "value": [0.6, 0.6, 0.6]}}},
    }


@pytest.fixture(scope="module")
def ply_path(tmp_path_factory):
    """A coarse icosphere (80 triangles, so shading and geometric normals differ visibly) of
    radius 0.4 at (0.15, 0.4, 0.3) with its vertex normals, as binary PLY."""
    mesh = icosphere(1, radius=0.4, center=(0.15, 0.4, 0.3))
    path = tmp_path_factory.mktemp("aov") / "blob.ply"
    write_ply(path, mesh)
    return path


def pbr_passes(d) -> np.ndarray:
    """(K, H, W, C) pass means from pbr, channels in AOVS order."""
    scene = pbr.load_dict(d)
    out = []
    for k in range(PASSES):
        img = pbr.render(scene, spp=PASS_SPP, seed=k)
        assert [c.split(".")[0] for c in img.channels] == [n for n, c in LAYERS.items() for _ in range(c)]
        out.append(np.asarray(img, dtype=np.float64))
    return np.stack(out)


def for_mitsuba(d):
    """The dict with its 4x4 transforms (nested lists) as mi.ScalarTransform4f."""
    if isinstance(d, dict):
        return {k: mi.ScalarTransform4f(v) if k in ("to_world", "to_uv") else for_mitsuba(v)
                for k, v in d.items()}
    return d


def mitsuba_passes(d) -> np.ndarray:
    """(K, H, W, C) pass means from Mitsuba (its film's named AOV layers, in AOVS order)."""
    scene = mi.load_dict(for_mitsuba(d))
    film = scene.sensors()[0].film()
    out = []
    for k in range(PASSES):
        mi.render(scene, seed=k, spp=PASS_SPP)
        layers = dict(film.bitmap(raw=False).split())
        out.append(np.concatenate([np.array(layers[n], dtype=np.float64).reshape(HEIGHT, WIDTH, c)
                                   for n, c in LAYERS.items()], axis=-1))
    return np.stack(out)


def welch_p(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Two-sided p of Welch's t-test between the pass means a, b (pass axis 0), with the
    float32 rounding floor added to the variance of the difference."""
    k = a.shape[0]
    ma, mb = a.mean(0), b.mean(0)
    va, vb = a.var(0, ddof=1) / k, b.var(0, ddof=1) / k
    floor2 = (FLOOR_REL * (1.0 + np.abs(mb))) ** 2
    var = va + vb + floor2
    # Welch-Satterthwaite, the floor counted as known (infinite degrees of freedom)
    dof = np.where(va + vb > 0, (va + vb) ** 2 / np.maximum((va ** 2 + vb ** 2) / (k - 1), 1e-300), np.inf)
    dof = np.maximum(dof, k - 1)
    t = (ma - mb) / np.sqrt(var)
    return 2 * stats.t.sf(np.abs(t), dof)


def sidak(alpha: float, n: int) -> float:
    return 1.0 - (1.0 - alpha) ** (1.0 / n)


def compare(pbr_k: np.ndarray, mi_k: np.ndarray) -> tuple[bool, str]:
    p_pix = welch_p(pbr_k, mi_k)
    p_img = welch_p(pbr_k.mean((1, 2)), mi_k.mean((1, 2)))
    a_pix, a_img = sidak(ALPHA, p_pix.size), sidak(ALPHA, p_img.size)
    bad = np.argwhere(p_pix < a_pix)
    names = [f"{n}[{i}]" for n, c in LAYERS.items() for i in range(c)]
    lines = [f"pixels: {len(bad)} of {p_pix.size} pixel-channels fail (alpha {a_pix:.2e}), min p {p_pix.min():.3g}"]
    for y, x, c in bad[:10]:
        lines.append(f"  ({x}, {y}) {names[c]}: pbr {pbr_k[:, y, x, c].mean():.6g} "
                     f"mitsuba {mi_k[:, y, x, c].mean():.6g}")
    lines.append("image means: " + ", ".join(f"{names[c]} p={p_img[c]:.3g}" for c in range(p_img.size)))
    return bool(len(bad) == 0 and (p_img >= a_img).all()), "\n".join(lines)


@pytest.fixture(scope="module")
def renders(ply_path):
    d = scene_dict(ply_path)
    return pbr_passes(d), mitsuba_passes(d)


@pytest.mark.slow
def test_scene_has_noise_free_and_noisy_pixels(renders):
    """The test is neither all-deterministic (it would then only test rounding) nor empty."""
    pbr_k, mi_k = renders
    noisy = mi_k.var(0) > 0
    assert 0.05 < noisy.mean() < 0.9
    assert (mi_k[..., 0].mean(0) > 0).mean() > 0.5        # most pixels hit something


def test_aov_matches_mitsuba(renders):
    passed, report = compare(*renders)
    print(report)
    assert passed, report


def test_power_depth_scaled_by_0_2_percent_fails(renders):
    pbr_k, mi_k = renders
    scaled = pbr_k.copy()
    scaled[..., 0] *= 1.002
    passed, report = compare(scaled, mi_k)
    assert not passed, "a 0.2 % longer depth must fail:\n" + report


def test_power_geometric_normal_for_shading_normal_fails(ply_path, renders):
    """pbr's geo_normal where Mitsuba gives sh_normal: differs on the smooth-normal PLY."""
    _, mi_k = renders
    geo = pbr_passes(scene_dict(ply_path, AOVS.replace("nn:sh_normal", "nn:geo_normal")))
    passed, report = compare(geo, mi_k)
    assert not passed, "the geometric normal must not pass as the shading normal:\n" + report


@pytest.mark.slow
def test_sh_normal_is_the_normal_mapped_frame(ply_path, tmp_path):
    """A normal-mapped floor: sh_normal is the BSDF's perturbed shading normal (Mitsuba's
    BSDF::sh_frame), not the interaction's. (bumpmap is left out: Mitsuba 3.9.1's
    bumpmap::sh_frame returns its frame relative to the shading frame, not in world space;
    pbr gives the world-space normal for both.)"""
    from pbr.image import write_exr
    u, v = np.meshgrid((np.arange(32) + 0.5) / 32, (np.arange(32) + 0.5) / 32)
    n = np.stack([0.4 * np.sin(6 * np.pi * u), 0.3 * np.cos(4 * np.pi * v), np.ones_like(u)], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    write_exr(tmp_path / "normals.exr", ((n + 1) / 2).astype(np.float32))
    d = scene_dict(ply_path)
    d["floor"]["bsdf"] = {"type": "normalmap", "bsdf": d["floor"]["bsdf"],
                          "normalmap": {"type": "bitmap", "filename": str(tmp_path / "normals.exr"), "raw": True}}
    pbr_k, mi_k = pbr_passes(d), mitsuba_passes(d)
    passed, report = compare(pbr_k, mi_k)
    assert passed, report
    flat = pbr_passes(scene_dict(ply_path))
    assert not compare(flat, mi_k)[0], "the perturbed normals must differ from the unperturbed ones"


def test_shape_index_counts_from_one():
    """shape_index is 1 + the shape's position in the scene, 0 where nothing is hit (as
    Mitsuba's scalar variants; its JIT variants write registry ids instead)."""
    d = {"type": "scene", "integrator": {"type": "aov", "aovs": "s:shape_index"},
         "sensor": {"type": "orthographic", "to_world": Transform.lookat([0, 0, 5], [0, 0, 0], [0, 1, 0]).matrix.tolist(),
                    "film": {"type": "hdrfilm", "width": 8, "height": 4, "rfilter": {"type": "box"}},
                    "sampler": {"type": "independent", "sample_count": 1}},
         "left": {"type": "rectangle", "to_world": [[0.25, 0, 0, 0.5], [0, 0.25, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]},
         "right": {"type": "rectangle", "to_world": [[0.25, 0, 0, -0.5], [0, 0.25, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}}
    img = np.asarray(pbr.render(pbr.load_dict(d), spp=4))[..., 0]
    assert set(np.unique(img)) == {0.0, 1.0, 2.0}, np.unique(img)
    assert (img[:, 0] == 0).all() and (img[:, -1] == 0).all()       # film: 2 × 1 units; squares of 0.5 on pixel edges
