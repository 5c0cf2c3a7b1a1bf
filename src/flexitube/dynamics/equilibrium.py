"""Static equilibria (with steady through-flow) by Newton with load/flow continuation.

A steady state has the wall at rest and a uniform node flux Φ = Φ₀ (so every V̇_e = 0); the
discrete Euler–Lagrange equations reduce to (docs/theory/discretisation.md §7)

    ∇_ε L(q ⊕ ε, v₀) + f_nc(q, v₀) + G(q)ᵀ μ = 0,    g(q) = 0,    v₀ = (0, 0, Φ₀),

whose fluid rows are the discrete Bernoulli law p_e + ½ρU_e² = const, with μ = −p_ext at the
outlet. Residual and Jacobian come from :func:`flexitube.dynamics.derivatives.
residual_and_jacobian` — the function the linearisation uses too, compiled once per tube
structure — and each Newton update is a sparse LU solve in SciPy (no compilation). A state
that already solves the equations (the straight tube with through-flow, a tube at rest
without loads) is recognised by its first update being below the tolerance.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from flexitube.dynamics import derivatives as dv
from flexitube.dynamics import discrete as dd
from flexitube.dynamics.discrete import Config, Tangent
from flexitube.dynamics.layout import from_cells, make_layout
from flexitube.dynamics.newton import MU_RTOL, _err_of
from flexitube.dynamics.state import State, consistent_config, reference_config
from flexitube.dynamics.system import TubeSystem
from flexitube.model.rotations import quat_exp, quat_mul


@dataclasses.dataclass
class Equilibrium:
    """A steady state: ``state`` (wall at rest, steady flux), ``pressure`` p = −μ (Pa, per
    element), Newton ``iterations`` per continuation step, ``converged``, ``flux`` Φ₀
    (m³/s), the uniform node flux of the state, and ``jacobian``, the Jacobian blocks of
    :func:`~flexitube.dynamics.derivatives.residual_and_jacobian` at the state (what
    :func:`~flexitube.dynamics.linearise.linearise` needs: passed on, not recomputed)."""

    state: State
    pressure: np.ndarray
    iterations: list
    converged: bool
    flux: float = 0.0
    jacobian: tuple | None = dataclasses.field(default=None, repr=False)


def steady_flux(sys: TubeSystem, t: float = 0.0) -> float:
    """Uniform node flux Φ₀ (m³/s) of a steady state of ``sys``: the prescribed inflow at
    ``t`` s (inflow factor included), 0 without through-flow."""
    if not sys.open_flow:
        return 0.0
    return float(dd.inflow_flux(sys, np.float64(t)))


def _numpy_config(cfg: Config) -> Config:
    return Config(*(np.asarray(a, dtype=float) for a in (cfg.r, cfg.q, cfg.chi, cfg.vref)))


def _newton_update(sys: TubeSystem, lay, R, blocks, mu, tol: float, m_prev: float):
    """The Newton update dX (cells) of the steady equations from their residual ``R`` and
    Jacobian ``blocks`` at an iterate with multipliers ``mu``, its size as
    :func:`flexitube.dynamics.newton._err_of` measures it and the multipliers' part; rows
    equilibrated, SciPy sparse LU. ``None`` for a singular Jacobian."""
    import scipy.sparse.linalg as spla

    free = dv.variable_slots(sys) & ~lay.fixed
    idx = dv.slot_index(sys, 0)[free]
    J = dv.assemble(blocks, sys.cyclic)[idx][:, idx]
    r = np.asarray(R).reshape(-1)[idx]
    scale = 1.0 / np.maximum(abs(J).max(axis=1).toarray().ravel(), 1e-300)
    J = J.multiply(scale[:, None]).tocsc()
    try:
        dx = spla.splu(J).solve(scale * r)
    except RuntimeError:  # singular Jacobian
        return None
    dX = np.zeros((lay.n_cells, lay.cell))
    dX[free] = dx
    X = np.zeros_like(dX)
    if lay.cell == 8:
        X[:, 7][free[:, 7]] = mu_cells(lay, sys, mu)[free[:, 7]]
    err, _, m, _ = _err_of(lay, dX, X, tol, m_prev)
    return dX, err, m


def newton_solve(sys: TubeSystem, cfg: Config, mu, flux: float, *, tol: float = 1e-11,
                 max_iter: int = 40, t: float = 0.0, first=None):
    """Full Newton for the steady equations of ``sys`` from (``cfg``, ``mu``) with node flux
    ``flux`` (m³/s). Each iteration evaluates the residual and its banded Jacobian at the
    current iterate (the chart is re-centred there, so the update is a plain increment
    (Δr, θ, Δχ, Δμ), frames Λ exp(θ̂)), equilibrates the rows and solves with SciPy's sparse
    LU. Accepted when the scaled update is below ``tol`` (positions / Δs, rotations in rad,
    labels / A0Δs) and the multipliers' update below ``MU_RTOL`` relative
    (:func:`flexitube.dynamics.newton._err_of`); the final update is applied. ``first``:
    the (residual, Jacobian blocks) at the starting iterate, when already evaluated.

    Returns (cfg, mu, iterations, converged)."""
    lay = make_layout(sys, gauge=True)
    cfg = _numpy_config(cfg)
    mu = np.asarray(mu, dtype=float)
    m_prev = np.inf
    for it in range(1, max_iter + 1):
        if it == 1 and first is not None:
            R, blocks = first
        else:
            R, blocks = dv.residual_and_jacobian(sys, cfg, mu, flux, t)
        upd = _newton_update(sys, lay, R, blocks, mu, tol, m_prev)
        if upd is None:
            return cfg, mu, it, False
        dX, err, m_prev = upd
        cfg, mu = _apply(sys, lay, cfg, mu, dX)
        if not np.all(np.isfinite(cfg.r)):
            return cfg, mu, it, False
        if err <= tol:
            return cfg, mu, it, True
    return cfg, mu, max_iter, False


def _apply(sys: TubeSystem, lay, cfg: Config, mu, dX):
    """The iterate after the Newton update ``dX`` (cells): (cfg, mu)."""
    dr, th, dchi, dmu = from_cells(lay, sys, -dX)
    cfg = Config(cfg.r + dr, quat_mul(cfg.q, quat_exp(th)), cfg.chi + dchi, cfg.vref)
    return cfg, (mu + dmu if sys.has_fluid else mu)


def mu_cells(lay, sys: TubeSystem, mu) -> np.ndarray:
    """The multipliers ``mu`` (N,) in their cell slots (column 7 of the layout), NumPy."""
    out = np.zeros(lay.n_cells)
    nn = sys.n_nodes
    if sys.cyclic:
        out[:nn] = np.roll(mu, 1)
    else:
        out[1:nn] = mu
    return out


# the load increments of the continuation are halved at most this many times in all
# (the smallest increment 2⁻¹⁰ of the requested one) before the equilibrium is given up
MAX_HALVINGS = 10


def equilibrium(sys: TubeSystem, guess: State | None = None, *, steps: int = 1,
                tol: float = 1e-11, throw: bool = True) -> Equilibrium:
    """Static equilibrium of ``sys`` (gravity, point loads, steady through-flow).

    Continuation: the load factor (gravity and point loads) and the inflow factor are raised
    together from 1/steps to 1 in ``steps`` equal increments, each solved by full Newton
    (:func:`newton_solve`) from the previous solution; an increment on which Newton fails
    is halved and retried from the last equilibrium (at most :data:`MAX_HALVINGS` times in
    all), and the increments grow back after each success — unless the starting shape already
    solves the full problem (its first Newton update at full load is below ``tol``: the
    straight tube with through-flow), which is then accepted after that one evaluation
    (``iterations`` = [1]). ``guess`` (a :class:`State`) seeds the
    first step — e.g. a perturbed shape to land on a buckled branch, or the equilibrium at a
    nearby parameter value (a warm start: then ``steps=1``). Raises ``RuntimeError`` if
    Newton fails and ``throw``.
    """
    if guess is None:
        ref = reference_config(sys)
        cfg = consistent_config(sys, ref.r, ref.q)
        mu = np.full(sys.n_elements, -float(sys.outlet_pressure) if sys.open_flow else 0.0)
        t0 = 0.0
    else:
        cfg, mu, t0 = guess.config, np.asarray(guess.mu, dtype=float), float(guess.t)
    flux = steady_flux(sys, t0)
    # a starting shape that already solves the full problem (the straight tube with
    # through-flow, a tube at rest without loads) needs no continuation and no update: one
    # residual and Jacobian tell (its Newton update is below the tolerance), and they are
    # those of the steady state
    cfg = _numpy_config(cfg)
    R, blocks = dv.residual_and_jacobian(sys, cfg, mu, flux, t0)
    upd = _newton_update(sys, make_layout(sys, gauge=True), R, blocks, mu, tol, np.inf)
    if upd is not None and upd[1] <= tol:
        state, blocks = steady_state(sys, cfg, mu, flux, t0, evaluated=(R, blocks))
        return Equilibrium(state, -np.asarray(mu), [1], True, flux, blocks)
    its, ok_all = [], True
    lam, step = 0.0, 1.0 / steps
    halvings = 0
    while lam < 1.0:
        target = min(1.0, lam + step)
        s_k = dataclasses.replace(sys, load_factor=target * sys.load_factor,
                                  inflow_factor=target * sys.inflow_factor)
        # with one step the first iteration's evaluation is the one just made
        first = (R, blocks) if (steps == 1 and lam == 0.0 and target == 1.0) else None
        cfg_k, mu_k, it, ok = newton_solve(s_k, cfg, mu, steady_flux(s_k, t0), tol=tol,
                                           first=first)
        its.append(int(it))
        if ok:
            lam, cfg, mu = target, cfg_k, mu_k
            step = min(2.0 * step, 1.0 / steps)  # back towards the requested increments
            continue
        # a load increment too large for Newton from the last equilibrium (a heavy hanging
        # tube swinging far from its reference shape): halve it and retry from there
        halvings += 1
        step *= 0.5
        if halvings > MAX_HALVINGS:
            ok_all = False
            break
    if throw and not ok_all:
        raise RuntimeError(f"equilibrium: Newton did not converge (iterations {its}, "
                           f"load factor {lam:.3g} reached)")
    state, blocks = steady_state(sys, cfg, mu, flux, t0)
    return Equilibrium(state, -np.asarray(mu), its, ok_all, flux, blocks)


def steady_state(sys: TubeSystem, cfg: Config, mu, flux: float, t: float = 0.0, *,
                 evaluated=None):
    """The :class:`State` at (``cfg``, ``mu``) with the wall at rest and the uniform node flux
    ``flux`` (m³/s), and the Jacobian blocks there: its momenta are the ẏ rows of
    :func:`~flexitube.dynamics.derivatives.residual_and_jacobian` (∂L/∂v at v₀), whose
    (residual, blocks) at this point may be passed as ``evaluated``."""
    import jax.numpy as jnp

    lay = make_layout(sys)
    R, blocks = (dv.residual_and_jacobian(sys, cfg, np.asarray(mu), flux, t)
                 if evaluated is None else evaluated)
    pr, pw, pchi, _ = from_cells(lay, sys, np.asarray(R)[:, lay.cell:])
    nn, N = sys.n_nodes, sys.n_elements
    as_j = lambda a: jnp.asarray(a, dtype=jnp.float64)  # noqa: E731
    cfg_j = Config(as_j(cfg.r), as_j(cfg.q), as_j(cfg.chi), as_j(cfg.vref))
    p = Tangent(as_j(pr), as_j(pw), as_j(pchi if sys.has_fluid else np.zeros(nn)))
    zero = Tangent(jnp.zeros((nn, 3)), jnp.zeros((N, 3)), jnp.zeros(nn))
    state = State(jnp.asarray(t, dtype=jnp.float64), cfg_j, p, as_j(mu), zero,
                  np.asarray(True))
    return state, tuple(np.asarray(b) for b in blocks)


__all__ = ["Equilibrium", "MU_RTOL", "equilibrium", "newton_solve", "steady_flux",
           "steady_state"]
