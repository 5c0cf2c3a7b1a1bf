"""Implicit variational integrator on SO(3): midpoint discrete Lagrangian + RATTLE/SHAKE.

Discrete Lagrangian (docs/theory/discretisation.md §5)

    L_d(q_k, q_{k+1}) = Δt · L(q_{k+½}, v_{k+½}),  r_{k+½} = (r_k + r_{k+1})/2,
    Λ_{k+½} = Λ_k exp(½ξ),  ξ = log(Λ_kᵀΛ_{k+1}),  ω = ξ/Δt,  ṙ = (r_{k+1} − r_k)/Δt,

with the frames updated exactly on the group (Λ_{k+1} = Λ_k exp(ξ), unit quaternions).
Discrete Lagrange–d'Alembert with holonomic constraints g(q) = 0 at the time nodes:

    p_k + D₁L_d(q_k, q_{k+1}) + F⁻_k + Δt G(q_k)ᵀ μ_k = 0,   g(q_{k+1}) = 0,
    p_{k+1} = D₂L_d(q_k, q_{k+1}) + F⁺_k,

where F^∓ pull the midpoint non-conservative virtual work (damping, drag, loads, the open
outlet) back to the end points. Second order, symmetric, symplectic and momentum-preserving
for conservative systems; the constraint (fluid volume per element) holds to the Newton
tolerance. Newton uses the banded Jacobian (O(N) per step), by default factorised once and
kept across steps (chord Newton, refreshed when the iteration slows down; see
:mod:`flexitube.dynamics.newton`).
"""

from __future__ import annotations

import dataclasses
from functools import partial

import jax
import numpy as np

from flexitube._jax import jnp
from flexitube.dynamics import discrete as dd
from flexitube.dynamics.discrete import Config, Tangent
from flexitube.dynamics.layout import from_cells, inlet_slot, make_layout, to_cells
from flexitube.dynamics.newton import (
    NewtonCache,
    chord_newton,
    empty_cache,
    linear_solve,
    newton,
)
from flexitube.dynamics.state import State
from flexitube.dynamics.system import TubeSystem
from flexitube.errors import ParameterError
from flexitube.model.rotations import quat_conj, quat_exp, quat_mul


def midpoint(cfg0: Config, cfg1: Config, dt):
    """Midpoint configuration and velocities of a step (group midpoint for the frames)."""
    qm, xi = dd.quat_midpoint(cfg0.q, cfg1.q)
    cm = Config(0.5 * (cfg0.r + cfg1.r), qm, 0.5 * (cfg0.chi + cfg1.chi), cfg0.vref)
    vel = Tangent((cfg1.r - cfg0.r) / dt, xi / dt, (cfg1.chi - cfg0.chi) / dt)
    return cm, vel


def discrete_lagrangian(sys: TubeSystem, cfg0: Config, cfg1: Config, dt):
    """L_d(q_k, q_{k+1}) = Δt L(midpoint), J s."""
    cm, vel = midpoint(cfg0, cfg1, dt)
    return dt * dd.lagrangian(sys, cm, vel)


def _midpoint_forces(sys, cfg0, cfg1, t0, dt):
    """(F⁻, F⁺, work): the midpoint virtual work Δt f·δq_{k+½} pulled back to q_k and
    q_{k+1}, and the work (J) done over the step by each kind of non-conservative force
    (midpoint rule, :func:`flexitube.dynamics.discrete.nonconservative_parts`)."""
    cm, vel = midpoint(cfg0, cfg1, dt)
    rates = dd.strain_rates_between(sys, cfg0, cfg1, dt) if sys.has_kv else None
    parts = dd.nonconservative_parts(sys, cm, vel, t0 + 0.5 * dt, rates)
    work = {k: dt * dd.power(f, vel) for k, f in parts.items()}
    f = None
    for part in parts.values():
        f = part if f is None else f + part
    if not sys.has_torques:
        # nodes and labels: the midpoint is the mean of the end points, δq_{k+½} = ½(δq_k +
        # δq_{k+1}); without couples the frames' pull-back is not needed
        half = Tangent(0.5 * f.r, jnp.zeros_like(f.w), 0.5 * f.chi).scale(dt)
        return half, half, work
    z = dd.zeros_like_tangent(cfg0)

    def disp(e0, e1):
        c, _ = midpoint(dd.retract(cfg0, e0), dd.retract(cfg1, e1), dt)
        rot = 2.0 * quat_mul(quat_conj(cm.q), c.q)[:, 1:]
        return Tangent(c.r - cm.r, rot, c.chi - cm.chi)

    _, vjp = jax.vjp(disp, z, z)
    Fm, Fp = vjp(f)
    return Fm.scale(dt), Fp.scale(dt), work


@partial(jax.tree_util.register_dataclass,
         data_fields=["t", "config", "momentum", "mu", "increment", "fresh", "newton",
                      "history", "filled"], meta_fields=[])
@dataclasses.dataclass(frozen=True)
class ImplicitState(State):
    """A :class:`~flexitube.dynamics.state.State` that also carries the implicit integrator's
    factorised Newton matrix (:class:`~flexitube.dynamics.newton.NewtonCache`) from step to
    step, and the Newton unknowns of the two steps before the last (``history``, cell
    arrays) for the predictor, with ``filled``, how many of the last three steps' unknowns
    are known (0 after :meth:`ImplicitMidpoint.prepare`: the increment of a new state is
    not that of a step) — solver data, not physics."""

    newton: NewtonCache | None = None
    history: jax.Array | None = None
    filled: jax.Array | None = None

    def without_cache(self) -> State:
        """The plain :class:`State` (drops the solver cache)."""
        return State(self.t, self.config, self.momentum, self.mu, self.increment,
                     self.fresh)


_JACOBIAN = ("reuse", "step", "iteration")


@partial(jax.tree_util.register_dataclass, data_fields=["dt"],
         meta_fields=["tol", "max_iter", "jacobian", "refresh_rate", "refresh_cost",
                      "predictor",
                      "ensemble_axis", "differentiable"])
@dataclasses.dataclass(frozen=True)
class ImplicitMidpoint:
    """Variational midpoint integrator on SO(3) with SHAKE/RATTLE constraints.

    ``dt`` time step (s); ``tol`` Newton tolerance on the scaled update (positions relative to
    Δs, rotations in rad, fluid labels relative to A0·Δs); ``max_iter`` Newton iterations.
    Declared order: 2.

    ``jacobian`` chooses the Newton matrix (the converged solution is the same, to ``tol``):

    * ``"reuse"`` (default) -- chord Newton with the factorised banded Jacobian kept across
      iterations *and steps* (carried by an :class:`ImplicitState`, see :meth:`prepare`;
      :func:`~flexitube.dynamics.simulate.simulate` does this), re-evaluated at the current
      iterate when the contraction factor of the iteration exceeds ``refresh_rate``, or
      when the chord iteration would need more than ``refresh_cost`` further iterations at
      its observed rate (:func:`~flexitube.dynamics.newton.chord_newton`). Given a plain
      ``State`` it behaves like ``"step"``.
    * ``"step"`` -- a fresh Jacobian at every step's predictor, kept for that step's
      iterations (simplified Newton).
    * ``"iteration"`` -- full Newton (a fresh Jacobian at every iterate; reference).

    ``predictor``: order of the Newton starting guess when the state carries the step
    history (an :class:`ImplicitState`): 1 repeats the last step's increments and μ, 2 and 3
    extrapolate the last two or three (linear, quadratic), off by O(Δt³) and O(Δt⁴) in the
    increments instead of O(Δt²). The converged step is the same to ``tol``; the chord
    iteration needs fewer iterations (the fluttering hose: 9.1 → 7.1 per step).

    ``ensemble_axis``: set by :func:`~flexitube.dynamics.ensemble.simulate_ensemble` (the
    vmapped axis of an ensemble): the members then refresh their Jacobians together,
    whenever one of them needs it, so that the refresh stays a branch and is not computed
    at every iteration for all of them.

    ``differentiable=True`` makes the step differentiable in reverse mode (``jax.grad`` of
    a run's output with respect to the system's values or the initial state): the Newton
    solve is wrapped in ``jax.lax.custom_root``, whose derivative is the implicit-function
    theorem (one banded solve with the Jacobian, or its transpose, per step), and the
    step's outputs are evaluated once more at the solution. The states are the same.
    """

    dt: float
    tol: float = 1e-12
    max_iter: int = 25
    jacobian: str = "reuse"
    refresh_rate: float = 0.5
    refresh_cost: float = 15.0
    predictor: int = 3
    ensemble_axis: str | None = None
    differentiable: bool = False
    order = 2

    def __post_init__(self):
        if isinstance(self.dt, int | float) and not self.dt > 0:
            raise ParameterError("dt", "must be > 0 s", self.dt)
        if self.jacobian not in _JACOBIAN:
            raise ParameterError("jacobian", f"must be one of {list(_JACOBIAN)}",
                                 self.jacobian)
        if not 0.0 < float(self.refresh_rate) < 1.0:
            raise ParameterError("refresh_rate", "must be in (0, 1)", self.refresh_rate)
        if self.predictor not in (1, 2, 3):
            raise ParameterError("predictor", "must be 1, 2 or 3", self.predictor)
        if not float(self.refresh_cost) >= 1.0:
            raise ParameterError("refresh_cost", "must be >= 1 (chord iterations)",
                                 self.refresh_cost)

    def _problem(self, sys: TubeSystem, state: State):
        """The step's Newton problem: (F, X0, layout, X -> (cfg1, mu))."""
        dt = self.dt
        lay = make_layout(sys)
        if lay.mu_floor is not None:
            # round-off level of μ in this step's solve (flexitube.dynamics.newton.MU_NOISE)
            noise = (jnp.finfo(jnp.result_type(state.mu)).eps * sys.tube.fluid_density
                     * (jnp.max(jnp.asarray(sys.ds)) / dt) ** 2)
            lay = dataclasses.replace(lay, mu_noise=noise)
        cfg0, p0, t0 = state.config, state.momentum, state.t
        fixed = jnp.asarray(lay.fixed)
        presc = jnp.zeros((lay.n_cells, lay.cell))
        if sys.has_fluid and sys.open_flow:
            dchi0 = sys.inflow_factor * sys.inflow.volume_increment(
                t0, dt, sys.tube.area_law.A0)
            presc = presc.at[inlet_slot(sys)].set(dchi0)
        z = dd.zeros_like_tangent(cfg0)
        if sys.has_fluid:
            _, Gvjp = jax.vjp(lambda e: dd.constraint(sys, dd.retract(cfg0, e)), z)
        else:
            Gvjp = None

        def cfg_of(X):
            # fixed slots take their prescribed values: rows then never depend on them
            dr, xi, dchi, mu = from_cells(lay, sys, jnp.where(fixed, presc, X))
            cfg1 = Config(cfg0.r + dr, quat_mul(cfg0.q, quat_exp(xi)), cfg0.chi + dchi,
                          cfg0.vref)
            return cfg1, mu

        def F_full(X):
            """Residual rows and, as by-products, p_{k+1} and the raw inlet row."""
            cfg1, mu = cfg_of(X)
            D1, D2 = jax.grad(
                lambda e0, e1: discrete_lagrangian(sys, dd.retract(cfg0, e0),
                                                   dd.retract(cfg1, e1), dt),
                argnums=(0, 1))(z, z)
            A, p1 = p0 + D1, D2
            work = {}
            if sys.nonconservative:
                Fm, Fp, work = _midpoint_forces(sys, cfg0, cfg1, t0, dt)
                A, p1 = A + Fm, p1 + Fp
            if sys.has_fluid:
                A = A + Gvjp(mu)[0].scale(dt)
                B = dd.constraint(sys, cfg1)
            else:
                B = jnp.zeros(sys.n_elements)
            R = to_cells(lay, sys, A.r, A.w, A.chi, B)
            return jnp.where(fixed, X - presc, R), (p1, A.chi[0], work)

        inc = state.increment
        X0 = to_cells(lay, sys, inc.r, inc.w, inc.chi, state.mu)
        X0 = jnp.where(fixed, presc, X0)
        return F_full, X0, lay, cfg_of

    def prepare(self, sys: TubeSystem, state: State) -> State:
        """``state`` as an :class:`ImplicitState` with an empty Newton cache (shapes only,
        nothing is computed), so that :meth:`step` can carry the Jacobian across steps
        (``jacobian="reuse"``); other modes return ``state`` unchanged."""
        if self.jacobian != "reuse":
            return state
        if isinstance(state, ImplicitState):
            state = state.without_cache()
        lay = make_layout(sys)
        dtype = jnp.result_type(state.mu)
        cache = empty_cache(lay, sys.cyclic, dtype)
        history = np.zeros((2, lay.n_cells, lay.cell), dtype)
        return ImplicitState(state.t, state.config, state.momentum, state.mu,
                             state.increment, np.asarray(state.fresh), cache, history,
                             np.zeros((), np.int32))

    def step(self, sys: TubeSystem, state: State):
        """One step t → t + dt. Returns (new state, info dict with 'mu' at t, 'iterations',
        'converged', 'error', 'jacobians' (Jacobian evaluations in this step) and
        'inlet_reaction' (generalised force on the inlet label, Pa)). An
        :class:`ImplicitState` in gives an :class:`ImplicitState` out."""
        dt = self.dt
        t0 = state.t
        F_full, X0, lay, cfg_of = self._problem(sys, state)
        cache = state.newton if isinstance(state, ImplicitState) else None
        Xk = X0
        if cache is not None and self.predictor > 1:
            # the unknowns (increments and μ) extrapolated from the last steps: a predictor
            # of order p is off by O(Δt^(p+1)) (the last increment alone: by the change of
            # velocity over a step), which the chord iteration would otherwise remove at
            # its linear rate
            h, n = state.history, state.filled
            order = jnp.clip(n, 1, self.predictor)
            quad = 2.0 * Xk - h[0]
            cubic = 3.0 * Xk - 3.0 * h[0] + h[1]
            Xp = jnp.where(order >= 3, cubic, jnp.where(order == 2, quad, Xk))
            keep = np.array(lay.fixed)
            if sys.cyclic and lay.cell == 8:
                # the mean pressure of a straight ring or periodic tube is undetermined (a
                # null direction of the Newton matrix, docs/theory/discretisation.md §8):
                # extrapolated, its round-off would grow like k² (the predictor's recurrence
                # has a triple root at 1), so μ starts from the last step's value there
                keep[:, 7] = True
            X0 = jnp.where(jnp.asarray(keep), X0, Xp)

        def solve(_, X_start):
            if cache is not None and self.jacobian == "reuse":
                X, it, err, ok, aux, c2, nj = chord_newton(
                    F_full, X_start, lay, sys.cyclic, cache, tol=self.tol,
                    max_iter=self.max_iter, rate=self.refresh_rate,
                    refresh_cost=self.refresh_cost, axis_name=self.ensemble_axis)
            else:
                full = self.jacobian == "iteration"
                X, it, err, ok, aux = newton(F_full, X_start, lay, sys.cyclic, tol=self.tol,
                                             max_iter=self.max_iter, refresh=int(full))
                c2, nj = cache, (it if full else jnp.ones((), jnp.int32))
            return X, (it, err, ok, aux, c2, nj)

        if self.differentiable:
            def banded_solve(matvec, y):
                # the matrix of the linear map from its values at the colour seeds
                return linear_solve(lambda x: matvec(x) - y, lay, sys.cyclic,
                                    jnp.zeros_like(y))

            def tangent_solve(g, y):
                # g: the residual linearised at the root; as a custom linear solve, reverse
                # mode solves with the transposed map (the same banded solver) instead of
                # transposing the solver
                return jax.lax.custom_linear_solve(g, y, banded_solve,
                                                   transpose_solve=banded_solve)

            # custom_root gives its auxiliary outputs tangents of their own dtype: solver
            # statistics (ints, bools) travel as floats and are cast back
            def solve_float(f, X_start):
                X, stats = solve(f, X_start)
                dtypes.append(jax.tree.map(lambda a: a.dtype, stats))
                return X, jax.tree.map(lambda a: a.astype(jnp.float64), stats)

            dtypes = []
            X, stats = jax.lax.custom_root(lambda x: F_full(x)[0], X0, solve_float,
                                           tangent_solve, has_aux=True)
            stats = jax.tree.map(lambda a, d: jax.lax.stop_gradient(a).astype(d), stats,
                                 dtypes[0])
            it, err, ok, _, cache, nj = stats
            p1, a0, work = F_full(X)[1]
        else:
            X, (it, err, ok, (p1, a0, work), cache, nj) = solve(None, X0)
        cfg1, mu = cfg_of(X)
        if sys.has_fluid:
            # from a continuous momentum the step's constraint impulse Δt Gᵀμ₀ stands for
            # half a step's, (Δt/2) Gᵀp(t₀): the same step as from the consistent discrete
            # momentum p₀ − (Δt/2) Gᵀμ(t₀) with μ(t₀) = 2μ₀ (docs/theory/discretisation.md §5)
            mu = jnp.where(state.fresh, 2.0 * mu, mu)
        dr, xi, dchi, _ = from_cells(lay, sys, X)
        stepped = jnp.zeros((), bool)
        if cache is not None:
            hist = jnp.stack([Xk, state.history[0]])
            new = ImplicitState(t0 + dt, cfg1, p1, mu, Tangent(dr, xi, dchi), stepped, cache,
                                hist, jnp.minimum(state.filled + 1, 3))
        else:
            new = State(t0 + dt, cfg1, p1, mu, Tangent(dr, xi, dchi), stepped)
        # generalised reaction force on the prescribed inlet label (its DEL residual / Δt)
        reaction = -a0 / dt if (sys.has_fluid and sys.open_flow) else jnp.zeros(())
        info = {"mu": mu, "iterations": it, "converged": ok, "error": err,
                "jacobians": nj, "inlet_reaction": reaction}
        if sys.nonconservative:
            info["work"] = work  # at the accepted iterate, like p_{k+1}
        return new, info
