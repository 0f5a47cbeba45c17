"""What a chunk of a cluster render costs beyond its samples (pbr/distributed.py), on a LocalCluster.

    python benchmarks/distributed.py            # 1 worker process, Cornell box; ~1 min
    python -m benchmarks.distributed --workers 2 --size 128

1. Overhead per chunk: chunks of 2^10 .. 2^20 samples, queued on one worker as a render queues
   them; overhead = (wall time - the worker's render time) / chunks: scheduling, the film's
   zeroing and read-back, serialisation, transfer and the client's merge. The chunk size above
   which it is under 5 % of the render time follows.
2. Film transfer: one chunk of every pixel at 1 spp (its part is the whole film) for films of
   growing size: seconds per MB moved, and the bytes with and without ``compress`` (zlib of the
   byte-shuffled words) for a whole-film chunk and a row chunk of many samples.
3. The client's merge (pbr.film.hdrfilm.add_state): seconds per MB of part.
4. Whole films with AOVs (RGB, depth, normal: the part of a light-tracing chunk) from the
   workers into one: each sent raw, byte-shuffled through LZ4 or zlib, or through Dask's own
   comm compression, and merged at the client; or added pairwise on the workers (a tree)
   and one sent. ``--only-films --film-size W H`` runs only this (LZ4: pip install lz4).
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
# run as a script, this folder comes first on the path and this file would shadow Dask's
# `distributed` package
sys.path[:] = [p for p in sys.path if os.path.abspath(p or ".") != HERE]
sys.path[:0] = [ROOT, os.path.join(ROOT, "tests")]

import numpy as np  # noqa: E402

import pbr  # noqa: E402,F401
from pbr import distributed as pd  # noqa: E402
from pbr.film.hdrfilm import Window, add_state  # noqa: E402
from small_scene import write_cbox  # noqa: E402


def queued(client, spec: pd.RenderSpec, layout: pd.Layout, chunk_samples: int, n_chunks: int) -> dict:
    """Render n_chunks chunks of about chunk_samples as one render does (all queued, results
    merged as they come); the overhead per chunk beyond the workers' render time."""
    chunks = pd.plan_chunks(layout.n_pixels, layout.window[0], layout.spp, chunk_samples)[:n_chunks]
    r = pd._Render(spec, layout)
    r.chunks = chunks
    t0 = time.perf_counter()
    futures = [client.submit(pd.render_chunk, spec, c, key=f"bench-{chunk_samples}-{c.index}-{t0}",
                             priority=-c.index, pure=False) for c in chunks]
    render_seconds = 0.0
    from dask.distributed import as_completed
    for f in as_completed(futures):
        part = f.result()
        render_seconds += part.seconds
        r.add(part)
    wall = time.perf_counter() - t0
    n_workers = len(client.scheduler_info()["workers"])
    samples = sum(c.samples for c in chunks)
    overhead = (wall * n_workers - render_seconds) / len(chunks)
    return {"chunk_samples": chunks[0].samples, "chunks": len(chunks), "wall_s": wall,
            "render_s_per_chunk": render_seconds / len(chunks), "overhead_s_per_chunk": overhead,
            "samples_per_s_per_worker": samples / render_seconds}


def transfer(client, folder, width: int, compress: bool) -> dict:
    """One whole-film chunk (1 spp, every row) of a width² film: seconds beyond the render."""
    path = write_cbox(folder, width, width, "gaussian", name=f"film{width}.xml")
    spec = pd.RenderSpec(pd.SceneSource.of(path), 1, 0)
    layout = client.submit(pd.describe, spec, pure=False).result()
    chunk = pd.Chunk(0, 0, layout.n_pixels, 0, 1)
    client.submit(pd.render_chunk, spec, chunk, compress, pure=False).result()       # compile, load
    best = None
    for _ in range(3):
        t0 = time.perf_counter()
        part = client.submit(pd.render_chunk, spec, chunk, compress, pure=False).result()
        state = part.unpacked()
        wall = time.perf_counter() - t0
        sent = sum(len(v) if isinstance(v, bytes) else v.nbytes for v in part.state.values())
        row = {"film": f"{width}²", "compress": compress, "entries_MB": 16 * len(state["hi"]) / 1e6,
               "sent_MB": sent / 1e6, "beyond_render_s": wall - part.seconds, "render_s": part.seconds}
        best = row if best is None or row["beyond_render_s"] < best["beyond_render_s"] else best
    return best


def packing(folder, width: int, spp: int, rows: int) -> dict:
    """Bytes and seconds of compress for a chunk of ``rows`` rows × spp of a width² film."""
    path = write_cbox(folder, width, width, "gaussian", name=f"pack{width}.xml")
    spec = pd.RenderSpec(pd.SceneSource.of(path), spp, 0)
    raw = pd.render_chunk(spec, pd.Chunk(0, 0, rows * width, 0, spp))
    t0 = time.perf_counter()
    hi, lo = pd._shuffle(raw.state["hi"]), pd._shuffle(raw.state["lo"])
    t1 = time.perf_counter()
    pd._unshuffle(hi), pd._unshuffle(lo)
    t2 = time.perf_counter()
    n = raw.state["hi"].nbytes + raw.state["lo"].nbytes
    return {"chunk": f"{rows} rows of {width} × {spp} spp", "raw_MB": n / 1e6, "zlib_MB": (len(hi) + len(lo)) / 1e6,
            "compress_MB_per_s": n / 1e6 / (t1 - t0), "decompress_MB_per_s": n / 1e6 / (t2 - t1)}


def merge_rate(width: int = 1920, height: int = 1080, stride: int = 4) -> dict:
    """MB of part (16 bytes an entry) the client adds per second: whole films, and the window
    of a quarter-row chunk (5 rows × (width/4 + 4) pixels, the Gaussian filter's border)."""
    n = width * height * stride
    total = {"hi": np.zeros(n, np.int64), "lo": np.zeros(n, np.int64), "counts": np.zeros(2, np.uint32)}
    rows, cols = range(100, 105), range(0, width // 4 + 4)
    rates = {}
    cases = (("whole film", None, n), ("quarter-row window", Window(rows, cols), len(rows) * len(cols) * stride))
    for name, window, m in cases:
        part = {"hi": np.ones(m, np.int64), "lo": np.ones(m, np.int64), "counts": np.ones(2, np.uint32)}
        repeat = max(3, (1 << 24) // m)
        t0 = time.perf_counter()
        for _ in range(repeat):
            add_state(total, part, window, width, stride)
        seconds = (time.perf_counter() - t0) / repeat
        rates[name] = {"part": name, "MB": 16 * m / 1e6, "ms": seconds * 1e3, "MB_per_s": 16 * m / 1e6 / seconds}
    return list(rates.values())


# ------------------------------------------------------------- whole films: compression, tree

AOV_INTEGRATOR = ('<integrator type="aov"><string name="aovs" value="dd:depth,nn:sh_normal"/>'
                  '<integrator type="path" name="image"><integer name="max_depth" value="6"/></integrator>'
                  '</integrator>')


def whole_film_part(folder, width: int, height: int) -> str:
    """A whole-film part (every pixel, 1 spp: the part of a light-tracing chunk or of a sample
    range of every pixel) of a width × height Cornell box with depth and normal AOVs
    (RGB, depth, normal and weight: 8 entries a pixel), rendered here and saved as .npz."""
    path = write_cbox(folder, width, height, "gaussian", name=f"aov{width}.xml")
    path.write_text(path.read_text().replace(
        '<integrator type="path"><integer name="max_depth" value="6"/></integrator>', AOV_INTEGRATOR))
    spec = pd.RenderSpec(pd.SceneSource.of(path), 1, 0)
    part = pd.render_chunk(spec, pd.Chunk(0, 0, width * height, 0, 1))
    out = os.path.join(folder, f"part{width}.npz")
    np.savez(out, rows=[part.window.rows.start, part.window.rows.stop],
             cols=[part.window.cols.start, part.window.cols.stop], **part.state)
    return out


def load_part(path: str) -> pd.FilmPart:
    z = np.load(path)
    return pd.FilmPart(0, Window(range(*z["rows"]), range(*z["cols"])),
                       {k: z[k] for k in ("hi", "lo", "counts")})


def sent(part: pd.FilmPart, codec: str) -> pd.FilmPart:
    """The part as a worker sends it: raw, or byte-shuffled words through zlib (level 1, pbr's
    ``compress``) or LZ4."""
    if codec == "raw":
        return part
    state = part.unpacked()
    if codec == "zlib":
        packed = {k: pd._shuffle(state[k]) for k in ("hi", "lo")}
    else:
        import lz4.frame
        packed = {k: lz4.frame.compress(np.ascontiguousarray(state[k].view(np.uint8).reshape(-1, 8).T).tobytes())
                  for k in ("hi", "lo")}
    return dataclasses.replace(part, state={**packed, "counts": state["counts"]}, packed=codec)


def received(part: pd.FilmPart) -> dict:
    if part.packed != "lz4":
        return part.unpacked()
    import lz4.frame
    words = {k: np.ascontiguousarray(np.frombuffer(lz4.frame.decompress(part.state[k]), np.uint8).reshape(8, -1).T)
             .view(np.int64).reshape(-1) for k in ("hi", "lo")}
    return {**words, "counts": part.state["counts"]}


def merged(a: pd.FilmPart, b: pd.FilmPart, codec: str) -> pd.FilmPart:
    """Two whole-film parts added on a worker, sent on as ``codec``."""
    total = {k: v.copy() for k, v in received(a).items()}
    add_state(total, received(b))
    return sent(dataclasses.replace(a, state=total, packed=False), codec)


def film_transfer(client, path: str, parts: int, codec: str, tree: bool) -> dict:
    """``parts`` whole-film parts from the workers into one film at the client: each merged at
    the client as it arrives, or (``tree``) added pairwise on the workers and one sent."""
    from dask.distributed import as_completed, wait
    names = sorted(client.scheduler_info()["workers"])
    bases = [client.submit(load_part, path, workers=[w], pure=False) for w in names]
    wait(bases)
    t0 = time.perf_counter()
    futures = [client.submit(sent, bases[k % len(bases)], codec, workers=[names[k % len(names)]], pure=False)
               for k in range(parts)]
    while tree and len(futures) > 1:
        futures = [client.submit(merged, a, b, codec, pure=False) for a, b in zip(futures[::2], futures[1::2])] \
            + futures[len(futures) - len(futures) % 2:]
    total, nbytes = None, 0
    for f in as_completed(futures):
        part = f.result()
        nbytes += sum(len(v) if isinstance(v, bytes) else v.nbytes for v in part.state.values())
        state = received(part)
        if total is None:
            total = {k: np.zeros_like(v) for k, v in state.items()}
        add_state(total, state)
        del part, state
    wall = time.perf_counter() - t0
    del bases, futures
    base = load_part(path).state
    assert all(np.array_equal(total[k], parts * base[k]) for k in base), "the films did not add up exactly"
    entries = len(total["hi"])
    return {"parts": parts, "codec": codec, "merge": "tree on workers" if tree else "client",
            "part_MB": 16 * entries / 1e6, "into_client_MB": nbytes / 1e6, "wall_s": wall,
            "s_per_part": wall / parts}


def films(folder, workers: int, parts: int, size=(1920, 1080)) -> None:
    """Whole films with AOVs from ``workers`` workers into one, each row printed as measured:
    raw, compressed by pbr (zlib, LZ4), compressed by Dask's comm
    ('distributed.comm.compression': the bytes into the client are then counted before it),
    tree-merged."""
    import importlib.util

    import dask
    lz4 = importlib.util.find_spec("lz4") is not None
    if not lz4:
        print("(no lz4: pip install lz4 for its rows)")
    t0 = time.perf_counter()
    path = whole_film_part(folder, *size)
    print(f"(the part rendered in {time.perf_counter() - t0:.1f} s)\n", flush=True)
    rows = []

    def show(row: dict) -> None:
        rows.append(row)
        print(table(rows).splitlines()[-1] if len(rows) > 1 else table(rows), flush=True)
    with pd.connect(f"local:{workers}") as client:
        for codec, tree in (("raw", False), ("lz4", False), ("raw", True), ("lz4", True), ("zlib", False)):
            if lz4 or codec != "lz4":
                show(film_transfer(client, path, parts, codec, tree))
    for comm in ("lz4", "zlib") if lz4 else ("zlib",):
        with dask.config.set({"distributed.comm.compression": comm}), pd.connect(f"local:{workers}") as client:
            row = film_transfer(client, path, parts if comm == "lz4" else 2, "raw", False)
            show({**row, "codec": f"raw, Dask comm {comm}"})

def table(rows: list[dict]) -> str:
    keys = list(rows[0])
    fmt = lambda v: f"{v:.4g}" if isinstance(v, float) else str(v)   # noqa: E731
    return "\n".join(["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
                     + ["| " + " | ".join(fmt(r[k]) for k in keys) + " |" for r in rows])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--size", type=int, default=64, help="film width and height for the chunk sweep")
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--films", type=int, metavar="PARTS", default=8,
                    help="whole films with AOVs moved into one (section 4); 0: skip")
    ap.add_argument("--film-size", type=int, nargs=2, default=(1920, 1080), metavar=("W", "H"))
    ap.add_argument("--only-films", action="store_true", help="only section 4")
    args = ap.parse_args(argv)
    folder = tempfile.mkdtemp(prefix="pbr-bench-distributed-")
    if not args.only_films:
        sections_1_to_3(args, folder)
    if args.films:
        width, height = args.film_size
        print(f"\n## Whole {width}×{height} films with AOVs into one ({max(2, args.workers)} workers)\n")
        films(folder, max(2, args.workers), args.films, (width, height))
    return 0


def sections_1_to_3(args, folder) -> None:
    with pd.connect(f"local:{args.workers}") as client:
        path = write_cbox(folder, args.size, args.size, "gaussian")
        spec = pd.RenderSpec(pd.SceneSource.of(path), args.spp, 0)
        layout = client.submit(pd.describe, spec, pure=False).result()
        queued(client, spec, layout, 1 << 14, 2 * args.workers)          # load and compile everywhere
        rows = []
        for k in (10, 12, 14, 16, 18, 20):
            n = max(4 * args.workers, min(64, (1 << 22) // (1 << k)))
            rows.append(queued(client, spec, layout, 1 << k, n))
        print(f"## Overhead per chunk ({args.workers} worker(s), Cornell box {args.size}², {args.spp} spp)\n")
        print(table(rows))
        # the worker's time per chunk: fixed (tracing the kernel, launching it, the film) + samples / rate,
        # the rate from the largest chunks, the fixed part from the smallest
        per_sample = 1 / rows[-1]["samples_per_s_per_worker"]
        fixed = rows[0]["render_s_per_chunk"] - rows[0]["chunk_samples"] * per_sample
        dask = np.median([r["overhead_s_per_chunk"] for r in rows])
        over = dask + fixed
        print(f"\nper chunk: {dask * 1e3:.1f} ms beyond the worker's render (Dask, film transfer, merge) + "
              f"{fixed * 1e3:.1f} ms fixed in the render (kernel tracing and launch, film zeroing); "
              f"{1 / per_sample / 1e6:.2f} M samples/s a worker: the overhead is < 5 % above "
              f"{20 * over / per_sample / 1e6:.2f} M samples per chunk\n")
        print("## Film transfer (one chunk of every row, 1 spp)\n")
        print(table([transfer(client, folder, w, c) for w in (128, 512) for c in (False, True)]))
    print("\n## Compression of the parts\n")
    print(table([packing(folder, 512, 1, 512), packing(folder, 256, 64, 4)]))
    print("\n## Merge on the client (pbr.film.hdrfilm.add_state)\n")
    print(table(merge_rate()))


if __name__ == "__main__":
    sys.exit(main())
