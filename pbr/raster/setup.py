"""Triangle setup: screen vertices, edge functions, the top-left fill rule and the bounding box.

The edge function of the edge a → b at a point p is the 2-D cross product

    E_ab(p) = (p − a) × (b − a) = (p.x − a.x)(b.y − a.y) − (p.y − a.y)(b.x − a.x),

and the triangle (v0, v1, v2) is ordered so that its doubled signed area A = E_01(v2) > 0
(vertices 1 and 2 swap otherwise; ``swapped`` records it). Then the screen-space
barycentrics are λ_k = E_{k+1,k+2}(p)/A and p is inside when E > 0 for all three edges, or
E = 0 on a *top* edge (horizontal, b.x < a.x: the triangle lies below it, y down) or a
*left* edge (b.y > a.y). Two triangles sharing an edge evaluate it from the same endpoint
(the lexicographically smaller one), so their values are exact negatives of each other
in floating point: a point on the edge is covered by exactly one of them (watertight).
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr

from .. import jit as jt

#: flag bits: edge k negated (its canonical endpoint is b) / edge k is top-left
NEGATED = (1, 2, 4)
TOP_LEFT = (8, 16, 32)


@dataclass
class Setup:
    """Per raster triangle; every field a jt array of the same width."""
    x: list          # 3 × jt.Float: screen x of v0, v1, v2 (after the orientation swap)
    y: list
    inv_w: list      # 3 × jt.Float: 1/w (perspective-correct interpolation)
    z: list          # 3 × jt.Float: reversed depth z_ndc
    edge_o: list     # 3 × (ox, oy): canonical endpoint of edge k = (v_k → v_{k+1})
    edge_d: list     # 3 × (dx, dy): other endpoint minus the canonical one
    flags: object    # jt.UInt32: NEGATED and TOP_LEFT bits
    z_over_area: list  # 3 × jt.Float: z of the vertex opposite edge k, divided by A
    inv_area: object   # 1/A
    swapped: object    # jt.Bool
    x0: object         # jt.UInt32 bounding box of covered pixels: first column, row, and size
    y0: object
    bw: object
    bh: object

    def fields(self) -> list:
        """Every array, flattened (for dr.eval and concatenation)."""
        return flatten(list(vars(self).values()))

    @classmethod
    def from_fields(cls, flat: list) -> "Setup":
        it = iter(flat)
        take = lambda k: [next(it) for _ in range(k)]            # noqa: E731
        pairs = lambda: [tuple(take(2)) for _ in range(3)]        # noqa: E731
        return cls(take(3), take(3), take(3), take(3), pairs(), pairs(), next(it), take(3),
                   *take(6))


def flatten(v) -> list:
    if isinstance(v, (list, tuple)):
        return [x for item in v for x in flatten(item)]
    return [v]


def concat(a: Setup, b: Setup) -> Setup:
    """The triangles of a, then those of b."""
    return Setup.from_fields([dr.concat((x, y)) for x, y in zip(a.fields(), b.fields())])


def edge_value(p_x, p_y, o, d, negated):
    """E of an edge from its canonical endpoint o and direction d, sign restored."""
    e = (p_x - o[0]) * d[1] - (p_y - o[1]) * d[0]
    return dr.select(negated, -e, e)


def triangle_setup(screen, width: int, height: int, active=True) -> tuple[Setup, object]:
    """Setup of triangles given per vertex (x, y, z_ndc, 1/w) tuples (3 of them).

    Returns (Setup, count) with count the pixels of each triangle's bounding box inside
    the viewport (0 for degenerate, inactive or off-screen triangles)."""
    (x0, y0, z0, iw0), (x1, y1, z1, iw1), (x2, y2, z2, iw2) = screen
    area = (x2 - x0) * (y1 - y0) - (y2 - y0) * (x1 - x0)          # E_01(v2)
    swapped = area < 0
    x1, x2 = dr.select(swapped, x2, x1), dr.select(swapped, x1, x2)
    y1, y2 = dr.select(swapped, y2, y1), dr.select(swapped, y1, y2)
    z1, z2 = dr.select(swapped, z2, z1), dr.select(swapped, z1, z2)
    iw1, iw2 = dr.select(swapped, iw2, iw1), dr.select(swapped, iw1, iw2)
    area = dr.abs(area)
    xs, ys, zs = (x0, x1, x2), (y0, y1, y2), (z0, z1, z2)

    flags = dr.zeros(jt.UInt32, dr.width(area))
    edge_o, edge_d = [], []
    for k in range(3):
        ax, ay, bx, by = xs[k], ys[k], xs[(k + 1) % 3], ys[(k + 1) % 3]
        a_first = (ax < bx) | ((ax == bx) & (ay < by))
        ox, oy = dr.select(a_first, ax, bx), dr.select(a_first, ay, by)
        edge_o.append((ox, oy))
        edge_d.append((dr.select(a_first, bx, ax) - ox, dr.select(a_first, by, ay) - oy))
        dx, dy = bx - ax, by - ay
        top_left = ((dy == 0) & (dx < 0)) | (dy > 0)
        flags |= dr.select(a_first, 0, NEGATED[k]) | dr.select(top_left, TOP_LEFT[k], 0)

    inv_area = 1.0 / area
    z_over_area = [zs[(k + 2) % 3] * inv_area for k in range(3)]
    lo_x = dr.maximum(dr.floor(dr.minimum(x0, dr.minimum(x1, x2))), 0.0)
    hi_x = dr.minimum(dr.floor(dr.maximum(x0, dr.maximum(x1, x2))), width - 1.0)
    lo_y = dr.maximum(dr.floor(dr.minimum(y0, dr.minimum(y1, y2))), 0.0)
    hi_y = dr.minimum(dr.floor(dr.maximum(y0, dr.maximum(y1, y2))), height - 1.0)
    ok = jt.Bool(active) & (area > 0) & dr.isfinite(inv_area) & (hi_x >= lo_x) & (hi_y >= lo_y)
    bw = jt.UInt32(dr.select(ok, hi_x - lo_x + 1.0, 0.0))
    bh = jt.UInt32(dr.select(ok, hi_y - lo_y + 1.0, 0.0))
    s = Setup(list(xs), list(ys), [iw0, iw1, iw2], list(zs), edge_o, edge_d, flags, z_over_area,
              inv_area, swapped, jt.UInt32(dr.select(ok, lo_x, 0.0)), jt.UInt32(dr.select(ok, lo_y, 0.0)), bw, bh)
    return s, bw * bh


def inside(setup_fields, flags, p_x, p_y):
    """(covered, (E0, E1, E2)) at points p for gathered setup values (top-left rule)."""
    edge_o, edge_d = setup_fields
    covered, es = None, []
    for k in range(3):
        e = edge_value(p_x, p_y, edge_o[k], edge_d[k], (flags & NEGATED[k]) != 0)
        ok = (e > 0) | ((e == 0) & ((flags & TOP_LEFT[k]) != 0))
        covered = ok if covered is None else covered & ok
        es.append(e)
    return covered, es


def gather_setup(s: Setup, index, active=True) -> Setup:
    """The Setup fields of triangles ``index`` (lane-wise gathers; unused ones cost nothing)."""
    return Setup.from_fields([dr.gather(type(v), v, index, active) for v in s.fields()])
