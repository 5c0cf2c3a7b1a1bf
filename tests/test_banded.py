"""The compressed-colouring Jacobian and the block cyclic reduction against dense algebra.

A nonlinear map whose row block k depends on blocks k−1, k, k+1 (cyclically or not) is
differentiated densely (``jax.jacfwd``) and by :func:`banded.jacobian_blocks`; the blocks
must be the dense Jacobian's to round-off, and :func:`banded.solve` must solve the dense
system. The chain lengths cover every remainder of the colouring (k mod 3) and odd and even
lengths at several levels of the halving in the cyclic reduction.
"""

import jax
import numpy as np
import pytest

from flexitube._jax import jnp
from flexitube.dynamics import banded


def _coupled(W, cyclic):
    """f_k = tanh(W0 x_{k-1}) + sin(W1 x_k) x_k + (W2 x_{k+1})², neighbours 0 past open ends."""
    def f(X):
        n = X.shape[0]
        if cyclic:
            left, right = jnp.roll(X, 1, axis=0), jnp.roll(X, -1, axis=0)
        else:
            z = jnp.zeros_like(X[:1])
            left = jnp.concatenate([z, X[:-1]]) if n > 1 else z
            right = jnp.concatenate([X[1:], z]) if n > 1 else z
        return (jnp.tanh(left @ W[0].T) + jnp.sin(X @ W[1].T) * X + (right @ W[2].T) ** 2)
    return f


def _dense(lo, d, up, cyclic):
    n, B, _ = d.shape
    A = np.zeros((n * B, n * B))
    for k in range(n):
        A[k * B:(k + 1) * B, k * B:(k + 1) * B] += d[k]
        for off, blk in ((-1, lo[k]), (1, up[k])):
            j = k + off
            if cyclic:
                j %= n
            elif not 0 <= j < n:
                continue
            A[k * B:(k + 1) * B, j * B:(j + 1) * B] += blk
    return A


@pytest.mark.parametrize("cyclic", [False, True])
def test_colour_jacobian_and_solve_match_dense(cyclic):
    rng = np.random.default_rng(3)
    B = 3
    for n in ((3, 4, 5, 7) if cyclic else (1, 2, 4, 5, 6, 10)):
        W = jnp.asarray(rng.normal(size=(3, B, B)))
        X = jnp.asarray(rng.normal(size=(n, B)))
        f = _coupled(W, cyclic)
        lo, d, up = (np.asarray(a) for a in banded.jacobian_blocks(f, X, cyclic))
        J = np.asarray(jax.jacfwd(lambda x, f=f, n=n: f(x.reshape(n, B)).ravel())(X.ravel()))
        A = _dense(lo, d, up, cyclic)
        # forward-mode products are exact up to round-off of O(1) entries
        assert np.abs(A - J).max() <= 1e-13 * max(1.0, np.abs(J).max()), n
        # a diagonally dominant system of the same pattern: no pivoting needed
        d2 = d + 4.0 * B * np.eye(B)
        A2 = _dense(lo, d2, up, cyclic)
        b = rng.normal(size=(n, B))
        x = np.asarray(banded.solve(banded.factor(jnp.asarray(lo), jnp.asarray(d2),
                                                  jnp.asarray(up), cyclic), jnp.asarray(b)))
        assert np.allclose(A2 @ x.ravel(), b.ravel(), rtol=0, atol=1e-12), n


def test_open_chain_uses_three_colours():
    # any chain length: blocks k-1, k, k+1 always differ mod 3 when the ends do not meet
    for n in (4, 5, 41):
        cls = banded.colour_classes(n, cyclic=False)
        assert cls.max() == 2
        assert all(len({cls[k - 1], cls[k], cls[k + 1]}) == 3 for k in range(1, n - 1))
    cyc = banded.colour_classes(41, cyclic=True)
    assert all(len({cyc[k - 1], cyc[k], cyc[(k + 1) % 41]}) == 3 for k in range(41))
