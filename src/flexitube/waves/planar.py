"""Planar travelling waves as orbits of the reduced ODE (docs/theory/waves.md §2–3).

:class:`PlanarWave` holds one wave: the tube, its constants (c, m0, P_B), the constant force N
and the state z = (x, y, θ, 𝔪₃) at ξ = 0. It samples itself by integrating the reduced ODE
(:func:`flexitube.waves.reduced.planar_rhs`) with SciPy's DOP853, or by a closed form when the
family has one (family (a)). Families (a)–(c) all build :class:`PlanarWave` objects.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from functools import partial

import jax
import numpy as np
from scipy.integrate import solve_ivp

from flexitube._jax import jnp
from flexitube.waves import reduced
from flexitube.waves.profile import NoWaveError, WaveProfile
from flexitube.waves.reduced import WaveConstants


@partial(jax.jit, static_argnames=("inextensible", "fast"))
def _rhs_flat(tube, k, Nc, z, guess, inextensible, fast=False):
    dz, a, ok, det = reduced.planar_rhs(tube, k, Nc, z, guess, inextensible, fast)
    flag = (ok <= 1e-14).astype(float) if fast else ok.astype(float)
    return jnp.concatenate([dz, a, jnp.array([flag, det])])


@partial(jax.jit, static_argnames=("inextensible",))
def _strains_along(tube, k, Nc, theta, mm3, guess, inextensible):
    """Strains at a sequence of (θ, 𝔪₃), each Newton solve warm-started from the previous."""

    def step(g, tm):
        a, ok, det = reduced.planar_strains(tube, k, Nc, tm[0], tm[1], g, inextensible)
        return a, (a, ok, det)

    _, (a, ok, det) = jax.lax.scan(step, guess, jnp.stack([theta, mm3], axis=1))
    return a, ok, det


class _Singular(Exception):
    pass


class PlanarSystem:
    """The planar reduced ODE z' = f(z) as a NumPy callable for :func:`scipy.integrate.solve_ivp`.

    Each call solves the algebraic strain equations (Newton, warm-started from the previous
    call) and checks that the Jacobian keeps the sign it has at the starting point: a sign
    change means the profile reached a characteristic speed (extensible) or a loss of
    convexity of the bending law (inextensible), where no smooth wave continues.
    """

    def __init__(self, tube, k: WaveConstants, Nc, inextensible: bool, z0, a0):
        self.tube, self.k, self.inextensible = tube, k, inextensible
        self.Nc = jnp.asarray(Nc, dtype=float)
        self.na = 1 if inextensible else 3
        self.guess = jnp.asarray(a0, dtype=float)
        out = np.asarray(
            _rhs_flat(tube, k, self.Nc, jnp.asarray(z0, float), self.guess, inextensible)
        )
        if out[4 + self.na] != 1.0 or not np.all(np.isfinite(out)):
            raise _Singular("strain equations have no solution at the starting point")
        self.det_sign = math.copysign(1.0, out[-1])
        self.guess = jnp.asarray(out[4 : 4 + self.na])
        self.nfev = 0

    def __call__(self, xi, z):
        zj = jnp.asarray(z)
        out = np.asarray(
            _rhs_flat(self.tube, self.k, self.Nc, zj, self.guess, self.inextensible, True)
        )
        if out[4 + self.na] != 1.0:  # warm start not good enough: Newton to convergence
            out = np.asarray(
                _rhs_flat(self.tube, self.k, self.Nc, zj, self.guess, self.inextensible)
            )
        self.nfev += 1
        if out[4 + self.na] != 1.0 or not np.all(np.isfinite(out)) or out[-1] * self.det_sign <= 0:
            raise _Singular(f"strain equations singular at xi = {xi:.6g} m")
        self.guess = jnp.asarray(out[4 : 4 + self.na])
        return out[:4]

    def strains(self, theta, mm3, guess=None):
        """Strains a (n, na) at states (θ, 𝔪₃) (arrays along the orbit, in order)."""
        g = self.guess if guess is None else jnp.asarray(guess, float)
        a, ok, det = reduced.bucketed(
            lambda th, mm: _strains_along(self.tube, self.k, self.Nc, th, mm, g, self.inextensible),
            np.asarray(theta, float),
            np.asarray(mm3, float),
        )
        if not bool(np.all(ok)) or bool(np.any(det * self.det_sign <= 0)):
            raise _Singular("strain equations singular along the orbit")
        return np.asarray(a)


def ode_tolerances(scale_length: float, scale_moment: float, rtol: float):
    """Absolute tolerances for z = (x, y, θ, 𝔪₃): rtol times (L, L, 1, M) (m, m, rad, N m)."""
    return rtol * np.array([scale_length, scale_length, 1.0, scale_moment])


@dataclasses.dataclass(frozen=True)
class PlanarWave:
    """One planar travelling wave (periodic unless ``wavelength`` is inf).

    Fields: ``family`` ("a", "b", "c"), ``tube``, ``constants`` (c, m0, P_B), ``load`` N (2,)
    in N (n = T r_s + N), ``inextensible`` (Γ ≡ E1), ``state0`` z(0) = (0, 0, θ0, 𝔪₃(0)),
    ``strains0`` the strains at ξ = 0 (Newton guess), ``wavelength`` Λ (m, ξ-period),
    ``shift`` R(Λ) − R(0) (2,) m, ``parameters`` (the user's inputs), ``closed_form`` an
    optional map ξ ↦ (θ, x, y, κ) (family (a)), ``rtol`` of the ODE integration.
    """

    family: str
    tube: object
    constants: WaveConstants
    load: np.ndarray
    inextensible: bool
    state0: np.ndarray
    strains0: np.ndarray
    wavelength: float
    shift: np.ndarray
    parameters: dict
    closed_form: Callable | None = None
    rtol: float = 1e-12
    scale_moment: float = 1.0

    # ---------------------------------------------------------------- sampling
    def system(self) -> PlanarSystem:
        """A fresh :class:`PlanarSystem` started at ξ = 0."""
        return PlanarSystem(
            self.tube, self.constants, self.load, self.inextensible, self.state0, self.strains0
        )

    def integrate(self, xi_eval) -> tuple[np.ndarray, np.ndarray]:
        """States z (n,4) and strains a (n, na) at increasing ξ ≥ 0 by the reduced ODE."""
        xi_eval = np.asarray(xi_eval, dtype=float)
        sysm = self.system()
        L = self.wavelength if math.isfinite(self.wavelength) else max(float(xi_eval.max()), 1e-3)
        atol = ode_tolerances(L / (2 * math.pi), self.scale_moment, self.rtol)
        t1 = float(xi_eval[-1])
        if t1 <= 0:
            Z = np.tile(self.state0, (len(xi_eval), 1))
        else:
            try:
                sol = solve_ivp(
                    sysm,
                    (0.0, t1),
                    self.state0,
                    method="DOP853",
                    t_eval=xi_eval,
                    rtol=self.rtol,
                    atol=atol,
                )
            except _Singular as exc:
                raise NoWaveError("speed", f"no smooth wave: {exc}") from None
            if sol.status != 0:
                raise NoWaveError("speed", f"reduced ODE failed: {sol.message}")
            Z = sol.y.T
        try:
            A = sysm.strains(Z[:, 2], Z[:, 3], guess=self.strains0)
        except _Singular as exc:
            raise NoWaveError("speed", f"no smooth wave: {exc}") from None
        return Z, A

    def evaluate(self, xi, method: str = "auto") -> dict:
        """θ (rad), x, y (m) and strains κ (1/m), Γ1, Γ2 at arbitrary ξ (m), any order.

        ``method``: "ode" (reduced ODE), "closed_form" (family (a) only) or "auto" (closed
        form when available). Periodic waves are evaluated on [0, Λ) and shifted by whole
        periods (positions by ``shift``).
        """
        xi = np.asarray(xi, dtype=float)
        use_cf = method == "closed_form" or (method == "auto" and self.closed_form is not None)
        if use_cf:
            if self.closed_form is None:
                raise ValueError("method: this family has no closed form")
            th, x, y, kap = self.closed_form(xi)
            Gam = np.zeros((xi.size, 2))
            Gam[:, 0] = 1.0
            return dict(theta=th, x=x, y=y, kappa=kap, Gamma=Gam)
        periodic = math.isfinite(self.wavelength)
        if periodic:
            p = np.floor(xi / self.wavelength)
            r = xi - p * self.wavelength
        else:
            if np.any(xi < 0):
                raise ValueError("xi: must be >= 0 for a non-periodic wave")
            p, r = np.zeros_like(xi), xi
        uniq, inv = np.unique(r, return_inverse=True)
        Z, A = self.integrate(uniq)
        Z, A = Z[inv], A[inv]
        x = Z[:, 0] + p * self.shift[0]
        y = Z[:, 1] + p * self.shift[1]
        if self.inextensible:
            Gam = np.zeros((xi.size, 2))
            Gam[:, 0] = 1.0
        else:
            Gam = A[:, 1:3]
        return dict(theta=Z[:, 2], x=x, y=y, kappa=A[:, 0], Gamma=Gam, mm3=Z[:, 3])

    def profile(self, n: int = 257, periods: float = 1.0, method: str = "auto") -> WaveProfile:
        """The wave sampled at n equally spaced ξ ∈ [0, periods·Λ] (inclusive), SI.

        For a non-periodic wave ``periods`` is ignored and ξ ∈ [0, parameters['length']].
        """
        L = self.wavelength if math.isfinite(self.wavelength) else self.parameters["length"]
        span = L * (periods if math.isfinite(self.wavelength) else 1.0)
        xi = np.linspace(0.0, span, int(n))
        return profile_from_samples(self, xi, self.evaluate(xi, method=method))


def profile_from_samples(wave: PlanarWave, xi, s: dict) -> WaveProfile:
    """Build a :class:`WaveProfile` from sampled θ, x, y, κ, Γ (fields from the model)."""
    n = xi.size
    Omega = np.zeros((n, 3))
    Omega[:, 2] = s["kappa"]
    Gamma = np.zeros((n, 3))
    Gamma[:, :2] = s["Gamma"]
    th = np.asarray(s["theta"])
    c_, s_ = np.cos(th), np.sin(th)
    Lam = np.zeros((n, 3, 3))
    Lam[:, 0, 0], Lam[:, 0, 1], Lam[:, 1, 0], Lam[:, 1, 1], Lam[:, 2, 2] = c_, -s_, s_, c_, 1.0
    position = np.stack([s["x"], s["y"], np.zeros(n)], axis=1)
    shift = np.array([wave.shift[0], wave.shift[1], 0.0])
    return build_profile(
        wave.family,
        wave.tube,
        wave.constants,
        xi,
        position,
        Lam,
        Omega,
        Gamma,
        np.array([wave.load[0], wave.load[1], 0.0]),
        wave.inextensible,
        wavelength=wave.wavelength,
        shift=shift,
        parameters=wave.parameters,
        angle=th,
    )


def build_profile(
    family,
    tube,
    k,
    xi,
    position,
    Lam,
    Omega,
    Gamma,
    Nc3,
    inextensible,
    *,
    wavelength,
    shift,
    parameters,
    angle=None,
) -> WaveProfile:
    """:class:`WaveProfile` from sampled positions (n,3), frames Λ (n,3,3), strains (n,3).

    Flow fields and constitutive n, m come from the model (:func:`reduced.pointwise_fields`);
    for an inextensible tube n is the reaction T Γ + Λᵀ N of the force integral; first
    integrals from the Lagrangian (:func:`reduced.first_integrals`).
    """
    f = reduced.bucketed(lambda O, G: reduced.pointwise_fields(tube, k, O, G), Omega, Gamma)
    if inextensible:
        # n is the reaction of the constraint Γ = E1: the force integral n = TΛΓ + N.
        force = f["tension"][:, None] * Gamma + np.einsum("nji,j->ni", Lam, Nc3)
    else:
        force = f["n"]
    lam = np.linalg.norm(Gamma, axis=1)
    fi = reduced.bucketed(
        lambda *a: reduced.first_integrals(tube, k.c, *a),
        position,
        Lam,
        Omega,
        Gamma,
        f["u"],
        f["Q"],
        -f["pressure"],
        force - f["n"],
    )
    quat = matrix_to_quat(Lam)
    curv = Omega[:, 2] if angle is not None else np.hypot(Omega[:, 1], Omega[:, 2])
    return WaveProfile(
        family=family,
        xi=np.asarray(xi, float),
        position=np.asarray(position, float),
        quaternion=quat,
        angle=None if angle is None else np.asarray(angle, float),
        Omega=np.asarray(Omega, float),
        Gamma=np.asarray(Gamma, float),
        curvature=curv,
        stretch=lam,
        area=f["area"],
        volume_density=f["Q"],
        u=f["u"],
        flow_speed=f["flow_speed"],
        fluid_speed=np.abs(f["u"] - k.c) * lam,
        pressure=f["pressure"],
        force=force,
        moment=f["m"],
        tension=np.einsum("ni,ni->n", force, Gamma) / lam,
        first_integrals=fi,
        speed=float(k.c),
        wavelength=float(wavelength),
        volume_flux=float(k.m0),
        bernoulli=float(k.PB),
        energy_flux=float(np.mean(fi["energy"])),
        shift=np.asarray(shift, float) if math.isfinite(wavelength) else np.full(3, np.nan),
        load=np.asarray(Nc3, float),
        moment_integral=fi["moment"][0],
        parameters=dict(parameters),
    )


def matrix_to_quat(R):
    """Unit quaternions (w, x, y, z), w ≥ 0, of rotation matrices R (n,3,3) (Shepperd's method)."""
    R = np.asarray(R, float)
    n = R.shape[0]
    q = np.zeros((n, 4))
    tr = np.trace(R, axis1=1, axis2=2)
    cand = np.stack([tr, R[:, 0, 0], R[:, 1, 1], R[:, 2, 2]], axis=1)
    i = np.argmax(cand, axis=1)
    for j in range(n):
        r = R[j]
        if i[j] == 0:
            t = np.sqrt(1.0 + tr[j]) * 2
            q[j] = [
                0.25 * t,
                (r[2, 1] - r[1, 2]) / t,
                (r[0, 2] - r[2, 0]) / t,
                (r[1, 0] - r[0, 1]) / t,
            ]
        elif i[j] == 1:
            t = np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2]) * 2
            q[j] = [
                (r[2, 1] - r[1, 2]) / t,
                0.25 * t,
                (r[0, 1] + r[1, 0]) / t,
                (r[0, 2] + r[2, 0]) / t,
            ]
        elif i[j] == 2:
            t = np.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2]) * 2
            q[j] = [
                (r[0, 2] - r[2, 0]) / t,
                (r[0, 1] + r[1, 0]) / t,
                0.25 * t,
                (r[1, 2] + r[2, 1]) / t,
            ]
        else:
            t = np.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1]) * 2
            q[j] = [
                (r[1, 0] - r[0, 1]) / t,
                (r[0, 2] + r[2, 0]) / t,
                (r[1, 2] + r[2, 1]) / t,
                0.25 * t,
            ]
    q *= np.where(q[:, :1] < 0, -1.0, 1.0)
    return q


# ------------------------------------------------------------------------------- orbit tools


@partial(jax.jit, static_argnames=("inextensible",))
def _turning(tube, k, Nc, theta, guess, inextensible):
    if inextensible:
        a = jnp.zeros(1)
        r = reduced.planar_residual(a, tube, k, Nc, theta, 0.0, True)
        return r[0], a, jnp.array(True)

    def force_res(g):
        a = jnp.array([0.0, g[0], g[1]])
        return reduced.planar_residual(a, tube, k, Nc, theta, 0.0, False)[1:]

    g, ok, _ = reduced._newton(force_res, guess)
    a = jnp.array([0.0, g[0], g[1]])
    r = reduced.planar_residual(a, tube, k, Nc, theta, 0.0, False)
    return r[0], a, ok


@partial(jax.jit, static_argnames=("inextensible",))
def strain_hessian(tube, k, Nc, theta, mm3, a, inextensible):
    """∂(residual)/∂a at a state: the Hessian of the reduced Routhian, symmetric (waves.md §2.4)."""
    return jax.jacfwd(lambda b: reduced.planar_residual(b, tube, k, Nc, theta, mm3, inextensible))(
        a
    )


def morse_index(tube, k, Nc, z, a, inextensible: bool) -> int:
    """Number of negative eigenvalues of the strain Hessian at state z with strains a.

    0 below every characteristic speed (bending, axial, shear all "subsonic"); it changes by
    one each time the wave speed crosses a characteristic speed of the local state.
    """
    J = np.asarray(
        strain_hessian(
            tube,
            k,
            jnp.asarray(Nc, float),
            float(z[2]),
            float(z[3]),
            jnp.asarray(a, float),
            inextensible,
        )
    )
    return int(np.sum(np.linalg.eigvalsh(0.5 * (J + J.T)) < 0))


def turning_state(tube, k, Nc, theta, inextensible: bool, guess=None):
    """State at a turning point of θ (κ = 0): returns (𝔪₃, a) with a the strains there.

    Solves the force equations for Γ at κ = 0 (extensible) and evaluates 𝔪₃ = m₃ − c²J₃·0
    from the model; used to start orbits of given amplitude θ_max.
    """
    g0 = jnp.array([1.0, 0.0]) if guess is None else jnp.asarray(guess, float)[-2:]
    mm, a, ok = _turning(tube, k, jnp.asarray(Nc, float), float(theta), g0, inextensible)
    if not bool(ok):
        raise NoWaveError("load", "force balance has no solution at the turning point", None)
    return float(mm), np.asarray(a)


def orbit_from_turning_point(
    tube,
    k: WaveConstants,
    Nc,
    theta_max: float,
    inextensible: bool,
    *,
    length_guess: float,
    rtol: float = 1e-12,
    scale_moment: float = 1.0,
    a_guess=None,
):
    """Integrate from the turning point θ = −θ_max (κ = 0) to the second upward θ = 0 crossing.

    Returns (Λ, z at the first upward crossing, strains there, shift R(ξ3) − R(ξ1)): one
    full period starting where θ = 0 and θ' > 0 (waves.md §3.3). Raises
    :class:`NoWaveError` if the strain equations become singular or no period is found
    within 4·``length_guess``.
    """
    mm0, a0 = turning_state(tube, k, Nc, -theta_max, inextensible, guess=a_guess)
    z0 = np.array([0.0, 0.0, -theta_max, mm0])
    try:
        sysm = PlanarSystem(tube, k, Nc, inextensible, z0, a0)
    except _Singular as exc:
        raise NoWaveError("speed", f"no smooth wave: {exc}") from None

    def ev(xi, z):
        return z[2]

    ev.direction = 1.0
    ev.terminal = 2
    atol = ode_tolerances(length_guess / (2 * math.pi), scale_moment, rtol)
    try:
        sol = solve_ivp(
            sysm, (0.0, 4.0 * length_guess), z0, method="DOP853", events=ev, rtol=rtol, atol=atol
        )
    except _Singular as exc:
        raise NoWaveError(
            "amplitude",
            f"no smooth wave of this amplitude at this speed: {exc} (a local characteristic "
            "speed or a loss of convexity is reached); lower the amplitude or the speed",
        ) from None
    t_ev, z_ev = sol.t_events[0], sol.y_events[0]
    if len(t_ev) < 2:
        raise NoWaveError("load", "no periodic orbit found (the tangent angle does not oscillate)")
    Lam = float(t_ev[1] - t_ev[0])
    z1 = np.array(z_ev[0])
    shift = np.array(z_ev[1][:2] - z_ev[0][:2])
    a1 = sysm.strains(np.array([z1[2]]), np.array([z1[3]]))[0]
    z1[:2] = 0.0
    z1[2] = 0.0  # the event located θ = 0 to round-off
    return Lam, z1, a1, shift
