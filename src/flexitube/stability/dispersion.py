"""Dispersion relations of an infinite straight tube (geometric and classical models).

Perturbations ∝ exp(i(k s − ω t)), k real (1/m); **growth rate = Im ω** (1/s), unstable ⇔
Im ω > 0 (model.md §4.1 convention; note the finite-tube functions use Païdoussis'
exp(iωt) instead). For the geometric model the relation is det P(k, ω) = 0 with P the symbol
of the linear operator obtained by autodiff of the Lagrangian density
(:mod:`flexitube.stability.linearisation`); for each block of coupled fields (two transverse
planes, longitudinal + fluid, torsion) it is solved as a polynomial eigenvalue problem. The
classical Euler–Bernoulli relation (validation.md §6) is given in closed form for comparison.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from flexitube.errors import ParameterError
from flexitube.model.tube import Tube
from flexitube.stability.linearisation import (
    FIELDS,
    BaseState,
    LinearOperator,
    linear_operator,
)
from flexitube.stability.pencil import polyeig as _polyeig

BLOCK_NAMES = {
    (1, 5): "transverse",  # bending in the (E1, E2) plane: r₂ with rotation ϑ₃
    (2, 4): "transverse-2",  # the other plane: r₃ with ϑ₂
    (0, 6, 7): "longitudinal",  # stretch with the fluid (ψ, μ)
    (3,): "torsion",
}


def _block_fields(op: LinearOperator, block: str) -> tuple[int, ...]:
    for fields in op.blocks():
        if BLOCK_NAMES.get(fields) == block:
            return fields
    names = {BLOCK_NAMES.get(f, "+".join(FIELDS[i] for i in f)) for f in op.blocks()}
    raise ParameterError("block", f"must be one of {sorted(names)}", block)


@dataclasses.dataclass(frozen=True)
class Dispersion:
    """Branches ω(k) of one block.

    * ``k`` -- wavenumbers, 1/m, shape (nk,).
    * ``omega`` -- complex frequencies, 1/s, shape (nk, nbranch), sorted at each k by
      Re ω (then Im ω); exp(i(ks − ωt)).
    * ``group_speed`` -- ∂ Re ω/∂k, m/s, from the eigenvector derivative of det P = 0.
    """

    block: str
    k: np.ndarray
    omega: np.ndarray
    group_speed: np.ndarray

    @property
    def growth_rate(self) -> np.ndarray:
        """Im ω, 1/s (positive = growing)."""
        return self.omega.imag

    @property
    def phase_speed(self) -> np.ndarray:
        """Re ω / k, m/s."""
        return self.omega.real / self.k[:, None]

    def max_growth(self) -> np.ndarray:
        """max over branches of Im ω at each k, 1/s."""
        return np.max(self.omega.imag, axis=1)


def _branch_frequencies(op: LinearOperator, fields, k: float):
    """ω (exp(i(ks − ωt)) convention) and dω/dk of the block at wavenumber k."""
    idx = np.ix_(fields, fields)
    P0, P1, P2 = (a[idx] for a in op.symbol(k))
    lam = _polyeig(P0, P1, P2)
    omega = 1j * lam  # e^{λt} = e^{-iωt}
    dP0 = (1j * op.K1 - 2.0 * k * op.K2)[idx]
    dP1 = (1j * op.C1)[idx]
    vg = np.empty(lam.shape, dtype=complex)
    for n, l in enumerate(lam):
        U, s, Vh = np.linalg.svd(P0 + l * P1 + l**2 * P2)
        v, w = Vh[-1].conj(), U[:, -1]
        num = w.conj() @ (dP0 + l * dP1) @ v
        den = w.conj() @ (P1 + 2 * l * P2) @ v
        vg[n] = 1j * (-num / den) if den != 0 else np.nan
    order = np.lexsort((omega.imag.round(12), omega.real.round(10)))
    return omega[order], vg[order]


def dispersion(tube: Tube, base: BaseState, k, block: str = "transverse") -> Dispersion:
    """Dispersion relation ω(k) of the geometric model for one block of fields.

    ``tube`` (SI), ``base`` (flow speed, pressure, tension; SI), ``k`` wavenumbers (1/m, > 0),
    ``block`` one of "transverse", "transverse-2", "longitudinal", "torsion". Implements
    det P(k, ω) = 0 (docs/theory/geometric.md §3; model.md (T1), (L1) as special cases).
    """
    k = np.atleast_1d(np.asarray(k, dtype=float))
    if np.any(k <= 0):
        raise ParameterError("k", "wavenumbers must be > 0 (1/m)", float(np.min(k)))
    op = linear_operator(tube, base)
    fields = _block_fields(op, block)
    res = [_branch_frequencies(op, fields, float(kk)) for kk in k]
    nb = min(len(r[0]) for r in res)
    omega = np.array([r[0][:nb] for r in res])
    vg = np.array([r[1][:nb] for r in res])
    return Dispersion(block=block, k=k, omega=omega, group_speed=vg.real)


def characteristic_speeds(tube: Tube, base: BaseState, block: str = "transverse",
                          eps: float = 1e-7) -> np.ndarray:
    """Limits of ω/k as k → ∞ (m/s): the characteristic speeds of the block.

    Solved from the k-scaled symbol P(1/ε, −ic/ε) ε² as a polynomial eigenproblem in c, which
    is invariant under the row/column scalings of mixed-order (constraint) blocks; the result
    is exact to O(ε). Complex speeds mean Hadamard ill-posedness (all short waves grow).
    """
    op = linear_operator(tube, base)
    fields = _block_fields(op, block)
    idx = np.ix_(fields, fields)
    # ε² P(k, λ) with k = 1/ε, λ = -i c k  =  Q0 + c Q1 + c² Q2
    Q0 = (eps**2 * op.K0 + 1j * eps * op.K1 - op.K2)[idx]
    Q1 = (-1j * eps * op.C0 + op.C1)[idx]
    Q2 = (-op.M0)[idx]
    c = _polyeig(Q0, Q1, Q2.astype(complex))
    bound = 1e6 * (1.0 + max(abs(base.flow_speed), 1.0))
    c = c[np.abs(c) < bound]
    return c[np.lexsort((c.imag.round(12), c.real.round(10)))]


def is_well_posed(tube: Tube, base: BaseState, block: str = "transverse",
                  rtol: float = 1e-6) -> bool:
    """True if all characteristic speeds of the block are real (to ``rtol``)."""
    c = characteristic_speeds(tube, base, block)
    return bool(np.all(np.abs(c.imag) <= rtol * (1.0 + np.abs(c.real))))


def well_posedness_threshold(tube: Tube, base: BaseState, block: str = "transverse",
                             u_max: float | None = None) -> float | None:
    """Smallest flow speed u₀ (m/s of reference length) at which short waves become
    ill-posed (complex characteristic speeds), other base quantities fixed; None if the
    block stays well-posed up to ``u_max`` (default: 10⁴ × the largest characteristic speed
    at u₀ = 0). Model.md §4.5–4.6 give closed forms for special cases.
    """

    def margin(u0):
        c = characteristic_speeds(tube, dataclasses.replace(base, flow_speed=u0), block)
        return np.max(np.abs(c.imag)) - 1e-9 * (1.0 + np.max(np.abs(c.real)))

    if u_max is None:
        c0 = characteristic_speeds(tube, dataclasses.replace(base, flow_speed=0.0), block)
        u_max = 1e4 * max(np.max(np.abs(c0)), 1e-12)
    if margin(0.0) > 0:
        return 0.0
    grid = np.geomspace(1e-6 * u_max, u_max, 200)
    prev = 0.0
    for u0 in grid:
        if margin(u0) > 0:
            return brentq(margin, prev, u0, xtol=1e-13 * u0, rtol=1e-12)
        prev = u0
    return None


@dataclasses.dataclass(frozen=True)
class UnstableBand:
    """An interval of unstable wavenumbers (1/m) and its maximal growth rate (1/s)."""

    k_low: float
    k_high: float
    max_growth: float
    k_max_growth: float


def unstable_bands(tube: Tube, base: BaseState, block: str = "transverse",
                   k_max: float | None = None, n_scan: int = 400) -> list[UnstableBand]:
    """All bands of real k in (0, k_max] with Im ω > 0, edges refined to ~1e-12.

    At a band edge two real branches collide and the growth rate rises like a square root,
    so the edge is found as the root of (growth − τ) with τ = 1e-13 × frequency scale,
    which places it within O(τ²) of the collision. The scan is logarithmic in
    [10⁻⁶ k_max, k_max] (``k_max`` defaults to 10/ℓ, ℓ = (EI/k'GA)^{1/2}); a band unstable at
    the first scan point is reported with k_low = 0 (long-wave band), one unstable at k_max
    with k_high = k_max (short waves grow: see :func:`is_well_posed`).
    """
    op = linear_operator(tube, base)
    fields = _block_fields(op, block)

    def growth(k):
        return float(np.max(_branch_frequencies(op, fields, k)[0].imag))

    def slope(k):
        omega, vg = _branch_frequencies(op, fields, k)
        return float(vg[int(np.argmax(omega.imag))].imag)

    ell = float(np.sqrt(tube.bending_stiffness[2] / tube.shear_stiffness[1]))
    if k_max is None:
        k_max = 10.0 / ell
    ks = np.geomspace(1e-6 * k_max, k_max, n_scan)
    g = np.array([growth(k) for k in ks])
    scale = 1e-13 * max(1.0, float(np.max(np.abs(
        _branch_frequencies(op, fields, float(k_max))[0]))))
    bands = []
    unstable = g > 100 * scale
    i = 0
    while i < len(ks):
        if not unstable[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(ks) and unstable[j + 1]:
            j += 1
        f = lambda k: growth(k) - scale  # noqa: E731
        # unstable at the first scan point: the band reaches the long-wave limit k → 0
        lo = 0.0 if i == 0 else brentq(f, ks[i - 1], ks[i], xtol=1e-15, rtol=1e-13)
        hi = ks[-1] if j == len(ks) - 1 else brentq(f, ks[j], ks[j + 1], xtol=1e-15,
                                                     rtol=1e-13)
        # the maximum is where ∂(Im ω)/∂k of the most unstable branch vanishes; a root of
        # the eigenvector-derived derivative is far more accurate than a search on values
        jmax = i + int(np.argmax(g[i : j + 1]))
        a = lo if jmax == 0 else max(lo, ks[jmax - 1])
        b = hi if jmax == len(ks) - 1 else min(hi, ks[jmax + 1])
        a, b = (a + 1e-9 * (b - a), b - 1e-9 * (b - a))
        if slope(a) > 0 > slope(b):
            kopt = brentq(slope, a, b, xtol=1e-15, rtol=1e-14)
        else:
            kopt = minimize_scalar(lambda k: -growth(k), bounds=(a, b), method="bounded").x
        bands.append(UnstableBand(float(lo), float(hi), growth(kopt), float(kopt)))
        i = j + 1
    return bands


def classical_dispersion(k, u: float, beta: float) -> np.ndarray:
    """Classical (Euler–Bernoulli) relation in Païdoussis units (validation.md §6):

    ω = β^{1/2} u k ± [k⁴ − (1 − β) u² k²]^{1/2}, exp(i(kξ − ωτ)); returns (nk, 2) complex,
    the '+' root with Im ω ≥ 0 first.
    """
    k = np.asarray(k, dtype=float)
    root = np.sqrt((k**4 - (1.0 - beta) * u**2 * k**2).astype(complex))
    root = np.where(root.imag < 0, -root, root)
    return np.stack([np.sqrt(beta) * u * k + root, np.sqrt(beta) * u * k - root], axis=-1)
