"""Bounding volume hierarchy built on the CPU with numpy: binned SAH, one tree level at a time.

All inner nodes of a level are split together, so the work per level is a handful
of vectorised passes over the primitives not yet in a leaf (no per-node or
per-primitive Python loops). A node's split axis is the longest axis of its box;
the primitives' centroids are sorted into ``n_bins`` equal bins along it, and the
boundary between bins that minimises the surface area heuristic

    cost(split) = A_L N_L + A_R N_R        (A: box surface area, N: primitive count)

is taken; among near-equal costs the most balanced split. Nodes whose centroids
all fall into one bin (e.g. identical primitives) are binned by rank instead, so
every node can be split. Children with at most ``max_leaf`` primitives are leaves.

The result is flat: for each inner node, both children's boxes and references,
ready to be uploaded for traversal (``traverse.py``).

``collapse`` turns the binary tree into a 4-wide one: each 4-wide node starts from a
binary node's two children and twice replaces the inner child of largest surface area
(the one most rays enter) by its own two children, so it has up to 4 children and the
tree about half the depth. Leaves and the primitive order stay those of the binary tree.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Reference to a child: inner node index, or LEAF_BIT | first << COUNT_BITS | count, where
#: the leaf holds the primitives order[first : first + count].
LEAF_BIT = 1 << 31
COUNT_BITS = 4
MAX_LEAF = (1 << COUNT_BITS) - 1
MAX_FIRST = 1 << (31 - COUNT_BITS)
#: The leaf with no primitives: stands for "nothing here" (an absent child, an empty stack slot).
EMPTY = LEAF_BIT


@dataclass
class BVH:
    """A built tree. Node 0 is the root; it is always an inner node (its second child may be empty)."""
    #: (n_inner, 4, 4) float32: rows (lo_a, ref_a), (hi_a, ref_b), (lo_b, 0), (hi_b, 0);
    #: the references are uint32 bit patterns stored in the float32 w components.
    nodes: np.ndarray
    #: (n,) primitive index for each leaf slot.
    order: np.ndarray
    #: Inner nodes on the longest root-to-leaf path (a traversal stack needs this many entries).
    depth: int
    #: Bounds of everything: (3,) min and (3,) max (empty box: +inf, -inf).
    lo: np.ndarray
    hi: np.ndarray

    @property
    def n_inner(self) -> int:
        return self.nodes.shape[0]


@dataclass
class BVH4:
    """A 4-wide tree. Node 0 is the root; absent children are EMPTY with the empty box."""
    #: (n_inner, 7, 4) float32, structure of arrays over the 4 children: rows lo_x, lo_y, lo_z,
    #: hi_x, hi_y, hi_z, refs (uint32 bit patterns stored as float32).
    nodes: np.ndarray
    order: np.ndarray
    #: Nodes on the longest root-to-leaf path.
    depth: int
    lo: np.ndarray
    hi: np.ndarray

    @property
    def n_inner(self) -> int:
        return self.nodes.shape[0]


def pack_leaf(first, count):
    return np.uint32(LEAF_BIT) | (np.asarray(first, np.uint32) << np.uint32(COUNT_BITS)) \
        | np.asarray(count, np.uint32)


def build(lo: np.ndarray, hi: np.ndarray, max_leaf: int = 8, n_bins: int = 16) -> BVH:
    """Build a BVH over primitives with bounding boxes lo, hi of shape (n, 3)."""
    lo, hi = np.asarray(lo), np.asarray(hi)
    n = lo.shape[0]
    if lo.shape != (n, 3) or hi.shape != (n, 3):
        raise ValueError(f"BVH build: boxes must have shape (n, 3), got {lo.shape} and {hi.shape}")
    if not 1 <= max_leaf <= MAX_LEAF:
        raise ValueError(f"BVH build: max_leaf={max_leaf} must be in [1, {MAX_LEAF}]")
    if n >= MAX_FIRST:
        raise ValueError(f"BVH build: {n} primitives, at most {MAX_FIRST - 1} supported")
    if n_bins < 2:
        raise ValueError(f"BVH build: n_bins={n_bins} must be >= 2")

    # Boxes as (3, n) float32 rows: the passes below then read contiguous memory.
    lo = np.ascontiguousarray(lo.T, np.float32)
    hi = np.ascontiguousarray(hi.T, np.float32)
    box_lo = lo.min(axis=1) if n else np.full(3, np.inf, np.float32)
    box_hi = hi.max(axis=1) if n else np.full(3, -np.inf, np.float32)
    if n <= max_leaf:                # a root whose first child is the only leaf, the other empty
        child_lo = np.stack([box_lo, np.full(3, np.inf, np.float32)], axis=1)
        child_hi = np.stack([box_hi, np.full(3, -np.inf, np.float32)], axis=1)
        refs = np.array([[pack_leaf(0, n) if n else EMPTY, EMPTY]], np.uint32)
        return BVH(_node_rows(refs, child_lo, child_hi), np.arange(n), 1, box_lo, box_hi)

    # The current level: its inner nodes (boxes, primitive counts) and their primitives (ids,
    # boxes), grouped by node in node order. Inner nodes are numbered level by level.
    ids = np.arange(n)
    count = np.array([n])
    node_lo, node_hi = box_lo[:, None], box_hi[:, None]
    order = np.empty(n, np.int64)
    placed = 0                       # primitives already in leaves (a prefix of `order`)
    first_index = 0                  # index of the level's first inner node
    levels = []
    while count.size:
        m = count.size
        seg = np.repeat(np.arange(m), count)
        start = _exclusive_sum(count)
        goes_left, n_left, child_lo, child_hi = _sah_split(lo, hi, node_lo, node_hi, seg, start,
                                                           count, n_bins)

        # Children, interleaved (left, right): leaves get ranges of `order`, inner nodes ranges
        # of the next level's primitives and the next level's node indices.
        c_count = np.stack([n_left, count - n_left], axis=1).ravel()
        c_leaf = c_count <= max_leaf
        c_first = placed + _exclusive_sum(np.where(c_leaf, c_count, 0))
        c_start = _exclusive_sum(np.where(c_leaf, 0, c_count))
        c_index = first_index + m + _exclusive_sum(~c_leaf)
        refs = np.where(c_leaf, pack_leaf(c_first, c_count), c_index).astype(np.uint32)
        levels.append(_node_rows(refs.reshape(m, 2), child_lo, child_hi))

        # Each primitive's child, and its rank there (stable: left ones keep their order).
        gl = goes_left.astype(np.int64)
        before = np.cumsum(gl) - gl                    # left primitives before each one
        left_rank = before - before[start[seg]]
        rank = np.where(goes_left, left_rank, np.arange(seg.size) - start[seg] - left_rank)
        child = 2 * seg + 1 - gl
        to_leaf = c_leaf[child]
        order[c_first[child[to_leaf]] + rank[to_leaf]] = ids[to_leaf]
        stay = np.flatnonzero(~to_leaf)
        src = np.empty(stay.size, np.int64)
        src[c_start[child[stay]] + rank[stay]] = stay
        ids, lo, hi = ids[src], _take(lo, src), _take(hi, src)

        placed += int(to_leaf.sum())
        first_index += m
        count = c_count[~c_leaf]
        node_lo, node_hi = child_lo[:, ~c_leaf], child_hi[:, ~c_leaf]

    assert placed == n
    return BVH(np.concatenate(levels), order, len(levels), box_lo, box_hi)


def collapse(tree: BVH) -> BVH4:
    """The 4-wide tree of a binary one (see the module notes), built one level at a time."""
    refs2 = tree.nodes.view(np.uint32)[:, :2, 3]
    lo2, hi2 = tree.nodes[:, 0::2, :3], tree.nodes[:, 1::2, :3]       # (n_inner, 2, 3)
    level = np.zeros(1, np.int64)          # binary nodes that become the level's 4-wide nodes
    first_index = 0
    levels = []
    while level.size:
        m = level.size
        i = np.arange(m)
        ref = np.full((m, 4), EMPTY, np.uint32)
        lo = np.full((m, 4, 3), np.inf, np.float32)
        hi = np.full((m, 4, 3), -np.inf, np.float32)
        ref[:, :2], lo[:, :2], hi[:, :2] = refs2[level], lo2[level], hi2[level]
        for k in (2, 3):                   # open the largest inner child into slots j and k
            inner = ref < LEAF_BIT
            area = np.where(inner, _area(*np.moveaxis(np.stack([lo, hi]), -1, 1)), -1)
            j = np.argmax(area, axis=1)
            rows = np.flatnonzero(inner[i, j])
            j, b = j[rows], ref[rows, j[rows]]
            ref[rows, j], lo[rows, j], hi[rows, j] = refs2[b, 0], lo2[b, 0], hi2[b, 0]
            ref[rows, k], lo[rows, k], hi[rows, k] = refs2[b, 1], lo2[b, 1], hi2[b, 1]
        inner = ref < LEAF_BIT
        level = ref[inner].astype(np.int64)           # row-major: the next level's node order
        ref[inner] = first_index + m + np.arange(level.size)
        rows = np.empty((m, 7, 4), np.float32)
        rows[:, 0:3] = np.moveaxis(lo, 1, 2)
        rows[:, 3:6] = np.moveaxis(hi, 1, 2)
        rows.view(np.uint32)[:, 6] = ref
        levels.append(rows)
        first_index += m
    return BVH4(np.concatenate(levels), tree.order, len(levels), tree.lo, tree.hi)


def _sah_split(lo, hi, node_lo, node_hi, seg, start, count, n_bins):
    """Binned SAH split of each node; primitives (3, n) grouped by node (seg, start, count).

    Returns, per primitive, whether it goes to the left child, and per node the left
    child's primitive count and the children's boxes as (3, 2 m), interleaved (left, right).
    """
    m = count.size
    i = np.arange(m)
    extent = node_hi - node_lo
    axis = np.argmax(extent, axis=0)
    # Twice the centroid along the axis, in [2 lo, 2 hi] of the node box: bins of equal width.
    flat = axis[seg] * seg.size + np.arange(seg.size)
    c2 = lo.ravel()[flat] + hi.ravel()[flat]
    ext = extent[axis, i]
    scale = n_bins / (2 * np.where(ext > 0, ext, 1))
    b = np.minimum(((c2 - 2 * node_lo[axis, i][seg]) * scale[seg]).astype(np.int64), n_bins - 1)
    key = seg * n_bins + b
    bin_n = np.bincount(key, minlength=m * n_bins).reshape(m, n_bins)
    one_bin = bin_n.max(axis=1) == count
    if one_bin.any():                                  # no split between bins: split by rank
        p = np.flatnonzero(one_bin[seg])
        b[p] = (p - start[seg[p]]) * n_bins // count[seg[p]]
        key[p] = seg[p] * n_bins + b[p]
        bin_n = np.bincount(key, minlength=m * n_bins).reshape(m, n_bins)

    # Bin boxes; their prefix unions are left of a split, suffix unions right of it.
    bin_lo = np.full((3, m * n_bins), np.inf, np.float32)
    bin_hi = np.full((3, m * n_bins), -np.inf, np.float32)
    for j in range(3):
        np.minimum.at(bin_lo[j], key, lo[j])
        np.maximum.at(bin_hi[j], key, hi[j])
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
    near_best = sah <= sah.min(axis=1, keepdims=True) * (1 + 1e-6)
    split = np.argmin(np.where(near_best, np.abs(left_n - right_n), n_bins * count[:, None]),
                      axis=1)

    child_lo = np.stack([left_lo[:, i, split], right_lo[:, i, split]], axis=2).reshape(3, -1)
    child_hi = np.stack([left_hi[:, i, split], right_hi[:, i, split]], axis=2).reshape(3, -1)
    return b <= split[seg], left_n[i, split], child_lo, child_hi


def _node_rows(refs, child_lo, child_hi):
    """Rows of m inner nodes: children's boxes child_lo/hi (3, 2 m) and references (m, 2)."""
    m = refs.shape[0]
    rows = np.zeros((m, 4, 4), np.float32)
    rows[:, 0, :3], rows[:, 1, :3] = child_lo[:, 0::2].T, child_hi[:, 0::2].T
    rows[:, 2, :3], rows[:, 3, :3] = child_lo[:, 1::2].T, child_hi[:, 1::2].T
    rows.view(np.uint32)[:, 0:2, 3] = refs
    return rows


def _area(lo, hi):
    """Surface area of boxes given as (3, ...) arrays; 0 for empty boxes."""
    e = np.maximum(hi - lo, 0)
    return 2 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0])


def _exclusive_sum(x):
    return np.cumsum(x) - x


def _take(a, index):
    """Columns a[:, index] of a (3, n) array (row by row: much faster than 2-D fancy indexing)."""
    out = np.empty((3, index.size), a.dtype)
    for j in range(3):
        np.take(a[j], index, out=out[j])
    return out
