"""Block-tridiagonal (optionally cyclic) linear algebra and Jacobians by compressed colouring.

The Newton systems of the discrete tube couple each "cell" (node + following element) only to
cells at most ``b`` away. Grouping ``b`` consecutive cells into a super-block makes the
Jacobian block-tridiagonal (block-cyclic for rings and periodic tubes). It is obtained from
``3·B`` (at most ``5·B``) Jacobian–vector products (forward-mode autodiff of the residual) by
the classical Curtis–Powell–Reid compression, and factorised by block Gaussian elimination
(block Thomas) in a ``lax.scan``: O(N) work and memory per step. Cyclic systems use the
Sherman–Morrison–Woodbury formula for the two corner blocks.
"""

from __future__ import annotations

import numpy as np
from jax import lax
from jax.scipy.linalg import lu_factor, lu_solve

from flexitube._jax import jax, jnp


def colour_classes(n_blocks: int) -> np.ndarray:
    """Class of each super-block so that block k−1, k, k+1 (mod n, when cyclic) differ."""
    m = 3 * (n_blocks // 3)
    cls = np.arange(n_blocks) % 3
    cls[m:] = 3 + np.arange(n_blocks - m)
    return cls


def jacobian_blocks(fun, X, cyclic: bool):
    """Blocks (lower, diag, upper) of the Jacobian of ``fun`` at ``X`` (shape (n, B)).

    ``fun`` maps (n, B) → (n, B) and row block k may depend only on blocks k−1, k, k+1
    (cyclically if ``cyclic``). Returns arrays of shape (n, B, B): ``lower[k] = ∂f_k/∂X_{k−1}``,
    ``diag[k] = ∂f_k/∂X_k``, ``upper[k] = ∂f_k/∂X_{k+1}`` (zero beyond the ends if not cyclic).
    """
    n, B = X.shape
    cls = colour_classes(n)
    ncls = int(cls.max()) + 1
    colour = cls[:, None] * B + np.arange(B)[None, :]  # (n, B)
    seeds = (colour[None, :, :] == np.arange(ncls * B)[:, None, None]).astype(float)
    seeds = jnp.asarray(seeds)

    def jvp1(s):
        return jax.jvp(fun, (X,), (s,))[1]

    Y = jax.vmap(jvp1)(seeds)  # (ncol, n, B)
    k = np.arange(n)

    def gather(kcol):
        idx = cls[kcol % n][:, None] * B + np.arange(B)[None, :]  # (n, B) column colours
        blk = Y[idx, k[:, None], :]  # (n, Bj, Bi)
        return jnp.swapaxes(blk, 1, 2)

    diag = gather(k)
    lower = gather(k - 1)
    upper = gather(k + 1)
    if not cyclic:
        lower = lower.at[0].set(0.0)
        upper = upper.at[-1].set(0.0)
    return lower, diag, upper


def _thomas_factor(lower, diag, upper):
    def body(carry, blk):
        lu_prev, up_prev = carry
        lo, d, up = blk
        # W = lo @ D'^{-1}_{k-1};  D'_k = d − W @ up_{k−1}
        Wt = lu_solve(lu_prev, lo.T, trans=1)  # (D'^{-T} lo^T) = W^T
        dk = d - Wt.T @ up_prev
        luk = lu_factor(dk)
        return (luk, up), (luk, Wt.T)

    lu0 = lu_factor(diag[0])
    B = diag.shape[1]
    (_, _), (lus, Ws) = lax.scan(body, (lu0, upper[0]), (lower[1:], diag[1:], upper[1:]))
    lu_all = (
        jnp.concatenate([lu0[0][None], lus[0]]),
        jnp.concatenate([lu0[1][None], lus[1]]),
    )
    Ws = jnp.concatenate([jnp.zeros((1, B, B)), Ws])
    return lu_all, Ws, upper


def _thomas_solve(fac, b):
    (lu, piv), Ws, upper = fac

    def fwd(y_prev, blk):
        W, bk = blk
        yk = bk - W @ y_prev
        return yk, yk

    y0 = b[0]
    _, ys = lax.scan(fwd, y0, (Ws[1:], b[1:]))
    y = jnp.concatenate([y0[None], ys])

    def bwd(x_next, blk):
        lu_k, piv_k, up_k, yk = blk
        xk = lu_solve((lu_k, piv_k), yk - up_k @ x_next)
        return xk, xk

    xn = lu_solve((lu[-1], piv[-1]), y[-1])
    _, xs = lax.scan(bwd, xn, (lu[:-1], piv[:-1], upper[:-1], y[:-1]), reverse=True)
    return jnp.concatenate([xs, xn[None]])


def factor(lower, diag, upper, cyclic: bool):
    """Factorisation of a block-tridiagonal (or block-cyclic) matrix for :func:`solve`."""
    n, B, _ = diag.shape
    up_cut = upper.at[-1].set(0.0) if cyclic else upper
    fac = _thomas_factor(lower, diag, up_cut)
    if not cyclic:
        return (fac, None)
    # A = T + U V^T with U = [E_0, E_{n-1}], V^T = [[0..0, lower_0], [upper_{n-1}, 0..0]]
    Ucols = jnp.zeros((2 * B, n, B))
    Ucols = Ucols.at[:B, 0, :].set(jnp.eye(B)).at[B:, -1, :].set(jnp.eye(B))
    TinvU = jax.vmap(lambda c: _thomas_solve(fac, c))(Ucols)  # (2B, n, B)

    def VT(x):  # (n, B) -> (2B,)
        return jnp.concatenate([lower[0] @ x[-1], upper[-1] @ x[0]])

    cap = jnp.eye(2 * B) + jax.vmap(VT)(TinvU).T
    return (fac, (TinvU, lu_factor(cap), lower[0], upper[-1]))


def solve(fact, b):
    """Solve A x = b with a factorisation from :func:`factor`; ``b`` has shape (n, B)."""
    fac, wood = fact
    y = _thomas_solve(fac, b)
    if wood is None:
        return y
    TinvU, cap_lu, lo0, upn = wood
    vty = jnp.concatenate([lo0 @ y[-1], upn @ y[0]])
    z = lu_solve(cap_lu, vty)
    return y - jnp.tensordot(z, TinvU, axes=(0, 0))
