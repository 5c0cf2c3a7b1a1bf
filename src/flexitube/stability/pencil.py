"""Polynomial eigenvalue problems (P0 + λP1 + λ²P2) v = 0 with a possibly singular P2.

Used by the geometric model, whose constraint rows and massless fields make P2 singular:
the companion pencil is solved by QZ and the infinite eigenvalues are dropped.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla


def polyeig(P0, P1, P2, vectors: bool = False, cutoff: float = 1e10):
    """Finite eigenvalues λ (and right eigenvectors, columns) of P0 + λP1 + λ²P2.

    Companion pencil A − λB with A = [[0, I], [−P0, −P1]], B = [[I, 0], [0, P2]]; an
    eigenvalue is kept when |λ| < ``cutoff`` × the pencil's natural scale
    max((‖P0‖/‖P2‖)^{1/2}, ‖P1‖/‖P2‖) -- infinite eigenvalues come out with β ≈ 0.
    """
    n = P0.shape[0]
    Z, eye = np.zeros((n, n)), np.eye(n)
    A = np.block([[Z, eye], [-P0, -P1]])
    B = np.block([[eye, Z], [Z, P2]])
    if vectors:
        (alpha, beta), V = sla.eig(A, B, homogeneous_eigvals=True, check_finite=False)
    else:
        alpha, beta = sla.eig(A, B, right=False, homogeneous_eigvals=True, check_finite=False)
    n0, n1, n2 = (np.linalg.norm(P) for P in (P0, P1, P2))
    scale = max(np.sqrt(n0 / n2), n1 / n2) if n2 > 0 else 1.0
    ok = np.abs(beta) * cutoff * max(scale, 1e-300) > np.abs(alpha)
    lam = alpha[ok] / beta[ok]
    if vectors:
        return lam, V[:n, ok]
    return lam
