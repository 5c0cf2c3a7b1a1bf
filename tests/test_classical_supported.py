"""Supported pipes (validation.md §2): divergence speeds, β = 0 closed form, tabulated ω.

Divergence speeds are exact (π, 2π, u = tan u); the collocation finds them to ~1e-9, compared
with 1e-8.  The pinned–pinned β = 0 closed form ω_n = nπ(n²π² − u²)^{1/2} is exact (rtol 1e-9).
The β = 0.1 frequencies are printed with 5 significant digits ("comp"): compared to half a unit
in the last digit, except one value that is misprinted (see below).
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from flexitube.stability.classical import ClassicalModel, ClassicalPipe, stability
from flexitube.stability.galerkin import galerkin_omega

U_CP = brentq(lambda u: math.tan(u) - u, math.pi + 0.1, 1.5 * math.pi - 1e-9, xtol=1e-15)


@pytest.mark.parametrize("beta", [0.0, 0.1, 0.5, 0.9])
@pytest.mark.parametrize(
    "bc,u_div", [("pinned-pinned", math.pi), ("clamped-clamped", 2 * math.pi),
                 ("clamped-pinned", U_CP)]
)
def test_divergence_independent_of_beta(bc, u_div, beta):
    res = stability(ClassicalPipe(bc=bc, beta=beta), u_max=u_div + 0.5, du=0.1)
    assert res.kind == "divergence"
    assert res.omega_cr == 0.0
    assert abs(res.u_cr - u_div) < 1e-8
    assert abs(U_CP - 4.49341) < 0.5e-5  # validation.md prints 4.49341


@pytest.mark.parametrize("bc,u_div", [("pinned-pinned", math.pi), ("clamped-clamped", 2 * math.pi),
                                      ("clamped-pinned", U_CP)])
def test_divergence_speeds_from_stiffness(bc, u_div):
    m = ClassicalModel(ClassicalPipe(bc=bc), 30)
    assert abs(m.divergence_speeds(u_div + 0.1)[0] - u_div) < 1e-9


@pytest.mark.parametrize("u", [0.0, 1.0, 2.0, 3.0])
def test_pinned_pinned_beta0_closed_form(u):
    w = ClassicalModel(ClassicalPipe(bc="pinned-pinned"), 30).omega(u)
    w = np.sort(w[w.real > 0].real)[:4]
    n = np.arange(1, 5)
    exact = n * math.pi * np.sqrt(n**2 * math.pi**2 - u**2)
    np.testing.assert_allclose(w, exact, rtol=1e-9)


# validation.md §2, β = 0.1, two lowest frequencies (comp, 5 significant digits)
PP_TABLE = {1.0: (9.3469, 38.985), 2.0: (7.5789, 37.468), 3.0: (2.8985, 34.808)}


@pytest.mark.parametrize("u", sorted(PP_TABLE))
def test_pinned_pinned_beta01_table(u):
    # NOTE validation.md prints 37.469 for u = 2; the value is 37.468480 by collocation and by
    # the Galerkin method in sine modes (80 modes, agreement 1e-7, test below): 37.468, the
    # printed digit is a rounding slip.  The other five values agree as printed.
    m = ClassicalModel(ClassicalPipe(bc="pinned-pinned", beta=0.1), 30)
    w = m.omega(u)
    w = np.sort(w[w.real > 0])[:2]
    np.testing.assert_allclose(w.imag, 0.0, atol=1e-9)  # gyroscopic, conservative: neutral
    for got, ref in zip(w.real, PP_TABLE[u], strict=True):
        decimals = 4 - int(math.floor(math.log10(ref)))
        assert abs(got - ref) <= 0.5 * 10.0**-decimals + 1e-9, (u, got, ref)


def test_pinned_pinned_beta01_second_method():
    pipe = ClassicalPipe(bc="pinned-pinned", beta=0.1)
    m = ClassicalModel(pipe, 30)
    for u in (1.0, 2.0, 3.0):
        a = m.omega(u)
        a = np.sort(a[a.real > 0].real)[:2]
        b = galerkin_omega(pipe, u, modes=80, quad=600)
        b = np.sort(b[b.real > 0].real)[:2]
        np.testing.assert_allclose(a, b, rtol=2e-8)
    w2 = m.omega(2.0)
    assert abs(np.sort(w2[w2.real > 0].real)[1] - 37.468480) < 1e-6


@pytest.mark.parametrize("u,ref", [(0.0, 22.373), (2.0, 21.182), (4.0, 17.138), (6.0, 6.482)])
def test_clamped_clamped_beta01_first_frequency(u, ref):
    w = ClassicalModel(ClassicalPipe(bc="clamped-clamped", beta=0.1), 30).omega(u)
    w1 = np.sort(w[w.real > 0].real)[0]
    assert abs(w1 - ref) <= 0.5e-3 + 1e-9


def test_supported_pipe_neutral_below_divergence():
    # gyroscopic conservative system: every ω real below u = π (no Coriolis damping)
    m = ClassicalModel(ClassicalPipe(bc="pinned-pinned", beta=0.5), 30)
    for u in np.linspace(0.1, 3.1, 7):
        w = m.omega(u)
        assert np.max(np.abs(w.imag)) < 1e-9
