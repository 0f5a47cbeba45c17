"""Building the light BVH (Conty Estevez and Kulla 2018, as pbrt-v4's BVHLightSampler::buildBVH).

Binary tree over light bounds, nodes in depth-first order: an interior node's first child
follows it, its second child's index is stored; a leaf stores its light. Splits minimise
pbrt's modified SAH over 12 buckets per axis,

    cost(b) = Φ_b · M_Ω(θ_o, θ_e) · K_r · area(box_b),
    M_Ω = 2π(1 − cos θ_o) + π/2 (2θ_w sin θ_o − cos(θ_o − 2θ_w) − 2θ_o sin θ_o + cos θ_o),
    θ_w = min(θ_o + θ_e, π),  K_r = max_k diag_k / diag_axis,

and each light's bit trail (bit d set: second child at depth d) leads from the root to its
leaf, so that its pmf is one walk down the tree. Trails are 32 bits: where the SAH would
go deeper, the remaining lights are split at the median, which bounds the depth. Nodes keep
their bounds in float64 here; the sampler packs them into float32 rows (light_bounds.pack;
pbrt's CompactLightBounds quantises them to save memory).

The tree is built one level at a time: the lights of each node are a contiguous segment of
a permutation (in increasing light order within it), and the nodes of a level are split
together by segmented reductions (``reduceat``, ``bincount`` over node-offset buckets), with
the same floating-point operations, in the same order, as splitting each node alone. A
subtree of k lights has 2k − 1 nodes, so a node's second child is its index + 2·k_first.
The interior nodes' bounds are then the unions of their children's, deepest level first.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .light_bounds import LightBounds, bounding_cones

BUCKETS = 12
MAX_DEPTH = 32
#: Lights per batch: a level's nodes are split together in batches of about this many lights,
#: and the lights' cone angles are formed this many at a time (~200 float64 per light).
BATCH_LIGHTS = 1 << 13


@dataclass
class LightTree:
    """Nodes (depth-first) and the trail of each light."""
    bounds: LightBounds   # of every node
    child: np.ndarray     # int64 per node: second child (interior) or light (leaf)
    leaf: np.ndarray      # bool per node
    trail: np.ndarray     # uint32 per light: its bit trail
    depth: int            # edges on the longest root-to-leaf path


@dataclass
class Level:
    """The nodes of one depth: their segments of the permutation, indices and trails."""
    start: np.ndarray     # int64: first position in the permutation
    count: np.ndarray     # int64: lights
    index: np.ndarray     # int64: node index (depth-first)
    trail: np.ndarray     # int64: bits of the path from the root


@dataclass
class Segments:
    """A batch of nodes' lights, concatenated: light index, node (0..n-1) and position in
    the permutation of each, and each node's first position in the batch."""
    lights: np.ndarray
    node: np.ndarray
    pos: np.ndarray
    first: np.ndarray

    @staticmethod
    def of(perm, start, count) -> "Segments":
        first = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64)
        node = np.repeat(np.arange(len(count)), count)
        pos = np.arange(len(node)) - first[node] + start[node]
        return Segments(perm[pos], node, pos, first)

    def reduce(self, op, values):
        return op.reduceat(values, self.first, axis=0)


def measure_omega(cos_o, cos_e):
    theta_o = np.arccos(np.clip(cos_o, -1, 1))
    theta_e = np.arccos(np.clip(cos_e, -1, 1))
    theta_w = np.minimum(theta_o + theta_e, np.pi)
    sin_o = np.sqrt(np.maximum(1 - np.square(cos_o), 0))
    return (2 * np.pi * (1 - cos_o)
            + np.pi / 2 * (2 * theta_w * sin_o - np.cos(theta_o - 2 * theta_w) - 2 * theta_o * sin_o + cos_o))


def _sides(a, op):
    """Per node, side and split i (0..10), op over the buckets <= i (side 0) or > i (side 1)
    of bucket axis 2: (n, 2, 3, 11, ...)."""
    return np.stack([op.accumulate(a, axis=2)[:, :, :-1],
                     op.accumulate(a[:, :, ::-1], axis=2)[:, :, ::-1][:, :, 1:]], axis=1)


@dataclass
class Buckets:
    """Per node, axis and bucket: light count, power, Σ w and box of the lights binned there."""
    counts: np.ndarray    # (n, 3, 12)
    phi: np.ndarray       # (n, 3, 12)
    wsum: np.ndarray      # (n, 3, 12, 3)
    lo: np.ndarray        # (n, 3, 12, 3)
    hi: np.ndarray

    @staticmethod
    def of(lb: LightBounds, seg: Segments, bucket, n: int) -> "Buckets":
        flat = (bucket + BUCKETS * np.arange(3) + 3 * BUCKETS * seg.node[:, None]).ravel()
        n_bins = 3 * BUCKETS * n

        def binned(values):
            return np.bincount(flat, np.repeat(values, 3), minlength=n_bins).reshape(n, 3, BUCKETS)
        # boxes: min / max over each bucket's lights (exact, so in any order: sorted by bucket)
        order = np.argsort(flat, kind="stable")
        runs = np.flatnonzero(np.diff(flat[order], prepend=-1))
        used = flat[order[runs]]
        lo = np.full((n_bins, 3), np.inf)
        hi = np.full((n_bins, 3), -np.inf)
        lo[used] = np.minimum.reduceat(lb.lo[seg.lights[order // 3]], runs, axis=0)
        hi[used] = np.maximum.reduceat(lb.hi[seg.lights[order // 3]], runs, axis=0)
        w = lb.w[seg.lights]
        return Buckets(np.bincount(flat, minlength=n_bins).reshape(n, 3, BUCKETS),
                       binned(lb.phi[seg.lights]), np.stack([binned(w[:, k]) for k in range(3)], axis=3),
                       lo.reshape(n, 3, BUCKETS, 3), hi.reshape(n, 3, BUCKETS, 3))


def _cone_angles(lb: LightBounds, seg: Segments, left, axes):
    """Per node, side, axis and split (n, 2, 3, 11): the half-angle of the cone about the
    side's axis holding its lights' cones, max over them of angle(axis, w) + θ_o. In
    batches of lights (a max is exact in any grouping), each light against its side's axes."""
    theta = np.full(axes.size // 3, -np.inf)
    rows = axes.reshape(-1, 3)
    cell = np.arange(3 * (BUCKETS - 1)).reshape(3, BUCKETS - 1)                # (axis, split)
    for a in range(0, len(seg.node), BATCH_LIGHTS):
        at = slice(a, a + BATCH_LIGHTS)
        # the (node, side, axis, split) of each light's 33 cones: its row in axes and theta
        side = (2 * seg.node[at, None, None] + ~left[at]) * cell.size + cell
        angle = np.arccos(np.clip(np.einsum("nc,ndsc->nds", lb.w[seg.lights[at]], rows[side]), -1, 1))
        angle += np.arccos(np.clip(lb.cos_o[seg.lights[at]], -1, 1))[:, None, None]
        np.maximum.at(theta, side.ravel(), angle.ravel())
    return theta.reshape(axes.shape[:-1])


def _split_costs(lb: LightBounds, seg: Segments, bucket, b: Buckets, cos_e, kr):
    """Light counts and costs of both sides of every split: (n, 2 sides, 3 axes, 11 splits)."""
    counts, phi, wsum, lo, hi = (_sides(a, op) for a, op in zip(
        (b.counts, b.phi, b.wsum, b.lo, b.hi), (np.add, np.add, np.add, np.minimum, np.maximum)))
    x, y, z = wsum[..., 0], wsum[..., 1], wsum[..., 2]
    norm = np.sqrt(x * x + y * y + z * z)[..., None]      # np.linalg.norm's sum, in its order
    axes = wsum / np.maximum(norm, 1e-30)
    left = bucket[:, :, None] <= np.arange(BUCKETS - 1)                    # lights × 3 × 11
    theta = _cone_angles(lb, seg, left, axes)
    cos_o = np.where((theta >= np.pi) | (norm[..., 0] < 1e-9), -1.0, np.cos(np.clip(theta, 0.0, np.pi)))
    d = np.maximum(hi - lo, 0)
    area = 2 * (d[..., 0] * d[..., 1] + d[..., 1] * d[..., 2] + d[..., 2] * d[..., 0])
    omega = measure_omega(cos_o, cos_e[:, None, None, None])
    return counts, phi * omega * kr[:, None, :, None] * area


def sah_splits(lb: LightBounds, centroid, seg: Segments):
    """-> (per light of seg, whether it goes to its node's first child; per node, whether
    it has a useful split). Buckets of all three axes at once; a side's θ_e is the node's
    (a cost estimate only)."""
    n = len(seg.first)
    c = centroid[seg.lights]
    cmin = seg.reduce(np.minimum, c)
    extent = seg.reduce(np.maximum, c) - cmin
    bucket = np.minimum((BUCKETS * (c - cmin[seg.node]) / np.where(extent > 0, extent, 1.0)[seg.node])
                        .astype(int), BUCKETS - 1)                          # lights × 3
    b = Buckets.of(lb, seg, bucket, n)
    diag = seg.reduce(np.maximum, lb.hi[seg.lights]) - seg.reduce(np.minimum, lb.lo[seg.lights])
    dmax = diag.max(1, keepdims=True)
    kr = dmax / np.where(diag > 0, diag, np.where(dmax == 0, 1.0, dmax))
    cos_e = seg.reduce(np.minimum, lb.cos_e[seg.lights])
    counts, costs = _split_costs(lb, seg, bucket, b, cos_e, kr)
    cost = np.where((counts > 0).all(1) & (extent[:, :, None] > 0), costs.sum(1), np.inf)
    best = cost.reshape(n, -1).argmin(1)
    dim, split = np.unravel_index(best, cost.shape[1:])
    ok = (extent > 0).any(1) & np.isfinite(cost.reshape(n, -1)[np.arange(n), best])
    return bucket[np.arange(len(seg.node)), dim[seg.node]] <= split[seg.node], ok


def median_splits(centroid, seg: Segments):
    """Per light of seg, whether it is in the first half of its node along the node's
    longest centroid axis (ties in light order)."""
    c = centroid[seg.lights]
    dim = np.argmax(seg.reduce(np.maximum, c) - seg.reduce(np.minimum, c), axis=1)
    order = np.lexsort((c[np.arange(len(c)), dim[seg.node]], seg.node))
    rank = np.empty(len(order), np.int64)
    rank[order] = np.arange(len(order))
    count = np.diff(np.append(seg.first, len(c)))
    return rank - seg.first[seg.node] < (count // 2)[seg.node]


def _first_child_mask(lb: LightBounds, centroid, perm, lv: Level, depth: int):
    """Per light of the level's segments (in order), whether it goes to the first child."""
    seg = Segments.of(perm, lv.start, lv.count)
    first = np.zeros(len(seg.node), bool)
    first[seg.first[lv.count == 2]] = True
    balanced = depth + np.ceil(np.log2(lv.count)).astype(np.int64) >= MAX_DEPTH
    median = balanced & (lv.count > 2)
    sah = np.flatnonzero(~balanced & (lv.count > 2))
    for part in np.array_split(sah, max(1, int(lv.count[sah].sum()) // BATCH_LIGHTS)):
        if not len(part):
            continue
        sub = Segments.of(perm, lv.start[part], lv.count[part])
        mask, ok = sah_splits(lb, centroid, sub)
        n_first = np.bincount(sub.node, mask, minlength=len(part))
        ok &= (n_first > 0) & (n_first < lv.count[part])
        median[part[~ok]] = True
        put = ok[sub.node]
        in_level = seg.first[part][sub.node] + np.arange(len(sub.node)) - sub.first[sub.node]
        first[in_level[put]] = mask[put]
    if median.any():
        sub = Segments.of(perm, lv.start[median], lv.count[median])
        at = np.flatnonzero(median[seg.node])
        first[at] = median_splits(centroid, sub)
    return seg, first


def build_light_tree(lb: LightBounds) -> LightTree:
    """The tree over the k lights of lb (k >= 1); lights are named by their index in lb."""
    k = len(lb)
    centroid = 0.5 * (lb.lo + lb.hi)
    child, leaf = np.zeros(2 * k - 1, np.int64), np.zeros(2 * k - 1, bool)
    trail = np.zeros(k, np.int64)
    perm = np.arange(k)
    lv = Level(*(np.zeros(1, np.int64) for _ in range(4)))
    lv.count[0] = k
    interior, depth = [], 0        # interior nodes per level, for the bounds
    while True:
        ends = lv.count == 1
        lights = perm[lv.start[ends]]
        leaf[lv.index[ends]], child[lv.index[ends]], trail[lights] = True, lights, lv.trail[ends]
        if ends.all():
            break
        lv = Level(lv.start[~ends], lv.count[~ends], lv.index[~ends], lv.trail[~ends])
        seg, first = _first_child_mask(lb, centroid, perm, lv, depth)
        # stable partition of each segment: its first child's lights, then the second's
        order = np.argsort(2 * seg.node + ~first, kind="stable")
        perm[seg.pos] = seg.lights[order]
        n_first = np.bincount(seg.node, first, minlength=len(lv.count)).astype(np.int64)
        child[lv.index] = lv.index + 2 * n_first
        interior.append(lv.index)
        lv = Level(np.concatenate([lv.start, lv.start + n_first]),
                   np.concatenate([n_first, lv.count - n_first]),
                   np.concatenate([lv.index + 1, lv.index + 2 * n_first]),
                   np.concatenate([lv.trail, lv.trail | (1 << depth)]))
        depth += 1
    bounds = _node_bounds(lb, child, leaf, interior)
    return LightTree(bounds, child, leaf, trail.astype(np.uint32), depth)


def _node_bounds(lb: LightBounds, child, leaf, interior) -> LightBounds:
    """Every node's bounds: a leaf's light's, an interior node's the union of its children's
    (pbrt's Union), from the deepest level up."""
    n = len(child)
    nodes = LightBounds(np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n), np.zeros(n),
                        np.zeros(n), np.zeros(n, bool))
    at = np.flatnonzero(leaf)
    nodes.put(at, lb.take(child[at]))
    for idx in reversed(interior):
        c0, c1 = nodes.take(idx + 1), nodes.take(child[idx])
        w, cos_o = bounding_cones(np.stack([c0.w, c1.w], axis=1), np.stack([c0.cos_o, c1.cos_o], axis=1))
        nodes.put(idx, LightBounds(np.minimum(c0.lo, c1.lo), np.maximum(c0.hi, c1.hi), w, c0.phi + c1.phi,
                                   cos_o, np.minimum(c0.cos_e, c1.cos_e), c0.two_sided | c1.two_sided))
    return nodes
