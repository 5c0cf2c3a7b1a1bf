"""Time-stepping state, initial states and the velocities of a state.

The integrators evolve positions and (discrete) momenta (q_k, p_k) — the natural variables of a
variational integrator, in which the discrete Noether momenta are exact. Velocities are
recovered when needed (saving, diagnostics) by the constrained Legendre transform
(RATTLE projection, docs/theory/discretisation.md §5): M(q) v + Gᵀλ = p, G v = 0.
"""

from __future__ import annotations

import dataclasses
import math
from functools import partial

import jax
import numpy as np

from flexitube._jax import jit_once, jnp
from flexitube.dynamics import discrete as dd
from flexitube.dynamics.discrete import Config, Tangent
from flexitube.dynamics.layout import from_cells, inlet_slot, make_layout, to_cells
from flexitube.dynamics.newton import linear_factor, linear_solve
from flexitube.dynamics.system import TubeSystem
from flexitube.errors import ParameterError
from flexitube.model.rotations import quat_exp


@partial(jax.tree_util.register_dataclass,
         data_fields=["t", "config", "momentum", "mu", "increment", "fresh"], meta_fields=[])
@dataclasses.dataclass(frozen=True)
class State:
    """Integrator state at time ``t`` (s).

    * ``config`` -- :class:`~flexitube.dynamics.discrete.Config` (positions m, quaternions,
      fluid labels m³);
    * ``momentum`` -- discrete momenta (N s at nodes; body angular momentum N m s per element;
      fluid-label momenta kg/(m s));
    * ``mu`` -- pressure multiplier μ = −p (Pa) per element at ``t`` (from the last step);
    * ``increment`` -- the last step's increments (Newton predictor);
    * ``fresh`` -- (bool) the momentum is the continuous one, ∂L/∂v at ``t``, not a step's
      (a state built by :func:`initial_state` or an equilibrium): the first step's
      constraint impulse then covers half a step, so its multiplier is half the pressure
      at ``t`` and is reported doubled (docs/theory/discretisation.md §5).
    """

    t: jax.Array
    config: Config
    momentum: Tangent
    mu: jax.Array
    increment: Tangent
    fresh: jax.Array = dataclasses.field(default_factory=lambda: np.asarray(False))


def reference_config(sys: TubeSystem) -> Config:
    """Straight tube along +x (open), straight along the period vector with nodes
    i·period/N (periodic), or a stress-free-chord circle (ring)."""
    N, nn = sys.n_elements, sys.n_nodes
    ds = float(sys.length) / N
    if sys.topology == "ring":
        R = ds / (2 * math.sin(math.pi / N))
        phi = 2 * np.pi * np.arange(nn) / N
        r = np.stack([R * np.sin(phi), R * (1 - np.cos(phi)), 0 * phi], axis=1)
        ang = 2 * np.pi * (np.arange(N) + 0.5) / N
        q = np.stack([np.cos(ang / 2), 0 * ang, 0 * ang, np.sin(ang / 2)], axis=1)
    elif sys.topology == "periodic":
        D = np.asarray(sys.period_vector, dtype=float)
        r = np.arange(nn)[:, None] * D[None, :] / N
        d = D / np.linalg.norm(D)
        # the rotation taking E1 = e_x to d (half-angle quaternion; π about e_z if d = −e_x)
        c = 1.0 + d[0]
        qd = np.array([c, 0.0, -d[2], d[1]]) if c > 1e-12 else np.array([0.0, 0, 0, 1.0])
        q = np.tile(qd / np.linalg.norm(qd), (N, 1))
    else:
        r = np.zeros((nn, 3))
        r[:, 0] = np.arange(nn) * ds
        q = np.tile([1.0, 0, 0, 0], (N, 1))
    cfg = Config(jnp.asarray(r), jnp.asarray(q), jnp.zeros(nn), jnp.zeros(N))
    return cfg


_momentum = jit_once(dd.momentum)
_geometric_volumes = jit_once(dd.geometric_volumes)


def consistent_config(sys: TubeSystem, r, q) -> Config:
    """The configuration with nodes ``r`` (m) and frames ``q``, labels 0 and reference volumes
    V_ref = A|Γ|Δs (so the fluid constraint holds exactly)."""
    cfg = Config(jnp.asarray(r, dtype=float), jnp.asarray(q, dtype=float),
                 jnp.zeros(sys.n_nodes), jnp.zeros(sys.n_elements))
    if sys.has_fluid:
        cfg = dataclasses.replace(cfg, vref=_geometric_volumes(sys, cfg))
    return cfg


def _velocity_problem(sys: TubeSystem, cfg: Config, p: Tangent, t):
    """(F, layout, prescribed values) of the constrained Legendre transform M v + Gᵀλ = p,
    G v = 0 with supports at rest and the prescribed inlet flux (affine in (v, λ))."""
    lay = make_layout(sys)
    fixed = jnp.asarray(lay.fixed)
    presc = jnp.zeros((lay.n_cells, lay.cell))
    if sys.has_fluid and sys.open_flow:
        presc = presc.at[inlet_slot(sys)].set(dd.inflow_flux(sys, t))
    _, Gvjp = jax.vjp(lambda e: dd.constraint(sys, dd.retract(cfg, e)),
                      dd.zeros_like_tangent(cfg))

    def F(Y):
        vr, vw, vc, lam = from_cells(lay, sys, jnp.where(fixed, presc, Y))
        v = Tangent(vr, vw, vc)
        P = dd.momentum(sys, cfg, v)
        A = P - p
        if sys.has_fluid:
            A = A - Gvjp(lam)[0]
            gv = jax.jvp(lambda e: dd.constraint(sys, dd.retract(cfg, e)),
                         (dd.zeros_like_tangent(cfg),), (v,))[1]
        else:
            gv = jnp.zeros(sys.n_elements)
        R = to_cells(lay, sys, A.r, A.w, A.chi, gv)
        return jnp.where(fixed, Y - presc, R)

    return F, lay, presc


def mass_factor(sys: TubeSystem, cfg: Config, t):
    """Factorised matrix of :func:`project_velocity` at ``cfg``. Without fluid the mass
    matrix does not depend on the configuration (|Λᵀṙ| = |ṙ|, body inertia), so one factor
    serves every state of a run (``simulate`` computes it once per chunk)."""
    F, lay, presc = _velocity_problem(sys, cfg, dd.zeros_like_tangent(cfg), t)
    return linear_factor(F, lay, sys.cyclic, presc)


@jit_once
def project_velocity(sys: TubeSystem, cfg: Config, p: Tangent, t,
                     factor=None) -> tuple[Tangent, jax.Array]:
    """Velocities of (q, p): solve M v + Gᵀλ = p, G v = 0, with supports at rest and the
    prescribed inlet flux (RATTLE projection). Returns (v, λ). ``factor``: the matrix's
    :func:`mass_factor`, when known (tubes without fluid)."""
    F, lay, presc = _velocity_problem(sys, cfg, p, t)
    Y = linear_solve(F, lay, sys.cyclic, presc, factor)
    vr, vw, vc, lam = from_cells(lay, sys, Y)
    return Tangent(vr, vw, vc), lam


@jit_once
def _fluxes(sys, cfg, vr, vw, phi0):
    """Node fluxes consistent with the wall velocity: Φ_{e+1} = Φ_e − V̇_e."""
    Vdot = jax.jvp(lambda e: dd.geometric_volumes(sys, dd.retract(cfg, e)),
                   (dd.zeros_like_tangent(cfg),),
                   (Tangent(vr, vw, jnp.zeros(sys.n_nodes)),))[1]
    cum = jnp.concatenate([jnp.zeros(1), jnp.cumsum(Vdot)])
    if sys.cyclic:
        phi = -cum[:-1]
        return phi - jnp.mean(phi) + phi0
    return phi0 - cum


def initial_state(sys: TubeSystem, *, position=None, quaternion=None, velocity=None,
                  angular_velocity=None, flow_speed: float | None = None,
                  t0: float = 0.0) -> State:
    """State at time ``t0`` (s) from positions (m, (n_nodes, 3)), unit quaternions ((N, 4)),
    node velocities (m/s) and body angular velocities (1/s); defaults: the reference
    configuration at rest. The fluid fills the tube (V_ref = A|Γ|Δs, constraint exact) and
    its node fluxes follow from continuity with the prescribed inflow; for periodic/ring
    tubes ``flow_speed`` (m/s) sets the mean flux A0·U (the free fluid degree of freedom).
    With fluid the velocities are then projected onto the constraint (RATTLE projection,
    :func:`project_velocity`): velocities that satisfy it are kept exactly; a wall velocity
    that would change the total volume of a closed (ring/periodic) tube is corrected.
    """
    ref = reference_config(sys)
    r = ref.r if position is None else jnp.asarray(position, dtype=float)
    q = ref.q if quaternion is None else jnp.asarray(quaternion, dtype=float)
    if r.shape != (sys.n_nodes, 3):
        raise ParameterError("position", f"must have shape ({sys.n_nodes}, 3)", r.shape)
    if q.shape != (sys.n_elements, 4):
        raise ParameterError("quaternion", f"must have shape ({sys.n_elements}, 4)", q.shape)
    if flow_speed is not None and not sys.cyclic:
        raise ParameterError("flow_speed", "only for periodic/ring tubes (open tubes use "
                             "the system's inflow)", flow_speed)
    cfg = consistent_config(sys, r, q)
    vr = jnp.zeros_like(r) if velocity is None else jnp.asarray(velocity, dtype=float)
    vw = jnp.zeros((sys.n_elements, 3)) if angular_velocity is None else jnp.asarray(
        angular_velocity, dtype=float)
    t0 = jnp.asarray(float(t0), dtype=jnp.float64)
    if sys.has_fluid:
        if sys.cyclic:
            phi0 = 0.0 if flow_speed is None else float(flow_speed) * sys.tube.area_law.A0
        else:
            phi0 = dd.inflow_flux(sys, t0)
        vc = _fluxes(sys, cfg, vr, vw, phi0)
    else:
        vc = jnp.zeros(sys.n_nodes)
    v = Tangent(vr, vw, vc)
    p = _momentum(sys, cfg, v)
    if sys.has_fluid:
        # make p consistent with supports/closed ends and the constraint (projection). On a
        # ring or periodic tube the fluxes of `_fluxes` close around the loop only if the
        # wall velocity keeps the total tube volume (Σ V̇_e = 0, incompressible fluid in a
        # closed tube); otherwise the last element's continuity would fail, and the
        # projection removes the volume-changing part of the velocity (M-orthogonally)
        v, _ = project_velocity(sys, cfg, p, t0)
        p = _momentum(sys, cfg, v)
    mu = jnp.full(sys.n_elements, -sys.outlet_pressure if sys.open_flow else 0.0,
                  dtype=jnp.float64)
    return State(t0, cfg, p, mu, dd.zeros_tangent(sys), np.asarray(True))


def rotate_about(q, axis_angle):
    """Helper: left-multiply frames by the rotation ``axis_angle`` (rad, spatial)."""
    from flexitube.model.rotations import quat_mul

    return quat_mul(quat_exp(jnp.asarray(axis_angle, dtype=float)), q)
