"""The continuous model, defined once: energy densities and the Lagrangian density.

Everything is per unit reference length and written in body-frame (convected) variables
(model.md §1–2, Gay-Balmaz & Putkaradze 2014 §2):

* ω = (Λᵀ Λ_t)^∨ angular velocity (1/s), γ = Λᵀ r_t linear velocity (m/s),
* Ω = (Λᵀ Λ_s)^∨ curvature/twist (1/m), Γ = Λᵀ r_s stretch/shear (–),
* u fluid velocity relative to the tube in reference length per time (1/s · m = m/s of
  reference arc length), Q fluid volume per unit reference length (m²),
* μ the Lagrange multiplier of the incompressibility constraint Q = A(Ω, Γ)|Γ|; with the sign
  used here μ = −p, p the gauge pressure (Pa) (model.md §2.5, re-derived in docs/theory).

The discrete model (flexitube.dynamics), the linear stability of the geometric model
(flexitube.stability.geometric) and the travelling waves all evaluate these functions;
forces and linearisations are obtained from them by automatic differentiation.
"""

from __future__ import annotations

from flexitube._jax import jnp
from flexitube.model.cross_section import stretch
from flexitube.model.tube import Tube

E1 = jnp.array([1.0, 0.0, 0.0])


def elastic_energy_density(tube: Tube, Omega, Gamma):
    """F(Ω, Γ) = ½ Σ K_i (Ω_i − Ω₀ᵢ)² + ½ Σ S_i (Γ − E1)_i², J/m (model.md §1)."""
    dO = Omega - tube.natural_curvature
    dG = Gamma - E1
    return 0.5 * jnp.sum(tube.bending_stiffness * dO * dO, axis=-1) + 0.5 * jnp.sum(
        tube.shear_stiffness * dG * dG, axis=-1
    )


def flow_area(tube: Tube, Omega, Gamma):
    """A(Ω, Γ), m²: the tube's cross-section law evaluated at the strains (model.md §3)."""
    return tube.area_law(Omega - tube.natural_curvature, Gamma)


def tube_volume_density(tube: Tube, Omega, Gamma):
    """A(Ω, Γ) |Γ|, m²: volume enclosed per unit reference length (constraint Q = A|Γ|)."""
    return flow_area(tube, Omega, Gamma) * stretch(Gamma)


def wall_kinetic_energy_density(tube: Tube, omega, gamma):
    """½ m_t |γ|² + ½ ⟨𝕀 ω, ω⟩, J/m."""
    return 0.5 * tube.mass_per_length * jnp.sum(gamma * gamma, axis=-1) + 0.5 * jnp.sum(
        tube.rotary_inertia * omega * omega, axis=-1
    )


def fluid_kinetic_energy_density(tube: Tube, gamma, Gamma, u, Q):
    """½ ρ Q |γ + u Γ|², J/m: plug flow with absolute velocity v = r_t + u r_s (model.md §2.1)."""
    w = gamma + u[..., None] * Gamma if jnp.ndim(u) else gamma + u * Gamma
    return 0.5 * tube.fluid_density * Q * jnp.sum(w * w, axis=-1)


def gravity_potential_density(tube: Tube, r, Q, g):
    """−(m_t + ρQ) ⟨g, r⟩, J/m, for the gravity vector g (m/s², spatial frame)."""
    return -(tube.mass_per_length + tube.fluid_density * Q) * jnp.sum(g * r, axis=-1)


def lagrangian_density(tube: Tube, omega, gamma, Omega, Gamma, u, Q, mu, r=None, g=None):
    """ℒ = KE_wall + KE_fluid − F − V_g + μ (Q − A|Γ|), J/m (model.md §2.1–2.2).

    ``r`` (m) and ``g`` (m/s², spatial) are only needed with gravity.
    """
    L = (
        wall_kinetic_energy_density(tube, omega, gamma)
        + fluid_kinetic_energy_density(tube, gamma, Gamma, u, Q)
        - elastic_energy_density(tube, Omega, Gamma)
        + mu * (Q - tube_volume_density(tube, Omega, Gamma))
    )
    if g is not None:
        L = L - gravity_potential_density(tube, r, Q, g)
    return L


def internal_force_and_moment(tube: Tube, Omega, Gamma, mu):
    """Body-frame internal force n and couple m, N and N m (model.md §1):

    n = ∂F/∂Γ + μ ∂(A|Γ|)/∂Γ,   m = ∂F/∂Ω + μ ∂(A|Γ|)/∂Ω  (μ = −p: the pressure loads the wall).
    """
    import jax

    def W(O, G):
        return elastic_energy_density(tube, O, G) + mu * tube_volume_density(tube, O, G)

    m, n = jax.grad(W, argnums=(0, 1))(Omega, Gamma)
    return n, m
