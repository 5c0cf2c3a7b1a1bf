"""Sampling exact waves at simulator nodes/elements (positions, frames, velocities, fluxes)."""

import numpy as np
import pytest

from flexitube.waves import elastica_wave, hose_tube, ring_wave
from flexitube.waves.initial_state import exact_positions, sample_wave, shape_error
from flexitube.waves.reduced import quat_to_matrix


@pytest.fixture(scope="module")
def wave():
    return elastica_wave(
        hose_tube(area_law="constant"),
        speed=4.0,
        amplitude=1.0,
        wavelength=0.5,
        flow_speed=2.5,
        pressure=1e4,
    )


def test_sampled_state_is_the_travelling_wave(wave):
    N = 64
    st = sample_wave(wave, N, n_waves=2)
    ds = 1.0 / N
    assert st.position.shape == (N, 3) and st.quaternion.shape == (N, 4)
    assert st.length == pytest.approx(1.0)
    np.testing.assert_allclose(st.period_vector, [2 * wave.shift[0], 0, 0], atol=1e-12)
    # chord strains Γ_e = Λ_eᵀ(r_{i+1} − r_i)/Δs approach Γ = E1 at second order
    nxt = np.roll(st.position, -1, axis=0)
    nxt[-1] += st.period_vector
    Lam = np.stack([np.asarray(quat_to_matrix(q)) for q in st.quaternion])
    G = np.einsum("nji,nj->ni", Lam, nxt - st.position) / ds
    err = np.max(np.abs(G - [1.0, 0.0, 0.0]))
    assert err < (ds * np.max(np.abs(st.Omega))) ** 2
    # velocities: r_t = −c r_s; angular velocity −cΩ; flux Q u = m0 + cQ
    c = wave.constants.c
    ev = wave.evaluate(st.s_node)
    np.testing.assert_allclose(st.velocity[:, 0], -c * np.cos(ev["theta"]), atol=1e-12)
    np.testing.assert_allclose(st.angular_velocity[:, 2], -c * st.Omega[:, 2], atol=1e-12)
    np.testing.assert_allclose(st.flux, wave.constants.m0 + c * 2.011e-4, rtol=1e-3)
    assert st.flow_speed == pytest.approx(2.5, rel=1e-12)  # constant area: u ≡ u0


def test_exact_positions_translate_along_the_material(wave):
    s = np.linspace(0, 1.0, 11)
    T = wave.wavelength / wave.constants.c  # one period
    r0 = exact_positions(wave, s, 0.0)
    rT = exact_positions(wave, s, T)
    np.testing.assert_allclose(rT, r0 - [wave.shift[0], 0, 0], atol=1e-12)
    assert shape_error(wave, s, rT, T) == pytest.approx(0.0, abs=1e-13)


def test_ring_sampling():
    w = ring_wave(hose_tube(), length=1.0, speed=5.0, flow_speed=1.0, pressure=1e4)
    st = sample_wave(w, 16, topology="ring")
    assert np.linalg.norm(st.period_vector) < 1e-14
    r = np.linalg.norm(st.position - st.position.mean(axis=0), axis=1)
    np.testing.assert_allclose(r, w.parameters["radius"], rtol=1e-12)
