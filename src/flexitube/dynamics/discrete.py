"""Spatial discretisation: configuration, strains and the semi-discrete Lagrangian.

Unknowns (docs/theory/discretisation.md §1–3):

* nodes r_i (m), i = 0..N (open) or 0..N−1 (cyclic);
* element frames Λ_e as unit quaternions, e = 0..N−1;
* node fluid labels χ_i (m³): volume that has crossed node i since t = 0, so that the fluid
  volume in element e is V_e = V_ref,e + χ_e − χ_{e+1} and the node fluxes are Φ_i = χ̇_i
  (exact discrete continuity Φ_{e+1} − Φ_e = −V̇_e).

Strains: Γ_e = Λ_eᵀ (r_{e+1} − r_e)/Δs; Ω at the joint at node i between elements i−1 and i
from the quaternion log of Λ_{i−1}ᵀΛ_i over Δs (Voronoi length); a clamped end adds a half
joint of length Δs/2 to the clamp frame. The flow area of element e uses the curvature
interpolated to the element centre from its two joints. Every energy is evaluated with the
continuous densities of :mod:`flexitube.model.lagrangian`.
"""

from __future__ import annotations

import dataclasses
from functools import partial

import jax

from flexitube._jax import jnp
from flexitube.dynamics.system import TubeSystem
from flexitube.model import lagrangian as mlag
from flexitube.model.rotations import (
    quat_conj,
    quat_exp,
    quat_log,
    quat_mul,
    quat_rotate,
    quat_rotate_inv,
)

E1 = jnp.array([1.0, 0.0, 0.0])


@partial(jax.tree_util.register_dataclass, data_fields=["r", "q", "chi", "vref"],
         meta_fields=[])
@dataclasses.dataclass(frozen=True)
class Config:
    """Configuration: nodes ``r`` (n_nodes, 3) m, frames ``q`` (N, 4), fluid labels ``chi``
    (n_nodes,) m³, and the constant reference volumes ``vref`` (N,) m³."""

    r: jax.Array
    q: jax.Array
    chi: jax.Array
    vref: jax.Array


@partial(jax.tree_util.register_dataclass, data_fields=["r", "w", "chi"], meta_fields=[])
@dataclasses.dataclass(frozen=True)
class Tangent:
    """Velocity / virtual displacement / (co)momentum with the layout of :class:`Config`:
    node vectors ``r`` (n_nodes, 3), body-frame element vectors ``w`` (N, 3) (angular velocity
    ω or left-trivialised virtual rotation), node scalars ``chi`` (n_nodes,) (fluxes Φ)."""

    r: jax.Array
    w: jax.Array
    chi: jax.Array

    def __add__(self, o):
        return jax.tree.map(jnp.add, self, o)

    def __sub__(self, o):
        return jax.tree.map(jnp.subtract, self, o)

    def scale(self, a):
        return jax.tree.map(lambda x: a * x, self)


def zeros_tangent(sys: TubeSystem) -> Tangent:
    return Tangent(jnp.zeros((sys.n_nodes, 3)), jnp.zeros((sys.n_elements, 3)),
                   jnp.zeros(sys.n_nodes))


def retract(cfg: Config, eps: Tangent) -> Config:
    """q ⊕ ε: translate nodes and labels, rotate frames on the group Λ ← Λ exp(ε_w)."""
    return Config(cfg.r + eps.r, quat_mul(cfg.q, quat_exp(eps.w)), cfg.chi + eps.chi, cfg.vref)


# --------------------------------------------------------------------------- geometry


def element_ends(sys: TubeSystem, x):
    """Values of a node array at the left and right end of every element."""
    if sys.cyclic:
        return x, jnp.roll(x, -1, axis=0)
    return x[:-1], x[1:]


def chords(sys: TubeSystem, r):
    """d_e = r_{e+1} − r_e (m), shape (N, 3); periodic tubes add the period to the last."""
    a, b = element_ends(sys, r)
    d = b - a
    if sys.cyclic:
        d = d.at[-1].add(sys.period_vector)
    return d


def Gamma(sys: TubeSystem, cfg: Config):
    """Γ_e = Λ_eᵀ d_e / Δs (dimensionless), shape (N, 3)."""
    return quat_rotate_inv(cfg.q, chords(sys, cfg.r)) / sys.ds


def joint_weights(sys: TubeSystem):
    """Voronoi length (m) of the joint at each node (0 at free/pinned ends)."""
    w = jnp.full(sys.n_nodes, sys.ds)
    if not sys.cyclic:
        w = w.at[0].set(0.5 * sys.ds if sys.left.clamped else 0.0)
        w = w.at[-1].set(0.5 * sys.ds if sys.right.clamped else 0.0)
    return w


def Omega_nodes(sys: TubeSystem, q):
    """Ω at the joint at every node (1/m), shape (n_nodes, 3); Ω₀ at free/pinned ends."""
    ds = sys.ds
    if sys.cyclic:
        rel = quat_mul(quat_conj(jnp.roll(q, 1, axis=0)), q)
        return quat_log(rel) / ds
    inner = quat_log(quat_mul(quat_conj(q[:-1]), q[1:])) / ds
    O0 = sys.tube.natural_curvature
    if sys.left.clamped:
        left = quat_log(quat_mul(quat_conj(sys.frame_left), q[0])) / (0.5 * ds)
    else:
        left = O0
    if sys.right.clamped:
        right = quat_log(quat_mul(quat_conj(q[-1]), sys.frame_right)) / (0.5 * ds)
    else:
        right = O0
    return jnp.concatenate([left[None], inner, right[None]])


def Omega_elements(sys: TubeSystem, On):
    """Curvature at element centres (1/m), interpolated from the two adjacent joints.

    A clamp joint sits at Δs/4 from the end (centre of its half cell), so the first/last
    element uses weights (2/3, 1/3); elsewhere (½, ½). Element-local by construction.
    """
    a, b = element_ends(sys, On)
    N = sys.n_elements
    wl = jnp.full(N, 0.5)
    if not sys.cyclic:
        if sys.left.clamped:
            wl = wl.at[0].set(2.0 / 3.0)
        if sys.right.clamped:
            wl = wl.at[-1].set(1.0 / 3.0)
    return wl[:, None] * a + (1.0 - wl[:, None]) * b


def volumes(sys: TubeSystem, cfg: Config):
    """Fluid volume in each element V_e = V_ref + χ_e − χ_{e+1}, m³."""
    a, b = element_ends(sys, cfg.chi)
    return cfg.vref + a - b


def geometric_volumes(sys: TubeSystem, cfg: Config):
    """Tube volume of each element A(Ω̄_e, Γ_e)|Γ_e| Δs, m³ (model tube_volume_density)."""
    G = Gamma(sys, cfg)
    Oe = Omega_elements(sys, Omega_nodes(sys, cfg.q))
    return sys.ds * mlag.tube_volume_density(sys.tube, Oe, G)


def constraint(sys: TubeSystem, cfg: Config):
    """Incompressibility g_e = V_e − A_e|Γ_e|Δs (m³), shape (N,)."""
    return volumes(sys, cfg) - geometric_volumes(sys, cfg)


def strains(sys: TubeSystem, cfg: Config):
    """(Γ at elements (N, 3), Ω at joints (n_nodes, 3))."""
    return Gamma(sys, cfg), Omega_nodes(sys, cfg.q)


# --------------------------------------------------------------------------- energies


def flow_kinematics(sys: TubeSystem, cfg: Config, vel: Tangent):
    """Per element: volume V (m³), Q = V/Δs (m²), mean flux Φ̄ (m³/s) and u = Φ̄/Q (m/s)."""
    V = volumes(sys, cfg)
    a, b = element_ends(sys, vel.chi)
    phibar = 0.5 * (a + b)
    Q = V / sys.ds
    return V, Q, phibar, phibar / Q


def kinetic_energy(sys: TubeSystem, cfg: Config, vel: Tangent):
    """Wall + fluid kinetic energy (J) from the model's kinetic densities (model.md §2.1).

    Wall: node velocities interpolated linearly along each element and integrated exactly by
    two-point Gauss quadrature ("consistent" mass, default: cancels the O(Δs²) frequency
    error of the bending stencil), or sampled at the two end nodes (``sys.lumped_mass``).
    Fluid: always sampled at the end nodes (lumped) — the consistent fluid mass combined with
    the centrifugal term makes short waves of a flowing tube spuriously unstable
    (docs/theory/discretisation.md §2)."""
    tube = sys.tube
    va, vb = element_ends(sys, vel.r)
    lumped = ((0.0, 0.5), (1.0, 0.5))
    g = 0.5 / 3.0**0.5
    pts = lumped if sys.lumped_mass else ((0.5 - g, 0.5), (0.5 + g, 0.5))
    T = 0.0
    for xi, wgt in pts:
        gam = quat_rotate_inv(cfg.q, (1.0 - xi) * va + xi * vb)
        T = T + wgt * mlag.wall_kinetic_energy_density(tube, vel.w, gam)
    if sys.has_fluid:
        _, Q, _, u = flow_kinematics(sys, cfg, vel)
        G = Gamma(sys, cfg)
        for xi, wgt in lumped:
            gam = quat_rotate_inv(cfg.q, (1.0 - xi) * va + xi * vb)
            T = T + wgt * mlag.fluid_kinetic_energy_density(tube, gam, G, u, Q)
    return sys.ds * jnp.sum(T)


def elastic_energy(sys: TubeSystem, cfg: Config):
    """Elastic energy (J): shear/extension per element, bending/torsion per joint (the
    quadratic Simo–Reissner density of the model is separable in Ω and Γ)."""
    tube = sys.tube
    G, On = strains(sys, cfg)
    O0 = jnp.broadcast_to(tube.natural_curvature, G.shape)
    e_el = sys.ds * jnp.sum(mlag.elastic_energy_density(tube, O0, G))
    e_j = jnp.sum(joint_weights(sys) * mlag.elastic_energy_density(
        tube, On, jnp.broadcast_to(E1, On.shape)))
    return e_el + e_j


def gravity_energy(sys: TubeSystem, cfg: Config):
    """Gravitational potential of wall and fluid (J), load factor included."""
    a, b = element_ends(sys, cfg.r)
    rm = 0.5 * (a + b)
    if sys.cyclic:
        rm = rm.at[-1].add(0.5 * sys.period_vector)
    Q = volumes(sys, cfg) / sys.ds if sys.has_fluid else jnp.zeros(sys.n_elements)
    dens = mlag.gravity_potential_density(sys.tube, rm, Q, sys.load_factor * sys.gravity)
    return sys.ds * jnp.sum(dens)


def potential_energy(sys: TubeSystem, cfg: Config):
    return elastic_energy(sys, cfg) + gravity_energy(sys, cfg)


def lagrangian(sys: TubeSystem, cfg: Config, vel: Tangent):
    """Semi-discrete Lagrangian L = T − U_elastic − U_gravity (J); the constraint term
    Σ μ_e g_e is added by the integrators (model.md §2.2)."""
    return kinetic_energy(sys, cfg, vel) - potential_energy(sys, cfg)


# --------------------------------------------------------------------------- forces


def inflow_flux(sys: TubeSystem, t):
    """Prescribed inlet flux Φ₀(t), m³/s (0 without through-flow)."""
    if not sys.open_flow:
        return 0.0 * t
    return sys.inflow_factor * sys.inflow.flux(t, sys.tube.area_law.A0)


def nonconservative_parts(sys: TubeSystem, cfg: Config, vel: Tangent, t, strain_rate):
    """Generalised non-conservative forces (cotangents, :class:`Tangent` layout) at a
    configuration, by kind: ``"dissipation"`` (Kelvin–Voigt damping and linear drag),
    ``"loads"`` (dead point loads), ``"outlet"`` and ``"inlet"`` (the open-system virtual work
    of Benjamin 1961 / McIver 1973; model.md §2.8, discretisation.md §4).

    ``strain_rate`` = (Γ̇ (N,3), Ω̇ (n_nodes,3)), only used with Kelvin–Voigt damping
    (``None`` otherwise). Rotational entries are body-frame torques.
    """
    tube = sys.tube
    ds = sys.ds
    zr, zw, zc = jnp.zeros_like(cfg.r), jnp.zeros((sys.n_elements, 3)), jnp.zeros_like(cfg.chi)
    parts = {}
    # Kelvin-Voigt: δW = −Σ Δs α_S S Γ̇·δΓ − Σ D_j α_K K Ω̇·δΩ ; drag −c ṙ, −c_r ω
    f_r, f_w, f_c = zr, zw, zc
    if sys.has_kv:
        Gd, Od = strain_rate
        sG = -ds * sys.kv_shear * tube.shear_stiffness * Gd
        sO = -(joint_weights(sys)[:, None]) * sys.kv_bending * tube.bending_stiffness * Od
        _, vjp = jax.vjp(lambda e: strains(sys, retract(cfg, e)), zeros_like_tangent(cfg))
        fd = vjp((sG, sO))[0]
        f_r, f_w, f_c = f_r + fd.r, f_w + fd.w, f_c + fd.chi
    D = node_lengths(sys)
    f_r = f_r - sys.drag * D[:, None] * vel.r
    f_w = f_w - sys.drag_rotational * ds * vel.w
    parts["dissipation"] = Tangent(f_r, f_w, f_c)
    f_r, f_w = zr, zw
    for ld in sys.loads:
        val = sys.load_factor * ld.at(t)
        if ld.kind == "force":
            f_r = f_r.at[ld.index].add(val)
        else:
            f_w = f_w.at[ld.index].add(quat_rotate_inv(cfg.q[ld.index], val))
    parts["loads"] = Tangent(f_r, f_w, zc)
    if sys.open_flow:
        rho = tube.fluid_density
        V = volumes(sys, cfg)
        d = chords(sys, cfg.r)
        phiN = vel.chi[-1]
        w_out = phiN * d[-1] / V[-1]  # u r_s at the outlet
        v_out = vel.r[-1] + w_out
        coef = -(rho * jnp.dot(v_out, w_out) - 0.5 * rho * jnp.dot(v_out, v_out)
                 + sys.outlet_pressure)
        parts["outlet"] = Tangent(zr.at[-1].set(-rho * phiN * v_out), zw, zc.at[-1].set(coef))
        phi0 = vel.chi[0]
        v_in = vel.r[0] + phi0 * d[0] / V[0]
        parts["inlet"] = Tangent(zr.at[0].set(rho * phi0 * v_in), zw, zc)
    return parts


def nonconservative_force(sys: TubeSystem, cfg: Config, vel: Tangent, t, strain_rate):
    """Sum of :func:`nonconservative_parts`."""
    parts = nonconservative_parts(sys, cfg, vel, t, strain_rate)
    out = None
    for f in parts.values():
        out = f if out is None else out + f
    return out


def power(f: Tangent, v: Tangent):
    """⟨f, v⟩ (W) of a generalised force and a velocity (body torques · body ω)."""
    return jnp.sum(f.r * v.r) + jnp.sum(f.w * v.w) + jnp.sum(f.chi * v.chi)


def zeros_like_tangent(cfg: Config) -> Tangent:
    return Tangent(jnp.zeros_like(cfg.r), jnp.zeros((cfg.q.shape[0], 3)),
                   jnp.zeros_like(cfg.chi))


def node_lengths(sys: TubeSystem):
    """Lumped length of each node (m): Δs inside, Δs/2 at open ends."""
    D = jnp.full(sys.n_nodes, sys.ds)
    if not sys.cyclic:
        D = D.at[0].set(0.5 * sys.ds).at[-1].set(0.5 * sys.ds)
    return D


# --------------------------------------------------------------------------- trivialised
# derivatives (body-frame / left trivialisation for the frames)


def grad_config(fun, cfg: Config) -> Tangent:
    """∇_ε fun(cfg ⊕ ε) at ε = 0 (left-trivialised gradient)."""
    return jax.grad(lambda e: fun(retract(cfg, e)))(zeros_like_tangent(cfg))


def strain_rates_between(sys, cfg0, cfg1, dt):
    G0, O0 = strains(sys, cfg0)
    G1, O1 = strains(sys, cfg1)
    return (G1 - G0) / dt, (O1 - O0) / dt


def strain_rates(sys, cfg, vel):
    """(Γ̇, Ω̇) along a velocity (jvp of the strains)."""
    return jax.jvp(lambda e: strains(sys, retract(cfg, e)), (zeros_like_tangent(cfg),),
                   (vel,))[1]


def momentum(sys: TubeSystem, cfg: Config, vel: Tangent) -> Tangent:
    """Continuous Legendre transform ∂L/∂v (body angular momentum for the frames)."""
    return jax.grad(lambda v: kinetic_energy(sys, cfg, v))(vel)


def quat_midpoint(q0, q1):
    """Geodesic midpoint Λ₀ exp(½ log(Λ₀ᵀΛ₁)) and the body rotation vector ξ = log(Λ₀ᵀΛ₁)."""
    xi = quat_log(quat_mul(quat_conj(q0), q1))
    return quat_mul(q0, quat_exp(0.5 * xi)), xi


def spatial(q, w):
    return quat_rotate(q, w)
