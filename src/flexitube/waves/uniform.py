"""Family (d): uniform sliding waves — the ring (closed loop) and its 3D version, the helix.

With Ω, Γ constant and N parallel to the body vector Ω (docs/theory/waves.md §3.5):

* force:  n(Ω, Γ, μ) − T Γ = ν Ω  (Λᵀ N is constant only if it is parallel to Ω);
* moment: Ω × (m − c² 𝕀 Ω − ν Γ) = 0.

For the planar ring Ω = (0, 0, 2π/L) and ν = 0: the single *hoop balance*
n₁(Γ1) = T Γ1, i.e. ∂F/∂Γ1 + μ ∂(A|Γ|)/∂Γ1 = (m_t c² + ρ m0²/Q) Γ1 with μ from Bernoulli,
while the moment is uniform and automatically balanced (model.md §5.3(d)). The ring of
reference length L rotates rigidly at angular velocity −cκ₀ (sliding = rotating). These are
exact solutions of the full model for any area law. For a closed loop the enclosed fluid
volume V = L·A|Γ| may be prescribed instead of the pressure; the Bernoulli constant is then
its multiplier.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import numpy as np
from scipy.optimize import brentq

from flexitube._jax import jnp
from flexitube.errors import ParameterError, check_range
from flexitube.waves.common import wave_constants
from flexitube.waves.planar import build_profile
from flexitube.waves.profile import NoWaveError, WaveProfile
from flexitube.waves.reduced import (
    E1,
    WaveConstants,
    constitutive_residual,
    flow_fields,
    tube_volume_density,
)


@jax.jit
def _hoop(tube, k, kappa0, lam):
    """Hoop residual n₁ − TΓ1 (N) of the ring with Γ = (λ, 0, 0), Ω = (0, 0, κ₀)."""
    Omega = jnp.array([0.0, 0.0, kappa0])
    Gamma = jnp.array([lam, 0.0, 0.0])
    _, r_n = constitutive_residual(tube, k, Omega, Gamma, jnp.zeros(3), jnp.zeros(3))
    return r_n[0]


_hoop_many = jax.jit(jax.vmap(_hoop, in_axes=(None, None, None, 0)))


@jax.jit
def _hoop_parts(tube, k, kappa0, lam):
    """(∂F/∂Γ1 − TΓ1, ∂(A|Γ|)/∂Γ1, Q) at the ring state, with μ treated as unknown."""
    Omega = jnp.array([0.0, 0.0, kappa0])
    Gamma = jnp.array([lam, 0.0, 0.0])
    Q, _, _, T = flow_fields(tube, k, Omega, Gamma)
    from flexitube.model.lagrangian import internal_force_and_moment

    n0, _ = internal_force_and_moment(tube, Omega, Gamma, 0.0)
    dq = jax.grad(lambda g: tube_volume_density(tube, Omega, g))(Gamma)
    return n0[0] - T * lam, dq[0], Q


@dataclasses.dataclass(frozen=True)
class UniformWave:
    """A wave with uniform strains (ring or helix); all attributes SI.

    ``family`` ("d" ring, "helix"), ``tube``, ``constants`` (c, m0, P_B), ``Omega``,
    ``Gamma`` (body, constant), ``load`` N (3,) spatial at ξ = 0 (n = TΛΓ + N),
    ``wavelength`` (the ring's reference length L, or the reference length of one helical
    turn 2π/|Ω|), ``parameters`` (inputs and derived geometry), ``other_roots`` (other hoop
    solutions Γ1 for the ring).
    """

    family: str
    tube: object
    constants: WaveConstants
    Omega: np.ndarray
    Gamma: np.ndarray
    load: np.ndarray
    wavelength: float
    parameters: dict
    other_roots: tuple = ()

    def frames(self, xi):
        """R(ξ) (n,3) m and Λ(ξ) (n,3,3): Λ = exp(ξ Ω̂), R = ∫₀^ξ Λ Γ (closed forms)."""
        xi = np.asarray(xi, float)
        Om = np.asarray(self.Omega, float)
        wn = float(np.linalg.norm(Om))
        e = Om / wn
        K = np.array([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])
        ang = wn * xi
        Lam = (
            np.eye(3)[None]
            + np.sin(ang)[:, None, None] * K[None]
            + (1 - np.cos(ang))[:, None, None] * (K @ K)[None]
        )
        G = np.asarray(self.Gamma, float)
        g_par = e @ G
        g_perp = G - g_par * e
        R = (
            g_par * xi[:, None] * e[None]
            + (np.sin(ang) / wn)[:, None] * g_perp[None]
            + ((1 - np.cos(ang)) / wn)[:, None] * np.cross(e, g_perp)[None]
        )
        return R, Lam

    def profile(self, n: int = 257, periods: float = 1.0) -> WaveProfile:
        """The wave sampled at n points ξ ∈ [0, periods·wavelength] (inclusive)."""
        xi = np.linspace(0.0, periods * self.wavelength, int(n))
        R, Lam = self.frames(xi)
        Om = np.tile(self.Omega, (xi.size, 1))
        Ga = np.tile(self.Gamma, (xi.size, 1))
        planar = self.family == "d"
        angle = float(self.Omega[2]) * xi if planar else None
        shift = self.frames(np.array([self.wavelength]))[0][0]
        return build_profile(
            self.family,
            self.tube,
            self.constants,
            xi,
            R,
            Lam,
            Om,
            Ga,
            self.load,
            False,
            wavelength=self.wavelength,
            shift=shift,
            parameters=self.parameters,
            angle=angle,
        )


@jax.jit
def _ring_volume(tube, kappa0, lam):
    return tube_volume_density(tube, jnp.array([0.0, 0.0, kappa0]), jnp.array([lam, 0.0, 0.0]))


_ring_volume_many = jax.jit(jax.vmap(_ring_volume, in_axes=(None, None, 0)))


def ring_roots(tube, k: WaveConstants, kappa0: float, lam_max: float = 10.0, n: int = 2000):
    """All stretches Γ1 ∈ (0, lam_max] with a positive flow area solving the hoop balance.

    Sign changes of the hoop residual on n points, refined by Brent's method.
    """
    lam = np.linspace(lam_max / n, lam_max, n)
    f = np.asarray(_hoop_many(tube, k, float(kappa0), jnp.asarray(lam)))
    f = np.where(
        np.asarray(_ring_volume_many(tube, float(kappa0), jnp.asarray(lam))) > 0, f, np.nan
    )
    roots = []
    for i in range(n - 1):
        if np.isfinite(f[i]) and np.isfinite(f[i + 1]) and f[i] * f[i + 1] < 0:
            r = brentq(
                lambda x: float(_hoop(tube, k, float(kappa0), x)),
                lam[i],
                lam[i + 1],
                xtol=1e-15,
                rtol=1e-15,
            )
            roots.append(r)
        elif f[i] == 0:
            roots.append(float(lam[i]))
    return roots


def ring_wave(
    tube,
    *,
    length: float,
    speed: float = 0.0,
    flow_speed: float = 0.0,
    pressure: float | None = None,
    volume: float | None = None,
) -> UniformWave:
    """Family (d): the sliding (rigidly rotating) ring of reference length L (waves.md §3.5).

    Parameters (SI): ``length`` L (m; reference curvature κ₀ = 2π/L), ``speed`` c (m/s; the
    ring rotates at −cκ₀ rad/s), ``flow_speed`` u0 (m/s, fixes m0 = A0(u0 − c)), and exactly
    one of ``pressure`` p0 (Pa at the reference section; sets P_B) or ``volume`` V (m³,
    enclosed fluid; P_B follows from the hoop balance). Returns a :class:`UniformWave`
    whose stretch Γ1 is the hoop root nearest 1 (``other_roots`` lists the others); raises
    :class:`NoWaveError` where no root exists.
    """
    L = check_range("length", length, 0.0, None, lo_open=True)
    kap0 = 2.0 * math.pi / L
    if (pressure is None) == (volume is None):
        raise ParameterError("pressure", "give exactly one of pressure and volume", pressure)
    if pressure is not None:
        k = wave_constants(tube, speed, flow_speed, pressure)
        roots = ring_roots(tube, k, kap0)
        if not roots:
            raise NoWaveError(
                "speed",
                "no ring: the hoop balance has no root with 0 < stretch <= 4 "
                "(centrifugal and pressure loads exceed the axial stiffness)",
                speed,
            )
        roots.sort(key=lambda r: abs(r - 1.0))
        lam, others = roots[0], tuple(roots[1:])
    else:
        V = check_range("volume", volume, 0.0, None, lo_open=True)
        k0 = wave_constants(tube, speed, flow_speed, 0.0)
        target = V / L

        def vol(lam):
            return float(_hoop_parts(tube, k0, kap0, lam)[2]) - target

        lam_grid = np.linspace(0.02, 4.0, 400)
        vals = np.array([vol(x) for x in lam_grid])
        idx = np.nonzero(vals[:-1] * vals[1:] < 0)[0]
        if idx.size == 0:
            raise NoWaveError("volume", "no stretch in (0, 4] encloses this fluid volume", volume)
        cands = [brentq(vol, lam_grid[i], lam_grid[i + 1], xtol=1e-15, rtol=1e-15) for i in idx]
        cands.sort(key=lambda r: abs(r - 1.0))
        lam, others = cands[0], tuple(cands[1:])
        # hoop balance is linear in μ: μ = −(∂F/∂Γ1 − TΓ1)/∂(A|Γ|)/∂Γ1; P_B from Bernoulli
        a, dq, Q = (float(v) for v in _hoop_parts(tube, k0, kap0, lam))
        mu = -a / dq
        w = k0.m0 / Q
        PB = 0.5 * float(tube.fluid_density) * w * w * lam * lam - mu
        k = WaveConstants(c=k0.c, m0=k0.m0, PB=PB)
    Omega = np.array([0.0, 0.0, kap0])
    Gamma = np.array([lam, 0.0, 0.0])
    _, _, mu, T = (float(v) for v in flow_fields(tube, k, jnp.asarray(Omega), jnp.asarray(Gamma)))
    params = dict(
        family="d",
        length=L,
        speed=float(speed),
        flow_speed=float(flow_speed),
        pressure=(-mu if pressure is None else float(pressure)),
        stretch=lam,
        radius=lam / kap0,
        angular_velocity=-float(speed) * kap0,
        volume=float(L * float(tube_volume_density(tube, jnp.asarray(Omega), jnp.asarray(Gamma)))),
        other_stretches=list(others),
        sliding_tension=T,
    )
    return UniformWave("d", tube, k, Omega, Gamma, np.zeros(3), L, params, others)


# ----------------------------------------------------------------------------------- helix


def _helix_residual(x, tube, k, Omega):
    Gamma, nu = x[:3], x[3]
    Q, w, mu, T = flow_fields(tube, k, Omega, Gamma)
    from flexitube.model.lagrangian import internal_force_and_moment

    n, m = internal_force_and_moment(tube, Omega, Gamma, mu)
    r_n = n - T * Gamma - nu * Omega
    mm = m - k.c**2 * tube.rotary_inertia * Omega
    r_m = jnp.cross(Omega, mm - nu * Gamma)
    return jnp.concatenate([r_n, r_m])


@jax.jit
def _helix_solve(tube, k, Omega, x0):
    """Gauss–Newton for (Γ, ν) on the 6 (rank-5) helix equations; returns (x, residual)."""
    fun = lambda x: _helix_residual(x, tube, k, Omega)  # noqa: E731
    x = x0
    for _ in range(30):
        J = jax.jacfwd(fun)(x)
        r = fun(x)
        dx = jnp.linalg.lstsq(J, -r)[0]
        x = x + dx
    return x, fun(x)


def helix_wave(
    tube,
    *,
    curvature: float,
    twist: float,
    speed: float = 0.0,
    flow_speed: float = 0.0,
    pressure: float = 0.0,
) -> UniformWave:
    """3D sliding helix with uniform body curvature Ω = (twist, 0, curvature) (waves.md §3.5).

    Parameters (SI): ``curvature`` Ω₃ (1/m, bending about E3), ``twist`` Ω₁ (1/m; for an
    inextensible, unshearable tube these are the Frenet curvature and torsion of the centre
    line), ``speed`` c, ``flow_speed`` u0, ``pressure`` p0. Solves for the strain Γ and the
    axial force ν (N = ν Λ Ω); the helix axis is Λ(0)Ω/|Ω|. Derived geometry (radius, pitch)
    is in ``parameters``. Raises :class:`NoWaveError` if the equations have no solution
    (e.g. an anisotropic section, or a characteristic speed).
    """
    k = wave_constants(tube, speed, flow_speed, pressure)
    kap = check_range("curvature", curvature)
    tw = check_range("twist", twist)
    if kap == 0 and tw == 0:
        raise ParameterError("curvature", "curvature and twist must not both vanish", curvature)
    Omega = jnp.array([tw, 0.0, kap])
    x, r = _helix_solve(tube, k, Omega, jnp.array([1.0, 0.0, 0.0, 0.0]))
    x, r = np.asarray(x), np.asarray(r)
    scale_n = float(np.max(np.abs(tube.shear_stiffness)))
    scale_m = float(np.max(np.abs(tube.bending_stiffness))) * float(np.linalg.norm(Omega)) ** 2
    if not (
        np.all(np.isfinite(x))
        and np.max(np.abs(r[:3])) < 1e-10 * scale_n
        and np.max(np.abs(r[3:])) < 1e-10 * scale_m
    ):
        raise NoWaveError("curvature", "the helix equations have no solution here", curvature)
    Gamma, nu = x[:3], float(x[3])
    Om = np.asarray(Omega)
    wn = float(np.linalg.norm(Om))
    e = Om / wn
    g_par = float(e @ Gamma)
    g_perp = float(np.linalg.norm(Gamma - g_par * e))
    turn = 2.0 * math.pi / wn
    params = dict(
        family="helix",
        curvature=kap,
        twist=tw,
        speed=float(speed),
        flow_speed=float(flow_speed),
        pressure=float(pressure),
        axial_force=nu * wn,
        radius=g_perp / wn,
        pitch=g_par * turn,
        Gamma=list(map(float, Gamma)),
    )
    return UniformWave("helix", tube, k, Om, Gamma, nu * Om, turn, params)


__all__ = ["UniformWave", "helix_wave", "ring_roots", "ring_wave", "E1"]
