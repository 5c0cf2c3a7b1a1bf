"""Quadratic eigenvalue problems  (λ² M + λ C + K) φ = 0  from a collocation with replaced rows.

Generic linear algebra for the finite-length stability models (docs/theory/classical.md §3.3):

* rows ``bc_rows`` of (M, C, K) are boundary conditions (row replacement); the other rows are
  collocation equations whose M-block is the identity (collocation of η̈);
* the boundary unknowns are eliminated exactly with the boundary rows that do not involve λ,
  φ = P y (:func:`boundary_reduction`; a row with an end mass stays an equation for the end
  displacement, with mass μ_e), which removes the infinite eigenvalues a singular companion
  pencil would carry; the reduced problem (with M_r = M[rows] P regular)
  λ² y + λ C_r y + K_r y = 0, C_r = M_r⁻¹ C[rows] P, K_r = M_r⁻¹ K[rows] P, is linearised as
  the standard eigenproblem of the first companion matrix (:func:`companion_eig`)

      A = [[0, I], [−K_r, −C_r]],   eigenvalues λ,  eigenvectors (y, λ y);

* otherwise (a λ-dependent boundary row without mass: Kelvin–Voigt shear with an end load or
  spring) the full companion pencil (A, B) = ([[0, I], [−K, −C]], [[I, 0], [0, M]]) is solved
  by QZ and the infinite eigenvalues (B singular) are dropped (:func:`pencil_eig`);
* when C ≡ 0 the problem is one in μ = −λ² (half the size), solved as a real eigenproblem, so
  a real ω comes out exactly real: needed to see that an undamped, non-gyroscopic system
  (Beck's column, β = 0) is neutrally stable rather than stable/unstable at round-off.

All quantities are dimensionless; nothing here knows the physics.
"""

from __future__ import annotations

import threading
from contextlib import contextmanager, nullcontext

import numpy as np
import scipy.linalg as sla

__all__ = ["boundary_reduction", "companion_eig", "pencil_eig", "single_threaded_blas"]

_lock = threading.Lock()
_depth = 0
_controller = None


@contextmanager
def single_threaded_blas():
    """Run the enclosed eigenvalue solves with one BLAS thread (re-entrant, process-wide).

    The companion matrices here are small (≲ 200): OpenBLAS's threads gain nothing on them
    and, on a loaded 2-core machine, spin-wait for each other — measured 595 ms instead of
    8 ms for one 114 × 114 eigenproblem.  Uses threadpoolctl when installed (a no-op
    otherwise); only the outermost of nested uses changes the setting.
    """
    global _depth, _controller
    with _lock:
        outer = _depth == 0
        _depth += 1
    ctx = nullcontext()
    if outer:
        try:
            if _controller is None:
                from threadpoolctl import ThreadpoolController

                _controller = ThreadpoolController()
            ctx = _controller.limit(limits=1, user_api="blas")
        except Exception:  # threadpoolctl missing or no BLAS found: leave BLAS as it is
            ctx = nullcontext()
    try:
        with ctx:
            yield
    finally:
        with _lock:
            _depth -= 1


def boundary_reduction(M: np.ndarray, C: np.ndarray, K: np.ndarray, bc_rows):
    """Eliminate the boundary unknowns of row-replaced (M, C, K): φ = P y.

    Boundary rows without λ ("static": zero M and C rows) are solved for as many unknowns at
    the boundary nodes ``bc_rows``; a boundary row with a mass term ("dynamic", e.g. an end
    mass, M-row −μ_e e_N) keeps the node of its largest M entry as an unknown and stays an
    equation.  Returns ``(P, rows)``: φ = P y for every φ satisfying the static rows, and the
    equation rows (collocation rows + dynamic rows) such that M[rows] @ P is square and
    regular; or None when that is impossible (a λ-dependent row without mass, or a singular
    boundary block) -- then use :func:`pencil_eig`.
    """
    n = K.shape[0]
    b = [int(r) for r in bc_rows]
    dyn = [r for r in b if np.any(M[r] != 0) or np.any(C[r] != 0)]
    stat = [r for r in b if r not in dyn]
    own = []
    for r in dyn:
        if not np.any(M[r] != 0):
            return None
        own.append(int(np.argmax(np.abs(M[r]))))
    elim = [node for node in b if node not in own]
    if len(elim) != len(stat) or len(set(own)) != len(own):
        return None
    keep = np.setdiff1d(np.arange(n), elim)
    rows = np.sort(np.concatenate([np.setdiff1d(np.arange(n), b), dyn]).astype(int))
    if stat:
        Kbb = K[np.ix_(stat, elim)]
        if np.linalg.cond(Kbb) > 1e13:
            return None
        E = -np.linalg.solve(Kbb, K[np.ix_(stat, keep)])
    else:
        E = np.zeros((0, len(keep)))
    P = np.zeros((n, len(keep)), dtype=E.dtype)
    P[elim] = E
    P[keep, np.arange(len(keep))] = 1.0
    if np.linalg.cond(M[rows] @ P) > 1e13:
        return None
    return P, rows


def companion_eig(Kr: np.ndarray, Cr: np.ndarray | None, vectors: bool = False):
    """Eigenvalues λ (and φ_i columns) of λ² φ + λ C_r φ + K_r φ = 0 (identity mass).

    ``Cr=None`` means C ≡ 0: solved in μ = −λ² with λ = ±√(−μ), a real positive μ giving an
    exactly imaginary λ (exactly real ω).
    """
    m = Kr.shape[0]
    if Cr is None:
        if vectors:
            mu, v = sla.eig(Kr, check_finite=False)
        else:
            mu, v = sla.eigvals(Kr, check_finite=False), None
        root = np.sqrt(-mu.astype(complex))
        real = mu.imag == 0
        root = np.where(real & (mu.real > 0), 1j * np.sqrt(np.abs(mu.real)), root)
        root = np.where(real & (mu.real <= 0), np.sqrt(np.abs(mu.real)) + 0j, root)
        lam = np.concatenate([root, -root])
        return lam, (None if v is None else np.concatenate([v, v], axis=1))
    A = np.zeros((2 * m, 2 * m), dtype=np.result_type(Kr, Cr))
    A[:m, m:] = np.eye(m)
    A[m:, :m] = -Kr
    A[m:, m:] = -Cr
    if vectors:
        lam, v = sla.eig(A, check_finite=False, overwrite_a=True)
        return lam, v[:m]
    return sla.eigvals(A, check_finite=False, overwrite_a=True), None


def pencil_eig(M: np.ndarray, C: np.ndarray, K: np.ndarray, vectors: bool = False):
    """Finite eigenvalues λ (and φ columns) of (λ²M + λC + K)φ = 0 by QZ on the companion pencil.

    Eigenvalues with |β| ≤ 1e-13 |α| of the homogeneous pair (α, β) are infinite (singular M from
    boundary rows) and dropped.
    """
    n = M.shape[0]
    dtype = np.result_type(M, C, K)
    A = np.zeros((2 * n, 2 * n), dtype=dtype)
    B = np.zeros((2 * n, 2 * n), dtype=dtype)
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -K
    A[n:, n:] = -C
    B[:n, :n] = np.eye(n)
    B[n:, n:] = M
    if vectors:
        w, v = sla.eig(A, B, homogeneous_eigvals=True, check_finite=False)
    else:
        w, v = sla.eigvals(A, B, homogeneous_eigvals=True, check_finite=False), None
    alpha, beta = w
    finite = np.abs(beta) > 1e-13 * np.abs(alpha)
    lam = alpha[finite] / beta[finite]
    return lam, (None if v is None else v[:n, finite])
