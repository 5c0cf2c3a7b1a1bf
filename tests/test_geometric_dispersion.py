"""Infinite-tube dispersion of the geometric model (linearisation by autodiff of ℒ).

References: model.md §4.9 (table computed from the hand-derived relation (T2)),
validation.md §6 (classical closed form), and closed forms derived by hand in
docs/theory/geometric.md (generalised (T1) with stretch, pressure, cross-section law; (L1);
torsion) -- all independent of the autodiff route.
"""

import math

import numpy as np
import pytest

from flexitube.stability import dispersion as D
from flexitube.stability.groups import dimensionless_base, dimensionless_tube
from flexitube.stability.linearisation import BaseState, axial_force

# model.md §4.3 units: length ℓ = (EI/k'GA)^{1/2}, so the shear group is 1.
BETA, J = 0.5, 0.1


def t2_tube(**kw):
    return dimensionless_tube(BETA, shear=1.0, axial=1e3, rotary_inertia=J, **kw)


# (ũ, extra tube kwargs, base pressure, max growth, k at max, band edge) -- model.md §4.9.
# κ̃ = K_eff/K = 2 is realised by a_κ p₀ A₀ = −K/2 with a_Γ = −1, which makes P_eff = 0.
TABLE_49 = [
    (0.3, {}, 0.0, 0.022785, 0.15287, 0.21756),
    (1.0, {}, 0.0, 0.296961, 0.65745, 1.02529),
    (0.3, {}, 0.05, 0.048681, 0.22648, 0.32472),
    (0.3, {"a_stretch": -1.0, "a_curvature": -0.5}, 1.0, 0.016102, 0.10800, 0.15367),
]


@pytest.mark.parametrize("ut, kw, p0, gmax, kmax, edge", TABLE_49)
def test_unstable_band_reproduces_model_table(ut, kw, p0, gmax, kmax, edge):
    (band,) = D.unstable_bands(t2_tube(**kw), dimensionless_base(BETA, ut, pressure=p0))
    # the table gives 5 significant digits: allow one unit in the last digit
    assert band.max_growth == pytest.approx(gmax, abs=1.5e-6)
    assert band.k_max_growth == pytest.approx(kmax, abs=1.5e-5)
    assert band.k_high == pytest.approx(edge, abs=1.5e-5)
    assert band.k_low == 0.0  # the garden-hose band reaches the long-wave limit


def test_phase_speeds_reproduce_model_table_and_stay_bounded():
    base = dimensionless_base(BETA, 0.3)
    d = D.dispersion(t2_tube(), base, [1.0, 10.0])
    np.testing.assert_allclose(d.phase_speed[0], [-4.5239, -0.4585, 0.8719, 4.5348], atol=1e-4)
    np.testing.assert_allclose(d.phase_speed[1], [-3.1795, -0.7597, 1.1835, 3.1801], atol=1e-4)
    c = D.characteristic_speeds(t2_tube(), base)
    # bending-rotation ±(K/J)^{1/2}; shear (M u₀ ± [(m+M)λ₂ − m M u₀²]^{1/2})/(m+M)
    M, m, u0 = BETA, 1 - BETA, 0.3 / math.sqrt(BETA)
    disc = math.sqrt((m + M) * 1.0 - m * M * u0**2)
    np.testing.assert_allclose(
        c.real, sorted([-math.sqrt(10), (M * u0 - disc), (M * u0 + disc), math.sqrt(10)]),
        rtol=1e-6,
    )
    assert np.all(np.abs(c.imag) < 1e-9)
    # phase and group speeds converge to them: bounded at short wavelength
    d = D.dispersion(t2_tube(), base, [1e3])
    np.testing.assert_allclose(d.phase_speed[0], c.real, rtol=1e-5)
    np.testing.assert_allclose(d.group_speed[0], c.real, rtol=1e-5)


def test_group_speed_is_derivative_of_frequency():
    base = dimensionless_base(BETA, 0.3)
    k, h = 2.0, 1e-5
    d = D.dispersion(t2_tube(), base, [k - h, k, k + h])
    fd = (d.omega[2].real - d.omega[0].real) / (2 * h)
    np.testing.assert_allclose(d.group_speed[1], fd, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("beta, expected", [(0.2, 1.1180), (0.5, 1.4142), (0.8, 2.2361)])
def test_shear_ill_posedness_threshold(beta, expected):
    tube = dimensionless_tube(beta, shear=1.0, axial=1e3, rotary_inertia=J)
    u0 = D.well_posedness_threshold(tube, dimensionless_base(beta, 0.0))
    # ũ_c = (1 − β)^{-1/2} (model.md §4.5, §4.9); ũ = u₀ β^{1/2}
    assert u0 * math.sqrt(beta) == pytest.approx(expected, abs=1e-4)
    assert u0 * math.sqrt(beta) == pytest.approx((1 - beta) ** -0.5, rel=1e-9)
    assert D.is_well_posed(tube, dimensionless_base(beta, 0.99 * u0 * math.sqrt(beta)))
    assert not D.is_well_posed(tube, dimensionless_base(beta, 1.01 * u0 * math.sqrt(beta)))


@pytest.mark.parametrize("u, beta", [(2.0, 0.1), (5.0, 0.5), (9.0, 0.9)])
def test_classical_limit_of_dispersion(u, beta):
    """σ_s → ∞, j → 0: the Euler–Bernoulli closed form of validation.md §6."""
    tube = dimensionless_tube(beta, shear=1e9, axial=1e9, rotary_inertia=0.0)
    k = np.array([0.3, 1.0, 3.0, 8.0])
    d = D.dispersion(tube, dimensionless_base(beta, u), k)
    ref = D.classical_dispersion(k, u, beta)
    for row, r in zip(d.omega, ref, strict=False):
        for w in r:  # the corrections are O(k²/σ_s) = O(1e-7)
            assert np.min(np.abs(row - w)) < 1e-6 * max(abs(w), 1.0)
    # band edge κ² = (1 − β)u², maximal growth (1 − β)u²/2 at κ² = (1 − β)u²/2
    (band,) = D.unstable_bands(tube, dimensionless_base(beta, u), k_max=10 * u)
    assert band.k_high == pytest.approx(u * math.sqrt(1 - beta), rel=1e-6)
    assert band.max_growth == pytest.approx((1 - beta) * u**2 / 2, rel=1e-6)
    assert band.k_max_growth == pytest.approx(u * math.sqrt((1 - beta) / 2), rel=1e-5)


def _generalised_t1(tube, base, k, omega):
    """Hand-derived transverse relation about a stretched, pressurised base
    (docs/theory/geometric.md §3):

    [(m+ρq)ω² − 2ρq u₀ kω + (ρq u₀² − n₁/λ − G)k²][Jω² − K'k² − λ²G] − G²λ²k² = 0,
    λ = 1 + T/EA, q = A(λ)λ, n₁ = T − p₀q'(λ), G = S₂ − T/λ, K' = K − 2p₀A₀a_κλ.
    """
    law = tube.area_law
    lam = 1.0 + base.tension / float(tube.shear_stiffness[0])
    q = law.A0 * (1 + law.a_stretch * (lam - 1)) * lam
    dq = law.A0 * (1 + law.a_stretch * (2 * lam - 1))
    n1 = base.tension - base.pressure * dq
    G = float(tube.shear_stiffness[1]) - base.tension / lam
    K = float(tube.bending_stiffness[2]) - 2 * base.pressure * law.A0 * law.a_curvature * lam
    m, J_, rho, u0 = tube.mass_per_length, float(tube.rotary_inertia[2]), tube.fluid_density, \
        base.flow_speed
    a = (m + rho * q) * omega**2 - 2 * rho * q * u0 * k * omega + (rho * q * u0**2 - n1 / lam
                                                                     - G) * k**2
    b = J_ * omega**2 - K * k**2 - lam**2 * G
    return a * b - G**2 * lam**2 * k**2, n1


def test_transverse_relation_with_stretch_pressure_and_area_law():
    tube = dimensionless_tube(0.4, shear=3.0, axial=50.0, rotary_inertia=0.05, a_stretch=-0.7,
                              a_curvature=-0.3)
    base = BaseState(flow_speed=0.8, pressure=0.2, tension=1.5)
    k = np.array([0.3, 1.0, 2.5])
    d = D.dispersion(tube, base, k)
    for kk, row in zip(k, d.omega, strict=False):
        assert len(row) == 4
        for w in row:
            res, n1 = _generalised_t1(tube, base, kk, w)
            assert abs(res) < 1e-11 * max(abs(w), kk) ** 4 * 10
    assert axial_force(tube, base) == pytest.approx(n1, rel=1e-13)


def test_longitudinal_relation_with_area_law():
    """(L1): m ω² + M a_Γ² (ω − u₀k)² = (EA − 2A₀ a_Γ p₀) k² (model.md §4.6)."""
    beta, aG, p0, ax, u0 = 0.4, -0.7, 0.2, 50.0, 0.8
    tube = dimensionless_tube(beta, shear=3.0, axial=ax, rotary_inertia=0.05, a_stretch=aG)
    k = np.array([0.3, 1.0, 2.5])
    d = D.dispersion(tube, BaseState(flow_speed=u0, pressure=p0), k, block="longitudinal")
    m, M = 1 - beta, beta
    for kk, row in zip(k, d.omega, strict=False):
        assert len(row) == 2
        for w in row:
            res = m * w**2 + M * aG**2 * (w - u0 * kk) ** 2 - (ax - 2 * aG * p0) * kk**2
            assert abs(res) < 1e-12 * abs(w) ** 2 * 10
    # threshold of real speeds: u₀² = EA'(1/m + 1/(M a_Γ²))
    u_c = math.sqrt((ax - 2 * aG * p0) * (1 / m + 1 / (M * aG**2)))
    got = D.well_posedness_threshold(tube, BaseState(pressure=p0), block="longitudinal")
    assert got == pytest.approx(u_c, rel=1e-8)


def test_constant_area_fluid_does_not_load_axial_waves():
    tube = dimensionless_tube(0.4, shear=3.0, axial=50.0, rotary_inertia=0.05)
    d = D.dispersion(tube, BaseState(flow_speed=2.0), [1.0], block="longitudinal")
    np.testing.assert_allclose(np.abs(d.omega[0]), math.sqrt(50.0 / 0.6), rtol=1e-12)
    assert D.well_posedness_threshold(tube, BaseState(), block="longitudinal",
                                      u_max=1e4) is None


def test_torsion_is_flow_independent():
    tube = dimensionless_tube(0.4, shear=3.0, axial=50.0, rotary_inertia=0.05, torsion=0.7)
    for u0 in (0.0, 3.0):
        d = D.dispersion(tube, BaseState(flow_speed=u0), [2.0], block="torsion")
        np.testing.assert_allclose(np.abs(d.omega[0]), 2.0 * math.sqrt(0.7 / 0.1), rtol=1e-12)


def test_blocks_are_found_not_assumed():
    from flexitube.stability.linearisation import linear_operator

    op = linear_operator(t2_tube(a_stretch=-0.5), dimensionless_base(BETA, 0.5, pressure=0.1))
    assert sorted(op.blocks()) == [(0, 6, 7), (1, 5), (2, 4), (3,)]
