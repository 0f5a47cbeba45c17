"""Real roots of the polynomials that ray-surface tests solve, lane by lane."""
from __future__ import annotations

import drjit as dr


def solve_quadratic(a, b, c):
    """Real roots x0 <= x1 of a x² + b x + c = 0 and whether there are any (Mitsuba's
    math::solve_quadratic): the root of larger magnitude as q / a with
    q = -(b + sign(b) sqrt(b² - 4ac)) / 2, the other as c / q; a = 0 is solved as linear."""
    linear = a == 0
    x_lin = -c / b
    disc = dr.fma(b, b, -4.0 * a * c)
    q = -0.5 * (b + dr.copysign(dr.sqrt(dr.select(disc > 0, disc, 0.0)), b))
    x0, x1 = q / a, c / q
    lo, hi = dr.select(x0 < x1, x0, x1), dr.select(x0 < x1, x1, x0)
    found = (~linear & (disc >= 0)) | (linear & (b != 0))
    return found, dr.select(linear, x_lin, lo), dr.select(linear, x_lin, hi)
