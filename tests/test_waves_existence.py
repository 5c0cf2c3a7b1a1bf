"""Existence of travelling waves: characteristic speeds, maps, fitting a periodic box."""

import math

import jax.numpy as jnp
import numpy as np
import pytest

from flexitube.waves import (
    NoWaveError,
    characteristic_speeds,
    hose_tube,
    linear_characteristic_speeds,
    quadrature_wave,
    ring_wave,
    scan,
)
from flexitube.waves.common import stiff_limit, wave_constants
from flexitube.waves.existence import (
    self_contact_amplitude,
    self_intersection_amplitude,
    stiffness_sign_curve,
)
from flexitube.waves.planar import strain_hessian


def test_strain_hessian_matches_the_linear_theory():
    """At the unstretched straight state the Hessian of the reduced equations is diagonal with
    the §4 speeds: K − Jc² − 2A0a_κp0, EA − 2A0a_Γp0 − m_t c² − M a_Γ² w0² (L1), and
    k'GA − A0(1 + a_Γ)p0 − m_t c² − M w0² (T1 shear branch)."""
    aG, aK = -0.7, -1e-3
    t = hose_tube(a_stretch=aG, a_curvature=aK)
    K, J = float(t.bending_stiffness[2]), float(t.rotary_inertia[2])
    EA, GA = float(t.shear_stiffness[0]), float(t.shear_stiffness[1])
    mt, A0 = t.mass_per_length, float(t.area_law.A0)
    M = 1000.0 * A0
    for c, u0, p0 in [(0.0, 0.0, 0.0), (7.0, 3.0, 1e5), (-4.0, 9.0, -5e4)]:
        k = wave_constants(t, c, u0, p0)
        H = np.asarray(
            strain_hessian(t, k, jnp.zeros(2), 0.0, 0.0, jnp.array([0.0, 1.0, 0.0]), False)
        )
        w0 = u0 - c
        ref = np.diag(
            [
                K - J * c * c - 2 * A0 * aK * p0,
                EA - 2 * A0 * aG * p0 - mt * c * c - M * aG * aG * w0 * w0,
                GA - A0 * (1 + aG) * p0 - mt * c * c - M * w0 * w0,
            ]
        )
        np.testing.assert_allclose(H, ref, rtol=1e-12, atol=1e-12 * EA)


def test_characteristic_speeds_of_the_sliding_state():
    """Stiff axially: the sliding state is unstretched and its shear speed is §4.4's."""
    t = hose_tube()
    lin = linear_characteristic_speeds(t, 0.0)
    assert lin["shear"][1] == pytest.approx(14.67163, rel=1e-6)  # model.md §7F: 14.7 m/s
    stiff = t.replace(shear_stiffness=t.shear_stiffness * np.array([1e8, 1.0, 1.0]))
    cs = characteristic_speeds(stiff, 2.0, 0.0, c_max=30.0, n=61)
    ref = linear_characteristic_speeds(stiff, 2.0)["shear"]
    np.testing.assert_allclose(cs["shear"], ref, rtol=1e-6)
    # the real hose is stretched ~20% by its own sliding tension: higher shear speed
    assert characteristic_speeds(t, 0.0, 0.0, c_max=30.0, n=61)["shear"][1] == pytest.approx(
        15.3009, rel=1e-4
    )


def test_map_family_b_compressive_waves_need_area_change():
    """Above the bending speed, K − Jc² < 0: with a_κ = 0 only tensile waves exist, while a
    pressure couple (a_κ < 0, p0 > 0) makes the effective stiffness positive again."""

    def tube_fn(p):
        return hose_tube(a_curvature=p.get("a_curvature", 0.0))

    def comoving(tube, **kw):  # fluid at rest relative to the shape (m0 = 0): no Bernoulli drop
        return quadrature_wave(tube, flow_speed=kw["speed"], **kw)

    speeds = np.array([40.0, 56.0])
    for aK in (0.0, -1e-3):
        m = scan(
            comoving,
            tube_fn,
            "speed",
            speeds,
            "pressure",
            np.array([0.0, 2e5]),
            amplitude=0.5,
            wavelength=0.5,
            a_curvature=aK,
        )
        assert m.status.all()
        signs = np.sign(m.value)
        if aK == 0.0:
            assert (signs[:, 0] > 0).all() and (signs[:, 1] < 0).all()
        else:
            # at p0 = 2e5 Pa: K_eff = K − Jc² + 2 A0 |a_κ| p0 > 0 up to c ≈ 62 m/s
            assert (signs[1] > 0).all() and signs[0, 1] < 0
            pc = stiffness_sign_curve(tube_fn({"a_curvature": aK}), speeds)
            assert pc[0] < 0 < pc[1] < 2e5


def test_ring_beyond_the_axial_speed_needs_suction():
    """m_t c² > EA: the hoop balance (EA − m_t c²)Γ1 = EA + p A0 (fluid co-moving) has a
    positive root only for p < −EA/A0 (−27 bar: not physical, the ring flies apart)."""
    t = hose_tube()
    c = 60.0
    EA, A0 = float(t.shear_stiffness[0]), float(t.area_law.A0)
    with pytest.raises(NoWaveError):
        ring_wave(t, length=1.0, speed=c, flow_speed=c, pressure=-0.99 * EA / A0)
    w = ring_wave(t, length=1.0, speed=c, flow_speed=c, pressure=-1.2 * EA / A0)
    lam = (EA - 1.2 * EA) / (EA - t.mass_per_length * c * c)
    assert w.Gamma[0] == pytest.approx(lam, rel=1e-12)


def test_self_contact_of_elastica_waves():
    """Periodic elastica waves cross themselves before the figure-eight (130.7°): adjacent
    lobes touch at 117.5° (zero thickness), earlier for a tube of finite radius."""
    th0 = self_intersection_amplitude()
    assert math.degrees(th0) == pytest.approx(117.54, abs=0.01)
    th = self_contact_amplitude(0.5, 0.011, tol=1e-3)
    assert 1.5 < th < th0


def test_stiff_limit_helper():
    t = hose_tube()
    assert float(stiff_limit(t, 10.0).shear_stiffness[0]) == pytest.approx(
        10 * float(t.shear_stiffness[0])
    )
