"""Chebyshev collocation on [0, 1]: nodes, differentiation matrices, quadrature, interpolation.

Tolerances: polynomials of degree ≤ n are differentiated exactly, so errors are round-off,
which grows like n^(2k) ε for the k-th derivative (bounded here with the measured constants);
for e^{aξ} the error decays geometrically with n (spectral accuracy).
"""

import math

import numpy as np
import pytest

from flexitube.stability import chebyshev


def test_nodes_ascending_symmetric():
    x = chebyshev.nodes(10)
    assert x[0] == 0.0 and x[-1] == 1.0
    assert np.all(np.diff(x) > 0)
    np.testing.assert_allclose(x + x[::-1], 1.0, atol=1e-15)


@pytest.mark.parametrize("n", [6, 12, 24])
def test_polynomials_exact(n):
    x = chebyshev.nodes(n)
    D = chebyshev.diff_matrices(n, 4)
    p = np.polynomial.Polynomial(np.arange(1, n + 2) / (n + 1))  # degree n
    for k in range(4):
        exact = p.deriv(k + 1)(x)
        scale = np.max(np.abs(exact)) + 1.0
        # round-off bound ~ n^(2(k+1)) ε
        assert np.max(np.abs(D[k] @ p(x) - exact)) <= 50 * n ** (2 * (k + 1)) * 2.2e-16 * scale


@pytest.mark.parametrize(
    "n,tol", [(16, [1e-12, 1e-11, 1e-9, 1e-7]), (24, [1e-12, 1e-10, 1e-8, 1e-6])]
)
def test_exponential_spectral(n, tol):
    a = 2.0
    x = chebyshev.nodes(n)
    f = np.exp(a * x)
    for k, D in enumerate(chebyshev.diff_matrices(n, 4)):
        err = np.max(np.abs(D @ f - a ** (k + 1) * f)) / (a ** (k + 1) * math.e**a)
        assert err < tol[k]


def test_geometric_convergence():
    # error of the second derivative of sin(5ξ) decays geometrically until round-off
    errs = []
    for n in (8, 12, 16, 20):
        x = chebyshev.nodes(n)
        D2 = chebyshev.diff_matrices(n, 2)[1]
        errs.append(np.max(np.abs(D2 @ np.sin(5 * x) + 25 * np.sin(5 * x))))
    assert errs[0] > 1e2 * errs[1] > 1e4 * errs[2]
    assert errs[3] < 1e-9


def test_constants_annihilated_and_cache_readonly():
    D = chebyshev.diff_matrices(20, 4)
    for A in D:
        assert np.max(np.abs(A @ np.ones(21))) < 1e-6 * np.max(np.abs(A))
        assert not A.flags.writeable


def test_clenshaw_curtis():
    for n in (8, 9):
        w = chebyshev.clenshaw_curtis_weights(n)
        x = chebyshev.nodes(n)
        for k in range(n + 1):
            assert abs(w @ x**k - 1.0 / (k + 1)) < 1e-14
    w = chebyshev.clenshaw_curtis_weights(24)
    assert abs(w @ np.exp(chebyshev.nodes(24)) - (math.e - 1)) < 1e-14


def test_interpolate():
    n = 24
    xj = chebyshev.nodes(n)
    xi = np.linspace(0, 1, 33)
    vals = np.stack([np.cos(3 * xj), np.exp(xj) * 1j], axis=1)
    out = chebyshev.interpolate(vals, xi)
    np.testing.assert_allclose(out[:, 0], np.cos(3 * xi), atol=1e-13)
    np.testing.assert_allclose(out[:, 1], 1j * np.exp(xi), atol=1e-13)
    # at the nodes it returns the values exactly
    np.testing.assert_array_equal(chebyshev.interpolate(np.cos(xj), xj), np.cos(xj))


def test_bad_arguments():
    with pytest.raises(ValueError):
        chebyshev.nodes(0)
    with pytest.raises(ValueError):
        chebyshev.diff_matrices(4, 0)
