"""The scene: shapes in one acceleration structure, emitters, BSDFs, sensors and the integrator.

Per-primitive and per-shape tables live in Dr.Jit arrays so that a kernel turns a hit
into a SurfaceInteraction, and dispatches BSDFs and emitters by index (``dr.switch``).
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt
from ..bsdfs.base import BSDFContext
from ..distribution import DiscreteDistribution
from ..frame import Frame, coordinate_system
from ..interaction import INVALID, SurfaceInteraction, zero_direction_sample
from ..registry import register
from ..shapes.mesh import MeshAttributes


def _f(a):
    return jt.Float(np.ascontiguousarray(a, dtype=np.float32))


def _v3(a):
    a = np.asarray(a, dtype=np.float32).reshape(-1, 3)
    return jt.Array3f(_f(a[:, 0]), _f(a[:, 1]), _f(a[:, 2]))


def _u(a):
    return jt.UInt32(np.ascontiguousarray(a, dtype=np.uint32))


def _b(a):
    return jt.Bool(np.ascontiguousarray(a, dtype=bool))


def dispatch(index, targets, *args):
    """targets[index](*args) per lane; a direct call when there is only one target."""
    if len(targets) == 1:
        return targets[0](*args)
    return dr.switch(index, targets, *args)


def _bound(method, ctx):
    def call(*args):
        return method(ctx, *args)
    return call


@register("scene", "scene")
class Scene:
    def __init__(self, props):
        from .loader import instantiate_default
        self.location = props.location
        self.shapes = props.get_objects("shape")
        top_emitters = props.get_objects("emitter")
        self.sensors = props.get_objects("sensor") + [s.sensor for s in self.shapes if s.sensor is not None]
        integrators = props.get_objects("integrator")
        if len(integrators) > 1:
            props.error(f"a scene takes one integrator, got {len(integrators)}")
        for k in ("bsdf", "texture", "film", "sampler", "rfilter", "spectrum"):
            props.get_objects(k)   # top-level declarations, used through refs
        if not self.sensors:
            self.sensors = [instantiate_default("sensor", "perspective")]
        self.integrator = integrators[0] if integrators else instantiate_default("integrator", "path")
        self._default_bsdfs = {}

        for e in top_emitters:
            if e.is_area:
                props.error(f"emitter {e!r} of type 'area' must be nested in a shape")
        envs = [e for e in top_emitters if e.is_environment()]
        if len(envs) > 1:
            props.error(f"a scene takes at most one environment emitter, got {len(envs)}")
        self.environment = envs[0] if envs else None

        # Emitters: area lights in shape order, then the others.
        self.emitters = [s.emitter for s in self.shapes if s.emitter is not None] + top_emitters
        for i, e in enumerate(self.emitters):
            e.index = i
        for i, s in enumerate(self.shapes):
            s.index = i
        self._build_bsdf_table()
        self._build_geometry()
        if self.emitters:
            self.emitter_distr = DiscreteDistribution([e.sampling_weight for e in self.emitters],
                                                      f"{self.location}: emitter sampling weights")
        for e in self.emitters:
            e.set_scene(self)

    # ------------------------------------------------------------------ tables
    def _build_bsdf_table(self):
        bsdfs, index = [], {}
        for s in self.shapes:
            b = s.bsdf if s.bsdf is not None else self._default_diffuse(black=s.emitter is not None)
            if id(b) not in index:
                index[id(b)] = len(bsdfs)
                bsdfs.append(b)
            s.bsdf_index = index[id(b)]
        # A scene without shapes (only an environment) still needs a dispatch target; no lane reaches it.
        self.bsdfs = bsdfs or [self._default_diffuse(black=False)]
        self._bsdf_flags = _u([b.flags for b in self.bsdfs])

    def _default_diffuse(self, black: bool):
        """Mitsuba's default BSDF: diffuse 0.5, or black diffuse on emitters."""
        if black not in self._default_bsdfs:
            from .loader import load_dict
            self._default_bsdfs[black] = load_dict({"type": "diffuse", "reflectance": 0.0 if black else 0.5})
        return self._default_bsdfs[black]

    def _build_geometry(self):
        from ..accel import Accel
        meshes = [s for s in self.shapes if s.kind == "mesh"]
        spheres = [s for s in self.shapes if s.kind == "sphere"]
        disks = [s for s in self.shapes if s.kind == "disk"]
        self.meshes, self.spheres, self.disks = meshes, spheres, disks
        self.n_spheres, self.n_disks = len(spheres), len(disks)

        # Triangles of all meshes, concatenated; vertex indices offset into global vertex arrays.
        pos, faces, nrm, uvs, tri_shape = [], [], [], [], []
        v_off = t_off = 0
        tri_offset = np.zeros(len(self.shapes), np.int64)   # per shape: its first global triangle, vertex
        vtx_offset = np.zeros(len(self.shapes), np.int64)
        self.has_normals = any(m.normals is not None for m in meshes)
        self.has_uvs = any(m.uvs is not None for m in meshes)
        for m in meshes:
            nv = len(m.positions)
            pos.append(m.positions)
            faces.append(m.faces.astype(np.int64) + v_off)
            nrm.append(m.normals if m.normals is not None else np.zeros((nv, 3), np.float32))
            uvs.append(m.uvs if m.uvs is not None else np.zeros((nv, 2), np.float32))
            tri_shape.append(np.full(len(m.faces), m.index, np.uint32))
            tri_offset[m.index], vtx_offset[m.index] = t_off, v_off
            v_off += nv
            t_off += len(m.faces)
        self.n_triangles = int(sum(len(f) for f in faces))
        tris = None
        if self.n_triangles:
            P = np.concatenate(pos)
            F = np.concatenate(faces)
            tris = P[F]                                          # (F, 3, 3)
            self._vtx_p = _v3(P)
            self._tri_v = _u(F.reshape(-1))
            self._tri_shape = _u(np.concatenate(tri_shape))
            if self.has_normals:
                self._vtx_n = _v3(np.concatenate(nrm))
            if self.has_uvs:
                UV = np.concatenate(uvs)
                self._vtx_uv = jt.Array2f(_f(UV[:, 0]), _f(UV[:, 1]))
        self._shape_tri_offset = _u(tri_offset if len(tri_offset) else [0])
        self.attributes = MeshAttributes(self.shapes, self._tri_v if self.n_triangles else None,
                                         tri_offset, vtx_offset, self.location)
        self._shape_has_n = _b([getattr(s, "normals", None) is not None for s in self.shapes] or [False])
        self._shape_has_uv = _b([getattr(s, "uvs", None) is not None for s in self.shapes] or [False])
        self._shape_flip = _b([s.flip_normals for s in self.shapes] or [False])
        self._shape_bsdf = _u([s.bsdf_index for s in self.shapes] or [0])
        self._shape_emitter = _u([s.emitter.index if s.emitter is not None else INVALID
                                  for s in self.shapes] or [INVALID])

        sph = None
        if spheres:
            c = np.array([s.center for s in spheres])
            r = np.array([s.radius for s in spheres])
            sph = (c, r)
            self._sph_c, self._sph_r = _v3(c), _f(r)
            rot = np.array([s.rotation for s in spheres])      # (S, 3, 3), columns = local axes
            self._sph_rot = [_v3(rot[:, :, k]) for k in range(3)]
            self._sph_shape = _u([s.index for s in spheres])
        dsk = None
        if disks:
            dsk = np.array([d.to_world.matrix for d in disks])
            inv = np.array([d.to_world.inverse for d in disks])
            self._disk_n = _v3([d.normal for d in disks])
            self._disk_inv = [_v3(inv[:, k, :3]) for k in range(3)]
            self._disk_inv_t = _v3(inv[:, :3, 3])
            self._disk_m = [_v3(dsk[:, :3, k]) for k in range(2)]
            self._disk_shape = _u([d.index for d in disks])
        self.accel = Accel(tris, sph, dsk)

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

    def ray_intersect(self, ray, active=True) -> SurfaceInteraction:
        hit = self.accel.intersect(ray, active)
        return self._surface_interaction(ray, hit, active)

    def _surface_interaction(self, ray, hit, active) -> SurfaceInteraction:
        valid = hit.valid & active
        n_lanes = dr.width(hit.t)
        F, S = self.n_triangles, self.n_spheres
        t = dr.select(valid, hit.t, dr.inf)
        p = ray(dr.select(valid, hit.t, 0.0))
        ng = dr.zeros(jt.Array3f, n_lanes)
        ns = dr.zeros(jt.Array3f, n_lanes)
        uv = dr.zeros(jt.Array2f, n_lanes)
        dp_du = dr.zeros(jt.Array3f, n_lanes)
        dp_dv = dr.zeros(jt.Array3f, n_lanes)
        shape = dr.full(jt.UInt32, INVALID, n_lanes)
        prim = jt.UInt32(hit.prim)
        bary = dr.zeros(jt.Array2f, n_lanes)

        if F:   # triangles, as Mitsuba's mesh: p from barycentrics, n = e1 × e2, interpolated shading normal
            m = valid & (hit.prim < F)
            f = hit.prim
            i0 = dr.gather(jt.UInt32, self._tri_v, f * 3, m)
            i1 = dr.gather(jt.UInt32, self._tri_v, f * 3 + 1, m)
            i2 = dr.gather(jt.UInt32, self._tri_v, f * 3 + 2, m)
            p0 = dr.gather(jt.Array3f, self._vtx_p, i0, m)
            p1 = dr.gather(jt.Array3f, self._vtx_p, i1, m)
            p2 = dr.gather(jt.Array3f, self._vtx_p, i2, m)
            b1, b2 = hit.u, hit.v
            b0 = 1.0 - b1 - b2
            e1, e2 = p1 - p0, p2 - p0
            s_idx = dr.gather(jt.UInt32, self._tri_shape, f, m)
            p_tri = dr.fma(p0, b0, dr.fma(p1, b1, p2 * b2))
            n_tri = dr.normalize(dr.cross(e1, e2))
            ns_tri = jt.Array3f(n_tri)
            if self.has_normals:
                has_n = m & dr.gather(jt.Bool, self._shape_has_n, s_idx, m)
                n_interp = (dr.gather(jt.Array3f, self._vtx_n, i0, has_n) * b0
                            + dr.gather(jt.Array3f, self._vtx_n, i1, has_n) * b1
                            + dr.gather(jt.Array3f, self._vtx_n, i2, has_n) * b2)
                ns_tri = dr.select(has_n, dr.normalize(n_interp), n_tri)
            uv_tri = jt.Array2f(b1, b2)
            dpdu_tri, dpdv_tri = jt.Array3f(e1), jt.Array3f(e2)     # barycentric parameterisation
            if self.has_uvs:
                has_uv = m & dr.gather(jt.Bool, self._shape_has_uv, s_idx, m)
                t0 = dr.gather(jt.Array2f, self._vtx_uv, i0, has_uv)
                t1 = dr.gather(jt.Array2f, self._vtx_uv, i1, has_uv)
                t2 = dr.gather(jt.Array2f, self._vtx_uv, i2, has_uv)
                uv_tri = dr.select(has_uv, dr.fma(t0, b0, dr.fma(t1, b1, t2 * b2)), uv_tri)
                # [e1 e2] = [∂p/∂u ∂p/∂v]·[Δuv1 Δuv2]; a degenerate uv map gets a frame of n (Mitsuba)
                d1, d2 = t1 - t0, t2 - t0
                det = d1.x * d2.y - d1.y * d2.x
                ok = has_uv & (det != 0)
                inv_det = 1.0 / dr.select(ok, det, 1.0)
                s_n, t_n = coordinate_system(n_tri)
                dpdu_tri = dr.select(ok, (e1 * d2.y - e2 * d1.y) * inv_det, dr.select(has_uv, s_n, dpdu_tri))
                dpdv_tri = dr.select(ok, (e2 * d1.x - e1 * d2.x) * inv_det, dr.select(has_uv, t_n, dpdv_tri))
            p = dr.select(m, p_tri, p)
            ng = dr.select(m, n_tri, ng)
            ns = dr.select(m, ns_tri, ns)
            uv = dr.select(m, uv_tri, uv)
            dp_du = dr.select(m, dpdu_tri, dp_du)
            dp_dv = dr.select(m, dpdv_tri, dp_dv)
            shape = dr.select(m, s_idx, shape)
            prim = dr.select(m, f - dr.gather(jt.UInt32, self._shape_tri_offset, s_idx, m), prim)  # within the mesh
            bary = dr.select(m, jt.Array2f(b1, b2), bary)

        if S:   # spheres: n = (p − c)/r, uv = (φ/2π, θ/π) in the sphere's local frame
            m = valid & (hit.prim >= F) & (hit.prim < F + S)
            k = hit.prim - F
            c = dr.gather(jt.Array3f, self._sph_c, k, m)
            r = dr.gather(jt.Float, self._sph_r, k, m)
            n_s = dr.normalize(p - c)
            p_s = dr.fma(n_s, r, c)                       # re-project onto the sphere
            ax = [dr.gather(jt.Array3f, a, k, m) for a in self._sph_rot]
            loc = jt.Array3f(dr.dot(n_s, ax[0]), dr.dot(n_s, ax[1]), dr.dot(n_s, ax[2]))
            phi = dr.atan2(loc.y, loc.x)
            phi = dr.select(phi < 0, phi + 2 * math.pi, phi)
            theta = dr.acos(dr.clip(loc.z, -1.0, 1.0))
            dpdu_s = (ax[1] * loc.x - ax[0] * loc.y) * (2 * math.pi * r)
            # ∂p/∂v = π r (cos θ cos φ, cos θ sin φ, −sin θ) locally; (π r, 0, 0) at the poles (Mitsuba)
            rd = dr.sqrt(dr.fma(loc.x, loc.x, loc.y * loc.y))
            pole = rd == 0
            inv_rd = 1.0 / dr.select(pole, 1.0, rd)
            dpdv_s = dr.select(pole, ax[0], (ax[0] * (loc.x * inv_rd) + ax[1] * (loc.y * inv_rd)) * loc.z
                               - ax[2] * rd) * (math.pi * r)
            p = dr.select(m, p_s, p)
            ng = dr.select(m, n_s, ng)
            ns = dr.select(m, n_s, ns)
            uv = dr.select(m, jt.Array2f(phi * (0.5 / math.pi), theta / math.pi), uv)
            dp_du = dr.select(m, dpdu_s, dp_du)
            dp_dv = dr.select(m, dpdv_s, dp_dv)
            shape = dr.select(m, dr.gather(jt.UInt32, self._sph_shape, k, m), shape)
            prim = dr.select(m, 0, prim)

        if self.n_disks:   # disks: uv = (r, φ/2π) of the local hit point
            m = valid & (hit.prim >= F + S)
            k = hit.prim - F - S
            inv = [dr.gather(jt.Array3f, a, k, m) for a in self._disk_inv]
            q = jt.Array3f(dr.dot(inv[0], p), dr.dot(inv[1], p), dr.dot(inv[2], p)) + \
                dr.gather(jt.Array3f, self._disk_inv_t, k, m)
            r = dr.sqrt(q.x * q.x + q.y * q.y)
            phi = dr.atan2(q.y, q.x)
            phi = dr.select(phi < 0, phi + 2 * math.pi, phi)
            n_d = dr.gather(jt.Array3f, self._disk_n, k, m)
            cu = [dr.gather(jt.Array3f, a, k, m) for a in self._disk_m]
            dpdu_d = cu[0] * dr.cos(phi) + cu[1] * dr.sin(phi)
            dpdv_d = (cu[1] * dr.cos(phi) - cu[0] * dr.sin(phi)) * (2 * math.pi * r)
            ng = dr.select(m, n_d, ng)
            ns = dr.select(m, n_d, ns)
            uv = dr.select(m, jt.Array2f(r, phi * (0.5 / math.pi)), uv)
            dp_du = dr.select(m, dpdu_d, dp_du)
            dp_dv = dr.select(m, dpdv_d, dp_dv)
            shape = dr.select(m, dr.gather(jt.UInt32, self._disk_shape, k, m), shape)
            prim = dr.select(m, 0, prim)

        flip = valid & dr.gather(jt.Bool, self._shape_flip, shape, valid)
        ng = dr.select(flip, -ng, ng)
        ns = dr.select(flip, -ns, ns)
        frame = Frame.from_normal_tangent(ns, dp_du)
        wi_world = -ray.d
        wi = dr.select(valid, frame.to_local(wi_world), wi_world)   # world direction on a miss
        return SurfaceInteraction(t, p, ng, frame, uv, dp_du, wi, shape, prim, bary, self.attributes, dp_dv)

    # ----------------------------------------------------------------- BSDFs
    def bsdf_index(self, si):
        return dr.gather(jt.UInt32, self._shape_bsdf, si.shape, si.is_valid())

    def bsdf_flags(self, si):
        """Per-lane BSDFFlags of the BSDF at si (0 on a miss)."""
        valid = si.is_valid()
        return dr.select(valid, dr.gather(jt.UInt32, self._bsdf_flags, self.bsdf_index(si), valid), 0)

    def bsdf_sample(self, si, sample1, sample2, active, ctx=BSDFContext()):
        return dispatch(self.bsdf_index(si), [_bound(b.sample, ctx) for b in self.bsdfs],
                        si, sample1, sample2, active & si.is_valid())

    def bsdf_eval_pdf(self, si, wo, active, ctx=BSDFContext()):
        return dispatch(self.bsdf_index(si), [_bound(b.eval_pdf, ctx) for b in self.bsdfs],
                        si, wo, active & si.is_valid())

    def bsdf_albedo(self, si, active):
        return dispatch(self.bsdf_index(si), [b.albedo for b in self.bsdfs], si, active & si.is_valid())

    def bsdf_sh_normal(self, si, active):
        return dispatch(self.bsdf_index(si), [b.sh_normal for b in self.bsdfs], si, active & si.is_valid())

    # --------------------------------------------------------------- emitters
    def emitter_index(self, si):
        """Emitter seen at si: the shape's area light on a hit, the environment on a miss."""
        env = self.environment.index if self.environment is not None else INVALID
        valid = si.is_valid()
        on_shape = dr.gather(jt.UInt32, self._shape_emitter, si.shape, valid)
        return dr.select(valid, on_shape, env)

    def eval_emitter(self, index, si, active):
        """Radiance from emitter ``index`` at si (0 where index is INVALID)."""
        if not self.emitters:
            return dr.zeros(jt.Spectrum, dr.width(si.t))
        ok = active & (index != INVALID)
        return dr.select(ok, dispatch(dr.select(ok, index, 0), [e.eval for e in self.emitters], si, ok), 0.0)

    def sample_emitter_direction(self, it, sample, active, test_visibility=True):
        """-> (DirectionSample, radiance/pdf); the pdf includes the choice of emitter."""
        n = dr.width(sample)
        if not self.emitters:
            return zero_direction_sample(n), dr.zeros(jt.Spectrum, n)
        idx, x_re, pmf = self.emitter_distr.sample_reuse(sample.x, active)
        ds, w = dispatch(idx, [e.sample_direction for e in self.emitters], it,
                         jt.Array2f(x_re, sample.y), active)
        ds.pdf = ds.pdf * pmf
        w = w / pmf
        ok = active & (ds.pdf != 0)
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
        pdf = dispatch(idx, [e.pdf_direction for e in self.emitters], it, ds, ok)
        return dr.select(ok, pdf * self.emitter_distr.pmf(idx, ok), 0.0)

    def __repr__(self):
        return (f"Scene({len(self.shapes)} shapes, {self.n_triangles} triangles, {len(self.emitters)} emitters, "
                f"{len(self.bsdfs)} BSDFs, integrator={type(self.integrator).__name__})")
