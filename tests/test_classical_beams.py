"""Classical model at u = 0: beams (validation.md §1) and the free-end/axial-load terms.

§1 values are exact to the 8 printed digits; the collocation is accurate to ~1e-9 there, so
λ_n is compared to half a unit of the 8th digit.  End mass, end spring, foundation and an axial
dead load are checked against the exact characteristic determinant of the beam (roots found by
bracketing to 1e-13), an independent closed form, to 1e-8 relative.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from flexitube.errors import ParameterError
from flexitube.stability.classical import ClassicalModel, ClassicalPipe
from flexitube.stability.si import SIPipe

BEAMS = {
    "clamped-free": (1.87510407, 4.69409113, 7.85475744),
    "pinned-pinned": (math.pi, 2 * math.pi, 3 * math.pi),
    "clamped-clamped": (4.73004074, 7.85320462, 10.99560784),
    "clamped-pinned": (3.92660231, 7.06858275, 10.21017612),
}


def lowest(model, u=0.0, count=3):
    w = model.omega(u)
    w = w[w.real > 0]
    return w[np.argsort(w.real)][:count]


@pytest.mark.parametrize("bc", list(BEAMS))
def test_beam_eigenvalues_validation_s1(bc):
    w = lowest(ClassicalModel(ClassicalPipe(bc=bc), 30))
    np.testing.assert_allclose(w.imag, 0.0, atol=1e-9)  # undamped: real ω exactly
    lam = np.sqrt(w.real)
    for got, ref in zip(lam, BEAMS[bc], strict=True):
        assert abs(got - ref) <= 0.5e-8 + 1e-9 * ref, (bc, got, ref)


def test_trusted_wavenumber_claim():
    # classical.trusted_wavenumber: λ_j accurate to 1e-8 for λ_j <= 0.7 n (24 <= n <= 32).
    # Above that the round-off on λ₁ (~n⁸ε growth) takes over and depends on the machine's
    # BLAS kernels: 1.4e-8 at n = 40 on AMD EPYC / OpenBLAS 0.3.31, below 1e-8 on the Intel
    # Xeon where this test was written; n = 32 gives 2.4e-9 (a 4× margin)
    f = lambda x: math.cos(x) + 1 / math.cosh(x)  # noqa: E731
    exact = [brentq(f, (j - 0.5) * math.pi - 1.5, (j - 0.5) * math.pi + 1.5, xtol=1e-15)
             for j in range(1, 40)]
    for n in (24, 28, 32):
        m = ClassicalModel(ClassicalPipe(), n)
        w = m.omega(0.0).real
        lam = np.sqrt(np.sort(w[w > 0]))
        for j, ref in enumerate(exact):
            if ref > 0.7 * n:
                break
            assert abs(lam[j] / ref - 1) < 1e-8, (n, j)


def _exact_cantilever(T=0.0, k=0.0, k_e=0.0, mu_e=0.0, count=3):
    """ω of φ'''' − Tφ'' + kφ = ω²φ, φ(0) = φ'(0) = 0, φ''(1) = 0, φ''' − Tφ' = (k_e − μ_e ω²)φ."""

    def det(w):
        Q = w * w - k
        d = math.sqrt(T * T + 4 * Q)
        a, b = math.sqrt((T + d) / 2), math.sqrt((d - T) / 2)
        ch, sh = math.cosh(a), math.sinh(a)
        c, s = math.cos(b), math.sin(b)
        q = k_e - mu_e * w * w
        rows = np.array([
            [1.0, 0.0, 1.0, 0.0],
            [0.0, a, 0.0, b],
            [a * a * ch, a * a * sh, -b * b * c, -b * b * s],
            [a**3 * sh - T * a * sh - q * ch, a**3 * ch - T * a * ch - q * sh,
             b**3 * s + T * b * s - q * c, -(b**3) * c - T * b * c - q * s],
        ])
        rows[:, :2] /= ch  # scale the growing columns (no overflow, same roots)
        return np.linalg.det(rows)

    grid = np.linspace(math.sqrt(max(k, 0)) + 1e-6, 200.0, 20000)
    vals = [det(w) for w in grid]
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
        if fa * fb < 0:
            roots.append(brentq(det, a, b, xtol=1e-13))
        if len(roots) == count:
            break
    return np.array(roots)


@pytest.mark.parametrize(
    "kw",
    [
        {"end_mass": 0.5},
        {"end_spring": 3.0},
        {"tension": 2.0},
        {"pressure": 1.0},  # compressive dead load Π − Γ = 1 at the free end
        {"foundation": 10.0},
        {"end_mass": 0.3, "end_spring": 2.0, "tension": 1.5, "foundation": 5.0},
    ],
)
def test_free_end_terms_against_exact_determinant(kw):
    pipe = ClassicalPipe(**kw)
    T = pipe.tension - pipe.pressure
    ref = _exact_cantilever(T=T, k=pipe.foundation, k_e=pipe.end_spring, mu_e=pipe.end_mass)
    got = lowest(ClassicalModel(pipe, 32), count=len(ref))
    np.testing.assert_allclose(got.imag, 0.0, atol=1e-8)
    np.testing.assert_allclose(got.real, ref, rtol=1e-8)


def test_end_mass_lowers_and_spring_raises_frequency():
    w0 = lowest(ClassicalModel(ClassicalPipe(), 30))[0].real
    wm = lowest(ClassicalModel(ClassicalPipe(end_mass=1.0), 30))[0].real
    ws = lowest(ClassicalModel(ClassicalPipe(end_spring=5.0), 30))[0].real
    assert wm < w0 < ws
    # Rayleigh estimate for a heavy tip mass: ω² ≈ 3/(μ_e + 33/140)
    wh = lowest(ClassicalModel(ClassicalPipe(end_mass=50.0), 30))[0].real
    assert abs(wh**2 / (3 / (50 + 33 / 140)) - 1) < 1e-3


def test_mode_shape_first_cantilever_mode():
    m = ClassicalModel(ClassicalPipe(), 30)
    omega, shapes = m.modes(0.0, count=1)
    lam = 1.8751040687119611
    x = lam * m.xi
    sig = (math.sinh(lam) - math.sin(lam)) / (math.cosh(lam) + math.cos(lam))
    phi = np.cosh(x) - np.cos(x) - sig * (np.sinh(x) - np.sin(x))
    phi = phi / phi[-1]
    got = shapes[:, 0] / shapes[-1, 0]
    np.testing.assert_allclose(got, phi, atol=1e-9)
    assert abs(omega[0] - lam**2) < 1e-8


@pytest.mark.parametrize(
    "kw,name",
    [
        ({"bc": "free-free"}, "bc"),
        ({"beta": -0.1}, "beta"),
        ({"beta": 1.5}, "beta"),
        ({"alpha": -1.0}, "alpha"),
        ({"sigma": -1.0}, "sigma"),
        ({"foundation": -1.0}, "foundation"),
        ({"end_mass": -1.0}, "end_mass"),
        ({"bc": "pinned-pinned", "end_mass": 1.0}, "end_mass/end_spring"),
        ({"gamma": float("nan")}, "gamma"),
        ({"tension": float("inf")}, "tension"),
    ],
)
def test_bad_parameters(kw, name):
    with pytest.raises(ParameterError) as exc:
        ClassicalPipe(**kw)
    assert str(exc.value).startswith(name)


def test_beta_one_allowed():
    assert ClassicalPipe(beta=1.0).beta == 1.0


def test_si_groups_and_round_trip():
    # 1 m rubber hose, water: r_in 8 mm, r_out 11 mm, E = 3 MPa (model.md §7F orientation values)
    p = SIPipe.hollow_circular(E=3e6, r_in=0.008, r_out=0.011, rho_wall=1200.0,
                               rho_fluid=1000.0, L=1.0, g_axial=9.81, damping=0.1,
                               end_mass=0.05, end_spring=2.0, tension=1.0,
                               pressure_force=0.5, retardation=1e-3, foundation=3.0)
    EI = 3e6 * math.pi * (0.011**4 - 0.008**4) / 4
    M, m = 1000 * math.pi * 0.008**2, 1200 * math.pi * (0.011**2 - 0.008**2)
    assert abs(p.EI / EI - 1) < 1e-14 and abs(p.M / M - 1) < 1e-14
    g = p.groups("clamped-free")
    t0 = math.sqrt((M + m) / EI)
    assert abs(g.beta - M / (M + m)) < 1e-14
    assert abs(g.gamma - (M + m) * 9.81 / EI) < 1e-12
    assert abs(g.sigma - 0.1 / (EI * t0)) < 1e-12
    assert abs(g.alpha - 1e-3 / t0) < 1e-14
    assert abs(g.foundation - 3.0 / EI) < 1e-12
    assert abs(g.tension - 1.0 / EI) < 1e-12 and abs(g.pressure - 0.5 / EI) < 1e-12
    assert abs(g.end_mass - 0.05 / (M + m)) < 1e-14
    assert abs(g.end_spring - 2.0 / EI) < 1e-12
    assert abs(p.speed_of_u(p.u_of_speed(3.2)) - 3.2) < 1e-14
    assert abs(p.u_of_speed(1.0) - math.sqrt(M / EI)) < 1e-14
    # a dimensionless beam frequency λ1² becomes λ1² (EI/(M+m))^{1/2}/L² rad/s
    assert abs(p.rad_per_s(1.0) - 1 / t0) < 1e-14
    assert abs(p.hertz(2 * math.pi) - 1 / t0) < 1e-12
    with pytest.raises(ParameterError):
        SIPipe.hollow_circular(E=3e6, r_in=0.02, r_out=0.011, rho_wall=1, rho_fluid=1, L=1)
    with pytest.raises(ParameterError):
        SIPipe(EI=-1.0, M=1.0, m=1.0, L=1.0)
