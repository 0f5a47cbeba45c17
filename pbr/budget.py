"""Rendering to a time budget or an error target: whole-spp sweeps until one is met.

A budget render is the fixed-spp render of ``max_spp`` (pbr.renderer.render) stopped at the
end of a sweep, when every pixel has the same number N of samples: sample j of pixel q draws
from the same stream in any render and the film sums in fixed point, so the image is the one
``pbr.render(scene, spp=N)`` gives with the same seed, bit for bit. (The film's clamping
range X is that of max_spp, pbr/film/hdrfilm.py: a sample beyond it, counted and warned of,
would be clamped where the N-spp render keeps it.)

Only samplers whose samples do not depend on the total spp can stop early so (the
independent sampler: ``spp_free``); the stratifying and pixel samplers lay out the
pattern of ``sample_count`` points, and N of them are not the N-spp render's, so they are
refused, as is the light tracer (its particles are spread over the planned spp).

Error target. With the channels' per-sample second moments (Mitsuba's ``moment``
integrator, wrapped around the scene's), the relative standard error of the image after N
samples per pixel is, over the luminance Y of the P pixels,

    err = sqrt( (1/P) Σ_p (m2_p − Y_p²) / N / (Y_p² + ε) ),   ε = 10⁻²,

the square root of the expected relMSE (pbr compare's, same ε) of the image's luminance
against the converged one's: (m2 − Y²)/N estimates the variance of the pixel's mean. It is exact for the
box filter; wider filters average neighbouring pixels' samples, so this overestimates their
error. The moment channels do not change the others (each film entry sums on its own) and
are dropped from the image.
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np

from . import renderer
from .color import RGB_TO_XYZ
from .film.hdrfilm import develop_state
from .image import Image
from .integrators.moment import MomentIntegrator

DEFAULT_MAX_SPP = 1 << 16
ERROR_EPS = 1e-2           # as pbr.compare.RELMSE_EPS
SPP_ATTRIBUTE = "pbr_spp"  # EXR header attributes of a budget render
ERROR_ATTRIBUTE = "pbr_relative_error"
ESTIMATE_SPACING = 10      # rendering time between error estimates, in estimates' times


def relative_error(mean_rgb: np.ndarray, m2_y: np.ndarray, spp: int) -> float:
    """err above, from (H, W, 3) mean linear RGB, the (H, W) mean squared Y of the samples
    and the samples per pixel."""
    y = np.tensordot(mean_rgb.astype(np.float64), np.asarray(RGB_TO_XYZ[1], np.float64), axes=([2], [0]))
    var_mean = np.maximum(m2_y.astype(np.float64) - y * y, 0.0) / spp
    return float(np.sqrt(np.mean(var_mean / (y * y + ERROR_EPS))))


@dataclass
class Budget:
    """When a render may stop: once ``seconds`` have passed since it began, or its
    relative_error is at most ``target_error`` (None: no such limit), measured on the
    film's channels R, G, B and m2.Y (index ``m2_y``)."""
    seconds: float | None = None
    target_error: float | None = None
    m2_y: int = 0
    start: float = 0.0
    error: float | None = None      # the last estimate
    estimated_at: float = -math.inf  # when it was made
    estimate_seconds: float = 0.0   # what it took

    def __post_init__(self):
        if self.seconds is None and self.target_error is None:
            raise ValueError("a budget render needs time= or target_error=")
        if self.seconds is not None and not self.seconds >= 0:
            raise ValueError(f"time must be >= 0 seconds, got {self.seconds}")
        if self.target_error is not None and not self.target_error > 0:
            raise ValueError(f"target_error must be positive, got {self.target_error}")
        self.start = _time.perf_counter()

    def met(self, spp: int, film) -> bool:
        """Whether the render may stop with ``spp`` samples in every pixel of ``film``. The
        error is estimated after a sweep once rendering has taken ESTIMATE_SPACING times as
        long as the last estimate (reading a large film back costs)."""
        now = _time.perf_counter()
        if self.seconds is not None and now - self.start >= self.seconds:
            return True
        if self.target_error is None or now - self.estimated_at < ESTIMATE_SPACING * self.estimate_seconds:
            return False
        self.error = film_error(film, spp, self.m2_y)
        self.estimated_at = _time.perf_counter()
        self.estimate_seconds = self.estimated_at - now
        return self.error <= self.target_error


def film_error(film, spp: int, m2_y: int) -> float:
    """relative_error of a film whose channels are R, G, B, ..., with m2.Y at index m2_y."""
    a = develop_state(film.state(), film.size, film.channels)
    return relative_error(a[:, :, :3], a[:, :, m2_y], spp)


def check_budgetable(scene, sensor: int, integrator) -> None:
    """ValueError unless a render of ``scene`` can stop at any spp (see above)."""
    if not 0 <= sensor < len(scene.sensors):
        raise IndexError(f"sensor index {sensor} out of range: the scene has {len(scene.sensors)} sensors")
    sampler = scene.sensors[sensor].sampler
    if not getattr(sampler, "spp_free", False):
        raise ValueError(f"a time or error budget needs the independent sampler: the {type(sampler).__name__}'s "
                         "pattern depends on the total spp, so stopping early would not give the image of "
                         "the spp reached (render with --spp, or use <sampler type=\"independent\">)")
    if getattr(integrator, "is_adjoint", False):
        raise ValueError("a time or error budget does not work with the light tracer (ptracer), whose "
                         "particles are spread over the planned spp")


def render(scene, time: float | None = None, target_error: float | None = None, max_spp: int | None = None,
           seed: int = 0, sensor: int = 0, integrator=None, **kwargs):
    """Render ``scene`` until ``time`` seconds have passed or the estimated relative error
    (see above) is at most ``target_error``, whichever comes first, or ``max_spp`` samples
    per pixel (default DEFAULT_MAX_SPP) are done; returns the pbr.Image of the spp N reached
    (``image.spp``, header ``pbr_spp``; with a target, ``pbr_relative_error`` too), equal
    bit for bit to pbr.render(scene, spp=N, seed=seed). The decision is taken after each
    sweep, so it may overshoot by one sweep (a pass of about PASS_SECONDS when the image
    fits in one). Other keywords: pbr.renderer.render's (checkpoint, resume, stop...); a
    checkpoint of a budget render resumes with the same max_spp and kind of budget (the
    time counts from the resumed start)."""
    integ = integrator if integrator is not None else scene.integrator
    check_budgetable(scene, sensor, integ)
    max_spp = DEFAULT_MAX_SPP if max_spp is None else int(max_spp)
    if target_error is not None:
        channels = list(integ.channels())
        if channels[:3] != ["R", "G", "B"]:
            raise ValueError(f"target_error needs an integrator whose first channels are R, G, B, got {channels}")
        integ = MomentIntegrator.wrap(integ)
    budget = Budget(time, target_error, integ.channels().index("m2.Y") if target_error is not None else 0)
    img = renderer.render(scene, max_spp, seed, sensor, integrator=integ, until=budget.met, **kwargs)
    if target_error is not None:
        error = film_error(scene.sensors[sensor].film, img.spp, budget.m2_y)
        img = _beauty(img, len(channels))
        img.metadata[ERROR_ATTRIBUTE] = error
    return img


def _beauty(img, n: int):
    """The image's first n channels (without the moments), its spp and header kept."""
    out = Image(img.array[:, :, :n], img.channels[:n], img.metadata)
    out.spp, out.stats = img.spp, img.stats
    return out
