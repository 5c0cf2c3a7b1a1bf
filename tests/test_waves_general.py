"""Family (c): extensible, shearable tube, any area law — shooting, limits, 3D cross-check."""

import math

import numpy as np
import pytest

from flexitube.waves import (
    NoWaveError,
    continuation,
    elastica_wave,
    general_wave,
    hose_tube,
    spatial_wave,
)
from flexitube.waves.common import stiff_limit
from flexitube.waves.existence import straight_state

TUBE = hose_tube(a_stretch=-0.5, a_curvature=-1e-3)
KW = dict(speed=5.0, amplitude=1.0, wavelength=0.5, flow_speed=3.0, pressure=1e4)


@pytest.fixture(scope="module")
def wave():
    # the load that gives Λ = 0.5 m (found by general_wave(TUBE, **KW)); one orbit, no shooting
    kw = {key: v for key, v in KW.items() if key != "wavelength"}
    return general_wave(TUBE, load=4.873921858901833, **kw)


def test_shooting_finds_the_wavelength(wave):
    w = general_wave(TUBE, load_guess=4.0, **KW)
    assert w.wavelength == pytest.approx(0.5, rel=1e-11)
    assert w.parameters["load"] == pytest.approx(wave.parameters["load"], rel=1e-9)


def test_period_and_first_integrals(wave):
    assert wave.wavelength == pytest.approx(0.5, rel=1e-9)
    p = wave.profile(n=129)
    var = p.first_integral_variation()
    assert max(var.values()) < 1e-10, var
    # the tube stretches (sliding tension) and shears: a genuinely extensible wave
    assert p.stretch.min() > 1.0 and np.max(np.abs(p.Gamma[:, 1])) > 1e-3
    # the ODE returns to its start after one period (θ, strains periodic)
    end = wave.evaluate(np.array([0.0, wave.wavelength]), method="ode")
    assert abs(end["theta"][1]) < 1e-9 and abs(end["kappa"][1] - end["kappa"][0]) < 1e-8


def test_three_dimensional_code_agrees(wave):
    """The spatial reduced ODE (quaternions, 6 strains) reproduces the planar wave (≤ 1e-9)."""
    a = wave.strains0
    s = spatial_wave(
        TUBE,
        speed=5.0,
        flow_speed=3.0,
        pressure=1e4,
        load=[wave.load[0], wave.load[1], 0.0],
        Omega0=[0, 0, a[0]],
        Gamma0=[a[1], a[2], 0],
        length=0.5,
    )
    xi = np.linspace(0, 0.5, 17)
    Z, A = s.integrate(xi)
    ev = wave.evaluate(xi)
    assert np.max(np.abs(Z[:, 0] - ev["x"])) < 1e-9 * 0.5
    assert np.max(np.abs(Z[:, 1] - ev["y"])) < 1e-9 * 0.5
    assert np.max(np.abs(Z[:, 2])) == 0.0
    assert np.max(np.abs(A[:, 2] - ev["kappa"])) < 1e-9 * np.max(np.abs(ev["kappa"]))


def test_stiff_limit_is_the_elastica():
    """EA, k'GA → ∞: (c) → (a) at the same load, the error proportional to the compliance."""
    kw = {key: v for key, v in KW.items() if key != "wavelength"}
    a = elastica_wave(hose_tube(area_law="constant"), load=4.4, **kw)
    errs = []
    for f in (1e2, 1e3):
        w = general_wave(stiff_limit(hose_tube(area_law="constant"), f), load=4.4, **kw)
        errs.append(abs(w.wavelength - a.wavelength))
    assert errs[1] < 2e-3 * a.wavelength
    assert errs[0] / errs[1] == pytest.approx(10.0, rel=0.02)


def test_small_amplitude_linear_wavenumber():
    """θ_max → 0: k² = P(Γ̄1 + P/D2)/(K_eff − Jc²) about the straight sliding state (§3.3)."""
    th = 0.01
    w = general_wave(TUBE, speed=5.0, amplitude=th, wavelength=0.5, flow_speed=3.0, pressure=1e4)
    P = w.parameters["load"]
    lam, d_bend, _, d_shear = straight_state(TUBE, 5.0, 3.0, 1e4, load=P)
    k2 = P * (lam + P / d_shear) / d_bend
    assert (2 * math.pi / w.wavelength) ** 2 == pytest.approx(k2, rel=3 * th**2)


def test_continuation_and_the_shear_speed_limit():
    """Amplitude continuation reuses loads; waves end below the sliding state's shear speed."""
    t = hose_tube()
    br = continuation(
        t, "amplitude", [0.5, 1.0, 1.5], speed=5.0, wavelength=0.5, rtol=1e-9, tol=1e-9
    )
    assert br.stopped_at is None and br.values == [0.5, 1.0, 1.5]
    assert br.loads[0] < br.loads[1] < br.loads[2]  # compression grows with amplitude
    ok = general_wave(t, speed=15.0, amplitude=0.5, wavelength=0.5, rtol=1e-9)
    assert ok.parameters["index"] == 0
    with pytest.raises(NoWaveError, match="singular"):  # straight-state shear speed 15.30 m/s
        general_wave(t, speed=15.5, amplitude=0.5, wavelength=0.5, rtol=1e-9)


def test_reduced_equations_derive_from_the_routhian(wave):
    """n − TΓ = ∂ℛ/∂Γ and m − c²𝕀Ω = ∂ℛ/∂Ω with ℛ of waves.md (2.9), and the Hamiltonian
    ⟨𝔪,Ω⟩ + ⟨ΛᵀN,Γ⟩ − ℛ is constant along the wave."""
    import jax

    from flexitube._jax import jnp
    from flexitube.model.lagrangian import elastic_energy_density, tube_volume_density
    from flexitube.waves.reduced import constitutive_residual

    k = wave.constants
    rho, mt = TUBE.fluid_density, TUBE.mass_per_length

    def routhian(O, G):
        q = tube_volume_density(TUBE, O, G)
        return (
            elastic_energy_density(TUBE, O, G)
            - 0.5 * k.c**2 * jnp.sum(TUBE.rotary_inertia * O * O)
            - 0.5 * mt * k.c**2 * jnp.sum(G * G)
            - k.PB * q
            - 0.5 * rho * k.m0**2 * jnp.sum(G * G) / q
        )

    O = jnp.array([0.3, -2.0, 7.0])
    G = jnp.array([1.05, 0.02, -0.03])
    dO, dG = jax.grad(routhian, argnums=(0, 1))(O, G)
    r_m, r_n = constitutive_residual(TUBE, k, O, G, jnp.zeros(3), jnp.zeros(3))
    np.testing.assert_allclose(np.asarray(dO), np.asarray(r_m), rtol=1e-12)
    np.testing.assert_allclose(np.asarray(dG), np.asarray(r_n), rtol=1e-12)
    p = wave.profile(n=65)
    R = jax.vmap(routhian)(jnp.asarray(p.Omega), jnp.asarray(p.Gamma))
    mm = p.moment[:, 2] - k.c**2 * float(TUBE.rotary_inertia[2]) * p.Omega[:, 2]
    th = p.angle
    NbG = (np.cos(th) * p.Gamma[:, 0] - np.sin(th) * p.Gamma[:, 1]) * p.load[0]
    ham = mm * p.Omega[:, 2] + NbG - np.asarray(R)
    assert np.ptp(ham) < 1e-10 * np.max(np.abs(p.tension))
