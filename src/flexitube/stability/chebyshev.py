"""Chebyshev collocation on the unit interval ξ ∈ [0, 1].

The classical stability model (docs/theory/classical.md §3) is discretised by collocation at
the N + 1 Chebyshev–Gauss–Lobatto points

    ξ_j = (1 − cos(π j / N)) / 2,   j = 0 … N,      ξ_0 = 0 (first end), ξ_N = 1 (second end),

with spectrally accurate differentiation matrices D^(k) (D^(k) f ≈ f^(k) at the nodes) built by
the Welfert / Weideman–Reddy recursion (ACM TOMS 26 (2000) 465, ``chebdif``) and the
"negative-sum trick" for the diagonal, which keeps round-off of the fourth derivative at the
level of N^8 ε instead of the much worse powers of D.  Also: Clenshaw–Curtis weights (∫₀¹ f dξ)
and barycentric interpolation (mode shapes on a fine grid).

Everything here is dimensionless (ξ = x/L) and plain NumPy: the matrices are small, built once
per resolution and cached.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = [
    "clenshaw_curtis_weights",
    "diff_matrices",
    "interpolate",
    "nodes",
]


def nodes(n: int) -> np.ndarray:
    """Chebyshev–Gauss–Lobatto nodes ξ_j = (1 − cos(πj/n))/2 on [0, 1], ascending (n + 1 values).

    ``n`` is the polynomial degree (number of intervals); dimensionless.  The sine form
    ξ_j = sin²(πj/(2n)) is used because it is symmetric to round-off about ξ = 1/2.
    """
    if n < 1:
        raise ValueError(f"n: must be >= 1, got {n}")
    j = np.arange(n + 1)
    return np.sin(np.pi * j / (2 * n)) ** 2


@lru_cache(maxsize=32)
def _diff_matrices_cached(n: int, order: int) -> tuple[np.ndarray, ...]:
    m = n + 1
    k = np.arange(m)
    th = k * np.pi / n
    # x_k = cos(πk/n) on [-1, 1], descending (x_0 = 1).
    t = np.tile(th / 2, (m, 1))
    dx = 2 * np.sin(t + t.T) * np.sin(t - t.T)  # x_i − x_j without cancellation
    n1 = m // 2
    n2 = m - n1
    dx = np.vstack([dx[:n1], -np.flipud(np.fliplr(dx[:n2]))])  # exact antisymmetry
    dx[k, k] = 1.0
    c = np.where(k % 2 == 0, 1.0, -1.0)
    c[0] *= 2.0
    c[-1] *= 2.0
    cmat = np.outer(c, 1.0 / c)
    z = 1.0 / dx
    z[k, k] = 0.0
    d = np.eye(m)
    out = []
    for ell in range(1, order + 1):
        d = ell * z * (cmat * np.tile(np.diag(d), (m, 1)).T - d)
        d[k, k] = -d.sum(axis=1)  # negative-sum trick: D^(ℓ) annihilates constants exactly
        out.append(d.copy())
    # Map x ∈ [-1, 1] (descending) to ξ = (1 − x)/2 ∈ [0, 1] (ascending): d/dξ = −2 d/dx.
    mats = tuple(((-2.0) ** ell) * out[ell - 1] for ell in range(1, order + 1))
    for a in mats:
        a.setflags(write=False)
    return mats


def diff_matrices(n: int, order: int = 4) -> tuple[np.ndarray, ...]:
    """Differentiation matrices (D¹, …, D^order) on the nodes of :func:`nodes` (ξ ∈ [0, 1]).

    ``D[k-1] @ f(ξ_j)`` approximates f^(k)(ξ_j), exactly for polynomials of degree ≤ n
    (up to round-off); the error for smooth f decays geometrically with n.  Units: 1/ξ^k.
    The arrays are cached and read-only; copy before modifying.
    """
    if n < 1:
        raise ValueError(f"n: must be >= 1, got {n}")
    if order < 1:
        raise ValueError(f"order: must be >= 1, got {order}")
    return _diff_matrices_cached(int(n), int(order))


@lru_cache(maxsize=32)
def _cc_weights(n: int) -> np.ndarray:
    theta = np.pi * np.arange(n + 1) / n
    w = np.zeros(n + 1)
    v = np.ones(n - 1)
    if n % 2 == 0:
        w[0] = w[n] = 1.0 / (n**2 - 1)
        for k in range(1, n // 2):
            v -= 2.0 * np.cos(2 * k * theta[1:-1]) / (4 * k**2 - 1)
        v -= np.cos(n * theta[1:-1]) / (n**2 - 1)
    else:
        w[0] = w[n] = 1.0 / n**2
        for k in range(1, (n - 1) // 2 + 1):
            v -= 2.0 * np.cos(2 * k * theta[1:-1]) / (4 * k**2 - 1)
    w[1:-1] = 2.0 * v / n
    w = w / 2.0  # [-1, 1] → [0, 1]
    w.setflags(write=False)
    return w


def clenshaw_curtis_weights(n: int) -> np.ndarray:
    """Clenshaw–Curtis weights w_j with Σ w_j f(ξ_j) ≈ ∫₀¹ f dξ on the nodes of :func:`nodes`.

    Exact for polynomials of degree ≤ n (Trefethen, *Spectral Methods in MATLAB*, ``clencurt``).
    """
    if n < 2:
        raise ValueError(f"n: must be >= 2, got {n}")
    return _cc_weights(int(n))


def interpolate(values: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """Evaluate at points ``xi`` ⊂ [0, 1] the degree-n polynomial through ``values`` at the nodes.

    Barycentric formula of the second kind with the Chebyshev–Lobatto weights (−1)^j δ_j
    (Berrut & Trefethen, SIAM Rev. 46 (2004) 501); stable for any n.  ``values`` may be complex
    and have trailing dimensions (one column per function).
    """
    values = np.asarray(values)
    n = values.shape[0] - 1
    xj = nodes(n)
    w = np.where(np.arange(n + 1) % 2 == 0, 1.0, -1.0)
    w[0] *= 0.5
    w[-1] *= 0.5
    xi = np.atleast_1d(np.asarray(xi, dtype=float))
    diff = xi[:, None] - xj[None, :]
    exact = diff == 0.0
    diff[exact] = 1.0
    c = w[None, :] / diff
    num = c @ values.reshape(n + 1, -1)
    den = c.sum(axis=1)
    out = num / den[:, None]
    rows, cols = np.nonzero(exact)
    out[rows] = values.reshape(n + 1, -1)[cols]
    return out.reshape((xi.shape[0],) + values.shape[1:])
