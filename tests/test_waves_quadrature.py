"""Family (b): inextensible tube with area A(κ) — quadrature vs reduced ODE (issue 4)."""

import numpy as np
import pytest

from flexitube.waves import NoWaveError, elastica_wave, hose_tube, quadrature_wave
from flexitube.waves.common import effective_bending_stiffness, wave_constants
from flexitube.waves.quadrature import QuadratureOrbit

TUBE = hose_tube(a_curvature=-1e-3)  # Brazier-type ovalisation: area shrinks with bending


@pytest.fixture(scope="module")
def wave():
    return quadrature_wave(
        TUBE, speed=5.0, amplitude=1.2, wavelength=0.5, flow_speed=4.0, pressure=1e5
    )


def test_quadrature_matches_reduced_ode(wave):
    """ξ(θ), x(θ), y(θ) by Gauss quadrature vs the ODE integrated to those ξ (≤ 1e-9)."""
    P = wave.parameters["load"]
    orbit = QuadratureOrbit(TUBE, wave.constants, P, 1.2)
    theta = np.linspace(0.02, 1.199, 15)
    xi, x, y = orbit.partial(theta)
    ev = wave.evaluate(xi, method="ode")
    assert np.max(np.abs(ev["theta"] - theta)) < 1e-9
    assert np.max(np.abs(ev["x"] - x)) < 1e-9 * 0.5
    assert np.max(np.abs(ev["y"] - y)) < 1e-9 * 0.5
    # the full period and the period shift agree as well
    full = wave.evaluate(np.array([wave.wavelength]), method="ode")
    assert full["theta"][0] == pytest.approx(0.0, abs=1e-9)
    assert full["x"][0] == pytest.approx(wave.shift[0], abs=1e-10)
    # the quadrature converges exponentially in the number of Gauss nodes
    o2 = QuadratureOrbit(TUBE, wave.constants, P, 1.2, n_nodes=24)
    assert abs(o2.wavelength - orbit.wavelength) < 1e-12


def test_first_integrals_and_bernoulli(wave):
    p = wave.profile(n=129)
    var = p.first_integral_variation()
    assert max(var.values()) < 1e-10, var
    # the area varies with curvature, so flow speed and pressure vary (Bernoulli)
    assert np.ptp(p.area) / np.max(p.area) > 0.1
    rho = 1000.0
    np.testing.assert_allclose(p.pressure + 0.5 * rho * p.fluid_speed**2, p.bernoulli, rtol=1e-12)
    np.testing.assert_allclose(p.volume_density * (p.u - p.speed), p.volume_flux, rtol=1e-12)


def test_constant_area_reduces_to_elastica():
    t = hose_tube(area_law="constant")
    kw = dict(speed=5.0, amplitude=1.0, wavelength=0.5, flow_speed=3.0, pressure=1e4)
    a, b = elastica_wave(t, **kw), quadrature_wave(t, **kw)
    assert b.parameters["load"] == pytest.approx(a.parameters["load"], rel=1e-11)
    assert b.shift[0] == pytest.approx(a.shift[0], rel=1e-11)
    assert b.parameters["height"] == pytest.approx(a.parameters["height"], rel=1e-11)


def test_effective_bending_stiffness_is_the_pressure_couple():
    """G'(0) from autodiff = K − Jc² − 2 A0 a_κ p0 (model.md §3)."""
    for c, u0, p0 in [(0.0, 0.0, 1e5), (5.0, 4.0, -3e4), (30.0, 1.0, 2e5)]:
        k = wave_constants(TUBE, c, u0, p0)
        K, J = float(TUBE.bending_stiffness[2]), float(TUBE.rotary_inertia[2])
        A0 = float(TUBE.area_law.A0)
        ref = K - J * c * c - 2 * A0 * (-1e-3) * p0
        assert effective_bending_stiffness(TUBE, k) == pytest.approx(ref, rel=1e-12)


def test_amplitude_limit_from_bending_law():
    """With strong flow the bending law loses convexity: a critical amplitude is reported."""
    with pytest.raises(NoWaveError, match="amplitude: must be <"):
        QuadratureOrbit(TUBE, wave_constants(TUBE, 0.0, 8.0, 0.0), 5.0, 2.0)
