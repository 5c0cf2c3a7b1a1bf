"""Linearisation of the discrete model about an equilibrium, eigenmodes, critical parameters.

In the exponential chart q = q_eq ⊕ x (nodes and labels translated, frames Λ_eq exp(θ̂)),
with the body angular velocity ω = T(θ) θ̇ (:func:`~flexitube.model.rotations.dexp_so3`) and
the steady flux v₀ added to the label rates, the discrete equations of motion

    E(x, ẋ, ẍ) = d/dt ∂ℒ/∂ẋ − ∂ℒ/∂x − Q_nc(x, ẋ) = 0,   ℒ = L + μ₀·g,   G₀ x = 0,

are differentiated by ``jax.jacfwd``: M = ∂E/∂ẍ, C = ∂E/∂ẋ (gyroscopic + damping + the
outlet's velocity terms), K = ∂E/∂x (elastic, geometric, pressure and circulatory terms).
The constraint is eliminated with a null-space basis Z of G₀ (the fluid is then slaved to the
wall motion: the non-local fluid inertia of model.md §2.7 appears as dense blocks).
Eigenvalues λ of λ²M + λC + K: stable iff every Re λ ≤ 0.
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np
import scipy.linalg as sla

from flexitube._jax import jnp
from flexitube.dynamics import discrete as dd
from flexitube.dynamics.discrete import Tangent
from flexitube.dynamics.equilibrium import equilibrium
from flexitube.dynamics.layout import make_layout
from flexitube.dynamics.state import State
from flexitube.dynamics.system import TubeSystem
from flexitube.model.rotations import dexp_so3


@dataclasses.dataclass
class LinearSystem:
    """M ẍ + C ẋ + K x = 0 in reduced coordinates y (x = Z y).

    ``M, C, K`` (reduced, SI per generalised coordinate), ``Z`` (n_free × n_red), the
    unreduced ``M_full, C_full, K_full``, constraint Jacobian ``G`` and ``free`` (index of
    each unreduced coordinate in the flat (r, θ, χ) vector)."""

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    Z: np.ndarray
    M_full: np.ndarray
    C_full: np.ndarray
    K_full: np.ndarray
    G: np.ndarray
    free: np.ndarray


def _free_index(sys: TubeSystem) -> np.ndarray:
    lay = make_layout(sys, gauge=not sys.cyclic)
    nn, N = sys.n_nodes, sys.n_elements
    fr = ~lay.fixed[:nn, 0:3]
    fw = ~lay.fixed[:N, 3:6]
    fc = ~lay.fixed[:nn, 6] if lay.cell == 8 else np.zeros(nn, bool)
    return np.flatnonzero(np.concatenate([fr.ravel(), fw.ravel(), fc.ravel()]))


def _unflat(sys, x):
    nn, N = sys.n_nodes, sys.n_elements
    return Tangent(x[: 3 * nn].reshape(nn, 3), x[3 * nn: 3 * nn + 3 * N].reshape(N, 3),
                   x[3 * nn + 3 * N:])


def _flat(t: Tangent):
    return jnp.concatenate([t.r.ravel(), t.w.ravel(), t.chi.ravel()])


@jax.jit
def _matrices(sys: TubeSystem, state: State, free):
    cfg_eq, mu0 = state.config, state.mu
    from flexitube.dynamics.state import project_velocity

    # base velocity: wall at rest, the state's own node fluxes (the inflow for open tubes,
    # the circulating flux for periodic tubes and rings)
    vs, _ = project_velocity(sys, cfg_eq, state.momentum, state.t)
    v0 = Tangent(jnp.zeros_like(cfg_eq.r), jnp.zeros((sys.n_elements, 3)), vs.chi)
    nn, N = sys.n_nodes, sys.n_elements
    n_all = 3 * nn + 3 * N + nn

    def embed(y):
        return jnp.zeros(n_all).at[free].set(y)

    def chart(y, yd):
        x, xd = _unflat(sys, embed(y)), _unflat(sys, embed(yd))
        cfg = dd.retract(cfg_eq, x)
        w = jnp.einsum("eij,ej->ei", dexp_so3(x.w), xd.w)
        vel = Tangent(xd.r, w, xd.chi) + v0
        return cfg, vel, x

    def Lc(y, yd):
        cfg, vel, _ = chart(y, yd)
        L = dd.lagrangian(sys, cfg, vel)
        if sys.has_fluid:
            L = L + jnp.sum(mu0 * dd.constraint(sys, cfg))
        return L

    def Qc(y, yd):
        cfg, vel, x = chart(y, yd)
        rates = dd.strain_rates(sys, cfg, vel)
        f = dd.nonconservative_force(sys, cfg, vel, 0.0, rates)
        fw = jnp.einsum("eji,ej->ei", dexp_so3(x.w), f.w)  # T(θ)ᵀ τ
        return _flat(Tangent(f.r, fw, f.chi))[free]

    # E_i = ∂²ℒ/∂ẏ_i∂y_j ẏ_j + ∂²ℒ/∂ẏ_i∂ẏ_j ÿ_j − ∂ℒ/∂y_i − Q_i, hence at (0, 0, 0):
    # M = ℒ_ẏẏ, C = B − Bᵀ − Q_ẏ (B = ℒ_ẏy), K = −ℒ_yy − Q_y (second derivatives only)
    z = jnp.zeros(free.shape[0])
    n = free.shape[0]
    H = jax.hessian(lambda w: Lc(w[:n], w[n:]))(jnp.zeros(2 * n))
    Hyy, Hyd, Hdd = H[:n, :n], H[n:, :n], H[n:, n:]
    M = Hdd
    C = Hyd - Hyd.T
    K = -Hyy
    if sys.nonconservative:
        Qy, Qd = jax.jacfwd(Qc, argnums=(0, 1))(z, z)
        C = C - Qd
        K = K - Qy

    def g(y):
        cfg, _, _ = chart(y, z)
        return dd.constraint(sys, cfg)

    G = jax.jacfwd(g)(z) if sys.has_fluid else jnp.zeros((0, free.shape[0]))
    return M, C, K, G


def linearise(sys: TubeSystem, state: State) -> LinearSystem:
    """Linearised equations (M, C, K) about the equilibrium ``state`` (wall at rest, steady
    flux; e.g. from :func:`flexitube.dynamics.equilibrium.equilibrium`), constraint
    eliminated. Units: SI per coordinate (m, rad, m³)."""
    free = _free_index(sys)
    M, C, K, G = (np.asarray(a) for a in _matrices(sys, state, jnp.asarray(free)))
    if G.shape[0]:
        Z = sla.null_space(G)
    else:
        Z = np.eye(M.shape[0])
    red = lambda A: Z.T @ A @ Z  # noqa: E731
    return LinearSystem(red(M), red(C), red(K), Z, M, C, K, G, free)


@dataclasses.dataclass
class Modes:
    """Eigenvalues ``lam`` (1/s; growth = Re λ, angular frequency = Im λ; sorted by |Im λ|,
    only Im λ ≥ 0 kept) and mode shapes ``shapes`` (reduced coordinates × modes)."""

    lam: np.ndarray
    shapes: np.ndarray


def modes(lin: LinearSystem, *, max_frequency: float | None = None) -> Modes:
    """Eigen-analysis of λ²M + λC + K (state-space pencil, SciPy); infinite/spurious
    eigenvalues are removed, and those with |λ| > ``max_frequency`` (rad/s) if given."""
    n = lin.M.shape[0]
    I, O = np.eye(n), np.zeros((n, n))
    A = np.block([[O, I], [-lin.K, -lin.C]])
    B = np.block([[I, O], [O, lin.M]])
    lam, V = sla.eig(A, B)
    ok = np.isfinite(lam)
    if max_frequency is not None:
        ok &= np.abs(lam) <= max_frequency
    ok &= lam.imag >= -1e-9 * np.maximum(1.0, np.abs(lam))
    lam, V = lam[ok], V[:n, ok]
    order = np.argsort(np.abs(lam.imag) + 1e-12 * np.abs(lam.real))
    return Modes(lam[order], V[:, order])


def growth_rate(lin: LinearSystem, *, max_frequency: float | None = None):
    """(max Re λ, Im λ of that mode) over the finite spectrum, 1/s and rad/s."""
    md = modes(lin, max_frequency=max_frequency)
    k = int(np.argmax(md.lam.real))
    return float(md.lam.real[k]), float(abs(md.lam.imag[k]))


def stiffness_margin(lin: LinearSystem) -> float:
    """Smallest eigenvalue of the symmetric part of the reduced K (divergence when it crosses
    zero; for conservative gyroscopic systems this is the static-instability criterion)."""
    Ks = 0.5 * (lin.K + lin.K.T)
    Ms = 0.5 * (lin.M + lin.M.T)
    ev = sla.eigvalsh(Ks, Ms + 1e-300 * np.eye(len(Ms)))
    return float(ev.min())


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
    and the angular frequency ``frequency`` (rad/s) of the critical mode."""

    value: float
    kind: str
    frequency: float


def critical_parameter(make_system, lo: float, hi: float, *, n_scan: int = 8,
                       xtol: float = 1e-6, max_frequency: float | None = None,
                       equilibrium_steps: int = 1, metric: str = "growth") -> Critical | None:
    """First value in [lo, hi] where the discrete system ``make_system(value)`` loses
    stability, by a scan of ``n_scan`` points then Brent's method. Each evaluation solves the
    equilibrium and linearises about it. ``metric="growth"``: max Re λ crosses 0 (flutter or
    divergence of non-conservative systems); ``"stiffness"``: the smallest eigenvalue of the
    symmetric stiffness crosses 0 (divergence of conservative, e.g. supported, tubes — robust
    where the spectrum is neutral below the threshold). Returns ``None`` if stable over the
    whole interval."""
    from scipy.optimize import brentq

    def growth(x):
        s = make_system(x)
        eq = equilibrium(s, steps=equilibrium_steps)
        lin = linearise(s, eq.state)
        if metric == "stiffness":
            return -stiffness_margin(lin), 0.0
        return growth_rate(lin, max_frequency=max_frequency)

    xs = np.linspace(lo, hi, n_scan)
    prev = None
    for x in xs:
        g, w = growth(x)
        if prev is not None and prev[1] <= 0 < g:
            xc = brentq(lambda v: growth(v)[0], prev[0], x, xtol=xtol)
            if metric == "stiffness":
                return Critical(float(xc), "divergence", 0.0)
            _, wc = growth(xc)
            kind = "divergence" if wc < 1e-6 else "flutter"
            return Critical(float(xc), kind, float(wc if kind == "flutter" else 0.0))
        prev = (x, g)
    return None


def critical_flow_speed(sys: TubeSystem, u_max: float, *, u_min: float = 0.0, **kw):
    """Inflow speed (m/s) in [u_min, u_max] at which ``sys`` loses stability (see
    :func:`critical_parameter`)."""
    return critical_parameter(lambda u: sys.with_flow_speed(u), u_min, u_max, **kw)
