"""Time the BVH build of about 1 M triangles; optionally ray throughput against Mitsuba.

    python benchmarks/bvh_build.py                 # build time only
    python benchmarks/bvh_build.py --rays 1000000  # + rays/s, pbr vs Mitsuba, 1 M-triangle
                                                   #   mesh and a Cornell-box-sized scene
"""
from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import pbr  # noqa: E402  (selects libLLVM before drjit loads)
import drjit as dr  # noqa: E402
import numpy as np  # noqa: E402

from pbr.accel import Accel, bvh  # noqa: E402
from pbr.shapes.mesh import MeshGroup  # noqa: E402


def height_field(k: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """A k x k grid over [0, 1]^2 with random heights: 2 (k - 1)^2 triangles."""
    x, y = np.meshgrid(np.linspace(0, 1, k), np.linspace(0, 1, k))
    verts = np.stack([x, y, 0.05 * rng.random((k, k))], -1).reshape(-1, 3).astype(np.float32)
    i = (np.arange(k - 1)[:, None] * k + np.arange(k - 1)[None]).ravel()
    faces = np.concatenate([np.stack([i, i + 1, i + k], 1), np.stack([i + 1, i + k + 1, i + k], 1)])
    return verts, faces.astype(np.uint32)


def cornell_box() -> tuple[np.ndarray, np.ndarray]:
    """Five walls, a ceiling light and two rotated boxes: 36 triangles, as in Mitsuba's cbox."""
    quads = [[[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1]],      # back
             [[-1, -1, -1], [-1, -1, 1], [1, -1, 1], [1, -1, -1]],      # floor
             [[-1, 1, -1], [1, 1, -1], [1, 1, 1], [-1, 1, 1]],          # ceiling
             [[-1, -1, -1], [-1, 1, -1], [-1, 1, 1], [-1, -1, 1]],      # left
             [[1, -1, -1], [1, -1, 1], [1, 1, 1], [1, 1, -1]],          # right
             [[-0.25, 0.99, -0.25], [0.25, 0.99, -0.25], [0.25, 0.99, 0.25], [-0.25, 0.99, 0.25]]]
    cube = np.array([[[x, y, z] for x, y, z in q] for q in [
        [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1)], [(-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)],
        [(-1, -1, -1), (1, -1, -1), (1, -1, 1), (-1, -1, 1)], [(-1, 1, -1), (1, 1, -1), (1, 1, 1), (-1, 1, 1)],
        [(-1, -1, -1), (-1, 1, -1), (-1, 1, 1), (-1, -1, 1)], [(1, -1, -1), (1, 1, -1), (1, 1, 1), (1, -1, 1)]]],
        float)
    for angle, scale, shift in [(0.3, (0.3, 0.6, 0.3), (-0.35, -0.4, -0.3)),
                                (-0.3, (0.3, 0.3, 0.3), (0.35, -0.7, 0.35))]:
        c, s = np.cos(angle), np.sin(angle)
        rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
        quads.extend((cube * scale) @ rot.T + shift)
    q = np.array(quads, float)
    tris = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    verts = tris.reshape(-1, 3).astype(np.float32)
    return verts, np.arange(len(verts), dtype=np.uint32).reshape(-1, 3)


def timed(fn, repeat=3):
    """Best wall time of fn() (the first call also compiles the kernel and is not counted)."""
    fn()
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def throughput(name, verts, faces, o, d):
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    from benchmarks.rays import mitsuba_queries, pbr_queries
    accel = Accel([MeshGroup.from_triangles(verts[faces])])
    n = len(o)
    mesh = mi.Mesh("mesh", len(verts), len(faces))
    params = mi.traverse(mesh)
    params["vertex_positions"] = mi.Float(verts.ravel())
    params["faces"] = mi.UInt32(faces.ravel())
    params.update()
    scene = mi.load_dict({"type": "scene", "mesh": mesh})
    q_ours, q_theirs = pbr_queries(accel, o, d), mitsuba_queries(scene, o, d)
    ours, ours_any = q_ours["intersect"], q_ours["occluded"]
    theirs, theirs_any = q_theirs["intersect"], q_theirs["occluded"]

    t_ours, t_theirs = timed(ours), timed(theirs)
    t_ours_any, t_theirs_any = timed(ours_any), timed(theirs_any)
    print(f"{name}: {len(faces)} triangles, {n} rays, build {accel.build_seconds:.2f} s")
    print(f"  closest hit: pbr {n / t_ours / 1e6:.2f} M rays/s, Mitsuba (Embree) "
          f"{n / t_theirs / 1e6:.2f} M rays/s, ratio pbr/Mitsuba {t_theirs / t_ours:.3f}")
    print(f"  any hit:     pbr {n / t_ours_any / 1e6:.2f} M rays/s, Mitsuba (Embree) "
          f"{n / t_theirs_any / 1e6:.2f} M rays/s, ratio pbr/Mitsuba {t_theirs_any / t_ours_any:.3f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--grid", type=int, default=709, help="grid size k: 2 (k-1)^2 triangles")
    parser.add_argument("--rays", type=int, default=0, help="also measure rays/s with this many rays")
    parser.add_argument("--max-leaf", type=int, default=8)
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    verts, faces = height_field(args.grid, rng)
    tris = verts[faces]
    lo, hi = tris.min(axis=1), tris.max(axis=1)
    wall, cpu = time.perf_counter(), time.process_time()
    tree = bvh.build(lo, hi, max_leaf=args.max_leaf)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    print(f"BVH build of {len(faces)} triangles: {wall:.2f} s wall, {cpu:.2f} s CPU "
          f"({tree.n_inner} inner nodes, depth {tree.depth})")
    wall, cpu = time.perf_counter(), time.process_time()
    tree4 = bvh.collapse(tree)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    print(f"Collapse to 4-wide: {wall:.2f} s wall, {cpu:.2f} s CPU "
          f"({tree4.n_inner} nodes, depth {tree4.depth})")
    accel = Accel([MeshGroup.from_triangles(tris)], max_leaf=args.max_leaf)
    print(f"Accel (validation, degeneracy test, build, collapse, packing, upload): "
          f"{accel.build_seconds:.2f} s")

    if args.rays:
        n = args.rays
        # Rays from above the height field towards random points on it, and random rays.
        o = np.concatenate([rng.uniform([0, 0, 0.1], [1, 1, 1], (n // 2, 3)),
                            rng.uniform(-0.2, 1.2, (n - n // 2, 3))]).astype(np.float32)
        target = rng.uniform([0, 0, 0], [1, 1, 0.05], (n, 3))
        d = np.concatenate([target[:n // 2] - o[:n // 2], rng.normal(size=(n - n // 2, 3))])
        d = (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)
        throughput("height field", verts, faces, o, d)

        cverts, cfaces = cornell_box()
        o = rng.uniform(-0.95, 0.95, (n, 3)).astype(np.float32)
        d = rng.normal(size=(n, 3))
        d = (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)
        throughput("Cornell box", cverts, cfaces, o, d)


if __name__ == "__main__":
    main()
