"""Velocity recovery of the saved frames without fluid: the mass matrix is configuration
independent (|Λᵀṙ| = |ṙ| and the body inertia are rotation invariant), so the factor that
``simulate`` computes once per chunk at the chunk's first state gives, at any other state,
the same velocities as a fresh factorisation there."""

import numpy as np

from flexitube._jax import jnp
from flexitube.dynamics import initial_state, project_velocity, tube_system
from flexitube.dynamics.state import mass_factor, rotate_about
from flexitube.model import Tube


def test_mass_factor_of_one_state_serves_every_state_without_fluid():
    tube = Tube.create(bending_stiffness=2.0, shear_stiffness=50.0, mass_per_length=1.3,
                       rotary_inertia=[2e-3, 1e-3, 1e-3])
    s = tube_system(tube, 1.0, 6, left="clamped", right="free")
    ref = initial_state(s)
    # a bent, twisted state with arbitrary velocities (consistent mass: M couples nodes)
    rng = np.random.default_rng(3)
    x = np.linspace(0.0, 1.0, 7)
    r = np.stack([x, 0.2 * x**2, -0.1 * x**3], axis=1)
    q = rotate_about(ref.config.q, [0.0, 0.0, 0.0])
    q = jnp.stack([rotate_about(q[e:e + 1], [0.1 * e, -0.2 * e, 0.3])[0] for e in range(6)])
    v = rng.normal(size=(7, 3))
    v[0] = 0.0
    st = initial_state(s, position=r, quaternion=q, velocity=v,
                       angular_velocity=rng.normal(size=(6, 3)))
    fresh, _ = project_velocity(s, st.config, st.momentum, st.t)
    reused, _ = project_velocity(s, st.config, st.momentum, st.t,
                                 mass_factor(s, ref.config, ref.t))
    assert np.abs(np.asarray(fresh.r) - v).max() < 1e-12  # the Legendre transform inverted
    assert np.abs(np.asarray(reused.r) - np.asarray(fresh.r)).max() < 1e-12
    assert np.abs(np.asarray(reused.w) - np.asarray(fresh.w)).max() < 1e-12
