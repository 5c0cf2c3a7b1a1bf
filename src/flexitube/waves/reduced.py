"""Reduced travelling-wave equations, derived from the model's Lagrangian density.

Ansatz (docs/theory/waves.md §1; model.md §5.1): every body-frame field depends on
ξ = s − c t only, with ω = −cΩ and γ = −cΓ, i.e. r(s, t) = R(ξ), Λ(s, t) = Λ(ξ): the shape is
fixed in space and the wall material slides along it at reference speed c. The fluid moves at
u − c = w relative to the shape (reference length per time).

First integrals (waves.md §2, each the flux-minus-c-density of a conservation law of ℒ):

* mass      Q w = m0                                     (m³/s)
* Bernoulli μ − ½ρ w²|Γ|² = −P_B,  i.e. p + ½ρ|v|² = P_B  (Pa)
* force     n = T Λ Γ + N,  T = m_t c² + ρ m0²/Q,  N const  (N, spatial)
* moment    Λ 𝔪 + r × N = M,  𝔪 = m − c² 𝕀 Ω             (N m, spatial)
* energy    f_E − c e = H                                 (W)

Given the frame (hence Λᵀ N) and 𝔪, the constitutive laws n(Ω, Γ, μ), m(Ω, Γ, μ) of
:func:`flexitube.model.lagrangian.internal_force_and_moment` (with μ, T from the mass and
Bernoulli integrals) are algebraic equations for the strains (Ω, Γ); the remaining equations
are the ODEs R' = ΛΓ, Λ' = Λ Ω̂, 𝔪' = −Ω × 𝔪 − Γ × Λᵀ N (waves.md (2.6)). Everything here is
written with ``jax.numpy`` and evaluates the model functions only; Jacobians come from autodiff.

Planar waves bend about E3: Ω = (0, 0, κ), Γ = (Γ1, Γ2, 0), Λ = R_z(θ); the state is
z = (x, y, θ, 𝔪₃) and the unknown strains a = (κ, Γ1, Γ2) (a = (κ,) for an inextensible,
unshearable tube, Γ ≡ E1, where n becomes a reaction).
"""

from __future__ import annotations

import dataclasses
from functools import partial

import jax

from flexitube._jax import jnp
from flexitube.model.lagrangian import (
    flow_area,
    internal_force_and_moment,
    lagrangian_density,
    tube_volume_density,
)

E1 = jnp.array([1.0, 0.0, 0.0])


@partial(jax.tree_util.register_dataclass, data_fields=["c", "m0", "PB"], meta_fields=[])
@dataclasses.dataclass(frozen=True)
class WaveConstants:
    """The scalar constants of a travelling wave (waves.md §2).

    * ``c`` -- wave speed: the shape moves at reference speed c along the material, m/s.
    * ``m0`` -- volume flux through a section fixed to the shape, Q (u − c), m³/s.
    * ``PB`` -- Bernoulli constant (total head) p + ½ρ|v|², Pa.
    """

    c: float
    m0: float
    PB: float


def flow_fields(tube, k: WaveConstants, Omega, Gamma):
    """Fluid fields from the mass and Bernoulli integrals at strains (Ω, Γ) (waves.md (2.1)–(2.2)).

    Returns ``(Q, w, mu, T)``: volume per reference length Q = A|Γ| (m²), relative speed
    w = u − c = m0/Q (m/s), multiplier μ = ½ρw²|Γ|² − P_B = −p (Pa) and sliding tension
    T = m_t c² + ρ m0 w (N).
    """
    Q = tube_volume_density(tube, Omega, Gamma)
    w = k.m0 / Q
    lam2 = jnp.sum(Gamma * Gamma, axis=-1)
    mu = 0.5 * tube.fluid_density * w * w * lam2 - k.PB
    T = tube.mass_per_length * k.c**2 + tube.fluid_density * k.m0 * w
    return Q, w, mu, T


def constitutive_residual(tube, k: WaveConstants, Omega, Gamma, mm, Nb):
    """Residuals of the force and moment integrals in the body frame (waves.md (2.4)–(2.5)).

    ``mm`` is 𝔪 = m − c²𝕀Ω (N m) and ``Nb`` = Λᵀ N (N), both body components. Returns
    ``(r_m, r_n)`` with r_m = m − c²𝕀Ω − 𝔪 and r_n = n − TΓ − Λᵀ N, where n, m come from
    :func:`~flexitube.model.lagrangian.internal_force_and_moment` at μ of the Bernoulli integral.
    """
    _, _, mu, T = flow_fields(tube, k, Omega, Gamma)
    n, m = internal_force_and_moment(tube, Omega, Gamma, mu)
    r_m = m - k.c**2 * tube.rotary_inertia * Omega - mm
    r_n = n - T * Gamma - Nb
    return r_m, r_n


# --------------------------------------------------------------------------------------------
# planar reduction


def rot2(theta):
    """2×2 rotation matrix R(θ) (body → spatial), θ in rad."""
    c, s = jnp.cos(theta), jnp.sin(theta)
    return jnp.array([[c, -s], [s, c]])


def planar_strain_vectors(a, inextensible: bool):
    """(Ω, Γ) 3-vectors from the planar unknowns a = (κ, Γ1, Γ2) or (κ,)."""
    kappa = a[0]
    Omega = jnp.array([0.0, 0.0, kappa])
    Gamma = E1 if inextensible else jnp.array([a[1], a[2], 0.0])
    return Omega, Gamma


def planar_residual(a, tube, k, Nc, theta, mm3, inextensible: bool):
    """Planar algebraic residual (moment about E3; force along E1, E2 unless inextensible)."""
    Omega, Gamma = planar_strain_vectors(a, inextensible)
    nb2 = rot2(theta).T @ Nc
    Nb = jnp.array([nb2[0], nb2[1], 0.0])
    mm = jnp.array([0.0, 0.0, mm3])
    r_m, r_n = constitutive_residual(tube, k, Omega, Gamma, mm, Nb)
    if inextensible:
        return jnp.array([r_m[2]])
    return jnp.array([r_m[2], r_n[0], r_n[1]])


@jax.jit
def bending_moment(tube, k, kappa):
    """𝔪₃ = m₃ − c²J₃κ (N m) of the inextensible tube (Γ = E1) at curvature κ (1/m)."""
    return planar_residual(jnp.array([kappa]), tube, k, jnp.zeros(2), 0.0, 0.0, True)[0]


@jax.jit
def bending_stiffness_at(tube, k, kappa):
    """∂𝔪₃/∂κ (N m²) of the inextensible tube at curvature κ (1/m)."""
    return jax.grad(lambda q: bending_moment(tube, k, q))(kappa)


def _det(J):
    """Determinant; closed form for n ≤ 3 (avoids LAPACK calls, which dominate on CPU)."""
    n = J.shape[0]
    if n == 1:
        return J[0, 0]
    if n == 2:
        return J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
    if n == 3:
        return jnp.dot(J[0], jnp.cross(J[1], J[2]))
    return jnp.linalg.det(J)


def _solve(J, b):
    """J⁻¹ b; adjugate formulas for n ≤ 3 (Cramer), LAPACK otherwise."""
    n = J.shape[0]
    if n == 1:
        return b / J[0, 0]
    if n == 2:
        d = _det(J)
        return jnp.array([J[1, 1] * b[0] - J[0, 1] * b[1], J[0, 0] * b[1] - J[1, 0] * b[0]]) / d
    if n == 3:
        c0, c1, c2 = jnp.cross(J[1], J[2]), jnp.cross(J[2], J[0]), jnp.cross(J[0], J[1])
        adj = jnp.stack([c0, c1, c2], axis=1)  # inverse = adj / det (columns = cofactors)
        return adj @ b / jnp.dot(J[0], c0)
    return jnp.linalg.solve(J, b)


def _newton(fun, a0, maxit=60, tol=1e-15):
    """Newton's method for a small square system, Jacobian by forward-mode autodiff.

    Returns (a, converged, det J at the solution). Stops when the step is below
    ``tol`` relative to (|a|∞ + 1).
    """

    def cond(carry):
        _, it, err = carry
        return (it < maxit) & (err > tol)

    def body(carry):
        a, it, _ = carry
        J = jax.jacfwd(fun)(a)
        da = -_solve(J, fun(a))
        a = a + da
        err = jnp.max(jnp.abs(da)) / (jnp.max(jnp.abs(a)) + 1.0)
        err = jnp.where(jnp.isfinite(err), err, jnp.inf)
        return a, it + 1, jnp.where(jnp.all(jnp.isfinite(a)), err, -1.0)

    a, it, err = jax.lax.while_loop(cond, body, (a0, 0, jnp.inf))
    J = jax.jacfwd(fun)(a)
    converged = (err >= 0) & (err <= tol * 1e3) & jnp.all(jnp.isfinite(a))
    return a, converged, _det(J)


def _newton_unrolled(fun, a0, n=3):
    """``n`` unrolled Newton steps (fast on CPU: one fused kernel, no while loop).

    Returns (a, err, det) with err the last step relative to (|a|∞ + 1); callers fall back
    to :func:`_newton` when err is not at round-off.
    """
    a = a0
    err = jnp.inf
    for _ in range(n):
        J = jax.jacfwd(fun)(a)
        da = -_solve(J, fun(a))
        a = a + da
        err = jnp.max(jnp.abs(da)) / (jnp.max(jnp.abs(a)) + 1.0)
    J = jax.jacfwd(fun)(a)
    err = jnp.where(jnp.isfinite(err) & jnp.all(jnp.isfinite(a)), err, jnp.inf)
    return a, err, _det(J)


@partial(jax.jit, static_argnames=("inextensible",))
def planar_strains(tube, k, Nc, theta, mm3, guess, inextensible: bool):
    """Solve the planar algebraic equations for a = (κ, Γ1, Γ2) (or (κ,)), waves.md (2.7).

    Inputs: ``Nc`` constant force N (2,) in N, ``theta`` in rad, ``mm3`` = 𝔪₃ in N m,
    ``guess`` initial a. Returns ``(a, converged, det)``, det = det ∂(residual)/∂a whose
    sign change marks a characteristic-speed (or loss-of-convexity) singularity.
    """
    return _newton(lambda a: planar_residual(a, tube, k, Nc, theta, mm3, inextensible), guess)


def planar_derivative(tube, Nc, z, a, inextensible: bool):
    """dz/dξ of the planar reduced ODE (waves.md (2.8)) at state z with strains a.

    z = (x, y, θ, 𝔪₃) in (m, m, rad, N m): x' = cosθ Γ1 − sinθ Γ2, y' = sinθ Γ1 + cosθ Γ2,
    θ' = κ, 𝔪₃' = −(Γ × Λᵀ N)₃.
    """
    theta = z[2]
    Omega, Gamma = planar_strain_vectors(a, inextensible)
    R = rot2(theta)
    nb = R.T @ Nc
    dr = R @ Gamma[:2]
    dmm = -(Gamma[0] * nb[1] - Gamma[1] * nb[0])
    return jnp.array([dr[0], dr[1], Omega[2], dmm])


@partial(jax.jit, static_argnames=("inextensible", "fast"))
def planar_rhs(tube, k, Nc, z, guess, inextensible: bool, fast: bool = False):
    """Right-hand side of the planar reduced ODE (waves.md (2.8)) and the strains used.

    z = (x, y, θ, 𝔪₃) in (m, m, rad, N m); returns (dz/dξ, a, converged, det). With
    ``fast`` three unrolled Newton steps from ``guess`` are taken and ``converged`` is the
    last relative step (check it is at round-off); otherwise Newton runs to convergence.
    """
    theta, mm3 = z[2], z[3]

    def fun(a):
        return planar_residual(a, tube, k, Nc, theta, mm3, inextensible)

    a, ok, det = _newton_unrolled(fun, guess) if fast else _newton(fun, guess)
    # a wave needs a positive flow area along the profile
    Omega, Gamma = planar_strain_vectors(a, inextensible)
    positive = tube_volume_density(tube, Omega, Gamma) > 0
    ok = jnp.where(positive, ok, jnp.inf) if fast else ok & positive
    return planar_derivative(tube, Nc, z, a, inextensible), a, ok, det


# --------------------------------------------------------------------------------------------
# spatial (3D) reduction, frames as unit quaternions (w, x, y, z), body → spatial


def quat_to_matrix(q):
    """Rotation matrix (body → spatial) of a unit quaternion q = (w, x, y, z)."""
    q = q / jnp.linalg.norm(q)
    w, x, y, z = q
    return jnp.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_mul(p, q):
    """Hamilton product p ⊗ q of quaternions (w, x, y, z)."""
    pw, pv = p[0], p[1:]
    qw, qv = q[0], q[1:]
    return jnp.concatenate([jnp.array([pw * qw - pv @ qv]), pw * qv + qw * pv + jnp.cross(pv, qv)])


def spatial_residual(a, tube, k, Nc, Lam, mm, inextensible: bool):
    """3D algebraic residual; a = (Ω, Γ) (6,) or Ω (3,) when inextensible (Γ ≡ E1)."""
    Omega = a[:3]
    Gamma = E1 if inextensible else a[3:]
    r_m, r_n = constitutive_residual(tube, k, Omega, Gamma, mm, Lam.T @ Nc)
    return r_m if inextensible else jnp.concatenate([r_m, r_n])


@partial(jax.jit, static_argnames=("inextensible", "fast"))
def spatial_rhs(tube, k, Nc, z, guess, inextensible: bool, fast: bool = False):
    """Right-hand side of the 3D reduced ODE (waves.md (2.6)) and the strains used.

    z = (R (3), q (4), 𝔪 (3)); R' = ΛΓ, q' = ½ q ⊗ (0, Ω), 𝔪' = −Ω × 𝔪 − Γ × Λᵀ N.
    Returns (dz/dξ, a, converged, det); with ``fast``, three unrolled Newton steps and
    ``converged`` is the last relative step (as :func:`planar_rhs`).
    """
    q = z[3:7]
    Lam = quat_to_matrix(q)
    mm = z[7:10]

    def fun(a):
        return spatial_residual(a, tube, k, Nc, Lam, mm, inextensible)

    a, ok, det = _newton_unrolled(fun, guess) if fast else _newton(fun, guess)
    Omega = a[:3]
    Gamma = E1 if inextensible else a[3:]
    dR = Lam @ Gamma
    dq = 0.5 * quat_mul(q, jnp.concatenate([jnp.zeros(1), Omega]))
    dmm = -jnp.cross(Omega, mm) - jnp.cross(Gamma, Lam.T @ Nc)
    return jnp.concatenate([dR, dq, dmm]), a, ok, det


@jax.jit
def spatial_strains(tube, k, Nc, Lam, mm, guess):
    """Solve the 3D algebraic equations (extensible) for a = (Ω, Γ) given Λ (3×3), 𝔪 (3,)."""
    return _newton(lambda a: spatial_residual(a, tube, k, Nc, Lam, mm, False), guess)


# --------------------------------------------------------------------------------------------
# pointwise fields and first integrals


def bucketed(fn, *arrays, **static):
    """Call a jitted ``fn(*arrays)`` with the leading axis padded to a power of two (≥ 512).

    Padding repeats the last sample; outputs are sliced back. Keeps the number of distinct
    shapes, hence of XLA compilations, small when profiles of many lengths are sampled.
    """
    import numpy as np

    n = int(np.shape(arrays[0])[0])
    m = max(512, 1 << max(n - 1, 1).bit_length())
    padded = [
        jnp.asarray(np.concatenate([a, np.repeat(np.asarray(a)[-1:], m - n, axis=0)]))
        for a in map(np.asarray, arrays)
    ]
    out = fn(*padded, **static)
    return jax.tree_util.tree_map(lambda v: np.asarray(v)[:n], out)


@jax.jit
def pointwise_fields(tube, k: WaveConstants, Omega, Gamma):
    """Fields at strains (Ω, Γ) (vectorised over leading axes): dict of arrays, SI.

    area A (m²), volume density Q = A|Γ| (m²), relative speed u (m/s, reference length per
    time), flow speed |uΓ| (m/s), pressure p = −μ (Pa), sliding tension T (N), constitutive
    force n and moment m (body, N and N m).
    """

    def one(O, G):
        Q, w, mu, T = flow_fields(tube, k, O, G)
        n, m = internal_force_and_moment(tube, O, G, mu)
        A = flow_area(tube, O, G)
        lam = jnp.linalg.norm(G)
        return dict(
            area=A,
            Q=Q,
            u=w + k.c,
            flow_speed=jnp.abs(w + k.c) * lam,
            pressure=-mu,
            tension=T,
            n=n,
            m=m,
        )

    O = jnp.reshape(Omega, (-1, 3))
    G = jnp.reshape(Gamma, (-1, 3))
    return jax.vmap(one)(O, G)


@jax.jit
def first_integrals(tube, c, r, Lam, Omega, Gamma, u, Q, mu, nu):
    """First integrals evaluated from the Lagrangian density itself (waves.md §2), per point.

    Inputs along the profile: positions r (n,3) m, frames Λ (n,3,3), strains Ω (n,3) 1/m,
    Γ (n,3), fluid speed u (n,) m/s, volume density Q (n,) m², multiplier μ = −p (n,) Pa,
    and ν (n,3) N, the multiplier of the constraint Γ = E1 of an inextensible tube (the
    reaction minus the constitutive force; zeros for an extensible tube), which enters as
    ℒ − ⟨ν, Γ − E1⟩. With ω = −cΩ, γ = −cΓ and the partial derivatives P_• of
    :func:`~flexitube.model.lagrangian.lagrangian_density` (autodiff), each integral is
    f − c h of a conservation law ∂_t h + ∂_s f = 0:

    * ``volume_flux`` Q(u − c), m³/s;
    * ``bernoulli`` −(P_Q − (u − c) P_u / Q) = p + ½ρ|v|², Pa (relabelling symmetry);
    * ``force`` N = −Λ(P_Γ − c P_γ), N (translations);
    * ``moment`` M = −[r × Λ(P_Γ − c P_γ) + Λ(P_Ω − c P_ω)], N m (rotations);
    * ``energy`` H = f_E − c e, W (time translation), with
      e = ⟨γ,P_γ⟩ + ⟨ω,P_ω⟩ + u P_u − ℒ and f_E = ⟨γ,P_Γ⟩ + ⟨ω,P_Ω⟩ + u² P_u − u Q P_Q.
    """

    def dens(om, ga, O, G, u, Q, mu, nu):
        return lagrangian_density(tube, om, ga, O, G, u, Q, mu) - nu @ (G - E1)

    def one(r, L, O, G, u, Q, mu, nu):
        om, ga = -c * O, -c * G
        Lval = dens(om, ga, O, G, u, Q, mu, nu)
        P_om, P_ga, P_Om, P_Ga, P_u, P_Q = jax.grad(dens, argnums=(0, 1, 2, 3, 4, 5))(
            om, ga, O, G, u, Q, mu, nu
        )
        w = u - c
        Fb = P_Ga - c * P_ga
        h_E = ga @ P_ga + om @ P_om + u * P_u - Lval
        f_E = ga @ P_Ga + om @ P_Om + u * u * P_u - u * Q * P_Q
        return dict(
            volume_flux=Q * w,
            bernoulli=-(P_Q - w * P_u / Q),
            force=-(L @ Fb),
            moment=-(jnp.cross(r, L @ Fb) + L @ (P_Om - c * P_om)),
            energy=f_E - c * h_E,
        )

    return jax.vmap(one)(r, Lam, Omega, Gamma, u, Q, mu, nu)
