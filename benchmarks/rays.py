"""Ray throughput on random rays in a scene, in CPU time: pbr's BVH, Embree called from inside
pbr's kernels (pbr.accel.embree) and Mitsuba's own (Embree).

    python benchmarks/rays.py                          # cbox, 2 M rays
    python benchmarks/rays.py --scene S.xml --rays N
    python benchmarks/rays.py --render 32              # + full render at 32 spp, both renderers
    python benchmarks/rays.py --width 2 --no-mitsuba   # pbr with the binary BVH
    python benchmarks/rays.py --no-embree              # without the pbr-Embree column

Rays: origins uniform in the scene's bounding box (shrunk by 1 % per side), directions uniform
on the sphere, maxt = inf. CPU seconds (user + sys of this process, getrusage) are used rather
than wall time because the machine is shared: after a warm-up run of every query (which also
compiles the kernels), the queries take turns ``--repeat`` times (interleaved, so that a busy
spell of the machine hits all of them alike) and the best run of each is reported.
"""
from __future__ import annotations

import argparse
import os
import resource
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import pbr  # noqa: E402  (selects libLLVM before drjit loads)
import drjit as dr  # noqa: E402
import numpy as np  # noqa: E402

import pbr.accel  # noqa: E402
from pbr import jit as jt  # noqa: E402
from pbr.ray import Ray  # noqa: E402

DEFAULT_SCENE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "scenes", "cbox.xml")


def cpu_seconds() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def timed(fn, repeat: int = 3) -> tuple[float, float]:
    """(best CPU seconds, best wall seconds) of fn() over ``repeat`` runs after one warm-up."""
    return timed_interleaved([fn], repeat)[0]


def timed_interleaved(fns, repeat: int = 3) -> list[tuple[float, float]]:
    """(best CPU seconds, best wall seconds) of each fn: one warm-up run of each, then
    ``repeat`` rounds in which each runs once, in turn."""
    for fn in fns:
        fn()
    cpu, wall = [[] for _ in fns], [[] for _ in fns]
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            c0, w0 = cpu_seconds(), time.perf_counter()
            fn()
            cpu[k].append(cpu_seconds() - c0)
            wall[k].append(time.perf_counter() - w0)
    return [(min(c), min(w)) for c, w in zip(cpu, wall)]


def random_rays(lo, hi, n: int, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    o = lo + (hi - lo) * (0.01 + 0.98 * rng.random((n, 3)))
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return o.astype(np.float32), d.astype(np.float32)


def pbr_queries(accel, o, d) -> dict:
    """Closest-hit and any-hit queries of pbr's accel on the rays (o, d), as callables."""
    ray = Ray(jt.Array3f(*o.T), jt.Array3f(*d.T), jt.Float(np.float32(np.inf)))
    dr.eval(ray.o, ray.d)

    def intersect():
        h = accel.intersect(ray)
        dr.eval(h.t, h.prim, h.u, h.v)
        dr.sync_thread()

    def occluded():
        dr.eval(accel.occluded(ray))
        dr.sync_thread()

    return {"intersect": intersect, "occluded": occluded}


def scene_triangles(ps):
    """(positions (V, 3), faces (F, 3)) of all of a pbr scene's primitives, or None if some are
    not triangles (spheres, disks...)."""
    parts = [g.triangles() for g in ps.groups]
    if not parts or any(p is None for p in parts):
        return None
    pos, faces, first = [], [], 0
    for p, f in parts:
        pos.append(p)
        faces.append(f.astype(np.uint32) + np.uint32(first))
        first += len(p)
    return np.concatenate(pos), np.concatenate(faces)


def embree_queries(ps, o, d) -> dict:
    """The same queries of Embree traced from inside pbr's kernels (pbr.accel.embree), or {}
    with the reason printed where it cannot run."""
    from pbr.accel import embree
    ok, why = embree.available()
    tris = scene_triangles(ps) if ok else None
    if tris is None:
        print(f"  (no pbr-Embree column: {why or 'the scene has primitives other than triangles'})")
        return {}
    accel = embree.EmbreeTriangles(*tris)
    ray_o, ray_d = jt.Array3f(*o.T), jt.Array3f(*d.T)
    dr.eval(ray_o, ray_d)

    def intersect():
        h = accel.intersect(ray_o, ray_d, np.inf)
        dr.eval(h.t, h.prim, h.u, h.v)
        dr.sync_thread()

    def occluded():
        dr.eval(accel.occluded(ray_o, ray_d, np.inf))
        dr.sync_thread()

    return {"intersect": intersect, "occluded": occluded}


def mitsuba_queries(scene, o, d) -> dict:
    """The same queries of a Mitsuba scene (Embree)."""
    import mitsuba as mi
    ray = mi.Ray3f(mi.Point3f(*o.T), mi.Vector3f(*d.T))
    dr.eval(ray)

    def intersect():
        pi = scene.ray_intersect_preliminary(ray)
        dr.eval(pi.t, pi.prim_index, pi.prim_uv)
        dr.sync_thread()

    def occluded():
        dr.eval(scene.ray_test(ray))
        dr.sync_thread()

    return {"intersect": intersect, "occluded": occluded}


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--scene", default=DEFAULT_SCENE)
    parser.add_argument("--rays", type=int, default=1 << 21)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--render", type=int, default=0, metavar="SPP",
                        help="also time a full render at this many samples per pixel")
    parser.add_argument("--no-mitsuba", action="store_true")
    parser.add_argument("--no-embree", action="store_true", help="leave out pbr-Embree")
    parser.add_argument("--width", type=int, choices=(2, 4), default=pbr.accel.DEFAULT_WIDTH,
                        help="children per BVH node of pbr's trees (default %(default)s)")
    args = parser.parse_args()

    ps = pbr.load_file(args.scene, bvh_width=args.width)
    lo, hi = ps.bbox()
    o, d = random_rays(np.asarray(lo), np.asarray(hi), args.rays)
    rows = [("pbr", k, f) for k, f in pbr_queries(ps.accel, o, d).items()]
    if not args.no_embree:
        rows += [("embree", k, f) for k, f in embree_queries(ps, o, d).items()]
    if not args.no_mitsuba:
        import mitsuba as mi
        mi.set_variant("llvm_ad_rgb")
        ms = mi.load_file(args.scene)
        rows += [("mitsuba", k, f) for k, f in mitsuba_queries(ms, o, d).items()]

    n = args.rays
    print(f"{os.path.basename(args.scene)}: {n} random rays, best of {args.repeat} interleaved "
          f"runs (CPU seconds), pbr BVH width {args.width}")
    times = timed_interleaved([fn for _, _, fn in rows], args.repeat)
    for (who, what, _), (cpu, wall) in sorted(zip(rows, times), key=lambda r: r[0][1]):
        print(f"  {who:8s} {what:10s} {cpu:7.3f} CPU-s {wall:7.3f} s  {n / cpu / 1e6:6.2f} M rays/CPU-s")

    if args.render:
        def render_pbr():
            dr.eval(pbr.render(ps, spp=args.render, seed=1, progress=False))
            dr.sync_thread()
        renders = [("pbr", render_pbr)]
        if not args.no_mitsuba:
            def render_mitsuba():
                dr.eval(mi.render(ms, spp=args.render, seed=1))
                dr.sync_thread()
            renders.append(("mitsuba", render_mitsuba))
        for who, fn in renders:
            cpu, wall = timed(fn, args.repeat)
            print(f"  {who:8s} render spp {args.render}: {cpu:7.3f} CPU-s {wall:7.3f} s")


if __name__ == "__main__":
    main()
