"""Family (d): the sliding/rotating ring and the sliding helix — exact for the full model."""

import math

import numpy as np
import pytest

from flexitube.waves import NoWaveError, helix_wave, hose_tube, ring_wave, spatial_wave
from flexitube.waves.reduced import WaveConstants


def _hoop_closed_form(tube, L, c, u0, p0, a_k):
    """Γ1 for a_Γ = 0, by hand: (EA − m_t c²) Γ1 = EA + p̄ A0 α + ρ m0²/(A0 α) (§3.5)."""
    EA = float(tube.shear_stiffness[0])
    mt, rho, A0 = tube.mass_per_length, 1000.0, float(tube.area_law.A0)
    alpha = 1 + a_k * (2 * math.pi / L) ** 2
    m0 = A0 * (u0 - c)
    PB = p0 + 0.5 * rho * (u0 - c) ** 2
    pbar = PB - 0.5 * rho * m0**2 / (A0 * alpha) ** 2  # uniform pressure in the ring
    return (EA + pbar * A0 * alpha + rho * m0**2 / (A0 * alpha)) / (EA - mt * c * c)


@pytest.mark.parametrize("c,u0,p0", [(0.0, 0.0, 0.0), (10.0, 5.0, 1e5), (-20.0, 3.0, -2e4)])
def test_ring_hoop_balance_closed_form(c, u0, p0):
    t = hose_tube(a_curvature=-1e-3)
    w = ring_wave(t, length=1.0, speed=c, flow_speed=u0, pressure=p0)
    assert w.Gamma[0] == pytest.approx(_hoop_closed_form(t, 1.0, c, u0, p0, -1e-3), rel=1e-13)
    assert w.parameters["angular_velocity"] == pytest.approx(-c * 2 * math.pi)


def test_ring_volume_and_pressure_agree():
    t = hose_tube(a_stretch=-1.0, a_curvature=-1e-3)
    w = ring_wave(t, length=1.0, speed=10.0, flow_speed=5.0, pressure=1e5)
    v = ring_wave(t, length=1.0, speed=10.0, flow_speed=5.0, volume=w.parameters["volume"])
    assert v.Gamma[0] == pytest.approx(w.Gamma[0], rel=1e-13)
    assert v.constants.PB == pytest.approx(w.constants.PB, rel=1e-12)
    p = w.profile(n=65)
    assert max(p.first_integral_variation().values()) < 1e-12
    assert np.allclose(p.first_integrals["force"], 0.0, atol=1e-12)  # N = 0
    # the ring closes: R(L) = R(0)
    assert np.linalg.norm(p.position[-1] - p.position[0]) < 1e-14


def test_ring_is_a_solution_of_the_general_reduced_ode():
    """Started at the ring state with N = 0, the 3D reduced ODE keeps curvature and stretch."""
    t = hose_tube(a_stretch=-0.5, a_curvature=-1e-3)
    w = ring_wave(t, length=1.0, speed=8.0, flow_speed=2.0, pressure=3e4)
    s = spatial_wave(
        t,
        speed=8.0,
        flow_speed=2.0,
        pressure=3e4,
        load=[0, 0, 0],
        Omega0=w.Omega,
        Gamma0=w.Gamma,
        length=1.0,
    )
    Z, A = s.integrate(np.linspace(0, 1.0, 9))
    R, _ = w.frames(np.linspace(0, 1.0, 9))
    assert np.max(np.abs(Z[:, :3] - R)) < 1e-9
    assert np.max(np.abs(A[:, 3] - w.Gamma[0])) < 1e-12


def test_no_ring_beyond_the_axial_speed():
    t = hose_tube()
    with pytest.raises(NoWaveError, match="no ring"):
        ring_wave(t, length=1.0, speed=60.0, pressure=0.0)  # m_t c² > EA, no suction


def test_helix_first_integrals_and_ode():
    t = hose_tube(a_stretch=-0.5, a_curvature=-1e-3)
    h = helix_wave(t, curvature=5.0, twist=2.0, speed=3.0, flow_speed=2.0, pressure=5e4)
    p = h.profile(n=65)
    assert max(p.first_integral_variation().values()) < 1e-11
    s = spatial_wave(
        t,
        speed=3.0,
        flow_speed=2.0,
        pressure=5e4,
        load=h.load,
        Omega0=h.Omega,
        Gamma0=h.Gamma,
        length=h.wavelength,
    )
    xi = np.linspace(0, h.wavelength, 9)
    Z, A = s.integrate(xi)
    assert np.max(np.abs(Z[:, :3] - h.frames(xi)[0])) < 1e-9
    # Kirchhoff limit: an inextensible, unshearable helix has curvature Ω3 and torsion Ω1,
    # radius κ/(κ² + τ²) and pitch 2πτ/(κ² + τ²)
    stiff = t.replace(shear_stiffness=t.shear_stiffness * 1e9)
    hk = helix_wave(stiff, curvature=5.0, twist=2.0)
    assert hk.parameters["radius"] == pytest.approx(5.0 / 29.0, rel=1e-8)
    assert hk.parameters["pitch"] == pytest.approx(2 * math.pi * 2.0 / 29.0, rel=1e-8)


def test_wave_constants_dataclass():
    k = WaveConstants(1.0, 2.0, 3.0)
    assert (k.c, k.m0, k.PB) == (1.0, 2.0, 3.0)
