"""Cantilever flutter, the garden hose (validation.md §3), γ = α = σ = k = 0.

Reference digits: u_cf to 5 significant digits and ω_cf to 4 ("comp"), compared to half a unit
in the last printed digit.  Two entries of validation.md are wrong and tested against
independent computations instead (see the notes in the tests):

* β = 0: ω_cf is 11.0156 (exact characteristic equation of Beck's column), not 11.05;
* β = 1e-6: u_cf is 4.19025 (collocation and Galerkin agree to 1e-7), not 4.1908.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq, fsolve

from flexitube.stability.classical import ClassicalModel, ClassicalPipe, stability
from flexitube.stability.critical import stability_map
from flexitube.stability.galerkin import galerkin_omega

TABLE = {0.1: (4.7499, 14.22), 0.2: (5.5914, 13.71), 0.5: (9.3224, 26.50)}


def half_ulp(ref: float, digits: int) -> float:
    return 0.5 * 10.0 ** (math.floor(math.log10(abs(ref))) - digits + 1)


@pytest.mark.parametrize("beta", sorted(TABLE))
def test_table_beta_positive(beta):
    u_ref, w_ref = TABLE[beta]
    res = stability(ClassicalPipe(beta=beta), u_max=12.0)
    assert res.kind == "flutter"
    assert abs(res.u_cr - u_ref) <= half_ulp(u_ref, 5)
    assert abs(res.omega_cr - w_ref) <= half_ulp(w_ref, 4)
    assert res.windows == []


def _beck_exact():
    """(u_c, ω_c) of Beck's column: double root of the clamped–free determinant of
    φ'''' + u²φ'' = ω²φ (coalescence of the two lowest modes)."""

    def F(u, w):
        d = math.sqrt(u**4 + 4 * w * w)
        a, b = math.sqrt((d - u * u) / 2), math.sqrt((d + u * u) / 2)
        ch, sh, c, s = math.cosh(a), math.sinh(a), math.cos(b), math.sin(b)
        return ((a * a * ch + b * b * c) * (a**3 * ch + a * b * b * c)
                - (a * a * sh + a * b * s) * (a**3 * sh - b**3 * s)) / ch**2

    def roots(u):  # the two lowest ω² roots merge at u_c
        grid = np.linspace(1.0, 30.0, 600)
        vals = [F(u, w) for w in grid]
        return [brentq(lambda w: F(u, w), a, b, xtol=1e-14)
                for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True)
                if fa * fb < 0][:2]

    # u_c: largest u where the two lowest roots still exist (bisection on "two roots below 15")
    lo, hi = 4.4, 4.5
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        r = roots(mid)
        if len(r) == 2 and r[1] < 15.0:
            lo = mid
        else:
            hi = mid
    r = roots(lo)
    sol = fsolve(lambda x: [F(x[0], x[1]), (F(x[0], x[1] + 1e-6) - F(x[0], x[1] - 1e-6)) / 2e-6],
                 [lo, 0.5 * (r[0] + r[1])], xtol=1e-13)
    return float(sol[0]), float(sol[1])


def test_beck_column_beta_zero():
    # NOTE validation.md §3 prints ω_cf = 11.05 at β = 0; the exact double root of Beck's
    # characteristic equation gives 11.0156 (model.md §7A prints 11.016): 11.05 is a slip.
    u_c, w_c = _beck_exact()
    assert abs(u_c * u_c - 20.05) <= 0.005  # lit: u² = 20.05
    assert abs(u_c - 4.4778) <= half_ulp(4.4778, 5)
    res = stability(ClassicalPipe(beta=0.0), u_max=6.0)
    assert res.kind == "flutter"
    assert abs(res.u_cr - u_c) < 1e-7
    # at a coalescence ω is a double eigenvalue (ε^{1/2}-sensitive); the cluster mean is used
    assert abs(res.omega_cr - w_c) < 1e-4
    assert abs(res.omega_cr - 11.016) <= 0.5e-3


def test_beck_neutral_below_coalescence():
    # β = 0, no damping: every mode exactly neutral (real ω) below u_c
    m = ClassicalModel(ClassicalPipe(beta=0.0), 30)
    for u in (0.5, 2.0, 4.0, 4.47):
        assert np.all(m.omega(u).imag == 0.0)


def test_destabilisation_paradox():
    # NOTE validation.md §3 suggests "β = 1e-6 → 4.1908"; collocation (n = 24 … 40) and a
    # Galerkin expansion in 40 beam modes both give 4.190246 (±1e-7): the printed 4.1908 is
    # off by 5.5e-4.  The qualitative claim (≈ 4.19, ω ≈ 14.6, far below Beck's 4.4778) holds.
    res = stability(ClassicalPipe(beta=1e-6), u_max=6.0)
    assert res.kind == "flutter"
    assert abs(res.u_cr - 4.190246) < 2e-6
    assert abs(res.omega_cr - 14.6) < 0.05
    assert res.u_cr < 4.4778 - 0.28
    # the limit β → 0⁺ is approached continuously (O(β^{1/2})), β = 0 itself is not
    u8 = stability(ClassicalPipe(beta=1e-8), u_max=6.0, du=0.1).u_cr
    assert abs(u8 - res.u_cr) < 1e-4


def test_paradox_value_second_method():
    pipe = ClassicalPipe(beta=1e-6)

    def spec(u):
        w = galerkin_omega(pipe, u, modes=40)
        return w[np.abs(w) < 3000]

    res = stability_map(spec, 4.4, u_min=4.0, du=0.05, xtol=1e-10)
    assert abs(res.u_cr - 4.190246) < 2e-6


@pytest.mark.parametrize("beta", [0.2, 0.5])
def test_galerkin_agrees(beta):
    # Galerkin in 30 beam modes converges algebraically: agreement to ~1e-5 is expected
    pipe = ClassicalPipe(beta=beta)

    def spec(u):
        w = galerkin_omega(pipe, u, modes=30)
        return w[np.abs(w) < 3000]

    u_ref, _ = TABLE[beta]
    g = stability_map(spec, u_ref + 0.3, u_min=u_ref - 0.3, du=0.05, xtol=1e-10)
    c = stability(pipe, u_max=u_ref + 0.3)
    assert abs(g.u_cr - c.u_cr) < 2e-5
    assert abs(g.omega_cr - c.omega_cr) < 2e-3


def test_s_segments_have_restabilisation_windows():
    # validation.md §3: S-shaped segments near β ≈ 0.30, 0.69, 0.92 (lit): loss, regain, loss
    for beta, (lo, hi) in {0.295: (7.0, 8.4), 0.67: (10.0, 13.0), 0.90: (14.0, 17.5)}.items():
        res = stability(ClassicalPipe(beta=beta), u_max=hi)
        assert res.kind == "flutter"
        assert len(res.windows) == 1, (beta, res.windows)
        a, b = res.windows[0]
        assert lo < res.u_cr < a < b < hi
    # and the jumps of u_cr across them (near β = 0.69 from ≈ 11 to ≈ 12.8, model.md §7A)
    below = stability(ClassicalPipe(beta=0.69), u_max=14).u_cr
    above = stability(ClassicalPipe(beta=0.70), u_max=14).u_cr
    assert 10.5 < below < 11.2 and 12.5 < above < 13.0


def test_mode_shapes_at_flutter():
    m = ClassicalModel(ClassicalPipe(beta=0.2), 30)
    omega, shapes = m.modes(5.5914043788)
    j = int(np.argmin(np.abs(omega - 13.7147)))
    assert abs(omega[j].imag) < 1e-6
    phi = shapes[:, j]
    assert abs(phi[0]) < 1e-12  # clamped
    assert np.max(np.abs(phi)) == pytest.approx(1.0)
    # flutter: travelling-wave character, Im φ not proportional to Re φ
    assert np.linalg.matrix_rank(np.stack([phi.real, phi.imag]), tol=1e-3) == 2
