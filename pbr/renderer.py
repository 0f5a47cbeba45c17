"""Rendering: camera rays for every pixel and sample, integrated and splatted, pass by pass.

The work is cut into passes of at most ``max_lanes`` samples so that indices stay within
32 bits and memory stays bounded whatever the resolution and sample count.
"""
from __future__ import annotations

import os
import time
import warnings
from dataclasses import dataclass

import drjit as dr

from . import jit as jt

DEFAULT_MAX_LANES = int(os.environ.get("PBR_MAX_LANES", 1 << 22))


@dataclass(frozen=True)
class Pass:
    index: int
    pixel_start: int   # first pixel (row-major in the crop window)
    pixel_count: int
    spp: int           # samples per pixel in this pass
    sample_start: int = 0   # index (within its pixel) of the pass's first sample of each pixel


def plan_passes(n_pixels: int, spp: int, max_lanes: int = DEFAULT_MAX_LANES) -> list[Pass]:
    """Split n_pixels × spp samples into passes of ≤ max_lanes lanes (pixel blocks × spp chunks)."""
    if n_pixels <= 0 or spp <= 0:
        raise ValueError(f"nothing to render: {n_pixels} pixels × {spp} spp")
    if max_lanes < 1 or max_lanes >= 1 << 32:
        raise ValueError(f"max_lanes must be in [1, 2^32), got {max_lanes}")
    block = min(n_pixels, max_lanes)                     # pixels per pass
    spp_chunk = max(1, min(spp, max_lanes // block))     # samples per pixel per pass
    passes = []
    for start in range(0, n_pixels, block):
        count = min(block, n_pixels - start)
        done = 0
        while done < spp:
            s = min(spp_chunk, spp - done)
            passes.append(Pass(len(passes), start, count, s, done))
            done += s
    return passes


@dataclass
class RenderStats:
    seconds: float
    samples: int
    passes: int
    nonfinite: int

    @property
    def samples_per_second(self) -> float:
        return self.samples / self.seconds if self.seconds > 0 else float("nan")


def render(scene, spp: int | None = None, seed: int = 0, sensor: int = 0, progress: bool | None = None,
           max_lanes: int = DEFAULT_MAX_LANES, integrator=None):
    """Render ``scene`` with its integrator; returns a pbr.image.Image (channels from the integrator).

    spp defaults to the sensor's sampler ``sample_count``; ``seed`` decorrelates renders.
    Statistics of the last render are in ``render.last_stats``.
    """
    from .image import Image
    if not 0 <= sensor < len(scene.sensors):
        raise IndexError(f"sensor index {sensor} out of range: the scene has {len(scene.sensors)} sensors")
    cam = scene.sensors[sensor]
    integ = integrator if integrator is not None else scene.integrator
    spp = int(spp if spp is not None else cam.sampler.sample_count)
    if spp <= 0:
        raise ValueError(f"spp must be positive, got {spp}")
    seed = int(seed) if seed is not None else int(getattr(cam.sampler, "seed", 0))
    film = cam.film
    width, height = film.size
    (ox, oy), (sw, sh) = film.sample_window()     # crop, grown by the filter border if sample_border
    box = film.rfilter.is_box
    channels = integ.channels()
    film.prepare(len(channels), spp)
    passes = plan_passes(sw * sh, spp, max_lanes)
    if progress is None:
        progress = len(passes) > 4 and os.environ.get("PBR_PROGRESS", "1") != "0"
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=sw * sh * spp, unit="spl", unit_scale=True, desc="render", leave=False)
    t0 = time.perf_counter()
    for p in passes:
        n = p.pixel_count * p.spp
        # opaque: kernel parameters, so that every pass runs the same compiled kernel
        chunk, first_pixel, first_sample = (dr.opaque(jt.UInt32, v) for v in (p.spp, p.pixel_start, p.sample_start))
        idx = dr.arange(jt.UInt32, n)
        pixel = first_pixel + idx // chunk
        row = pixel // sw
        x = jt.Float(pixel - row * sw) + ox
        y = jt.Float(row) + oy
        # sample j of pixel q draws from stream j·(pixels) + q, whatever pass it falls in
        sample = first_sample + (idx - (pixel - first_pixel) * chunk)
        rng = cam.sampler.rng(n, seed, 0, lanes=jt.UInt64(sample) * (sw * sh) + jt.UInt64(pixel))
        pos = jt.Array2f(x + rng.next_float32(), y + rng.next_float32())
        aperture = jt.Array2f(rng.next_float32(), rng.next_float32())
        ray, weight = cam.sample_ray(jt.Array2f(pos.x / width, pos.y / height), aperture)
        values = integ.sample_channels(scene, rng, ray, weight, True)
        # a box filter only needs the pixel: integer positions avoid x + u rounding into the next pixel
        film.put(jt.Array2f(x, y) if box else pos, values, coalesce=p.spp >= 4)
        dr.eval()
        if bar is not None:
            bar.update(n)
    dr.sync_thread()
    seconds = time.perf_counter() - t0
    if bar is not None:
        bar.close()
    nonfinite = int(getattr(film, "nonfinite_count", 0))
    if nonfinite:
        warnings.warn(f"{nonfinite} non-finite sample values were dropped from the film", RuntimeWarning)
    clamped = int(getattr(film, "clamped_count", 0))
    if clamped:
        warnings.warn(f"{clamped} samples had a value beyond the film's fixed-point range "
                      f"±{film.max_value:g} and were clamped to it", RuntimeWarning)
    render.last_stats = RenderStats(seconds, sw * sh * spp, len(passes), nonfinite)
    img = Image(film.develop(), tuple(channels), metadata={"pbr_spp": int(spp)})
    img.spp = spp
    return img


render.last_stats = None
