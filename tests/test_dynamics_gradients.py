"""Derivatives of outputs with respect to physical parameters: jax.grad through a time run
(implicit steps under jax.lax.custom_root) and through the least stable eigenvalue (simple
eigenvalue perturbation), against central finite differences."""

import jax
import numpy as np

from flexitube.dynamics import ImplicitMidpoint, Inflow, equilibrium, initial_state, tube_system
from flexitube.dynamics.linearise import growth_rate, linearise
from flexitube.dynamics.sensitivity import least_stable_eigenvalue
from flexitube.dynamics.simulate import run_steps
from flexitube.model import ConstantArea, Tube

HOSE = Tube.hollow_circular(inner_radius=0.008, outer_radius=0.011, youngs_modulus=5e6,
                            wall_density=1200.0, fluid_density=1000.0)


def test_grad_of_tip_deflection_after_a_run_with_respect_to_youngs_modulus():
    # an empty rubber tube falling under gravity for 20 ms from the straight shape: tip
    # height at the end against E (every stiffness ∝ E at fixed Poisson ratio)
    empty = HOSE.replace(fluid_density=0.0)
    s0 = tube_system(empty, 0.5, 4, gravity=[0, 0, -9.81])
    st0 = initial_state(s0)
    integ = ImplicitMidpoint(1e-3, tol=1e-13, differentiable=True)
    E0 = 5e6

    def tip(E):
        t = s0.tube.replace(bending_stiffness=s0.tube.bending_stiffness * (E / E0),
                            shear_stiffness=s0.tube.shear_stiffness * (E / E0))
        return run_steps(s0.replace(tube=t), integ, st0, 20).config.r[-1, 2]

    # one compiled program gives the values for the differences too
    f = jax.jit(jax.value_and_grad(tip))
    g = float(f(E0)[1])
    h = 1e-3
    fd = float((f(E0 * (1 + h))[0] - f(E0 * (1 - h))[0]) / (2 * h * E0))
    # central differences: truncation O(h²) ~ 1e-6 relative, Newton noise tol/h ~ 1e-10
    assert abs(g / fd - 1) < 1e-5, (g, fd)


def test_grad_of_growth_rate_with_respect_to_flow_speed():
    # above the critical speed of the 1 m hose (≈ 4 m/s): the flutter mode grows faster
    # with the flow; Re λ from SciPy's eigenvalues, its derivative by jax.grad
    rigid = HOSE.replace(area_law=ConstantArea(HOSE.area_law.A0))
    s0 = tube_system(rigid, 1.0, 4, inflow=Inflow.constant_speed(1.0))

    def growth(U):
        return least_stable_eigenvalue(s0.replace(inflow_factor=U), max_frequency=500.0)[0]

    def growth_np(U):  # every mode below max_frequency, as least_stable_eigenvalue
        s = s0.replace(inflow_factor=U)
        return growth_rate(linearise(s, equilibrium(s)), max_frequency=500.0,
                           resolved_only=False)[0]

    U0, h = 5.0, 1e-4
    value, d = (float(x) for x in jax.jit(jax.value_and_grad(growth))(U0))
    assert abs(value - growth_np(U0)) < 1e-9 * abs(growth_np(U0))
    fd = (growth_np(U0 + h) - growth_np(U0 - h)) / (2 * h)
    # central differences of a smooth simple eigenvalue: O(h²) ~ 1e-8 relative
    assert d > 0 and abs(d / fd - 1) < 1e-6, (d, fd)
    assert np.isfinite(d)
