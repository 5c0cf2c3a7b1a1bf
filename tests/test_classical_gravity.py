"""Gravity (validation.md §4): hanging cantilever conveying air, standing cantilever buckling.

* Hanging, β = 0.23e-3, γ = 61.1 (lit, P98 Table 3.4: u_cf = 6.15, ω_cf = 21.3).  Collocation
  and a 40-mode Galerkin expansion agree on u_cf = 6.144720, ω_cf = 21.2932 (to 1e-6).  The
  printed 6.15 is 0.53 units of its last digit away; γ is itself printed to 3 digits and
  du_cf/dγ = 0.028, so the reference is consistent with γ ∈ [61.11, 61.15): the tolerance is
  half a unit of the last digit of u_cf plus the effect of half a unit of the last digit of γ.
* Standing (γ < 0): the beam buckles under its own weight at γ = −(9/4) j²_{−1/3,1} = −7.8373
  (exact, Bessel zero).
"""

import math

import numpy as np
from scipy.optimize import brentq
from scipy.special import jv

from flexitube.stability.classical import ClassicalModel, ClassicalPipe, stability
from flexitube.stability.critical import stability_map
from flexitube.stability.galerkin import galerkin_omega


def test_hanging_cantilever_air():
    res = stability(ClassicalPipe(beta=0.23e-3, gamma=61.1), u_max=8.0)
    assert res.kind == "flutter"
    lo = stability(ClassicalPipe(beta=0.23e-3, gamma=61.05), u_max=8.0)
    hi = stability(ClassicalPipe(beta=0.23e-3, gamma=61.15), u_max=8.0)
    du = max(abs(hi.u_cr - res.u_cr), abs(res.u_cr - lo.u_cr))  # half a unit of γ's digit
    dw = max(abs(hi.omega_cr - res.omega_cr), abs(res.omega_cr - lo.omega_cr))
    assert abs(res.u_cr - 6.15) <= 0.005 + du
    assert abs(res.omega_cr - 21.3) <= 0.05 + dw
    assert abs(res.u_cr - 6.144720) < 1e-6


def test_hanging_second_method():
    pipe = ClassicalPipe(beta=0.23e-3, gamma=61.1)

    def spec(u):
        w = galerkin_omega(pipe, u, modes=40)
        return w[np.abs(w) < 3000]

    g = stability_map(spec, 6.4, u_min=5.9, du=0.05, xtol=1e-10)
    c = stability(pipe, u_max=6.4)
    assert abs(g.u_cr - c.u_cr) < 1e-6
    assert abs(g.omega_cr - c.omega_cr) < 1e-4


def test_gravity_stabilises_hanging_pipe():
    base = stability(ClassicalPipe(beta=0.23e-3), u_max=8.0).u_cr
    assert base < stability(ClassicalPipe(beta=0.23e-3, gamma=10.0), u_max=8.0).u_cr


def _gamma_critical(n=24):
    """γ at which K(u = 0) is singular: the lowest ω² of the beam under its weight crosses 0."""

    def lowest_omega2(g):
        w = ClassicalModel(ClassicalPipe(gamma=g), n).omega(0.0)
        mu = (w * w).real  # ω² real: the undamped u = 0 problem is solved in μ = ω² exactly
        return mu[np.argmin(np.abs(mu))]

    return brentq(lowest_omega2, -7.9, -7.8, xtol=1e-14)


def test_standing_cantilever_buckles_bessel():
    j = brentq(lambda x: jv(-1.0 / 3.0, x), 1.5, 2.2, xtol=1e-15)
    exact = -2.25 * j * j
    assert abs(exact + 7.837) < 0.5e-3  # validation.md: −7.837
    # n = 24 resolves this smooth mode far below round-off; what is left is the round-off of
    # the near-zero eigenvalue (~n⁸ε relative to ‖K‖), erratic in n and machine-dependent:
    # 1e-9 … 2.3e-8 for n = 18 … 26 and 8.6e-8 at n = 28 on AMD EPYC / OpenBLAS 0.3.31,
    # < 1e-8 at n = 24 on the Intel Xeon. 2e-7 (2.6e-8 relative) bounds it with a margin.
    assert abs(_gamma_critical() - exact) < 2e-7


def test_standing_cantilever_stability_map():
    # just above the critical weight: stable at u = 0, below it: divergence at u = 0
    ok = stability(ClassicalPipe(beta=0.2, gamma=-7.83), u_max=6.0)
    assert ok.u_cr > 4.0 and ok.kind == "flutter"
    bad = stability(ClassicalPipe(beta=0.2, gamma=-7.85), u_max=6.0)
    assert bad.u_cr == 0.0 and bad.kind == "divergence"


def test_standing_buckled_pipe_restabilised_by_flow():
    # the follower-type u² load removes the divergence at a small u (a window opens), confirmed
    # by the Galerkin method to 1e-5
    pipe = ClassicalPipe(beta=0.2, gamma=-10.0)
    res = stability(pipe, u_max=6.0)
    assert res.u_cr == 0.0 and res.kind == "divergence"
    assert len(res.windows) == 1

    def spec(u):
        w = galerkin_omega(pipe, u, modes=40)
        return w[np.abs(w) < 3000]

    g = stability_map(spec, 6.0, du=0.1)
    a, b = res.windows[0]
    assert abs(g.windows[0][0] - a) < 1e-5 and abs(g.windows[0][1] - b) < 1e-5
    assert math.isclose(a, 1.79717, abs_tol=1e-4)


def test_much_heavier_standing_pipe_still_diverges_at_rest():
    # any weight beyond the Bessel value buckles the column at u = 0; at γ = −2000 and −3000
    # the buckled modes are short (κ ~ |γ|^(1/2) near the clamp) and need a Chebyshev degree
    # above 48, which the automatic resolution now takes (it said "stable" at 48)
    for gamma in (-2000.0, -3000.0):
        res = stability(ClassicalPipe(beta=0.2, gamma=gamma), u_max=20.0)
        assert res.u_cr == 0.0 and res.kind == "divergence", gamma


def test_groups_beyond_the_collocation_are_refused():
    import pytest

    from flexitube.errors import ParameterError

    with pytest.raises(ParameterError, match=r"^gamma: must be in \[-10000.0, 10000.0\]"):
        ClassicalPipe(beta=0.2, gamma=-1e308)
    # within each group's range, but together beyond what degree 200 resolves
    for pipe, u_max, name in ((ClassicalPipe(beta=0.2, gamma=-9000.0), 60.0, "gamma"),
                              (ClassicalPipe(beta=0.2, tension=9000.0), 60.0, "tension"),
                              (ClassicalPipe(beta=0.2), 1e308, "u_max")):
        with pytest.raises(ParameterError, match=f"^{name}.*too large for the collocation"):
            stability(pipe, u_max=u_max)
