"""Prescribed inflow of an open tube against the closed forms of a straight tube at rest
(ramp and user function; unsteady and steady Bernoulli; the inlet and outlet work of the
energy budget), the inflow laws themselves, a tube with closed ends (no through-flow) and a
user-written cross-section law."""

import dataclasses
from pathlib import Path

import jax
import numpy as np
import pytest

from flexitube._jax import jnp
from flexitube.dynamics import ImplicitMidpoint, Inflow, initial_state, simulate, tube_system
from flexitube.model import ConstantArea, StrainArea, Tube

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
A0, RHO, P_EXT = 0.01, 100.0, 5.0  # m², kg/m³, Pa
U, T_RAMP = 2.0, 0.2  # m/s, s
# EI = 1, wall mass 1 kg/m, L = 1 m; axial/shear stiffness 1e9 N: the pressure of the
# accelerating fluid (≤ ρ L U/T_RAMP = 1e3 Pa) and the jet thrust ρA0U² = 4 N stretch the
# wall by ≤ 1e-10 m (measured), so the tube is a rigid straight pipe to ~1e-11 relative
TUBE = Tube.create(bending_stiffness=1.0, shear_stiffness=1e9, mass_per_length=1.0,
                   rotary_inertia=1e-4, fluid_density=RHO, area_law=ConstantArea(A0))

INFLOWS = {
    "ramp speed": Inflow.ramp(U, T_RAMP),
    "function flux": Inflow.from_function(
        lambda t: A0 * U * jnp.clip(t / T_RAMP, 0.0, 1.0), quantity="flux"),
}
# (the "constant" kind of inflow is run by every other open-flow test, with constant_speed)


def test_inflow_laws_give_the_prescribed_flux_and_its_integral():
    # Φ₀(t) (m³/s) of each kind, and the per-step volume ∫Φ₀ dt by 3-point Gauss–Legendre:
    # exact for polynomials up to degree 5 (here a cubic flux), and for the ramp on steps that
    # do not straddle its end
    cubic = lambda t: 1e-3 * (1 + 2 * t - 3 * t**2 + 4 * t**3)  # noqa: E731
    cases = [
        (Inflow.constant_speed(U), lambda t: A0 * U + 0 * t,
         lambda a, b: A0 * U * (b - a)),
        (Inflow.constant_flux(0.02), lambda t: 0.02 + 0 * t, lambda a, b: 0.02 * (b - a)),
        (Inflow.ramp(U, T_RAMP), lambda t: A0 * U * np.clip(t / T_RAMP, 0, 1),
         lambda a, b: A0 * U * (b**2 - a**2) / (2 * T_RAMP)),
        (Inflow.from_function(cubic, quantity="flux"), cubic,
         lambda a, b: 1e-3 * ((b - a) + (b**2 - a**2) - (b**3 - a**3) + (b**4 - a**4))),
        (Inflow.from_function(lambda t: U * t**3, quantity="speed"),
         lambda t: A0 * U * t**3, lambda a, b: A0 * U * (b**4 - a**4) / 4),
    ]
    for inflow, phi, integral in cases:
        for t in (0.0, 0.05, 0.13, 0.19):
            assert abs(float(inflow.flux(t, A0)) - phi(t)) < 1e-15
            dt = 0.01
            got = float(inflow.volume_increment(t, dt, A0))
            assert abs(got - integral(t, t + dt)) < 1e-15, (inflow, t)
    with pytest.raises(ValueError, match="ramp_time"):
        Inflow.ramp(U, 0.0)
    with pytest.raises(ValueError, match="quantity"):
        Inflow.from_function(cubic, quantity="pressure")


def _speed(t):
    """Prescribed mean speed U(t) (m/s) and its rate (m/s²): the same ramp for every
    inflow of INFLOWS."""
    return U * np.clip(t / T_RAMP, 0, 1), np.where(t < T_RAMP, U / T_RAMP, 0.0)


@pytest.mark.parametrize("name", list(INFLOWS))
def test_inflow_follows_bernoulli_and_splits_the_budget(name):
    # a straight clamped–free pipe at rest (no gravity; straight is an equilibrium at any
    # flow speed below flutter, here u = U √(M/EI) L = 0.4 ≪ 4.7): the flow is a uniform plug
    # u = U(t) = Φ₀(t)/A0 along the whole tube, and the momentum balance of the fluid,
    # ρ (∂u/∂t + u ∂u/∂s) = −∂p/∂s with p(L) = p_ext, gives the unsteady Bernoulli profile
    #     p(s, t) = p_ext + ρ U'(t) (L − s)
    # — linear in s, so the discrete pressure (element centres) is exact up to the
    # rigid-pipe approximation. Work done on the system: at the inlet Φ₀(½ρU² + p(0)), at
    # the outlet −Φ₀(½ρU² + p_ext); their sum is the fluid kinetic energy ½ρA0 L U².
    # (This test caught the Newton stopping test ignoring the multipliers: the inlet
    # element's pressure was off by ρUU'Δt/2, first order in Δt; newton.MU_RTOL.)
    dt, n = 0.005, 60
    s = tube_system(TUBE, 1.0, 10, left="clamped", right="free", inflow=INFLOWS[name],
                    outlet_pressure=P_EXT)
    sol = simulate(s, ImplicitMidpoint(dt), initial_state(s), t1=n * dt, save_every=1)
    assert sol.stats["newton_failures"] == 0
    t = sol["time"]
    Ut, dUt = _speed(t)
    # the boundary condition, exactly, and continuity along the tube: the flux is Φ₀(t) at
    # every node, up to the wall's axial vibration at the Nyquist frequency (amplitude
    # ≤ 1e-10 m, so ≤ A0·1e-10 m/Δt; measured 1e-6 relative)
    flux = sol["volume_flux"]
    assert np.abs(flux[:, 0] - A0 * Ut).max() < 1e-14 * A0 * U
    assert np.abs(flux - (A0 * Ut)[:, None]).max() < 1e-5 * A0 * U
    assert np.abs(sol["position"][:, :, 1:]).max() < 1e-12  # the pipe does not bend
    # the pressure of frame k is the multiplier of the step from t_k (SHAKE: centred at t_k);
    # U' jumps at T_RAMP, so that frame is not compared. Frame 0 is: the run starts from
    # the continuous momentum, so the first step's impulse stands for half a step and its
    # multiplier is reported doubled (docs/theory/discretisation.md §5; it used to be half
    # the physical pressure)
    s_el = sol.static["s_element"]
    p_ref = P_EXT + RHO * dUt[:, None] * (1.0 - s_el[None, :])
    keep = np.abs(t - T_RAMP) > 1e-12
    err = np.abs(sol["pressure"] - p_ref)[keep].max()
    assert err < 1e-9 * (P_EXT + RHO * U / T_RAMP), err  # measured ≈ 4e-12 relative
    # energy budget split between the ends (closed forms integrated exactly, U piecewise
    # linear: a fine trapezoid rule on 2000 sub-steps is exact to 1e-9)
    tf = np.linspace(0, t[-1], 2001)
    Uf, _ = _speed(tf)
    w_out = -A0 * Uf * (0.5 * RHO * Uf**2 + P_EXT)
    W_out = np.concatenate([[0], np.cumsum(0.5 * (w_out[1:] + w_out[:-1]) * np.diff(tf))])
    W_out = np.interp(t, tf, W_out)
    E_fluid = 0.5 * RHO * A0 * 1.0 * Ut**2
    scale = np.abs(W_out).max()
    # the scheme's midpoint impulses against the exact integral: O(Δt²) (measured 1e-4 at
    # this Δt, 4× less at Δt/2); the frame at the kink of U(t) splits the inlet impulse
    # half-half across a jump of the reaction (an O(Δt) error in that frame only)
    smooth = np.abs(t - T_RAMP) > 1e-12
    assert np.abs(sol["energy_outlet_work"] - W_out).max() < 1e-3 * scale
    assert np.abs(sol["energy_inlet_work"] + W_out - (E_fluid - E_fluid[0]))[smooth].max() \
        < 1e-3 * scale
    dE = sol["energy_total"] - sol["energy_total"][0]
    assert np.abs(dE - (E_fluid - E_fluid[0])).max() < 1e-8 * scale  # measured 2e-9
    assert np.allclose(sol["energy_inflow_work"],
                       sol["energy_inlet_work"] + sol["energy_outlet_work"], rtol=0,
                       atol=1e-14 * scale)


def test_closed_ends_keep_the_fluid_and_conserve_energy():
    # closed ends (inflow=None): no flux through either end, the fluid moves only inside the
    # tube (its area depends on curvature and stretch, so bending pumps it along); the system
    # is conservative: fluid volume exact, energy error O(Δt²) (halving Δt divides it by ≈ 4).
    # Over longer runs this error grows slowly (≈ linearly for 8 s, then levels off) while
    # the same cantilever without fluid stays at 1e-5: documented in
    # docs/theory/discretisation.md §8, not asserted away here.
    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=1e3, mass_per_length=1.0,
                       rotary_inertia=1e-3, fluid_density=RHO,
                       area_law=StrainArea(A0, a_stretch=-0.5, a_curvature=-1e-3))
    s = tube_system(tube, 1.0, 10, left="clamped", right="free", gravity=[0.0, 0.0, -9.81])
    err = []
    for dt in (2e-3, 1e-3):
        sol = simulate(s, ImplicitMidpoint(dt), initial_state(s), t1=0.5,
                       save_every=int(round(0.01 / dt)))
        assert sol.stats["newton_failures"] == 0
        flux = sol["volume_flux"]
        assert np.abs(flux[:, [0, -1]]).max() == 0.0
        assert np.abs(flux[:, 1:-1]).max() > 1e-7  # the fluid does move inside
        V = sol["fluid_volume"]
        assert np.abs(V - V[0]).max() < 1e-13 * V[0]
        assert np.abs(sol["energy_inflow_work"]).max() == 0.0
        E = sol["energy_total"]
        scale = np.abs(sol["energy_gravity"] - sol["energy_gravity"][0]).max()
        err.append(np.abs(E - E[0]).max() / scale)
    assert err[0] < 1e-3, err  # measured 2e-4
    assert 3.0 < err[0] / err[1] < 5.0, err  # second order


def _user_area(dOmega, Gamma, A0):
    # the exponential law, written as a user would (jax.numpy only)
    st = jnp.sqrt(jnp.sum(Gamma * Gamma, axis=-1))
    k2 = dOmega[..., 1] ** 2 + dOmega[..., 2] ** 2
    return A0 * jnp.exp(-0.8 * (st - 1.0) - 0.05 * k2)


def test_user_area_function_runs_the_whole_model():
    # a cross-section law given as a jax.numpy function (CustomArea) goes through the same
    # autodiff as the built-in laws: the equilibrium of a pressurised hose with flow and
    # gravity — full Newton on the banded Jacobian, i.e. second derivatives of the law —
    # has the same shape and pressure field as with ExponentialArea(a_Γ = −0.8,
    # a_κ = −0.05), to round-off. (Time runs and the linearisation differentiate the same
    # energies; the law's effect on the modes is asserted against the continuum model in
    # tests/test_geometric_pressure_agreement.py.)
    from flexitube.dynamics import equilibrium
    from flexitube.model import CustomArea, ExponentialArea

    def run(law):
        tube = Tube.create(bending_stiffness=[0.8, 1.0, 1.0],
                           shear_stiffness=[200.0, 60.0, 60.0], mass_per_length=0.6,
                           rotary_inertia=[0.004, 0.002, 0.002], fluid_density=0.4 / A0,
                           area_law=law)
        s = tube_system(tube, 1.0, 8, left="clamped", right="free",
                        inflow=Inflow.constant_speed(4.0), outlet_pressure=100.0,
                        gravity=[0.0, 0.0, -1.0])
        return equilibrium(s)

    eq_u = run(CustomArea(A0, _user_area))
    eq_b = run(ExponentialArea(A0, a_stretch=-0.8, a_curvature=-0.05))
    mu_b = np.asarray(eq_b.state.mu)
    assert np.abs(np.asarray(eq_u.state.mu) - mu_b).max() < 1e-10 * np.abs(mu_b).max()
    r_b = np.asarray(eq_b.state.config.r)
    assert np.abs(np.asarray(eq_u.state.config.r) - r_b).max() < 1e-12
    assert np.abs(r_b[-1, 2]) > 1e-3  # the hose does sag
    # the law acts: the pressure varies along the sagging hose with the area (Bernoulli)
    assert np.ptp(mu_b) > 1e-3 * np.abs(mu_b).max()


def test_a_run_from_an_equilibrium_saves_its_pressure_from_the_first_frame():
    # a hanging hose with flow and a stretch-dependent area: the pressure of the steady state
    # varies along it (hydrostatic head, Bernoulli); a run started there stays there, so
    # every saved pressure, the first one included, is the equilibrium's to the Newton
    # tolerance. (The first frame used to hold half of it: the run starts from the
    # continuous momentum and the first step's multiplier stands for half a step's impulse,
    # docs/theory/discretisation.md §5.)
    from flexitube.dynamics import equilibrium

    tube = Tube.hollow_circular(inner_radius=0.008, outer_radius=0.011, youngs_modulus=5e6,
                                wall_density=1200.0, fluid_density=1000.0, a_stretch=-0.5)
    s = tube_system(tube, 1.0, 10, inflow=Inflow.constant_speed(2.0), outlet_pressure=300.0,
                    gravity=[-9.81, 0.0, 0.0])
    eq = equilibrium(s, steps=4)
    p_eq = -np.asarray(eq.state.mu)
    assert np.ptp(p_eq) > 5e3  # Pa: ≈ ρ g L of head along the hose
    sol = simulate(s, ImplicitMidpoint(1e-3), eq.state, t1=5e-3)
    err = np.abs(sol["pressure"] - p_eq[None, :]).max(axis=1)
    assert np.all(err < 1e-9 * np.abs(p_eq).max()), err  # measured 1.3e-11 relative


def test_a_long_hose_full_of_water_takes_its_first_step():
    # a 6 m garden hose (EI = 0.041 N m², water, Δs = 0.6 m) bent by 1 mm at rest: the
    # pressure multipliers' round-off in a step grows like ρ(Δs/Δt)² (5e-5 Pa here) while
    # the relative test's floor EI/(A0 L²) shrinks like 1/L² (3.8 Pa): the multipliers'
    # update stagnated at 1e-5 relative, above the old fixed 1e-6, and the first step never
    # converged with any Newton matrix. Measured now: 3 iterations.
    from flexitube.case import Case, build
    case = (Case.from_toml(EXAMPLES / "garden_hose_flutter.toml")
            .with_value("tube.length", 6.0).with_value("fluid.speed", 0.0)
            .with_value("discretisation.elements", 10)
            .with_value("integrator.time_step", 1e-4))
    sys = build.system(case)
    state = build.initial_state(case, sys)
    # a fresh Jacobian for the step (the run's chord Newton starts from one too; full Newton
    # stalled at the same update)
    integ = dataclasses.replace(build.integrator(case, sys), jacobian="step")
    _, info = jax.jit(integ.step)(sys, state)
    assert bool(info["converged"]), info
    assert int(info["iterations"]) <= 5, info
