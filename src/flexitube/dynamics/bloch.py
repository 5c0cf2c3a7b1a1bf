"""Discrete dispersion (Bloch) analysis of the straight tube as discretised, and the band of
frequencies a grid resolves (docs/theory/discretisation.md §9).

An interior block row of the linearised discrete equations of a straight tube
(:func:`flexitube.dynamics.derivatives.residual_and_jacobian`: lower, diagonal and upper
blocks over super-cells of b cells, period P = bΔs) is the same in every cell, so Bloch waves
ŷ e^{iκ jP} diagonalise it: at super-lattice wavenumber κ the symbol is

    H(κ) = H₋ e^{−iκP} + H₀ + H₊ e^{iκP},

and its (y, μ, ẏ) parts give the constrained quadratic eigenproblem
(λ²M(κ) + λC(κ) + K(κ)) ŷ = G(κ)ᴴ ν̂, G(κ) ŷ = 0 (the rows of the linearisation, module
:mod:`flexitube.dynamics.linearise`). Its eigenvalues λ(κ) are the discrete counterpart of
the dispersion relation ω(k) of the continuum (:func:`flexitube.stability.dispersion.
dispersion`, e^{i(ks − ωt)}: λ = −iω), for every k up to the grid's Nyquist wavenumber
π/Δs (k = κ + 2πj/P, j = 0..b−1).

:func:`resolved_frequency` is the angular frequency of the slowest branch (the bending
wave) at ``ELEMENTS_PER_WAVELENGTH`` elements per wavelength. :func:`stability_band` is the
band in which the linear analyses judge stability: the resolved waves, and every wave well
below the shear cutoff ω_c of the second (Timoshenko) spectrum (:func:`shear_cutoff`), whose
damping sign the grid gets right even where it does not resolve the wave — but nothing
from 0.8 ω_c up, however fine the grid; the modes above the band are reported, not judged
(the small damping rates of the second spectrum's modes of a slender tube are
discretisation errors of either sign on every grid tried).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg as sla

from flexitube.dynamics.layout import make_layout
from flexitube.dynamics.system import TubeSystem

#: A wave is resolved with at least this many elements per wavelength (kΔs ≤ 2π/8).
ELEMENTS_PER_WAVELENGTH = 8


@dataclasses.dataclass(frozen=True)
class Symbol:
    """The Bloch symbol of one interior block row: ``lower``, ``diag``, ``upper`` (B × B,
    the Jacobian blocks of the doubled cells), the period ``P`` = bΔs (m), ``ds`` (m) and the
    slot indices ``y`` (coordinates), ``mu`` (multipliers), ``yd`` (velocities) within a
    super-block."""

    lower: np.ndarray
    diag: np.ndarray
    upper: np.ndarray
    P: float
    ds: float
    y: np.ndarray
    mu: np.ndarray
    yd: np.ndarray

    def matrices(self, kappa: float):
        """(M, C, K, G) at super-lattice wavenumber ``kappa`` (1/m), complex."""
        H = (self.lower * np.exp(-1j * kappa * self.P) + self.diag
             + self.upper * np.exp(1j * kappa * self.P))
        y, yd, mu = self.y, self.yd, self.mu
        K = -H[np.ix_(y, y)]
        M = H[np.ix_(yd, yd)]
        C = H[np.ix_(yd, y)] - H[np.ix_(y, yd)]
        G = H[np.ix_(mu, y)]
        return M, C, K, G

    def eigenvalues(self, kappa: float) -> np.ndarray:
        """Every finite λ (1/s) of the Bloch problem at ``kappa`` (growth rate Re λ,
        angular frequency |Im λ|)."""
        M, C, K, G = self.matrices(kappa)
        Z = sla.null_space(G) if G.shape[0] else np.eye(M.shape[0])
        Mr, Cr, Kr = (Z.conj().T @ A @ Z for A in (M, C, K))
        n = Mr.shape[0]
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Kr, -Cr]])
        B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), Mr]])
        lam = sla.eigvals(A, B, check_finite=False)
        return lam[np.isfinite(lam)]


def symbol(sys: TubeSystem, blocks) -> Symbol:
    """:class:`Symbol` of the middle block row of ``blocks``, the Jacobian blocks of
    :func:`~flexitube.dynamics.derivatives.residual_and_jacobian` of a straight tube (every
    slot of an interior cell is a variable; for a curved state the middle row is only a
    local approximation)."""
    lo, d, up = (np.asarray(a) for a in blocks)
    k = d.shape[0] // 2
    lay = make_layout(sys)
    c, b = lay.cell, lay.b
    cells = np.arange(b)[:, None] * 2 * c
    y = (cells + np.arange(min(c, 7))[None, :]).ravel()
    yd = (cells + c + np.arange(min(c, 7))[None, :]).ravel()
    mu = (cells[:, 0] + 7) if c == 8 else np.zeros(0, int)
    return Symbol(lo[k], d[k], up[k], b * float(sys.ds), float(sys.ds), y, np.asarray(mu), yd)


def dispersion(sym: Symbol, k) -> list[np.ndarray]:
    """The discrete eigenvalues λ (1/s) at each wavenumber ``k`` (1/m, 0 < k ≤ π/Δs): those
    of the super-lattice wavenumber κ = k (mod 2π/P) (with b = 2 cells per super-cell the
    branches of k and k ± π/Δs come together)."""
    return [sym.eigenvalues(float(kk)) for kk in np.atleast_1d(k)]


#: Waves below this fraction of the shear cutoff are judged even where the grid does not
#: resolve them (the spurious modes of the open hose lie at 1.04-1.22 ω_c).
CUTOFF_FRACTION = 0.5

#: Waves above this fraction of the shear cutoff are never judged, however fine the grid:
#: they belong to (or mix with) the second spectrum of the Timoshenko tube, whose damping
#: rates at the open end are tiny (0.03-0.4 1/s for the hose) and whose sign the grids
#: tried here (up to 320 elements per metre) do not decide.
SECOND_SPECTRUM_FRACTION = 0.8


def shear_cutoff(tube) -> float:
    """The cutoff ω_c = min_i (k'GA_i / 𝕀_i)^{1/2} (rad/s), i the two lateral axes, of the
    second spectrum of a Timoshenko tube (the rotary wave at k → 0 of the discrete model,
    whose rotary inertia is the wall's ``rotary_inertia``; ∞ without rotary inertia)."""
    S = np.asarray(tube.shear_stiffness, dtype=float)[1:]
    J = np.asarray(tube.rotary_inertia, dtype=float)[1:]
    with np.errstate(divide="ignore"):
        return float(np.min(np.sqrt(S / J)))


def stability_band(sym: Symbol, tube) -> float:
    """Top (rad/s) of the band in which stability is judged: the larger of
    :func:`resolved_frequency` and ``CUTOFF_FRACTION`` × :func:`shear_cutoff`, but never
    above ``SECOND_SPECTRUM_FRACTION`` × :func:`shear_cutoff` (module docstring;
    docs/theory/discretisation.md §9)."""
    wc = shear_cutoff(tube)
    return min(max(resolved_frequency(sym), CUTOFF_FRACTION * wc),
               SECOND_SPECTRUM_FRACTION * wc)


def resolved_frequency(sym: Symbol, elements: float = ELEMENTS_PER_WAVELENGTH) -> float:
    """Angular frequency (rad/s) of the slowest discrete branch at ``elements`` elements
    per wavelength, k = 2π/(elements·Δs): above it no branch is resolved (module
    docstring). Rigid-body and zero-frequency eigenvalues are not branches here."""
    k = 2.0 * np.pi / (elements * sym.ds)
    w = np.abs(sym.eigenvalues(k).imag)
    w = w[w > 1e-9 * max(float(w.max(initial=0.0)), 1e-300)]
    return float(w.min()) if w.size else np.inf
