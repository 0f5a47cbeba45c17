"""Many-light sampling (pbr.emitters.light_sampler): the uniform, power and light-BVH
choices of an emitter, their pmfs, the BVH's conservative importance, and unbiased renders."""
import math
import sys
from pathlib import Path

import drjit as dr
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.chi2 import ChiSquareTest, SphericalDomain, chi2_sf, chi2_statistic
from pbr.emitters.light_bounds import LightBounds, PackedBounds, Shading, importance, pack
from pbr.emitters.light_bvh import build_light_tree
from pbr.emitters.light_sampler import BVHLightSampler, PowerLightSampler, UniformLightSampler, make_light_sampler
from pbr.errors import SceneError
from pbr.integrators.base import hit_direction_sample
from pbr.interaction import Interaction
from pbr.io import MeshData, write_ply
from pbr.ray import Ray
from pbr.reference import REFERENCE_SCENES
from pbr.core.transform import Transform

sys.path.insert(0, str(Path(__file__).parent))
from test_reference_scenes import check, render_with_variance, spp_for  # noqa: E402

SAMPLERS = ("uniform", "power", "bvh")


def arr(x):
    return np.asarray(x)


def random_triangles(rng, count, size, centres, normals=False):
    """count triangles of edge ~size about the given centres, random orientations; with
    normals: vertex normals tilted up to 40° from the face normal."""
    corners = centres[:, None, :] + size * rng.normal(size=(count, 3, 3))
    positions = corners.reshape(-1, 3).astype(np.float32)
    faces = np.arange(3 * count, dtype=np.uint32).reshape(-1, 3)
    vn = None
    if normals:
        fn = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        fn /= np.linalg.norm(fn, axis=1, keepdims=True)
        vn = np.repeat(fn, 3, axis=0) + 0.6 * rng.uniform(-1, 1, (3 * count, 3))
        vn = (vn / np.linalg.norm(vn, axis=1, keepdims=True)).astype(np.float32)
    return MeshData(positions, faces, vn, None, "triangles")


@pytest.fixture(scope="module")
def mesh_files(tmp_path_factory):
    """Two meshes of scattered triangles: flat (60) and with vertex normals (40)."""
    rng = np.random.default_rng(5)
    folder = tmp_path_factory.mktemp("lights")
    flat = folder / "flat.ply"
    smooth = folder / "smooth.ply"
    write_ply(flat, random_triangles(rng, 60, 0.15, rng.uniform(-2, 2, (60, 3))))
    write_ply(smooth, random_triangles(rng, 40, 0.15, rng.uniform(-2, 2, (40, 3)), normals=True))
    return flat, smooth


def many_lights(mesh_files, sampler="bvh", environment=True, extra=None):
    """Triangles of two meshes, spheres, points, spots, a light of sampling_weight 0 and an
    environment: every kind of light the samplers tell apart."""
    flat, smooth = mesh_files
    d = {"type": "scene", "integrator": {"type": "path", "emitter_sampler": sampler},
         "flat": {"type": "ply", "filename": str(flat),
                  "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [1.0, 2.0, 3.0]}}},
         "smooth": {"type": "ply", "filename": str(smooth),
                    "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [4.0, 1.0, 1.0]}}},
         "unsampled": {"type": "sphere", "center": [0, 2.5, 0], "radius": 0.2,
                       "emitter": {"type": "area", "radiance": 5.0, "sampling_weight": 0.0}}}
    for i, c in enumerate([[1.5, 0.5, -1], [-1, -1.5, 0.5], [0.3, 1.2, 1.8]]):
        d[f"sphere{i}"] = {"type": "sphere", "center": c, "radius": 0.1 + 0.05 * i,
                           "emitter": {"type": "area", "radiance": 2.0 + i}}
        d[f"point{i}"] = {"type": "point", "position": [-c[0], c[2], c[1]], "intensity": 0.5 + i}
    for i, (o, t) in enumerate([([0, 3, 0], [0, 0, 0]), ([2, 0, 2], [0, -1, 0])]):
        d[f"spot{i}"] = {"type": "spot", "cutoff_angle": 20.0 + 10 * i, "intensity": 3.0,
                         "to_world": Transform.lookat(o, t, [0, 0, 1] if i == 0 else [0, 1, 0])}
    if environment:
        d["env"] = {"type": "constant", "radiance": 0.1}
    d.update(extra or {})
    return pbr.load_dict(d)


def shading_points(rng, n, medium_fraction=0.25):
    """Random points in [-3, 3]³ with random unit normals; some with n = 0 (in a medium)."""
    p = rng.uniform(-3, 3, (n, 3))
    nrm = rng.normal(size=(n, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    nrm[rng.random(n) < medium_fraction] = 0.0
    return p, nrm


def interaction(p, n):
    return Interaction(jt.Array3f(*(jt.Float(p[:, k].astype(np.float32)) for k in range(3))),
                       jt.Array3f(*(jt.Float(n[:, k].astype(np.float32)) for k in range(3))))


def all_lights(scene):
    """(emitter, primitive) of every light the scene's sampler tells apart."""
    s = scene.light_sampler
    if isinstance(s, UniformLightSampler):
        count = len(scene.emitters)
        return np.arange(count, dtype=np.uint32), np.full(count, 0xFFFFFFFF, np.uint32)
    return arr(s.table.emitter).astype(np.uint32), arr(s.table.prim).astype(np.uint32)


def pmf_table(scene, p, n):
    """pmf[point, light] by sampler.pmf."""
    emitter, prim = all_lights(scene)
    k, m = len(p), len(emitter)
    it = interaction(np.repeat(p, m, axis=0), np.repeat(n, m, axis=0))
    pmf = scene.light_sampler.pmf(it, jt.UInt32(np.tile(emitter, k)), jt.UInt32(np.tile(prim, k)), True)
    return arr(pmf).reshape(k, m).astype(np.float64)


# ------------------------------------------------------------------------------ choice
def test_choice_by_parameter_and_default(mesh_files):
    kinds = {"uniform": UniformLightSampler, "power": PowerLightSampler, "bvh": BVHLightSampler}
    for name, kind in kinds.items():
        assert type(many_lights(mesh_files, name).light_sampler) is kind
    assert type(many_lights(mesh_files, "auto").light_sampler) is BVHLightSampler    # 14 emitters > 8
    cbox = pbr.load_file(str(REFERENCE_SCENES / "cbox" / "scene.xml"))
    assert type(cbox.light_sampler) is UniformLightSampler                           # 1 emitter
    with pytest.raises(SceneError, match="emitter_sampler.*'bvh'"):
        many_lights(mesh_files, "bhv")


def test_set_emitter_sampler_after_loading(mesh_files):
    """Scene.set_emitter_sampler: the sampler a scene file would have chosen, the same image;
    a name not among the choices is refused and changes nothing."""
    scene = many_lights(mesh_files, "auto")
    scene.set_emitter_sampler("uniform")
    assert type(scene.light_sampler) is UniformLightSampler
    assert scene.integrator.emitter_sampler == "uniform"
    same = many_lights(mesh_files, "uniform")
    cam = {"type": "perspective", "fov": 60, "to_world": Transform.lookat([0, 0.5, 5], [0, 0, 0], [0, 1, 0]),
           "film": {"type": "hdrfilm", "width": 24, "height": 16}}
    for s in (scene, same):
        s.sensors = [pbr.load_dict(cam)]
    a, b = (np.asarray(pbr.render(s, spp=4, seed=2, progress=False)) for s in (scene, same))
    assert np.array_equal(a, b) and a.max() > 0
    with pytest.raises(ValueError, match="emitter_sampler 'bhv'"):
        scene.set_emitter_sampler("bhv")
    assert type(scene.light_sampler) is UniformLightSampler


def test_the_light_bvh_is_built_at_first_use_not_at_load(mesh_files, monkeypatch):
    """Loading makes no emitter sampler (a light BVH over 10 000 triangles takes 0.2 s that a
    render with another choice never needs); the first render makes the scene's choice once,
    before its passes are traced."""
    from pbr.emitters import light_sampler as module
    made = []
    original = module.BVHLightSampler.__init__

    def counted(self, *args, **kwargs):
        made.append(1)
        original(self, *args, **kwargs)

    monkeypatch.setattr(module.BVHLightSampler, "__init__", counted)
    scene = many_lights(mesh_files, "auto")
    assert scene._light_sampler is None and not made
    scene.sensors = [pbr.load_dict({"type": "perspective", "film": {"type": "hdrfilm", "width": 8, "height": 8}})]
    pbr.render(scene, spp=2, progress=False)
    pbr.render(scene, spp=2, progress=False)
    assert type(scene.light_sampler) is BVHLightSampler and len(made) == 1
    scene.set_emitter_sampler("uniform")
    pbr.render(scene, spp=2, progress=False)
    assert type(scene.light_sampler) is UniformLightSampler and len(made) == 1


# ---------------------------------------------------------------------------------- pmf
@pytest.mark.parametrize("sampler", SAMPLERS)
def test_pmf_sums_to_one(mesh_files, sampler):
    """Σ_lights pmf(it, light) = 1 at random shading points for the uniform and power
    choices. The light BVH, as pbrt's, gives up at a node whose children both have
    importance 0 (no light below it can contribute, though the node's looser bounds could):
    there Σ pmf = 1 − P(no light), which test_sample_frequencies_match_pmf counts. The light
    of sampling_weight 0 has pmf 0."""
    scene = many_lights(mesh_files, sampler)
    p, n = shading_points(np.random.default_rng(1), 200)
    pmf = pmf_table(scene, p, n)
    assert np.all(pmf >= 0)
    if sampler == "bvh":
        assert np.all(pmf.sum(1) <= 1 + 2e-5) and np.median(pmf.sum(1)) > 0.99
    else:
        np.testing.assert_allclose(pmf.sum(1), 1.0, atol=2e-5)
    unsampled = [e.index for e in scene.emitters if e.sampling_weight == 0][0]
    emitter, _ = all_lights(scene)
    assert np.all(pmf[:, emitter == unsampled] == 0)


@pytest.mark.slow
@pytest.mark.parametrize("sampler", SAMPLERS)
def test_sample_frequencies_match_pmf(mesh_files, sampler):
    """Pearson's χ² of the chosen lights (300 000 choices at each of 4 points) against pmf,
    with a cell for "no light" (the BVH's failures) expected 1 − Σ pmf of the time."""
    scene = many_lights(mesh_files, sampler)
    p, n = shading_points(np.random.default_rng(2), 4, medium_fraction=0.0)
    n[3] = 0.0
    pmf = pmf_table(scene, p, n)
    emitter, prim = all_lights(scene)
    m, count = len(emitter), 300_000
    light_id = {(int(e), int(q)): i for i, (e, q) in enumerate(zip(emitter, prim))}
    it = interaction(np.repeat(p, count, axis=0), np.repeat(n, count, axis=0))
    u = dr.rng(3).random(jt.Float, 4 * count)
    e, q, u_re, chosen_pmf = scene.light_sampler.sample(it, u, True)
    e, q, chosen_pmf = arr(e), arr(q), arr(chosen_pmf)
    assert np.all((arr(u_re) >= 0) & (arr(u_re) < 1))
    ids = np.array([light_id[(int(a), int(b))] for a, b in zip(e, q)])
    ids = np.where(chosen_pmf > 0, ids, m).reshape(4, count)          # m: no light
    chosen_pmf = chosen_pmf.reshape(4, count)
    for k in range(4):
        # the pmf the sampler reports for its choice is pmf(it, choice)
        ok = ids[k] < m
        np.testing.assert_allclose(chosen_pmf[k, ok], pmf[k, ids[k, ok]], rtol=1e-5)
        observed = np.bincount(ids[k], minlength=m + 1).astype(np.float64)
        expected = count * np.append(pmf[k], max(1.0 - pmf[k].sum(), 0.0))
        assert np.all(observed[:m][pmf[k] == 0] == 0)
        stat, dof, _ = chi2_statistic(observed, expected, 5.0)
        p_value = chi2_sf(stat, dof)
        assert p_value > 1e-3 / (4 * len(SAMPLERS)), f"point {k}: χ² = {stat:.1f}, dof {dof}, p {p_value:.2g}"


@pytest.mark.slow
@pytest.mark.parametrize("sampler", SAMPLERS)
def test_choices_on_a_grid_of_u_are_the_pmf(mesh_files, sampler):
    """An exact histogram: u on the grid (k + ½)/2²¹ chooses light i a fraction pmf_i of the
    time, to within the grid's resolution (a cell's two edges, re-scaled at every level of
    the BVH, each off by < 1/2²¹) and float32 rounding, at 2 points."""
    scene = many_lights(mesh_files, sampler)
    p, n = shading_points(np.random.default_rng(9), 2, medium_fraction=0.0)
    pmf = pmf_table(scene, p, n)
    emitter, prim = all_lights(scene)
    m, count = len(emitter), 1 << 21
    light_id = np.full((len(scene.emitters), int(prim[prim != 0xFFFFFFFF].max(initial=0)) + 2), -1)
    light_id[emitter, np.where(prim == 0xFFFFFFFF, light_id.shape[1] - 1, prim)] = np.arange(m)
    u = np.tile((np.arange(count) + 0.5) / count, 2).astype(np.float32)
    it = interaction(np.repeat(p, count, axis=0), np.repeat(n, count, axis=0))
    e, q, _, chosen = scene.light_sampler.sample(it, jt.Float(u), True)
    e, q = arr(e), arr(q)
    ids = light_id[e, np.where(q == 0xFFFFFFFF, light_id.shape[1] - 1, q)]
    ids = np.where(arr(chosen) > 0, ids, m).reshape(2, count)
    depth = getattr(scene.light_sampler, "depth", 1) + 2
    for k in range(2):
        freq = np.bincount(ids[k], minlength=m + 1)[:m] / count
        assert np.all(np.abs(freq - pmf[k]) <= 2 * depth / count + 1e-5 * pmf[k]), \
            np.abs(freq - pmf[k]).max() * count


def test_pmf_is_not_uniform(mesh_files):
    """Power of the tests above: the BVH's pmf varies with the shading point and the power
    sampler's does not, and both differ from the uniform choice."""
    p, n = shading_points(np.random.default_rng(4), 50)
    bvh = pmf_table(many_lights(mesh_files, "bvh"), p, n)
    power = pmf_table(many_lights(mesh_files, "power"), p, n)
    assert np.ptp(bvh, axis=0).max() > 0.05
    np.testing.assert_allclose(np.ptp(power, axis=0), 0.0, atol=1e-9)
    assert np.abs(power[0] - 1.0 / power.shape[1]).max() > 1e-3


# -------------------------------------------------------------------- BVH importance
def contributes(scene, p, emitter, prim, rng, samples=64):
    """Whether the light (emitter, primitive) emits towards p from any of `samples` points on
    it (by its own sampling), or reaches p at all for a point or spot light."""
    light = scene.emitters[emitter]
    it = interaction(np.repeat(p[None], samples, 0), np.zeros((samples, 3)))
    u = jt.Array2f(*(jt.Float(rng.random(samples).astype(np.float32)) for _ in range(2)))
    ds, w = light.sample_direction_prim(it, u, jt.UInt32(np.full(samples, prim, np.uint32)), True)
    return bool(np.any(arr(w) > 0))


@pytest.mark.parametrize("with_normals", [False, True])
def test_bvh_importance_is_conservative(mesh_files, with_normals):
    """pmf 0 (some node on the way has importance 0) only where the light cannot contribute:
    at 40 points, every light with a sample reaching the point has pmf > 0. Back-facing
    triangles, spots aimed away and points inside bounds are all among the cases."""
    scene = many_lights(mesh_files, "bvh", environment=False)
    rng = np.random.default_rng(6 + with_normals)
    p, n = shading_points(rng, 40)
    pmf = pmf_table(scene, p, n)
    emitter, prim = all_lights(scene)
    mesh = [e.index for e in scene.emitters if getattr(e, "shape", None) is not None
            and e.shape.id == ("smooth" if with_normals else "flat")][0]
    spots = [e.index for e in scene.emitters if type(e).__name__ == "SpotLight"]
    zero, checked = 0, 0
    for k in range(len(p)):
        for j in np.flatnonzero((emitter == mesh) | np.isin(emitter, spots)):
            if emitter[j] == mesh and j % 4:      # a quarter of the triangles, all spots
                continue
            checked += 1
            reach = contributes(scene, p[k], int(emitter[j]), int(prim[j]), rng)
            assert not (reach and pmf[k, j] == 0), f"light {j} reaches point {p[k]} but has pmf 0"
            zero += pmf[k, j] == 0
    assert 0.1 * checked < zero < 0.9 * checked, (zero, checked)   # the test sees both cases


def angle(cos):
    return math.acos(min(max(cos, -1.0), 1.0))


def importance_f64(lb, k, p, n):
    """pbrt's LightBounds::Importance of bounds k of lb at p (normal n, 0 in a medium), by
    angles in float64: Φ cos θ' / max(d², |diag|/2) · cos(max(θ_i − θ_b, 0)),
    θ' = max(θ_w − θ_o − θ_b, 0), 0 where cos θ' <= cos θ_e."""
    lo, hi = lb.lo[k], lb.hi[k]
    to_p = p - 0.5 * (lo + hi)
    d2 = to_p @ to_p
    wi = to_p / math.sqrt(d2) if d2 > 0 else np.array([0.0, 0.0, 1.0])
    cos_w = lb.w[k] @ wi
    cos_w = abs(cos_w) if lb.two_sided[k] else cos_w
    r2 = 0.25 * np.sum(np.square(hi - lo))
    theta_b = math.pi if d2 <= r2 else math.asin(math.sqrt(r2 / d2))
    cos_p = math.cos(max(angle(cos_w) - angle(lb.cos_o[k]) - theta_b, 0.0))
    if cos_p <= lb.cos_e[k]:
        return 0.0
    value = lb.phi[k] * cos_p / max(d2, 0.5 * np.linalg.norm(hi - lo))
    if n @ n > 0:
        value *= math.cos(max(angle(abs(wi @ n)) - theta_b, 0.0))
    return max(value, 0.0)


def test_packed_importance_is_pbrts_in_float64():
    """light_bounds.importance of packed float32 bounds against importance_f64, bounds by
    bounds: 400 random bounds (one- and two-sided, normal cones θ_o from 0 to π, θ_e to π/2,
    boxes from points to larger than the distance, so p inside some) at a point each."""
    rng = np.random.default_rng(12)
    k = 400
    lo = rng.uniform(-2, 2, (k, 3))
    hi = lo + rng.uniform(0, 1.5, (k, 3)) * (rng.random((k, 1)) < 0.8)
    lb = LightBounds.of(lo, hi, rng.normal(size=(k, 3)), rng.uniform(0.1, 5, k), rng.uniform(-1, 1, k),
                        np.cos(rng.uniform(0, np.pi / 2, k)), rng.random(k) < 0.5)
    for f in ("lo", "hi", "w", "phi", "cos_o", "cos_e"):          # what the kernel sees
        setattr(lb, f, getattr(lb, f).astype(np.float32).astype(np.float64))
    p, n = shading_points(rng, k)
    p, n = (a.astype(np.float32).astype(np.float64) for a in (p, n))
    rows = jt.packet_floats(pack(lb, np.zeros(k, np.uint32)))
    got = {}
    for two_sided in (True, False):
        x = Shading.of(interaction(p, n))
        b = PackedBounds.gather(rows, jt.UInt32(np.arange(k, dtype=np.uint32)), True)
        got[two_sided] = arr(importance(b, x, two_sided))
    expected = np.array([importance_f64(lb, i, p[i], n[i]) for i in range(k)])
    assert (expected > 0).mean() > 0.3 and (expected == 0).mean() > 0.05
    np.testing.assert_allclose(got[True], expected, rtol=1e-4, atol=1e-6 * expected.max())
    one = ~lb.two_sided                                            # two_sided=False: for one-sided bounds only
    np.testing.assert_allclose(got[False][one], expected[one], rtol=1e-4, atol=1e-6 * expected.max())


def test_bvh_pmf_is_pbrts_in_float64(mesh_files):
    """The kernel's pmf (importance by cosine products over packed float32 bounds) against
    pbrt's formulas by angles in float64, walked down the same tree: every light at 30
    points, to float32 rounding."""
    scene = many_lights(mesh_files, "bvh", environment=False)
    table = scene.light_sampler.table
    tree = build_light_tree(table.bounds.take(table.finite))
    nodes = tree.bounds
    for f in ("lo", "hi", "w", "phi", "cos_o", "cos_e"):           # the kernel's float32 bounds
        setattr(nodes, f, getattr(nodes, f).astype(np.float32).astype(np.float64))
    p, n = shading_points(np.random.default_rng(11), 30)
    p, n = (a.astype(np.float32).astype(np.float64) for a in (p, n))
    pmf = pmf_table(scene, p, n)
    expected = np.zeros_like(pmf)
    for k in range(len(p)):
        for light, trail in enumerate(tree.trail.tolist()):
            node, prob = 0, 1.0
            while not tree.leaf[node] and prob > 0:
                children = (node + 1, tree.child[node])
                i0, i1 = (importance_f64(nodes, c, p[k], n[k]) for c in children)
                prob *= ((i1 if trail & 1 else i0) / (i0 + i1)) if i0 + i1 > 0 else 0.0
                node, trail = children[trail & 1], trail >> 1
            expected[k, table.finite[light]] = prob
    assert (expected > 0).mean() > 0.3 and (expected == 0).mean() > 0.1          # both cases seen
    np.testing.assert_allclose(pmf, expected, rtol=1e-4, atol=1e-7)


# ------------------------------------------------------------ triangle sampling (χ²)
@pytest.fixture(scope="module")
def shell_file(tmp_path_factory):
    """12 equilateral triangles (circumradius 0.35) about Fibonacci points on a sphere of
    radius 2 about the origin, apart in direction, their planes tilted up to 60° from facing
    the origin (some face away: defective samples under the power choice). Flat: with vertex
    normals, p_ω = p_A r² / |cos θ| takes θ from the shading normal, as Mitsuba does, which is
    not the density of uniform area samples."""
    rng = np.random.default_rng(8)
    k = np.arange(12) + 0.5
    z = 1 - 2 * k / 12
    phi = math.pi * (1 + 5 ** 0.5) * k
    centres = 2.0 * np.stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z], 1)
    positions = []
    for i, c in enumerate(centres):
        n = -c / np.linalg.norm(c) * (1 if i % 3 else -1) + rng.uniform(-0.8, 0.8, 3)
        n /= np.linalg.norm(n)
        a = np.cross(n, [0.3, 0.5, 0.8])
        a /= np.linalg.norm(a)
        b = np.cross(n, a)
        for t in 2 * math.pi * np.arange(3) / 3 + rng.uniform(0, 2 * math.pi):
            positions.append(c + 0.35 * (math.cos(t) * a + math.sin(t) * b))
    faces = np.arange(36, dtype=np.uint32).reshape(-1, 3)
    path = tmp_path_factory.mktemp("shell") / "shell.ply"
    write_ply(path, MeshData(np.float32(positions), faces, None, None, "shell"))
    return path


@pytest.mark.slow
@pytest.mark.parametrize("sampler", ["power", "bvh"])
def test_emitter_direction_chi2(shell_file, sampler):
    """scene.sample_emitter_direction (light choice, then a point on its triangle) against
    scene.pdf_emitter_direction of the point a ray meets: pmf(triangle) · r² / (A cos θ)."""
    scene = pbr.load_dict({"type": "scene", "integrator": {"type": "path", "emitter_sampler": sampler},
                           "shell": {"type": "ply", "filename": str(shell_file),
                                     "emitter": {"type": "area", "radiance": 1.0}},
                           "ball": {"type": "sphere", "center": [2.97, 0.27, -0.29], "radius": 0.3,
                                    "emitter": {"type": "area", "radiance": 3.0}}})
    p = np.array([[0.1, -0.2, 0.05]])
    nrm = np.array([[0.3, 0.4, 0.866]])

    def sample(u):
        it = interaction(np.repeat(p, dr.width(u), 0), np.repeat(nrm, dr.width(u), 0))
        ds, _ = scene.sample_emitter_direction(it, u, True, test_visibility=False)
        return dr.select(ds.pdf > 0, ds.d, jt.Array3f(0.0))

    def pdf(v):
        n = dr.width(v)
        it = interaction(np.repeat(p, n, 0), np.repeat(nrm, n, 0))
        si = scene.ray_intersect(Ray(it.p, v, dr.full(jt.Float, dr.inf, n)))
        hit = si.is_valid()
        ds = hit_direction_sample(scene, si, it, scene.emitter_index(si))
        return dr.select(hit, scene.pdf_emitter_direction(it, ds, hit), 0.0)

    test = ChiSquareTest(SphericalDomain(), sample, pdf, sample_count=400_000, res=40, ires=8, defective=True)
    assert test.run(test_count=2), "\n".join(test.messages)


# ----------------------------------------------------------------- unbiased renders
# shape_meshes: an environment beside a disk light (the infinite split); medium_spot_rough:
# volpath's emitter samples from points in a medium (n = 0) towards a spot
RENDER_SCENES = ("emitter_direct", "direct_mis", "cbox", "many_lights", "shape_meshes", "medium_spot_rough")


@pytest.mark.slow
@pytest.mark.parametrize("sampler", ["power", "bvh"])
@pytest.mark.parametrize("name", RENDER_SCENES)
def test_renders_match_mitsuba(name, sampler):
    """Reference scenes rendered with the power and BVH choices against Mitsuba's (uniform)
    references. many_lights (31 emitters, among them a 5120-triangle emissive mesh) with the
    power sampler: the block means only, at 8x the spp, since Mitsuba's per-pixel Z-test
    takes the reference's (uniform choice's) per-sample variance as pbr's, and the power
    choice's is higher where dim lights sit near surfaces."""
    scene = pbr.load_file(str(REFERENCE_SCENES / name / "scene.xml"))
    scene.light_sampler = make_light_sampler(scene.emitters, sampler, name)
    blocks_only = name == "many_lights" and sampler == "power"
    r = render_with_variance(scene, spp_for(name) * (8 if blocks_only else 1), seed=17)
    result = check(name, r.mean, r.spp, r.var, label=f"_{sampler}")
    print(result)
    if blocks_only:
        assert result.block_p_min >= result.block_alpha, str(result)
    else:
        assert result.passed, str(result)
