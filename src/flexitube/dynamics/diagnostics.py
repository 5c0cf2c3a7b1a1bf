"""Diagnostics of a state: the fields of docs/dev/results-contract.md.

Energies (model.md §2.6): kinetic (wall + fluid), elastic, gravitational; total linear and
angular momentum of wall + fluid (the discrete Noether momenta Σ p_r and Σ (r × p_r + Λ π));
fluid volume Σ V_e and the constraint residual max |V_e − A_e|Γ_e|Δs|; flow speed |uΓ| and
pressure p = −μ per element; node volume fluxes Φ_i.
"""

from __future__ import annotations

import jax

from flexitube._jax import jnp
from flexitube.dynamics import discrete as dd
from flexitube.dynamics.state import State, project_velocity
from flexitube.dynamics.system import TubeSystem
from flexitube.model import lagrangian as mlag
from flexitube.model.rotations import quat_rotate


def energies(sys: TubeSystem, cfg, vel):
    """(kinetic, elastic, gravity) energies, J."""
    return (dd.kinetic_energy(sys, cfg, vel), dd.elastic_energy(sys, cfg),
            dd.gravity_energy(sys, cfg))


def momenta(sys: TubeSystem, cfg, p):
    """Total linear (kg m/s) and angular (kg m²/s, about the origin) momentum of wall and
    fluid from the discrete momenta (spatial frame)."""
    lin = jnp.sum(p.r, axis=0)
    ang = jnp.sum(jnp.cross(cfg.r, p.r), axis=0) + jnp.sum(quat_rotate(cfg.q, p.w), axis=0)
    return lin, ang


def frame(sys: TubeSystem, state: State, mu=None, mass_factor=None) -> dict:
    """Results-contract fields of one state (JAX arrays); ``mu`` defaults to ``state.mu``;
    ``mass_factor`` (:func:`~flexitube.dynamics.state.mass_factor`, tubes without fluid) saves
    refactorising the mass matrix for every frame."""
    cfg, p = state.config, state.momentum
    mu = state.mu if mu is None else mu
    vel, _ = project_velocity(sys, cfg, p, state.t, mass_factor)
    G, On = dd.strains(sys, cfg)
    T, U, Ug = energies(sys, cfg, vel)
    lin, ang = momenta(sys, cfg, dd.momentum(sys, cfg, vel))
    out = {
        "time": state.t,
        "position": cfg.r,
        "velocity": vel.r,
        "quaternion": cfg.q,
        "angular_velocity": vel.w,
        "strain_Gamma": G,
        "strain_Omega": On if sys.cyclic else On[1:-1],
        "energy_kinetic": T,
        "energy_elastic": U,
        "energy_gravity": Ug,
        "energy_total": T + U + Ug,
        "momentum_linear": lin,
        "momentum_angular": ang,
    }
    if sys.has_fluid:
        Oe = dd.Omega_elements(sys, On)
        V, Q, phibar, u = dd.flow_kinematics(sys, cfg, vel)
        out.update({
            "area": mlag.flow_area(sys.tube, Oe, G),
            "flow_speed": jnp.abs(u) * jnp.linalg.norm(G, axis=-1),
            "volume_flux": vel.chi,
            "pressure": -mu,
            "fluid_volume": jnp.sum(V),
            "constraint_residual": jnp.max(jnp.abs(dd.constraint(sys, cfg))),
        })
    return out


def frame_numpy(sys: TubeSystem, state: State, mu=None) -> dict:
    """:func:`frame` as NumPy arrays (one compiled call)."""
    import numpy as np

    f = jax.jit(frame)(sys, state, mu)
    return {k: np.asarray(v) for k, v in f.items()}
