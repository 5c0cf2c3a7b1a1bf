"""Linearisation of the geometrically exact model about a straight tube with uniform flow.

The continuous model is the Lagrangian density of :mod:`flexitube.model.lagrangian`, written
here as a first-order field theory in eight spatial fields of (s, t) (model.md §2.7, extended
to 3-D)::

    φ = (r₁, r₂, r₃, ϑ₁, ϑ₂, ϑ₃, ψ, μ)

r the centre line (m), ϑ the rotation vector of the frame, Λ = exp(ϑ̂) (to the second order
that the expansion needs), ψ the back-to-labels
map of the fluid (m; u = −ψ_t/ψ_s, Q = Q̄ ψ_s) and μ the pressure multiplier (Pa, μ = −p).
The body-frame strains follow: Ω̂ = ΛᵀΛ_s, ω̂ = ΛᵀΛ_t, Γ = Λᵀr_s, γ = Λᵀr_t.

Base state (docs/theory/geometric.md §1): r = (1 + ε₀) s E1, Λ = I, ψ = s − u₀ t, μ = −p₀,
uniform; ε₀ = T/EA from the wall tension T. It solves the field equations of an infinite tube
for any (u₀, p₀, T). The second-order expansion of ℒ about it is the quadratic Lagrangian

    ℒ₂ = ½ zᵀ H z,    z = (φ, φ_s, φ_t),

with H the 24 × 24 Hessian of ℒ obtained by automatic differentiation; its constant
coefficients define every linear equation used in :mod:`~flexitube.stability.dispersion` and
:mod:`~flexitube.stability.geometric`. Nothing of the linear theory is written by hand.

The linearised Euler–Lagrange equations of ℒ₂ for a perturbation φ(s) e^{λt} read

    [H_qq + (H_qs − H_sq) ∂_s − H_ss ∂_s²] + λ [(H_qt − H_tq) − (H_st + H_ts) ∂_s] − λ² H_tt = 0

(with H_sq = H_qsᵀ, etc.); :class:`LinearOperator` stores these six coefficient matrices.
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np

from flexitube._jax import jnp
from flexitube.errors import ParameterError
from flexitube.model.lagrangian import (
    internal_force_and_moment,
    lagrangian_density,
    tube_volume_density,
)
from flexitube.model.rotations import hat, vee
from flexitube.model.tube import Tube

FIELDS = ("r1", "r2", "r3", "theta1", "theta2", "theta3", "psi", "mu")
"""Names of the eight linearised fields, in order."""

N_FIELDS = len(FIELDS)
PSI, MU = 6, 7


@dataclasses.dataclass(frozen=True)
class BaseState:
    """Straight, uniformly stretched tube with uniform flow and pressure (SI).

    * ``flow_speed`` -- u₀, fluid speed relative to the tube in reference arc length per
      second (m/s of reference length); the physical relative speed is u₀ (1 + ε₀).
    * ``pressure`` -- p₀, uniform gauge pressure, Pa (μ₀ = −p₀).
    * ``tension`` -- T = ∂F/∂Γ₁, the elastic (wall) tension, N; ε₀ = T/EA.

    The total axial force is n₁ = T − p₀ ∂(A|Γ|)/∂Γ₁ (the wall tension minus the pressure
    thrust, Païdoussis' T − p̄A): :func:`axial_force` evaluates it.
    """

    flow_speed: float = 0.0
    pressure: float = 0.0
    tension: float = 0.0


def _stretch(tube: Tube, base: BaseState):
    return base.tension / tube.shear_stiffness[0]


def _base_fields(tube: Tube, base: BaseState):
    """Values of (φ, φ_s, φ_t) on the base state and the label density Q̄ (m²)."""
    eps0 = _stretch(tube, base)
    phi = jnp.zeros(N_FIELDS).at[MU].set(-base.pressure)
    phi_s = jnp.zeros(N_FIELDS).at[0].set(1.0 + eps0).at[PSI].set(1.0)
    phi_t = jnp.zeros(N_FIELDS).at[PSI].set(-base.flow_speed)
    Gamma0 = jnp.array([1.0 + eps0, 0.0, 0.0])
    Qbar = tube_volume_density(tube, jnp.zeros(3), Gamma0)
    return phi, phi_s, phi_t, Qbar


def _frame_strains(theta, theta_d):
    """Λ(ϑ) and the body-frame rate (ΛᵀΛ')^∨ along the derivative ϑ'.

    Λ = I + ϑ̂ + ½ϑ̂² equals exp(ϑ̂) up to O(|ϑ|³): only the second-order expansion of ℒ about
    ϑ = 0 is ever taken, for which this is exact, and it keeps the autodiff graph (and the
    compile time of the Hessian) far smaller than the Rodrigues formula.
    """
    K, Kd = hat(theta), hat(theta_d)
    Lam = jnp.eye(3) + K + 0.5 * (K @ K)
    dLam = Kd + 0.5 * (Kd @ K + K @ Kd)
    return Lam, vee(Lam.T @ dLam)


def field_density(tube: Tube, Qbar, phi, phi_s, phi_t):
    """ℒ(φ, φ_s, φ_t), J/m: the model's Lagrangian density in the fields of this module."""
    Lam, Omega = _frame_strains(phi[3:6], phi_s[3:6])
    _, omega = _frame_strains(phi[3:6], phi_t[3:6])
    Gamma = Lam.T @ phi_s[0:3]
    gamma = Lam.T @ phi_t[0:3]
    Q = Qbar * phi_s[PSI]
    u = -phi_t[PSI] / phi_s[PSI]
    return lagrangian_density(tube, omega, gamma, Omega, Gamma, u, Q, phi[MU])


def spatial_force_and_moment(tube: Tube, phi, phi_s):
    """Spatial internal force Λn (N) and couple Λm (N m) at a section (model.md §1)."""
    Lam, Omega = _frame_strains(phi[3:6], phi_s[3:6])
    Gamma = Lam.T @ phi_s[0:3]
    n, m = internal_force_and_moment(tube, Omega, Gamma, phi[MU])
    return jnp.concatenate([Lam @ n, Lam @ m])


def axial_force(tube: Tube, base: BaseState) -> float:
    """Total axial force n₁ of the base state, N (wall tension minus pressure thrust)."""
    phi, phi_s, _, _ = _base_fields(tube, base)
    return float(spatial_force_and_moment(tube, phi, phi_s)[0])


def force_free_base_state(tube: Tube, flow_speed: float, pressure: float) -> BaseState:
    """The base state with flow speed u₀ (m/s) and gauge pressure p₀ (Pa) whose total axial
    force vanishes, n₁ = T − p₀ ∂(A|Γ|)/∂Γ₁ = 0 (:func:`axial_force`): a tube with a free,
    discharging end, whose wall tension T (N) balances the pressure thrust.

    n₁ depends on T only through the stretch ε₀ = T/EA inside ∂(A|Γ|)/∂Γ₁, so the fixed-point
    iteration T ← T − n₁(T) contracts (factor ≈ p₀|∂²(A|Γ|)/∂Γ₁²|/EA ≪ 1).
    """
    base = BaseState(flow_speed, pressure, 0.0)
    for _ in range(100):
        n1 = axial_force(tube, base)
        base = BaseState(flow_speed, pressure, base.tension - n1)
        if abs(n1) <= 1e-13 * max(abs(base.tension), 1e-300):
            return base
    raise ParameterError("pressure", "must leave a stretched base state with zero axial "
                         "force (the tension iteration did not converge)", pressure)


@dataclasses.dataclass(frozen=True)
class LinearOperator:
    """Constant coefficients of the linearised field equations (module docstring).

    Each field is an (8, 8) NumPy array, rows = equations (Euler–Lagrange expression of the
    field of the same index; row μ is the linearised constraint), columns = fields:

    * ``K0``, ``K1``, ``K2`` -- coefficients of φ, ∂_sφ, ∂_s²φ (no time derivative),
    * ``C0``, ``C1`` -- coefficients of λφ, λ∂_sφ,
    * ``M0`` -- coefficient of λ²φ.

    ``bc_value`` and ``bc_slope`` (6, 8): the linearised spatial (force, moment) at a section
    as a function of φ and ∂_sφ there, minus its base value (natural boundary conditions).
    """

    K0: np.ndarray
    K1: np.ndarray
    K2: np.ndarray
    C0: np.ndarray
    C1: np.ndarray
    M0: np.ndarray
    bc_value: np.ndarray
    bc_slope: np.ndarray

    def symbol(self, k: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(P0, P1, P2) with P(λ) = P0 + λP1 + λ²P2 for φ ∝ exp(iks + λt), k in 1/m."""
        ik = 1j * k
        P0 = self.K0 + ik * self.K1 + ik**2 * self.K2
        P1 = self.C0 + ik * self.C1
        return P0, P1, self.M0.astype(complex)

    def blocks(self) -> list[tuple[int, ...]]:
        """Groups of fields that are coupled (connected components of the coefficient graph).

        About a straight tube these are the two transverse planes (r₂, ϑ₃) and (r₃, ϑ₂),
        the longitudinal/fluid block (r₁, ψ, μ) and torsion (ϑ₁) -- found, not assumed.
        """
        pattern = sum(
            np.abs(a) + np.abs(a).T
            for a in (self.K0, self.K1, self.K2, self.C0, self.C1, self.M0)
        )
        scale = np.max(pattern)
        adj = pattern > 1e-13 * scale
        for a in (self.bc_value, self.bc_slope):
            # natural BC rows couple field i (row: force/moment component) with field j
            rows = np.abs(a) > 1e-13 * max(np.max(np.abs(a)), 1e-300)
            for i in range(6):
                for j in np.nonzero(rows[i])[0]:
                    adj[i, j] = adj[j, i] = True
        seen: set[int] = set()
        groups = []
        for start in range(N_FIELDS):
            if start in seen:
                continue
            stack, comp = [start], set()
            while stack:
                i = stack.pop()
                if i in comp:
                    continue
                comp.add(i)
                stack.extend(int(j) for j in np.nonzero(adj[i])[0] if j not in comp)
            seen |= comp
            groups.append(tuple(sorted(comp)))
        return groups


@jax.jit
def _hessians(tube: Tube, phi, phi_s, phi_t, Qbar):
    def dens(z):
        return field_density(
            tube, Qbar, phi + z[0:N_FIELDS], phi_s + z[N_FIELDS : 2 * N_FIELDS],
            phi_t + z[2 * N_FIELDS :],
        )

    H = jax.jacfwd(jax.jacfwd(dens))(jnp.zeros(3 * N_FIELDS))

    def bc(z):
        return spatial_force_and_moment(tube, phi + z[:N_FIELDS], phi_s + z[N_FIELDS:])

    J = jax.jacfwd(bc)(jnp.zeros(2 * N_FIELDS))
    return H, J


def linear_operator(tube: Tube, base: BaseState) -> LinearOperator:
    """Coefficients of the linearised equations about ``base`` by autodiff of ℒ (SI).

    Requires a straight reference shape (zero natural curvature) and positive fluid density
    if there is flow.
    """
    if float(jnp.max(jnp.abs(tube.natural_curvature))) != 0.0:
        raise ParameterError(
            "natural_curvature", "must be 0 for the straight-tube linearisation",
            list(map(float, tube.natural_curvature)),
        )
    phi, phi_s, phi_t, Qbar = _base_fields(tube, base)
    H, J = _hessians(tube, phi, phi_s, phi_t, Qbar)
    H = np.asarray(H)
    n = N_FIELDS
    q, s, t = slice(0, n), slice(n, 2 * n), slice(2 * n, 3 * n)
    Hqq, Hqs, Hqt = H[q, q], H[q, s], H[q, t]
    Hss, Hst, Htt = H[s, s], H[s, t], H[t, t]
    J = np.asarray(J)
    return LinearOperator(
        K0=Hqq,
        K1=Hqs - Hqs.T,
        K2=-Hss,
        C0=Hqt - Hqt.T,
        C1=-(Hst + Hst.T),
        M0=-Htt,
        bc_value=J[:, :n],
        bc_slope=J[:, n:],
    )
