"""Newton iterations on the cell layout with a banded Jacobian (O(N) per iteration).

The Jacobian is obtained by compressed forward-mode autodiff
(:func:`flexitube.dynamics.banded.jacobian_blocks`), its rows are equilibrated, and it is
factorised by block cyclic reduction (:func:`flexitube.dynamics.banded.factor`).

* :func:`newton` -- simplified Newton (Jacobian at the starting guess, ``refresh=0``) or full
  Newton (``refresh=1``, statics);
* :func:`chord_newton` -- chord (modified) Newton whose factorised Jacobian is *kept across
  solves* in a :class:`NewtonCache` (the implicit integrator carries it from step to step) and
  refreshed at the current iterate only when the observed contraction factor
  θ_k = |δX_k|/|δX_{k−1}| exceeds ``rate`` (slow convergence or divergence), or when the cache
  is empty. The converged solution is the same as with a fresh Jacobian: only the iteration
  matrix differs, the residual and the stopping test (|δX| ≤ tol in the scaled norm of
  :class:`~flexitube.dynamics.layout.Layout`) do not. With θ ≤ ``rate`` the distance of the
  accepted iterate to the exact root is at most |δX|/(1 − θ) ≤ tol/(1 − rate).
"""

from __future__ import annotations

import dataclasses
import functools
from functools import partial

import jax
import numpy as np
from jax import lax

from flexitube._jax import jnp
from flexitube.dynamics import banded
from flexitube.dynamics.layout import Layout, blocks, unblocks


def _factor(F, X, lay: Layout, cyclic: bool, with_value: bool = False,
            affine: bool = False):
    """Row-equilibrated factorised Jacobian of F at X: (factor, srow), and with
    ``with_value`` also F(X) = (residual, aux) from the same linearisation. ``affine``: F is
    affine in X (:func:`flexitube.dynamics.banded.jacobian_blocks`)."""
    def fb(Xb):
        R, aux = F(unblocks(lay, Xb))
        return blocks(lay, R), aux

    (lo, d, up), Rb, aux = banded.jacobian_blocks(fb, blocks(lay, X), cyclic, has_aux=True,
                                                  affine=affine)
    rmax = jnp.maximum(jnp.max(jnp.abs(jnp.concatenate([lo, d, up], axis=2)), axis=2), 1e-300)
    srow = 1.0 / rmax  # (n_blocks, B)
    fac = banded.factor(lo * srow[..., None], d * srow[..., None], up * srow[..., None], cyclic)
    if with_value:
        return fac, srow, unblocks(lay, Rb), aux
    return fac, srow


def _solve(lay, fac, srow, R):
    return unblocks(lay, banded.solve(fac, blocks(lay, R) * srow))


# Relative convergence test of the pressure multipliers: max|δμ| ≤ MU_RTOL (max|μ| + floor).
# The scaled-update test on positions, rotations and labels alone let the chord iteration
# stop with μ still off by O(1e-3) relative when the primal unknowns converge first (an
# accelerating plug flow in a nearly rigid pipe: its labels are fixed by the linear
# constraints alone), and μ enters the pressure, the inlet reaction and the energy budget.
MU_RTOL = 1e-9
# ... unless the multipliers' update has stopped shrinking (θ_μ ≥ MU_STAGNATION) at their
# round-off floor: the saddle-point solve (block elimination without pivoting across blocks)
# has a round-off floor in μ that can lie above MU_RTOL (seen: 1e-8 relative on the flowing
# garden hose, where the chord iteration then refreshed its Jacobian at every step to chase
# noise). The floor is accepted below MU_RTOL_FLOOR relative, or, in a time step, below
# MU_NOISE times the round-off level of the label rows, Layout.mu_noise = ε ρ (Δs/Δt)²
# (the rows balance the fluid's inertia, of order ρ Δs²/Δt per unit label; μ enters them
# times Δt). That level grows like L²/Δt² while the relative test's floor EI/(A0 L²)
# shrinks: a 6 m hose at Δt = 1e-4 s stagnates at |δμ| ≈ 5e-5 Pa, which is 1e-5 relative to
# the floor, and without this bound its first step never converged. μ does not feed back
# into the state within a step, so either bound is far below any physical use of the
# pressure and still far below the O(1e-3) error the relative test guards against.
MU_RTOL_FLOOR = 1e-6
MU_NOISE = 1e4
MU_STAGNATION = 0.5


def _update_size(lay, dX, X):
    """(max_j |δX_j| / scale_j over the primal slots, max|δμ| / (max|μ| + floor), and the
    value of the latter at which μ is at its round-off floor); the second and third are 0
    without a multiplier test (no fluid, cyclic tubes). NumPy in, NumPy out."""
    xp = np if isinstance(dX, np.ndarray) else jnp
    e = xp.max(xp.abs(dX) * (1.0 / np.asarray(lay.scale) if xp is np
                             else jnp.asarray(1.0 / lay.scale)))
    if lay.mu_floor is None:
        return e, xp.zeros_like(e), xp.zeros_like(e)
    free = ~lay.fixed[:, 7]
    mu = xp.where(free, X[:, 7], 0.0)
    dmu = xp.where(free, dX[:, 7], 0.0)
    floor = float(lay.mu_floor) if xp is np else lay.mu_floor
    level = xp.max(xp.abs(mu)) + floor
    m = xp.max(xp.abs(dmu)) / level
    noise = MU_RTOL_FLOOR
    if lay.mu_noise is not None:
        noise = xp.maximum(noise, MU_NOISE * lay.mu_noise / level)
    return e, m, noise


def _err_of(lay, dX, X, tol, m_prev):
    """Sizes of the update ``dX`` at iterate ``X``: (error, primal part, multipliers' part,
    whether the multipliers are at their round-off floor).

    The primal part is max |δX_j| / scale_j; the multipliers' part m = max|δμ| / (max|μ| +
    floor) (pass it back as ``m_prev`` at the next iteration). The error is the primal part,
    and with fluid at least m / MU_RTOL × tol, so that ``error ≤ tol`` means both tests;
    when m has stagnated (≥ MU_STAGNATION × ``m_prev``) below its round-off floor
    (MU_RTOL_FLOOR, or MU_NOISE × ``lay.mu_noise`` in Pa) only the primal test applies.
    Non-finite → inf."""
    xp = np if isinstance(dX, np.ndarray) else jnp
    ep, m, noise = _update_size(lay, dX, X)
    e = ep
    floor = xp.zeros((), bool)
    if lay.mu_floor is not None:
        floor = (m <= noise) & (m >= MU_STAGNATION * m_prev)
        e = xp.maximum(e, xp.where(floor, 0.0, m / MU_RTOL * tol))
    finite = xp.isfinite(e) & xp.isfinite(m)
    return xp.where(finite, e, xp.inf), xp.where(finite, ep, xp.inf), m, m <= noise


def newton(F, X0, lay: Layout, cyclic: bool, *, tol: float, max_iter: int, refresh: int = 0):
    """Solve F(X)[0] = 0 from X0; ``F`` returns (residual, aux).

    Returns (X, iterations, last scaled update, converged, aux(X)). The accepted X is the last
    iterate at which F was evaluated, so ``aux`` is consistent with it; it is accepted when the
    Newton update it implies is below ``tol`` (max_j |δX_j| / scale_j over finite scales, and
    the multipliers to :data:`MU_RTOL` relative, see :func:`_err_of`).
    ``refresh`` = 0: simplified Newton with the Jacobian at X0; ``refresh`` = 1: full Newton.
    Each loop body holds one copy of F (and of the Jacobian when refreshing) to keep XLA
    compile times short.
    """
    aux_shape = jax.eval_shape(lambda X: F(X)[1], X0)
    aux0 = jax.tree.map(lambda a: jnp.zeros(a.shape, a.dtype), aux_shape)
    if not refresh:
        fac0, s0 = _factor(F, X0, lay, cyclic)

    def cond(c):
        return (c[2] > tol) & (c[1] < max_iter)

    def body(c):
        X, it, _, _, _, m_prev = c
        if refresh:  # residual and Jacobian from one linearisation (one copy of F)
            fac, s, R, aux = _factor(F, X, lay, cyclic, with_value=True)
        else:
            R, aux = F(X)
            fac, s = fac0, s0
        dX = _solve(lay, fac, s, R)
        e, _, m, _ = _err_of(lay, dX, X, tol, m_prev)
        return X - dX, it + 1, e, aux, X, m

    init = (X0, 0, jnp.inf, aux0, X0, jnp.asarray(jnp.inf, X0.dtype))
    _, it, err, aux, X, _ = lax.while_loop(cond, body, init)
    return X, it, err, err <= tol, aux


@partial(jax.tree_util.register_dataclass,
         data_fields=["factor", "srow", "valid", "jacobians"], meta_fields=[])
@dataclasses.dataclass(frozen=True)
class NewtonCache:
    """A factorised, row-equilibrated Newton matrix kept between solves.

    ``factor``/``srow`` from the last refresh; ``valid`` False until the first refresh;
    ``jacobians`` counts the Jacobian evaluations so far (statistics)."""

    factor: object
    srow: jax.Array
    valid: jax.Array
    jacobians: jax.Array


@functools.lru_cache(maxsize=128)
def _factor_shapes(n_blocks: int, block: int, cyclic: bool, dtype):
    """Shapes of :func:`banded.factor` for ``n_blocks`` blocks of size ``block`` (traces
    only the cyclic reduction on abstract arrays; cached per size)."""
    blk = jax.ShapeDtypeStruct((n_blocks, block, block), dtype)
    return jax.eval_shape(lambda lo, d, up: banded.factor(lo, d, up, cyclic), blk, blk, blk)


def empty_cache(lay: Layout, cyclic: bool, dtype=jnp.float64) -> NewtonCache:
    """A cache of the right shapes for the Newton problems of layout ``lay`` (nothing is
    evaluated: shapes only, NumPy zeros, no dispatch).

    The shapes depend only on the layout (n_blocks, block size), the topology and the dtype
    — the residual is not traced: tracing the Jacobian of the residual (second-order
    autodiff) just for its shapes cost ≈ 1–4 s of Python per
    :func:`~flexitube.dynamics.simulate.simulate` call."""
    shapes = _factor_shapes(lay.n_blocks, lay.block, bool(cyclic), jnp.dtype(dtype))
    fac = jax.tree.map(lambda a: np.zeros(a.shape, a.dtype), shapes)
    srow = np.zeros((lay.n_blocks, lay.block), dtype)
    return NewtonCache(fac, srow, np.zeros((), bool), np.zeros((), np.int32))


def chord_newton(F, X0, lay: Layout, cyclic: bool, cache: NewtonCache, *, tol: float,
                 max_iter: int, rate: float, refresh_cost: float,
                 axis_name: str | None = None):
    """Chord Newton for F(X)[0] = 0 from X0 with the Newton matrix of ``cache``.

    Iteration k solves J_c δX_k = F(X_k) with the cached factorisation J_c and sets
    X_{k+1} = X_k − δX_k. The Jacobian is re-evaluated at the current iterate X_k (and δX_k
    recomputed with it, from the same residual) when the cache is empty, or when the next
    update is not expected to converge (θ_k |δX_k| > tol, θ_k = |δX_k|/|δX_{k−1}|, measured
    on the primal unknowns: the multipliers lag them by one iteration) and either
    θ_k > ``rate`` (the stale matrix has become a poor approximation) or the chord iteration
    would still need more than ``refresh_cost`` iterations, log(tol/|δX_k|)/log θ_k, at that
    rate — a refresh (the colour jvps and the factorisation) costs about as much as
    ``refresh_cost`` chord iterations (≈ 13 at N = 100, B = 6, benchmarks/README.md; the
    defaults are :class:`~flexitube.dynamics.implicit.ImplicitMidpoint`'s).
    A slow but steady contraction (θ ≈ 0.2 from far away, as on rings) is then refreshed
    instead of taking 12–15 iterations. Once the primal unknowns have converged the matrix is
    refreshed only if the multipliers' update still lies above its round-off floor and shrinks
    by less than ``rate`` per iteration. After a refresh the contraction is quadratic again
    (full Newton in the worst case).

    ``axis_name``: the name of a ``vmap`` axis (an ensemble of systems): the refresh is then
    decided for all members at once (any member stale), so that it stays a branch under
    ``vmap`` instead of a select that evaluates the Jacobian at every iteration.

    Returns (X, iterations, last scaled update, converged, aux(X), new cache, Jacobian
    evaluations in this solve); X and aux as in :func:`newton`.
    """
    aux_shape = jax.eval_shape(lambda X: F(X)[1], X0)
    aux0 = jax.tree.map(lambda a: jnp.zeros(a.shape, a.dtype), aux_shape)

    def cond(c):
        return (c[2] > tol) & (c[1] < max_iter)

    def body(c):
        X, it, e_last, ep_prev, _, _, fac, srow, nj, m_prev, done_prev = c
        R, aux = F(X)
        dX = _solve(lay, fac, srow, R)
        e, ep, m, quiet = _err_of(lay, dX, X, tol, m_prev)
        theta = ep / jnp.maximum(ep_prev, 1e-300)
        # chord iterations still needed at this rate (θ < 1; inf when not contracting)
        remaining = jnp.log(tol / jnp.maximum(ep, 1e-300)) / jnp.log(
            jnp.clip(theta, 1e-300, 1.0 - 1e-12))
        slow = (it > 0) & (theta * ep > tol) & ((theta > rate) | (remaining > refresh_cost))
        done = (it > 0) & (theta * ep <= tol)  # the next primal update is below tol
        # μ lags the primal unknowns by one iteration: judge its rate only after that
        slow_mu = done & done_prev & ~quiet & (m > rate * m_prev)
        stale = ((it == 0) & (nj == 0) & ~cache.valid) | (e == jnp.inf) | slow | slow_mu
        if axis_name is not None:
            # members that have converged (still iterated by the batched loop, their updates
            # discarded) do not vote
            active = (e_last > tol) & (it < max_iter)
            stale = lax.psum((stale & active).astype(jnp.int32), axis_name) > 0

        def refresh(_):
            fac2, s2 = _factor(F, X, lay, cyclic)
            dX2 = _solve(lay, fac2, s2, R)
            e2, ep2, m2, _ = _err_of(lay, dX2, X, tol, m_prev)
            return fac2, s2, dX2, e2, ep2, nj + 1, m2

        def keep(_):
            return fac, srow, dX, e, ep, nj, m

        fac, srow, dX, e, ep, nj, m = lax.cond(stale, refresh, keep, None)
        return X - dX, it + 1, e, ep, aux, X, fac, srow, nj, m, done & ~stale

    inf = jnp.asarray(jnp.inf, X0.dtype)
    init = (X0, 0, inf, inf, aux0, X0, cache.factor, cache.srow, jnp.zeros((), jnp.int32), inf,
            jnp.zeros((), bool))
    _, it, err, _, aux, X, fac, srow, nj, _, _ = lax.while_loop(cond, body, init)
    ok = err <= tol
    # a failed solve may leave a useless matrix behind: the next solve starts afresh
    new = NewtonCache(fac, srow, (cache.valid | (nj > 0)) & ok, cache.jacobians + nj)
    return X, it, err, ok, aux, new, nj


def linear_factor(F, lay: Layout, cyclic: bool, X0):
    """Factorised (row-equilibrated) matrix of an affine F (its Jacobian at X0), for
    :func:`linear_solve` when the same matrix serves several right-hand sides. On open
    tubes the matrix comes from F at the colour seeds (no derivative of F is traced); on
    cyclic ones from its forward-mode derivative: there the velocity problem of a straight
    periodic tube is singular in one multiplier direction (its mean pressure is
    undetermined), and differences of F at the seeds, with their O(ε |F|) round-off, spoil
    the exact zeros that keep the block elimination finite."""
    return _factor(lambda X: (F(X), None), X0, lay, cyclic, affine=not cyclic)


def linear_solve(F, lay: Layout, cyclic: bool, X0, factor=None):
    """Solve an affine F(X) = 0 exactly (one Newton step from X0); F returns the residual.
    ``factor`` = :func:`linear_factor` of the same matrix, if already known."""
    fac, s = linear_factor(F, lay, cyclic, X0) if factor is None else factor
    return X0 - _solve(lay, fac, s, F(X0))
