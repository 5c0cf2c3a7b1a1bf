"""General 3D travelling waves: orbits of the spatial reduced ODE (docs/theory/waves.md §3.6).

State z = (R, q, 𝔪) (position, frame quaternion, 𝔪 = m − c²𝕀Ω in the body frame) with
R' = ΛΓ, q' = ½ q ⊗ (0, Ω), 𝔪' = −Ω × 𝔪 − Γ × Λᵀ N; the strains (Ω, Γ) solve the force and
moment integrals (6 equations; 3 when inextensible). This is the travelling-wave analogue of
Kirchhoff's kinetic analogy: for an isotropic tube it is integrable, and its bounded orbits
are in general quasi-periodic in 3D (periodic: the planar families and the helices). The
module integrates such orbits from given data and is also an independent implementation used
to cross-check the planar code.
"""

from __future__ import annotations

import dataclasses
import math
from functools import partial

import jax
import numpy as np
from scipy.integrate import solve_ivp

from flexitube._jax import jnp
from flexitube.errors import check_range
from flexitube.waves import reduced
from flexitube.waves.common import wave_constants
from flexitube.waves.planar import build_profile
from flexitube.waves.profile import NoWaveError, WaveProfile
from flexitube.waves.reduced import WaveConstants


@partial(jax.jit, static_argnames=("inextensible", "fast"))
def _rhs_flat(tube, k, Nc, z, guess, inextensible, fast=False):
    dz, a, ok, det = reduced.spatial_rhs(tube, k, Nc, z, guess, inextensible, fast)
    flag = (ok <= 1e-14).astype(float) if fast else ok.astype(float)
    return jnp.concatenate([dz, a, jnp.array([flag, det])])


@jax.jit
def _moment_of(tube, k, Omega, Gamma):
    """𝔪 = m − c²𝕀Ω (body, N m) at given strains (μ from Bernoulli)."""
    r_m, _ = reduced.constitutive_residual(tube, k, Omega, Gamma, jnp.zeros(3), jnp.zeros(3))
    return r_m


class _Singular(Exception):
    pass


class SpatialSystem:
    """The 3D reduced ODE as a NumPy callable (warm-started Newton, sign check of det J)."""

    def __init__(self, tube, k, Nc, inextensible, z0, a0):
        self.tube, self.k, self.inext = tube, k, inextensible
        self.Nc = jnp.asarray(Nc, float)
        self.na = 3 if inextensible else 6
        self.guess = jnp.asarray(a0, float)
        out = self._eval(z0)
        if out[10 + self.na] != 1.0:
            raise _Singular("strain equations have no solution at the starting point")
        self.det_sign = math.copysign(1.0, out[-1])
        self.guess = jnp.asarray(out[10 : 10 + self.na])

    def _eval(self, z):
        zj = jnp.asarray(z)
        out = np.asarray(_rhs_flat(self.tube, self.k, self.Nc, zj, self.guess, self.inext, True))
        if out[10 + self.na] != 1.0:  # warm start not good enough: Newton to convergence
            out = np.asarray(_rhs_flat(self.tube, self.k, self.Nc, zj, self.guess, self.inext))
        return out

    def __call__(self, xi, z):
        out = self._eval(z)
        if out[10 + self.na] != 1.0 or not np.all(np.isfinite(out)) or out[-1] * self.det_sign <= 0:
            raise _Singular(f"strain equations singular at xi = {xi:.6g} m")
        self.guess = jnp.asarray(out[10 : 10 + self.na])
        return out[:10]


@dataclasses.dataclass(frozen=True)
class SpatialWave:
    """A 3D orbit of the reduced equations on ξ ∈ [0, length] (not necessarily periodic).

    Fields: ``tube``, ``constants``, ``load`` N (3,) N, ``inextensible``, ``state0``
    z(0) = (R, q, 𝔪) (10,), ``strains0`` (Ω, Γ) or Ω at ξ = 0, ``length`` (m),
    ``parameters``, ``rtol``.
    """

    tube: object
    constants: WaveConstants
    load: np.ndarray
    inextensible: bool
    state0: np.ndarray
    strains0: np.ndarray
    length: float
    parameters: dict
    rtol: float = 1e-12
    family: str = "spatial"

    def integrate(self, xi_eval):
        """States z (n,10) and strains (n,6) (Ω, Γ) at increasing ξ ∈ [0, length]."""
        xi_eval = np.asarray(xi_eval, float)
        sysm = SpatialSystem(
            self.tube, self.constants, self.load, self.inextensible, self.state0, self.strains0
        )
        scale = np.concatenate(
            [
                np.full(3, self.length / (2 * np.pi)),
                np.ones(4),
                np.full(3, float(np.max(np.abs(self.state0[7:]))) + 1e-30),
            ]
        )
        try:
            sol = solve_ivp(
                sysm,
                (0.0, float(xi_eval[-1])),
                self.state0,
                method="DOP853",
                t_eval=xi_eval,
                rtol=self.rtol,
                atol=self.rtol * scale,
            )
        except _Singular as exc:
            raise NoWaveError("speed", f"no smooth wave: {exc}") from None
        Z = sol.y.T
        A = np.zeros((Z.shape[0], 6))
        sysm.guess = jnp.asarray(self.strains0, float)
        for i, z in enumerate(Z):  # warm-started along the orbit
            a = sysm._eval(z)[10 : 10 + sysm.na]
            sysm.guess = jnp.asarray(a)
            A[i, :3] = a[:3]
            A[i, 3:] = a[3:] if not self.inextensible else (1.0, 0.0, 0.0)
        return Z, A

    def profile(self, n: int = 257) -> WaveProfile:
        """The orbit sampled at n points ξ ∈ [0, length]."""
        xi = np.linspace(0.0, self.length, int(n))
        Z, A = self.integrate(xi)
        Lam = np.stack([np.asarray(reduced.quat_to_matrix(jnp.asarray(q))) for q in Z[:, 3:7]])
        return build_profile(
            "spatial",
            self.tube,
            self.constants,
            xi,
            Z[:, :3],
            Lam,
            A[:, :3],
            A[:, 3:],
            np.asarray(self.load, float),
            self.inextensible,
            wavelength=math.inf,
            shift=np.full(3, np.nan),
            parameters=self.parameters,
        )


def spatial_wave(
    tube,
    *,
    speed: float,
    load,
    Omega0,
    Gamma0=None,
    length: float,
    flow_speed: float = 0.0,
    pressure: float = 0.0,
    inextensible: bool = False,
    quaternion0=(1.0, 0.0, 0.0, 0.0),
    rtol: float = 1e-12,
) -> SpatialWave:
    """A 3D travelling wave from initial strains: integrate the spatial reduced ODE (§3.6).

    Parameters (SI): ``speed`` c, ``load`` N (3,) N (spatial, constant), ``Omega0`` the body
    curvature/twist at ξ = 0 (1/m), ``Gamma0`` the strain there (extensible; default: solved
    from the force integral given Ω0), ``length`` of ξ to cover (m), ``flow_speed`` u0,
    ``pressure`` p0, ``inextensible`` (Γ ≡ E1), ``quaternion0`` the frame at ξ = 0.
    𝔪(0) is computed from the model at (Ω0, Γ0).
    """
    k = wave_constants(tube, speed, flow_speed, pressure)
    L = check_range("length", length, 0.0, None, lo_open=True)
    q0 = np.asarray(quaternion0, float)
    q0 = q0 / np.linalg.norm(q0)
    Lam0 = np.asarray(reduced.quat_to_matrix(jnp.asarray(q0)))
    Nc = np.asarray(load, float)
    O0 = jnp.asarray(Omega0, float)
    if inextensible:
        G0 = jnp.array([1.0, 0.0, 0.0])
    elif Gamma0 is None:

        def fres(g):
            _, r_n = reduced.constitutive_residual(
                tube, k, O0, g, jnp.zeros(3), jnp.asarray(Lam0.T @ Nc)
            )
            return r_n

        G0, ok, _ = reduced._newton(fres, jnp.array([1.0, 0.0, 0.0]))
        if not bool(ok):
            raise NoWaveError("load", "no strain balances the load at xi = 0", list(Nc))
    else:
        G0 = jnp.asarray(Gamma0, float)
    mm0 = np.asarray(_moment_of(tube, k, O0, G0))
    z0 = np.concatenate([np.zeros(3), q0, mm0])
    a0 = np.asarray(O0) if inextensible else np.concatenate([np.asarray(O0), np.asarray(G0)])
    params = dict(
        family="spatial",
        speed=speed,
        load=list(map(float, Nc)),
        Omega0=list(map(float, np.asarray(O0))),
        length=L,
        flow_speed=flow_speed,
        pressure=pressure,
        inextensible=inextensible,
    )
    return SpatialWave(tube, k, Nc, inextensible, z0, a0, L, params, rtol)
