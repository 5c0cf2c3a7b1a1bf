"""Collapsing cross-section (issue 3): the pressure couple of a curvature-dependent flow area
is a bending stiffness, K_eff = EI − 2 a_κ A0 p (docs/theory/discretisation.md §8.1).

* The discrete linearisation of a straight periodic tube at base pressure p0 goes unstable
  exactly where K_eff of its longest wave vanishes; in the discrete model the element area
  sees the joint curvatures averaged over two joints, so a wave of wavenumber k feels
  K_d(k) = EI − 2 a_κ A0 p0 cos²(kΔs/2) and the threshold is p0 = p*/cos²(π/N), which tends
  to the continuum p* = EI/(2 a_κ A0) at second order (bisection of the growth rate: 1.0717 p*
  at N = 12, 1.0172 p* at N = 24, against 1.0718 and 1.0173). Beyond it growth rates
  increase with N (ill-posed). The flow speed alone (p0 = 0) has no effect, even at
  ρA0U²|a_κ| = 2 EI.
* A simulation entering the ill-posed region stops with a one-line message.
"""

import dataclasses
import math

import numpy as np
import pytest

from flexitube._jax import jnp
from flexitube.dynamics import initial_state, linearise, modes, tube_system
from flexitube.dynamics.wellposed import (
    bending_stiffness_margin,
    critical_pressure,
)
from flexitube.model import Tube
from flexitube.model.cross_section import ExponentialArea, StrainArea

RI, RO = 0.008, 0.011
A0 = math.pi * RI**2
AK = -0.0015  # m², the example's law


def hose_tube(a_stretch=-1.0, a_curvature=AK, law=ExponentialArea):
    # a_Γ = −1 switches the transverse pressure thrust off (P_eff = A0(1 + a_Γ)p0 = 0,
    # model.md §4.3), so that p0 acts on the transverse waves only through K_eff
    base = Tube.hollow_circular(inner_radius=RI, outer_radius=RO, youngs_modulus=5.0e6,
                                wall_density=1200.0, fluid_density=1000.0)
    return base.replace(area_law=law(A0, a_stretch, a_curvature))


def test_margin_closed_form():
    # straight tube: K_eff = EI − 2 a_κ A0 p for both laws; zero at p*
    for law in (ExponentialArea, StrainArea):
        tube = hose_tube(law=law)
        EI = float(tube.bending_stiffness[2])
        p = np.array([0.0, -3.0e4, 2.0e4])
        K = bending_stiffness_margin(tube, np.zeros((3, 3)), np.tile([1.0, 0, 0], (3, 1)), p)
        np.testing.assert_allclose(K, EI - 2 * AK * A0 * p, rtol=1e-12)
        assert abs(critical_pressure(tube) - EI / (2 * AK * A0)) < 1e-9
    # bent exponential tube (κ along E3): the smaller eigenvalue is the out-of-plane one,
    # EI − 2 a_κ A p with the local area A = A0 exp(a_κ κ²)
    tube = hose_tube(a_stretch=0.0)
    EI = float(tube.bending_stiffness[2])
    k, p = 12.0, -2.0e4
    K = float(bending_stiffness_margin(tube, jnp.array([0.0, 0.0, k]),
                                       jnp.array([1.0, 0.0, 0.0]), p))
    A = A0 * math.exp(AK * k * k)
    assert abs(K - (EI - 2 * AK * A * p)) < 1e-12


def _growth(s, st0, p0):
    st = dataclasses.replace(st0, mu=jnp.full(s.n_elements, -p0))
    return float(modes(linearise(s, st)).lam.real.max())


# Zero modes (rigid motions, relabelling) come out at |Re λ| ≲ 1e-4 s⁻¹; the slowest unstable
# wave at 2 % past the threshold grows at ≈ k₁²√(0.02 EI/(m+M)) ≈ 20 s⁻¹ for a period of 0.2 m.
NOISE = 1e-2


@pytest.mark.parametrize("N", [12, 24])
def test_short_waves_unstable_iff_keff_negative(N):
    tube = hose_tube()
    s = tube_system(tube, 0.2, N, topology="periodic")
    st0 = initial_state(s)  # no flow
    pstar = critical_pressure(tube)  # −6.87e4 Pa
    f_N = 1.0 / math.cos(math.pi / N) ** 2  # discrete threshold in units of p*
    # the discrete threshold converges to the continuum one at second order:
    # f_N − 1 = tan²(π/N) ≈ (π/N)² (7.2 % at N = 12, 1.7 % at N = 24)
    assert 0 < f_N - 1 <= 1.1 * (math.pi / N) ** 2
    assert _growth(s, st0, 0.98 * f_N * pstar) < NOISE
    assert _growth(s, st0, 1.02 * f_N * pstar) > 1.0
    # a positive pressure (a_κ < 0) only stiffens
    assert _growth(s, st0, -2.0 * pstar) < NOISE


def test_illposed_growth_increases_with_resolution_and_flow_alone_is_harmless():
    tube = hose_tube()
    pstar = critical_pressure(tube)
    EI = float(tube.bending_stiffness[2])
    M = tube.fluid_density * A0
    U = math.sqrt(2.0 * EI / (M * abs(AK)))  # ρA0U²|a_κ| = 2 EI (16.6 m/s)
    g = {}
    for N in (12, 24):
        s = tube_system(tube, 0.2, N, topology="periodic")
        g[N] = _growth(s, initial_state(s), 1.5 * pstar)
        # p0 = 0 with fast flow: still stable (the long-wave band needs
        # (1−β)MU² > EI(2π/L)², not met for L = 0.2 m), a_κ has no effect
        assert _growth(s, initial_state(s, flow_speed=U), 0.0) < NOISE
    # Euler–Bernoulli regime: the fastest unstable wave is near the grid scale and its rate
    # ∝ k², ×4 per doubling (×2 once shear and rotary inertia take over): ill-posed
    assert g[24] > 2.0 * g[12] > 0


HOSE = """\
title = "collapsing hose, {what}"
[tube]
length = 1.0
inner_radius = 0.008
outer_radius = 0.011
youngs_modulus = 5.0e6
wall_density = 1200.0
[fluid]
density = 1000.0
speed = 1.0
outlet_pressure = {p_out}
[cross_section]
law = "exponential"
a_stretch = -1.0
a_curvature = -0.0015
[boundary]
start = "clamped"
end = "free"
[initial]
perturbation = 0.001
[discretisation]
elements = 8
[integrator]
time_step = {dt}
[run]
duration = {duration}
[output]
every = {dt}
chunk = 8
"""


def test_run_entering_the_ill_posed_region_fails_with_the_reason(tmp_path, monkeypatch,
                                                                capsys):
    # One compiled loop for both cases (same structure, values only).
    # (1) Suction p = −200 kPa < p* = EI/(2 a_κ A0) = −68.7 kPa: K_eff < 0 from the first
    #     step. (2) Positive pressure +100 kPa stiffens (K_eff = 2.5 EI) but with Δt = 4 ms the
    #     explicit pressure couple has Δt ω_p ≈ 3 > 2 (ω_p² ≈ 2|a_κ|A0 p/(JΔs²), ×1.4 at
    #     the clamp; docs/theory/discretisation.md §8.2).
    from flexitube.cli import run
    from flexitube.io import load

    monkeypatch.setenv("FLEXITUBE_CACHE_DIR", "")
    for name, p_out, dt, expect in (("suction", -2.0e5, 1e-3, "ill-posed"),
                                    ("pressurised", 1.0e5, 4e-3, "time step too large")):
        case = tmp_path / f"{name}.toml"
        case.write_text(HOSE.format(what=name, p_out=p_out, dt=dt, duration=40 * dt))
        out = tmp_path / name
        assert run(["run", str(case), "--out", str(out), "--quiet"]) == 1
        line = capsys.readouterr().out.strip()
        ds = load(out)
        assert ds.attrs["status"] == "failed"
        assert expect in ds.attrs["error"] and expect in ds.attrs["summary"]
        assert line.startswith("failed: " + expect) and "\n" not in line
        assert "a_curvature = -0.0015 m^2" in line and "flow speed 1 m/s" in line
        if name == "suction":
            assert "p* = EI/(2 a_kappa A0) = -6.865e+04 Pa" in line
        else:
            assert "use dt < " in line
        # stopped at once, every saved state finite
        assert np.isfinite(ds["position"].values).all() and ds.sizes["time"] <= 2


@pytest.mark.slow
def test_implicit_step_is_unstable_exactly_beyond_the_pressure_couple_limit():
    # Pressurised hose (+100 kPa, a_κ < 0: K_eff = 2.5 EI, physically well posed), 8
    # elements. ω_p from the power iteration equals the dense λ_max; the implicit step
    # (pressure couple at the time node) keeps the curvature bounded for Δt = 0.9·2/ω_p
    # and blows up at the grid scale within 300 steps for Δt = 1.1·2/ω_p
    # (docs/theory/discretisation.md §8.2). Check off: this is what the check prevents.
    from flexitube.case import build
    from flexitube.case.case import Case
    from flexitube.dynamics.simulate import simulate
    from flexitube.dynamics.wellposed import (
        pressure_couple_frequency,
        pressure_couple_frequency_dense,
    )

    def hose(dt):
        c = Case.from_string(HOSE.format(what="step", p_out=1.0e5, dt=dt, duration=0.1))
        s = build.system(c)
        return s, build.integrator(c, s), build.initial_state(c, s)

    s, _, st0 = hose(1e-3)
    w = float(pressure_couple_frequency(s, st0.config, st0.mu))
    assert w == pytest.approx(pressure_couple_frequency_dense(s, st0.config, st0.mu),
                              rel=1e-6)
    # interior estimate √(2|a_κ|A0 p/(JΔs²)) = 596 rad/s; the clamp's half joint raises it
    J = float(s.tube.rotary_inertia[2])
    w_int = math.sqrt(2 * abs(AK) * A0 * 1.0e5 / (J * float(s.ds) ** 2))
    assert 1.0 < w / w_int < 1.5
    peak, status = {}, {}
    for f in (0.9, 1.1):
        s, integ, st0 = hose(f * 2.0 / w)
        sol = simulate(s, integ, st0, t1=300 * float(integ.dt), save_every=10,
                       chunk_frames=31, throw=False, check_wellposed=False)
        k = np.abs(sol.frames["strain_Omega"][..., 1:]).max(axis=(1, 2))
        peak[f] = k.max() / k[0] if np.isfinite(k).all() else np.inf
        status[f] = sol.stats["status"]
    # curvature relative to the initial perturbation's: bounded vs blown up — the unstable
    # run grows until its Newton solve fails (the run then stops, keeping the frames before:
    # measured 300× the initial curvature) or its state overflows
    assert peak[0.9] < 3.0 and status[0.9] == "ok", (peak, status)
    assert peak[1.1] > 100.0, peak
    assert status[1.1].startswith(("Newton did not converge", "diverged")), status
