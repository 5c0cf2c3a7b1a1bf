"""Classical (Gregory–Païdoussis) linear model of a finite pipe conveying fluid.

Dimensionless groups (Païdoussis 1998, validation.md header): ξ = x/L, η = w/L,
τ = t (EI/(M+m))^{1/2}/L², u = U L (M/EI)^{1/2}, β = M/(M+m), γ = (M+m) g L³/EI (positive:
hanging, free end below the clamp; negative: standing), α = E*(EI/(M+m))^{1/2}/L² (Kelvin–Voigt),
σ = c L²/(EI (M+m))^{1/2} (external viscous damping), k = K_f L⁴/EI (Winkler foundation),
Γ = T L²/EI (imposed tension), Π = p̄A L²/EI (pressurisation), μ_e = M_e/((M+m)L) (end mass),
k_e = K_e L³/EI (end spring).  Equation (validation.md, docs/theory/classical.md eq. (1)):

    α η̇'''' + η'''' + [u² − Γ + Π − γ(1−ξ)] η'' + γ η' + 2 β^{1/2} u η̇' + σ η̇ + k η + η̈ = 0.

With η = φ(ξ) e^{iωτ} and λ = iω this is the quadratic eigenproblem

    λ² φ + λ (α φ'''' + 2 s u φ' + σ φ) + (φ'''' + [u² − Γ + Π − γ(1−ξ)] φ'' + γ φ' + k φ) = 0,

s = β^{1/2}; stable ⇔ Im ω > 0 for every mode.  Boundary conditions (classical.md §2):
clamped φ = φ' = 0; pinned φ = φ'' = 0; free (ξ = 1 only) φ'' = 0 and

    (1 + αλ) φ''' + (Π − Γ) φ' = k_e φ + μ_e λ² φ                                    (2)

i.e. η''' + (Π − Γ) η' = k_e η + μ_e η̈: the end spring and end mass resist the tip
displacement, and a nonzero Γ − Π at a free end is a *dead* axial end load of magnitude Γ − Π
(tension positive) that keeps its direction — the load that makes the uniform net axial force
Γ − Π of eq. (1) an equilibrium.  With Γ = Π = k_e = μ_e = 0 this is the free discharging end
η'' = η''' = 0.  The mode is discretised by Chebyshev collocation (:mod:`.chebyshev`) with
boundary-row replacement and solved by :mod:`.quadeig`.
"""

from __future__ import annotations

import dataclasses
import math
from functools import cached_property

import numpy as np
import scipy.linalg as sla

from flexitube.errors import ParameterError, check_range
from flexitube.stability import chebyshev
from flexitube.stability.quadeig import (
    boundary_reduction,
    companion_eig,
    pencil_eig,
    single_threaded_blas,
)

__all__ = [
    "BOUNDARY_CONDITIONS",
    "ClassicalModel",
    "ClassicalPipe",
    "auto_resolution",
    "converged_omega",
    "mode_wavenumber",
    "stability",
    "trusted_wavenumber",
]

#: Boundary conditions "<end ξ=0>-<end ξ=1>" understood by :class:`ClassicalPipe`.
BOUNDARY_CONDITIONS = ("clamped-free", "pinned-pinned", "clamped-clamped", "clamped-pinned")



@dataclasses.dataclass(frozen=True)
class ClassicalPipe:
    """Dimensionless parameters of the classical pipe (all groups defined in the module doc).

    * ``bc`` -- one of :data:`BOUNDARY_CONDITIONS` (end at ξ = 0 first).
    * ``beta`` -- mass ratio β = M/(M+m) ∈ [0, 1] (β = 1: massless wall, allowed).
    * ``gamma`` -- gravity γ = (M+m) g L³/EI, any sign (> 0 hanging, < 0 standing).
    * ``alpha`` ∈ [0, 1] Kelvin–Voigt, ``sigma`` ∈ [0, 1e3] external damping, ``foundation``
      k ∈ [0, 1e4] Winkler.
    * ``tension`` Γ, ``pressure`` Π ∈ [−1e4, 1e4]: imposed tension and pressurisation; only
      Γ − Π enters.  At a free end Γ − Π is a dead axial end load (eq. (2) of the module doc).
      |γ| ≤ 1e4 as well (and :func:`auto_resolution` bounds their sum with u_max²).
    * ``end_mass`` μ_e ∈ [0, 1e3], ``end_spring`` k_e ∈ [0, 1e4]: free-end point mass and
      translational spring (only with a free end).
    """

    bc: str = "clamped-free"
    beta: float = 0.0
    gamma: float = 0.0
    alpha: float = 0.0
    sigma: float = 0.0
    foundation: float = 0.0
    tension: float = 0.0
    pressure: float = 0.0
    end_mass: float = 0.0
    end_spring: float = 0.0

    def __post_init__(self):
        if self.bc not in BOUNDARY_CONDITIONS:
            raise ParameterError("bc", "one of " + ", ".join(BOUNDARY_CONDITIONS), self.bc)
        # upper ends: far beyond any pipe (α ~ 1e-3, end masses ~ 1, γ ~ 100 in the
        # literature); beyond them the collocation's matrices overflow or LAPACK fails
        # (α = 1e308: "illegal value in geev"; end_spring = 1e308: ggev does not converge),
        # so the groups are refused rather than answered wrongly
        fields = {
            "beta": (0.0, 1.0),
            "gamma": (-1e4, 1e4),
            "alpha": (0.0, 1.0),
            "sigma": (0.0, 1e3),
            "foundation": (0.0, 1e4),
            "tension": (-1e4, 1e4),
            "pressure": (-1e4, 1e4),
            "end_mass": (0.0, 1e3),
            "end_spring": (0.0, 1e4),
        }
        for name, (lo, hi) in fields.items():
            v = check_range(name, getattr(self, name), lo, hi)
            if math.isinf(v):
                raise ParameterError(name, "must be finite", v)
            object.__setattr__(self, name, v)
        if not self.free_end and (self.end_mass or self.end_spring):
            raise ParameterError(
                "end_mass/end_spring", "only with a free end (bc 'clamped-free')",
                (self.end_mass, self.end_spring),
            )

    @property
    def free_end(self) -> bool:
        """True when the end ξ = 1 is free (``clamped-free``)."""
        return self.bc.endswith("-free")

    def replace(self, **changes) -> ClassicalPipe:
        """A copy with some parameters changed (validated again)."""
        return dataclasses.replace(self, **changes)


def trusted_wavenumber(n: int) -> float:
    """Largest modal wavenumber κ trusted at Chebyshev degree ``n`` (dimensionless, 1/ξ).

    Measured (tests/test_classical_beams.py): the cantilever beam's λ_j are accurate to 1e-8
    for λ_j ≤ 0.7 n at 24 ≤ n ≤ 32; at larger n the round-off on λ₁ (~n⁸ε growth,
    machine-dependent) takes over: 1.4e-8 at n = 40 and 7e-8 at n = 48 (AMD EPYC, OpenBLAS
    0.3.31).  Modes above it are unresolved or spurious and dropped.
    """
    return 0.7 * n


def mode_wavenumber(omega, u: float, pipe: ClassicalPipe) -> np.ndarray:
    """Wavenumber κ of a mode of frequency ω at flow speed u, from the local dispersion relation.

    κ⁴ − N κ² = |ω|² with N = u² − Γ + Π + |γ| (the largest destabilising coefficient of η''):
    κ² = N/2 + (N²/4 + |ω|²)^{1/2}; for a beam (N = 0) κ = |ω|^{1/2} = λ.  Used to decide which
    computed eigenvalues the collocation resolves (:func:`trusted_wavenumber`).
    """
    N = max(0.0, u * u - pipe.tension + pipe.pressure + abs(pipe.gamma))
    a = np.abs(np.asarray(omega))
    return np.sqrt(N / 2 + np.sqrt(N * N / 4 + a * a))


#: largest Chebyshev degree of the collocation (dense eigenproblems of size ≈ 2n)
MAX_RESOLUTION = 200


def auto_resolution(pipe: ClassicalPipe, u_max: float) -> int:
    """Chebyshev degree that resolves every mode able to go unstable for u ≤ ``u_max``.

    Unstable modes of a pipe have κ ≲ 1.1 (u² − Γ + Π + |γ|)^{1/2} (the infinite pipe's band is
    κ² < (1−β)u²; measured on the cantilever up to u = 30), so n is chosen with
    :func:`trusted_wavenumber` (n) ≥ 1.2 (u_max² + |Π − Γ| + |γ|)^{1/2} + 6, at least 24.
    Up to n = 48 the eigenvalues are accurate to ≲ 1e-7; a larger n (strong gravity, tension
    or pressure, a high ``u_max``) is still used, as an unresolved spectrum is wrong, not just
    inaccurate (a standing cantilever at γ = −2000 looked stable at n = 48 and diverges at
    u = 0 at n = 120), but round-off of the fourth-derivative matrix grows like n⁸ (about
    1e-5 at n = 96). Beyond n = 200 raises :class:`ParameterError` naming the group that asks
    for it.
    """
    terms = {"u_max": u_max * u_max, "gamma": abs(pipe.gamma),
             "tension, pressure": abs(pipe.pressure - pipe.tension)}
    N = sum(terms.values())
    need = 1.2 * math.sqrt(max(N, 0.0)) + 6.0 if math.isfinite(N) else math.inf
    if need > 0.7 * MAX_RESOLUTION:
        name = max(terms, key=lambda k: terms[k])
        limit = ((0.7 * MAX_RESOLUTION - 6.0) / 1.2) ** 2  # the N that needs degree 200
        raise ParameterError(name, f"too large for the collocation: u_max² + |γ| + |Π − Γ| "
                             f"must be <= {limit:.4g} (Chebyshev degree <= {MAX_RESOLUTION})",
                             u_max if name == "u_max" else (
                                 pipe.gamma if name == "gamma" else pipe.tension))
    return int(max(24, math.ceil(need / 0.7)))


class ClassicalModel:
    """Discretised classical pipe at Chebyshev degree ``n``: ω(u), modes, operators.

    The matrices are split by their dependence on u and s = β^{1/2}:

        M,   C(u, s) = C0 + s u C1,   K(u) = K0 + u² K2,

    (boundary rows only in M, C0, K0), so spectra at many u, and the continuation of
    :mod:`.neutral` in u and β, need no reassembly and have ∂T/∂u, ∂T/∂s in closed form.  When
    the boundary rows do not depend on λ the boundary unknowns are eliminated once
    (:func:`.quadeig.boundary_reduction`) and each spectrum is one standard eigenproblem of size
    2(n − 3); otherwise QZ on the full companion pencil.  ``n=None`` picks
    :func:`auto_resolution` for ``u_max``.  Units: dimensionless throughout (module doc);
    eigenvalues are returned as ω with η ∝ e^{iωτ}.
    """

    def __init__(self, pipe: ClassicalPipe, n: int | None = None, *, u_max: float = 20.0,
                 kappa_max: float | None = None):
        if not isinstance(pipe, ClassicalPipe):
            raise TypeError("pipe: expected a ClassicalPipe")
        if n is None:
            n = auto_resolution(pipe, u_max)
        if int(n) != n or not 12 <= n <= MAX_RESOLUTION:
            raise ParameterError("resolution", f"an integer in [12, {MAX_RESOLUTION}]", n)
        self.pipe = pipe
        self.n = int(n)
        self.kappa_max = trusted_wavenumber(self.n) if kappa_max is None else float(kappa_max)
        self._assemble()
        self._reduce()

    # -- assembly ---------------------------------------------------------------------------
    def _assemble(self):
        p = self.pipe
        n = self.n
        xi = chebyshev.nodes(n)
        D1, D2, D3, D4 = chebyshev.diff_matrices(n, 4)
        eye = np.eye(n + 1)
        N0 = -p.tension + p.pressure - p.gamma * (1.0 - xi)  # u-independent part of η'' coeff.
        M = eye.copy()
        C0 = p.alpha * D4 + p.sigma * eye
        C1 = 2.0 * D1
        K0 = D4 + N0[:, None] * D2 + p.gamma * D1 + p.foundation * eye
        K2 = D2.copy()
        left, right = p.bc.split("-")
        rows = [0, 1, n - 1, n]
        for a in (M, C0, C1, K0, K2):
            a[rows] = 0.0

        def put(row, k_row, c_row=None, m_row=None):
            K0[row] = k_row
            if c_row is not None:
                C0[row] = c_row
            if m_row is not None:
                M[row] = m_row

        # End ξ = 0: rows 0 and 1.
        put(0, eye[0])
        put(1, D1[0] if left == "clamped" else D2[0])
        # End ξ = 1: rows n and n-1.
        if right == "free":
            put(n, D2[n])  # bending moment (1 + αλ) φ'' = 0, divided by 1 + αλ
            end_load = p.pressure - p.tension
            shear = D3[n] + end_load * D1[n] - p.end_spring * eye[n]
            # (1 + αλ) φ''' + (Π − Γ) φ' − k_e φ − μ_e λ² φ = 0.  Without end load, spring and
            # mass it is divided by 1 + αλ (which would only add the spurious root λ = −1/α).
            lam_dependent = bool(p.alpha) and bool(end_load or p.end_spring or p.end_mass)
            put(
                n - 1,
                shear,
                p.alpha * D3[n] if lam_dependent else None,
                -p.end_mass * eye[n] if p.end_mass else None,
            )
        else:
            put(n, eye[n])
            put(n - 1, D1[n] if right == "clamped" else D2[n])
        self.xi = xi
        self.bc_rows = np.array(rows)
        self.interior = np.setdiff1d(np.arange(n + 1), self.bc_rows)
        self.M, self.C0, self.C1, self.K0, self.K2 = M, C0, C1, K0, K2

    def _reduce(self):
        red = boundary_reduction(self.M, self.C0, self.K0, self.bc_rows)
        self._undamped = not np.any(self.C0 != 0)
        self.P = None
        if red is not None:
            P, rows = red
            Minv = np.linalg.inv(self.M[rows] @ P)
            self.P = P
            self._C0r = Minv @ (self.C0[rows] @ P)
            self._C1r = Minv @ (self.C1[rows] @ P)
            self._K0r = Minv @ (self.K0[rows] @ P)
            self._K2r = Minv @ (self.K2[rows] @ P)

    # -- operators --------------------------------------------------------------------------
    @property
    def s(self) -> float:
        """s = β^{1/2} of the pipe (the Coriolis coefficient is 2 s u)."""
        return math.sqrt(self.pipe.beta)

    def matrices(self, u: float, s: float | None = None):
        """(M, C, K) with boundary rows at flow speed u (and s = β^{1/2}, default the pipe's)."""
        s = self.s if s is None else s
        return self.M, self.C0 + (s * u) * self.C1, self.K0 + (u * u) * self.K2

    def eigenpairs(self, u: float, s: float | None = None, vectors: bool = False):
        """All finite λ = iω of the discretisation (and eigenvectors φ at :attr:`xi`)."""
        s = self.s if s is None else s
        with single_threaded_blas():
            if self.P is None:
                return pencil_eig(*self.matrices(u, s), vectors=vectors)
            Kr = self._K0r + (u * u) * self._K2r
            Cr = None if (self._undamped and s * u == 0) else self._C0r + (s * u) * self._C1r
            lam, v = companion_eig(Kr, Cr, vectors=vectors)
        return lam, (None if v is None else self.P @ v)

    # -- spectra ----------------------------------------------------------------------------
    def _filter(self, lam, u):
        omega = -1j * lam  # λ = iω
        keep = np.isfinite(omega)
        keep[keep] = mode_wavenumber(omega[keep], u, self.pipe) <= self.kappa_max
        return omega, keep

    def omega(self, u: float, s: float | None = None) -> np.ndarray:
        """Physical eigenfrequencies ω(u) (dimensionless, η ∝ e^{iωτ}), sorted by Re ω.

        Finite eigenvalues whose wavenumber (:func:`mode_wavenumber`) the resolution trusts.
        The set is symmetric under ω → −ω̄ (real operators).  Stable ⇔ all Im ω > 0.
        """
        lam, _ = self.eigenpairs(u, s)
        omega, keep = self._filter(lam, u)
        omega = omega[keep]
        return omega[np.lexsort((omega.imag, omega.real))]

    def spectrum(self, u: float) -> np.ndarray:
        """``spectrum(u) -> ω``: the callable interface of :mod:`.critical` (same as omega)."""
        return self.omega(u)

    def modes(self, u: float, count: int | None = None, s: float | None = None):
        """Eigenfrequencies and mode shapes at flow speed u.

        Returns ``(omega, shapes)``: ω with Re ω ≥ 0 (one of each ω, −ω̄ pair) sorted by Re ω,
        and complex shapes φ(ξ_j) at :attr:`xi` (columns), scaled so max|φ| = 1 with the largest
        entry real positive.  ``count`` keeps the first ones.
        """
        lam, vec = self.eigenpairs(u, s, vectors=True)
        omega, keep = self._filter(lam, u)
        keep &= omega.real >= -1e-9 * np.maximum(1.0, np.abs(omega))
        omega, vec = omega[keep], vec[:, keep]
        order = np.lexsort((omega.imag, np.round(omega.real, 9)))
        omega, vec = omega[order], vec[:, order]
        if count is not None:
            omega, vec = omega[:count], vec[:, :count]
        idx = np.argmax(np.abs(vec), axis=0)
        vec = vec / vec[idx, np.arange(vec.shape[1])][None, :]
        return omega, vec

    def divergence_speeds(self, u_max: float) -> np.ndarray:
        """Flow speeds 0 ≤ u ≤ u_max at which K(u) is singular (ω = 0 is an eigenvalue).

        K(u) = K0 + u² K2 depends on neither β, α nor σ: these are the divergence candidates for
        every β.  Solved as the generalised eigenproblem K0 φ = −q K2 φ in q = u² (reduced
        unknowns when available), keeping real q ∈ [0, u_max²].
        """
        if self.P is None:
            A, B = self.K0, -self.K2
        else:
            A, B = self._K0r, -self._K2r
        a, b = sla.eigvals(A, B, homogeneous_eigvals=True, check_finite=False)
        fin = np.abs(b) > 1e-13 * np.abs(a)
        q = a[fin] / b[fin]
        q = q[np.abs(q.imag) <= 1e-8 * np.maximum(1.0, np.abs(q))].real
        q = q[(q >= -1e-10) & (q <= u_max * u_max)]
        u = np.sqrt(np.maximum(q, 0.0))
        # a static mode at speed u has κ² ≈ u² − Γ + Π (+|γ|): keep the resolved ones
        kappa = np.sqrt(u * u + abs(self.pipe.pressure - self.pipe.tension) + abs(self.pipe.gamma))
        u = u[kappa <= self.kappa_max]
        return np.unique(np.round(np.sort(u), 12))

    @cached_property
    def weights(self) -> np.ndarray:
        """Clenshaw–Curtis weights on :attr:`xi` (∫₀¹ f dξ ≈ weights @ f)."""
        return chebyshev.clenshaw_curtis_weights(self.n)


def converged_omega(pipe: ClassicalPipe, u: float, n: int | None = None,
                    rtol: float = 1e-7) -> np.ndarray:
    """ω(u) kept only where two resolutions (n and ⌈1.5 n⌉) agree to ``rtol``·max(1, |ω|).

    The strict spurious-mode filter (classical.md §3.4): an eigenvalue of the collocation that
    does not reappear at a finer resolution is not an eigenvalue of the differential problem.
    Slower than :meth:`ClassicalModel.omega` (two solves); used for Argand diagrams and checks.
    """
    m1 = ClassicalModel(pipe, n, u_max=max(u, 1.0))
    a = m1.omega(u)
    b = ClassicalModel(pipe, int(math.ceil(1.5 * m1.n)), kappa_max=m1.kappa_max).omega(u)
    if len(a) == 0 or len(b) == 0:
        return a[:0]
    dist = np.min(np.abs(a[:, None] - b[None, :]), axis=1)
    return a[dist <= rtol * np.maximum(1.0, np.abs(a))]


def stability(pipe: ClassicalPipe, u_max: float = 20.0, *, n: int | None = None,
              du: float = 0.1, xtol: float = 1e-12):
    """Critical flow speed, kind, frequency and stability windows of ``pipe`` for u ≤ u_max.

    :func:`flexitube.stability.critical.stability_map` on :meth:`ClassicalModel.spectrum` at
    Chebyshev degree ``n`` (default :func:`auto_resolution`); dimensionless u and ω.
    Returns a :class:`~flexitube.stability.critical.StabilityMap`.
    """
    from flexitube.stability.critical import stability_map

    u_max = check_range("u_max", u_max, 0.0, None, lo_open=True)
    model = ClassicalModel(pipe, n, u_max=u_max)
    return stability_map(model.spectrum, u_max, du=du, xtol=xtol)
