"""Layered BSDFs by a stochastic random walk between two interfaces (Guo, Hašan and
Zhao 2018, "Position-free Monte Carlo simulation for arbitrary layered BSDFs"), as
pbrt-v4's LayeredBxDF<Top, Bottom, twoSided = true>: a dielectric top interface
(pbr.bsdfs.layerlobes) over an opaque base, with an optional homogeneous medium of unit
extinction, single-scattering albedo ``albedo`` and Henyey–Greenstein asymmetry ``g``
filling a slab of optical thickness ``thickness``. Subclasses (the coateddiffuse and
coatedconductor plugins) give the two lobes at a point.

All three methods are Monte-Carlo estimates, each from its own per-lane PCG32 stream
seeded, as pbrt, by a hash of the directions (so a direction pair always gets the same
value: MIS weights built from pdf() are a deterministic function of the direction and
the balance/power heuristics still sum to 1):

* eval:   f(wo, wi) = f_top,R(wo, wi) + E[walk], the walk entering by refraction of wo,
          with next-event estimation towards wi (pre-sampled refraction wis of wi, MIS'd
          with the phase function / base lobe by the power heuristic), at most
          ``maxdepth`` events, Russian roulette after 3 when the throughput is below 1/4;
* sample: the path is sampled itself; the weight is its throughput f/p (exact, not
          eval/pdf of the sampled direction), BSDFSample.pdf is pdf()'s estimate at the
          sampled direction (pbrt's ``pdfIsProportional``: the integrators use bs.pdf for
          MIS only), except for a specular path, whose pdf is its discrete probability;
* pdf:    0.1/(4π) + 0.9 × (top reflection pdf + the TRT estimate), the TRT term as pbrt's
          (the base pdf between the two refracted directions, MIS'd with the product of
          the base's sample and the exit refraction pdf). It is a MIS weight, not the
          density of sample(): the TRT term is a density over the directions inside the
          coat, without the refraction's Jacobian (for a rough coat of η = 1.5 it
          integrates to ~1.9 over the hemisphere), so sample() is checked through its
          weights against eval(), not by a χ² against pdf() (tests/test_bsdf_layered.py).

Two-sided: from below (cos θo < 0) both directions are mirrored. The base is opaque, so
wo and wi on opposite sides give f = 0 (pdf: pbrt's uniform 0.1/(4π) only).

Three departures from pbrt-v4, all for correctness:

* between a specular top and a specular base, a scattering event's next-event estimate
  also follows the light's specular chains off the base and the top (_specular_chain),
  which pbrt's walk can never reach;
* the MIS weight of the strategy "sample the base (or the phase function), then evaluate the
  exit refraction towards wi" uses the density of the competing strategy at that direction,
  p_top(wi → −w) in the adjoint mode (how wis was drawn), where pbrt uses p_top(−w → wi):
  the two differ by the refraction's Jacobian, pbrt's weights then do not sum to 1 and its
  estimate is biased and not reciprocal (7σ in tests/test_bsdf_layered.py's reciprocity
  check at roughness 0.2);
* sample() keeps the path's f/pdf as one ratio, not the two products (in float32 the
  products of ~40 phase densities underflow, which pbrt's denormals only postpone).
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr

from .. import jit as jt
from ..frame import Frame
from ..samplers.bits import hash_words
from ..samplers.qmc import ONE_MINUS_EPSILON
from .base import BSDF, BSDFFlags, BSDFSample, TransportMode
from .layerlobes import channel_max, larger, same_hemisphere
from .microfacet import GGX, MicrofacetDistribution

FLOAT_MIN = 1.17549435e-38       # std::numeric_limits<float>::min(), pbrt's thickness floor
HASH_SEED = 0                    # pbrt's GetOptions().seed


@dataclass
class Layers:
    """The two interfaces and the medium at a point (per lane)."""
    top: object          # a DielectricLobe
    bottom: object       # a DiffuseLobe or ConductorLobe
    thickness: object    # jt.Float, >= FLOAT_MIN
    albedo: object       # jt.Spectrum; the medium is absent where it is 0
    g: object            # jt.Float
    medium: bool         # False: the albedo is the constant 0 (no medium code is traced)


@dataclass
class EvalWalk:
    """State of one eval() random walk (pbrt's LayeredBxDF::f loop)."""
    rng: object          # jt.PCG32
    f: object            # jt.Spectrum, the contributions so far
    beta: object         # jt.Spectrum, path throughput
    w: object            # jt.Array3f, direction of travel
    z: object            # jt.Float, depth in [0, thickness]
    depth: object        # jt.UInt32
    alive: object        # jt.Bool


@dataclass
class SampleWalk:
    """State of the sample() random walk (pbrt's LayeredBxDF::Sample_f loop)."""
    rng: object
    beta: object         # jt.Spectrum, pbrt's f/pdf: the path's ∏ f·|cos| over ∏ pdf, kept as one
                         # ratio (float32 products of ~40 phase densities underflow)
    pdf: object          # jt.Float, ∏ pdf (what a specular path reports)
    w: object
    z: object
    depth: object
    specular: object     # jt.Bool, every event so far specular
    alive: object
    done: object         # jt.Bool, the path has left through the top


def direction_bits(v):
    return (dr.reinterpret_array(jt.UInt32, jt.Float(c)) for c in (v.x, v.y, v.z))


def seeded_rng(words_a, words_b):
    """pbrt's RNG(Hash(seed, a), Hash(b)): a PCG32 stream per lane."""
    state = hash_words(HASH_SEED, *words_a)
    seq = hash_words(*words_b)
    return jt.PCG32(dr.width(state), state, seq)


def clip(x, lo, hi):
    return dr.select(x < lo, lo, dr.select(x > hi, hi, x))


def uniform(rng):
    u = rng.next_float32()
    return dr.select(u < ONE_MINUS_EPSILON, u, ONE_MINUS_EPSILON)


def power_heuristic(f, g):
    f2, g2 = dr.square(f), dr.square(g)
    return dr.select(dr.isinf(f2), 1.0, f2 / dr.select(f2 + g2 > 0, f2 + g2, 1.0))


def transmittance(dz, w):
    """Tr = exp(−|dz / cos θ|) through the unit-extinction medium; 1 for dz = 0."""
    return dr.select(dr.abs(dz) <= FLOAT_MIN, 1.0, dr.exp(-dr.abs(dz / w.z)))


def hg(g, cos_theta):
    """Henyey–Greenstein density (1 − g²) / (4π (1 + g² + 2g cos θ)^{3/2}), cos θ = wo·wi with
    both pointing away (pbrt's HenyeyGreenstein; pbr.phase.hg's plugin has the same)."""
    temp = 1.0 + dr.square(g) + 2.0 * g * cos_theta
    return dr.inv_four_pi * (1.0 - dr.square(g)) / (temp * dr.sqrt(temp))


def sample_hg(wo, g, u):
    """pbrt's SampleHenyeyGreenstein: wi about wo with density p(wo, wi) = HG(wo·wi)."""
    sqr_term = (1.0 - dr.square(g)) / (1.0 + g - 2.0 * g * u.x)
    cos_theta = dr.select(dr.abs(g) < 1e-3, 1.0 - 2.0 * u.x,
                          -(1.0 + dr.square(g) - dr.square(sqr_term)) / (2.0 * dr.select(g == 0, 1.0, g)))
    sin_theta = dr.safe_sqrt(1.0 - dr.square(cos_theta))
    sin_phi, cos_phi = dr.sincos(dr.two_pi * u.y)
    wi = Frame.from_normal(wo).to_world(jt.Array3f(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta))
    return wi, hg(g, cos_theta)


def walk_loop(state, cond, body, label: str):
    """dr.while_loop over one dataclass state, without Dr.Jit's loop-invariant optimisation
    (JitFlag.OptimizeLoops): with literal parameters (a zero reflectance, a smooth base) some
    state stays a folded literal in the first recording and becomes another one in the
    second, which aborts the loop."""
    with dr.scoped_set_flag(dr.JitFlag.OptimizeLoops, False):
        state, = dr.while_loop((state,), cond, lambda s: (body(s),), label=label)
    return state


def flip_mode(mode):
    return TransportMode.Importance if mode == TransportMode.Radiance else TransportMode.Radiance


class LayeredBSDF(BSDF):
    """Subclasses set ``max_depth``, ``n_samples``, ``flags`` and implement ``layers``."""
    max_depth: int = 10
    n_samples: int = 1

    def layers(self, si, active) -> Layers:
        raise NotImplementedError

    def _masked_out(self, ctx) -> bool:
        return (ctx.type_mask & self.flags & int(BSDFFlags.All)) == 0

    # -- eval --------------------------------------------------------------------------

    def eval(self, ctx, si, wo, active=True):
        n = dr.width(wo)
        if self._masked_out(ctx):
            return dr.zeros(jt.Spectrum, n)
        lay = self.layers(si, active)
        # pbrt's names: wo towards the viewer (pbr's si.wi), wi towards the light (pbr's wo)
        flip = si.wi.z < 0
        wo_p, wi_p = dr.select(flip, -si.wi, si.wi), dr.select(flip, -wo, wo)
        active = jt.Bool(active) & same_hemisphere(wo_p, wi_p)
        f = lay.top.f(wo_p, wi_p, ctx.mode) * self.n_samples
        rng = seeded_rng(direction_bits(wo_p), direction_bits(wi_p))
        for _ in range(self.n_samples):
            contribution, rng = self._eval_walk(lay, wo_p, wi_p, ctx.mode, rng, active)
            f = f + contribution
        return dr.select(active, f / self.n_samples * dr.abs(wi_p.z), 0.0)

    def _eval_walk(self, lay: Layers, wo, wi, mode, rng, active):
        top = lay.top
        wos = top.sample(wo, uniform(rng), jt.Array2f(uniform(rng), uniform(rng)), mode, False, True)
        wis = top.sample(wi, uniform(rng), jt.Array2f(uniform(rng), uniform(rng)), flip_mode(mode), False, True)
        alive = active & wos.valid & wis.valid
        n = dr.width(alive)
        state = EvalWalk(rng=rng, f=dr.zeros(jt.Spectrum, n), beta=wos.f * dr.abs(wos.wi.z) / wos.pdf,
                         w=wos.wi * 1.0, z=jt.Float(lay.thickness) + dr.zeros(jt.Float, n),
                         depth=dr.zeros(jt.UInt32, n), alive=alive & True)
        state = walk_loop(state, lambda s: s.alive & (s.depth < self.max_depth),
                          lambda s: self._eval_step(lay, s, wi, wis, mode), "layered_eval")
        return state.f, state.rng        # (while_loop updates the state's arrays in place)

    def _eval_step(self, lay: Layers, s: EvalWalk, wi, wis, mode) -> EvalWalk:
        """One event of the eval walk; the exit interface is the top (z = thickness)."""
        top, bottom, thick = lay.top, lay.bottom, lay.thickness
        beta, f, w, z, alive = s.beta, s.f, s.w, s.z, s.alive
        beta_max = channel_max(beta)
        rr = (s.depth > 3) & (beta_max < 0.25)
        q = larger(1.0 - beta_max, 0.0)
        alive = alive & (~(rr & (uniform(s.rng) < q)))
        beta = dr.select(rr, beta / (1.0 - q), beta)

        at_interface = alive
        if lay.medium:
            scatters = channel_max(lay.albedo) > 0
            dz = -dr.log(1.0 - uniform(s.rng)) * dr.abs(w.z)        # exponential, σ_t = 1
            zp = dr.select(w.z > 0, z + dz, z - dz)
            stuck = scatters & (zp == z)
            inside = alive & scatters & ~stuck & (0 < zp) & (zp < thick)
            f, beta, w, z = self._eval_scatter(lay, s.rng, inside, f, beta, w, z, zp, wi, wis, mode)
            z = dr.select(scatters & ~inside, clip(zp, 0.0, thick), z)
            at_interface = at_interface & (~(stuck | inside))
            passes = ~scatters
        else:
            passes = dr.full(jt.Bool, True, dr.width(alive))
        beta = dr.select(at_interface & passes, beta * transmittance(thick, w), beta)
        z = dr.select(at_interface & passes, dr.select(z == thick, 0.0, thick), z)

        at_top = z == thick
        uc_t, u_t = uniform(s.rng), jt.Array2f(uniform(s.rng), uniform(s.rng))
        uc_b, u_b = uniform(s.rng), jt.Array2f(uniform(s.rng), uniform(s.rng))
        bs_top = top.sample(-w, uc_t, u_t, mode, True, False)
        bottom_hit = at_interface & ~at_top
        if not bottom.specular:
            # next-event estimation along the pre-sampled refraction wis of wi
            wt = 1.0 if top.specular else power_heuristic(wis.pdf, bottom.pdf(-w, -wis.wi, mode))
            nee = (beta * bottom.f(-w, -wis.wi, mode) * dr.abs(wis.wi.z) * wt
                   * transmittance(thick, wis.wi) * wis.f / wis.pdf)
            f = dr.select(bottom_hit, f + nee, f)
        bs_bot = bottom.sample(-w, uc_b, u_b, mode, True, False)
        valid = dr.select(at_top, bs_top.valid, bs_bot.valid)
        bs_f, bs_pdf = dr.select(at_top, bs_top.f, bs_bot.f), dr.select(at_top, bs_top.pdf, bs_bot.pdf)
        bs_wi = dr.select(at_top, bs_top.wi, bs_bot.wi)
        alive = alive & (~at_interface | valid)
        moved = at_interface & valid
        beta = dr.select(moved, beta * bs_f * dr.abs(bs_wi.z) / dr.select(moved, bs_pdf, 1.0), beta)
        w = dr.select(moved, bs_wi, w)
        if not top.specular:
            # next-event estimation along the base's sampled direction, through the top
            f_exit = top.f(-w, wi, mode)
            wt = 1.0 if bottom.specular else power_heuristic(bs_pdf, top.pdf(wi, -w, flip_mode(mode), False, True))
            f = dr.select(moved & ~at_top, f + beta * transmittance(thick, w) * f_exit * wt, f)
        return EvalWalk(rng=s.rng, f=f, beta=beta, w=w, z=z, depth=s.depth + 1, alive=alive)

    @staticmethod
    def _eval_scatter(lay: Layers, rng, inside, f, beta, w, z, zp, wi, wis, mode):
        """A scattering event in the medium at depth zp: NEE through the top along wis and
        along the phase function's sample, then the walk continues in that direction."""
        top, bottom, thick = lay.top, lay.bottom, lay.thickness
        if top.specular and bottom.specular:
            light = LayeredBSDF._specular_chain(lay, w, zp, wis)
        else:
            wt = 1.0 if top.specular else power_heuristic(wis.pdf, hg(lay.g, dr.dot(-w, -wis.wi)))
            light = hg(lay.g, dr.dot(-w, -wis.wi)) * wt * transmittance(zp - thick, wis.wi)
        f = dr.select(inside, f + beta * lay.albedo * light * wis.f / wis.pdf, f)
        ps_wi, ps_pdf = sample_hg(-w, lay.g, jt.Array2f(uniform(rng), uniform(rng)))
        ok = inside & (ps_pdf > 0) & (ps_wi.z != 0)
        beta = dr.select(ok, beta * lay.albedo, beta)            # p/pdf = 1 for HG
        w = dr.select(ok, ps_wi, w)
        z = dr.select(ok, zp, z)
        if not top.specular:
            f_exit = top.f(-w, wi, mode)
            wt = power_heuristic(ps_pdf, top.pdf(wi, -w, flip_mode(mode), False, True))
            f = dr.select(ok & (w.z > 0), f + beta * transmittance(zp - thick, w) * f_exit * wt, f)
        return f, beta, w, z

    @staticmethod
    def _specular_chain(lay: Layers, w, zp, wis):
        """Phase function × transmittance from a scattering point at depth zp to the exit
        along u = −wis.wi, between a specular top and a specular base: straight up, or down
        along d = (u_x, u_y, −u_z) and off the base, then any number of round trips
        (top reflection R_t, base reflection F_b, transmittance a = Tr(thickness, u) each way):

            [p(−w, u) Tr(thickness − zp, u) + p(−w, d) Tr(zp, d) F_b a] / (1 − R_t F_b a²)

        pbrt-v4 connects only the straight path: no vertex of these chains but the scattering
        point can be sampled, so its estimate loses them (a white furnace of a slab over a
        mirror read 0.85)."""
        thick = lay.thickness
        u = -wis.wi
        d = jt.Array3f(u.x, u.y, -u.z)
        a = transmittance(thick, u)
        F_b = lay.bottom.delta_reflectance(u.z)
        R_t = lay.top.delta_reflectance(-u.z)                   # from inside
        up = hg(lay.g, dr.dot(-w, u)) * transmittance(zp - thick, u)
        down = hg(lay.g, dr.dot(-w, d)) * transmittance(zp, d) * F_b * a
        return (up + down) / (1.0 - R_t * F_b * dr.square(a))

    # -- pdf ---------------------------------------------------------------------------

    def pdf(self, ctx, si, wo, active=True):
        n = dr.width(wo)
        if self._masked_out(ctx):
            return dr.zeros(jt.Float, n)
        flip = si.wi.z < 0
        wo_p, wi_p = dr.select(flip, -si.wi, si.wi), dr.select(flip, -wo, wo)
        return dr.select(jt.Bool(active), self._pdf(self.layers(si, active), wo_p, wi_p, ctx.mode), 0.0)

    def _pdf(self, lay: Layers, wo, wi, mode):
        """pbrt's LayeredBxDF::PDF (wo, wi already on the +z side of wo)."""
        top, bottom = lay.top, lay.bottom
        rng = seeded_rng(direction_bits(wi), direction_bits(wo))
        same = same_hemisphere(wo, wi)
        pdf_sum = top.pdf(wo, wi, mode, True, False) * self.n_samples
        for _ in range(self.n_samples):
            wos = top.sample(wo, uniform(rng), jt.Array2f(uniform(rng), uniform(rng)), mode, False, True)
            wis = top.sample(wi, uniform(rng), jt.Array2f(uniform(rng), uniform(rng)), flip_mode(mode), False, True)
            ok = wos.valid & wis.valid
            if top.specular:
                term = bottom.pdf(-wos.wi, -wis.wi, mode)
            else:
                rs = bottom.sample(-wos.wi, uniform(rng), jt.Array2f(uniform(rng), uniform(rng)), mode)
                ok = ok & (rs.valid)
                if bottom.specular:
                    term = top.pdf(-rs.wi, wi, mode)
                else:
                    r_pdf = bottom.pdf(-wos.wi, -wis.wi, mode)
                    t_pdf = top.pdf(-rs.wi, wi, mode)
                    term = power_heuristic(wis.pdf, r_pdf) * r_pdf + power_heuristic(rs.pdf, t_pdf) * t_pdf
            pdf_sum = pdf_sum + dr.select(ok, term, 0.0)
        pdf_sum = dr.select(same, pdf_sum, 0.0)
        return dr.lerp(dr.inv_four_pi, pdf_sum / self.n_samples, 0.9)

    def eval_pdf(self, ctx, si, wo, active=True):
        return self.eval(ctx, si, wo, active), self.pdf(ctx, si, wo, active)

    # -- sample ------------------------------------------------------------------------

    def sample(self, ctx, si, sample1, sample2, active=True):
        n = dr.width(si.wi)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        if self._masked_out(ctx):
            active = dr.zeros(jt.Bool, n)
        lay = self.layers(si, active)
        flip = si.wi.z < 0
        wo = dr.select(flip, -si.wi, si.wi)
        first = lay.top.sample(wo, sample1, sample2, ctx.mode)
        active = active & (first.valid)
        walk = self._sample_walk(lay, wo, first, sample1, sample2, ctx.mode, active & ~first.reflection)
        ok = active & (first.reflection | (walk.done & walk.alive))
        w = dr.select(first.reflection, first.wi, walk.w)
        path_pdf = dr.select(first.reflection, first.pdf, walk.pdf)
        specular = dr.select(first.reflection, dr.full(jt.Bool, lay.top.specular, n), walk.specular)
        # f/pdf without the last cosine
        beta = dr.select(first.reflection, first.f / dr.select(first.pdf > 0, first.pdf, 1.0), walk.beta)
        weight = beta * dr.abs(w.z)
        # MIS uses pdf()'s estimate (pbrt's pdfIsProportional); a specular path its probability
        mis_pdf = dr.select(specular, path_pdf, self._pdf(lay, wo, w, ctx.mode))
        delta_or_glossy = dr.select(specular, jt.UInt32(int(BSDFFlags.DeltaReflection)),
                                    jt.UInt32(int(BSDFFlags.GlossyReflection)))
        bs = BSDFSample(wo=dr.select(flip, -w, w), pdf=dr.select(ok, mis_pdf, 0.0),
                        eta=dr.full(jt.Float, 1.0, n), sampled_type=delta_or_glossy,
                        sampled_component=dr.zeros(jt.UInt32, n))
        return bs, dr.select(ok, weight, 0.0)

    def _sample_walk(self, lay: Layers, wo, first, sample1, sample2, mode, active) -> SampleWalk:
        n = dr.width(active)
        u_bits = (dr.reinterpret_array(jt.UInt32, jt.Float(c)) for c in (sample1, sample2.x, sample2.y))
        state = SampleWalk(rng=seeded_rng(direction_bits(wo), u_bits), beta=first.f * dr.abs(first.wi.z) / first.pdf,
                           pdf=first.pdf * 1.0, w=first.wi * 1.0,
                           z=jt.Float(lay.thickness) + dr.zeros(jt.Float, n), depth=dr.zeros(jt.UInt32, n),
                           specular=dr.full(jt.Bool, lay.top.specular, n), alive=active & True,
                           done=dr.zeros(jt.Bool, n))
        state = walk_loop(state, lambda s: s.alive & ~s.done & (s.depth < self.max_depth),
                          lambda s: self._sample_step(lay, s, mode), "layered_sample")
        return state

    @staticmethod
    def _sample_step(lay: Layers, s: SampleWalk, mode) -> SampleWalk:
        top, bottom, thick = lay.top, lay.bottom, lay.thickness
        beta, pdf, w, z, alive, specular = s.beta, s.pdf, s.w, s.z, s.alive, s.specular
        rr_beta = channel_max(beta)
        rr = (s.depth > 3) & (rr_beta < 0.25)
        q = larger(1.0 - rr_beta, 0.0)
        alive = alive & (~(rr & (uniform(s.rng) < q)))
        beta = dr.select(rr, beta / (1.0 - q), beta)
        pdf = dr.select(rr, pdf * (1.0 - q), pdf)
        alive = alive & (w.z != 0)

        at_interface = alive
        if lay.medium:
            scatters = channel_max(lay.albedo) > 0
            dz = -dr.log(1.0 - uniform(s.rng)) * dr.abs(w.z)
            zp = dr.select(w.z > 0, z + dz, z - dz)
            alive = alive & (~(scatters & (zp == z)))
            inside = alive & scatters & (0 < zp) & (zp < thick)
            ps_wi, ps_pdf = sample_hg(-w, lay.g, jt.Array2f(uniform(s.rng), uniform(s.rng)))
            alive = alive & (~inside | ((ps_pdf > 0) & (ps_wi.z != 0)))
            beta = dr.select(inside, beta * lay.albedo, beta)           # p/pdf = 1 for HG
            pdf = dr.select(inside, pdf * ps_pdf, pdf)
            specular = specular & (~inside)
            w = dr.select(inside, ps_wi, w)
            z = dr.select(inside, zp, dr.select(scatters, clip(zp, 0.0, thick), z))
            at_interface = alive & ~inside
            passes = ~scatters
        else:
            passes = dr.full(jt.Bool, True, dr.width(alive))
        beta = dr.select(at_interface & passes, beta * transmittance(thick, w), beta)
        z = dr.select(at_interface & passes, dr.select(z == thick, 0.0, thick), z)

        at_bottom = z == 0
        uc, u = uniform(s.rng), jt.Array2f(uniform(s.rng), uniform(s.rng))
        bs_t, bs_b = top.sample(-w, uc, u, mode), bottom.sample(-w, uc, u, mode)
        valid = dr.select(at_bottom, bs_b.valid, bs_t.valid)
        alive = alive & (~at_interface | valid)
        moved = at_interface & valid
        bs_f, bs_pdf = dr.select(at_bottom, bs_b.f, bs_t.f), dr.select(at_bottom, bs_b.pdf, bs_t.pdf)
        bs_wi = dr.select(at_bottom, bs_b.wi, bs_t.wi)
        exits = moved & ~at_bottom & ~bs_t.reflection
        beta = dr.select(moved, beta * bs_f * dr.select(exits, 1.0, dr.abs(bs_wi.z))
                         / dr.select(moved, bs_pdf, 1.0), beta)
        pdf = dr.select(moved, pdf * bs_pdf, pdf)
        specular = dr.select(moved & at_bottom, specular & bottom.specular, specular)
        w = dr.select(moved, bs_wi, w)
        return SampleWalk(rng=s.rng, beta=beta, pdf=pdf, w=w, z=z, depth=s.depth + 1, specular=specular,
                          alive=alive, done=s.done | exits)


# -- scene parameters ---------------------------------------------------------------------

SMOOTH_ALPHA = 1e-3      # pbrt's TrowbridgeReitzDistribution::EffectivelySmooth


@dataclass
class Roughness:
    """An interface's GGX roughness: pbrt's ``roughness`` / ``uroughness`` / ``vroughness``
    (with a name prefix), mapped to α = √roughness when ``remap`` (pbrt's RoughnessToAlpha)."""
    u: object            # texture
    v: object            # texture
    remap: bool
    isotropic: bool

    def alpha(self, tex, si, active):
        r = larger(tex.eval_1(si, active), 0.0)
        return dr.sqrt(r) if self.remap else r

    @property
    def smooth(self) -> bool:
        """Specular everywhere: constant and α < 1e-3 (a texture is always rough)."""
        if not (self.u.is_constant and self.v.is_constant):
            return False
        alphas = [float(t.value.max()) for t in (self.u, self.v)]
        alphas = [a ** 0.5 if self.remap else a for a in alphas]
        return max(alphas) < SMOOTH_ALPHA

    def distribution(self, si, active):
        """The GGX distribution at si, or None for a specular interface."""
        if self.smooth:
            return None
        au = self.alpha(self.u, si, active)
        av = au if self.isotropic else self.alpha(self.v, si, active)
        return MicrofacetDistribution(GGX, au, av, True, self.isotropic)


def read_roughness(props, prefix: str, remap: bool) -> Roughness:
    """``{prefix}uroughness`` and ``{prefix}vroughness``, each defaulting to
    ``{prefix}roughness`` (default 0: smooth), all >= 0."""
    base = props.get_texture(f"{prefix}roughness", 0.0, unbounded=True)
    u = props.get_texture(f"{prefix}uroughness", unbounded=True) if props.has(f"{prefix}uroughness") else base
    v = props.get_texture(f"{prefix}vroughness", unbounded=True) if props.has(f"{prefix}vroughness") else base
    for name, tex in ((f"{prefix}uroughness", u), (f"{prefix}vroughness", v)):
        if tex.is_constant and (tex.value < 0).any():
            props.error(f"roughness '{name}' = {tex.value.tolist()} must be >= 0")
    return Roughness(u, v, remap, u is v)


@dataclass
class Medium:
    """The slab between the interfaces."""
    thickness: object    # texture
    albedo: object       # texture
    g: float

    def at(self, si, active):
        thickness = larger(self.thickness.eval_1(si, active), FLOAT_MIN)
        return thickness, jt.Spectrum(self.albedo.eval(si, active)), jt.Float(self.g)

    @property
    def present(self) -> bool:
        return not (self.albedo.is_constant and (self.albedo.value == 0).all())


def read_medium(props) -> Medium:
    """``thickness`` (> 0, default 0.01), ``albedo`` (in [0, 1], default 0) and ``g`` (in
    (−1, 1), default 0)."""
    thickness = props.get_texture("thickness", 0.01, unbounded=True)
    if thickness.is_constant and (thickness.value < 0).any():
        props.error(f"'thickness' = {thickness.value.tolist()} must be >= 0")
    albedo = props.get_texture("albedo", 0.0)
    g = props.get_float("g", 0.0)
    if not -1.0 < g < 1.0:
        props.error(f"'g' must lie in the open interval (-1, 1), got {g}")
    return Medium(thickness, albedo, g)


def read_walk(props, bsdf) -> None:
    """``maxdepth`` (>= 1, default 10) and ``nsamples`` (>= 1, default 1) onto ``bsdf``."""
    bsdf.max_depth = props.get_int("maxdepth", 10, min=1)
    bsdf.n_samples = props.get_int("nsamples", 1, min=1)


def read_interface_eta(props, name: str) -> float:
    """The coat's relative IOR (default 1.5; 0 means 1, as pbrt)."""
    eta = props.get_float(name, 1.5, min=0.0)
    return 1.0 if eta == 0 else eta


def layered_flags(top_specular: bool, bottom_diffuse: bool, medium: bool, anisotropic: bool) -> int:
    """Two-sided reflection: delta where the top is specular, diffuse with a Lambertian base
    or a medium, glossy for every non-specular path (what sample() reports)."""
    flags = BSDFFlags.GlossyReflection | BSDFFlags.FrontSide | BSDFFlags.BackSide
    if top_specular:
        flags = flags | (BSDFFlags.DeltaReflection)
    if bottom_diffuse or medium:
        flags = flags | (BSDFFlags.DiffuseReflection)
    if anisotropic:
        flags = flags | (BSDFFlags.Anisotropic)
    return int(flags)
