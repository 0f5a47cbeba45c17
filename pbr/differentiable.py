"""Differentiable renders: ``pbr.render(scene, params=params, ...)``, as Mitsuba's mi.render.

    params = pbr.traverse(scene)
    key = "red.reflectance.value"
    dr.enable_grad(params[key])
    params.update()
    image = pbr.render(scene, params=params, spp=16, seed=0)    # jt.TensorXf (H, W, 3)
    dr.forward(params[key])          # or: dr.backward(loss(image))
    dI = dr.grad(image)              # (dr.grad(params[key]) after backward)

The image is the primal render (pbr.renderer, bit for bit the image pbr.render(scene, spp,
seed) gives) as a node of Dr.Jit's AD graph (a dr.CustomOp, Mitsuba's _RenderOp): forward
mode asks the integrator's replayed passes for the derivative image, backward mode sends
the image's gradient back through them into the parameters (pbr.integrators.ad). Those
passes draw from ``seed_grad`` (default: Mitsuba's choice, sample_tea_32(seed, 1)), so that
the gradient's noise is independent of the primal image's.

The render makes the scene's copies of each enabled parameter AD leaves: its entries in the
kind tables (Scene.ad_values, pbr.kinds), or for a bitmap's or envmap's ``data`` the tensor
of the texture the plugin reads; it maps the parameters' tangents onto the leaves and the
leaves' adjoints back onto the parameters (AttachedValues). The next differentiable render
makes them anew. Refused, naming the key (pbr.errors.ParameterError): a parameter Mitsuba
marks non-differentiable, one that pbr cannot differentiate yet (geometry, cameras,
mip-mapped bitmaps), and a gradient that comes out NaN.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import drjit as dr
import numpy as np

from . import jit as jt
from .emitters.envmap import EnvironmentMap
from .errors import ParameterError, SceneError
from .film import splats
from .parameters import ParamFlags
from .textures.bitmap import Bitmap
from .textures.gathered import GatheredTexture2D
from .renderer import DEFAULT_MAX_LANES, camera_samples, pass_samples, plan_passes, prepare, render as primal_render


def sample_tea_32(v0: int, v1: int, rounds: int = 4) -> int:
    """Mitsuba's sample_tea_32: the first word of TEA-encrypting (v0, v1)."""
    s = 0
    mask = 0xFFFFFFFF
    for _ in range(rounds):
        s = (s + 0x9E3779B9) & mask
        v0 = (v0 + ((((v1 << 4) & mask) + 0xA341316C) ^ (v1 + s) ^ ((v1 >> 5) + 0xC8013EA4))) & mask
        v1 = (v1 + ((((v0 << 4) & mask) + 0xAD90777D) ^ (v0 + s) ^ ((v0 >> 5) + 0x7E95761E))) & mask
    return v0


@dataclass
class Leaf:
    """A kind table's column made an AD leaf: entry ``index`` holds parameter ``key``, as
    its value (``how`` "value" or "param") or its mean over colours ("mean")."""
    array: object
    index: int
    key: str
    how: str


class AttachedValues(Mapping):
    """The places {(id(plugin), attribute): key} a differentiable render differentiates.
    pbr.kinds asks for each column that holds one (``attach``), which becomes an AD leaf of
    its own: the kernels read the leaves, and the leaves' gradients are set from the
    parameters' (forward) or added to them (backward), as the chain rule of the map from a
    parameter to its columns (a colour, a number broadcast to a colour, their means)."""

    def __init__(self, params, where: dict):
        self._params, self._where = params, where
        self.leaves: list[Leaf] = []
        self._swapped: list = []        # (plugin, its texture before attach_texels, the one after)

    def __getitem__(self, place):
        return self._where[place]

    def __iter__(self):
        return iter(self._where)

    def __len__(self):
        return len(self._where)

    def __bool__(self) -> bool:       # differentiating something, if only texels
        return bool(self.leaves) or bool(self._where)

    @property
    def used(self) -> set:
        return {leaf.key for leaf in self.leaves}

    def attach(self, column, entries: dict, how: str):
        """``column`` (its entries {index: place} differentiated) as a new AD leaf."""
        leaf = type(column)(column)
        dr.make_opaque(leaf)
        dr.enable_grad(leaf)
        self.leaves += [Leaf(leaf, i, self._where[place], how) for i, place in entries.items()]
        return leaf

    def attach_texels(self, plugin, key: str) -> None:
        """The texels of a bitmap or an envmap (key ``data``) as an AD leaf: the plugin reads
        them through a GatheredTexture2D of the leaf until ``restore``."""
        old = plugin.texture
        leaf = jt.TensorXf(dr.detach(old.tensor()))
        dr.make_opaque(leaf)
        dr.enable_grad(leaf)
        plugin.texture = GatheredTexture2D(leaf, old.filter_mode(), old.wrap_mode())
        self._swapped.append((plugin, old, plugin.texture))
        self.leaves.append(Leaf(leaf, -1, key, "halo" if isinstance(plugin, EnvironmentMap) else "texels"))

    def restore(self) -> None:
        """The plugins' own textures again (attach_texels), except where params.update() has
        since given a plugin new texels: its new texture stays."""
        for plugin, texture, gathered in reversed(self._swapped):
            if plugin.texture is gathered:
                plugin.texture = texture
        self._swapped.clear()

    def _is_colour(self, key: str) -> bool:
        return dr.size_v(type(self._params[key])) == 3

    def set_leaf_grads(self, grads: dict) -> None:
        """Leaf gradients from the parameters' tangents ``grads`` {key: value}."""
        for leaf in self.leaves:
            g = grads.get(leaf.key)
            if g is None:
                continue
            if leaf.how in ("texels", "halo"):
                dr.set_grad(leaf.array, jt.TensorXf(_with_halo(g.numpy()) if leaf.how == "halo" else g))
                continue
            if leaf.how == "mean" and self._is_colour(leaf.key):
                g = (g[0] + g[1] + g[2]) * (1.0 / 3.0)
            current = dr.grad(leaf.array)
            index = dr.arange(jt.UInt32, dr.width(leaf.array))
            dr.set_grad(leaf.array, dr.select(index == leaf.index, type(leaf.array)(g), current))

    def parameter_grads(self) -> dict:
        """{key: ∂loss/∂parameter} from the leaves' gradients (after a backward pass)."""
        out: dict = {}
        for leaf in self.leaves:
            if leaf.how in ("texels", "halo"):
                g = dr.grad(leaf.array)
                out[leaf.key] = jt.TensorXf(_halo_adjoint(g.numpy())) if leaf.how == "halo" else g
                continue
            g = dr.gather(type(leaf.array), dr.grad(leaf.array), jt.UInt32(leaf.index))
            colour = self._is_colour(leaf.key)
            if dr.size_v(type(g)) == 3 and not colour:          # a number broadcast to a colour
                g = g[0] + g[1] + g[2]
            elif leaf.how == "mean" and colour:                  # d mean / d colour = 1/3 each
                g = jt.Array3f(g * (1.0 / 3.0))
            out[leaf.key] = g if leaf.key not in out else out[leaf.key] + g
        return out

    def clear(self) -> None:
        for leaf in self.leaves:
            dr.clear_grad(leaf.array)


def _with_halo(t: np.ndarray) -> np.ndarray:
    """An envmap's texels (H, W + 2, C) with the halo columns copied from the opposite
    edges, as pbr.traverse's update rewrites them: the texture's tangent of a data tangent."""
    inner = t[:, 1:-1]
    return np.ascontiguousarray(np.concatenate([inner[:, -1:], inner, inner[:, :1]], axis=1), np.float32)


def _halo_adjoint(g: np.ndarray) -> np.ndarray:
    """The adjoint of _with_halo: a halo column's gradient goes to the edge it copies."""
    out = np.zeros_like(g)
    out[:, 1:-1] = g[:, 1:-1]
    out[:, -2] += g[:, 0]
    out[:, 1] += g[:, -1]
    return out


def enabled_keys(params) -> list:
    """The keys of ``params`` whose values have their gradient enabled."""
    return [k for k in params.keys() if dr.is_array_v(params[k]) and dr.grad_enabled(params[k])]


def attach(scene, params, keys: list) -> None:
    """Make the scene's copies of the parameters ``keys`` AD leaves (module docstring)."""
    where, texels = {}, []
    for key in keys:
        if params.flags(key) & (ParamFlags.NonDifferentiable | ParamFlags.ReadOnly):
            raise ParameterError(key, "Mitsuba marks it non-differentiable: disable its gradient "
                                      "(dr.disable_grad) before a differentiable render")
        plugin = params._entry(key).chain[-1]
        if isinstance(plugin, (Bitmap, EnvironmentMap)) and key.endswith(".data"):
            if getattr(plugin, "filter_type", "bilinear") in ("trilinear", "ewa"):
                raise ParameterError(key, f"pbr cannot differentiate a {plugin.filter_type}-filtered "
                                          "bitmap yet (its mip map): use filter_type bilinear")
            texels.append((plugin, key))
        else:
            where[(id(plugin), key.rsplit(".", 1)[1])] = key
    previous = scene.ad_values
    if isinstance(previous, AttachedValues):
        previous.restore()
    attached = AttachedValues(params, where)
    for plugin, key in texels:
        attached.attach_texels(plugin, key)
    scene.ad_values = attached if keys else {}
    if keys or isinstance(previous, AttachedValues):
        scene.parameters_changed(emitters=True)
    missing = [k for k in keys if k not in attached.used]
    if missing:
        attached.restore()
        scene.ad_values = {}
        scene.parameters_changed(emitters=True)
        raise ParameterError(missing[0], "pbr cannot differentiate this parameter yet (only the "
                                         "constant textures and numbers of BSDFs and emitters, and "
                                         "bitmap and envmap texels)")


def render(scene, params, spp=None, seed=0, seed_grad=0, sensor=0, integrator=None,
           max_lanes=DEFAULT_MAX_LANES):
    """The image of ``scene`` as a jt.TensorXf (H, W, channels) attached to the AD graph of
    the enabled parameters of ``params`` (module docstring)."""
    integ = integrator if integrator is not None else scene.integrator
    keys = enabled_keys(params)
    if keys and not getattr(integ, "differentiable", False):
        raise SceneError(f"integrator {type(integ).__name__} is not differentiable: use 'prb' or "
                         f"'prb_basic' to differentiate {', '.join(keys)}", scene.location)
    seed = int(seed)
    seed_grad = int(seed_grad) or sample_tea_32(seed, 1)
    if seed_grad == seed:
        raise ValueError("seed and seed_grad must differ: the gradient's noise must be independent "
                         "of the primal image's")
    attach(scene, params, keys)
    passes = ReplayPasses(scene, params, keys, spp, seed, seed_grad, sensor, integrator, max_lanes)
    values = {k: params[k] for k in keys}
    if not keys:
        return passes.primal()
    return dr.custom(_RenderOp, values, passes)


class _RenderOp(dr.CustomOp):
    """The render as one node of the AD graph (Mitsuba's _RenderOp)."""

    def eval(self, values, passes):
        self.passes = passes
        return passes.primal()

    def forward(self):
        self.set_grad_out(self.passes.forward(self.grad_in("values")))

    def backward(self):
        self.set_grad_in("values", self.passes.backward(self.grad_out()))

    def name(self):
        return "pbr.render"


@dataclass
class ReplayPasses:
    """The primal render and the integrator's forward and backward passes, pass by pass."""
    scene: object
    params: object
    keys: list
    spp: object
    seed: int
    seed_grad: int
    sensor: int
    integrator: object
    max_lanes: int

    def primal(self):
        with dr.suspend_grad():
            image = primal_render(self.scene, spp=self.spp, seed=self.seed, sensor=self.sensor,
                                  integrator=self.integrator, max_lanes=self.max_lanes)
        return jt.TensorXf(image.array)

    def _setup(self):
        setup = prepare(self.scene, self.spp, self.seed_grad, self.sensor, self.integrator, self.max_lanes)
        objs = (setup.scene, setup.cam, setup.sampler, setup.integ, setup.film, setup.offset, setup.window,
                setup.film.rfilter.is_box)
        return setup, objs

    def _passes(self, setup, objs):
        """(pass arguments of camera_samples, its lanes) of every pass of the render."""
        for p in plan_passes(setup.n_pixels, setup.spp, self.max_lanes):
            args = tuple(dr.opaque(jt.UInt32, v) for v in (self.seed_grad, p.spp, p.pixel_start, p.sample_start))
            yield (objs, p.pixel_count * p.spp) + args

    def _replay(self, args, mode, dL_of=None):
        """The primal pass of the lanes, then the replay in ``mode``; -> (camera samples, dL)."""
        integ, scene = args[0][3], args[0][0]
        cs = camera_samples(*args)
        L = integ.sample_ad(dr.ADMode.Primal, scene, cs.rng, cs.ray, None, None, True)
        dr.eval(L)
        cs = camera_samples(*args)          # the same streams: the replay draws what the primal drew
        dL = None if dL_of is None else dL_of(cs)
        return cs, integ.sample_ad(mode, scene, cs.rng, cs.ray, dL, L, True)

    def forward(self, tangents: dict):
        """The derivative image ∂I/∂θ·δθ along the parameters' tangents {key: δθ}."""
        attached = self.scene.ad_values
        attached.clear()
        attached.set_leaf_grads(tangents)
        setup, objs = self._setup()
        sums = splats.zero_sums(setup.film, len(setup.channels))
        nonfinite = dr.zeros(jt.UInt32, 1)     # (Dr.Jit's scatter-adds drop NaN values: counted first)
        with dr.suspend_grad():
            for args in self._passes(setup, objs):
                cs, dL = self._replay(args, dr.ADMode.Forward)
                values = self.scene.mode.film_rgb(dL * cs.weight)
                bad = ~(dr.isfinite(values[0]) & dr.isfinite(values[1]) & dr.isfinite(values[2]))
                dr.scatter_reduce(dr.ReduceOp.Add, nonfinite, jt.UInt32(1), jt.UInt32(0), bad)
                splats.put(setup.film, sums, cs.pixel if objs[-1] else cs.pos, values)
                dr.eval(sums, nonfinite)
            image = splats.develop(setup.film, sums)
        dr.eval(image)
        attached.clear()
        if nonfinite[0] > 0:
            raise ParameterError(", ".join(self.keys), f"the derivative of {nonfinite[0]} samples is NaN "
                                                       "or infinite")
        return image

    def backward(self, grad_image) -> dict:
        """{key: ∂loss/∂θ = Σ_pixels δI·∂I/∂θ} for δI = ``grad_image``."""
        attached = self.scene.ad_values
        attached.clear()
        setup, objs = self._setup()
        film, box = setup.film, objs[-1]
        weight = splats.zero_sums(film, 0)
        with dr.suspend_grad():
            for args in self._passes(setup, objs):
                _, (corner, pos) = pass_samples(*args)
                splats.put(film, weight, corner if box else pos, [])
            dr.eval(weight)
            grad = jt.TensorXf(grad_image)
            n_channels = grad.shape[2]
            pixel_grads = [dr.gather(jt.Float, grad.array, dr.arange(jt.UInt32, dr.width(weight[0])) * n_channels + c)
                           for c in range(n_channels)]

            def adjoint_radiance(cs):
                dv = splats.adjoint(film, pixel_grads, weight[0], cs.pixel if box else cs.pos)
                return jt.Array3f(*dv) * cs.weight
            for args in self._passes(setup, objs):
                self._replay(args, dr.ADMode.Backward, adjoint_radiance)
                dr.eval()
        grads = attached.parameter_grads()
        attached.clear()
        for key, g in grads.items():
            dr.eval(g)
            if not dr.all(dr.isfinite(g), axis=None):
                raise ParameterError(key, f"its gradient has NaN or infinite values ({g})")
        return {k: grads.get(k, dr.zeros(type(self.params[k]), 1)) for k in self.keys}
