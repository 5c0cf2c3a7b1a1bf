"""Galerkin discretisation of the classical model in beam eigenfunctions (second method).

An independent check of the Chebyshev collocation (:mod:`.classical`), the classical method of
Païdoussis (1998, §3.3.4): η(ξ, τ) = Σ_j a_j(τ) Φ_j(ξ) with the orthonormal eigenfunctions Φ_j of
the beam with the same boundary conditions (Φ_j'''' = λ_j⁴ Φ_j, ∫₀¹ Φ_i Φ_j dξ = δ_ij), projected
on Φ_i:

    ä + (α Λ⁴ + 2 β^{1/2} u B + σ I) ȧ + (Λ⁴ + (u² − Γ + Π) C − γ D + γ B + k I) a = 0,

B_ij = ∫Φ_iΦ_j', C_ij = ∫Φ_iΦ_j'', D_ij = ∫(1−ξ)Φ_iΦ_j'' (Gauss–Legendre quadrature).  Each Φ_j
satisfies the boundary conditions of the pipe with Γ = Π = μ_e = k_e = 0 (free end η'' = η''' = 0),
so only those cases are covered.  Convergence is algebraic in the number of modes (the Coriolis
matrix B couples all modes), so this is a validation tool, not the production solver.

Supported: "clamped-free" (Φ from 1 + cos λ cosh λ = 0, evaluated in an overflow-free form) and
"pinned-pinned" (Φ_j = √2 sin jπξ).  Dimensionless throughout.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq

from flexitube.errors import ParameterError
from flexitube.stability.classical import ClassicalPipe

__all__ = ["beam_modes", "galerkin_omega"]


def _cantilever_lambdas(count: int) -> np.ndarray:
    # 1 + cos λ cosh λ = 0  ⇔  cos λ + sech λ = 0 (bounded form); root j near (j − ½)π.
    f = lambda x: math.cos(x) + 1.0 / math.cosh(x)  # noqa: E731
    out = []
    for j in range(1, count + 1):
        c = (j - 0.5) * math.pi
        out.append(brentq(f, c - 0.5 * math.pi + 1e-9, c + 0.5 * math.pi - 1e-9, xtol=1e-15))
    return np.array(out)


def beam_modes(bc: str, count: int, xi: np.ndarray, max_order: int = 2):
    """Beam eigenvalues λ_j and derivatives Φ_j^(k)(ξ), k = 0 … max_order (dimensionless).

    Returns ``(lam, phis)`` with ``phis[k][j]`` the k-th derivative of mode j at ``xi``.
    Clamped–free modes use Φ = A e^{x} + B e^{−x} − cos x + σ sin x (x = λξ) with A e^{x} written
    as A e^{λ} e^{x−λ}, so no exponential overflows and no cancellation occurs for large λ.
    """
    xi = np.asarray(xi, dtype=float)
    if bc == "pinned-pinned":
        lam = math.pi * np.arange(1, count + 1)
        x = lam[:, None] * xi[None, :]
        phis = [math.sqrt(2) * lam[:, None] ** k * np.sin(x + k * math.pi / 2)
                for k in range(max_order + 1)]
        return lam, phis
    if bc != "clamped-free":
        raise ParameterError("bc", "galerkin supports clamped-free, pinned-pinned", bc)
    lam = _cantilever_lambdas(count)
    phis = [np.empty((count, xi.size)) for _ in range(max_order + 1)]
    for j, L in enumerate(lam):
        em = math.exp(-L)
        # σ = (sinh λ − sin λ)/(cosh λ + cos λ), divided through by e^λ/2
        sig = (1 - em * em - 2 * em * math.sin(L)) / (1 + em * em + 2 * em * math.cos(L))
        a_big = (em + math.cos(L) + math.sin(L)) / (1 + em * em + 2 * math.cos(L) * em)  # A e^λ
        b = (1 + sig) / 2
        x = L * xi
        for k in range(max_order + 1):
            phis[k][j] = L**k * (
                a_big * np.exp(x - L) + (-1) ** k * b * np.exp(-x)
                - np.cos(x + k * math.pi / 2) + sig * np.sin(x + k * math.pi / 2)
            )
    return lam, phis


@lru_cache(maxsize=16)
def _projections(bc: str, modes: int, quad: int):
    """λ_j and the u-independent Galerkin matrices B, C, D, G (module doc), cached."""
    x, w = np.polynomial.legendre.leggauss(quad)
    xi = (x + 1) / 2
    w = w / 2
    lam, (p0, p1, p2) = beam_modes(bc, modes, xi)
    B = (p0 * w) @ p1.T
    C = (p0 * w) @ p2.T
    D = (p0 * w * (1 - xi)) @ p2.T
    G = (p0 * w) @ p0.T  # ≈ I; used to make the mass exactly consistent with the quadrature
    return lam, B, C, D, G


def galerkin_omega(pipe: ClassicalPipe, u: float, modes: int = 20, quad: int = 400):
    """Eigenfrequencies ω (η ∝ e^{iωτ}, dimensionless) by the Galerkin method of the module doc.

    Only pipes with Γ = Π = μ_e = k_e = 0 and bc "clamped-free" or "pinned-pinned".  Returns all
    2·``modes`` eigenvalues sorted by Re ω (the upper ones are poorly converged).
    """
    if pipe.tension != pipe.pressure or pipe.end_mass or pipe.end_spring:
        raise ParameterError("pipe", "galerkin: Γ = Π, μ_e = k_e = 0 only", pipe)
    lam, B, C, D, G = _projections(pipe.bc, int(modes), int(quad))
    L4 = np.diag(lam**4)
    s = math.sqrt(pipe.beta)
    Cd = pipe.alpha * L4 + 2 * s * u * B + pipe.sigma * G
    Kd = L4 + (u * u - pipe.tension + pipe.pressure) * C - pipe.gamma * D + pipe.gamma * B \
        + pipe.foundation * G
    Ginv = np.linalg.inv(G)
    m = modes
    A = np.zeros((2 * m, 2 * m))
    A[:m, m:] = np.eye(m)
    A[m:, :m] = -Ginv @ Kd
    A[m:, m:] = -Ginv @ Cd
    omega = -1j * sla.eigvals(A)
    return omega[np.lexsort((omega.imag, omega.real))]
