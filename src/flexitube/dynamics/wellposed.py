"""Short-wave well-posedness of a tube whose flow area depends on its curvature.

The pressure couple of the cross-section law (model.md §2.5, §3) is a bending stiffness: in
the constrained Lagrangian the curvature enters through −F(Ω, Γ) + μ(Q − A(Ω, Γ)|Γ|) with
μ = −p, so the couple is m = ∂F/∂Ω − p|Γ| ∂A/∂Ω and the *tangent* bending stiffness that short
waves see is

    K_t = K_b − p |Γ| ∂²A/∂Ω_b²        (2 × 2, bending components Ω_b = (Ω₂, Ω₃)),

with K_b = diag(EI₂, EI₃). For the laws A = A0[1 + a_Γ(|Γ| − 1) + a_κ κ²] and
A = A0 exp[a_Γ(|Γ| − 1) + a_κ κ²] about a straight tube (κ = 0, |Γ| = 1):

    K_eff = EI − 2 a_κ A0 p                                    (docs/theory/discretisation.md §8.1)

(model.md §4.3: the straight-state dispersion relation (T1) with K → K_eff). The bending
branch of (T1) has phase speeds ±√(K_eff/J) at short wavelength; if K_eff < 0 the growth rate
of a wave grows without bound with its wavenumber (Hadamard ill-posedness), so a discrete
model blows up at the grid scale, faster on finer grids. With a_κ < 0 (ovalisation) this
happens where the gauge pressure is *negative* enough,

    p < p* = EI / (2 a_κ A0)   (< 0),

whatever the flow speed: U enters only through p (Bernoulli p + ½ρ|v|² and the unsteady
terms), never directly — at p = 0 the law has no transverse effect at any U.

Curved states: the Hessian is taken at the local strains (exactly, by autodiff of the law), and
the pressure perturbation driven by the curvature-induced area change adds the positive
fluid "mass" α = ρ|Γ|²|∂A/∂κ|²/A to the bending branch; the principal-symbol condition is then
K_t > JαU²/(J + α) ≤ J u², less than 1 % of EI for the garden hose (J u² = 3.6·10⁻⁴ N m² at
6 m/s against EI = 0.041 N m²), and is not included.
"""

from __future__ import annotations

import jax

from flexitube._jax import jnp
from flexitube.model.cross_section import area_coefficients, stretch


def _min_eig_sym2(a, b, c):
    """Smaller eigenvalue of [[a, b], [b, c]]."""
    return 0.5 * (a + c) - jnp.sqrt(0.25 * (a - c) ** 2 + b * b)


def bending_stiffness_margin(tube, Omega, Gamma, p):
    """Smallest eigenvalue of the tangent bending stiffness K_t = K_b − p|Γ| ∂²A/∂Ω_b²
    (N m²) at strains ``Omega`` (1/m, (..., 3), the total curvature: the natural curvature is
    subtracted as in :func:`flexitube.model.lagrangian.flow_area`), ``Gamma`` ((..., 3)) and
    gauge pressure ``p`` (Pa, (...)). Short waves are well posed where it is > 0 (module
    docstring; straight tube: K_eff = EI − 2 a_κ A0 p)."""
    Omega = jnp.asarray(Omega)
    Gamma = jnp.asarray(Gamma)
    dO = Omega - tube.natural_curvature
    law = tube.area_law

    def area_b(b, dO1, G1):
        return law(jnp.stack([dO1[0], b[0], b[1]]), G1)

    def hess(dO1, G1):
        return jax.hessian(area_b)(dO1[1:], dO1, G1)

    flat_O = dO.reshape(-1, 3)
    flat_G = jnp.broadcast_to(Gamma, dO.shape).reshape(-1, 3)
    H = jax.vmap(hess)(flat_O, flat_G).reshape(dO.shape[:-1] + (2, 2))
    w = jnp.asarray(p) * stretch(Gamma)
    K = tube.bending_stiffness
    return _min_eig_sym2(K[1] - w * H[..., 0, 0], -w * H[..., 0, 1], K[2] - w * H[..., 1, 1])


def discrete_margin(sys, cfg, mu):
    """:func:`bending_stiffness_margin` per element of the discrete model (N m², (N,)): at
    the element curvature Ω̄_e (the one that enters the element's flow area,
    docs/theory/discretisation.md §1), Γ_e and p_e = −μ_e."""
    from flexitube.dynamics import discrete as dd

    G = dd.Gamma(sys, cfg)
    Oe = dd.Omega_elements(sys, dd.Omega_nodes(sys, cfg.q))
    return bending_stiffness_margin(sys.tube, Oe, G, -mu)


def critical_pressure(tube) -> float:
    """Gauge pressure p* = EI/(2 a_κ A0) (Pa) at which a straight tube's K_eff vanishes
    (EI the smaller bending stiffness, a_κ = (1/A0)∂A/∂κ² of the law; ±inf if a_κ = 0).
    With a_κ < 0 short waves are ill posed for p < p*."""
    A0, _, ak = area_coefficients(tube.area_law)
    EI = float(min(tube.bending_stiffness[1], tube.bending_stiffness[2]))
    if ak == 0.0 or A0 == 0.0:
        return float("-inf")
    return EI / (2.0 * ak * A0)


def critical_curvature_coefficient(tube, p: float) -> float:
    """a_κ* = EI/(2 A0 p) (m²): the curvature coefficient at which a straight tube at gauge
    pressure ``p`` (Pa) loses short-wave well-posedness; K_eff > 0 iff a_κ p < EI/(2 A0), i.e.
    under suction (p < 0) an ovalising law (a_κ < 0) needs |a_κ| < EI/(2 A0 |p|)."""
    A0 = float(tube.area_law.A0)
    EI = float(min(tube.bending_stiffness[1], tube.bending_stiffness[2]))
    return EI / (2.0 * A0 * p) if p != 0 else float("inf")


def ill_posed_message(tube, *, K: float, s: float, t: float, p: float,
                      flow_speed: float | None = None) -> str:
    """One-line explanation of a negative margin ``K`` (N m²) found at arc length ``s`` (m),
    time ``t`` (s), gauge pressure ``p`` (Pa)."""
    A0, _, ak = area_coefficients(tube.area_law)
    EI = float(min(tube.bending_stiffness[1], tube.bending_stiffness[2]))
    pstar = critical_pressure(tube)
    u = "" if flow_speed is None else f", flow speed {flow_speed:.3g} m/s"
    limit = EI / (2.0 * A0 * abs(p)) if p != 0 else float("inf")
    return (f"ill-posed (short waves grow without bound): effective bending stiffness "
            f"K_eff = EI - p|Gamma| d2A/dkappa2 = {K:.3g} N m^2 < 0 at s = {s:.3g} m, "
            f"t = {t:.4g} s, where the pressure p = {p:.4g} Pa is below the threshold "
            f"p* = EI/(2 a_kappa A0) = {pstar:.4g} Pa (a_curvature = {ak:.4g} m^2{u}; "
            f"|a_curvature| must stay below EI/(2 A0 |p|) = {limit:.3g} m^2 at this pressure)")


# --------------------------------------------------------------------------- shear, axial
# The other two short-wave conditions of the straight flowing tube (docs/theory/
# discretisation.md §8.1): the lateral (shear) branch of (T1) has the characteristic speeds
# c± = [MU ± √((m + M)(k'GA − P_eff) − mMU²)]/(m + M), real iff
#
#     (1 − β) M U² < k'GA − P_eff,          P_eff = A0(1 + a_Γ) p,   β = M/(m + M),
#
# and the axial branch (L1), m ω² + M a_Γ² (ω − Uk)² = (EA − 2A0 a_Γ p) k², has real speeds iff
#
#     m M a_Γ² U² / (m + M a_Γ²) < EA − 2 A0 a_Γ p.
#
# Beyond either, every short wave grows, at a rate ∝ k (Hadamard): a discrete model blows up
# at the grid scale. Applied element by element with the local area, pressure and speed of
# the fluid relative to the wall (frozen coefficients; a_Γ of the law at the straight state).


def flow_margins(tube, flow_speed, pressure, area=None):
    """(shear, axial) margins (N, arrays like ``flow_speed``) of the short-wave conditions
    above: k'GA − P_eff − (1 − β)MU² and EA − 2A a_Γ p − m M a_Γ² U²/(m + M a_Γ²), at the
    fluid's speed ``flow_speed`` relative to the wall (m/s), gauge pressure ``pressure``
    (Pa) and flow ``area`` (m², default A0), M = ρA. Well posed where both are > 0; for
    k'GA, EA the smaller lateral and the axial stiffness of the wall."""
    import numpy as np

    A0, aG, _ = area_coefficients(tube.area_law)
    A = np.full_like(np.asarray(flow_speed, float), A0) if area is None else np.asarray(area)
    U2 = np.asarray(flow_speed, float) ** 2
    p = np.asarray(pressure, float)
    S = np.asarray(tube.shear_stiffness, float)
    m = float(tube.mass_per_length)
    M = float(tube.fluid_density) * A
    shear = float(S[1:].min()) - A * (1.0 + aG) * p - m * M / (m + M) * U2
    Ma = M * aG**2
    axial = float(S[0]) - 2.0 * A * aG * p - np.where(Ma > 0, m * Ma / (m + Ma), 0.0) * U2
    return shear, axial


def critical_flow_speeds(tube, pressure: float = 0.0) -> tuple[float, float]:
    """(shear, axial) flow speeds (m/s) above which the straight tube at gauge pressure
    ``pressure`` (Pa) is ill posed (:func:`flow_margins` = 0; inf where the branch has no
    threshold, e.g. the axial one when a_Γ = 0, nan where it is ill posed at rest)."""
    import numpy as np

    s0, a0 = flow_margins(tube, 0.0, pressure)
    s1, a1 = flow_margins(tube, 1.0, pressure)
    out = []
    for at_rest, slope in ((float(s0), float(s0 - s1)), (float(a0), float(a0 - a1))):
        if at_rest <= 0:
            out.append(float("nan"))
        else:
            out.append(float(np.sqrt(at_rest / slope)) if slope > 0 else float("inf"))
    return out[0], out[1]


def flow_ill_posed_message(tube, *, which: str, margin: float, s: float, t: float,
                           speed: float, p: float) -> str:
    """One-line explanation of a negative :func:`flow_margins` margin (N) ``which`` ('shear'
    or 'axial') at arc length ``s`` (m), time ``t`` (s), flow speed ``speed`` (m/s) and
    pressure ``p`` (Pa)."""
    u_s, u_a = critical_flow_speeds(tube, p)
    limit = u_s if which == "shear" else u_a
    law = ("(1 - beta) M U^2 < k'GA - P_eff" if which == "shear"
           else "m M a_stretch^2 U^2/(m + M a_stretch^2) < EA - 2 A0 a_stretch p")
    return (f"ill-posed (short waves grow without bound): the {which} waves need {law}; "
            f"margin {margin:.3g} N < 0 at s = {s:.3g} m, t = {t:.4g} s, flow speed "
            f"{speed:.4g} m/s (limit {limit:.4g} m/s at p = {p:.4g} Pa; "
            "docs/theory/discretisation.md §8.1)")


# --------------------------------------------------------------------------- time step
# The implicit midpoint integrator applies the constraint force Δt G(q_k)ᵀμ_k at the time
# node (SHAKE/RATTLE, docs/theory/discretisation.md §5), so the curvature part of the pressure
# couple, K_p = −∇²_θ Σ_e μ_e g_e = −∇²_θ Σ_e p_e Δs A_e|Γ_e| (rotations θ of the frames), is
# integrated *explicitly* (leapfrog-like) while the elastic stiffness is implicit. For
# M(z − 2 + 1/z)/Δt² + K_i(z + 2 + 1/z)/4 + K_p = 0 the roots stay on the unit circle iff
# K_i + K_p ⪰ 0 (the physical condition, K_eff > 0) and 4M/Δt² − K_p ⪰ 0, i.e.
#
#     Δt ω_p < 2,   ω_p² = λ_max(K_p, M_θ),  M_θ = Δs 𝕀 per element,
#
# (§8.2). For a_κ < 0 this bites where the pressure is *positive*: in the interior of a
# uniform tube ω_p² = 2|a_κ| A p/(J Δs²) (the element curvature Ω̄_e = (θ_{e+1} − θ_{e−1})/2Δs
# has symbol sin(kΔs)/Δs, largest at kΔs = π/2); next to a clamp (half joint) it is larger.


def _pressure_hvp(sys, cfg, p):
    from flexitube.dynamics import discrete as dd
    from flexitube.dynamics.discrete import Tangent

    zr, zc = jnp.zeros_like(cfg.r), jnp.zeros_like(cfg.chi)

    def f(w):
        c = dd.retract(cfg, Tangent(zr, w, zc))
        return jnp.sum(p * dd.geometric_volumes(sys, c))

    z = jnp.zeros((sys.n_elements, 3))
    g = jax.grad(f)

    def hvp(v):
        return jax.jvp(g, (z,), (v,))[1]

    return hvp


def pressure_couple_frequency(sys, cfg, mu, iterations: int = 40):
    """ω_p (rad/s): square root of the largest eigenvalue of the explicit pressure-couple
    stiffness K_p = −∇²_θ Σ p_e Δs A_e|Γ_e| against the rotary inertia Δs 𝕀 (module notes,
    docs/theory/discretisation.md §8.2), by ``iterations`` power iterations with
    Hessian–vector products (O(N) each; a Rayleigh quotient, i.e. a lower bound that converges
    to λ_max). The implicit midpoint step is stable only for Δt ω_p < 2. 0 if K_p ⪯ 0."""
    hvp = _pressure_hvp(sys, cfg, -mu)
    m = sys.ds * jnp.broadcast_to(sys.tube.rotary_inertia, (sys.n_elements, 3))
    im = 1.0 / jnp.sqrt(m)

    def op(v):
        return -hvp(v * im) * im

    # a start vector rich in the kΔs = π/2 pattern (+, +, −, −) and weighted by the pressure
    e = jnp.arange(sys.n_elements)
    pat = jnp.where((e // 2) % 2 == 0, 1.0, -1.0) + 0.1 * jnp.cos(1.7 * e)
    v = (pat * (1.0 + jnp.maximum(-mu, 0.0) / (1e-30 + jnp.max(jnp.abs(mu)))))[:, None] \
        * jnp.array([0.1, 1.0, 1.0])

    def body(_, v):
        w = op(v)
        return w / (jnp.linalg.norm(w) + 1e-300)

    v = v / jnp.linalg.norm(v)
    v = jax.lax.fori_loop(0, iterations, body, v)
    lam = jnp.sum(v * op(v)) / jnp.sum(v * v)
    return jnp.sqrt(jnp.maximum(lam, 0.0))


def pressure_couple_frequency_dense(sys, cfg, mu):
    """Reference for :func:`pressure_couple_frequency`: the exact λ_max of the dense K_p
    (O(N²) memory; for tests and diagnostics), rad/s."""
    import numpy as np

    hvp = _pressure_hvp(sys, cfg, -mu)
    n = 3 * sys.n_elements
    H = jax.vmap(lambda v: hvp(v.reshape(-1, 3)).ravel())(jnp.eye(n))
    m = np.asarray(sys.ds * np.broadcast_to(np.asarray(sys.tube.rotary_inertia),
                                            (sys.n_elements, 3))).ravel()
    Kp = -np.asarray(H) / np.sqrt(np.outer(m, m))
    lam = np.linalg.eigvalsh(0.5 * (Kp + Kp.T)).max()
    return float(np.sqrt(max(lam, 0.0)))


def time_step_message(sys, *, omega: float, dt: float, t: float, p_max: float,
                      flow_speed: float | None = None) -> str:
    """One-line explanation of Δt ω_p ≥ 2 (the implicit step's pressure-couple limit)."""
    A0, _, ak = area_coefficients(sys.tube.area_law)
    u = "" if flow_speed is None else f", flow speed {flow_speed:.3g} m/s"
    return (f"time step too large for the pressure couple of the curvature-dependent area: "
            f"dt * omega_p = {dt * omega:.3g} >= 2 at t = {t:.4g} s (omega_p = {omega:.4g} "
            f"rad/s with max pressure {p_max:.4g} Pa, a_curvature = {ak:.4g} m^2{u}, "
            f"{sys.n_elements} elements); the implicit step is unstable at the grid scale "
            f"beyond this: use dt < {2.0 / omega:.3g} s (omega_p^2 ~ 2|a_kappa| A p/(J ds^2))")
