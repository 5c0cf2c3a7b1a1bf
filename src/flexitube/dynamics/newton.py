"""Newton iteration on the cell layout with a banded Jacobian (O(N) per iteration).

The Jacobian is built once per solve at the starting guess by compressed forward-mode
autodiff (:func:`flexitube.dynamics.banded.jacobian_blocks`), rows are equilibrated, and the
block-Thomas factors are reused for every iteration (simplified Newton; for time steps the
starting guess is the previous increment, so the contraction factor is O(Δt) small).
Optionally the Jacobian is refreshed every ``refresh`` iterations (full Newton for statics).
"""

from __future__ import annotations

import jax
from jax import lax

from flexitube._jax import jnp
from flexitube.dynamics import banded
from flexitube.dynamics.layout import Layout, blocks, unblocks


def _factor(F, X, lay: Layout, cyclic: bool):
    fb = lambda Xb: blocks(lay, F(unblocks(lay, Xb))[0])  # noqa: E731
    lo, d, up = banded.jacobian_blocks(fb, blocks(lay, X), cyclic)
    rmax = jnp.maximum(jnp.max(jnp.abs(jnp.concatenate([lo, d, up], axis=2)), axis=2), 1e-300)
    srow = 1.0 / rmax  # (n_blocks, B)
    fac = banded.factor(lo * srow[..., None], d * srow[..., None], up * srow[..., None], cyclic)
    return fac, srow


def newton(F, X0, lay: Layout, cyclic: bool, *, tol: float, max_iter: int, refresh: int = 0):
    """Solve F(X)[0] = 0 from X0; ``F`` returns (residual, aux).

    Returns (X, iterations, last scaled update, converged, aux(X)). The accepted X is the last
    iterate at which F was evaluated, so ``aux`` is consistent with it; it is accepted when the
    Newton update it implies is below ``tol`` (max_j |δX_j| / scale_j over finite scales).
    ``refresh`` = 0: simplified Newton with the Jacobian at X0; ``refresh`` = 1: full Newton.
    Each loop body holds one copy of F (and of the Jacobian when refreshing) to keep XLA
    compile times short.
    """
    inv_scale = jnp.asarray(1.0 / lay.scale)

    def solve(fac, srow, R):
        return unblocks(lay, banded.solve(fac, blocks(lay, R) * srow))

    def err_of(dX):
        e = jnp.max(jnp.abs(dX) * inv_scale)
        return jnp.where(jnp.isfinite(e), e, jnp.inf)

    aux_shape = jax.eval_shape(lambda X: F(X)[1], X0)
    aux0 = jax.tree.map(lambda a: jnp.zeros(a.shape, a.dtype), aux_shape)
    if not refresh:
        fac0, s0 = _factor(F, X0, lay, cyclic)

    def cond(c):
        return (c[2] > tol) & (c[1] < max_iter)

    def body(c):
        X, it, _, _, _ = c
        R, aux = F(X)
        if refresh:
            fac, s = _factor(F, X, lay, cyclic)
        else:
            fac, s = fac0, s0
        dX = solve(fac, s, R)
        return X - dX, it + 1, err_of(dX), aux, X

    _, it, err, aux, X = lax.while_loop(cond, body, (X0, 0, jnp.inf, aux0, X0))
    return X, it, err, err <= tol, aux


def linear_solve(F, lay: Layout, cyclic: bool, X0):
    """Solve an affine F(X) = 0 exactly (one Newton step from X0); F returns the residual."""
    G = lambda X: (F(X), None)  # noqa: E731
    fac, s = _factor(G, X0, lay, cyclic)
    return X0 - unblocks(lay, banded.solve(fac, blocks(lay, F(X0)) * s))
