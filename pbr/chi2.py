"""Pearson's chi^2 goodness-of-fit test of a sampling routine against its pdf.

The method of Mitsuba 3's ``ChiSquareTest``: draw N samples and histogram them
over a 2D parameterisation of the domain; integrate the claimed pdf over every
histogram cell to get the expected counts; pool cells whose expected count is
below 5; and reject the pdf when the p-value of the chi^2 statistic falls below
the Sidak-corrected significance level 1 - (1 - alpha)^(1 / test_count).

Both parameterisations here preserve measure (Jacobian 1): the pdf is integrated
directly over the parameter cells.

Sampling routines that can fail (a BSDF that absorbs, a direction below the
horizon) return the null point (the zero vector on the sphere) for failed
samples. With ``defective=True`` those are counted in one extra cell, "no
sample", whose expected count is N (1 - integral of the pdf).
"""
from __future__ import annotations

import math
from typing import Callable

import drjit as dr
import numpy as np

from . import jit as jt

POOL_THRESHOLD = 5.0
"""Cells expected to hold fewer samples are pooled: the chi^2 approximation of
the statistic's distribution needs about 5 expected counts per cell."""

INTEGRAL_TOL = 1e-3
"""Allowed |integral of the pdf - 1|: 10x the error of the adaptive quadrature
below on pdfs with jumps (<= 1e-4, see test_chi2.py)."""

QUAD_TOL_ABS, QUAD_TOL_REL = 1e-8, 1e-5
"""A square's mass estimate is accepted when the refined estimate differs by less
than max(QUAD_TOL_ABS, QUAD_TOL_REL * mass) (probability, not counts)."""

MAX_DEPTH = 10
MAX_POINTS = 1 << 24
"""Refinement stops after MAX_DEPTH halvings, or before a level would evaluate more
than MAX_POINTS pdf values (the remaining error is then logged)."""


class PlanarDomain:
    """The rectangle ``bounds = ((x0, y0), (x1, y1))``, parameterised by itself."""

    def __init__(self, bounds=((-1.0, -1.0), (1.0, 1.0))):
        self.bounds = np.asarray(bounds, dtype=np.float64)
        if self.bounds.shape != (2, 2) or not np.all(self.bounds[1] > self.bounds[0]):
            raise ValueError(f"PlanarDomain: bounds must be ((x0, y0), (x1, y1)) with "
                             f"x1 > x0 and y1 > y0, got {bounds!r}")

    def aspect(self) -> float:
        """Width / height of the parameter rectangle (sets the histogram's shape)."""
        w, h = self.bounds[1] - self.bounds[0]
        return float(w / h)

    def to_params(self, p: jt.Array2f) -> jt.Array2f:
        return jt.Array2f(p)

    def from_params(self, xy: jt.Array2f) -> jt.Array2f:
        return xy

    def on_domain(self, p: jt.Array2f) -> jt.Bool:
        """Every point lies in the plane: only the bounds check applies."""
        return dr.full(jt.Bool, True, dr.width(p))

    def is_null(self, p: jt.Array2f) -> jt.Bool:
        """Planar samplers have no 'failed sample' value."""
        return dr.full(jt.Bool, False, dr.width(p))


class SphericalDomain:
    """Unit directions, parameterised by (phi, cos theta) in [-pi, pi] x [-1, 1].

    d(omega) = d(phi) d(cos theta), so cells of equal parameter area have equal
    solid angle.
    """

    UNIT_TOL = 1e-4
    """Allowed | |v|^2 - 1 |: float32 unit vectors are within ~1e-6."""

    def __init__(self):
        self.bounds = np.array([[-math.pi, -1.0], [math.pi, 1.0]])

    def aspect(self) -> float:
        """res x res cells of solid angle 4 pi / res^2."""
        return 1.0

    def to_params(self, v: jt.Array3f) -> jt.Array2f:
        return jt.Array2f(dr.atan2(v.y, v.x), v.z)

    def from_params(self, xy: jt.Array2f) -> jt.Array3f:
        sin_theta = dr.safe_sqrt(dr.fma(-xy.y, xy.y, 1))
        s, c = dr.sincos(xy.x)
        return jt.Array3f(c * sin_theta, s * sin_theta, xy.y)

    def on_domain(self, v: jt.Array3f) -> jt.Bool:
        return dr.abs(dr.squared_norm(v) - 1) <= self.UNIT_TOL

    def is_null(self, v: jt.Array3f) -> jt.Bool:
        """The zero vector marks a failed sample."""
        return (v.x == 0) & (v.y == 0) & (v.z == 0)


class ChiSquareTest:
    """Test ``sample_func`` against ``pdf_func`` on ``domain``.

    ``sample_func(u)`` maps uniform variates (``jt.Array2f``, or ``(jt.Float,
    jt.Array2f)`` for ``sample_dim=3``) to points of the domain; ``pdf_func(p)``
    gives the density (per unit parameter area) as a ``jt.Float``. The histogram
    has ``res`` rows and ``round(res * domain.aspect())`` columns; the pdf is
    integrated over each cell adaptively, from ``ires x ires`` Simpson squares up.

    After :meth:`run`: ``p_value``, ``messages`` (list of str), ``histogram`` and
    ``pdf`` (observed and expected counts per cell, numpy (rows, cols)),
    ``integral`` (of the pdf) and ``missing`` (count of failed samples).
    """

    def __init__(self, domain, sample_func: Callable, pdf_func: Callable, sample_dim: int = 2,
                 sample_count: int = 1_000_000, res: int = 101, ires: int = 4, seed: int = 0,
                 defective: bool = False):
        if sample_dim not in (2, 3):
            raise ValueError(f"ChiSquareTest: sample_dim must be 2 or 3, got {sample_dim}")
        if res < 1 or ires < 1 or sample_count < 1:
            raise ValueError(f"ChiSquareTest: res, ires and sample_count must be >= 1, "
                             f"got res={res}, ires={ires}, sample_count={sample_count}")
        self.domain = domain
        self.sample_func = sample_func
        self.pdf_func = pdf_func
        self.sample_dim = sample_dim
        self.sample_count = sample_count
        self.shape = (res, max(1, round(res * domain.aspect())))  # (rows: y, cols: x)
        self.ires = ires
        self.seed = seed
        self.defective = defective

        self.histogram: np.ndarray | None = None
        self.pdf: np.ndarray | None = None
        self.missing = 0
        self.integral = math.nan
        self.p_value = math.nan
        self.messages: list[str] = []
        self._failed = False

    # -- histogram of the samples -------------------------------------------------

    def _uniform_variates(self):
        rng = dr.rng(self.seed)
        u = [rng.random(jt.Float, self.sample_count) for _ in range(self.sample_dim)]
        if self.sample_dim == 2:
            return jt.Array2f(u[0], u[1])
        return u[0], jt.Array2f(u[1], u[2])

    def tabulate_histogram(self) -> None:
        p = self.sample_func(self._uniform_variates())
        xy = self.domain.to_params(p)
        null = self.domain.is_null(p)
        on_domain = self.domain.on_domain(p)
        dr.eval(xy, null, on_domain)
        xy = xy.numpy().astype(np.float64).reshape(2, -1)
        null = null.numpy().astype(bool)
        on_domain = on_domain.numpy().astype(bool)

        nan = ~np.all(np.isfinite(xy), axis=0) & ~null
        lo, hi = self.domain.bounds
        slack = 1e-5 * (hi - lo)[:, None]  # float32 rounding of samples on the boundary
        in_bounds = np.all((xy >= lo[:, None] - slack) & (xy <= hi[:, None] + slack), axis=0)
        outside = ~null & ~nan & ~(on_domain & in_bounds)

        if nan.any():
            self._fail(f"{nan.sum()} of {xy.shape[1]} samples are NaN or infinite")
        if outside.any():
            i = int(np.argmax(outside))
            self._fail(f"{outside.sum()} samples lie outside the domain "
                       f"(e.g. sample {i}, parameters {xy[:, i].tolist()})")
        self.missing = int(null.sum())
        if self.missing and not self.defective:
            self._fail(f"{self.missing} samples failed (null point), but the distribution "
                       f"was not declared defective")

        good = ~null & ~nan & ~outside
        rows, cols = self.shape
        t = (xy[:, good] - lo[:, None]) / (hi - lo)[:, None]
        ix = np.clip((t[0] * cols).astype(np.int64), 0, cols - 1)
        iy = np.clip((t[1] * rows).astype(np.int64), 0, rows - 1)
        self.histogram = np.bincount(iy * cols + ix, minlength=rows * cols) \
            .reshape(rows, cols).astype(np.float64)

    # -- expected counts from the pdf ---------------------------------------------

    def tabulate_pdf(self) -> None:
        """Integrate the pdf over every cell, adaptively.

        Each cell starts as ires x ires squares. A square's mass is estimated by
        Simpson's rule on it (S1, 3x3 nodes) and on its four quarters (S4, 5x5
        nodes); where |S4 - S1| exceeds the tolerance the quarters are refined in
        turn, else S4 is kept. Nodes include the squares' edges, so a jump of the
        pdf between any two neighbouring nodes makes S1 and S4 differ: jumps (a
        cone's rim, a triangle's edge) are followed down to small squares, smooth
        pdfs are accepted at once (Simpson is exact for bicubics).
        """
        rows, cols = self.shape
        lo, hi = self.domain.bounds
        k = self.ires
        w0, h0 = (hi - lo) / (cols * k, rows * k)  # the initial squares
        # The initial squares' 5x5 nodes share a grid (4 intervals per square side).
        gx = lo[0] + np.arange(4 * cols * k + 1) * (w0 / 4)
        gy = lo[1] + np.arange(4 * rows * k + 1) * (h0 / 4)
        x, y = np.meshgrid(gx, gy)
        f = self._density(x.ravel(), y.ravel()).reshape(x.shape)
        nodes = np.lib.stride_tricks.sliding_window_view(f, (5, 5))[::4, ::4]
        s1, s4 = (s.ravel() for s in _simpson_pair(nodes, w0 * h0))

        sy, sx = np.divmod(np.arange(rows * k * cols * k), cols * k)
        cell = (sy // k) * cols + sx // k
        x0, y0 = lo[0] + sx * w0, lo[1] + sy * h0
        w, h = np.full(x0.size, w0), np.full(x0.size, h0)

        mass = np.zeros(rows * cols)
        for depth in range(MAX_DEPTH + 1):
            if depth > 0:
                s1, s4 = self._simpson(x0, y0, w, h)
            err = np.abs(s4 - s1)
            done = err <= np.maximum(QUAD_TOL_ABS, QUAD_TOL_REL * np.abs(s4))
            if depth == MAX_DEPTH or 4 * 25 * np.count_nonzero(~done) > MAX_POINTS:
                if not done.all():
                    self._log(f"quadrature stopped at depth {depth}: {np.count_nonzero(~done)}"
                              f" squares above tolerance, estimated error {err[~done].sum():.3g}")
                done[:] = True
            np.add.at(mass, cell[done], s4[done])
            if done.all():
                break
            # Split the others into their quarters.
            x0, y0, w, h, cell = (a[~done] for a in (x0, y0, w, h, cell))
            x0 = (x0[:, None] + w[:, None] * np.array([0, 0.5, 0, 0.5])).ravel()
            y0 = (y0[:, None] + h[:, None] * np.array([0, 0, 0.5, 0.5])).ravel()
            w, h, cell = np.repeat(w / 2, 4), np.repeat(h / 2, 4), np.repeat(cell, 4)
        self.pdf = mass.reshape(rows, cols) * self.sample_count

    def _simpson(self, x0, y0, w, h) -> tuple[np.ndarray, np.ndarray]:
        """(S1, S4) of the pdf on each rectangle [x0, x0 + w] x [y0, y0 + h]."""
        t = np.linspace(0.0, 1.0, 5)
        x = x0[:, None, None] + w[:, None, None] * t[None, None, :]
        y = y0[:, None, None] + h[:, None, None] * t[None, :, None]
        x, y = np.broadcast_arrays(x, y)  # (K, 5 [y], 5 [x])
        f = self._density(x.ravel(), y.ravel()).reshape(x.shape)
        return _simpson_pair(f, w * h)

    def _density(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The pdf at parameters (x, y); negative or non-finite values are reported
        and replaced by 0."""
        p = self.domain.from_params(jt.Array2f(x, y))
        density = jt.Float(self.pdf_func(p)).numpy().astype(np.float64)
        density = np.broadcast_to(density, x.shape)
        bad = ~np.isfinite(density) | (density < 0)
        if bad.any():
            i = int(np.argmax(bad))
            self._fail(f"pdf is negative or not finite at {bad.sum()} quadrature points "
                       f"(e.g. {density[i]} at parameters ({x[i]:.6g}, {y[i]:.6g}))")
            density = np.where(bad, 0.0, density)
        return density

    # -- the test -----------------------------------------------------------------

    def run(self, test_count: int = 1, significance: float = 0.01) -> bool:
        """True when the samples are consistent with the pdf, at level ``significance``
        Sidak-corrected for ``test_count`` tests."""
        if self.histogram is None:
            self.tabulate_histogram()
        if self.pdf is None:
            self.tabulate_pdf()
        n = self.sample_count
        self.integral = float(self.pdf.sum() / n)
        self._log(f"pdf integral = {self.integral:.6f}, samples binned = "
                  f"{self.histogram.sum() / n:.6f}, failed = {self.missing / n:.6f} of {n}")

        if self.integral > 1 + INTEGRAL_TOL:
            self._fail(f"pdf integrates to {self.integral:.6f} > 1")
        elif not self.defective and self.integral < 1 - INTEGRAL_TOL:
            self._fail(f"pdf integrates to {self.integral:.6f} < 1 (pass defective=True "
                       f"if the sampler may fail)")

        observed, expected = self.histogram.ravel(), self.pdf.ravel()
        if self.defective:  # the "no sample" cell
            observed = np.append(observed, self.missing)
            expected = np.append(expected, n * max(0.0, 1.0 - self.integral))

        impossible = (expected == 0) & (observed > 0)
        if impossible.any():
            self._fail(f"{int(observed[impossible].sum())} samples in "
                       f"{impossible.sum()} cells where the pdf is 0")

        stat, dof, pooled = chi2_statistic(observed, expected, POOL_THRESHOLD)
        if pooled:
            self._log(f"pooled {pooled} cells with expected count < {POOL_THRESHOLD}")
        if dof < 1:
            self._fail(f"too few degrees of freedom ({dof})")
            return False
        self.p_value = chi2_sf(stat, dof)
        alpha = 1 - (1 - significance) ** (1 / test_count)
        self._log(f"chi^2 = {stat:.2f}, dof = {dof}, p-value = {self.p_value:.4g}, "
                  f"significance level = {alpha:.4g}")
        if self._failed:
            return False
        if not self.p_value >= alpha:
            self._fail("rejected: the samples do not follow the pdf")
            return False
        return True

    def _log(self, msg: str) -> None:
        self.messages.append(msg)

    def _fail(self, msg: str) -> None:
        self._failed = True
        self.messages.append("FAIL: " + msg)


SIMPSON_WHOLE = np.array([1.0, 0.0, 4.0, 0.0, 1.0]) / 6.0  # Simpson on nodes 0, 2, 4
SIMPSON_HALVES = np.array([1.0, 4.0, 2.0, 4.0, 1.0]) / 12.0  # Simpson on each half


def _simpson_pair(f: np.ndarray, area) -> tuple[np.ndarray, np.ndarray]:
    """Simpson estimates of the mass of rectangles from their 5x5 node values
    f[..., y, x]: (S1 on the whole, S4 = sum over the four quarters)."""
    s1 = np.einsum("...ij,i,j->...", f, SIMPSON_WHOLE, SIMPSON_WHOLE)
    s4 = np.einsum("...ij,i,j->...", f, SIMPSON_HALVES, SIMPSON_HALVES)
    return s1 * area, s4 * area


def chi2_statistic(observed: np.ndarray, expected: np.ndarray,
                   pool_threshold: float) -> tuple[float, int, int]:
    """Pearson's statistic sum (O - E)^2 / E, pooling low-expectation cells.

    Cells are visited by increasing E; those with E < ``pool_threshold`` are
    merged into groups until a group's E reaches the threshold (a final short
    group joins the next cell). Cells with O = E = 0 are ignored. Returns
    (statistic, degrees of freedom = groups - 1, number of cells pooled).
    """
    keep = (expected > 0) | (observed > 0)
    order = np.argsort(expected[keep], kind="stable")
    e, o = expected[keep][order], observed[keep][order]
    small = int(np.searchsorted(e, pool_threshold))  # e[:small] < threshold

    groups_e, groups_o = [], []
    acc_e = acc_o = 0.0
    for i in range(small):
        acc_e += e[i]
        acc_o += o[i]
        if acc_e >= pool_threshold:
            groups_e.append(acc_e)
            groups_o.append(acc_o)
            acc_e = acc_o = 0.0
    e_rest, o_rest = e[small:].copy(), o[small:].copy()
    if acc_e > 0 or acc_o > 0:
        if e_rest.size:
            e_rest[0] += acc_e
            o_rest[0] += acc_o
        elif groups_e:
            groups_e[-1] += acc_e
            groups_o[-1] += acc_o
        else:
            groups_e.append(acc_e)
            groups_o.append(acc_o)
    e_all = np.concatenate([groups_e, e_rest])
    o_all = np.concatenate([groups_o, o_rest])
    with np.errstate(divide="ignore"):
        stat = float(np.sum((o_all - e_all) ** 2 / e_all))
    return stat, e_all.size - 1, small


def chi2_sf(x: float, dof: int) -> float:
    """P(X >= x) for X ~ chi^2(dof): the regularised upper incomplete gamma Q(dof/2, x/2)."""
    if dof < 1:
        raise ValueError(f"chi2_sf: dof must be >= 1, got {dof}")
    return _gamma_q(0.5 * dof, 0.5 * x)


def _gamma_q(a: float, x: float) -> float:
    """Q(a, x) = Gamma(a, x) / Gamma(a): power series of P below x = a + 1, else
    Legendre's continued fraction (modified Lentz), as in Numerical Recipes 6.2."""
    if not math.isfinite(x):
        return 0.0 if x > 0 else math.nan
    if x <= 0:
        return 1.0
    log_prefactor = -x + a * math.log(x) - math.lgamma(a)  # log(x^a e^-x / Gamma(a))
    eps, tiny, max_iter = 1e-15, 1e-300, 100_000
    if x < a + 1:
        # P(a, x) = x^a e^-x / Gamma(a+1) * sum_n x^n / ((a+1)...(a+n))
        term = total = 1.0 / a
        for k in range(1, max_iter):
            term *= x / (a + k)
            total += term
            if abs(term) < abs(total) * eps:
                break
        return max(0.0, 1.0 - total * math.exp(log_prefactor))
    # Q(a, x) = x^a e^-x / Gamma(a) * 1/(x+1-a - 1(1-a)/(x+3-a - 2(2-a)/(x+5-a - ...)))
    b = x + 1 - a
    c, d = 1 / tiny, 1 / b
    h = d
    for k in range(1, max_iter):
        an = -k * (k - a)
        b += 2
        d = an * d + b
        d = d if abs(d) > tiny else tiny
        c = b + an / c
        c = c if abs(c) > tiny else tiny
        d = 1 / d
        h *= d * c
        if abs(d * c - 1) < eps:
            break
    return h * math.exp(log_prefactor)
