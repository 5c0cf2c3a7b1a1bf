"""Finite-length linear stability of the geometrically exact tube (shear, stretch, rotary
inertia, base pressure, prestress, cross-section law).

The linear field equations about the straight base state come from autodiff of the model's
Lagrangian density (:mod:`flexitube.stability.linearisation`). They are discretised by
Chebyshev collocation on s ∈ [0, L] (nodes of :mod:`flexitube.stability.chebyshev`), each
block of coupled fields separately, with boundary conditions by row replacement
(docs/theory/geometric.md §4):

* clamped: r = 0, ϑ = 0;  pinned: r = 0, ϑ₁ = 0, spatial moment m₂ = m₃ = 0;
  free: spatial force and moment perturbations n = m = 0 (the base axial force is carried as
  a dead end load). Natural conditions are the linearisation, by autodiff, of the nonlinear
  n = Λ(∂F/∂Γ + μ∂(A|Γ|)/∂Γ), m = Λ(∂F/∂Ω + μ∂(A|Γ|)/∂Ω).
* fluid: prescribed inflow flux at s = 0 (ψ_t(0, t) given, so Ψ(0) = 0) and outlet pressure
  at s = L (μ(L) = −p₀, so the perturbation vanishes) -- the open system of model.md §2.8.

Eigenvalues are returned in Païdoussis' convention: perturbations ∝ exp(iωt), **stable ⇔
Im ω > 0**, ω in rad/s (dimensionless when the tube is built by
:func:`flexitube.stability.groups.dimensionless_tube`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from flexitube.errors import ParameterError, check_range
from flexitube.model.tube import Tube
from flexitube.stability import chebyshev
from flexitube.stability.dispersion import BLOCK_NAMES
from flexitube.stability.linearisation import MU, PSI, BaseState, LinearOperator, linear_operator
from flexitube.stability.pencil import polyeig

END_TYPES = ("clamped", "pinned", "free")
BOUNDARY_CONDITIONS = ("clamped-free", "pinned-pinned", "clamped-clamped", "clamped-pinned")

# Conditions at one end: kinematic fields set to zero, and natural conditions given as indices
# c of the spatial (n1, n2, n3, m1, m2, m3) perturbation; condition c replaces the equation
# of field c (r_c for forces, ϑ_{c-3} for moments), which is where its row lives.
_KINEMATIC = {"clamped": (0, 1, 2, 3, 4, 5), "pinned": (0, 1, 2, 3), "free": ()}
_NATURAL = {"clamped": (), "pinned": (4, 5), "free": (0, 1, 2, 3, 4, 5)}


def parse_bc(bc: str) -> tuple[str, str]:
    """'clamped-free' → ('clamped', 'free'); ParameterError for anything else."""
    if bc not in BOUNDARY_CONDITIONS:
        raise ParameterError("bc", f"must be one of {', '.join(BOUNDARY_CONDITIONS)}", bc)
    left, right = bc.split("-")
    return left, right


@dataclasses.dataclass(frozen=True)
class FiniteSpectrum:
    """Eigenvalues and modes of a finite tube, one block.

    * ``omega`` -- complex ω (rad/s), exp(iωt), stable ⇔ Im ω > 0, sorted by |ω|.
    * ``modes`` -- (n_fields, N+1, n_modes) complex mode shapes at the nodes ``s`` (m),
      fields in the order ``fields`` (names of :data:`flexitube.stability.linearisation.FIELDS`).
    """

    block: str
    fields: tuple[str, ...]
    s: np.ndarray
    omega: np.ndarray
    modes: np.ndarray | None


def _assemble(op: LinearOperator, fields, length: float, n: int, left: str, right: str):
    """Collocation matrices (P0, P1, P2) of one block with boundary rows replaced."""
    nf, m = len(fields), n + 1
    D1, D2 = chebyshev.diff_matrices(n, 2)
    D1, D2 = D1 / length, D2 / length**2
    eye = np.eye(m)
    P0 = np.zeros((nf * m, nf * m))
    P1 = np.zeros_like(P0)
    P2 = np.zeros_like(P0)
    for a, i in enumerate(fields):
        for b, j in enumerate(fields):
            rows, cols = slice(a * m, (a + 1) * m), slice(b * m, (b + 1) * m)
            P0[rows, cols] = op.K0[i, j] * eye + op.K1[i, j] * D1 + op.K2[i, j] * D2
            P1[rows, cols] = op.C0[i, j] * eye + op.C1[i, j] * D1
            P2[rows, cols] = op.M0[i, j] * eye
    local = {f: a for a, f in enumerate(fields)}

    def replace(row, p0_row):
        P0[row] = p0_row
        P1[row] = 0.0
        P2[row] = 0.0

    for end, node in ((left, 0), (right, n)):
        for f in _KINEMATIC[end]:
            if f in local:
                r = np.zeros(nf * m)
                r[local[f] * m + node] = 1.0
                replace(local[f] * m + node, r)
        for c in _NATURAL[end]:
            if c in local:
                r = np.zeros(nf * m)
                for b, j in enumerate(fields):
                    r[b * m : (b + 1) * m] = (op.bc_value[c, j] * eye[node]
                                              + op.bc_slope[c, j] * D1[node])
                replace(local[c] * m + node, r)
    if PSI in local and MU in local:
        # inflow flux prescribed: Ψ(0) = 0 replaces the constraint row at the inlet;
        # outlet pressure prescribed: μ(L) perturbation = 0 replaces the fluid row there.
        r = np.zeros(nf * m)
        r[local[PSI] * m] = 1.0
        replace(local[MU] * m, r)
        r = np.zeros(nf * m)
        r[local[MU] * m + n] = 1.0
        replace(local[PSI] * m + n, r)
    # Equilibrate rows: stiff shear/axial terms (σ → ∞ in the classical limit) would otherwise
    # dominate the norm of the pencil and the QZ backward error (eigenvalues are invariant).
    w = np.maximum(np.max(np.abs(P0), axis=1), np.max(np.abs(P2), axis=1))
    w = 1.0 / np.where(w > 0, w, 1.0)
    return P0 * w[:, None], P1 * w[:, None], P2 * w[:, None]


def _blocks_needed(op: LinearOperator, blocks) -> list[tuple[int, ...]]:
    found = {BLOCK_NAMES.get(f, str(f)): f for f in op.blocks()}
    if blocks is None:
        blocks = ["transverse", "longitudinal", "torsion"]
        # the second transverse plane only differs for an anisotropic section
        if not np.allclose(_plane_coefficients(op, found["transverse"]),
                           _plane_coefficients(op, found["transverse-2"])):
            blocks.append("transverse-2")
    out = []
    for b in blocks:
        if b not in found:
            raise ParameterError("block", f"must be one of {sorted(found)}", b)
        out.append(found[b])
    return out


def _plane_coefficients(op: LinearOperator, fields):
    idx = np.ix_(fields, fields)
    return np.abs(np.stack([a[idx] for a in (op.K0, op.K1, op.K2, op.C0, op.C1, op.M0)]))


def finite_spectrum(tube: Tube, length: float, base: BaseState, bc: str = "clamped-free",
                    *, resolution: int = 40, block: str = "transverse",
                    modes: bool = False) -> FiniteSpectrum:
    """Eigenvalues (and mode shapes) of one block of a finite tube (docs/theory/geometric.md §4).

    ``tube`` SI properties, ``length`` L (m), ``base`` base state (SI), ``bc`` one of
    :data:`BOUNDARY_CONDITIONS`, ``resolution`` Chebyshev degree N, ``block`` as in
    :func:`flexitube.stability.dispersion.dispersion`. Eigenvalues with |ω| beyond what the
    grid resolves are kept; use :func:`physical_omega` for a filtered, converged set.
    """
    length = check_range("length", length, 0.0, None, lo_open=True)
    left, right = parse_bc(bc)
    op = linear_operator(tube, base)
    (fields,) = _blocks_needed(op, [block])
    P0, P1, P2 = _assemble(op, fields, length, int(resolution), left, right)
    out = polyeig(P0, P1, P2, vectors=modes)
    lam, vec = out if modes else (out, None)
    omega = -1j * lam  # exp(λt) = exp(iωt)
    order = np.argsort(np.abs(omega))
    from flexitube.stability.linearisation import FIELDS

    shapes = None
    if vec is not None:
        shapes = vec[:, order].reshape(len(fields), resolution + 1, -1)
    return FiniteSpectrum(
        block=block,
        fields=tuple(FIELDS[f] for f in fields),
        s=length * chebyshev.nodes(int(resolution)),
        omega=omega[order],
        modes=shapes,
    )


def _converged(op, fields, length, n, left, right, n_modes, rtol):
    """Converged lowest eigenvalues of one block (see :func:`physical_omega`)."""
    w1 = -1j * polyeig(*_assemble(op, fields, length, n, left, right))
    if len(w1) == 0:
        return w1
    w2 = -1j * polyeig(*_assemble(op, fields, length, n + n // 2, left, right))
    w1 = w1[np.argsort(np.abs(w1))]
    # absolute floor of the convergence test: the scale of the block's lowest few modes, so a
    # mode passing through ω = 0 (divergence) is judged absolutely, not relative to itself;
    # bounded below by 0.1 × the block's wave frequency (stiffness/inertia)^{1/2}/L, because
    # at a change of type of the operator (e.g. axial divergence, §4 of the theory page) all
    # modes accumulate at ω = 0 and converge only to ~1e-5 there
    idx = np.ix_(fields, fields)
    wave = np.sqrt(np.max(np.abs(op.K2[idx])) / max(np.max(np.abs(op.M0[idx])), 1e-300))
    floor = max(float(np.max(np.abs(w1[:8]))), 0.1 * wave / length, 1e-300)
    err = np.array([np.min(np.abs(w2 - w)) if len(w2) else np.inf for w in w1])
    good = err <= rtol * np.maximum(np.abs(w1), floor)
    w1, err = w1[good][:n_modes], err[good][:n_modes]
    # round-off, growing with the stiffness contrast σ_s = k'GA L²/EI, must not make an
    # exactly neutral mode (supported pipe below divergence) look (un)stable; the noise level
    # is the larger of the mode's own resolution-change error and the block's median one
    noise = np.maximum(err, np.median(err) if len(err) else 0.0)
    return np.where(np.abs(w1.imag) <= 10.0 * noise, w1.real + 0j, w1)


class FiniteTube:
    """A finite tube of the geometric model: its linear spectrum as a function of the base.

    ``tube`` (SI), ``length`` L (m), ``bc`` one of :data:`BOUNDARY_CONDITIONS`,
    ``resolution`` Chebyshev degree N, ``blocks`` (default: transverse, longitudinal, torsion,
    plus the second transverse plane for an anisotropic section), ``n_modes`` eigenvalues
    kept per block, ``rtol`` the convergence filter of :meth:`physical_omega`.

    Blocks whose coefficients do not change between calls (torsion, and the longitudinal
    block of a constant-area tube, are flow-independent) are solved once and cached.
    """

    def __init__(self, tube: Tube, length: float, bc: str = "clamped-free", *,
                 resolution: int = 40, blocks=None, n_modes: int = 16, rtol: float = 1e-5):
        self.tube = tube
        self.length = check_range("length", length, 0.0, None, lo_open=True)
        self.bc = bc
        self.left, self.right = parse_bc(bc)
        self.resolution = int(check_range("resolution", resolution, 8, 400))
        self.blocks = blocks
        self.n_modes = int(n_modes)
        self.rtol = float(rtol)
        self._cache: dict = {}
        self._ops: dict = {}

    def operator(self, base: BaseState) -> LinearOperator:
        """Linear operator at ``base``; exact quadratic interpolation in the flow speed.

        ℒ is a quadratic polynomial in ψ_t, so every coefficient of the linear operator is a
        quadratic polynomial in u₀: three autodiff evaluations per (p₀, T) serve all u₀.
        """
        key = (float(base.pressure), float(base.tension))
        if key not in self._ops:
            ops = [linear_operator(self.tube, dataclasses.replace(base, flow_speed=v))
                   for v in (-1.0, 0.0, 1.0)]
            self._ops[key] = ops
        om, o0, op_ = self._ops[key]
        u = float(base.flow_speed)
        # Lagrange basis on {-1, 0, 1}
        wm, w0, wp = 0.5 * u * (u - 1.0), 1.0 - u * u, 0.5 * u * (u + 1.0)
        return LinearOperator(**{
            f.name: wm * getattr(om, f.name) + w0 * getattr(o0, f.name) + wp * getattr(op_, f.name)
            for f in dataclasses.fields(LinearOperator)
        })

    def physical_omega(self, base: BaseState) -> np.ndarray:
        """The lowest converged eigenvalues ω (rad/s, exp(iωt), stable ⇔ Im ω > 0).

        For each block the eigenvalues at resolution N are sorted by |ω|; the first
        ``n_modes`` that reappear at resolution N + N/2 within ``rtol`` × max(|ω|, |ω₁|)
        are kept (ω₁ the lowest nonzero one): spurious collocation modes do not converge and
        are dropped. A mode whose |Im ω| is within 10 × that resolution-change error is
        reported as exactly neutral, so round-off cannot fake a (de)stabilisation.
        """
        op = self.operator(base)
        out = []
        for fields in _blocks_needed(op, self.blocks):
            key = (fields, _plane_coefficients(op, fields).tobytes(),
                   op.bc_value[:, fields].tobytes(), op.bc_slope[:, fields].tobytes())
            if key not in self._cache:
                if len(self._cache) > 64:
                    self._cache.clear()
                self._cache[key] = _converged(op, fields, self.length, self.resolution,
                                              self.left, self.right, self.n_modes, self.rtol)
            out.extend(self._cache[key])
        return np.array(out, dtype=complex)


def physical_omega(tube: Tube, length: float, base: BaseState, bc: str = "clamped-free", *,
                   resolution: int = 40, blocks=None, n_modes: int = 16,
                   rtol: float = 1e-5) -> np.ndarray:
    """Converged lowest eigenvalues ω of all blocks; see :meth:`FiniteTube.physical_omega`."""
    return FiniteTube(tube, length, bc, resolution=resolution, blocks=blocks,
                      n_modes=n_modes, rtol=rtol).physical_omega(base)


def spectrum_function(tube: Tube, length: float, bc: str = "clamped-free", *,
                      pressure: float = 0.0, tension: float = 0.0, resolution: int = 40,
                      blocks=None, n_modes: int = 16):
    """``spectrum(U)``: physical ω (rad/s, exp(iωt)) at reference flow speed U (m/s).

    The callable honours the contract of :mod:`flexitube.stability.critical`; ``pressure``
    p₀ (Pa) and wall ``tension`` T (N) define the base state together with U.
    """
    model = FiniteTube(tube, length, bc, resolution=resolution, blocks=blocks,
                       n_modes=n_modes)

    def spectrum(U: float) -> np.ndarray:
        return model.physical_omega(BaseState(flow_speed=float(U), pressure=pressure,
                                              tension=tension))

    return spectrum


def stability(tube: Tube, length: float, bc: str = "clamped-free", *, u_max: float,
              pressure: float = 0.0, tension: float = 0.0, resolution: int = 40,
              du: float | None = None, blocks=None, xtol: float = 1e-10):
    """Critical flow speed (m/s), kind, frequency (rad/s) and stability windows up to ``u_max``.

    Returns a :class:`flexitube.stability.critical.StabilityMap` in SI units for the
    geometric model of ``tube`` (SI) of length ``length`` (m); ``du`` is the scan step in
    m/s (default u_max/200); see :func:`spectrum_function` for the other parameters.
    """
    from flexitube.stability.critical import stability_map

    u_max = check_range("u_max", u_max, 0.0, None, lo_open=True)
    spec = spectrum_function(tube, length, bc, pressure=pressure, tension=tension,
                             resolution=resolution, blocks=blocks)
    return stability_map(spec, u_max, du=du or u_max / 200.0, xtol=xtol)


def dimensionless_spectrum_function(beta: float, bc: str = "clamped-free", *, shear: float,
                                    axial: float, rotary_inertia: float,
                                    a_stretch: float = 0.0, a_curvature: float = 0.0,
                                    pressure: float = 0.0, tension: float = 0.0,
                                    resolution: int = 40, blocks=None):
    """``spectrum(u)`` in Païdoussis' groups (u, ω dimensionless; validation.md conventions).

    Tube groups as in :func:`flexitube.stability.groups.dimensionless_tube`; ``pressure`` Π
    and ``tension`` Γ_T as in :func:`flexitube.stability.groups.dimensionless_base`.
    """
    from flexitube.stability.groups import dimensionless_base, dimensionless_tube

    tube = dimensionless_tube(beta, shear=shear, axial=axial, rotary_inertia=rotary_inertia,
                              a_stretch=a_stretch, a_curvature=a_curvature)
    model = FiniteTube(tube, 1.0, bc, resolution=resolution, blocks=blocks)

    def spectrum(u: float) -> np.ndarray:
        return model.physical_omega(dimensionless_base(beta, u, pressure=pressure,
                                                       tension=tension))

    return spectrum


def dimensionless_stability(beta: float, bc: str = "clamped-free", *, u_max: float = 20.0,
                            du: float = 0.1, xtol: float = 1e-10, **groups):
    """Stability map in Païdoussis' groups; ``groups`` as in
    :func:`dimensionless_spectrum_function`. Returns a
    :class:`~flexitube.stability.critical.StabilityMap` (u, ω dimensionless).
    """
    from flexitube.stability.critical import stability_map

    u_max = check_range("u_max", u_max, 0.0, None, lo_open=True)
    spec = dimensionless_spectrum_function(beta, bc, **groups)
    return stability_map(spec, u_max, du=du, xtol=xtol)


#: Default dimensionless groups of the geometric model on the command line: the rubber garden
#: hose of model.md §7F (r_i = 8 mm, r_o = 11 mm, E = 3 MPa, ν = 0.5, L = 1 m), where
#: σ_s = k'GA L²/EI ≈ 3.6e3, σ_a = EA L²/EI ≈ 2.16e4, j = 𝕀/((m+M)L²) ≈ 2.4e-5.
CLI_DEFAULTS = {"shear": 3.6e3, "axial": 2.16e4, "rotary_inertia": 2.4e-5,
                "a_stretch": 0.0, "a_curvature": 0.0}

_UNSUPPORTED = ("gamma", "alpha", "sigma", "foundation", "end_mass", "end_spring")


def cli_spectrum_function(opts: dict):
    """``spectrum(u)`` for ``flexitube stability critical --model geometric`` (Païdoussis u).

    ``opts`` holds the parsed CLI options: ``bc``, ``beta``, ``tension`` Γ_T, ``pressure`` Π,
    ``resolution`` (None: 40) and the geometric groups of :data:`CLI_DEFAULTS`. Gravity,
    damping, foundation and end masses/springs belong to the classical model only.
    """
    for name in _UNSUPPORTED:
        if float(opts.get(name) or 0.0) != 0.0:
            flag = "--" + name.replace("_", "-")
            raise ParameterError(flag, "must be 0 with --model geometric (classical model only)",
                                 opts[name])
    groups = {k: float(opts[k]) if opts.get(k) is not None else v
              for k, v in CLI_DEFAULTS.items()}
    if opts.get("resolution") is None:
        opts["resolution"] = 40
    return dimensionless_spectrum_function(
        float(opts["beta"]), opts["bc"], pressure=float(opts.get("pressure") or 0.0),
        tension=float(opts.get("tension") or 0.0), resolution=int(opts["resolution"]), **groups)
