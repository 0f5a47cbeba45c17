"""Coverage: every triangle against the samples of every pixel in its bounding box, into the z-buffer.

The work is one Dr.Jit lane per (triangle, pixel of its bounding box), with the pixel's
MSAA samples unrolled inside the lane; no Python loop over triangles. With c_t the box's
pixel count and o_t = Σ_{s<t} c_s its exclusive prefix sum (over triangles with c_t > 0),
lane f belongs to the triangle t with o_t ≤ f < o_t + c_t: a 1 is scattered at each o_t
and an inclusive prefix sum of those marks gives t. Lanes are cut into chunks of at most
``max_fragments`` (whole triangles per chunk) to bound memory.

Triangles are drawn in two groups: those wholly in front of the near plane, and the
pieces (one or two triangles) of those that cross it, each piece remembering its
vertices as barycentric weights q of its source triangle.
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from .setup import Setup, concat, gather_setup, inside, triangle_setup
from .transforms import View, clip_near, transform_points
from .zbuffer import ZBuffer

MAX_FRAGMENTS = 1 << 22


@dataclass
class RasterTriangles:
    """The triangles that reached the screen: index r < n_source is source triangle r;
    r ≥ n_source is a near-plane piece of source[r − n_source] with vertices q[0..2]."""
    setup: Setup
    n_source: int
    source: object = None    # jt.UInt32 (pieces)
    q: list = None           # 3 × jt.Array3f (pieces)

    def source_of(self, r, active=True):
        """(source triangle, q0, q1, q2) of raster triangles r (q = identity rows when unclipped)."""
        piece = r >= self.n_source
        e = [jt.Array3f(1, 0, 0), jt.Array3f(0, 1, 0), jt.Array3f(0, 0, 1)]
        if self.source is None:
            return r, e
        m = jt.Bool(active) & piece
        i = r - self.n_source
        src = dr.select(piece, dr.gather(jt.UInt32, self.source, i, m), r)
        q = [dr.select(piece, dr.gather(jt.Array3f, qk, i, m), ek) for qk, ek in zip(self.q, e)]
        return src, q


def concat3(a, b):
    return jt.Array3f(*(dr.concat((a[i], b[i])) for i in range(3)))


def vertex_clip(geom, view: View):
    """Vertex stage: every vertex to clip space (jt.Array4f), evaluated once."""
    clip = transform_points(view.world_to_clip, geom.positions)
    dr.eval(clip)
    return clip


def assemble(geom, view: View, clip=None) -> RasterTriangles:
    """Primitive assembly, near-plane clipping, divide, viewport and triangle setup."""
    clip = vertex_clip(geom, view) if clip is None else clip
    F = geom.n_triangles
    t = dr.arange(jt.UInt32, F)
    c = [dr.gather(jt.Array4f, clip, dr.gather(jt.UInt32, geom.faces, 3 * t + k)) for k in range(3)]
    front = [view.near_distance(ck) >= 0 for ck in c]
    all_in = front[0] & front[1] & front[2]
    any_in = front[0] | front[1] | front[2]
    setup, _ = triangle_setup([view.to_pixels(ck) for ck in c], view.width, view.height, all_in)
    tris = RasterTriangles(setup, F)

    crossing = dr.compress(any_in & ~all_in)
    if dr.width(crossing):
        cc = [dr.gather(jt.Array4f, ck, crossing) for ck in c]
        count, q = clip_near(view, *cc)
        quad = dr.compress(count == 4)                    # second piece of 4-gons: (q0, q2, q3)
        src = dr.concat((crossing, dr.gather(jt.UInt32, crossing, quad)))
        qs = [concat3(a, dr.gather(jt.Array3f, b, quad)) for a, b in ((q[0], q[0]), (q[1], q[2]), (q[2], q[3]))]
        cs = [dr.gather(jt.Array4f, ck, src) for ck in c]
        pc = [jt.Array4f(*(qk.x * cs[0][i] + qk.y * cs[1][i] + qk.z * cs[2][i] for i in range(4))) for qk in qs]
        ps, _ = triangle_setup([view.to_pixels(ck) for ck in pc], view.width, view.height)
        tris = RasterTriangles(concat(setup, ps), F, src, qs)
    dr.eval(tris.setup.fields())
    if tris.source is not None:
        dr.eval(tris.source, tris.q)
    return tris


def bbox_counts(s: Setup):
    return s.bw * s.bh


def draw(tris: RasterTriangles, zbuf: ZBuffer, positions, z_range, max_fragments: int = MAX_FRAGMENTS):
    """Rasterize ``tris`` into ``zbuf`` at the sample ``positions`` (pixel offsets, msaa.pattern)."""
    W, S = zbuf.width, zbuf.samples
    count = bbox_counts(tris.setup)
    nonempty = dr.compress(count > 0)
    K = dr.width(nonempty)
    if K == 0:
        return 0
    cnt = dr.gather(jt.UInt32, count, nonempty)
    off = dr.prefix_sum(cnt)
    dr.eval(off)
    off_np = np.asarray(off, np.int64)
    end_np = off_np + np.asarray(cnt, np.int64)
    total = int(end_np[-1])
    k0 = 0
    while k0 < K:
        k1 = max(k0 + 1, int(np.searchsorted(end_np, off_np[k0] + max_fragments, side="right")))
        base, n = int(off_np[k0]), int(end_np[k1 - 1] - off_np[k0])
        marks = dr.zeros(jt.UInt32, n)
        if k1 - k0 > 1:
            starts = dr.gather(jt.UInt32, off, dr.arange(jt.UInt32, k0 + 1, k1)) - base
            dr.scatter(marks, jt.UInt32(1), starts)
        k = dr.prefix_reduce(dr.ReduceOp.Add, marks, exclusive=False) + k0
        r = dr.gather(jt.UInt32, nonempty, k)
        local = dr.arange(jt.UInt32, n) + base - dr.gather(jt.UInt32, off, k)
        s = gather_setup(tris.setup, r)
        row = local // dr.maximum(s.bw, 1)     # (never 0: the guard keeps idle SIMD lanes from trapping)
        px = s.x0 + (local - row * s.bw)
        py = s.y0 + row
        fx, fy = jt.Float(px), jt.Float(py)
        pixel = py * W + px
        for j, (ox, oy) in enumerate(positions):
            covered, es = inside((s.edge_o, s.edge_d), s.flags, fx + ox, fy + oy)
            z = dr.fma(es[0], s.z_over_area[0], dr.fma(es[1], s.z_over_area[1], es[2] * s.z_over_area[2]))
            zbuf.test_and_write(z, r, pixel * S + j, covered & (z >= z_range[0]) & (z <= z_range[1]))
        dr.eval(zbuf.keys)
        k0 = k1
    return total
