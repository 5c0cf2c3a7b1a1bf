"""Nonlinear discrete dynamics of fluid-conveying tubes (issue 3).

Physics (model) → discretisation (:mod:`.discrete`) → solvers (:mod:`.implicit`,
:mod:`.explicit`, :mod:`.equilibrium`) → analyses (:mod:`.linearise`, :mod:`.diagnostics`).
Theory: docs/theory/discretisation.md. Typical use::

    from flexitube import Tube
    from flexitube.dynamics import (tube_system, Inflow, initial_state, ImplicitMidpoint,
                                    simulate)
    sys = tube_system(tube, 1.0, 40, left="clamped", right="free",
                      inflow=Inflow.constant_speed(3.0), gravity=[0, 0, -9.81])
    sol = simulate(sys, ImplicitMidpoint(1e-3), initial_state(sys), t1=2.0, save_every=10)
"""

from flexitube.dynamics.diagnostics import frame, frame_numpy
from flexitube.dynamics.ensemble import simulate_ensemble
from flexitube.dynamics.equilibrium import Equilibrium, equilibrium
from flexitube.dynamics.explicit import ExplicitVerlet
from flexitube.dynamics.implicit import ImplicitMidpoint
from flexitube.dynamics.linearise import (
    Critical,
    LinearSystem,
    Modes,
    critical_flow_speed,
    critical_parameter,
    growth_rate,
    linearise,
    modes,
)
from flexitube.dynamics.sensitivity import least_stable_eigenvalue, steady_state
from flexitube.dynamics.simulate import Simulation, Solution, iter_simulate, run_steps, simulate
from flexitube.dynamics.state import State, initial_state, project_velocity
from flexitube.dynamics.system import (
    Clamped,
    End,
    Free,
    Inflow,
    Pinned,
    PointLoad,
    TubeSystem,
    point_force,
    point_moment,
    tube_system,
)

__all__ = [
    "Clamped", "Critical", "End", "Equilibrium", "ExplicitVerlet", "Free", "ImplicitMidpoint",
    "Inflow", "LinearSystem", "Modes", "Pinned", "PointLoad", "Simulation", "Solution",
    "State", "TubeSystem", "critical_flow_speed", "critical_parameter", "equilibrium",
    "frame", "frame_numpy", "growth_rate", "initial_state", "iter_simulate",
    "least_stable_eigenvalue", "linearise", "modes", "point_force", "point_moment",
    "project_velocity", "run_steps", "simulate", "simulate_ensemble", "steady_state",
    "tube_system",
]
