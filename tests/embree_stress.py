"""Builds and drops Embree scenes while kernels that trace them are still queued, with
``gc.collect()`` at random points; run as a script by test_embree.py (a crash then fails the
test with its stack instead of ending the test run).

usage: python embree_stress.py SCENES SEED -> prints "live <n>" at the end (scenes not yet
released, after every queued kernel ran: must be 0).
"""
import faulthandler
import gc
import random
import sys

import numpy as np

import pbr  # noqa: F401  (chooses libLLVM before drjit loads)
import drjit as dr
from pbr import jit as jt
from pbr.accel import embree


def rays(rng, n):
    o = jt.Array3f(jt.Float(rng.uniform(-2, 2, n).astype(np.float32)),
                   jt.Float(rng.uniform(-2, 2, n).astype(np.float32)), -3.0)
    return o, jt.Array3f(0.0, 0.0, 1.0)


def main(n_scenes: int, seed: int) -> None:
    faulthandler.enable()
    rnd, rng = random.Random(seed), np.random.default_rng(seed)
    pending, expected_hits = [], 0
    for _ in range(n_scenes):
        k = rnd.randint(1, 60)
        pos = rng.uniform(-1, 1, (3 * k, 3)).astype(np.float32)
        tri = embree.EmbreeTriangles(pos, np.arange(3 * k, dtype=np.uint32).reshape(-1, 3))
        o, d = rays(rng, rnd.choice([1, 7, 100, 3000]))
        if rnd.random() < 0.5:
            out = jt.UInt32(dr.select(tri.intersect(o, d, 10.0).valid, 1, 0))
        else:
            out = jt.UInt32(dr.select(tri.occluded(o, d, 10.0), 1, 0))
        if rnd.random() < 0.5:
            dr.eval(out)                     # queued, not waited for
        pending.append(out)
        del tri, o, d                        # the scene now lives only through `out`
        if rnd.random() < 0.3:
            gc.collect()
        while len(pending) > rnd.randint(1, 20):
            v = pending.pop(rnd.randrange(len(pending)))
            if rnd.random() < 0.5:
                expected_hits += int(dr.sum(v)[0])
            del v
        if rnd.random() < 0.05:
            dr.sync_thread()
    for v in pending:
        expected_hits += int(dr.sum(v)[0])
    pending.clear()
    v = out = None                           # the last query still refers to its scene
    gc.collect()
    dr.sync_thread()
    print("hits", expected_hits)
    print("live", embree.live_scenes())


if __name__ == "__main__":
    main(int(sys.argv[1]), int(sys.argv[2]))
