"""Closed forms of the classical model used as references (validation.md §1–4).

All dimensionless (Païdoussis groups).  Each function solves an exact characteristic equation
by bracketing and Brent's method, independently of the collocation solver:

* :func:`beam_lambdas` -- λ_n of the four beams (1 ± cos λ cosh λ = 0, sin λ = 0,
  tan λ = tanh λ);
* :func:`clamped_pinned_divergence` -- u = tan u;
* :func:`beck_critical` -- Beck's follower-load column (β = 0 cantilever): the double root of the
  determinant of φ'''' + u²φ'' = ω²φ with φ(0) = φ'(0) = φ''(1) = φ'''(1) = 0;
* :func:`standing_buckling_gamma` -- self-weight buckling of the standing cantilever,
  γ = −(9/4) j²₋₁/₃,₁ (Greenhill; j the first zero of J₋₁/₃).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq, fsolve
from scipy.special import jv

from flexitube.errors import ParameterError

__all__ = ["beam_lambdas", "beck_critical", "clamped_pinned_divergence",
           "standing_buckling_gamma"]


def beam_lambdas(bc: str, count: int = 3) -> np.ndarray:
    """The first ``count`` roots λ_n (ω_n = λ_n²) of the beam with boundary conditions ``bc``."""
    if bc == "pinned-pinned":
        return math.pi * np.arange(1, count + 1, dtype=float)
    eqs = {
        # bounded forms: divide by cosh λ
        "clamped-free": (lambda x: math.cos(x) + 1.0 / math.cosh(x), 0.5),
        "clamped-clamped": (lambda x: math.cos(x) - 1.0 / math.cosh(x), 1.5),
        "clamped-pinned": (lambda x: math.sin(x) - math.cos(x) * math.tanh(x), 1.25),
    }
    if bc not in eqs:
        raise ParameterError("bc", "one of clamped-free, pinned-pinned, clamped-clamped, "
                             "clamped-pinned", bc)
    f, shift = eqs[bc]
    out = []
    for j in range(1, count + 1):
        c = (j - 1 + shift) * math.pi
        a, b = c - 0.45 * math.pi, c + 0.45 * math.pi
        out.append(brentq(f, a, b, xtol=1e-15))
    return np.array(out)


def clamped_pinned_divergence() -> float:
    """Divergence speed of the clamped–pinned pipe: the root of u = tan u in (π, 3π/2)."""
    return brentq(lambda u: math.tan(u) - u, math.pi + 0.1, 1.5 * math.pi - 1e-9, xtol=1e-15)


def _beck_det(u: float, w: float) -> float:
    d = math.sqrt(u**4 + 4 * w * w)
    a, b = math.sqrt((d - u * u) / 2), math.sqrt((d + u * u) / 2)
    ch, sh, c, s = math.cosh(a), math.sinh(a), math.cos(b), math.sin(b)
    return ((a * a * ch + b * b * c) * (a**3 * ch + a * b * b * c)
            - (a * a * sh + a * b * s) * (a**3 * sh - b**3 * s)) / ch**2


def beck_critical() -> tuple[float, float]:
    """(u_c, ω_c) of Beck's column: the two lowest ω of the β = 0 cantilever coalesce.

    u_c is the largest u below which two roots ω < 15 of the determinant exist (bisection),
    then (u_c, ω_c) are polished as the double root (F = ∂F/∂ω = 0).  u_c² = 20.051,
    ω_c = 11.0156.
    """

    def roots(u):
        grid = np.linspace(1.0, 15.0, 300)
        vals = [_beck_det(u, w) for w in grid]
        return [brentq(lambda w: _beck_det(u, w), a, b, xtol=1e-14)
                for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True)
                if fa * fb < 0][:2]

    lo, hi = 4.4, 4.5
    for _ in range(55):
        mid = 0.5 * (lo + hi)
        if len(roots(mid)) == 2:
            lo = mid
        else:
            hi = mid
    r = roots(lo)
    h = 1e-6
    sol = fsolve(lambda x: [_beck_det(x[0], x[1]),
                            (_beck_det(x[0], x[1] + h) - _beck_det(x[0], x[1] - h)) / (2 * h)],
                 [lo, 0.5 * (r[0] + r[1])], xtol=1e-13)
    return float(sol[0]), float(sol[1])


def standing_buckling_gamma() -> float:
    """γ < 0 at which the standing cantilever buckles under its weight at u = 0: −(9/4) j²."""
    j = brentq(lambda x: jv(-1.0 / 3.0, x), 1.5, 2.2, xtol=1e-15)
    return -2.25 * j * j
