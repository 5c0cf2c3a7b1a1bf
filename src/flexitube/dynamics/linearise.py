"""Linearisation of the discrete model about an equilibrium, eigenmodes, critical parameters.

In the exponential chart q = q_eq ⊕ x (nodes and labels translated, frames Λ_eq exp(θ̂)),
with the body angular velocity ω = T(θ) θ̇ (:func:`~flexitube.model.rotations.dexp_so3`) and
the steady flux v₀ added to the label rates, the discrete equations of motion

    E(x, ẋ, ẍ) = d/dt ∂ℒ/∂ẋ − ∂ℒ/∂x − Q_nc(x, ẋ) = 0,   ℒ = L + μ₀·g,   G₀ x = 0,

linearise to M ẍ + C ẋ + K x − G₀ᵀδμ = 0 with M = ℒ_ẋẋ, C = ℒ_ẋx − ℒ_xẋ − ∂Q/∂ẋ (gyroscopic +
damping + the outlet's velocity terms), K = −ℒ_xx − ∂Q/∂x (elastic, geometric, pressure and
circulatory terms). All of them are the banded Jacobian of
:func:`flexitube.dynamics.derivatives.residual_and_jacobian` (the function the equilibrium
solver uses: one compile per tube structure), assembled as sparse matrices. The constraint is
eliminated with a null-space basis Z of G₀ (the fluid is then slaved to the wall motion: the
non-local fluid inertia of model.md §2.7 appears as dense blocks).

Eigenvalues λ of λ²M + λC + K: stable iff every Re λ ≤ 0. The spectrum is computed on the
uncoupled blocks of the linear system (the connected components of its sparsity graph: about
a straight tube the two bending planes, the axial motion with the fluid, and the torsion are
independent), each reduced by its own null space and solved as a dense eigenproblem
(:func:`flexitube.stability.quadeig.companion_eig`) — eigenvalues only where only the growth
rate is asked for.
"""

from __future__ import annotations

import collections
import dataclasses
import hashlib
import types
from functools import cached_property

import jax
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from flexitube._jax import jnp
from flexitube.dynamics import derivatives as dv
from flexitube.dynamics import discrete as dd
from flexitube.dynamics.discrete import Tangent
from flexitube.dynamics.equilibrium import equilibrium, steady_flux
from flexitube.dynamics.layout import make_layout
from flexitube.dynamics.state import State
from flexitube.dynamics.system import TubeSystem
from flexitube.model.rotations import _MATRIX as _QUAT_MATRIX
from flexitube.stability.quadeig import companion_eig, single_threaded_blas


@dataclasses.dataclass
class LinearSystem:
    """M ẍ + C ẋ + K x − Gᵀδμ = 0, G x = 0, about a steady state.

    Unreduced (sparse, SciPy CSR): ``M_full``, ``C_full``, ``K_full`` over the free
    coordinates, ``G`` (one row per fluid element, then, for an open tube without clamped
    end, the rows that remove its null rotations about the axis: :func:`linear_system`);
    ``free`` is the index of each free coordinate in the flat (r (n_nodes × 3), θ (N × 3),
    χ (n_nodes)) vector (SI per coordinate: m, rad, m³). Reduced (dense, computed when first
    used) in the coordinates y of x = Z y: ``Z`` (orthonormal null-space basis of G), ``M``,
    ``C``, ``K``.
    ``omega_resolved`` (rad/s): the top of the band in which the grid decides stability
    (:func:`flexitube.dynamics.bloch.stability_band`; ∞ when not known)."""

    M_full: sp.csr_matrix
    C_full: sp.csr_matrix
    K_full: sp.csr_matrix
    G: sp.csr_matrix
    free: np.ndarray
    omega_resolved: float = np.inf

    @cached_property
    def Z(self) -> np.ndarray:
        if self.G.shape[0] == 0:
            return np.eye(self.M_full.shape[0])
        return sla.null_space(self.G.toarray())

    def _reduce(self, A) -> np.ndarray:
        return self.Z.T @ (A @ self.Z)

    @cached_property
    def M(self) -> np.ndarray:
        return self._reduce(self.M_full)

    @cached_property
    def C(self) -> np.ndarray:
        return self._reduce(self.C_full)

    @cached_property
    def K(self) -> np.ndarray:
        return self._reduce(self.K_full)


def _flux_of(sys: TubeSystem, state: State) -> float:
    """The steady node flux of ``state``: the inflow at its time (open tubes), the mean
    flux of its velocities (rings and periodic tubes with fluid), 0 otherwise."""
    if sys.open_flow:
        return steady_flux(sys, float(state.t))
    if sys.cyclic and sys.has_fluid:
        from flexitube.dynamics.state import project_velocity

        v, _ = project_velocity(sys, state.config, state.momentum, state.t)
        return float(jnp.mean(v.chi))
    return 0.0


def _coordinates(sys: TubeSystem, *, twist_gauge: bool = False):
    """(y, ẏ, μ global indices of :func:`~flexitube.dynamics.derivatives.assemble`, flat
    index of each y) for the linearisation's free coordinates, y in flat order and μ by
    element. Supports, the inlet label and closed ends are fixed. ``twist_gauge``: also the
    twist of element 0 of an open tube without clamped end (the gauge of the statics, which
    removes the rigid rotation about the axis but makes the torsion that of a rod fixed in
    twist at s = 0); the spectra remove that rotation by :func:`_rigid_constraints` instead."""
    lay = make_layout(sys, gauge=twist_gauge and not sys.cyclic)
    var = dv.variable_slots(sys)
    free = var[:, :7] & ~lay.fixed[:, :7]
    cells, slots = np.nonzero(free)
    flat = dv.flat_index(sys)[cells, slots]
    order = np.argsort(flat)
    i0, i1 = dv.slot_index(sys, 0), dv.slot_index(sys, 1)
    y = i0[cells, slots][order]
    yd = i1[cells, slots][order]
    if lay.cell == 8:
        mcells = np.nonzero(var[:, 7] & ~lay.fixed[:, 7])[0]
        element = (mcells - 1) % sys.n_elements
        mu = i0[mcells[np.argsort(element)], 7]
    else:
        mu = np.zeros(0, int)
    return y, yd, mu, flat[order]


#: Relative size (|A φ| against |A| |φ|, entry by entry) below which a rigid motion φ of
#: :func:`_rigid_rotations` counts as a null vector of A = K, Kᵀ, G: cancellation to the
#: equilibrium's residual, far above round-off and far below any elastic stiffness.
RIGID_RTOL = 1e-7


def _rigid_rotations(sys: TubeSystem, config, flat) -> list[np.ndarray]:
    """The motions of an open tube without clamped end that may cost no energy, in the free
    coordinates ``flat`` (flat indices, :class:`LinearSystem`; labels unchanged):

    * the roll: every frame turned by one angle about its own tangent, θ_e = (1, 0, 0) in
      body components (frames Λ exp(θ̂)), nodes at rest — a symmetry of a section with equal
      bending stiffnesses and rotary inertias about d2 and d3, whatever the shape;
    * the rigid rotation about the line through the end nodes (unit axis a along r_N − r_0):
      δr_i = a × (r_i − r_0), θ_e = Λ_eᵀ a — a symmetry without loads fixed in space; the end
      nodes lie on the axis, so pinned and sliding supports allow it.

    About a straight tube the two are the same motion, its twist. None for rings, periodic
    and clamped tubes."""
    if sys.cyclic or sys.left.clamped or sys.right.clamped:
        return []
    nn, N = sys.n_nodes, sys.n_elements
    roll = np.zeros(3 * nn + 3 * N + nn)
    roll[3 * nn: 3 * nn + 3 * N: 3] = 1.0
    out = [roll[flat]]
    r = np.asarray(config.r, dtype=float)
    a = r[-1] - r[0]
    if np.linalg.norm(a) > 1e-9 * max(float(np.abs(r).max()), 1e-300):
        a = a / np.linalg.norm(a)
        q = np.asarray(config.q, dtype=float)
        Lam = np.einsum("ei,ej,ijab->eab", q, q, _QUAT_MATRIX)
        rot = np.zeros_like(roll)
        rot[: 3 * nn] = np.cross(a, r - r[0]).ravel()
        rot[3 * nn: 3 * nn + 3 * N] = np.einsum("eab,a->eb", Lam, a).ravel()
        out.append(rot[flat])
    return out


def _rigid_constraints(phis, M, K, G) -> np.ndarray:
    """The constraint rows φᵀM (one per independent null motion, a (rows × coordinates)
    array) that remove the null modes among the motions ``phis`` (:func:`_rigid_rotations`)
    from the linearised system: those that are null vectors of K, Kᵀ and G (not, e.g., the
    rigid rotation of a tube bent under gravity, or the roll of a section with unequal
    bending stiffnesses).

    Mass-orthogonality: where also Cφ = Cᵀφ = 0 (the motion is undamped, as the twist of a
    straight tube), φᵀ(λ²M + λC + K)v = λ²φᵀMv = 0 for every eigenpair (λ ≠ 0, v), so every
    other mode satisfies the constraints with zero multipliers: they remove the null Jordan
    pairs (λ = 0 twice, which round-off splits into a growing and a decaying eigenvalue) and
    leave the rest of the spectrum exactly as it is (a gauge fixing one coordinate would
    change it: the torsion of a rod fixed in twist at one end)."""
    kept = []
    for phi in phis:
        if not np.any(phi):
            continue
        aphi = np.abs(phi)
        if any(np.abs(A @ phi).max() > RIGID_RTOL * max((abs(A) @ aphi).max(), 1e-300)
               for A in ((K, K.T, G) if G.shape[0] else (K, K.T))):
            continue
        P = np.array(kept + [phi]).T
        if np.linalg.matrix_rank(P / np.linalg.norm(P, axis=0), tol=1e-8) == P.shape[1]:
            kept.append(phi)
    rows = [np.asarray(M.T @ phi).ravel() for phi in kept]
    rows = [row / np.abs(row).max() for row in rows]
    return np.array(rows).reshape(len(rows), M.shape[0])


def linear_system(sys: TubeSystem, blocks, config, *, band: float | None = None
                  ) -> LinearSystem:
    """:class:`LinearSystem` from the Jacobian blocks of
    :func:`~flexitube.dynamics.derivatives.residual_and_jacobian` (module docstring) at the
    configuration ``config``. ``band`` (rad/s): the band in which the grid decides stability,
    which belongs to the tube at rest, so that the Doppler shift of the waves by the flow
    does not move it (:func:`_rest_band`); by default that of ``blocks`` (a state without
    flow; :func:`flexitube.dynamics.bloch.stability_band`).

    The null rotations of an open tube without clamped end — its twist as a whole about the
    axis (:func:`_rigid_rotations`), λ = 0 twice, a Jordan pair that round-off splits into a
    growing and a decaying eigenvalue — are removed by the last rows of G,
    mass-orthogonality to them (:func:`_rigid_constraints`), which leave every other mode as
    it is."""
    H = dv.assemble(blocks, sys.cyclic)
    y, yd, mu, flat = _coordinates(sys)
    Hy = H[y]
    Hd = H[yd]
    K = -Hy[:, y]
    M = Hd[:, yd]
    C = Hd[:, y] - Hy[:, yd]
    G = H[mu][:, y]
    R = _rigid_constraints(_rigid_rotations(sys, config, flat), M, K, G)
    if R.shape[0]:
        G = sp.vstack([G, sp.csr_matrix(np.where(np.abs(R) > 1e-14, R, 0.0))]).tocsr()
    from flexitube.dynamics.bloch import stability_band, symbol

    w_res = band if band is not None else stability_band(symbol(sys, blocks), sys.tube)
    return LinearSystem(M.tocsr(), C.tocsr(), K.tocsr(), G.tocsr(), flat, w_res)


def linearise(sys: TubeSystem, state, *, flux: float | None = None) -> LinearSystem:
    """Linearised equations (M, C, K, G) about the steady ``state`` (wall at rest, uniform
    node flux ``flux`` m³/s, by default the state's own: :func:`_flux_of`). ``state`` may be
    an :class:`~flexitube.dynamics.equilibrium.Equilibrium`, whose Jacobian is then used as
    it is. Units: SI per coordinate (m, rad, m³)."""
    from flexitube.dynamics.equilibrium import Equilibrium

    blocks = None
    if isinstance(state, Equilibrium):
        if state.jacobian is not None and flux is None:
            blocks = state.jacobian
        flux = state.flux if flux is None else flux
        state = state.state
    if flux is None:
        flux = _flux_of(sys, state)
    if blocks is None:
        _, blocks = dv.residual_and_jacobian(sys, state.config, state.mu, float(flux), 0.0)
    if float(flux) == 0.0:
        return linear_system(sys, blocks, state.config)
    return linear_system(sys, blocks, state.config, band=_rest_band(sys, state))


# the bands of the tubes at rest met so far (fingerprint → rad/s): a flow sweep linearises
# the same tube about the same shape at every flow value
_REST_BANDS: collections.OrderedDict = collections.OrderedDict()


def _rest_band(sys: TubeSystem, state: State) -> float:
    """The stability band (rad/s) of ``sys`` at ``state``'s configuration and multipliers
    without flow (:func:`bands_at_rest`)."""
    return bands_at_rest(sys, state)[1]


def bands_at_rest(sys: TubeSystem, state: State) -> tuple[float, float]:
    """(resolved, judged) bands (rad/s) of ``sys`` at ``state``'s configuration and
    multipliers without flow: the frequency of the bending branch at
    ``bloch.ELEMENTS_PER_WAVELENGTH`` elements per wavelength
    (:func:`flexitube.dynamics.bloch.resolved_frequency`) and the top of the band in which
    stability is judged (:func:`flexitube.dynamics.bloch.stability_band`). Memoised on the
    exact inputs (the bytes of every value, the structure): the equations do not depend on
    the inflow other than through the flux, so the inflow is left out of the key and a flow
    sweep computes the bands once."""
    from flexitube.dynamics.bloch import resolved_frequency, stability_band, symbol
    from flexitube.dynamics.system import Inflow

    key_of = (dataclasses.replace(sys, inflow=Inflow(), inflow_factor=1.0), state.config,
              state.mu)
    leaves, treedef = jax.tree.flatten(key_of)
    h = hashlib.sha1()
    for a in leaves:
        a = np.asarray(a)
        h.update(str((a.shape, a.dtype.str)).encode())
        h.update(np.ascontiguousarray(a).tobytes())
    key = (treedef, h.hexdigest())
    if key not in _REST_BANDS:
        _, rest = dv.residual_and_jacobian(sys, state.config, state.mu, 0.0, 0.0)
        sym = symbol(sys, rest)
        _REST_BANDS[key] = (resolved_frequency(sym), stability_band(sym, sys.tube))
        while len(_REST_BANDS) > 64:
            _REST_BANDS.popitem(last=False)
    _REST_BANDS.move_to_end(key)
    return _REST_BANDS[key]


# --------------------------------------------------------------------------- spectra


def components(lin: LinearSystem) -> list[tuple[np.ndarray, np.ndarray]]:
    """The uncoupled blocks of ``lin``: (coordinate indices, constraint rows) of each
    connected component of the graph whose edges are the non-zero entries of M, C, K and G
    (an exact zero is no coupling; a constraint row couples every coordinate it involves).
    Components without coordinates are dropped."""
    from scipy.sparse.csgraph import connected_components

    n, m = lin.M_full.shape[0], lin.G.shape[0]
    A = (abs(lin.M_full) + abs(lin.C_full) + abs(lin.K_full)).tocsr()
    Gp = abs(lin.G)
    graph = sp.bmat([[A, Gp.T], [Gp, None]], format="csr") if m else A
    _, label = connected_components(graph, directed=False)
    out = []
    for c in np.unique(label[:n]):
        out.append((np.flatnonzero(label[:n] == c), np.flatnonzero(label[n:] == c)))
    return out


def _reduced_block(lin: LinearSystem, idx, rows):
    """(M, C, K, Z) of one component, reduced by the null space Z of its constraint rows."""
    sub = lambda A: A[idx][:, idx].toarray()  # noqa: E731
    M, C, K = sub(lin.M_full), sub(lin.C_full), sub(lin.K_full)
    if len(rows):
        Zc = sla.null_space(lin.G[rows][:, idx].toarray())
        M, C, K = (Zc.T @ A @ Zc for A in (M, C, K))
    else:
        Zc = None
    return M, C, K, Zc


def _block_eig(M, C, K, vectors: bool):
    """Eigenvalues λ (and vectors) of λ²M + λC + K for one reduced block: symmetric
    definite problem in ω² when C ≡ 0 and K is symmetric (exactly imaginary or real λ, no
    round-off splitting), otherwise the companion matrix of M⁻¹C, M⁻¹K."""
    n = M.shape[0]
    if n == 0:
        return np.zeros(0, complex), np.zeros((0, 0), complex)
    scale = max(np.abs(K).max(), 1e-300)
    if not np.any(C) and np.abs(K - K.T).max() <= 1e-13 * scale:
        Ks, Ms = 0.5 * (K + K.T), 0.5 * (M + M.T)
        try:
            if vectors:
                w2, V = sla.eigh(Ks, Ms, check_finite=False)
            else:
                w2, V = sla.eigh(Ks, Ms, eigvals_only=True, check_finite=False), None
            root = np.where(w2 >= 0, 1j * np.sqrt(np.abs(w2)), np.sqrt(np.abs(w2)) + 0j)
            lam = np.concatenate([root, -root])
            return lam, (None if V is None else np.concatenate([V, V], axis=1))
        except np.linalg.LinAlgError:
            pass
    try:
        Lc = sla.cho_factor(0.5 * (M + M.T), check_finite=False)
        Kr = sla.cho_solve(Lc, K, check_finite=False)
        Cr = sla.cho_solve(Lc, C, check_finite=False)
        return companion_eig(Kr, Cr, vectors=vectors)
    except np.linalg.LinAlgError:  # singular mass (no rotary inertia): QZ, finite λ only
        from flexitube.stability.quadeig import pencil_eig

        return pencil_eig(M, C, K, vectors=vectors)


def _mirror_signs(A1, A2, rtol: float = 1e-12):
    """The signs d (±1 per coordinate) with A2 = D A1 D for every pair (A1, A2) of matrices
    of two blocks, D = diag(d), to ``rtol`` of the largest entry; ``None`` if there are none.
    About a straight isotropic tube the two bending planes are such a pair (y = r_y, θ_z and
    z = r_z, −θ_y), so one of them has the other's spectrum and, sign-flipped, its modes."""
    n = A1[0].shape[0]
    if any(a.shape != b.shape for a, b in zip(A1, A2, strict=True)):
        return None
    pattern = sum(np.abs(a) for a in A1)
    d = np.zeros(n)
    for start in range(n):  # the signs along the coupling graph, component by component
        if d[start]:
            continue
        d[start] = 1.0
        stack = [start]
        while stack:
            i = stack.pop()
            for j in np.flatnonzero(pattern[i]):
                if not d[j]:
                    k = int(np.argmax([abs(a[i, j]) for a in A1]))
                    ratio = A2[k][i, j] / A1[k][i, j]
                    d[j] = d[i] * (1.0 if ratio > 0 else -1.0)
                    stack.append(j)
    for a, b in zip(A1, A2, strict=True):
        scale = max(np.abs(a).max(), 1e-300)
        if np.abs(d[:, None] * a * d[None, :] - b).max() > rtol * scale:
            return None
    return d


def spectrum(lin: LinearSystem, *, vectors: bool = False):
    """Every finite eigenvalue λ (1/s) of ``lin``, block by block (:func:`components`).

    Returns (λ, block index of each λ, vectors): with ``vectors`` the eigenvectors as
    (free coordinates × eigenvalues) columns x (so that x = Z y in :class:`LinearSystem`'s
    reduced coordinates), else ``None``."""
    lams, which, cols = [], [], []
    n = lin.M_full.shape[0]
    solved = []  # (M, C, K, λ, V) of the unconstrained blocks solved so far
    with single_threaded_blas():
        for b, (idx, rows) in enumerate(components(lin)):
            M, C, K, Zc = _reduced_block(lin, idx, rows)
            lam = None
            if Zc is None:
                for M1, C1, K1, lam1, V1 in solved:
                    d = _mirror_signs((M1, C1, K1), (M, C, K))
                    if d is not None:  # a mirror image of a block already solved
                        lam, V = lam1, (None if V1 is None else d[:, None] * V1)
                        break
            if lam is None:
                lam, V = _block_eig(M, C, K, vectors)
                if Zc is None:
                    solved.append((M, C, K, lam, V))
            ok = np.isfinite(lam)
            lams.append(lam[ok])
            which.append(np.full(int(ok.sum()), b))
            if vectors:
                V = V[:, ok]
                X = np.zeros((n, V.shape[1]), dtype=complex)
                X[idx] = V if Zc is None else Zc @ V
                cols.append(X)
    lam = np.concatenate(lams) if lams else np.zeros(0, complex)
    block = np.concatenate(which) if which else np.zeros(0, int)
    X = np.concatenate(cols, axis=1) if vectors and cols else None
    return lam, block, X


def eigenvalues_near(lin: LinearSystem, sigma: complex, k: int = 6) -> np.ndarray:
    """The ``k`` finite eigenvalues λ (1/s) of ``lin`` nearest to ``sigma`` (1/s), nearest
    first, by shift-invert on the sparse pencil of the constrained first-order system

        [0  I  0; −K  −C  Gᵀ; G  0  0] w = λ [I  0  0; 0  M  0; 0  0  0] w,  w = (x, ẋ, δμ)

    (the same M, C, K, G as :func:`spectrum`, not reduced: one sparse LU of A − σB and a few
    Arnoldi iterations instead of a dense eigenproblem; the infinite eigenvalues of the
    singular B map to 0 and are dropped). Used to follow one eigenvalue along a parameter."""
    from scipy.sparse.linalg import LinearOperator, eigs, splu

    n, m = lin.M_full.shape[0], lin.G.shape[0]
    eye = sp.identity(n, format="csr")
    rows = [[None, eye], [-lin.K_full, -lin.C_full]]
    diag = [eye, lin.M_full]
    if m:
        rows = [rows[0] + [None], rows[1] + [lin.G.T], [lin.G, None, None]]
        diag.append(sp.csr_matrix((m, m)))
    A = sp.bmat(rows, format="csc")
    Bd = sp.block_diag(diag, format="csr")
    nb = A.shape[0]
    lu = splu((A - complex(sigma) * Bd).astype(complex).tocsc())
    op = LinearOperator((nb, nb), matvec=lambda w: lu.solve(np.asarray(Bd @ w, dtype=complex)),
                        dtype=complex)
    theta = eigs(op, k=min(k, nb - 2), which="LM", return_eigenvectors=False, tol=1e-13)
    theta = theta[np.abs(theta) > 1e-12 * np.abs(theta).max()]
    lam = complex(sigma) + 1.0 / theta
    return lam[np.argsort(np.abs(lam - sigma))]


@dataclasses.dataclass
class Modes:
    """Eigenvalues ``lam`` (1/s; growth = Re λ, angular frequency = Im λ; sorted by |Im λ|,
    only Im λ ≥ 0 kept), their eigenvectors ``vectors`` (free coordinates × modes, the
    x of :class:`LinearSystem`), ``resolved`` (bool per mode: |Im λ| within the band in
    which the grid decides stability, :attr:`LinearSystem.omega_resolved`) and, computed
    when first asked for, ``shapes``: the same modes in the reduced coordinates y of
    x = Z y."""

    lam: np.ndarray
    vectors: np.ndarray
    resolved: np.ndarray
    linear_system: LinearSystem = dataclasses.field(repr=False)

    @cached_property
    def shapes(self) -> np.ndarray:
        return self.linear_system.Z.T @ self.vectors


def _keep(lam, max_frequency):
    ok = np.isfinite(lam)
    if max_frequency is not None:
        ok &= np.abs(lam) <= max_frequency
    return ok & (lam.imag >= -1e-9 * np.maximum(1.0, np.abs(lam)))


def resolved(lin: LinearSystem, lam) -> np.ndarray:
    """Which eigenvalues ``lam`` lie in the band in which the grid decides stability
    ("resolved"): |Im λ| ≤ ``lin.omega_resolved`` (non-oscillatory ones always do)."""
    return np.abs(np.asarray(lam).imag) <= lin.omega_resolved


def modes(lin: LinearSystem, *, max_frequency: float | None = None) -> Modes:
    """Eigen-analysis of λ²M + λC + K (:func:`spectrum`); eigenvalues with |λ| >
    ``max_frequency`` (rad/s) are removed if given, and of each complex-conjugate pair the
    one with Im λ ≥ 0 is kept."""
    lam, _, X = spectrum(lin, vectors=True)
    ok = _keep(lam, max_frequency)
    lam, X = lam[ok], X[:, ok]
    order = np.argsort(np.abs(lam.imag) + 1e-12 * np.abs(lam.real), kind="stable")
    lam = lam[order]
    return Modes(lam, X[:, order], resolved(lin, lam), lin)


def growth_rate(lin: LinearSystem, *, max_frequency: float | None = None,
                resolved_only: bool = True):
    """(max Re λ, |Im λ| of that mode) over the finite spectrum, 1/s and rad/s (eigenvalues
    only), over the modes the grid resolves (``resolved_only``, default: |Im λ| ≤
    ``lin.omega_resolved``; docs/theory/discretisation.md §9) and below
    ``max_frequency`` (rad/s) if given."""
    lam, _, _ = spectrum(lin)
    keep = _keep(lam, max_frequency)
    if resolved_only:
        keep &= resolved(lin, lam)
    lam = lam[keep]
    k = int(np.argmax(lam.real))
    return float(lam.real[k]), float(abs(lam.imag[k]))


def stiffness_margin(lin: LinearSystem) -> float:
    """Smallest eigenvalue of the symmetric part of the reduced K against M, 1/s² (divergence
    when it crosses zero; for conservative gyroscopic systems this is the static-instability
    criterion), block by block."""
    out = np.inf
    with single_threaded_blas():
        for idx, rows in components(lin):
            M, _, K, _ = _reduced_block(lin, idx, rows)
            if M.shape[0]:
                ev = sla.eigvalsh(0.5 * (K + K.T), 0.5 * (M + M.T), check_finite=False)
                out = min(out, float(ev.min()))
    return out


def _unflat(sys: TubeSystem, x) -> Tangent:
    """A flat (r, θ, χ) vector (see :class:`LinearSystem`) as a :class:`Tangent`."""
    nn, N = sys.n_nodes, sys.n_elements
    return Tangent(x[: 3 * nn].reshape(nn, 3), x[3 * nn: 3 * nn + 3 * N].reshape(N, 3),
                   x[3 * nn + 3 * N:])


def perturbed_state(sys: TubeSystem, eq_state: State, lin: LinearSystem, vector, lam,
                    amplitude) -> State:
    """Equilibrium plus a small real multiple of the complex mode ``vector`` (reduced
    coordinates) with eigenvalue ``lam``: x = Re(a v), ẋ = Re(a λ v) — a state on the linear
    mode, for checking growth rates and frequencies in time simulations. ``vector`` may also
    be a (reduced × m) array of modes with ``lam`` and ``amplitude`` of length m (a
    superposition Σ_j Re(a_j v_j)); each mode is normalised to max |v_j| = 1 first.

    The wall velocity is that of the mode; the fluid fluxes follow from continuity, and a
    ring or periodic tube keeps the circulating flux of ``eq_state`` (its mean node flux)."""
    from flexitube.dynamics.state import initial_state, project_velocity

    V = np.asarray(vector).reshape(lin.Z.shape[1], -1)
    lam = np.broadcast_to(np.asarray(lam, dtype=complex), (V.shape[1],))
    amp = np.broadcast_to(np.asarray(amplitude, dtype=complex), (V.shape[1],))
    V = V / np.abs(V).max(axis=0)
    x = lin.Z @ np.real(V @ amp)
    xd = lin.Z @ np.real(V @ (amp * lam))
    nn, N = sys.n_nodes, sys.n_elements
    full = np.zeros(3 * nn + 3 * N + nn)
    fulld = np.zeros_like(full)
    full[lin.free] = x
    fulld[lin.free] = xd
    t, td = _unflat(sys, jnp.asarray(full)), _unflat(sys, jnp.asarray(fulld))
    cfg = dd.retract(eq_state.config, Tangent(t.r, t.w, 0 * t.chi))
    kw = {}
    if sys.cyclic and sys.has_fluid:
        # the free fluid degree of freedom of a closed tube: keep the base state's flux
        v0, _ = project_velocity(sys, eq_state.config, eq_state.momentum, eq_state.t)
        kw["flow_speed"] = float(jnp.mean(v0.chi)) / float(sys.tube.area_law.A0)
    return initial_state(sys, position=cfg.r, quaternion=cfg.q, velocity=td.r,
                         angular_velocity=td.w, **kw)


@dataclasses.dataclass
class Critical:
    """Critical value ``value`` of a parameter, loss ``kind`` ('flutter' or 'divergence')
    and the angular frequency ``frequency`` (rad/s) of the critical mode; ``unresolved``:
    (value, growth rate 1/s, angular frequency rad/s) of the first scanned value up to the
    critical one at which a mode outside the resolved band grew, or ``None``."""

    value: float
    kind: str
    frequency: float
    unresolved: tuple | None = None


class SteadyStates:
    """The steady states of a family of systems ``make_system(x)`` met along a parameter
    sweep, each found from the one at the nearest value already solved (a warm start: one
    Newton solve, usually a single iteration) and, if that fails, by continuation from the
    reference shape in ``steps`` steps. ``eq(x)`` returns (system, Equilibrium)."""

    def __init__(self, make_system, steps: int = 1):
        self.make_system = make_system
        self.steps = int(steps)
        self._solved: dict[float, object] = {}

    def eq(self, x: float):
        s = self.make_system(x)
        if self._solved:
            near = min(self._solved, key=lambda v: abs(v - x))
            e = equilibrium(s, self._solved[near].state, steps=1, throw=False)
            if not e.converged:
                e = equilibrium(s, steps=self.steps)
        else:
            e = equilibrium(s, steps=self.steps)
        self._solved[float(x)] = e
        return s, e


#: Tolerances of the discrete model's stability margin (1/s): an eigenvalue counts as
#: neutral when Re λ ≤ ATOL + RTOL |λ| (round-off of a conservative block solved by the
#: companion matrix is ~1e-12 |λ|; :func:`flexitube.stability.critical.margin`).
ATOL, RTOL = 1e-9, 1e-10


def growing_outside_band(lin: LinearSystem, lam) -> complex | None:
    """The fastest-growing of the eigenvalues ``lam`` (1/s) above the band in which the
    grid decides stability (:func:`resolved`), or ``None`` if none of them grows beyond
    round-off (Re λ > ATOL + RTOL |λ|, the margin of :func:`critical_parameter`). Such a mode
    does not decide stability (docs/theory/discretisation.md §9); the analyses report it."""
    lam = np.asarray(lam)
    out = lam[~resolved(lin, lam)]
    out = out[out.real > ATOL + RTOL * np.abs(out)]
    if not out.size:
        return None
    return complex(out[int(np.argmax(out.real))])


def critical_parameter(make_system, lo: float, hi: float, *, n_scan: int = 8,
                       xtol: float = 1e-6, max_frequency: float | None = None,
                       equilibrium_steps: int = 1, metric: str = "growth",
                       states: SteadyStates | None = None,
                       resolved_only: bool = True) -> Critical | None:
    """First value from ``lo`` towards ``hi`` (either order) where the discrete system
    ``make_system(value)`` loses
    stability: ``n_scan`` equally spaced values, then the crossing located to ``xtol`` by
    :func:`flexitube.stability.critical.stability_map` (Brent's method on the least stable
    eigenvalue), each value's equilibrium warm-started from the nearest one solved
    (:class:`SteadyStates`). ``metric="growth"``: some Re λ crosses 0 (flutter or divergence
    of non-conservative systems); ``"stiffness"``: the smallest eigenvalue of the symmetric
    stiffness crosses 0 (divergence of conservative, e.g. supported, tubes — robust where the
    spectrum is neutral below the threshold). Returns ``None`` if stable over the whole
    interval, ``lo`` itself if already unstable there. ``states``: a :class:`SteadyStates` of
    the same ``make_system`` to share warm starts with earlier searches.

    ``resolved_only`` (default): only the modes in the band the grid resolves decide
    (:func:`resolved`; above it the damping rates are discretisation errors and can have
    either sign, docs/theory/discretisation.md §9); unresolved modes that grow at a scanned
    value are reported in :attr:`Critical.unresolved`."""
    from flexitube.stability.critical import stability_map

    states = SteadyStates(make_system, equilibrium_steps) if states is None else states
    lo, hi = float(lo), float(hi)
    # stability_map scans upwards: t ∈ [0, 1] runs from lo to hi, whichever is larger
    width = hi - lo

    unresolved = {}  # value → (growth, frequency) of the fastest growing unresolved mode
    judged = {}  # t → the eigenvalues λ that decide stability there (dense spectra)

    def omega(t):
        t = float(t)
        if t in judged:
            return -1j * judged[t]
        x = lo + t * width
        s, e = states.eq(x)
        lin = linearise(s, e)
        if metric == "stiffness":
            return np.array([1j * stiffness_margin(lin)])  # Im ω = κ_min
        lam, _, _ = spectrum(lin)
        ok = np.isfinite(lam)
        if max_frequency is not None:
            ok &= np.abs(lam) <= max_frequency
        if resolved_only:
            res = resolved(lin, lam)
            w = growing_outside_band(lin, lam[ok])
            if w is not None:
                unresolved[x] = (float(w.real), float(abs(w.imag)))
            ok &= res
        judged[t] = lam[ok]
        return -1j * lam[ok]  # e^{λt} = e^{iωt}: stable iff Im ω = −Re λ ≥ 0

    if width == 0:
        raise ValueError("critical_parameter: hi must differ from lo")
    du = 1.0 / max(n_scan - 1, 1)

    def search(tol):
        return stability_map(omega, 1.0, u_min=0.0, du=du, xtol=tol, atol=ATOL, rtol=RTOL,
                             refine_extrema=False, first_only=True)

    fine = xtol / abs(width)
    res = None
    if metric == "growth":
        res = _follow_crossing(states, lo, width, omega, judged, n_scan, fine,
                               max_frequency, resolved_only)
    if res is None:  # bisect on dense spectra (the scan's are reused)
        res = search(fine)
    if res.u_cr is None:
        return None
    xc = lo + float(res.u_cr) * width
    before = {x: v for x, v in unresolved.items() if (x - xc) * width <= 0}
    first = min(before, key=lambda x: (x - lo) * np.sign(width)) if before else None
    return Critical(xc, res.kind, float(res.omega_cr),
                    None if first is None else (first, *before[first]))


def _follow_crossing(states, lo, width, omega, judged, n_scan, xtol_t, max_frequency,
                     resolved_only):
    """The flutter crossing of :func:`critical_parameter` (t ∈ [0, 1], x = lo + t·width)
    by following the critical mode alone: the scan's dense spectra (``omega``, which fills
    ``judged`` with the eigenvalues that decide stability) up to the first unstable value
    b; the eigenvalue that grows there, followed by shift-invert (:func:`eigenvalues_near`,
    from the one at the nearest value followed), its real part's root in the last scan
    step located to ``xtol_t`` by Brent's method. Returns a stability-map-like result
    (``u_cr``, ``omega_cr``, ``kind``), or ``None`` where this does not apply (stable
    everywhere or unstable at t = 0, divergence, more than one mode growing at b, a jump
    between modes) and the caller bisects on dense spectra."""
    from scipy.optimize import brentq

    def grows(lam):
        return lam.real > ATOL + RTOL * np.abs(lam)

    a = b = None
    for t in np.linspace(0.0, 1.0, max(int(n_scan), 2)):
        omega(t)
        if np.any(grows(judged[float(t)])):
            b = float(t)
            break
        a = float(t)
    if a is None or b is None:
        return None
    g = judged[b][grows(judged[b])]
    lam_b = complex(g[int(np.argmax(g.real))])
    if abs(lam_b.imag) <= 1e-9 * max(1.0, abs(lam_b)):  # a real eigenvalue: divergence
        return None
    # every mode growing at b is the followed one (its conjugate, or its copy in a mirror
    # image block), so no other mode crossed in [a, b]
    if np.any(np.minimum(np.abs(g - lam_b), np.abs(g - lam_b.conjugate()))
              > 1e-6 * abs(lam_b)):
        return None
    followed = {b: lam_b}
    band = {}

    def f(t):
        t = float(t)
        if t not in followed:
            near = min(followed, key=lambda v: abs(v - t))
            s, e = states.eq(lo + t * width)
            lin = linearise(s, e)
            followed[t] = complex(eigenvalues_near(lin, followed[near], k=4)[0])
            band[t] = lin.omega_resolved
        return followed[t].real

    fa, fb = f(a), f(b)
    if not fa <= 0.0 < fb:
        return None
    tc = brentq(f, a, b, xtol=xtol_t, rtol=4 * np.finfo(float).eps)
    f(tc)
    lam_c = followed[tc]
    w = abs(lam_c.imag)
    # a true crossing, not a jump between two modes: Re λ at the root is what its slope
    # over the scan step times the tolerance allows
    slope = (fb - fa) / (b - a)
    if abs(lam_c.real) > 4 * slope * xtol_t + ATOL + RTOL * abs(lam_c):
        return None
    if resolved_only and w > band.get(tc, np.inf):
        return None
    if max_frequency is not None and abs(lam_c) > max_frequency:
        return None
    return types.SimpleNamespace(u_cr=tc, omega_cr=w, kind="flutter")


def critical_flow_speed(sys: TubeSystem, u_max: float, *, u_min: float = 0.0, **kw):
    """Inflow speed (m/s) in [u_min, u_max] at which ``sys`` loses stability (see
    :func:`critical_parameter`)."""
    return critical_parameter(lambda u: sys.with_flow_speed(u), u_min, u_max, **kw)
