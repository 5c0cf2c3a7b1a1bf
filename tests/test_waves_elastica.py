"""Family (a): elastica travelling waves — closed form vs reduced ODE, first integrals (issue 4)."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import ellipe, ellipk

from flexitube.errors import ParameterError
from flexitube.waves import NoWaveError, elastica_wave, hose_tube
from flexitube.waves.common import bending_speed
from flexitube.waves.elastica import (
    FIGURE_EIGHT_AMPLITUDE,
    FIGURE_EIGHT_MODULUS,
    incomplete_ellipe,
)

TUBE = hose_tube(area_law="constant")


@pytest.fixture(scope="module")
def waves():
    # amplitudes from small to beyond the figure-eight (self-intersecting), a supercritical
    # speed (c > sqrt(K/J): tensile load), with flow and pressure
    cases = [(0.3, 5.0), (1.5, 5.0), (FIGURE_EIGHT_AMPLITUDE, 2.0), (2.6, 0.0), (1.0, 70.0)]
    return [
        elastica_wave(TUBE, speed=c, amplitude=a, wavelength=0.5, flow_speed=3.0, pressure=2e4)
        for a, c in cases
    ]


def test_closed_form_matches_reduced_ode(waves):
    """Jacobi-elliptic closed form vs DOP853 integration of the model's reduced ODE (≤ 1e-9)."""
    xi = np.linspace(0.0, 1.0, 257)  # two periods, dense enough to catch isolated bad values
    for w in waves:
        a = w.evaluate(xi, method="closed_form")
        b = w.evaluate(xi, method="ode")
        scale = 1.0 / w.parameters["omega_p"]  # length scale of the elastica, m
        assert np.max(np.abs(a["theta"] - b["theta"])) < 1e-9
        assert np.max(np.abs(a["x"] - b["x"])) < 1e-9 * scale
        assert np.max(np.abs(a["y"] - b["y"])) < 1e-9 * scale
        assert np.max(np.abs(a["kappa"] - b["kappa"])) < 1e-9 / scale


def test_first_integrals_constant(waves):
    """Mass flux, Bernoulli, force, moment and energy from ℒ are constant along the wave."""
    for w in waves:
        p = w.profile(n=129)
        var = p.first_integral_variation()
        assert set(var) == {"volume_flux", "bernoulli", "force", "moment", "energy"}
        assert max(var.values()) < 1e-10, var
        # the force integral is the load N = (−P, 0) and Bernoulli is p0 + ½ρ(u0 − c)²
        np.testing.assert_allclose(
            p.first_integrals["force"][:, 0], -w.parameters["load"], rtol=1e-12
        )
        c = w.constants.c
        assert p.bernoulli == pytest.approx(2e4 + 0.5 * 1000.0 * (3.0 - c) ** 2, rel=1e-14)
        # constant area, inextensible: uniform pressure and flow speed
        assert np.ptp(p.pressure) < 1e-9 and np.ptp(p.flow_speed) < 1e-12


def test_load_sign_and_wavelengths(waves):
    """P = (K − Jc²) ω_p² changes sign at the bending speed; D = (8E − 4K)/ω_p."""
    K, J = float(TUBE.bending_stiffness[2]), float(TUBE.rotary_inertia[2])
    for w in waves:
        k = w.parameters["modulus"]
        om = 4 * ellipk(k * k) / 0.5
        c = w.constants.c
        assert w.parameters["load"] == pytest.approx((K - J * c * c) * om * om, rel=1e-12)
        assert w.shift[0] == pytest.approx((8 * ellipe(k * k) - 4 * ellipk(k * k)) / om, rel=1e-12)
    assert waves[-1].parameters["load"] < 0  # c = 70 m/s > sqrt(K/J) = 50 m/s: tension
    assert waves[2].shift[0] == pytest.approx(0.0, abs=1e-12)  # figure-eight
    assert FIGURE_EIGHT_MODULUS == pytest.approx(0.908908557548541, abs=1e-12)
    assert math.degrees(FIGURE_EIGHT_AMPLITUDE) == pytest.approx(130.70991070790, abs=1e-8)


def test_incomplete_elliptic_integral():
    """Carlson-form E(φ|m) against adaptive quadrature, including SciPy 1.17's bad point."""
    rng = np.random.default_rng(1)
    for phi, m in [(0.7688286198767376, 0.22984884706593015)] + [
        (rng.uniform(-8, 8), rng.uniform(0, 0.99)) for _ in range(40)
    ]:
        ref = quad(
            lambda t, m=m: math.sqrt(1 - m * math.sin(t) ** 2),
            0,
            phi,
            epsabs=1e-14,
            epsrel=1e-12,
            limit=200,
        )[0]
        assert incomplete_ellipe(phi, m) == pytest.approx(ref, abs=1e-13)


def test_errors():
    with pytest.raises(NoWaveError, match="speed"):
        elastica_wave(TUBE, speed=bending_speed(TUBE), amplitude=1.0, wavelength=0.5)
    with pytest.raises(NoWaveError, match="load"):
        elastica_wave(TUBE, speed=0.0, amplitude=1.0, load=-1.0)
    with pytest.raises(ParameterError, match="amplitude"):
        elastica_wave(TUBE, speed=0.0, amplitude=3.5, wavelength=0.5)
    with pytest.raises(ParameterError, match="area_law"):
        elastica_wave(hose_tube(a_curvature=-1e-3), speed=0.0, amplitude=1.0, wavelength=0.5)
    with pytest.raises(ParameterError, match="exactly one"):
        elastica_wave(TUBE, speed=0.0, amplitude=1.0)
