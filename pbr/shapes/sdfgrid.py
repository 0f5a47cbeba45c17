"""Signed-distance-function grid, as Mitsuba's ``sdfgrid``: an SDF sampled on the corners of a
regular grid over the object-space unit cube, its surface the zero set of the trilinear
interpolant.

========= ========= ========= ==================================================
Parameter Type      Default   Meaning
========= ========= ========= ==================================================
filename  string    required  a single-channel .vol grid (Mitsuba's gridvolume format)
normals   string    smooth    shading normals: ``analytic`` (the gradient) or ``smooth``
to_world  transform identity  object-to-world; Mitsuba warns about rotations
========= ========= ========= ==================================================

Grid value (x, y, z) of an (nx, ny, nz) grid lies at object point (x, y, z) / (n - 1), so the
SDF at p is the trilinear interpolation of the grid at g = p (n - 1) (clamped at the border).

Primitives are the voxels whose corner values do not all share a sign, each bounded by the
tight box of Hansson-Söderlund and Akenine-Möller (2023): the voxel's zero corners and the
zero crossings along its 12 edges. Along a ray o + t d inside a voxel (voxel coordinates
[0, 1]³), the trilinear interpolant is a cubic c3 t³ + c2 t² + c1 t + c0 (Hansson-Söderlund,
Evans and Akenine-Möller, JCGT 2022); its extrema split [0, t_exit] so that the first
interval with a sign change is found, and regula falsi refines the root there (Marmitt et
al. 2004) to |Δt| < 1e-5 or 50 steps, as Mitsuba.

Normals: the geometric normal is the gradient of the interpolant in the hit's voxel (by
differences across the voxel), mapped by the inverse transpose of to_world; ``smooth``
shading normals blend the unit gradients of the 8 voxels around the hit trilinearly
(Hansson-Söderlund et al. 2022). The shape has no uv parameterisation (uv, ∂p/∂u, ∂p/∂v are
0), no surface area and cannot emit, as in Mitsuba.
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from ..io.vol import read_vol
from ..registry import register
from .base import Shape, ShapeGroup, SurfaceHit, outward
from .roots import solve_quadratic


def _voxel_corners(grid):
    """Corner values (nz-1, ny-1, nx-1, 8) of every voxel; corner i = (i & 1, i >> 1 & 1, i >> 2 & 1)."""
    nz, ny, nx = grid.shape
    return np.stack([grid[(i >> 2) & 1: nz - 1 + ((i >> 2) & 1), (i >> 1) & 1: ny - 1 + ((i >> 1) & 1),
                          i & 1: nx - 1 + (i & 1)] for i in range(8)], axis=-1)


def tight_boxes(corners):
    """For voxels with corner values f (V, 8): whether the surface may pass through them and
    the tight box (V, 3) min, max in voxel coordinates [0, 1]³ around it."""
    f = corners.astype(np.float32)
    occupied = ~((f > 0).all(axis=1) | (f < 0).all(axis=1))
    pos = np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], np.float32)
    zero = f == 0
    lo = np.ones((len(f), 3), np.float32)
    hi = np.zeros((len(f), 3), np.float32)
    for axis in range(3):
        at0 = zero[:, pos[:, axis] == 0].any(axis=1)
        at1 = zero[:, pos[:, axis] == 1].any(axis=1)
        lo[:, axis] = np.where(at0, 0.0, 1.0)
        hi[:, axis] = np.where(at1, 1.0, 0.0)
    for c1 in range(8):
        for shift in range(3):
            if c1 & (1 << shift):
                continue
            c2 = c1 | (1 << shift)
            a, b = f[:, c1], f[:, c2]
            cross = (a * b <= 0) & (a != b)
            with np.errstate(divide="ignore", invalid="ignore"):
                x = pos[c1] + (a / (a - b))[:, None] * (pos[c2] - pos[c1])
            lo = np.where(cross[:, None], np.minimum(lo, x), lo)
            hi = np.where(cross[:, None], np.maximum(hi, x), hi)
    return occupied, lo, hi


@dataclass
class Bracket:
    """A root finder's state: the last estimate t, and the ends near < far where f changes sign."""
    t: object
    near: object
    far: object
    f_near: object
    f_far: object
    i: object                # iterations (jt.UInt32)
    done: object


def solve_cubic_first_root(t_end, c3, c2, c1, c0, active):
    """First root of -(c3 t³ + c2 t² + c1 t + c0) in [0, t_end] (Mitsuba's sdf_solve_cubic)."""
    def f(t):
        return -dr.fma(dr.fma(dr.fma(c3, t, c2), t, c1), t, c0)

    has_roots, r0, r1 = solve_quadratic(c3 * 3.0, c2 * 2.0, c1)     # extrema of the cubic
    t_near, t_far = dr.zeros(jt.Float, dr.width(c0)), jt.Float(t_end)
    for r in (r0, r1):
        inside = has_roots & (t_near <= r) & (r <= t_far)
        change = f(t_near) * f(r) <= 0
        t_far = dr.select(inside & change, r, t_far)
        t_near = dr.select(inside & ~change, r, t_near)
    f_near, f_far = f(t_near), f(t_far)
    found = active & (f_near * f_far <= 0)

    start = Bracket(dr.zeros(jt.Float, dr.width(c0)), t_near, t_far, f_near, f_far,
                    dr.zeros(jt.UInt32, dr.width(c0)), ~found)

    def step(b: Bracket) -> Bracket:
        """Regula falsi: the secant's zero replaces the bracket end of its sign."""
        t = b.near + (b.far - b.near) * (-b.f_near / (b.f_far - b.f_near))
        f_t = f(t)
        same = f_t * b.f_near > 0
        far, f_far = dr.select(same, b.far, t), dr.select(same, b.f_far, f_t)
        near, f_near = dr.select(same, t, b.near), dr.select(same, f_t, b.f_near)
        done = b.done | (dr.abs(near - far) < 1e-5) | (b.i + 1 > 50)
        return Bracket(t, near, far, f_near, f_far, b.i + 1, done)

    end, = dr.while_loop((start,), lambda b: ~b.done, lambda b: (step(b),), label="sdf_root")
    return found, end.t


def _affine_line(row, o, d):
    """(o', d') of the ray along one axis of an affine map given by its Array4f row."""
    return (dr.fma(row.x, o.x, dr.fma(row.y, o.y, dr.fma(row.z, o.z, row.w))),
            dr.fma(row.x, d.x, dr.fma(row.y, d.y, row.z * d.z)))


class SDFGridGroup(ShapeGroup):
    """Surface voxels of all sdfgrids; rows: (voxel x, y, z, shape in group), corners 0-3, 4-7."""
    name = "sdf voxels"
    n_rows = 3

    def __init__(self, shapes):
        self.shapes = shapes
        rows, lo, hi = [], [], []
        self.first_voxel = []
        grid_off, grids = 0, []
        to_grid, res, offs = [], [], []
        for k, s in enumerate(shapes):
            nz, ny, nx = s.grid.shape
            scale = np.diag([nx - 1.0, ny - 1.0, nz - 1.0, 1.0])
            to_grid.append((scale @ s.to_world.inverse)[:3])            # world -> grid coordinates
            v = s.voxels
            self.first_voxel.append(sum(len(t.voxels) for t in shapes[:k]))
            r = np.zeros((len(v), 3, 4), np.float32)
            r[:, 0, :3] = v
            r[:, 0, 3] = np.array([k], np.uint32).view(np.float32)[0]
            r[:, 1], r[:, 2] = s.voxel_values[:, :4], s.voxel_values[:, 4:]
            rows.append(r)
            # the tight boxes' 8 corners in world space (to_world may rotate)
            box = np.stack([s.box_lo, s.box_hi])                       # (2, V, 3) voxel coords
            corners = np.stack([np.stack([box[(i >> a) & 1, :, a] for a in range(3)], -1)
                                for i in range(8)])                     # (8, V, 3)
            obj = (corners + v[None]) / np.array([nx - 1.0, ny - 1.0, nz - 1.0])
            world = obj @ s.to_world.matrix[:3, :3].T + s.to_world.matrix[:3, 3]
            w_lo, w_hi = world.min(axis=0), world.max(axis=0)
            pad = 1e-6 * (np.abs(np.concatenate([w_lo, w_hi], 1)).max(axis=1, keepdims=True)
                          + (w_hi - w_lo).max(axis=1, keepdims=True))
            lo.append(w_lo - pad)
            hi.append(w_hi + pad)
            grids.append(s.grid.ravel())
            res.append([nx, ny, nz])
            offs.append(grid_off)
            grid_off += s.grid.size
        self._rows = np.concatenate(rows)
        self._lo, self._hi = np.concatenate(lo), np.concatenate(hi)
        self.size = len(self._rows)
        self._to_grid = jt.floats(np.array(to_grid, np.float32).ravel())     # 3 Array4f per shape
        self._grid = jt.floats(np.concatenate(grids))
        self._res = jt.Array3u(*[jt.uints(np.array(res, np.uint32)[:, a]) for a in range(3)])
        self._grid_offset = jt.uints(offs)
        self._normal_t = [jt.vec3([s.to_world.inverse[:3, a] for s in shapes]) for a in range(3)]
        self._smooth = jt.bools([s.smooth_normals for s in shapes])
        self._shape = jt.uints([s.index for s in shapes])
        self._first = jt.uints(self.first_voxel)
        # kernel inputs, not literals (a group of one grid has width-1 arrays): an edit of a
        # grid or its to_world (pbr.traverse) reuses the kernel
        dr.make_opaque(self._res, self._grid_offset, *self._normal_t, self._smooth, self._shape, self._first)

    @staticmethod
    def of(shapes):
        return SDFGridGroup(shapes)

    def bounds(self):
        return outward(self._lo, self._hi)

    def rows(self):
        return self._rows

    def _grid_rows(self, k, active):
        return [dr.gather(jt.Array4f, self._to_grid, 3 * k + a, active) for a in range(3)]

    def ray_test(self, rows, o, d):
        r0, c_lo, c_hi = rows
        k = dr.reinterpret_array(jt.UInt32, r0.w)
        m = self._grid_rows(k, True)
        lines = [_affine_line(m[a], o, d) for a in range(3)]
        vo = [lines[a][0] - r0[a] for a in range(3)]                     # voxel coordinates
        vd = [lines[a][1] for a in range(3)]
        # slab test of the voxel [0, 1]³ against the whole line (t of any sign)
        t_beg, t_end = jt.Float(-dr.inf), jt.Float(dr.inf)
        ok = jt.Bool(True)
        for a in range(3):
            inv = 1.0 / vd[a]
            t0, t1 = -vo[a] * inv, (1.0 - vo[a]) * inv
            near, far = dr.select(t0 < t1, t0, t1), dr.select(t0 < t1, t1, t0)
            parallel = vd[a] == 0
            ok &= ~parallel | ((vo[a] >= 0) & (vo[a] <= 1))
            t_beg = dr.select(parallel | (near <= t_beg), t_beg, near)
            t_end = dr.select(parallel | (far >= t_end), t_end, far)
        t_beg = dr.select(t_beg > 0, t_beg, 0.0)
        ok &= t_beg < t_end
        ox, oy, oz = (dr.fma(vd[a], t_beg, vo[a]) for a in range(3))
        dx, dy, dz = vd
        s000, s100, s010, s110 = c_lo.x, c_lo.y, c_lo.z, c_lo.w
        s001, s101, s011, s111 = c_hi.x, c_hi.y, c_hi.z, c_hi.w
        # the trilinear interpolant along the ray as a cubic (Hansson-Söderlund et al. 2022)
        a = s101 - s001
        k0 = s000
        k1 = s100 - s000
        k2 = s010 - s000
        k3 = s110 - s010 - k1
        k4 = k0 - s001
        k5 = k1 - a
        k6 = k2 - (s011 - s001)
        k7 = k3 - (s111 - s011 - a)
        m0, m1, m2 = ox * oy, dx * dy, dr.fma(ox, dy, oy * dx)
        m3, m4, m5 = dr.fma(k5, oz, -k1), dr.fma(k6, oz, -k2), dr.fma(k7, oz, -k3)
        c0 = dr.fma(k4, oz, -k0) + dr.fma(ox, m3, dr.fma(oy, m4, m0 * m5))
        c1 = dr.fma(dx, m3, dy * m4) + m2 * m5 + dz * (k4 + dr.fma(k5, ox, dr.fma(k6, oy, k7 * m0)))
        c2 = dr.fma(m1, m5, dz * dr.fma(k5, dx, dr.fma(k6, dy, k7 * m2)))
        c3 = k7 * m1 * dz
        found, t = solve_cubic_first_root(t_end - t_beg, c3, c2, c1, c0, ok)
        t = t_beg + t
        return found & (t > 0), t, 0.0, 0.0

    # ---------------------------------------------------------------- the SDF and its gradient
    def _sdf(self, k, g, active):
        """Trilinear interpolation of shape k's grid at grid coordinates g (clamped)."""
        res = dr.gather(jt.Array3u, self._res, k, active)
        off = dr.gather(jt.UInt32, self._grid_offset, k, active)
        base = [dr.floor(g[a]) for a in range(3)]
        w = [g[a] - base[a] for a in range(3)]
        idx = []
        for a in range(3):
            hi = jt.Int32(res[a]) - 1
            i0 = jt.Int32(base[a])
            idx.append((jt.UInt32(dr.clip(i0, 0, hi)), jt.UInt32(dr.clip(i0 + 1, 0, hi))))
        value = jt.Float(0.0)
        for c in range(8):
            bx, by, bz = c & 1, (c >> 1) & 1, (c >> 2) & 1
            i = off + (idx[2][bz] * res[1] + idx[1][by]) * res[0] + idx[0][bx]
            weight = ((w[0] if bx else 1.0 - w[0]) * (w[1] if by else 1.0 - w[1])
                      * (w[2] if bz else 1.0 - w[2]))
            value = dr.fma(dr.gather(jt.Float, self._grid, i, active), weight, value)
        return value

    def _voxel_grad(self, k, g, voxel, active):
        """Gradient (in object coordinates) of the interpolant of the voxel whose lower corner
        is ``voxel`` (Int32 triple), at grid point g: differences across the voxel."""
        res = dr.gather(jt.Array3u, self._res, k, active)
        grad = []
        for a in range(3):
            g_hi, g_lo = list(g), list(g)
            g_lo[a] = jt.Float(voxel[a])
            g_hi[a] = jt.Float(voxel[a]) + 1.0
            grad.append((self._sdf(k, g_hi, active) - self._sdf(k, g_lo, active)) * jt.Float(res[a] - 1))
        return jt.Array3f(*grad)

    def _smooth_normal(self, k, g, active):
        """Trilinear blend of the unit gradients of the 8 voxels around g (Mitsuba's smooth_sh)."""
        v000 = [jt.Int32(dr.round(g[a])) - 1 for a in range(3)]
        n = jt.Array3f(0.0)
        t = [g[a] - jt.Float(v000[a] + 1) + 0.5 for a in range(3)]
        valid = {}
        for c in range(8):
            off = ((c & 1), (c >> 1) & 1, (c >> 2) & 1)
            v = [v000[a] + off[a] for a in range(3)]
            valid[off] = (v[0] >= 0) & (v[1] >= 0) & (v[2] >= 0)
        for a in range(3):     # an axis whose lower (upper) four voxels are all outside: weight 1 (0)
            low = [o for o in valid if o[a] == 0]
            high = [o for o in valid if o[a] == 1]
            none_low = ~(valid[low[0]] | valid[low[1]] | valid[low[2]] | valid[low[3]])
            none_high = ~(valid[high[0]] | valid[high[1]] | valid[high[2]] | valid[high[3]])
            t[a] = dr.select(none_high, 0.0, dr.select(none_low, 1.0, t[a]))
        for off, ok in valid.items():
            v = [v000[a] + off[a] for a in range(3)]
            nv = dr.select(ok, dr.normalize(self._voxel_grad(k, g, v, active & ok)), 0.0)
            weight = ((t[0] if off[0] else 1.0 - t[0]) * (t[1] if off[1] else 1.0 - t[1])
                      * (t[2] if off[2] else 1.0 - t[2]))
            n += nv * weight
        return n

    def interaction(self, ray, p, prim, u, v, active) -> SurfaceHit:
        r0 = dr.gather(jt.Array4f, self._row_data(), 3 * prim, active)
        k = dr.reinterpret_array(jt.UInt32, r0.w)
        m = self._grid_rows(k, active)
        g = [dr.fma(m[a].x, p.x, dr.fma(m[a].y, p.y, dr.fma(m[a].z, p.z, m[a].w))) for a in range(3)]
        voxel = [jt.Int32(dr.select(g[a] > 0, g[a], 0.0)) for a in range(3)]      # Point3i(p · res)
        nt = [dr.gather(jt.Array3f, a, k, active) for a in self._normal_t]

        def to_world_normal(x):               # (M⁻¹)ᵀ x
            return dr.normalize(jt.Array3f(dr.dot(nt[0], x), dr.dot(nt[1], x), dr.dot(nt[2], x)))

        n = to_world_normal(self._voxel_grad(k, g, voxel, active))
        smooth = active & dr.gather(jt.Bool, self._smooth, k, active)
        sh_n = jt.Array3f(n)
        if any(s.smooth_normals for s in self.shapes):
            sh_n = dr.select(smooth, to_world_normal(self._smooth_normal(k, g, smooth)), n)
        shape = dr.gather(jt.UInt32, self._shape, k, active)
        local = prim - dr.gather(jt.UInt32, self._first, k, active)
        z3, z2 = dr.zeros(jt.Array3f, dr.width(p)), dr.zeros(jt.Array2f, dr.width(p))
        return SurfaceHit(jt.Array3f(p), n, sh_n, z2, z3, jt.Array3f(z3), shape, local, jt.Array2f(z2))

    def _row_data(self):
        if getattr(self, "_rows_jt", None) is None:
            self._rows_jt = jt.floats(self._rows.ravel())
        return self._rows_jt


@register("shape", "sdfgrid")
class SDFGrid(Shape):
    kind = "sdfgrid"
    group = SDFGridGroup

    def __init__(self, props):
        self._read_common(props)
        if self.emitter is not None:
            props.error("an sdfgrid cannot be used as an area emitter (as in Mitsuba)")
        mode = props.get_string("normals", "smooth")
        if mode not in ("analytic", "smooth"):
            props.error(f"invalid normals mode {mode!r}, must be one of: 'analytic', or 'smooth'")
        self.smooth_normals = mode == "smooth"
        self.to_world = props.get_transform("to_world")
        m = self.to_world.matrix
        if not np.all(np.isfinite(m)) or np.linalg.det(m[:3, :3]) == 0:
            props.error(f"to_world must be finite and invertible, got {m.tolist()}")
        path = props.get_path("filename")
        vol = read_vol(path)
        if vol.channel_count != 1:
            props.error(f"SDF grid data source '{path}' has {vol.channel_count} channels, expected 1")
        problem = self.set_grid(np.ascontiguousarray(vol.data[..., 0], np.float32))   # (nz, ny, nx)
        if problem:
            props.error(f"SDF grid '{path}' {problem}")

    def set_grid(self, grid: np.ndarray) -> str | None:
        """The (nz, ny, nx) distances and their occupied voxels (also pbr.traverse's 'grid');
        what is wrong with them."""
        if min(grid.shape) < 2:
            return f"has resolution {list(grid.shape[::-1])}; it needs at least 2 values along each axis"
        corners = _voxel_corners(grid).reshape(-1, 8)
        occupied, lo, hi = tight_boxes(corners)
        if not occupied.any():
            return "should at least have one non-empty voxel (its values never change sign)"
        self.grid = grid
        nz, ny, nx = grid.shape
        idx = np.flatnonzero(occupied)
        self.voxels = np.stack([idx % (nx - 1), (idx // (nx - 1)) % (ny - 1),
                                idx // ((nx - 1) * (ny - 1))], axis=1).astype(np.float32)
        self.voxel_values = corners[idx].astype(np.float32)
        self.box_lo, self.box_hi = lo[idx], hi[idx]
        return None

    def surface_area(self) -> float:
        return 0.0

    def bbox(self):
        c = np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], np.float64)
        w = self.to_world.apply_point(c)
        return w.min(axis=0), w.max(axis=0)

    def sample_position(self, sample, active=True):
        raise NotImplementedError("an sdfgrid has no area sampling (as in Mitsuba)")
