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
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .light_bounds import LightBounds

BUCKETS = 12
MAX_DEPTH = 32


@dataclass
class LightTree:
    """Nodes (depth-first) and the trail of each light."""
    bounds: list = field(default_factory=list)   # LightBounds of one node each
    child: list = field(default_factory=list)    # second child (interior) or light (leaf)
    leaf: list = field(default_factory=list)
    trail: dict = field(default_factory=dict)    # light -> bit trail
    depth: int = 0                               # edges on the longest root-to-leaf path


def measure_omega(cos_o, cos_e):
    theta_o = np.arccos(np.clip(cos_o, -1, 1))
    theta_e = np.arccos(np.clip(cos_e, -1, 1))
    theta_w = np.minimum(theta_o + theta_e, np.pi)
    sin_o = np.sqrt(np.maximum(1 - np.square(cos_o), 0))
    return (2 * np.pi * (1 - cos_o)
            + np.pi / 2 * (2 * theta_w * sin_o - np.cos(theta_o - 2 * theta_w) - 2 * theta_o * sin_o + cos_o))


def _sides(a, op):
    """Per side and split i (0..10), op over the buckets <= i (side 0) or > i (side 1) of
    bucket axis 1: (2, 3, 11, ...)."""
    return np.stack([op.accumulate(a, axis=1)[:, :-1], op.accumulate(a[:, ::-1], axis=1)[:, ::-1][:, 1:]])


def _split_costs(lb: LightBounds, bucket, sums, cos_e, kr):
    """Light counts and costs of both sides of every split: (2 sides, 3 axes, 11 splits)."""
    counts, phi, wsum, lo, hi = (_sides(a, op) for a, op in zip(
        sums, (np.add, np.add, np.add, np.minimum, np.maximum)))
    norm = np.linalg.norm(wsum, axis=3, keepdims=True)
    axes = wsum / np.maximum(norm, 1e-30)
    # cone about each side's axis: max over its lights of angle(axis, w) + θ_o
    angle = np.arccos(np.clip(np.einsum("nc,kdsc->nkds", lb.w, axes), -1, 1))
    angle += np.arccos(np.clip(lb.cos_o, -1, 1))[:, None, None, None]
    left = bucket[:, :, None] <= np.arange(BUCKETS - 1)                    # lights × 3 × 11
    theta = np.where(np.stack([left, ~left], axis=1), angle, -np.inf).max(0)
    cos_o = np.where((theta >= np.pi) | (norm[..., 0] < 1e-9), -1.0, np.cos(np.clip(theta, 0.0, np.pi)))
    d = np.maximum(hi - lo, 0)
    area = 2 * (d[..., 0] * d[..., 1] + d[..., 1] * d[..., 2] + d[..., 2] * d[..., 0])
    return counts, phi * measure_omega(cos_o, cos_e) * kr[:, None] * area


def sah_split(lb: LightBounds):
    """-> boolean mask of the lights that go to the first child, or None (no useful split).
    Buckets of all three axes at once; a side's θ_e is the node's (a cost estimate only)."""
    centroid = 0.5 * (lb.lo + lb.hi)
    cmin, extent = centroid.min(0), centroid.max(0) - centroid.min(0)
    if not (extent > 0).any():
        return None
    bucket = np.minimum((BUCKETS * (centroid - cmin) / np.where(extent > 0, extent, 1.0)).astype(int),
                        BUCKETS - 1)                                        # lights × 3
    flat = (bucket + BUCKETS * np.arange(3)).ravel()
    n_bins = 3 * BUCKETS

    def binned(values):
        return np.bincount(flat, np.repeat(values, 3), minlength=n_bins).reshape(3, BUCKETS)
    counts = np.bincount(flat, minlength=n_bins).reshape(3, BUCKETS)
    wsum = np.stack([binned(lb.w[:, k]) for k in range(3)], axis=2)
    lo = np.full((n_bins, 3), np.inf)
    hi = np.full((n_bins, 3), -np.inf)
    np.minimum.at(lo, flat, np.repeat(lb.lo, 3, axis=0))
    np.maximum.at(hi, flat, np.repeat(lb.hi, 3, axis=0))
    sums = (counts, binned(lb.phi), wsum, lo.reshape(3, BUCKETS, 3), hi.reshape(3, BUCKETS, 3))
    diag = lb.hi.max(0) - lb.lo.min(0)
    kr = diag.max() / np.where(diag > 0, diag, diag.max() or 1.0)
    cos_e = lb.cos_e.min()
    counts, costs = _split_costs(lb, bucket, sums, cos_e, kr)
    cost = np.where((counts > 0).all(0) & (extent[:, None] > 0), costs.sum(0), np.inf)
    dim, split = np.unravel_index(int(np.argmin(cost)), cost.shape)
    if not np.isfinite(cost[dim, split]):
        return None
    return bucket[:, dim] <= split


def median_split(lb: LightBounds):
    centroid = 0.5 * (lb.lo + lb.hi)
    dim = int(np.argmax(centroid.max(0) - centroid.min(0)))
    order = np.argsort(centroid[:, dim], kind="stable")
    mask = np.zeros(len(lb), bool)
    mask[order[: len(lb) // 2]] = True
    return mask


def build_light_tree(lb: LightBounds) -> LightTree:
    """The tree over the k lights of lb (k >= 1); lights are named by their index in lb."""
    tree = LightTree()
    _build(tree, lb, np.arange(len(lb)), 0, 0)
    return tree


def _build(tree: LightTree, lb: LightBounds, lights, trail: int, depth: int) -> LightBounds:
    node = len(tree.bounds)
    tree.depth = max(tree.depth, depth)
    mine = lb.take(lights)
    if len(lights) == 1:
        tree.bounds.append(mine)
        tree.child.append(int(lights[0]))
        tree.leaf.append(True)
        tree.trail[int(lights[0])] = trail
        return mine
    balanced = depth + int(np.ceil(np.log2(len(lights)))) >= MAX_DEPTH
    if len(lights) == 2:
        first = np.array([True, False])
    else:
        first = None if balanced else sah_split(mine)
    if first is None or first.all() or not first.any():
        first = median_split(mine)
    tree.bounds.append(None)
    tree.child.append(0)
    tree.leaf.append(False)
    b0 = _build(tree, lb, lights[first], trail, depth + 1)
    tree.child[node] = len(tree.bounds)
    b1 = _build(tree, lb, lights[~first], trail | (1 << depth), depth + 1)
    both = LightBounds.concatenate([b0, b1]).union()
    tree.bounds[node] = both
    return both
