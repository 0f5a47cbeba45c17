"""Gradients of differentiable renders (pbr.render(scene, params=...)) against Mitsuba's, against
finite differences and against themselves (forward vs reverse mode), after Mitsuba's
test_ad_integrators.py.

Scene: tests/ad_scenes.py (12 × 12 pixels, a diffuse floor, a rough metal sphere, an area
light; textured: the floor's albedo a bitmap, and an envmap). Parameters: the floor's albedo,
the sphere's roughness, the light's radiance, the bitmap's and the envmap's texels. The
statistical tests compare block sums (4 × 4 pixels) of independent renders by Welch z scores
and a χ² test of their squares (ad_scenes.consistent); each test also shows that it can fail
(a gradient scaled by 1.05, of the wrong sign where the noise hides 5 %, or along a
mirrored tangent of the texels).
"""
from __future__ import annotations

import sys
from pathlib import Path

import drjit as dr
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.core.transform import Transform
from pbr.errors import ParameterError, SceneError

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ad_scenes import (ENV_TEXELS, FLOOR_TEXELS, KEYS, PLACES, TEXEL_KEYS, consistent, edited,  # noqa: E402
                       scene_dict, textured, z_scores)

import mitsuba as mi  # noqa: E402  (after pbr, which picks the LLVM library)

SEEDS = 16
SPP = {"prb": 32, "prb_basic": 128}
#: The parameters whose gradients a 5 % error shows in at SEEDS × SPP (else a sign error must).
SEES_5_PERCENT = {"albedo", "radiance"}


def _pbr_scene(integrator="prb"):
    scene = pbr.load_dict(scene_dict(Transform, integrator))
    return scene, pbr.traverse(scene)


def _forward_images(render, params, key, seeds, spp):
    """(seeds, H, W, C) forward-mode gradient images along a tangent of ones."""
    dr.enable_grad(params[key])
    params.update()
    images = []
    for s in seeds:
        image = render(params, spp=spp, seed=2 * s + 1, seed_grad=2 * s + 2)
        dr.forward(params[key])
        images.append(dr.grad(image).numpy())
    dr.disable_grad(params[key])
    params.update()
    return np.array(images)


def _pbr_gradients(integrator, name, seeds=range(SEEDS)):
    scene, params = _pbr_scene(integrator)
    return _forward_images(lambda p, **kw: pbr.render(scene, params=p, **kw), params, KEYS[name], seeds,
                           SPP[integrator])


@pytest.fixture(scope="module", params=["prb", "prb_basic"])
def integrator(request):
    return request.param


@pytest.mark.parametrize("name", list(KEYS))
def test_forward_gradient_matches_mitsubas(integrator, name):
    mi.set_variant("llvm_ad_rgb")
    scene = mi.load_dict(scene_dict(mi.ScalarTransform4f, integrator))
    params = mi.traverse(scene)
    theirs = _forward_images(lambda p, **kw: mi.render(scene, p, **kw), params, KEYS[name],
                             range(100, 100 + SEEDS), SPP[integrator])
    ours = _pbr_gradients(integrator, name)
    assert np.abs(ours).sum() > 0
    assert consistent(z_scores(ours, theirs)), name
    wrong = 1.05 * ours if name in SEES_5_PERCENT else -ours
    assert not consistent(z_scores(wrong, theirs)), name


def _primal(name, value, spp, seed):
    """The image of the scene loaded with parameter ``name`` = value (a scene of its own: see
    the report of pbr.freeze replaying a stale recording after edits back and forth)."""
    scene = pbr.load_dict(edited(scene_dict(Transform, "prb"), name, value))
    return pbr.render(scene, spp=spp, seed=seed).array


@pytest.mark.parametrize("name, h", [("albedo", 0.05), ("radiance", 0.5), ("roughness", 0.05)])
def test_forward_gradient_matches_central_differences(name, h):
    """(I(θ + h) - I(θ - h)) / 2h, both with one seed, over the colour's components at once
    (the tangent of ones). The image is linear in the radiance and, below rr_depth, a
    polynomial in the albedo whose samples do not move: there the difference is exact up to
    float32 (and its noise is the primal image's); the roughness moves the samples, so its
    difference is noisier and its test weaker."""
    node = scene_dict(Transform)
    for k in PLACES[name]:
        node = node[k]
    theta = np.asarray(node, np.float64)
    fd = []
    for s in range(SEEDS):
        up, down = ((theta + d).tolist() for d in (h, -h))
        fd.append((_primal(name, up, 64, 1000 + s) - _primal(name, down, 64, 1000 + s)) / (2 * h))
    ad = _pbr_gradients("prb", name)
    assert consistent(z_scores(ad, np.array(fd))), name
    wrong = 1.05 * ad if name in SEES_5_PERCENT else -ad
    assert not consistent(z_scores(wrong, np.array(fd))), name


@pytest.mark.parametrize("name", list(KEYS))
def test_reverse_mode_is_the_adjoint_of_forward_mode(integrator, name):
    """⟨∂I/∂θ·t, w⟩ = ⟨t, ∂⟨I, w⟩/∂θ⟩ for a random tangent t and random pixel weights w, with
    the same seed_grad (the same paths): equal up to float32 summation order."""
    scene, params = _pbr_scene(integrator)
    key = KEYS[name]
    rng = np.random.default_rng(7)
    x = params[key]
    colour = dr.size_v(type(x)) == 3
    t_host = rng.uniform(0.5, 1.5, 3 if colour else 1)
    t = jt.Color3f(*t_host.tolist()) if colour else jt.Float(float(t_host[0]))
    dr.enable_grad(x)
    params.update()
    image = pbr.render(scene, params=params, spp=16, seed=3, seed_grad=9)
    w = rng.uniform(-1.0, 1.0, image.shape).astype(np.float32)
    dr.set_grad(x, t)
    forward = float(np.sum(dr.forward_to(image).numpy() * w))
    image = pbr.render(scene, params=params, spp=16, seed=3, seed_grad=9)
    dr.backward(dr.sum(image * jt.TensorXf(w), axis=None))
    reverse = float(np.dot(np.asarray(dr.grad(x).numpy(), np.float64).ravel(), t_host))
    assert forward != 0.0
    assert reverse == pytest.approx(forward, rel=1e-4)


def test_one_instance_of_a_shared_kind():
    """A diffuse sphere too: the floor's, the sphere's (and the light's black) BSDFs are one
    kind, whose albedo column has an entry per instance; the sphere's gradient alone."""
    mi.set_variant("llvm_ad_rgb")

    def diffuse_ball(T):
        d = scene_dict(T, "prb")
        d["ball"]["bsdf"] = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.2, 0.5, 0.7]}}
        return d
    key = "ball.bsdf.reflectance.value"
    theirs_scene = mi.load_dict(diffuse_ball(mi.ScalarTransform4f))
    theirs = _forward_images(lambda p, **kw: mi.render(theirs_scene, p, **kw), mi.traverse(theirs_scene), key,
                             range(100, 100 + SEEDS), SPP["prb"])
    scene = pbr.load_dict(diffuse_ball(Transform))
    assert [len(k.instances) for k in scene.bsdf_kinds] == [3]
    ours = _forward_images(lambda p, **kw: pbr.render(scene, params=p, **kw), pbr.traverse(scene), key,
                           range(SEEDS), SPP["prb"])
    assert consistent(z_scores(ours, theirs))
    assert not consistent(z_scores(1.05 * ours, theirs))


def test_gaussian_filter_splats_and_their_adjoint():
    """The film's Gaussian filter (samples reach 2 × 2 pixels): the float splats of the
    derivative image (pbr/film/splats.py) against Mitsuba's ImageBlock, and their adjoint
    against them."""
    mi.set_variant("llvm_ad_rgb")
    key = KEYS["albedo"]
    theirs_scene = mi.load_dict(scene_dict(mi.ScalarTransform4f, "prb", rfilter="gaussian"))
    theirs = _forward_images(lambda p, **kw: mi.render(theirs_scene, p, **kw), mi.traverse(theirs_scene), key,
                             range(100, 100 + SEEDS), SPP["prb"])
    scene = pbr.load_dict(scene_dict(Transform, "prb", rfilter="gaussian"))
    params = pbr.traverse(scene)
    ours = _forward_images(lambda p, **kw: pbr.render(scene, params=p, **kw), params, key, range(SEEDS),
                           SPP["prb"])
    assert consistent(z_scores(ours, theirs))
    assert not consistent(z_scores(1.05 * ours, theirs))
    x = params[key]
    dr.enable_grad(x)
    params.update()
    t = (0.7, 1.1, 1.3)
    image = pbr.render(scene, params=params, spp=16, seed=3, seed_grad=9)
    w = np.random.default_rng(0).uniform(-1.0, 1.0, image.shape).astype(np.float32)
    dr.set_grad(x, jt.Color3f(*t))
    forward = float(np.sum(dr.forward_to(image).numpy() * w))
    image = pbr.render(scene, params=params, spp=16, seed=3, seed_grad=9)
    dr.backward(dr.sum(image * jt.TensorXf(w), axis=None))
    assert float(np.dot(dr.grad(x).numpy().ravel(), t)) == pytest.approx(forward, rel=1e-4)


def test_primal_image_unchanged_bit_for_bit():
    scene, params = _pbr_scene()
    plain = pbr.render(scene, spp=8, seed=5).array
    assert np.array_equal(pbr.render(scene, params=params, spp=8, seed=5).numpy(), plain)   # none enabled
    dr.enable_grad(params[KEYS["albedo"]])
    params.update()
    assert np.array_equal(pbr.render(scene, params=params, spp=8, seed=5).numpy(), plain)
    assert np.array_equal(pbr.render(scene, spp=8, seed=5).array, plain)


# ------------------------------------------------------------------ bad input (issue item 6)
def _render_with(key, integrator="prb"):
    scene, params = _pbr_scene(integrator)
    dr.enable_grad(params[key])
    params.update()
    return scene, params, pbr.render(scene, params=params, spp=4, seed=1)


def test_a_non_differentiable_parameter_is_refused_by_key():
    with pytest.raises(ParameterError, match=r"'sensor\.x_fov'.*(non-|not )differentiable"):
        _render_with("sensor.x_fov")


def test_a_parameter_pbr_cannot_differentiate_is_refused_by_key():
    with pytest.raises(ParameterError, match=r"'floor\.to_world'.*cannot differentiate"):
        _render_with("floor.to_world")


def test_a_nan_gradient_is_refused_by_key():
    _, params, image = _render_with(KEYS["albedo"])
    w = np.ones(image.shape, np.float32)
    w[10, 4, 0] = np.nan           # a pixel of the floor
    with pytest.raises(ParameterError, match=r"'floor\.bsdf\.reflectance\.value'.*NaN"):
        dr.backward(dr.sum(image * jt.TensorXf(w), axis=None))
    _, params, image = _render_with(KEYS["radiance"])
    dr.set_grad(params[KEYS["radiance"]], jt.Color3f(np.nan, 0.0, 0.0))
    with pytest.raises(ParameterError, match=r"'light\.emitter\.radiance\.value'.*NaN"):
        dr.forward_to(image)


def test_a_non_differentiable_integrator_is_refused():
    with pytest.raises(SceneError, match="integrator PathIntegrator is not differentiable"):
        _render_with(KEYS["albedo"], "path")


def test_seed_grad_must_differ_from_seed():
    scene, params = _pbr_scene()
    with pytest.raises(ValueError, match="seed and seed_grad must differ"):
        pbr.render(scene, params=params, spp=4, seed=3, seed_grad=3)


# ------------------------------------------------------------ bitmap and envmap texels
def _texel_tangent(name, shape):
    """A random tangent of the texels (H, W(+2), 3): periodic halo columns for the envmap (its
    halo repeats the opposite edges, in pbr's parameters as in Mitsuba's)."""
    t = np.random.default_rng(11).uniform(0.0, 2.0, shape).astype(np.float32)
    if name == "envmap":
        t[:, 0], t[:, -1] = t[:, -2], t[:, 1]
    return t


def _texel_gradients(load, render, traverse, name, tangent, seeds):
    """(seeds, H, W, C) derivative images along ``tangent`` of a textured scene's texels."""
    scene = load()
    params = traverse(scene)
    key = TEXEL_KEYS[name]
    dr.enable_grad(params[key])
    params.update()
    images = []
    for s in seeds:
        image = render(scene, params, spp=32, seed=2 * s + 1, seed_grad=2 * s + 2)
        # a forward traversal from the parameter (as dr.forward), with the tangent as its gradient:
        # Mitsuba's texture holds a copy of the parameter, which dr.forward_to(image) cannot reach
        dr.set_grad(params[key], type(params[key])(tangent))
        dr.enqueue(dr.ADMode.Forward, params[key])
        dr.traverse(dr.ADMode.Forward)
        images.append(dr.grad(image).numpy())
    return np.array(images)


@pytest.mark.parametrize("name", list(TEXEL_KEYS))
def test_texel_gradients_match_mitsubas(tmp_path, integrator, name):
    """A random tangent of every texel: its derivative image against Mitsuba's; the same
    tangent mirrored left to right (a wrong texel mapping) must fail."""
    mi.set_variant("llvm_ad_rgb")
    shape = FLOOR_TEXELS.shape if name == "bitmap" else (ENV_TEXELS.shape[0], ENV_TEXELS.shape[1] + 2, 3)
    t = _texel_tangent(name, shape)

    def ours(tangent):
        return _texel_gradients(lambda: pbr.load_dict(textured(scene_dict(Transform, integrator), tmp_path)),
                                lambda s, p, **kw: pbr.render(s, params=p, **kw), pbr.traverse,
                                name, tangent, range(SEEDS))
    theirs = _texel_gradients(
        lambda: mi.load_dict(textured(scene_dict(mi.ScalarTransform4f, integrator), tmp_path)),
        lambda s, p, **kw: mi.render(s, p, **kw), mi.traverse, name, t, range(100, 100 + SEEDS))
    good = ours(t)
    assert np.abs(good).sum() > 0
    assert consistent(z_scores(good, theirs)), name
    assert not consistent(z_scores(ours(np.ascontiguousarray(t[:, ::-1])), theirs)), name


@pytest.mark.parametrize("name, h", [("bitmap", 0.05), ("envmap", 0.1)])
def test_texel_gradients_match_central_differences(tmp_path, name, h):
    """Along the random tangent t: (I(T + h·t) - I(T - h·t)) / 2h of scenes loaded with those
    texels, one seed each side. The bitmap's samples do not move (the difference is exact up
    to float32); the envmap's sampling follows its texels, so its difference is noisier."""
    texels = FLOOR_TEXELS if name == "bitmap" else ENV_TEXELS
    shape = texels.shape if name == "bitmap" else (texels.shape[0], texels.shape[1] + 2, 3)
    t = _texel_tangent(name, shape)
    inner = t if name == "bitmap" else t[:, 1:-1]

    def image(sign, seed):
        edit = {"floor" if name == "bitmap" else "env_texels": texels + sign * h * inner}
        d = textured(scene_dict(Transform, "prb"), tmp_path, tag=f"{sign}", **edit)
        return pbr.render(pbr.load_dict(d), spp=64, seed=seed).array
    fd = np.array([(image(1, 1000 + s) - image(-1, 1000 + s)) / (2 * h) for s in range(SEEDS)])
    ad = _texel_gradients(lambda: pbr.load_dict(textured(scene_dict(Transform, "prb"), tmp_path)),
                          lambda s, p, **kw: pbr.render(s, params=p, **kw), pbr.traverse, name, t,
                          range(SEEDS))
    assert consistent(z_scores(ad, fd)), name
    assert not consistent(z_scores(1.05 * ad if name == "bitmap" else -ad, fd)), name


@pytest.mark.parametrize("name", list(TEXEL_KEYS))
def test_texel_reverse_mode_is_the_adjoint_of_forward_mode(tmp_path, name):
    """As for the other parameters, per texel: also the envmap's halo columns, whose
    gradients go to the edges they copy."""
    scene = pbr.load_dict(textured(scene_dict(Transform, "prb"), tmp_path))
    params = pbr.traverse(scene)
    key = TEXEL_KEYS[name]
    x = params[key]
    dr.enable_grad(x)
    params.update()
    t = _texel_tangent(name, x.shape)
    image = pbr.render(scene, params=params, spp=16, seed=3, seed_grad=9)
    w = np.random.default_rng(5).uniform(-1.0, 1.0, image.shape).astype(np.float32)
    dr.set_grad(x, jt.TensorXf(t))
    forward = float(np.sum(dr.forward_to(image).numpy() * w))
    image = pbr.render(scene, params=params, spp=16, seed=3, seed_grad=9)
    dr.backward(dr.sum(image * jt.TensorXf(w), axis=None))
    g = dr.grad(x).numpy()
    assert forward != 0.0
    assert float(np.sum(g * t)) == pytest.approx(forward, rel=1e-4)
    if name == "envmap":
        assert not g[:, 0].any() and not g[:, -1].any()      # the halo's own: none


def test_a_mip_mapped_bitmap_is_refused_by_key(tmp_path):
    d = textured(scene_dict(Transform, "prb"), tmp_path)
    d["floor"]["bsdf"]["reflectance"]["filter_type"] = "trilinear"
    scene = pbr.load_dict(d)
    params = pbr.traverse(scene)
    dr.enable_grad(params[TEXEL_KEYS["bitmap"]])
    params.update()
    with pytest.raises(ParameterError, match=r"'floor\.bsdf\.reflectance\.data'.*trilinear"):
        pbr.render(scene, params=params, spp=4, seed=1)


def test_adam_recovers_the_albedo():
    """dr.opt.Adam on the parameters themselves (opt[key] = params[key], params.update(opt)),
    as in Mitsuba's tutorials: the floor's albedo from (0.3, 0.6, 0.6) back to (0.7, 0.25, 0.15)
    against a 256-spp target."""
    import drjit.opt
    scene, params = _pbr_scene()
    key = KEYS["albedo"]
    truth = params[key].numpy().ravel()
    target = jt.TensorXf(pbr.render(scene, spp=256, seed=0).array)
    params[key] = jt.Color3f(0.3, 0.6, 0.6)
    params.update()
    opt = drjit.opt.Adam(lr=0.05)
    opt[key] = params[key]
    params.update(opt)
    for it in range(60):
        image = pbr.render(scene, params=params, spp=16, seed=it + 1)
        dr.backward(dr.mean(dr.square(image - target), axis=None))
        opt.step()
        opt[key] = dr.clip(opt[key], 0.0, 1.0)
        params.update(opt)
    assert np.abs(params[key].numpy().ravel() - truth).max() < 0.03      # reached: 0.015


@pytest.mark.parametrize("name", list(TEXEL_KEYS))
def test_texels_edited_after_a_differentiable_render_are_rendered(tmp_path, name):
    """An update of the texels between two differentiable renders (an optimiser's step) is
    what the second renders, and a plain render after it: the image of the edited scene
    loaded from scratch (the first render's leaf texture must not come back)."""
    scene = pbr.load_dict(textured(scene_dict(Transform, "prb"), tmp_path))
    params = pbr.traverse(scene)
    key = TEXEL_KEYS[name]
    dr.enable_grad(params[key])
    params.update()
    pbr.render(scene, params=params, spp=4, seed=1)
    inner = (FLOOR_TEXELS if name == "bitmap" else ENV_TEXELS)[::-1] * np.float32(0.5)
    params[key] = jt.TensorXf(inner if name == "bitmap" else np.concatenate(
        [inner[:, -1:], inner, inner[:, :1]], axis=1))
    dr.enable_grad(params[key])
    params.update()
    image = pbr.render(scene, params=params, spp=4, seed=1).numpy()
    edit = {"floor" if name == "bitmap" else "env_texels": inner}
    loaded = pbr.load_dict(textured(scene_dict(Transform, "prb"), tmp_path, tag="b", **edit))
    pbr.traverse(loaded)           # its parameters kernel inputs too, as the edited scene's
    fresh = pbr.render(loaded, spp=4, seed=1).array
    # within an ulp, not bit for bit: the leaf texture's gathered lookup (pbr.textures.gathered)
    # and the scene left attached after a differentiable render round apart from a fresh one
    # (the stale texture this guards against is off by up to 0.5)
    np.testing.assert_allclose(image, fresh, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(pbr.render(scene, spp=4, seed=1).array, fresh, rtol=1e-6, atol=1e-7)
