"""Block-tridiagonal (optionally cyclic) linear algebra and Jacobians by compressed colouring.

The Newton systems of the discrete tube couple each "cell" (node + following element) only to
cells at most ``b`` away. Grouping ``b`` consecutive cells into a super-block makes the
Jacobian block-tridiagonal (block-cyclic for rings and periodic tubes). It is obtained from
``3·B`` (around a cycle at most ``5·B``) Jacobian–vector products (forward-mode autodiff of the
residual) by the classical Curtis–Powell–Reid compression, and factorised by **block cyclic
reduction** (Hockney 1965; Heller 1976): each level eliminates the odd-numbered blocks of the
current system with batched B × B inverses, leaving a block-tridiagonal system on the
even-numbered ones, until one block is left. The work is O(N B³) and the memory O(N B²)
(geometric series of level sizes), like block Thomas, but every level is a handful of *batched*
operations, so the sequential depth is ⌈log₂ n⌉ instead of n: on a CPU this removes the
per-block overhead of a sequential loop that dominated the block-Thomas ``lax.scan`` (≈ 1–5 µs
per block and operation). Cyclic systems use the Sherman–Morrison–Woodbury formula for the two
corner blocks.

No pivoting across blocks is done (as in block Thomas): every diagonal block met during the
reduction must be non-singular. The cell layout (:mod:`flexitube.dynamics.layout`) makes each
diagonal block of the saddle-point Newton matrices non-singular by itself; the reduced blocks
are Schur complements of those (checked against dense solves in the tests).
"""

from __future__ import annotations

import numpy as np
from jax.scipy.linalg import lu_factor, lu_solve

from flexitube._jax import jax, jnp


def colour_classes(n_blocks: int, cyclic: bool = True) -> np.ndarray:
    """Class of each super-block so that blocks k−1, k, k+1 differ (indices mod n when
    ``cyclic``). Three classes k mod 3 do it for an open chain of any length; around a
    cycle whose length is not a multiple of 3 the last blocks get classes of their own."""
    cls = np.arange(n_blocks) % 3
    if cyclic:
        m = 3 * (n_blocks // 3)
        cls[m:] = 3 + np.arange(n_blocks - m)
    return cls


def jacobian_blocks(fun, X, cyclic: bool, *, has_aux: bool = False, affine: bool = False):
    """Blocks (lower, diag, upper) of the Jacobian of ``fun`` at ``X`` (shape (n, B)).

    ``fun`` maps (n, B) → (n, B) and row block k may depend only on blocks k−1, k, k+1
    (cyclically if ``cyclic``). Returns arrays of shape (n, B, B): ``lower[k] = ∂f_k/∂X_{k−1}``,
    ``diag[k] = ∂f_k/∂X_k``, ``upper[k] = ∂f_k/∂X_{k+1}`` (zero beyond the ends if not cyclic).

    One linearisation of ``fun`` (``jax.linearize``) is applied to the 3B colour seeds.
    With ``has_aux`` ``fun`` returns (value, aux) and the result is
    ((lower, diag, upper), value, aux): the residual comes with its Jacobian, so a Newton
    iteration that refreshes the Jacobian holds one copy of the residual, not two.
    ``affine=True`` (``fun`` affine in X, e.g. the momentum map v ↦ M(q)v): the products are
    fun(X + seed) − fun(X), exact for an affine map and without the forward-mode derivative
    of ``fun`` (a smaller program to compile when ``fun`` is itself a gradient).
    """
    n, B = X.shape
    cls = colour_classes(n, cyclic)
    ncls = int(cls.max()) + 1
    colour = cls[:, None] * B + np.arange(B)[None, :]  # (n, B)
    seeds = (colour[None, :, :] == np.arange(ncls * B)[:, None, None]).astype(float)
    seeds = jnp.asarray(seeds)
    if affine:
        value = (lambda Z: fun(Z)[0]) if has_aux else fun
        val, aux = fun(X) if has_aux else (value(X), None)
        Y = jax.vmap(lambda sd: value(X + sd))(seeds) - val[None]
    elif has_aux:
        val, lin, aux = jax.linearize(fun, X, has_aux=True)
        Y = jax.vmap(lin)(seeds)  # (ncol, n, B)
    else:
        _, lin = jax.linearize(fun, X)
        Y = jax.vmap(lin)(seeds)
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
    if has_aux:
        return (lower, diag, upper), val, aux
    return lower, diag, upper


def _mm(a, b):
    return jnp.einsum("kij,kjl->kil", a, b)


def _mv(a, x):
    return jnp.einsum("kij,kj->ki", a, x)


def _shift_down(a):
    """a[j−1] at j (zero at j = 0); same length."""
    return jnp.concatenate([jnp.zeros_like(a[:1]), a[:-1]])


def _fit(a, m):
    """First m entries of a (zero-padded when a is shorter)."""
    if a.shape[0] >= m:
        return a[:m]
    return jnp.concatenate([a, jnp.zeros((m - a.shape[0],) + a.shape[1:], a.dtype)])


def _bcr_factor(lower, diag, upper):
    """Block cyclic reduction of the (non-cyclic) block-tridiagonal matrix."""
    levels = []
    L, D, U = lower, diag, upper
    while D.shape[0] > 1:
        n = D.shape[0]
        ne = (n + 1) // 2
        Lo, Do, Uo = L[1::2], D[1::2], U[1::2]
        Le, De, Ue = L[0::2], D[0::2], U[0::2]
        Dinv = jnp.linalg.inv(Do)  # (no, B, B)
        # even row j couples to odd rows j−1 (left) and j (right)
        DinvL, LoL, UoL = (_fit(_shift_down(_fit(a, ne)), ne) for a in (Dinv, Lo, Uo))
        DinvR, LoR, UoR = (_fit(a, ne) for a in (Dinv, Lo, Uo))
        alpha = _mm(Le, DinvL)
        beta = _mm(Ue, DinvR)
        D = De - _mm(alpha, UoL) - _mm(beta, LoR)
        L = -_mm(alpha, LoL)
        U = -_mm(beta, UoR)
        # back substitution: x_odd = Dinv b_odd − (Dinv Lo) x_even[j] − (Dinv Uo) x_even[j+1]
        levels.append((Dinv, _mm(Dinv, Lo), _mm(Dinv, Uo), alpha, beta))
    return levels, jnp.linalg.inv(D[0])


def _bcr_solve(fac, b):
    levels, Dlast = fac
    stack = []
    for _dinv, _, _, alpha, beta in levels:
        ne = alpha.shape[0]
        bo, be = b[1::2], b[0::2]
        stack.append(bo)
        b = be - _mv(alpha, _fit(_shift_down(_fit(bo, ne)), ne)) - _mv(beta, _fit(bo, ne))
    x = (Dlast @ b[0])[None]
    for (Dinv, DL, DU, alpha, _), bo in zip(reversed(levels), reversed(stack), strict=True):
        no, ne = bo.shape[0], alpha.shape[0]
        xo = _mv(Dinv, bo) - _mv(DL, x[:no]) - _mv(DU, _fit(x[1:], no))
        n = ne + no
        both = jnp.stack([x, _fit(xo, ne)], axis=1).reshape((2 * ne,) + x.shape[1:])
        x = both[:n]
    return x


def factor(lower, diag, upper, cyclic: bool):
    """Factorisation of a block-tridiagonal (or block-cyclic) matrix for :func:`solve`.

    ``lower``, ``diag``, ``upper`` of shape (n, B, B) as returned by :func:`jacobian_blocks`.
    """
    n, B, _ = diag.shape
    if not cyclic:
        return (_bcr_factor(lower, diag, upper), None)
    fac = _bcr_factor(lower.at[0].set(0.0), diag, upper.at[-1].set(0.0))
    # A = T + U V^T with U = [E_0, E_{n-1}], V^T = [[0..0, lower_0], [upper_{n-1}, 0..0]]
    Ucols = jnp.zeros((2 * B, n, B))
    Ucols = Ucols.at[:B, 0, :].set(jnp.eye(B)).at[B:, -1, :].set(jnp.eye(B))
    TinvU = jax.vmap(lambda c: _bcr_solve(fac, c))(Ucols)  # (2B, n, B)

    def VT(x):  # (n, B) -> (2B,)
        return jnp.concatenate([lower[0] @ x[-1], upper[-1] @ x[0]])

    cap = jnp.eye(2 * B) + jax.vmap(VT)(TinvU).T
    return (fac, (TinvU, lu_factor(cap), lower[0], upper[-1]))


def solve(fact, b):
    """Solve A x = b with a factorisation from :func:`factor`; ``b`` has shape (n, B)."""
    fac, wood = fact
    y = _bcr_solve(fac, b)
    if wood is None:
        return y
    TinvU, cap_lu, lo0, upn = wood
    vty = jnp.concatenate([lo0 @ y[-1], upn @ y[0]])
    z = lu_solve(cap_lu, vty)
    return y - jnp.tensordot(z, TinvU, axes=(0, 0))
