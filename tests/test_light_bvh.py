"""The light BVH's level-at-a-time build (pbr.emitters.light_bvh) against the node-by-node
recursion it replaced: the same splits, trails and node bounds, bit for bit, whatever the
batches of lights the levels are split in."""
import numpy as np
import pytest

import pbr  # noqa: F401  (before drjit: pbr chooses the libLLVM)
from pbr.emitters import light_bvh
from pbr.emitters.light_bounds import LightBounds
from pbr.emitters.light_bvh import BUCKETS, MAX_DEPTH, build_light_tree, measure_omega

FIELDS = ("lo", "hi", "w", "phi", "cos_o", "cos_e", "two_sided")


# ------------------------------------------------- reference: one node at a time (pbrt's order)
def _sides(a, op):
    return np.stack([op.accumulate(a, axis=1)[:, :-1], op.accumulate(a[:, ::-1], axis=1)[:, ::-1][:, 1:]])


def _ref_sah_split(lb: LightBounds):
    """The mask of the lights of one node that go to its first child, or None."""
    centroid = 0.5 * (lb.lo + lb.hi)
    cmin, extent = centroid.min(0), centroid.max(0) - centroid.min(0)
    if not (extent > 0).any():
        return None
    bucket = np.minimum((BUCKETS * (centroid - cmin) / np.where(extent > 0, extent, 1.0)).astype(int),
                        BUCKETS - 1)
    flat = (bucket + BUCKETS * np.arange(3)).ravel()
    n_bins = 3 * BUCKETS

    def binned(values):
        return np.bincount(flat, np.repeat(values, 3), minlength=n_bins).reshape(3, BUCKETS)
    counts = np.bincount(flat, minlength=n_bins).reshape(3, BUCKETS)
    wsum = np.stack([binned(lb.w[:, k]) for k in range(3)], axis=2)
    lo, hi = np.full((n_bins, 3), np.inf), np.full((n_bins, 3), -np.inf)
    np.minimum.at(lo, flat, np.repeat(lb.lo, 3, axis=0))
    np.maximum.at(hi, flat, np.repeat(lb.hi, 3, axis=0))
    diag = lb.hi.max(0) - lb.lo.min(0)
    kr = diag.max() / np.where(diag > 0, diag, diag.max() or 1.0)
    counts, phi, wsum, lo, hi = (_sides(a, op) for a, op in zip(
        (counts, binned(lb.phi), wsum, lo.reshape(3, BUCKETS, 3), hi.reshape(3, BUCKETS, 3)),
        (np.add, np.add, np.add, np.minimum, np.maximum)))
    norm = np.linalg.norm(wsum, axis=3, keepdims=True)
    axes = wsum / np.maximum(norm, 1e-30)
    angle = np.arccos(np.clip(np.einsum("nc,kdsc->nkds", lb.w, axes), -1, 1))
    angle += np.arccos(np.clip(lb.cos_o, -1, 1))[:, None, None, None]
    left = bucket[:, :, None] <= np.arange(BUCKETS - 1)
    theta = np.where(np.stack([left, ~left], axis=1), angle, -np.inf).max(0)
    cos_o = np.where((theta >= np.pi) | (norm[..., 0] < 1e-9), -1.0, np.cos(np.clip(theta, 0.0, np.pi)))
    d = np.maximum(hi - lo, 0)
    area = 2 * (d[..., 0] * d[..., 1] + d[..., 1] * d[..., 2] + d[..., 2] * d[..., 0])
    costs = phi * measure_omega(cos_o, lb.cos_e.min()) * kr[:, None] * area
    cost = np.where((counts > 0).all(0) & (extent[:, None] > 0), costs.sum(0), np.inf)
    dim, split = np.unravel_index(int(np.argmin(cost)), cost.shape)
    return bucket[:, dim] <= split if np.isfinite(cost[dim, split]) else None


def _ref_median_split(lb: LightBounds):
    centroid = 0.5 * (lb.lo + lb.hi)
    dim = int(np.argmax(centroid.max(0) - centroid.min(0)))
    mask = np.zeros(len(lb), bool)
    mask[np.argsort(centroid[:, dim], kind="stable")[: len(lb) // 2]] = True
    return mask


def _ref_union(b: LightBounds) -> LightBounds:
    axis = b.w.sum(0)
    length = np.linalg.norm(axis)
    if length < 1e-9:
        axis, cos_o = np.array([0.0, 0.0, 1.0]), -1.0
    else:
        axis = axis / length
        theta = float((np.arccos(np.clip(b.w @ axis, -1.0, 1.0)) + np.arccos(np.clip(b.cos_o, -1.0, 1.0))).max())
        cos_o = -1.0 if theta >= np.pi else float(np.cos(theta))
    return LightBounds(b.lo.min(0, keepdims=True), b.hi.max(0, keepdims=True), axis[None],
                       np.array([b.phi.sum()]), np.array([cos_o]), np.array([b.cos_e.min()]),
                       np.array([bool(b.two_sided.any())]))


def _concatenate(items):
    return LightBounds(*(np.concatenate([getattr(b, f) for b in items]) for f in FIELDS))


def reference_tree(lb: LightBounds):
    """(bounds, child, leaf, trail, depth) by recursion, node by node."""
    bounds, child, leaf, trail, depth = [], [], [], np.zeros(len(lb), np.uint32), [0]

    def build(lights, bits, d):
        node = len(bounds)
        depth[0] = max(depth[0], d)
        mine = lb.take(lights)
        if len(lights) == 1:
            bounds.append(mine)
            child.append(int(lights[0]))
            leaf.append(True)
            trail[lights[0]] = bits
            return mine
        first = np.array([True, False]) if len(lights) == 2 else (
            None if d + int(np.ceil(np.log2(len(lights)))) >= MAX_DEPTH else _ref_sah_split(mine))
        if first is None or first.all() or not first.any():
            first = _ref_median_split(mine)
        bounds.append(None)
        child.append(0)
        leaf.append(False)
        b0 = build(lights[first], bits, d + 1)
        child[node] = len(bounds)
        b1 = build(lights[~first], bits | (1 << d), d + 1)
        bounds[node] = _ref_union(_concatenate([b0, b1]))
        return bounds[node]
    build(np.arange(len(lb)), 0, 0)
    return _concatenate(bounds), np.array(child), np.array(leaf), trail, depth[0]


# ------------------------------------------------------------------------ light sets
def _random(rng, k, points=False):
    lo = rng.uniform(-3, 3, (k, 3))
    hi = lo if points else lo + rng.uniform(0, 0.3, (k, 3)) * (rng.random((k, 1)) < 0.9)
    return LightBounds.of(lo, hi, rng.normal(size=(k, 3)), rng.uniform(0.0, 5, k), rng.uniform(-1, 1, k),
                          np.cos(rng.uniform(0, np.pi / 2, k)), rng.random(k) < 0.3)


def _sets():
    rng = np.random.default_rng(3)
    out = {f"random {k}": _random(rng, k) for k in (1, 2, 3, 5, 17, 300)}
    out["points"] = _random(rng, 200, points=True)
    base = _random(rng, 120)
    out["one centroid"] = LightBounds.of(np.zeros((120, 3)), np.zeros((120, 3)), base.w, base.phi,
                                         base.cos_o, base.cos_e, base.two_sided)
    x = 2.0 ** -np.arange(120)                           # SAH splits off one light per level:
    p = np.stack([x, 0 * x, 0 * x], 1)                   # the depth limit's median splits
    out["deep"] = LightBounds.of(p, p, (0, 0, 1), 1.0, 1.0, 0.0)
    w = np.tile([[0, 0, 1.0], [0, 0, -1.0]], (100, 1))   # opposite normals: Σ w = 0 in nodes
    out["opposite normals"] = LightBounds.of(base.lo[:100].repeat(2, 0), base.hi[:100].repeat(2, 0), w,
                                             1.0, 1.0, 0.0)
    return out


SETS = _sets()


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.array_equal(a, b) and bool((np.signbit(a) == np.signbit(b)).all())


def _check_equal(tree, ref):
    bounds, child, leaf, trail, depth = ref
    assert np.array_equal(tree.leaf, leaf) and np.array_equal(tree.child, child)
    assert np.array_equal(tree.trail, trail) and tree.depth == depth
    for f in FIELDS:
        assert _same(getattr(tree.bounds, f), getattr(bounds, f)), f


@pytest.mark.parametrize("name", list(SETS))
def test_level_build_is_the_recursive_build(name):
    """Splits, node order, trails and every node's float64 bounds as the recursion's."""
    lb = SETS[name]
    tree = build_light_tree(lb)
    _check_equal(tree, reference_tree(lb))
    if name == "deep":
        assert tree.depth == MAX_DEPTH                   # the median splits were taken


def test_batches_do_not_change_the_tree(monkeypatch):
    """Lights split in batches of 7 (nodes cut across batches) give the same tree."""
    lb = SETS["random 300"]
    whole = build_light_tree(lb)
    monkeypatch.setattr(light_bvh, "BATCH_LIGHTS", 7)
    _check_equal(build_light_tree(lb), (whole.bounds, whole.child, whole.leaf, whole.trail, whole.depth))


def test_subtree_sizes():
    """Depth-first order: an interior node's second child follows its first child's 2k - 1
    nodes; each light is one leaf, reached by its trail."""
    tree = build_light_tree(SETS["random 300"])
    n = len(tree.child)
    assert n == 2 * 300 - 1 and tree.leaf.sum() == 300
    assert sorted(tree.child[tree.leaf]) == list(range(300))
    for light in (0, 17, 299):
        node, bits = 0, int(tree.trail[light])
        while not tree.leaf[node]:
            node, bits = (tree.child[node] if bits & 1 else node + 1), bits >> 1
        assert tree.child[node] == light
