"""Damping terms: Kelvin–Voigt α and external σ (closed forms at u = 0 / β = 0, trends).

At u = 0 (and for pinned–pinned at β = 0 for any u) the modes are beam modes, C is diagonal in
them, and λ² + c_n λ + k_n = 0 gives Im ω = c_n/2 exactly (c_n = σ + α λ_n⁴): checked to
1e-8.  Flutter thresholds with damping are cross-checked with the Galerkin method.
"""

import math

import numpy as np
import pytest

from flexitube.stability.classical import ClassicalModel, ClassicalPipe, stability
from flexitube.stability.critical import stability_map
from flexitube.stability.galerkin import galerkin_omega


@pytest.mark.parametrize("bc", ["clamped-free", "pinned-pinned", "clamped-clamped",
                                "clamped-pinned"])
def test_external_damping_shift(bc):
    sigma = 0.7
    w0 = ClassicalModel(ClassicalPipe(bc=bc), 30).omega(0.0)
    w = ClassicalModel(ClassicalPipe(bc=bc, sigma=sigma), 30).omega(0.0)
    w, w0 = np.sort(w[w.real > 0].real), np.sort(w0[w0.real > 0].real)
    wfull = ClassicalModel(ClassicalPipe(bc=bc, sigma=sigma), 30).omega(0.0)
    np.testing.assert_allclose(wfull.imag, sigma / 2, atol=1e-8)
    # rtol 1e-8: round-off on the cantilever's first eigenvalue is ~1e-9 (test_classical_beams)
    np.testing.assert_allclose(w[:4], np.sqrt(w0[:4] ** 2 - sigma**2 / 4), rtol=1e-8)


def test_kelvin_voigt_cantilever_u0():
    alpha = 1e-3
    w = ClassicalModel(ClassicalPipe(alpha=alpha), 30).omega(0.0)
    w = w[w.real > 0]
    w = w[np.argsort(w.real)][:3]
    lam = np.array([1.8751040687119611, 4.694091132974175, 7.854757438237613])
    c = alpha * lam**4
    # eigenvalue round-off is relative to |ω| (~1e-9 |ω| here), also for the small Im ω
    np.testing.assert_allclose(w.imag, c / 2, atol=1e-9 * np.abs(w).max(), rtol=0)
    np.testing.assert_allclose(w.real, np.sqrt(lam**4 - c**2 / 4), rtol=1e-8)


@pytest.mark.parametrize("u", [0.0, 2.0])
def test_pinned_pinned_beta0_damped_closed_form(u):
    alpha, sigma = 2e-4, 0.3
    w = ClassicalModel(ClassicalPipe(bc="pinned-pinned", alpha=alpha, sigma=sigma), 30).omega(u)
    w = w[w.real > 0]
    w = w[np.argsort(w.real)][:3]
    k = (np.arange(1, 4) * math.pi) ** 2
    kn, cn = k * k - u * u * k, alpha * k * k + sigma
    np.testing.assert_allclose(w.imag, cn / 2, atol=1e-9 * np.abs(w).max(), rtol=0)
    np.testing.assert_allclose(w.real, np.sqrt(kn - cn**2 / 4), rtol=1e-8)


def test_ziegler_paradox_kelvin_voigt_beta0():
    # Beck's column with vanishing internal damping flutters at u² ≈ 10.94 (Ziegler's
    # destabilisation paradox), far below the undamped 20.05; independent Galerkin check
    for alpha in (1e-4, 1e-5):
        res = stability(ClassicalPipe(beta=0.0, alpha=alpha), u_max=6.0)
        assert abs(res.u_cr**2 - 10.94) < 0.01
        assert res.u_cr < 4.4778 - 1.0
    pipe = ClassicalPipe(beta=0.0, alpha=1e-4)

    def spec(u):
        w = galerkin_omega(pipe, u, modes=30)
        return w[np.abs(w) < 3000]

    g = stability_map(spec, 3.5, u_min=3.0, du=0.05, xtol=1e-10)
    assert abs(g.u_cr - stability(pipe, u_max=6.0).u_cr) < 5e-6


def test_external_damping_trend_and_continuity():
    base = stability(ClassicalPipe(beta=0.2), u_max=8.0).u_cr
    prev = base
    for sigma in (1e-6, 0.1, 0.5, 1.0):
        u = stability(ClassicalPipe(beta=0.2, sigma=sigma), u_max=8.0).u_cr
        assert u >= prev - 1e-9  # external damping stabilises the β = 0.2 cantilever
        prev = u
    assert abs(stability(ClassicalPipe(beta=0.2, sigma=1e-6), u_max=8.0).u_cr - base) < 1e-5
