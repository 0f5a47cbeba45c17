"""The `whitted` integrator against `path` where both are exact, and inside `moment` and `aov`.

The scene: one diffuse (or smooth plastic: a delta coat over a diffuse base) floor (y = 0,
facing up) lit by a point, a spot and a directional light,
a gold mirror and a glass sheet (a single dielectric interface, η = 1.5), both vertical. A ray
leaving the floor goes up (d.y > 0) and reflection or refraction at a vertical plane keeps the
sign of d.y, so no light path returns to the floor: the radiance is, exactly, direct light
from delta lights at the floor, reached through chains of specular bounces. `path` estimates
that by choosing one lobe at each dielectric hit; `whitted` follows both deterministically.

Statistics. On the camera ray through each pixel centre, whitted's value is the expectation of
path's over its random choices (the light picked for next-event estimation, the lobe at each
dielectric hit). path is run N times per ray; per ray, on the luminance, z = (mean_path − whitted) /
(s/√N) with s the sample standard deviation (a float32 floor of 1e-6·(1 + |whitted|) where
path never varies), Sidak-corrected over the rays at α = 0.005; and the same for the
mean over all rays. N is large enough that the rarest contributing choice (glass reflection,
F ≈ 4 % at normal incidence, times a 1/3 light pick) is drawn ~200 times per ray.
The power test: whitted with max_depth 3 (it misses the chains through the glass to the
floor behind it and to the mirror) fails the same test.
"""
from __future__ import annotations

import drjit as dr
import numpy as np
import pytest
from scipy import stats

import pbr
from pbr import jit as jt
from pbr.core.transform import Transform

WIDTH, HEIGHT = 24, 18
N_PATH = 16384
LUMINANCE = np.array([0.212671, 0.715160, 0.072169])
ALPHA = 0.005


CHECKER = {"type": "checkerboard", "color0": {"type": "rgb", "value": [0.8, 0.7, 0.6]},
           "color1": {"type": "rgb", "value": [0.2, 0.3, 0.5]},
           "to_uv": Transform.scale([8, 8, 1]).matrix.tolist()}
FLOORS = {"diffuse": {"type": "diffuse", "reflectance": CHECKER},
          # a smooth coat (delta reflection) over a diffuse base: both kinds of lobe at one hit
          "plastic": {"type": "plastic", "diffuse_reflectance": CHECKER, "int_ior": 1.9}}


def scene_dict(integrator: dict, floor: str = "diffuse") -> dict:
    def m(t):
        return t.matrix.tolist()
    return {
        "type": "scene",
        "integrator": integrator,
        "sensor": {"type": "perspective", "fov": 50,
                   "to_world": m(Transform.lookat([0.8, 2.6, 4.5], [-0.2, 0.5, -0.8], [0, 1, 0])),
                   "film": {"type": "hdrfilm", "width": WIDTH, "height": HEIGHT, "pixel_format": "rgb",
                            "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent", "sample_count": 4}},
        "floor": {"type": "rectangle", "to_world": m(Transform.rotate([1, 0, 0], -90) @ Transform.scale([4, 4, 1])),
                  "bsdf": FLOORS[floor]},
        "mirror": {"type": "rectangle",     # x = −1.5, facing +x, y in [0, 2]
                   "to_world": m(Transform.translate([-1.5, 1.0, 0.0]) @ Transform.rotate([0, 1, 0], 90)
                                 @ Transform.scale([2.5, 1.0, 1.0])),
                   "bsdf": {"type": "conductor", "material": "Au"}},
        "glass": {"type": "rectangle",      # z = −1, facing +z, x in [−1.4, 1.6], y in [0, 1.6]
                  "to_world": m(Transform.translate([0.1, 0.8, -1.0]) @ Transform.scale([1.5, 0.8, 1.0])),
                  "bsdf": {"type": "dielectric", "int_ior": 1.5}},
        "point": {"type": "point", "position": [0.6, 2.2, 0.8], "intensity": {"type": "rgb", "value": [3, 3, 2.5]}},
        "spot": {"type": "spot", "to_world": m(Transform.lookat([-0.5, 3.0, -2.5], [0.3, 0, -1.8], [0, 0, 1])),
                 "intensity": {"type": "rgb", "value": [6, 4, 2]}, "cutoff_angle": 35},
        "sun": {"type": "directional", "direction": [0.4, -1.0, -0.3], "irradiance": {"type": "rgb", "value": [0.6, 0.7, 0.8]}},
    }


def per_ray(integrator: dict, n_per_ray: int, chunk: int = 4096, floor: str = "diffuse"):
    """(n_per_ray, rays) luminance of ``integrator`` on the camera rays through pixel centres."""
    scene = pbr.load_dict(scene_dict(integrator, floor))
    cam = scene.sensors[0]
    rays = WIDTH * HEIGHT
    out = []
    for k in range(0, n_per_ray, chunk):
        m = min(chunk, n_per_ray - k)
        i = dr.arange(jt.UInt32, rays * m) % rays
        x = (jt.Float(i % WIDTH) + 0.5) / WIDTH
        y = (jt.Float(i // WIDTH) + 0.5) / HEIGHT
        ray, _ = cam.sample_ray(jt.Array2f(x, y))
        rng = cam.sampler.rng(rays * m, 7, k // chunk)
        L, _ = scene.integrator.sample(scene, rng, ray, True)
        rgb = np.stack([np.asarray(c) for c in (L.x, L.y, L.z)], -1).reshape(m, rays, 3)
        out.append(rgb @ LUMINANCE)
    return np.concatenate(out)


@pytest.fixture(scope="module", params=list(FLOORS))
def floor_and_path(request):
    return request.param, per_ray({"type": "path", "max_depth": 8}, N_PATH, floor=request.param)


def z_test(path: np.ndarray, whitted: np.ndarray):
    """(Sidak-corrected p of the worst ray, p of the mean over rays)."""
    n = len(path)
    floor = 1e-6 * (1.0 + np.abs(whitted))
    z = (path.mean(0) - whitted) / np.sqrt(path.var(0, ddof=1) / n + floor ** 2)
    p = 2 * stats.norm.sf(np.abs(z))
    per_sample_mean = path.mean(1)                          # (n,): each sample's mean over rays
    zm = (per_sample_mean.mean() - whitted.mean()) / (per_sample_mean.std(ddof=1) / np.sqrt(n) + 1e-7)
    return 1 - (1 - p.min()) ** p.size, 2 * stats.norm.sf(abs(zm))


@pytest.mark.slow
def test_whitted_equals_path_with_delta_lights_and_specular_chains(floor_and_path):
    floor, path_samples = floor_and_path
    w = per_ray({"type": "whitted", "max_depth": 8}, 1, floor=floor)
    assert np.array_equal(w, per_ray({"type": "whitted", "max_depth": 8}, 2, floor=floor)[1:])  # deterministic
    w = w[0]
    assert (w > 0.01).mean() > 0.5                  # most of the image is lit
    p_ray, p_mean = z_test(path_samples, w)
    assert p_ray > ALPHA and p_mean > ALPHA, (p_ray, p_mean)


@pytest.mark.slow
def test_power_whitted_missing_the_chains_through_glass_fails(floor_and_path):
    floor, path_samples = floor_and_path
    w = per_ray({"type": "whitted", "max_depth": 3}, 1, floor=floor)[0]
    p_ray, p_mean = z_test(path_samples, w)
    assert min(p_ray, p_mean) < ALPHA, (p_ray, p_mean)


def test_whitted_sees_area_lights_and_runs_inside_moment_and_aov():
    d = scene_dict({"type": "aov", "aovs": "dd:depth", "rad": {"type": "moment", "nested": {"type": "whitted"}}})
    d["lamp"] = {"type": "rectangle", "to_world": Transform.translate([0.0, 0.5, 0.0]).matrix.tolist(),
                 "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [2.0, 3.0, 4.0]}}}
    scene = pbr.load_dict(d)
    img = pbr.render(scene, spp=4, progress=False)
    ch = img.channels
    assert ch[:3] == ("R", "G", "B") and "m2.Y" in ch and "dd.T" in ch
    # the lamp (facing the camera at +z) covers the image centre: its radiance, exactly
    rgb = np.asarray(img)[HEIGHT // 2, WIDTH // 2, :3]
    assert np.allclose(rgb, [2.0, 3.0, 4.0], rtol=1e-6), rgb


def test_whitted_max_depth_must_be_finite():
    from pbr.errors import SceneError
    with pytest.raises(SceneError, match="finite max_depth"):
        pbr.load_dict(scene_dict({"type": "whitted", "max_depth": -1}))
    dr.sync_thread()


@pytest.mark.slow
@pytest.mark.parametrize("integrator", [{"type": "whitted"}, {"type": "path", "max_depth": 2}],
                         ids=["whitted", "path"])
def test_integrators_filter_mip_textures_by_the_camera_footprint(tmp_path, integrator):
    """A 1-texel checkerboard floor seen at a grazing angle through one sample per pixel: with
    filter_type 'trilinear' or 'ewa' (footprints from the camera's ray differentials) the error
    against the pixel averages (bilinear at 256 spp) is less than half the bilinear one's, for
    whitted and for path (direct light only, so that both see the same image)."""
    from PIL import Image as PILImage
    N = 256
    PILImage.fromarray(((np.indices((N, N)).sum(0) % 2) * 255).astype(np.uint8)).save(tmp_path / "c.png")

    def scene(filter_type):
        return pbr.load_dict({
            "type": "scene", "integrator": integrator,
            "sensor": {"type": "perspective", "fov": 50,
                       "to_world": Transform.lookat([0, 0.6, 3.0], [0, 0.0, -2.0], [0, 1, 0]).matrix.tolist(),
                       "film": {"type": "hdrfilm", "width": 48, "height": 32, "rfilter": {"type": "box"}},
                       "sampler": {"type": "independent", "sample_count": 1}},
            "floor": {"type": "rectangle",
                      "to_world": (Transform.rotate([1, 0, 0], -90) @ Transform.scale([4, 4, 1])).matrix.tolist(),
                      "bsdf": {"type": "diffuse", "reflectance": {"type": "bitmap", "filename": str(tmp_path / "c.png"),
                                                                  "raw": True, "filter_type": filter_type}}},
            "sun": {"type": "directional", "direction": [0, -1, 0], "irradiance": {"type": "rgb", "value": [3.14159, 3.14159, 3.14159]}},
        })
    truth = np.asarray(pbr.render(scene("bilinear"), spp=256, seed=1, progress=False))[..., 0]
    hit = truth > 0
    err = {}
    for f in ("bilinear", "trilinear", "ewa"):
        img = np.asarray(pbr.render(scene(f), spp=1, seed=2, progress=False))[..., 0]
        err[f] = np.sqrt(np.mean((img - truth)[hit] ** 2))
    assert err["trilinear"] < 0.5 * err["bilinear"] and err["ewa"] < 0.5 * err["bilinear"], err
