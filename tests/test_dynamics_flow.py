"""Tubes conveying fluid: classical-limit thresholds (validation.md §2–3), time simulations
about the threshold, energy budget of the open system, and the lead's geometric model."""

import numpy as np
import pytest

from flexitube.dynamics import (
    ImplicitMidpoint,
    Inflow,
    critical_parameter,
    equilibrium,
    linearise,
    modes,
    simulate,
    tube_system,
)
from flexitube.dynamics.linearise import perturbed_state
from flexitube.model import ConstantArea, Tube

A0 = 0.01


def classical_tube(beta, S=1e6, J=1e-6):
    """EI = 1, m + M = 1, L = 1: Païdoussis units (u = U √β, τ = t, ω = Ω); stiff shear and
    axial strain (S = 1e6 EI/L²) and tiny rotary inertia approximate the Euler–Bernoulli
    limit to O(1e-5) in u_cr."""
    return Tube.create(bending_stiffness=1.0, shear_stiffness=S, mass_per_length=1.0 - beta,
                       rotary_inertia=J, fluid_density=beta / A0, area_law=ConstantArea(A0))


N_CANT = 30


@pytest.mark.parametrize("beta,u_ref,w_ref", [(0.1, 4.7499, 14.22), (0.2, 5.5914, 13.71),
                                              (0.5, 9.3224, 26.50)])
def test_cantilever_flutter_classical_limit(beta, u_ref, w_ref):
    sys0 = tube_system(classical_tube(beta), 1.0, N_CANT, left="clamped", right="free",
                       inflow=Inflow.constant_speed(1.0))
    crit = critical_parameter(lambda u: sys0.with_flow_speed(u / np.sqrt(beta)),
                              0.97 * u_ref, 1.03 * u_ref, n_scan=2, xtol=1e-4,
                              max_frequency=400.0)
    assert crit is not None and crit.kind == "flutter"
    u_cr = crit.value
    # validation.md §3 (two independent discretisations agree to 1e-3); discrete error O(Δs²)
    assert abs(u_cr / u_ref - 1) < 0.01, u_cr
    assert abs(crit.frequency / w_ref - 1) < 0.01, crit.frequency


@pytest.mark.parametrize("bc,u_ref", [(("pinned", "pinned"), np.pi),
                                      (("clamped", "clamped"), 2 * np.pi)])
def test_supported_pipes_diverge(bc, u_ref):
    beta = 0.1
    sys0 = tube_system(classical_tube(beta), 1.0, 24, left=bc[0], right=bc[1],
                       inflow=Inflow.constant_speed(1.0))
    crit = critical_parameter(lambda u: sys0.with_flow_speed(u / np.sqrt(beta)),
                              0.95 * u_ref, 1.05 * u_ref, n_scan=2, xtol=1e-5,
                              metric="stiffness")
    # validation.md §2: divergence at u = π (PP), 2π (CC), independent of β
    assert crit is not None and crit.kind == "divergence"
    assert abs(crit.value / u_ref - 1) < 0.005, crit.value


def _mode_run(sys, u, n_steps, dt):
    s = sys.with_flow_speed(u)
    eq = equilibrium(s)
    lin = linearise(s, eq.state)
    md = modes(lin, max_frequency=400.0)
    # the flutter branch: the least stable mode among the low bending modes (5–40 rad/s)
    band = (md.lam.imag > 5.0) & (md.lam.imag < 40.0)
    k = int(np.flatnonzero(band)[np.argmax(md.lam.real[band])])
    lam = md.lam[k]
    st = perturbed_state(s, eq.state, lin, md.shapes[:, k], lam, 1e-4)
    sol = simulate(s, ImplicitMidpoint(dt), st, t1=n_steps * dt, save_every=2)
    return sol, lam


def test_time_simulation_around_flutter_threshold():
    # β = 0.2 cantilever (N = 16, moderate stiffness so the run is cheap); the discrete
    # linearisation's least stable mode, started with amplitude 1e-4, must decay just below
    # and grow just above the threshold, at the linear growth rate and frequency
    beta = 0.2
    tube = classical_tube(beta, S=1e4, J=1e-4)
    sys0 = tube_system(tube, 1.0, 16, left="clamped", right="free",
                       inflow=Inflow.constant_speed(1.0))
    res = {}
    for f in (0.95, 1.05):
        sol, lam = _mode_run(sys0, f * 5.59 / np.sqrt(beta), 900, 0.004)
        t = sol["time"]
        tip = sol["position"][:, -1, 1:]
        # the mode lies in one plane through the axis: project the tip on that direction
        u, sv, vt = np.linalg.svd(tip, full_matrices=False)
        z = tip @ vt[0]
        pk = np.array([i for i in range(1, len(z) - 1)
                       if abs(z[i]) >= abs(z[i - 1]) and abs(z[i]) >= abs(z[i + 1])])
        g = np.polyfit(t[pk], np.log(np.abs(z[pk])), 1)[0]
        zc = np.flatnonzero(np.sign(z[1:]) != np.sign(z[:-1]))
        tz = t[zc] - z[zc] * (t[zc + 1] - t[zc]) / (z[zc + 1] - z[zc])
        w = np.pi / np.mean(np.diff(tz))
        res[f] = (g, w, lam.real)
        assert abs(w / abs(lam.imag) - 1) < 0.01, (w, lam)
        assert abs(g - lam.real) < 0.05 * abs(lam.real) + 0.01, (g, lam)
        # energy budget of the open system: E(t) − E(0) = net work at inlet and outlet
        E = sol["energy_total"] - sol["energy_total"][0]
        W = sol["energy_inflow_work"]
        # closes to O((ωΔt)²) ≈ 3e-3 of the energy exchanged (velocities at the nodes come
        # from the discrete momenta, second-order accurate)
        scale = np.abs(np.diff(sol["energy_inflow_work"])).max() + np.abs(E).max()
        assert np.abs(E - W).max() < 1e-2 * scale, (np.abs(E - W).max(), scale)
    # decays just below, grows just above: measured on the tip, and as the linearisation says
    assert res[0.95][0] < 0 < res[1.05][0], res
    assert res[0.95][2] < 0 < res[1.05][2], res


# Agreement of the discrete linearisation with the continuous geometric model (shear, rotary
# inertia, a_Γ, a_κ, with and without pressure): tests/test_geometric_pressure_agreement.py
