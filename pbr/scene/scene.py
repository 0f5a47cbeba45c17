"""The scene: shapes in one acceleration structure, emitters, BSDFs, sensors and the integrator.

Shapes are packed by kind into ShapeGroups (pbr/shapes/base.py), which the accelerator
builds over and which turn a hit into surface data; per-shape tables (BSDF, emitter,
flip_normals) live in Dr.Jit arrays. BSDFs and emitters are grouped into plugin kinds
(pbr.kinds): a kernel dispatches by kind (``dr.switch`` over one target per code path),
and the instance's parameters are gathered by its index within the kind.

Parameters: none; its children are the shapes, emitters, sensors (a perspective camera if
none), at most one integrator (path if none) and one environment emitter, and top-level
declarations (bsdf, texture, medium, ...) that the others refer to by id.
"""
from __future__ import annotations

import warnings

import drjit as dr
import numpy as np

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..accel import Accel
from ..bsdfs.base import BSDFContext
from ..core.loader import instantiate_default, load_dict
from ..distribution import DiscreteDistribution
from ..emitters.light_sampler import CHOICES, make_light_sampler
from ..frame import Frame
from ..kinds import dispatch, group_by_kind
from ..media.table import MediumTable
from ..interaction import INVALID, SurfaceInteraction, zero_direction_sample
from ..registry import register
from ..shapes.attributes import MeshAttributes
from ..shapes.base import SurfaceHit


def _group_interaction(group, ray, p, hit, first: int, m, out: SurfaceHit) -> SurfaceHit:
    """out with the group's surface data in the lanes of m. A branch (``dr.if_stmt``): packets
    with no lane on the group skip it (most, for a few small shapes such as spherical lights)."""
    def on(out, ray, p, prim, u, v, sub, m):
        extra = (sub,) if group.nested else ()
        return group.interaction(ray, p, prim - first, u, v, m, *extra)

    def off(out, ray, p, prim, u, v, sub, m):
        return out
    return dr.if_stmt((out, ray, p, hit.prim, hit.u, hit.v, hit.sub, m), m, on, off,
                      label=f"interaction_{group.name}")


@register("scene", "scene")
class Scene:
    #: What pbr.load_file/load_string/load_dict read it from (pbr.checkpoint.LoadSource).
    load_source = None
    #: Bookkeeping no kernel reads, left out of a frozen pass's inputs (pbr.freeze).
    FREEZE_SKIP = ("pass_lanes", "frozen_pass")
    modes = ALL_MODES

    def __init__(self, props):
        self.location = props.location
        self._light_sampler = None
        #: The colour mode it was loaded in (pbr.spectral.mode.SpectralMode).
        self.mode = props.mode
        if self.mode.is_spectral:
            self.mode.curves()       # the film's tables exist before a pass is traced (pbr.freeze)
        shapes = props.get_objects("shape")
        # Shapegroups are not rendered themselves; their shapes, seen through instances, come
        # after the scene's own in the per-shape tables (BSDF, emitter, flip_normals).
        self.shapes = [s for s in shapes if s.visible]
        self.instanced = list(dict.fromkeys(c for s in shapes for c in s.nested_shapes()))
        top_emitters = props.get_objects("emitter")
        self.sensors = props.get_objects("sensor") + [s.sensor for s in self.shapes if s.sensor is not None]
        integrators = props.get_objects("integrator")
        if len(integrators) > 1:
            props.error(f"a scene takes one integrator, got {len(integrators)}")
        #: Top-level declarations, used through refs (pbr.traverse names their parameters by id).
        self.declared = [o for k in ("bsdf", "texture", "film", "sampler", "rfilter", "spectrum")
                         for o in props.get_objects(k)]
        if not self.sensors:
            self.sensors = [instantiate_default("sensor", "perspective", self.mode)]
        self.integrator = integrators[0] if integrators else instantiate_default("integrator", "path", self.mode)
        self._default_bsdfs = {}
        #: The lanes per pass that the last render of each (sensor, id(integrator)) reached,
        #: where the next one starts (pbr.renderer.PassSizer).
        self.pass_lanes = {}
        #: Parameters as kernel inputs in the kind tables (pbr.traverse sets it: pbr.kinds).
        self.opaque_parameters = False
        #: AD-attached parameter values a differentiable render puts in the kind tables
        #: ({(id(plugin), attribute): value}, pbr.kinds; pbr.differentiable sets it).
        self.ad_values = {}
        self._accel_options = {"width": props.bvh_width, "kind": props.accel_kind}
        #: pbr.renderer's dr.freeze of a pass, made at the first render.
        self.frozen_pass = None

        # An area emitter declared at the top is one that a shape refers to (<ref id="..."/>),
        # listed with that shape's emitter; one no shape refers to is ignored, as by Mitsuba.
        for e in top_emitters:
            if e.is_area and e.shape is None:
                warnings.warn(f"{props.location}: area emitter {e!r} is attached to no shape "
                              f"(refer to it from one: <ref id=\"...\"/>); ignored, as Mitsuba does",
                              stacklevel=2)
        top_emitters = [e for e in top_emitters if not e.is_area]
        envs = [e for e in top_emitters if e.is_environment()]
        if len(envs) > 1:
            props.error(f"a scene takes at most one environment emitter, got {len(envs)}")
        self.environment = envs[0] if envs else None

        # Emitters: area lights in shape order, then the others.
        self.emitters = [s.emitter for s in self.shapes if s.emitter is not None] + top_emitters
        for i, e in enumerate(self.emitters):
            e.index = i
        for i, s in enumerate(self.shapes + self.instanced):
            s.index = i
        self._build_bsdf_table()
        self._build_geometry()
        self._build_media(props)
        for e in self.emitters:
            e.set_scene(self)
        self._build_emitter_tables()
        for sensor in self.sensors:            # e.g. distant sensors aim by the scene's bounds
            if hasattr(sensor, "set_scene"):
                sensor.set_scene(self)

    def parameters_changed(self, geometry: bool = False, emitters: bool = True) -> None:
        """Rebuild what depends on the plugins' parameters after pbr.traverse wrote them:
        the BSDF and (``emitters``) emitter kind tables, the light sampler and, with
        ``geometry`` (vertices moved), the shape groups, the accelerator and what reads the
        scene's bounds."""
        self.forget_recordings()
        if geometry:
            self._build_geometry()
            for e in self.emitters:
                e.set_scene(self)
            for sensor in self.sensors:
                if hasattr(sensor, "set_scene"):
                    sensor.set_scene(self)
        self._build_bsdf_table()
        if emitters or geometry:
            self._build_emitter_tables()
        self.media = MediumTable(self.media.media, self.opaque_parameters)

    def _build_emitter_tables(self):
        if self.emitters:
            self.emitter_distr = DiscreteDistribution([e.sampling_weight for e in self.emitters],
                                                      f"{self.location}: emitter sampling weights")
        self.emitter_kinds, kind, local = group_by_kind(self.emitters, self.opaque_parameters, self.ad_values)
        self._emitter_kind, self._emitter_local = jt.uints(kind or [0]), jt.uints(local or [0])
        if self.emitters:     # after set_scene: powers need the resolved radiances
            self.set_emitter_sampler(self.integrator.emitter_sampler)

    def set_emitter_sampler(self, choice: str) -> None:
        """Choose emitters for next-event estimation by ``choice`` (pbr.emitters.light_sampler:
        auto, uniform, power, bvh), as the integrator's ``emitter_sampler`` would; "uniform" is
        Mitsuba's choice. The next render uses it."""
        if choice not in CHOICES:
            raise ValueError(f"emitter_sampler {choice!r}: expected one of {', '.join(CHOICES)}")
        self.integrator.emitter_sampler = choice
        self._light_sampler = None          # made at first use (light_sampler)
        self.forget_recordings()

    def forget_recordings(self) -> None:
        """Drop the recordings of the scene's frozen passes (pbr.renderer.FrozenPass): the next
        pass is traced and recorded again, from Dr.Jit's kernel cache (nothing compiles).
        Called where the arrays a recording reads are replaced (an edit, another emitter
        sampler): Dr.Jit 1.5 replayed a recording made before another one of the same pass
        with wrong inputs (edits A, B, A: the third image differed from the first in half
        its pixels; tests/test_freeze.py)."""
        self.frozen_pass = None

    @property
    def light_sampler(self):
        """The emitter choice of next-event estimation, made at its first use (the renderer's
        prepare, before any pass is traced), not at load: a light BVH over 10 000 triangles
        takes 0.2 s, which a scene rendered with another choice never needs."""
        if self._light_sampler is None and self.emitters:
            self._light_sampler = make_light_sampler(self.emitters, self.integrator.emitter_sampler,
                                                     self.location)
        return self._light_sampler

    @light_sampler.setter
    def light_sampler(self, sampler) -> None:
        self._light_sampler = sampler

    # ------------------------------------------------------------------ tables
    def _build_bsdf_table(self):
        bsdfs, index = [], {}
        for s in self.shapes + self.instanced:
            b = s.bsdf if s.bsdf is not None else self._default_diffuse(black=s.emitter is not None)
            if id(b) not in index:
                index[id(b)] = len(bsdfs)
                bsdfs.append(b)
            s.bsdf_index = index[id(b)]
        # A scene without shapes (only an environment) still needs a dispatch target; no lane reaches it.
        self.bsdfs = bsdfs or [self._default_diffuse(black=False)]
        self._bsdf_flags = jt.uints([b.flags for b in self.bsdfs])
        flags = {b.flags for b in self.bsdfs}
        self._common_bsdf_flags = flags.pop() if len(flags) == 1 else None   # one word for all
        self.bsdf_kinds, kind, local = group_by_kind(self.bsdfs, self.opaque_parameters, self.ad_values)
        self._bsdf_kind, self._bsdf_local = jt.uints(kind), jt.uints(local)

    def _default_diffuse(self, black: bool):
        """Mitsuba's default BSDF: diffuse 0.5, or black diffuse on emitters."""
        if black not in self._default_bsdfs:
            self._default_bsdfs[black] = load_dict({"type": "diffuse", "reflectance": 0.0 if black else 0.5},
                                                   mode=self.mode)
        return self._default_bsdfs[black]

    def _build_geometry(self):
        # One ShapeGroup per kind, in order of first appearance; accelerator and interaction
        # iterate over them.
        kinds: dict[type, list] = {}
        for s in self.shapes:
            kinds.setdefault(s.group, []).append(s)
        self.groups = [group.of(shapes) for group, shapes in kinds.items()]
        self.attributes = MeshAttributes.of(self.shapes, self.groups, self.location, self.mode)
        every = self.shapes + self.instanced
        self._shape_flip = jt.bools([s.flip_normals for s in every] or [False])
        self._any_flip = any(s.flip_normals for s in every)
        self._shape_bsdf = jt.uints([s.bsdf_index for s in every] or [0])
        self._shape_emitter = jt.uints([s.emitter.index if s.emitter is not None else INVALID
                                        for s in every] or [INVALID])
        self.accel = Accel(self.groups, **self._accel_options)

    def _build_media(self, props):
        """The media of shapes (interior, exterior), sensors and emitters, in one MediumTable;
        per-shape interior/exterior indices (INVALID: none). A medium that nothing refers to
        has no boundary: no ray could ever enter it."""
        every = self.shapes + self.instanced
        used = [m for s in every for m in (s.interior_medium, s.exterior_medium)]
        used += [getattr(e, "medium", None) for e in self.sensors + self.emitters]
        media = list({id(m): m for m in used if m is not None}.values())
        for m in props.get_objects("medium"):
            if all(m is not u for u in media):
                props.error(f"medium at {m.location} has no boundary: attach it to a shape "
                            f"(<ref name=\"interior\" .../> or \"exterior\") or to the sensor")
        self.media = MediumTable(media)

        def index(m):
            return INVALID if m is None else m.index
        self._shape_interior = jt.uints([index(s.interior_medium) for s in every] or [INVALID])
        self._shape_exterior = jt.uints([index(s.exterior_medium) for s in every] or [INVALID])
        self._shape_transition = jt.bools([s.interior_medium is not None or s.exterior_medium is not None
                                           for s in every] or [False])

    # ------------------------------------------------------------------ bounds
    def bbox(self):
        if not self.shapes:
            return np.zeros(3), np.zeros(3)
        lo = np.min([s.bbox()[0] for s in self.shapes], axis=0)
        hi = np.max([s.bbox()[1] for s in self.shapes], axis=0)
        return lo, hi

    def bounding_sphere(self):
        lo, hi = self.bbox()
        c = 0.5 * (lo + hi)
        return c, float(np.linalg.norm(hi - c))

    # ------------------------------------------------------------ intersection
    def ray_test(self, ray, active=True):
        return self.accel.occluded(ray, active)

    def ray_intersect(self, ray, active=True, coherent=False) -> SurfaceInteraction:
        hit = self.accel.intersect(ray, active, coherent)
        return self._surface_interaction(ray, hit, active)

    def _surface_interaction(self, ray, hit, active) -> SurfaceInteraction:
        valid = hit.valid & active
        n_lanes = dr.width(hit.t)
        t = dr.select(valid, hit.t, dr.inf)
        p = ray(dr.select(valid, hit.t, 0.0))
        z3 = dr.zeros(jt.Array3f, n_lanes)
        out = SurfaceHit(p, z3, jt.Array3f(z3), dr.zeros(jt.Array2f, n_lanes), jt.Array3f(z3),
                         jt.Array3f(z3), dr.full(jt.UInt32, INVALID, n_lanes), jt.UInt32(hit.prim),
                         dr.zeros(jt.Array2f, n_lanes))
        whole = len([g for g in self.groups if g.size]) == 1   # one group holds every primitive
        for group, first in zip(self.groups, self.accel.offsets):
            if not group.size:               # e.g. only empty meshes: nothing to gather from
                continue
            m = valid if whole else valid & (hit.prim >= first) & (hit.prim < first + group.size)
            out = _group_interaction(group, ray, p, hit, int(first), m, out)

        ng, ns = out.n, out.sh_n
        if self._any_flip:                   # else no lane flips: no per-lane test
            flip = valid & dr.gather(jt.Bool, self._shape_flip, out.shape, valid)
            ng, ns = dr.select(flip, -ng, ng), dr.select(flip, -ns, ns)
        frame = Frame.from_normal_tangent(ns, out.dp_du)
        wi_world = -ray.d
        wi = dr.select(valid, frame.to_local(wi_world), wi_world)   # world direction on a miss
        return SurfaceInteraction(t, out.p, ng, frame, out.uv, out.dp_du, wi, out.shape, out.prim,
                                  out.bary, self.attributes, out.dp_dv, ray.time)

    # ----------------------------------------------------------------- BSDFs
    def bsdf_index(self, si):
        return dr.gather(jt.UInt32, self._shape_bsdf, si.shape, si.is_valid())

    def bsdf_flags(self, si):
        """Per-lane BSDFFlags of the BSDF at si (0 on a miss)."""
        valid = si.is_valid()
        if self._common_bsdf_flags is not None:
            return dr.select(valid, jt.UInt32(self._common_bsdf_flags), 0)
        return dr.select(valid, dr.gather(jt.UInt32, self._bsdf_flags, self.bsdf_index(si), valid), 0)

    def _bsdf_call(self, si, method: str, *args, ctx=None):
        """bsdf.method([ctx,] *args) of the BSDF at si, dispatched by kind."""
        index = self.bsdf_index(si)
        valid = si.is_valid()
        kind = dr.gather(jt.UInt32, self._bsdf_kind, index, valid)
        local = dr.gather(jt.UInt32, self._bsdf_local, index, valid)
        bound = () if ctx is None else (ctx,)
        return dispatch(kind, [k.method(method, *bound) for k in self.bsdf_kinds], local, *args)

    def bsdf_sample(self, si, sample1, sample2, active, ctx=BSDFContext()):
        return self._bsdf_call(si, "sample", si, sample1, sample2, active & si.is_valid(), ctx=ctx)

    def bsdf_eval_pdf(self, si, wo, active, ctx=BSDFContext()):
        return self._bsdf_call(si, "eval_pdf", si, wo, active & si.is_valid(), ctx=ctx)

    def bsdf_albedo(self, si, active):
        return self._bsdf_call(si, "albedo", si, active & si.is_valid())

    def bsdf_sh_normal(self, si, active):
        return self._bsdf_call(si, "sh_normal", si, active & si.is_valid())

    def bsdf_eval_null_transmission(self, si, active):
        """Transmittance of the BSDF at si along the unchanged direction (its Null lobe:
        1 for null, 1 - opacity for mask, thindielectric's 1 - R'); 0 for the others."""
        return self._bsdf_call(si, "eval_null_transmission", si, active & si.is_valid())

    # ------------------------------------------------------------------ media
    def sensor_medium(self, sensor: int = 0):
        """Index of the medium the sensor sits in (INVALID: vacuum)."""
        m = getattr(self.sensors[sensor], "medium", None) if self.sensors else None
        return INVALID if m is None else m.index

    def is_medium_transition(self, si):
        """Whether the surface at si has a medium on either side (Mitsuba's Shape::is_medium_transition)."""
        valid = si.is_valid()
        return valid & dr.gather(jt.Bool, self._shape_transition, si.shape, valid)

    def target_medium(self, si, d):
        """The medium that ray(si.p, d) enters: exterior if dot(d, n) > 0, else interior (n geometric)."""
        valid = si.is_valid()
        exterior = dr.gather(jt.UInt32, self._shape_exterior, si.shape, valid)
        interior = dr.gather(jt.UInt32, self._shape_interior, si.shape, valid)
        return dr.select(valid, dr.select(dr.dot(d, si.n) > 0, exterior, interior), INVALID)

    # --------------------------------------------------------------- emitters
    def emitter_index(self, si):
        """Emitter seen at si: the shape's area light on a hit, the environment on a miss."""
        env = self.environment.index if self.environment is not None else INVALID
        valid = si.is_valid()
        on_shape = dr.gather(jt.UInt32, self._shape_emitter, si.shape, valid)
        return dr.select(valid, on_shape, env)

    def emitter_dispatch(self, index, fn, *args):
        """fn(emitter, *args) with the emitter of ``index`` (valid in every lane), dispatched by kind."""
        kind = dr.gather(jt.UInt32, self._emitter_kind, index)
        local = dr.gather(jt.UInt32, self._emitter_local, index)
        return dispatch(kind, [k.apply(fn) for k in self.emitter_kinds], local, *args)

    def eval_emitter(self, index, si, active):
        """Radiance from emitter ``index`` at si (0 where index is INVALID)."""
        if not self.emitters:
            return dr.zeros(self.mode.Spectrum, dr.width(si.t))
        ok = active & (index != INVALID)
        L = self.emitter_dispatch(dr.select(ok, index, 0), lambda e, *a: e.eval(*a), si, ok)
        return dr.select(ok, L, 0.0)

    def sample_emitter_direction(self, it, sample, active, test_visibility=True):
        """-> (DirectionSample, radiance/pdf); the pdf includes the choice of emitter."""
        n = dr.width(sample)
        if not self.emitters:
            return zero_direction_sample(n), dr.zeros(self.mode.Spectrum, n)
        idx, prim, x_re, pmf = self.light_sampler.sample(it, sample.x, active)
        chosen = active & (pmf > 0)
        idx = dr.select(chosen, idx, 0)
        if self.light_sampler.per_primitive:        # the sampler chose a triangle too
            ds, w = self.emitter_dispatch(idx, lambda e, *a: e.sample_direction_prim(*a), it,
                                          jt.Array2f(x_re, sample.y), prim, chosen)
        else:
            ds, w = self.emitter_dispatch(idx, lambda e, *a: e.sample_direction(*a), it,
                                          jt.Array2f(x_re, sample.y), chosen)
        ds.prim = prim
        ds.pdf = ds.pdf * pmf
        w = dr.select(chosen, w / pmf, 0.0)
        ok = chosen & (ds.pdf != 0)
        if test_visibility:
            ok &= ~self.ray_test(it.spawn_ray_to(ds.p), ok)
        ds.pdf = dr.select(ok, ds.pdf, 0.0)
        return ds, dr.select(ok, w, 0.0)

    def pdf_emitter_direction(self, it, ds, active):
        """Solid-angle pdf with which sample_emitter_direction produces ds from it."""
        if not self.emitters:
            return dr.zeros(jt.Float, dr.width(ds.pdf))
        ok = active & (ds.emitter != INVALID)
        idx = dr.select(ok, ds.emitter, 0)
        sampler = self.light_sampler
        if not sampler.per_primitive:
            pdf = self.emitter_dispatch(idx, lambda e, *a: e.pdf_direction(*a), it, ds, ok)
            return dr.select(ok, pdf * sampler.pmf(it, idx, dr.zeros(jt.UInt32, dr.width(idx)), ok),
                             0.0)
        if ds.prim is None:
            raise ValueError("pdf_emitter_direction: the light sampler needs ds.prim (the emitter's "
                             "triangle)")
        pdf = self.emitter_dispatch(idx, lambda e, *a: e.pdf_direction_prim(*a), it, ds, ds.prim, ok)
        return dr.select(ok, pdf * sampler.pmf(it, idx, ds.prim, ok), 0.0)

    def __repr__(self):
        prims = ", ".join(f"{g.size} {g.name}" for g in self.groups)
        return (f"Scene({len(self.shapes)} shapes ({prims or 'no primitives'}), {len(self.emitters)} emitters, "
                f"{len(self.bsdfs)} BSDFs in {len(self.bsdf_kinds)} kind(s), integrator={type(self.integrator).__name__})")
