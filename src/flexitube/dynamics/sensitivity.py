"""Differentiable steady states and eigenvalues: derivatives of linear-stability outputs with
respect to physical parameters (``jax.grad``, ``jax.jvp``).

:func:`equilibrium` and :mod:`flexitube.dynamics.linearise` solve in NumPy/SciPy (fast, no
compilation beyond the residual). Their differentiable counterparts here trace the same
model:

* :func:`steady_state` -- the static equations of
  :func:`flexitube.dynamics.derivatives.equations` solved by full Newton in JAX inside
  ``jax.lax.custom_root``: its derivative is the implicit-function theorem, one banded
  solve with the Jacobian (or its transpose, in reverse mode);
* :func:`least_stable_eigenvalue` -- the eigenvalue λ with the largest real part of the
  constrained problem (λ²M + λC + K)v = Gᵀν, Gv = 0 about that state, computed in NumPy
  (``jax.pure_callback``) with the derivative of a simple eigenvalue,

      dλ = −yᴴ dA x / (yᴴ A'(λ) x),   A(λ) = [[λ²M + λC + K, −Gᵀ], [G, 0]],

  x = (v, ν) and y = (w, η) its right and left null vectors; dM, dC, dK, dG are the
  derivatives of the banded Jacobian (and of the steady state it is taken at).

So ``jax.grad(lambda U: least_stable_eigenvalue(sys(U))[0])`` is dRe λ/dU, the derivative of
the growth rate with respect to the flow speed (tests/test_dynamics_gradients.py).
"""

from __future__ import annotations

import jax
import numpy as np
import scipy.linalg as sla

from flexitube._jax import jnp
from flexitube.dynamics import derivatives as dv
from flexitube.dynamics import discrete as dd
from flexitube.dynamics.discrete import Config
from flexitube.dynamics.layout import from_cells, make_layout, to_cells
from flexitube.dynamics.newton import linear_solve, newton
from flexitube.dynamics.state import consistent_config, reference_config
from flexitube.dynamics.system import TubeSystem
from flexitube.model.rotations import quat_exp, quat_mul


def steady_state(sys: TubeSystem, *, tol: float = 1e-11, max_iter: int = 30):
    """(configuration, multipliers μ (Pa), node flux Φ₀ (m³/s)) of the steady state of
    ``sys`` reached by full Newton from the reference shape, differentiable with respect to
    the system's values. No load continuation: for strongly loaded tubes use
    :func:`flexitube.dynamics.equilibrium.equilibrium` (not differentiable)."""
    lay = make_layout(sys, gauge=True)
    c = lay.cell
    ref = reference_config(sys)
    cfg0 = consistent_config(sys, ref.r, ref.q)
    flux = dd.inflow_flux(sys, jnp.zeros(()))
    fixed = jnp.asarray(lay.fixed)

    def F(X):
        Xv = jnp.where(fixed, 0.0, X)
        rows = dv.equations(sys, cfg0, flux, 0.0, jnp.concatenate([Xv, jnp.zeros_like(X)],
                                                                  axis=1))[:, :c]
        return jnp.where(fixed, X, rows)

    mu0 = jnp.full(sys.n_elements, -sys.outlet_pressure if sys.open_flow else 0.0)
    X0 = to_cells(lay, sys, jnp.zeros((sys.n_nodes, 3)), jnp.zeros((sys.n_elements, 3)),
                  jnp.zeros(sys.n_nodes), mu0) if c == 8 else jnp.zeros((lay.n_cells, c))
    X0 = jnp.where(fixed, 0.0, X0)

    def solve(f, x0):
        X, *_ = newton(lambda x: (F(x), None), x0, lay, sys.cyclic, tol=tol,
                       max_iter=max_iter, refresh=1)
        return X

    def banded_solve(matvec, y):
        return linear_solve(lambda x: matvec(x) - y, lay, sys.cyclic, jnp.zeros_like(y))

    def tangent_solve(g, y):
        return jax.lax.custom_linear_solve(g, y, banded_solve, transpose_solve=banded_solve)

    X = jax.lax.custom_root(F, X0, solve, tangent_solve)
    dr, th, dchi, mu = from_cells(lay, sys, jnp.where(fixed, 0.0, X))
    cfg = Config(cfg0.r + dr, quat_mul(cfg0.q, quat_exp(th)), cfg0.chi + dchi, cfg0.vref)
    return cfg, mu, flux


def linear_matrices(sys: TubeSystem, cfg: Config, mu, flux):
    """Dense (M, C, K, G) of :func:`flexitube.dynamics.linearise.linear_system` as JAX
    arrays (differentiable), over the same coordinates but for the null rotations of an open
    tube without clamped end: here the statics' gauge fixes the twist of element 0 (no
    constraint rows), which removes them too but makes the torsion that of a rod fixed in
    twist at one end; about a straight tube the other blocks are the same."""
    from flexitube.dynamics.linearise import _coordinates

    _, blocks = dv.residual_and_jacobian(sys, cfg, mu, flux, 0.0)
    lo, d, up = blocks
    n_blocks, B, _ = d.shape
    rows, cols, n = dv._pattern(n_blocks, B, bool(sys.cyclic))
    vals = jnp.concatenate([lo.ravel(), d.ravel(), up.ravel()])
    keep = (cols >= 0) & (cols < n)
    H = jnp.zeros((n, n)).at[rows[keep] % n, cols[keep] % n].add(vals[keep])
    y, yd, m, _ = _coordinates(sys, twist_gauge=True)
    K = -H[np.ix_(y, y)]
    M = H[np.ix_(yd, yd)]
    C = H[np.ix_(yd, y)] - H[np.ix_(y, yd)]
    G = H[np.ix_(m, y)]
    return M, C, K, G


def _null_vector(A):
    """Unit vector of the smallest singular value of the square matrix A."""
    _, _, Vh = sla.svd(A)
    return Vh[-1].conj()


def _eigen_data(M, C, K, G, max_frequency):
    """λ (largest real part), right (v, ν) and left (w, η) null vectors of A(λ) (NumPy)."""
    M, C, K, G = (np.asarray(a, dtype=float) for a in (M, C, K, G))
    Z = sla.null_space(G) if G.shape[0] else np.eye(M.shape[0])
    Mr, Cr, Kr = (Z.T @ A @ Z for A in (M, C, K))
    n = Mr.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Kr, -Cr]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), Mr]])
    lam = sla.eigvals(A, B)
    ok = np.isfinite(lam)
    if max_frequency is not None:
        ok &= np.abs(lam) <= max_frequency
    lam = lam[ok]
    lam = lam[int(np.argmax(lam.real))]
    P = lam**2 * M + lam * C + K
    Pr = Z.T @ P @ Z
    v = Z @ _null_vector(Pr)
    w = Z @ _null_vector(Pr.T).conj()  # wᴴ P Z = 0 with w̄ in the null space of G
    if G.shape[0]:
        nu = np.linalg.lstsq(G.T, P @ v, rcond=None)[0]  # P v = Gᵀν
        eta = np.linalg.lstsq(G.T, -(P.T @ w.conj()), rcond=None)[0].conj()  # wᴴP + ηᴴG = 0
    else:
        nu = eta = np.zeros(0, complex)
    return (np.asarray(lam, complex), v.astype(complex), nu.astype(complex),
            w.astype(complex), eta.astype(complex))


def _callback(M, C, K, G, max_frequency):
    n, m = M.shape[0], G.shape[0]
    shapes = tuple(jax.ShapeDtypeStruct(sh, jnp.complex128)
                   for sh in ((), (n,), (m,), (n,), (m,)))
    return jax.pure_callback(lambda *a: _eigen_data(*a, max_frequency), shapes, M, C, K, G)


def _make_eigenvalue(max_frequency):
    @jax.custom_jvp
    def eigenvalue(M, C, K, G):
        lam = _callback(M, C, K, G, max_frequency)[0]
        return jnp.real(lam), jnp.imag(lam)

    @eigenvalue.defjvp
    def _jvp(primals, tangents):
        M, C, K, G = primals
        dM, dC, dK, dG = tangents
        lam, v, nu, w, eta = _callback(M, C, K, G, max_frequency)
        dP_v = (lam**2 * dM + lam * dC + dK) @ v
        num = jnp.vdot(w, dP_v) - jnp.vdot(w, dG.T @ nu) + jnp.vdot(eta, dG @ v)
        den = jnp.vdot(w, (2 * lam * M + C) @ v)
        dlam = -num / den
        return (jnp.real(lam), jnp.imag(lam)), (jnp.real(dlam), jnp.imag(dlam))

    return eigenvalue


def least_stable_eigenvalue(sys: TubeSystem, *, max_frequency: float | None = None):
    """(Re λ, Im λ) (1/s, rad/s) of the eigenvalue with the largest real part (the growth
    rate and the angular frequency of the least stable mode) of ``sys`` linearised about its
    steady state (:func:`steady_state`), differentiable with respect to every value of the
    system (module docstring). Eigenvalues with |λ| > ``max_frequency`` (rad/s) are left
    out. Dense in the number of coordinates: for small discretisations."""
    cfg, mu, flux = steady_state(sys)
    return _make_eigenvalue(max_frequency)(*linear_matrices(sys, cfg, mu, flux))
