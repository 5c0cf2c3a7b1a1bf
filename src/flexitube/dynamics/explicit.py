"""Explicit symplectic integrator (position Verlet on SO(3)) for tubes without internal flow.

Drift–kick–drift splitting of H = T(p) + U(q) (PyElastica's position Verlet, made exactly
symplectic for the rotations): the drift moves nodes by Δt/2·p/m and rotates each frame by the
flow of the free rigid body of its body angular momentum — in closed form, exact, for an
axisymmetric section (J₂ = J₃, every circular tube), and otherwise with one symmetric
correction about the third axis (second order; :func:`_free_rotation`); the kick adds Δt times
the forces −∇U and the non-conservative loads at the half step. Masses are lumped
(m_t Δs per node, Δs/2 at the ends). Declared order 2. The stable step is 2/ω_max
(:meth:`ExplicitVerlet.stable_time_step`). ``simulate`` runs :meth:`ExplicitVerlet.advance`,
which merges the half drifts of consecutive steps (docs/theory/discretisation.md §6).

Flow is not supported: with fluid the kinetic energy depends on the configuration and on the
rod velocities non-locally, so no explicit symplectic splitting exists (use
:class:`~flexitube.dynamics.implicit.ImplicitMidpoint`).
"""

from __future__ import annotations

import dataclasses
from functools import partial

import jax

from flexitube._jax import jnp
from flexitube.dynamics import discrete as dd
from flexitube.dynamics.discrete import Config, Tangent
from flexitube.dynamics.layout import make_layout
from flexitube.dynamics.state import State
from flexitube.dynamics.system import TubeSystem
from flexitube.errors import ParameterError
from flexitube.model.rotations import half_angle_cos_sinc


def _masses(sys: TubeSystem):
    return sys.tube.mass_per_length * dd.node_lengths(sys), sys.tube.rotary_inertia * sys.ds


def _mul(q, r):
    """Hamilton product q ⊗ r of (N, 4) arrays, one expression per component (same product
    as :func:`~flexitube.model.rotations.quat_mul`). Why not the einsum: XLA:CPU fuses the
    einsum's (N, 4, 4) outer product with its inputs and re-evaluates them for each of the
    16 entries (benchmarks/README.md, round 3)."""
    q0, q1, q2, q3 = (q[:, k] for k in range(4))
    r0, r1, r2, r3 = (r[:, k] for k in range(4))
    return jnp.stack([q0 * r0 - q1 * r1 - q2 * r2 - q3 * r3,
                      q0 * r1 + q1 * r0 + q2 * r3 - q3 * r2,
                      q0 * r2 - q1 * r3 + q2 * r0 + q3 * r1,
                      q0 * r3 + q1 * r2 - q2 * r1 + q3 * r0], axis=-1)


def _half_turn(ang):
    """(cos(α/2), sin(α/2), cos α, sin α) of the angles α (rad, per element)."""
    c, sinc = half_angle_cos_sinc(ang * ang)
    s = sinc * ang
    return c, s, c * c - s * s, 2.0 * c * s


def _turn_plane(pi, cos, sin, axis):
    """π ← R_axis(α)ᵀ π: the components (i, j) after ``axis`` turn by −α."""
    i, j = (axis + 1) % 3, (axis + 2) % 3
    out = [pi[:, 0], pi[:, 1], pi[:, 2]]
    out[i], out[j] = cos * pi[:, i] + sin * pi[:, j], cos * pi[:, j] - sin * pi[:, i]
    return jnp.stack(out, axis=-1)


def _about_third_axis(q, pi, ang):
    """Rotate the frames by ``ang`` (rad, per element) about body axis 3 — exact flow of a
    kinetic term that depends on π₃ only — and express π in the rotated frames:
    Λ ← Λ exp(α ê₃), π ← R₃(α)ᵀ π."""
    c, s, cos, sin = _half_turn(ang)
    zero = jnp.zeros_like(c)
    q = _mul(q, jnp.stack([c, zero, zero, s], axis=-1))
    return q, _turn_plane(pi, cos, sin, 2)


def _free_rotation(q, pi, J, h, axisymmetric=False):
    """Flow for time h of the rotational kinetic energy T = Σ_a π_a²/(2J_a) of every frame.

    Split T = T_sym + T_3 with T_sym = |π|²/(2J₂) + π₁²(1/J₁ − 1/J₂)/2 (the body with
    J₃ = J₂) and T_3 = π₃²(1/J₃ − 1/J₂)/2, composed symmetrically (Strang):
    T_3(h/2) ∘ T_sym(h) ∘ T_3(h/2). T_sym's flow is exact in closed form — the two parts
    Poisson-commute (|π|² is a Casimir):

        Λ(h) = Λ₀ exp(h π̂₀/J₂) exp(α ê₁),  π(h) = exp(−α ê₁) π₀,  α = h (1/J₁ − 1/J₂) π₁

    (spatial angular momentum Λπ conserved), applied as one quaternion
    Λ₀ ⊗ [exp(hπ₀/(2J₂)) ⊗ (cos(α/2), sin(α/2) e₁)]. For an axisymmetric section (J₂ = J₃:
    every circular tube) the T_3 rotations are by exactly zero and the drift is the exact
    free-rigid-body flow (``axisymmetric``, static: the T_3 rotations are skipped);
    otherwise it is second order. The half-angle sines and cosines come from
    :func:`~flexitube.model.rotations.half_angle_cos_sinc` (series for angles ≤ 1 rad)."""
    c3 = 1.0 / J[2] - 1.0 / J[1]
    if not axisymmetric:
        q, pi = _about_third_axis(q, pi, 0.5 * h * c3 * pi[:, 2])
    phi = (h / J[1]) * pi  # π ∥ the rotation vector: unchanged by exp(hπ̂/J₂)
    C, S = half_angle_cos_sinc(jnp.sum(phi * phi, axis=-1))
    c1, s1, cos1, sin1 = _half_turn(h * (1.0 / J[0] - 1.0 / J[1]) * pi[:, 0])
    p0, p1, p2 = phi[:, 0], phi[:, 1], phi[:, 2]
    # (C, S φ) ⊗ (c₁, s₁ e₁), written out
    r = jnp.stack([C * c1 - S * s1 * p0, C * s1 + S * c1 * p0, S * (c1 * p1 + s1 * p2),
                   S * (c1 * p2 - s1 * p1)], axis=-1)
    q = _mul(q, r)
    pi = _turn_plane(pi, cos1, sin1, 0)
    if not axisymmetric:
        q, pi = _about_third_axis(q, pi, 0.5 * h * c3 * pi[:, 2])
    return q, pi


@partial(jax.tree_util.register_dataclass, data_fields=["dt"], meta_fields=[])
@dataclasses.dataclass(frozen=True)
class ExplicitVerlet:
    """Position Verlet on SO(3) with time step ``dt`` (s). Declared order 2."""

    dt: float
    order = 2

    def __post_init__(self):
        if isinstance(self.dt, int | float) and not self.dt > 0:
            raise ParameterError("dt", "must be > 0 s", self.dt)

    @staticmethod
    def check(sys: TubeSystem):
        if sys.has_fluid:
            raise ParameterError("integrator", "ExplicitVerlet needs a tube without fluid "
                                 "(use ImplicitMidpoint for flow)", "ExplicitVerlet")
        if not sys.lumped_mass:
            raise ParameterError("lumped_mass", "ExplicitVerlet needs tube_system(..., "
                                 "lumped_mass=True)", False)
        if not bool(jnp.all(sys.tube.rotary_inertia > 0)):
            raise ParameterError("rotary_inertia", "must be > 0 for ExplicitVerlet",
                                 sys.tube.rotary_inertia)

    def _drift(self, sys, cfg, p, h):
        m, J = _masses(sys)
        lay = make_layout(sys)
        free_r = jnp.asarray(~lay.fixed[: sys.n_nodes, 0:3])
        r = cfg.r + h * jnp.where(free_r, p.r / m[:, None], 0.0)
        q, pi = _free_rotation(cfg.q, p.w, J, h, sys.axisymmetric)
        return Config(r, q, cfg.chi, cfg.vref), Tangent(p.r, pi, p.chi)

    def _kick(self, sys, cfg, p, tm):
        """p ← p + Δt (−∇U + non-conservative loads at the half step tm); returns (p, work
        by kind (J), forces' power × Δt)."""
        h = self.dt
        f = dd.grad_config(lambda c: -dd.potential_energy(sys, c), cfg)
        work = {}
        if sys.nonconservative:
            m, J = _masses(sys)
            vel = Tangent(p.r / m[:, None], p.w / J, p.chi)
            rates = dd.strain_rates(sys, cfg, vel) if sys.has_kv else None
            parts = dd.nonconservative_parts(sys, cfg, vel, tm, rates)
            for fp in parts.values():
                f = f + fp
            work = {k: h * dd.power(fp, vel) for k, fp in parts.items()}
        lay = make_layout(sys)
        free_r = jnp.asarray(~lay.fixed[: sys.n_nodes, 0:3])
        return Tangent(jnp.where(free_r, p.r + h * f.r, 0.0), p.w + h * f.w, p.chi), work

    @staticmethod
    def _info(state, work):
        info = {"mu": state.mu, "iterations": jnp.ones((), int), "converged": jnp.array(True),
                "error": jnp.zeros(()), "inlet_reaction": jnp.zeros(())}
        if work:
            info["work"] = work
        return info

    @staticmethod
    def _no_increment(state):
        # State.increment is the implicit integrator's Newton predictor: zero here (an
        # implicit run continuing from this state starts from a zero guess). Computing the
        # position increment kept the old positions alive across the step: ≈ 5 % of the step
        # at N = 400 (benchmarks/README.md, round 3).
        return jax.tree.map(jnp.zeros_like, state.increment)

    def step(self, sys: TubeSystem, state: State):
        """One step t → t + dt (drift h/2, kick h, drift h/2). Returns (state, info)."""
        h = self.dt
        cfg, p = self._drift(sys, state.config, state.momentum, 0.5 * h)
        p, work = self._kick(sys, cfg, p, state.t + 0.5 * h)
        cfg1, p1 = self._drift(sys, cfg, p, 0.5 * h)
        return (State(state.t + h, cfg1, p1, state.mu, self._no_increment(state),
                      jnp.zeros((), bool)),
                self._info(state, work))

    def advance(self, sys: TubeSystem, state: State, n):
        """``n`` steps (int ≥ 0, may be traced) in one compiled loop — the loop of
        :func:`~flexitube.dynamics.simulate.simulate`. Returns (state, work by kind summed
        over the steps (J), as in ``step``'s ``info["work"]``).

        For an axisymmetric section the half drifts that end one step and begin the next are
        merged into one drift of Δt: each is an exact flow (translation, and the free rigid
        body of :func:`_free_rotation`), so drift(Δt/2) ∘ drift(Δt/2) = drift(Δt) and the
        trajectory is that of ``n`` calls of :meth:`step` to round-off, with one drift per
        step fewer (≈ 10 % of the step at N = 400, benchmarks/README.md round 3). Otherwise
        (the T₃ correction makes the drift an approximation, not a flow) it loops
        :meth:`step`."""
        h = self.dt
        work0 = jax.tree.map(lambda a: jnp.zeros(a.shape, a.dtype),
                             jax.eval_shape(lambda: self.step(sys, state)[1].get("work", {})))

        def add(w, dw):
            return {k: w[k] + dw[k] for k in w}

        if not sys.axisymmetric:
            def body(_, c):
                st, w = c
                st2, info = self.step(sys, st)
                return st2, add(w, info.get("work", {}))

            return jax.lax.fori_loop(0, n, body, (state, work0))

        def merged(_):
            cfg, p = self._drift(sys, state.config, state.momentum, 0.5 * h)

            def body(i, c):
                cfg, p, t, w = c
                p, dw = self._kick(sys, cfg, p, t + 0.5 * h)
                # Δt between kicks; Δt/2 after the last one (the state at t + nΔt)
                cfg, p = self._drift(sys, cfg, p, jnp.where(i == n - 1, 0.5 * h, h))
                return cfg, p, t + h, add(w, dw)

            cfg, p, t, w = jax.lax.fori_loop(0, n, body, (cfg, p, state.t, work0))
            return State(t, cfg, p, state.mu, self._no_increment(state),
                         jnp.zeros((), bool)), w

        return jax.lax.cond(n > 0, merged, lambda _: (state, work0), None)

    @staticmethod
    def stable_time_step(sys: TubeSystem, state: State, iterations: int = 60) -> float:
        """Largest stable step 2/ω_max (s), ω_max² the largest eigenvalue of M⁻¹K at
        ``state`` (power iteration on Hessian–vector products of the discrete potential)."""
        cfg = state.config
        key = jax.random.PRNGKey(0)
        k1, k2 = jax.random.split(key)
        v0 = Tangent(jax.random.normal(k1, cfg.r.shape), jax.random.normal(k2, (sys.n_elements,
                                                                                3)),
                     jnp.zeros_like(cfg.chi))
        w2 = float(_largest_frequency_sq(sys, cfg, v0, iterations))
        return 2.0 / w2**0.5


@partial(jax.jit, static_argnums=(3,))
def _largest_frequency_sq(sys: TubeSystem, cfg, v0, iterations: int):
    """ω_max² (1/s²) of M⁻¹K at ``cfg`` by ``iterations`` power iterations from ``v0``
    (Hessian–vector products of the discrete potential; lumped masses, supports fixed)."""
    m, J = _masses(sys)
    lay = make_layout(sys)
    free_r = jnp.asarray(~lay.fixed[: sys.n_nodes, 0:3])

    def grad_u(e):
        return dd.grad_config(lambda c: dd.potential_energy(sys, c), dd.retract(cfg, e))

    def body(v, _):
        v = Tangent(jnp.where(free_r, v.r, 0.0), v.w, v.chi)
        Kv = jax.jvp(grad_u, (dd.zeros_like_tangent(cfg),), (v,))[1]
        w = Tangent(jnp.where(free_r, Kv.r / m[:, None], 0.0), Kv.w / J, 0 * Kv.chi)
        nrm = jnp.sqrt(jnp.sum(w.r**2 * m[:, None]) + jnp.sum(w.w**2 * J))
        return w.scale(1.0 / nrm), nrm

    _, norms = jax.lax.scan(body, v0, None, length=iterations)
    return norms[-1]

