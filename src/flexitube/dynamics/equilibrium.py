"""Static equilibria (with steady through-flow) by Newton with load/flow continuation.

A steady state has the wall at rest and a uniform node flux Φ = Φ₀ (so every V̇_e = 0); the
discrete Euler–Lagrange equations reduce to (docs/theory/discretisation.md §6)

    ∇_ε L(q ⊕ ε, v₀) + f_nc(q, v₀) + G(q)ᵀ μ = 0,    g(q) = 0,    v₀ = (0, 0, Φ₀),

whose fluid rows are the discrete Bernoulli law p_e + ½ρU_e² = const, with μ = −p_ext at the
outlet. The unknowns use the same banded cell layout as the time stepper.
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np

from flexitube._jax import jnp
from flexitube.dynamics import discrete as dd
from flexitube.dynamics.discrete import Config, Tangent
from flexitube.dynamics.layout import from_cells, make_layout, to_cells
from flexitube.dynamics.newton import newton
from flexitube.dynamics.state import State, initial_state
from flexitube.dynamics.system import TubeSystem
from flexitube.model.rotations import quat_exp, quat_mul


def steady_velocity(sys: TubeSystem, cfg: Config, t=0.0, flux=None) -> Tangent:
    """Wall at rest, uniform node flux Φ₀ (m³/s) = the inflow at ``t`` (or ``flux``)."""
    phi = dd.inflow_flux(sys, jnp.asarray(t, dtype=jnp.float64)) if flux is None else flux
    return Tangent(jnp.zeros_like(cfg.r), jnp.zeros((sys.n_elements, 3)),
                   jnp.full(sys.n_nodes, 1.0) * phi)


def static_residual(sys: TubeSystem, cfg: Config, mu, vel: Tangent, t=0.0) -> Tangent:
    """Rows ∇_ε L + f_nc + Gᵀμ of the steady problem (cotangent layout) at (cfg, μ)."""
    z = dd.zeros_like_tangent(cfg)
    A = dd.grad_config(lambda c: dd.lagrangian(sys, c, vel), cfg)
    if sys.nonconservative:
        rates = dd.strain_rates(sys, cfg, vel)
        A = A + dd.nonconservative_force(sys, cfg, vel, t, rates)
    if sys.has_fluid:
        _, Gvjp = jax.vjp(lambda e: dd.constraint(sys, dd.retract(cfg, e)), z)
        A = A + Gvjp(mu)[0]
    return A


def _solve(sys, cfg_ref, X0, vel_fn, tol, max_iter):
    lay = make_layout(sys, gauge=True)
    fixed = jnp.asarray(lay.fixed)

    def cfg_of(X):
        dr, xi, dchi, mu = from_cells(lay, sys, jnp.where(fixed, 0.0, X))
        return Config(cfg_ref.r + dr, quat_mul(cfg_ref.q, quat_exp(xi)), cfg_ref.chi + dchi,
                      cfg_ref.vref), mu

    def F(X):
        cfg, mu = cfg_of(X)
        vel = vel_fn(cfg)
        A = static_residual(sys, cfg, mu, vel)
        B = dd.constraint(sys, cfg) if sys.has_fluid else jnp.zeros(sys.n_elements)
        R = to_cells(lay, sys, A.r, A.w, A.chi, B)
        return jnp.where(fixed, X, R), None

    X, it, err, ok, _ = newton(F, jnp.where(fixed, 0.0, X0), lay, sys.cyclic, tol=tol,
                               max_iter=max_iter, refresh=1)
    cfg, mu = cfg_of(X)
    return cfg, mu, it, err, ok


@jax.jit
def _solve_jit(sys, cfg_ref, X0, tol):
    return _solve(sys, cfg_ref, X0, lambda c: steady_velocity(sys, c), tol, 40)


@jax.jit
def _steady_momentum(sys, cfg):
    return dd.momentum(sys, cfg, steady_velocity(sys, cfg))


@dataclasses.dataclass
class Equilibrium:
    """A steady state: ``state`` (wall at rest, steady flux), ``pressure`` p = −μ (Pa, per
    element), Newton ``iterations`` per continuation step and ``converged``."""

    state: State
    pressure: np.ndarray
    iterations: list
    converged: bool


def equilibrium(sys: TubeSystem, guess: State | None = None, *, steps: int = 1,
                tol: float = 1e-11, throw: bool = True) -> Equilibrium:
    """Static equilibrium of ``sys`` (gravity, point loads, steady through-flow).

    Continuation: the load factor (gravity and point loads) and the inflow factor are raised
    together from 1/steps to 1 in ``steps`` equal increments, each solved by full Newton with
    the banded Jacobian from the previous solution. ``guess`` (a :class:`State`) seeds the
    first step — e.g. a perturbed shape to land on a buckled branch. Raises ``RuntimeError``
    if Newton fails and ``throw``.
    """
    st = initial_state(sys) if guess is None else guess
    cfg_ref = st.config
    lay = make_layout(sys, gauge=True)
    X = jnp.zeros((lay.n_cells, lay.cell))
    if lay.cell == 8:
        X = to_cells(lay, sys, X[: sys.n_nodes, 0:3], X[: sys.n_elements, 3:6],
                     X[: sys.n_nodes, 6], st.mu)
    its, ok_all = [], True
    cfg = cfg_ref
    mu = st.mu
    for k in range(1, steps + 1):
        lam = k / steps
        s_k = dataclasses.replace(sys, load_factor=lam * sys.load_factor,
                                  inflow_factor=lam * sys.inflow_factor)
        cfg, mu, it, err, ok = _solve_jit(s_k, cfg_ref, X, tol)
        its.append(int(it))
        ok_all &= bool(ok)
        # restart the next step from the solution (new reference = this solution)
        cfg_ref = cfg
        X = jnp.zeros_like(X)
        if lay.cell == 8:
            X = to_cells(lay, sys, X[: sys.n_nodes, 0:3], X[: sys.n_elements, 3:6],
                         X[: sys.n_nodes, 6], mu)
    if throw and not ok_all:
        raise RuntimeError(f"equilibrium: Newton did not converge (iterations {its})")
    p = _steady_momentum(sys, cfg)
    state = State(st.t, cfg, p, mu, dd.zeros_tangent(sys))
    return Equilibrium(state, np.asarray(-mu), its, ok_all)
