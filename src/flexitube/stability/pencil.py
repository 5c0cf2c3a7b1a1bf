"""Polynomial eigenvalue problems (P0 + λP1 + λ²P2) v = 0 with a possibly singular P2.

The geometric model's collocation has algebraic rows -- boundary conditions, the fluid's
volume constraint, the moment balance of a field without rotary inertia -- whose P1 and P2
rows vanish. They are eliminated exactly first (φ_c = E φ_rest on pivot columns chosen by
QR with column pivoting), which removes the infinite eigenvalues they would carry and keeps
QZ well behaved. Unknowns that enter through P0 only (a pressure multiplier) are then
eliminated by an orthogonal row compression. If the reduced P2 is regular the problem
becomes a standard eigenproblem of the companion matrix [[0, I], [−P2⁻¹P0, −P2⁻¹P1]];
otherwise the companion pencil is solved by QZ and infinite eigenvalues are dropped.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from flexitube.stability.quadeig import single_threaded_blas


def _eliminate_algebraic(P0, P1, P2):
    """Reduce by the rows with zero P1 and P2; returns (P0r, P1r, P2r, E) with v = E v_r."""
    n = P0.shape[0]
    alg = ~(np.any(P1 != 0, axis=1) | np.any(P2 != 0, axis=1))
    if not np.any(alg):
        return P0, P1, P2, None
    A = P0[alg]
    _, _, piv = sla.qr(A, mode="economic", pivoting=True)
    r = A.shape[0]
    c, rest = piv[:r], np.sort(piv[r:])
    Ac = A[:, c]
    if np.linalg.cond(Ac) > 1e13:
        return P0, P1, P2, None
    E = np.zeros((n, n - r), dtype=np.result_type(P0, P1, P2))
    E[c] = -np.linalg.solve(Ac, A[:, rest])
    E[rest, np.arange(n - r)] = 1.0
    dyn = ~alg
    return P0[dyn] @ E, P1[dyn] @ E, P2[dyn] @ E, E


def _eliminate_static_unknowns(P0, P1, P2):
    """Remove unknowns z that enter through P0 only (zero P1, P2 columns), e.g. a pressure.

    With P0 = [P0x, P0z] and P0z = Q [R; 0], the rows Q₂ᵀ(P0x + λP1x + λ²P2x) x = 0 do not
    involve z; z follows from the Q₁ rows. Returns (Q0, Q1, Q2, x_index, recover) or None.
    """
    static = ~(np.any(P1 != 0, axis=0) | np.any(P2 != 0, axis=0))
    if not np.any(static) or np.all(static):
        return None
    x, z = np.nonzero(~static)[0], np.nonzero(static)[0]
    Qm, Rm = np.linalg.qr(P0[:, z], mode="complete")
    nz = len(z)
    if np.linalg.cond(Rm[:nz]) > 1e13:
        return None
    Q1, Q2 = Qm[:, :nz], Qm[:, nz:]
    red = [Q2.T @ P[:, x] for P in (P0, P1, P2)]

    def recover(lam, vx):
        rhs = Q1.T @ ((P0[:, x] + lam * P1[:, x] + lam**2 * P2[:, x]) @ vx)
        v = np.zeros(P0.shape[1], dtype=complex)
        v[x] = vx
        v[z] = -np.linalg.solve(Rm[:nz], rhs)
        return v

    return red[0], red[1], red[2], recover


def polyeig(P0, P1, P2, vectors: bool = False, cutoff: float = 1e10):
    """Finite eigenvalues λ (and right eigenvectors as columns) of P0 + λP1 + λ²P2.

    After the exact elimination of algebraic rows (module docstring), an eigenvalue of the
    QZ fallback is kept when |λ| < ``cutoff`` × the pencil's natural scale
    max((‖P0‖/‖P2‖)^{1/2}, ‖P1‖/‖P2‖) -- infinite eigenvalues come out with β ≈ 0.
    One BLAS thread: these problems are small (:func:`.quadeig.single_threaded_blas`).
    """
    with single_threaded_blas():
        return _polyeig(P0, P1, P2, vectors, cutoff)


def _polyeig(P0, P1, P2, vectors, cutoff):
    Q0, Q1, Q2, E = _eliminate_algebraic(np.asarray(P0), np.asarray(P1), np.asarray(P2))
    n_before = Q0.shape[1]
    stat = _eliminate_static_unknowns(Q0, Q1, Q2)
    if stat is not None:
        Q0, Q1, Q2, recover = stat
    n = Q0.shape[0]
    if n == 0:
        return (np.array([], complex), np.zeros((P0.shape[0], 0), complex)) if vectors \
            else np.array([], complex)
    if np.linalg.cond(Q2) < 1e12:
        A = np.zeros((2 * n, 2 * n), dtype=np.result_type(Q0, Q1, Q2))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -np.linalg.solve(Q2, Q0)
        A[n:, n:] = -np.linalg.solve(Q2, Q1)
        if vectors:
            lam, V = sla.eig(A, check_finite=False)
        else:
            lam, V = sla.eigvals(A, check_finite=False), None
    else:
        Z, eye = np.zeros((n, n)), np.eye(n)
        A = np.block([[Z, eye], [-Q0, -Q1]])
        B = np.block([[eye, Z], [Z, Q2]])
        if vectors:
            (alpha, beta), V = sla.eig(A, B, homogeneous_eigvals=True, check_finite=False)
        else:
            alpha, beta = sla.eig(A, B, right=False, homogeneous_eigvals=True,
                                  check_finite=False)
            V = None
        n0, n1, n2 = (np.linalg.norm(P) for P in (Q0, Q1, Q2))
        scale = max(np.sqrt(n0 / n2), n1 / n2) if n2 > 0 else 1.0
        ok = np.abs(beta) * cutoff * max(scale, 1e-300) > np.abs(alpha)
        lam = alpha[ok] / beta[ok]
        V = None if V is None else V[:, ok]
    if not vectors:
        return lam
    V = V[:n]
    if stat is not None:
        cols = [recover(l, V[:, j]) for j, l in enumerate(lam)]
        V = np.stack(cols, axis=1) if cols else np.zeros((n_before, 0), complex)
    return lam, (V if E is None else E @ V)
