"""Ensembles: systems of one structure in one vmapped call give each member's own run."""

import numpy as np
import pytest

from flexitube.dynamics import ImplicitMidpoint, Inflow, initial_state, simulate, tube_system
from flexitube.dynamics.ensemble import simulate_ensemble
from flexitube.errors import ParameterError
from flexitube.model import Tube


def hose(E):
    return Tube.hollow_circular(inner_radius=0.008, outer_radius=0.011, youngs_modulus=E,
                                wall_density=1200.0, fluid_density=1000.0)


def test_ensemble_members_equal_their_own_runs():
    # three hoses differing in stiffness, flow speed and gravity: the same structure
    members = [tube_system(hose(E), 0.5, 6, inflow=Inflow.ramp(U, 0.01), gravity=[0, 0, -g])
               for E, U, g in ((5e6, 2.0, 9.81), (8e6, 3.5, 0.0), (3e6, 1.0, 4.0))]
    starts = [initial_state(s, velocity=np.tile([0.0, 0.05, 0.0], (7, 1))) for s in members]
    integ = ImplicitMidpoint(1e-3, tol=1e-12)
    ens = simulate_ensemble(members, integ, starts, t1=0.03, save_every=5)
    assert ens.frames["position"].shape == (3, 7, 7, 3)
    assert ens.stats["finite"].all() and not ens.stats["newton_failures"].any()
    for k, (s, st) in enumerate(zip(members, starts, strict=True)):
        one = simulate(s, integ, st, t1=0.03, save_every=5)
        # both solve every step to the Newton tolerance (updates below 1e-12 Δs) but refresh
        # their Jacobians at different steps: positions agree to ~1e-12 Δs, velocities
        # (differences of positions over Δt = 1e-3 s) to ~1e-9 of their scale, and the
        # multipliers to their relative test (1e-9); measured ≤ 5e-12 relative
        for name in ("position", "velocity", "pressure", "energy_total"):
            ref = one.frames[name]
            scale = np.abs(ref).max() + 1e-300
            assert np.abs(ens.frames[name][k] - ref).max() <= 1e-9 * scale, (k, name)


def test_ensemble_refuses_mixed_structures():
    # refused before anything is compiled: the states need not even match the systems
    a = tube_system(hose(5e6), 0.5, 6, inflow=Inflow.constant_speed(1.0))
    b = tube_system(hose(5e6), 0.5, 8, inflow=Inflow.constant_speed(1.0))
    with pytest.raises(ParameterError, match="one structure"):
        simulate_ensemble([a, b], ImplicitMidpoint(1e-3), [None, None], t1=0.01)
