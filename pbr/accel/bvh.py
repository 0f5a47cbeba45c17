"""Bounding volume hierarchy built on the CPU with numpy: binned SAH, one tree level at a time.

All nodes of a level are split together, so the work per level is a handful of
vectorised passes over the primitives that are not yet in a leaf (no per-node
or per-primitive Python loops). For each node the split axis is the longest
axis of its centroid bounds; the centroids are sorted into ``n_bins`` equal bins
along it and the split between bins that minimises the surface area heuristic

    cost = C_trav + (A_L N_L + A_R N_R) / A,        (intersection cost 1)

is taken. A node becomes a leaf when it holds at most ``max_leaf`` primitives
and the split does not beat the leaf cost N. Nodes whose centroids all coincide
are binned by rank instead, so every node can be split.

The result is flat: for each inner node, both children's boxes and references
(see ``pack_ref``), ready to be uploaded for traversal (``traverse.py``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Reference to a child: inner node index, or LEAF_BIT | first << COUNT_BITS | count.
LEAF_BIT = 1 << 31
COUNT_BITS = 4
MAX_LEAF = (1 << COUNT_BITS) - 1
MAX_FIRST = 1 << (31 - COUNT_BITS)
#: The leaf with no primitives: stands for "nothing here" (an absent child, an empty stack slot).
EMPTY = LEAF_BIT

#: Cost of visiting an inner node relative to one primitive intersection (pbrt uses 1/2 too).
TRAVERSAL_COST = 0.5


@dataclass
class BVH:
    """A built tree. Node 0 is the root; it is always an inner node (its second child may be empty)."""
    #: (n_inner, 4, 4) float32: rows (lo_a, ref_a), (hi_a, ref_b), (lo_b, 0), (hi_b, 0);
    #: the references are uint32 bit patterns stored in the float32 w components.
    nodes: np.ndarray
    #: (n,) primitive index for each leaf slot: leaves cover contiguous ranges of it.
    order: np.ndarray
    #: Longest root-to-leaf path in inner nodes (a traversal stack needs this many entries).
    depth: int
    #: Bounds of everything: (3,) min and (3,) max (empty box: +inf, -inf).
    lo: np.ndarray
    hi: np.ndarray

    @property
    def n_inner(self) -> int:
        return self.nodes.shape[0]


def pack_leaf(first, count):
    return np.uint32(LEAF_BIT) | (np.asarray(first, np.uint32) << np.uint32(COUNT_BITS)) \
        | np.asarray(count, np.uint32)


def _area(lo, hi):
    """Surface area of boxes given as (3, ...) arrays; 0 for empty boxes."""
    e = np.maximum(hi - lo, 0)
    return 2 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0])


def _segment_bounds(lo, hi, seg, n_seg):
    """Union of boxes (lo, hi), each (3, n), per segment id seg (n,): two (3, n_seg) arrays."""
    out_lo = np.full((3, n_seg), np.inf, np.float32)
    out_hi = np.full((3, n_seg), -np.inf, np.float32)
    for j in range(3):
        np.minimum.at(out_lo[j], seg, lo[j])
        np.maximum.at(out_hi[j], seg, hi[j])
    return out_lo, out_hi


def build(lo: np.ndarray, hi: np.ndarray, max_leaf: int = 8, n_bins: int = 16) -> BVH:
    """Build a BVH over primitives with bounding boxes lo, hi of shape (n, 3)."""
    lo = np.asarray(lo)
    hi = np.asarray(hi)
    n = lo.shape[0]
    if lo.shape != (n, 3) or hi.shape != (n, 3):
        raise ValueError(f"BVH build: boxes must have shape (n, 3), got {lo.shape} and {hi.shape}")
    if not 1 <= max_leaf <= MAX_LEAF:
        raise ValueError(f"BVH build: max_leaf={max_leaf} must be in [1, {MAX_LEAF}]")
    if n >= MAX_FIRST:
        raise ValueError(f"BVH build: {n} primitives, at most {MAX_FIRST - 1} supported")
    if n_bins < 2:
        raise ValueError(f"BVH build: n_bins={n_bins} must be >= 2")
    if n == 0:
        return BVH(_empty_node_rows(1), np.zeros(0, np.int64), 1,
                   np.full(3, np.inf, np.float32), np.full(3, -np.inf, np.float32))

    # Per level: the primitives not yet in a leaf (ids, boxes as (3, n) arrays), grouped by
    # node in ranges start[i] : start[i] + count[i], and the nodes' boxes.
    ids = np.arange(n)
    lo = np.ascontiguousarray(lo.T, np.float32)
    hi = np.ascontiguousarray(hi.T, np.float32)
    start = np.zeros(1, np.int64)
    count = np.array([n], np.int64)
    node_lo = lo.min(axis=1, keepdims=True)
    node_hi = hi.max(axis=1, keepdims=True)

    # The flat tree, filled level by level (node id = creation order): box, leaf flag,
    # (first, count) of a leaf's range of `order`, and the ids of an inner node's children.
    records = [[] for _ in range(6)]
    order = np.empty(n, np.int64)
    placed = 0
    n_nodes = 1
    depth = 0
    while True:
        m = count.size
        seg = np.repeat(np.arange(m), count)

        # Small nodes become leaves; they take the next ranges of `order`, in node order.
        leaf = count <= max_leaf
        leaf_count = np.where(leaf, count, 0)
        leaf_first = placed + np.cumsum(leaf_count) - leaf_count
        in_leaf = leaf[seg]
        order[placed:placed + int(leaf_count.sum())] = ids[in_leaf]
        placed += int(leaf_count.sum())

        # The others are split; their children (left, right) are the next level's nodes.
        k = np.flatnonzero(~leaf)
        child = np.full((m, 2), -1, np.int64)
        child[k] = n_nodes + np.arange(2 * k.size).reshape(-1, 2)
        n_nodes += 2 * k.size
        for rec, value in zip(records, (node_lo.T, node_hi.T, leaf, leaf_first, count, child)):
            rec.append(value)
        if k.size == 0:
            break
        depth += 1

        if k.size < m:
            keep = np.flatnonzero(~in_leaf)
            ids, lo, hi = ids[keep], _take(lo, keep), _take(hi, keep)
            count = count[k]
            seg = np.repeat(np.arange(k.size), count)
        start = np.cumsum(count) - count
        goes_left, n_left, node_lo, node_hi = _sah_split(lo, hi, seg, start, count, n_bins)

        # Stable partition: each node's left primitives first, then its right ones.
        gl = goes_left.astype(np.int64)
        before = np.cumsum(gl) - gl                      # left primitives before each one
        left_rank = before - before[start[seg]]
        right_rank = np.arange(seg.size) - start[seg] - left_rank
        dst = start[seg] + np.where(goes_left, left_rank, n_left[seg] + right_rank)
        src = np.empty_like(dst)
        src[dst] = np.arange(dst.size)
        ids, lo, hi = ids[src], _take(lo, src), _take(hi, src)
        start = np.stack([start, start + n_left], axis=1).ravel()
        count = np.stack([n_left, count - n_left], axis=1).ravel()

    assert placed == n
    return _flatten(*(np.concatenate(r) for r in records), order, depth)


def _take(a, index):
    """Columns a[:, index] of a (3, n) array (row by row: much faster than 2-D fancy indexing)."""
    out = np.empty((3, index.size), a.dtype)
    for j in range(3):
        np.take(a[j], index, out=out[j])
    return out


def _sah_split(lo, hi, seg, start, count, n_bins):
    """Binned SAH split of every node (primitives grouped by node: seg, start, count).

    Returns, per primitive, whether it goes to the left child, and per node the left
    child's primitive count and the children's boxes as (3, 2 m), interleaved (left, right).
    """
    m = count.size
    c2 = lo + hi                                           # twice the centroids
    c_lo, c_hi = _segment_bounds(c2, c2, seg, m)
    extent = c_hi - c_lo
    axis = np.argmax(extent, axis=0)
    i = np.arange(m)
    ext = extent[axis, i]

    # Bin index: equal-width bins over the centroid extent, or by rank where that is zero.
    c_axis = np.choose(axis[seg], c2)
    scale = n_bins / np.where(ext > 0, ext, 1)
    b = ((c_axis - c_lo[axis, i][seg]) * scale[seg]).astype(np.int64)
    if not ext.all():
        by_rank = (np.arange(seg.size) - start[seg]) * n_bins // count[seg]
        b = np.where(ext[seg] > 0, b, by_rank)
    b = np.minimum(b, n_bins - 1)

    # Bin counts and boxes; their prefix unions are left of a split, suffix unions right.
    key = seg * n_bins + b
    bin_n = np.bincount(key, minlength=m * n_bins).reshape(m, n_bins)
    bin_lo, bin_hi = _segment_bounds(lo, hi, key, m * n_bins)
    bin_lo = bin_lo.reshape(3, m, n_bins)
    bin_hi = bin_hi.reshape(3, m, n_bins)
    left_n = np.cumsum(bin_n, axis=1)[:, :-1]
    left_lo = np.minimum.accumulate(bin_lo, axis=2)[..., :-1]
    left_hi = np.maximum.accumulate(bin_hi, axis=2)[..., :-1]
    right_n = count[:, None] - left_n
    right_lo = np.minimum.accumulate(bin_lo[..., ::-1], axis=2)[..., ::-1][..., 1:]
    right_hi = np.maximum.accumulate(bin_hi[..., ::-1], axis=2)[..., ::-1][..., 1:]
    sah = _area(left_lo, left_hi) * left_n + _area(right_lo, right_hi) * right_n
    sah = np.where((left_n > 0) & (right_n > 0), sah, np.inf)   # a valid split always exists
    # Among (nearly) equal costs, e.g. for identical boxes, the most balanced split.
    near_best = sah <= sah.min(axis=1, keepdims=True) * (1 + 1e-6)
    split = np.argmin(np.where(near_best, np.abs(left_n - right_n), np.iinfo(np.int64).max), axis=1)

    child_lo = np.stack([left_lo[:, i, split], right_lo[:, i, split]], axis=2).reshape(3, -1)
    child_hi = np.stack([left_hi[:, i, split], right_hi[:, i, split]], axis=2).reshape(3, -1)
    return b <= split[seg], left_n[i, split], child_lo, child_hi


def _empty_node_rows(n_inner):
    rows = np.zeros((n_inner, 4, 4), np.float32)
    rows[:, 0, :3] = rows[:, 2, :3] = np.inf
    rows[:, 1, :3] = rows[:, 3, :3] = -np.inf
    refs = rows.view(np.uint32)
    refs[:, 0, 3] = refs[:, 1, 3] = EMPTY
    return rows


def _flatten(lo, hi, leaf, first, count, child, order, depth) -> BVH:
    """Inner nodes numbered in creation (breadth-first) order, with their children's boxes inline."""
    inner_index = np.cumsum(~leaf) - 1
    ref = np.where(leaf, pack_leaf(np.where(leaf, first, 0), np.where(leaf, count, 0)),
                   inner_index.astype(np.uint32)).astype(np.uint32)

    if leaf[0]:                      # single-leaf tree: a root whose second child is empty
        rows = _empty_node_rows(1)
        rows[0, 0, :3], rows[0, 1, :3] = lo[0], hi[0]
        rows.view(np.uint32)[0, 0, 3] = ref[0]
        return BVH(rows, order, 1, lo[0].copy(), hi[0].copy())

    a, b = child[~leaf, 0], child[~leaf, 1]
    rows = np.zeros((a.size, 4, 4), np.float32)
    rows[:, 0, :3], rows[:, 1, :3] = lo[a], hi[a]
    rows[:, 2, :3], rows[:, 3, :3] = lo[b], hi[b]
    refs = rows.view(np.uint32)
    refs[:, 0, 3] = ref[a]
    refs[:, 1, 3] = ref[b]
    return BVH(rows, order, depth, lo[0].copy(), hi[0].copy())
