"""Float splats of the film's filter, for differentiable renders (pbr.differentiable).

The primal film sums in fixed point (hdrfilm.py); derivative images need no such
determinism but signs and AD, so they are summed in float32: a sample at p with values v
adds w_k·v and w_k to each pixel k it reaches, w_k = f(i + 1/2 - p.x)·f(j + 1/2 - p.y), and
the image is I_k = Σ w_k·v / Σ w_k (HDRFilm.put's weights, over the same pixels). The
adjoint of that map sends a pixel gradient δI back to a sample as δv = Σ_k w_k·δI_k / W_k,
W_k = Σ w_k over all samples (Mitsuba differentiates its ImageBlock::put the same way).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt


def footprint(film, pos, active=True) -> list:
    """[(pixel index, whether to add, w)] of the pixels a sample at ``pos`` (crop pixel
    units; the pixel's corner for the box filter) reaches."""
    active = jt.Bool(active)
    if film.rfilter.is_box:
        index, inside = film._footprint(jt.Array2i(dr.floor(pos)), None, 1, active)
        return [(index[0][0], inside[0][0], jt.Float(1.0))]
    first, last, count = film.filter_support(pos)
    weights_x, weights_y = film.filter_weights(pos, first, count)
    index, inside = film._footprint(first, last, count, active)
    return [(index[ky][kx], inside[ky][kx], weights_y[ky] * weights_x[kx])
            for ky in range(count) for kx in range(count)]


def zero_sums(film, channels: int) -> list:
    """One float accumulator per channel, and one of weights, over the crop's pixels."""
    w, h = film.size
    return [dr.zeros(jt.Float, w * h) for _ in range(channels + 1)]


def put(film, sums: list, pos, values: list, active=True) -> None:
    """Add w·v (channel by channel) and w to ``sums`` (zero_sums) for a wavefront of samples."""
    for index, inside, w in footprint(film, pos, active):
        for acc, v in zip(sums, list(values) + [jt.Float(1.0)]):
            dr.scatter_reduce(dr.ReduceOp.Add, acc, v * w, index, inside)


def develop(film, sums: list):
    """(H, W, channels) jt.TensorXf: Σ w·v / Σ w, 0 where no weight."""
    w, h = film.size
    weight = sums[-1]
    inv = dr.select(weight > 0, dr.rcp(weight), 0.0)
    channels = [s * inv for s in sums[:-1]]
    flat = dr.zeros(jt.Float, w * h * len(channels))
    pixel = dr.arange(jt.UInt32, w * h)
    for c, v in enumerate(channels):
        dr.scatter(flat, v, pixel * len(channels) + c)
    return jt.TensorXf(flat, (h, w, len(channels)))


def adjoint(film, pixel_grads: list, weight, pos, active=True) -> list:
    """δv per channel of a wavefront of samples: Σ_k w_k·δI_k / W_k, for ``pixel_grads`` δI
    (a jt.Float per channel over the crop's pixels) and ``weight`` W (put's weight sums)."""
    scaled = [dr.select(weight > 0, g / weight, 0.0) for g in pixel_grads]
    n = dr.width(pos.x)
    out = [dr.zeros(jt.Float, n) for _ in pixel_grads]
    for index, inside, w in footprint(film, pos, active):
        out = [o + w * dr.gather(jt.Float, g, index, inside) for o, g in zip(out, scaled)]
    return out
