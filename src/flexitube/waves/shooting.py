"""Family (c): extensible, shearable tube with any area law A(Ω, Γ) — shooting and continuation.

The planar reduced system (docs/theory/waves.md §3.3) is a one-degree-of-freedom Hamiltonian
system in ξ: the state (θ, 𝔪₃) with the strains (κ, Γ1, Γ2) solved from the force and moment
integrals. A wave of amplitude θ_max starts at the turning point θ = −θ_max, κ = 0; the orbit
closes by itself (energy integral), so the only shooting condition is the wavelength:
the load P is found such that the ξ-period equals the prescribed Λ. Continuation in amplitude,
wave speed, flow speed or pressure marches along a branch from a converged wave, extrapolating
the load, and locates where the branch ends (a characteristic speed reached along the profile,
loss of convexity, or a vanishing area) by bisection.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.special import ellipk

from flexitube.errors import ParameterError
from flexitube.waves.common import (
    check_amplitude,
    check_wavelength,
    effective_bending_stiffness,
    wave_constants,
)
from flexitube.waves.planar import PlanarWave, morse_index, orbit_from_turning_point
from flexitube.waves.profile import NoWaveError


def _elastica_length(Keff: float, P: float, theta_max: float) -> float:
    """ξ-period 4K(k)/ω_p of the elastica with stiffness Keff (N m²) under P (N)."""
    mod = math.sin(theta_max / 2)
    return 4.0 * ellipk(mod * mod) / math.sqrt(P / Keff)


def _orbit(tube, k, P, theta_max, length_guess, rtol, scale_moment):
    return orbit_from_turning_point(
        tube,
        k,
        np.array([-P, 0.0]),
        theta_max,
        False,
        length_guess=length_guess,
        rtol=rtol,
        scale_moment=scale_moment,
    )


def general_wave(
    tube,
    *,
    speed: float,
    amplitude: float,
    wavelength: float | None = None,
    load: float | None = None,
    flow_speed: float = 0.0,
    pressure: float = 0.0,
    load_guess: float | None = None,
    rtol: float = 1e-12,
    tol: float = 1e-12,
) -> PlanarWave:
    """Family (c): the planar wave of the full (extensible, shearable) model (waves.md §3.3).

    Parameters (SI): ``speed`` c (m/s), ``amplitude`` θ_max ∈ (0, π) rad, exactly one of
    ``wavelength`` Λ (ξ-period, m) and ``load`` P (N; the constant force is N = (−P, 0)),
    ``flow_speed`` u0 (m/s), ``pressure`` p0 (Pa) at the reference section, ``load_guess``
    (N) to start the shooting (default: the elastica value with the model's effective bending
    stiffness), ``rtol`` of the ODE, ``tol`` relative tolerance on the wavelength.

    Returns a :class:`~flexitube.waves.planar.PlanarWave` starting at θ = 0 (θ' > 0).
    Raises :class:`NoWaveError` when no smooth periodic orbit exists: a Jacobian of the
    strain equations changes sign along the orbit, i.e. the wave speed meets a local
    characteristic speed (shear, axial or bending) — waves.md §3.3.
    """
    th_max = check_amplitude(amplitude)
    k = wave_constants(tube, speed, flow_speed, pressure)
    Keff = effective_bending_stiffness(tube, k)
    if Keff == 0:
        raise NoWaveError(
            "speed", "the effective bending stiffness K - J c^2 - 2 A0 a_k p0 vanishes"
        )
    scale_m = abs(Keff) * 10.0
    if (wavelength is None) == (load is None):
        raise ParameterError("wavelength", "give exactly one of wavelength and load", wavelength)
    if load is not None:
        P = float(load)
        if not P * Keff > 0:
            raise NoWaveError("load", f"must have the sign of K_eff = {Keff:.6g} N m^2", load)
        Lg = _elastica_length(Keff, P, th_max)
        Lam, z1, a1, shift = _orbit(tube, k, P, th_max, Lg, rtol, scale_m)
    else:
        Lt = check_wavelength(wavelength)
        mod = math.sin(th_max / 2)
        P0 = Keff * (4.0 * ellipk(mod * mod) / Lt) ** 2 if load_guess is None else float(load_guess)
        if not P0 * Keff > 0:
            raise NoWaveError("load", f"guess must have the sign of K_eff = {Keff:.6g} N m^2", P0)
        sgn = math.copysign(1.0, P0)

        def F(q):
            res = _orbit(tube, k, sgn * math.exp(q), th_max, Lt, rtol, scale_m)
            return math.log(res[0] / Lt), res

        # secant in q = ln|P| on ln Λ: nearly linear (Λ ∝ |P|^{-1/2} for the elastica)
        q0 = math.log(abs(P0))
        f0, res = F(q0)
        q1 = q0 - 2.0 * f0 if abs(f0) > 1e-6 else q0 + 1e-4
        try:
            f1, res1 = F(q1)
        except NoWaveError:
            q1 = q0 - 0.5 * f0
            f1, res1 = F(q1)
        res = res1
        for _ in range(40):
            if abs(f1) < tol:
                break
            if f1 == f0:
                raise NoWaveError("wavelength", "shooting stalled", wavelength)
            q2 = q1 - f1 * (q1 - q0) / (f1 - f0)
            q2 = min(max(q2, q1 - 1.0), q1 + 1.0)  # limit the step in ln P
            q0, f0 = q1, f1
            q1 = q2
            f1, res = F(q1)
        else:
            raise NoWaveError("wavelength", "shooting did not converge", wavelength)
        P = sgn * math.exp(q1)
        Lam, z1, a1, shift = res
    index = morse_index(tube, k, np.array([-P, 0.0]), z1, a1, False)
    return PlanarWave(
        family="c",
        tube=tube,
        constants=k,
        load=np.array([-P, 0.0]),
        inextensible=False,
        state0=z1,
        strains0=a1,
        wavelength=float(Lam),
        shift=shift,
        parameters=dict(
            family="c",
            speed=speed,
            amplitude=th_max,
            wavelength=float(Lam),
            load=float(P),
            flow_speed=flow_speed,
            pressure=pressure,
            spatial_wavelength=float(shift[0]),
            kappa_max=float(a1[0]),
            stiffness_at_zero=Keff,
            index=index,
        ),
        rtol=rtol,
        scale_moment=scale_m,
    )


# ----------------------------------------------------------------------------- continuation


@dataclasses.dataclass(frozen=True)
class Branch:
    """A branch of waves from :func:`continuation`.

    ``parameter`` (name), ``values`` (converged values, in order), ``loads`` P (N),
    ``waves`` (the :class:`PlanarWave` objects), ``stopped_at`` the first value that
    failed (``None`` if the whole list converged), ``reason`` (why), ``limit`` the
    bisected end of the branch (``None`` unless ``locate_end``).
    """

    parameter: str
    values: list
    loads: list
    waves: list
    stopped_at: float | None
    reason: str
    limit: float | None


_CONTINUABLE = ("amplitude", "speed", "flow_speed", "pressure", "wavelength")


def continuation(
    tube,
    parameter: str,
    values,
    *,
    locate_end: bool = False,
    end_tol: float = 1e-3,
    **fixed,
) -> Branch:
    """Natural-parameter continuation of family (c) in one parameter (waves.md §3.4).

    ``parameter`` ∈ {"amplitude", "speed", "flow_speed", "pressure", "wavelength"};
    ``values`` the sequence to march through (SI); ``fixed`` the other keyword arguments of
    :func:`general_wave` (``wavelength`` must be among them unless it is the parameter).
    Each step starts the shooting from the load extrapolated (linearly in ln|P|) from the two
    previous waves. The march stops at the first value without a wave; with ``locate_end``
    the end of the branch between the last good and the first failed value is bisected to
    relative accuracy ``end_tol``.
    """
    if parameter not in _CONTINUABLE:
        raise ParameterError("parameter", f"one of {', '.join(_CONTINUABLE)}", parameter)
    vals, loads, waves = [], [], []
    stopped, reason = None, "completed"

    def guess(v):
        if len(loads) >= 2 and vals[-1] != vals[-2] and loads[-1] * loads[-2] > 0:
            q1, q2 = math.log(abs(loads[-2])), math.log(abs(loads[-1]))
            t = (v - vals[-1]) / (vals[-1] - vals[-2])
            return math.copysign(math.exp(q2 + t * (q2 - q1)), loads[-1])
        return loads[-1] if loads else None

    def solve(v, g):
        kw = dict(fixed)
        kw[parameter] = float(v)
        return general_wave(tube, load_guess=g, **kw)

    index0 = None

    def solve_same_branch(v, g):
        w = solve(v, g)
        if index0 is not None and w.parameters["index"] != index0:
            raise NoWaveError(
                parameter,
                "the branch ends: a characteristic speed was crossed (Morse index "
                f"of the strain equations changed from {index0} to {w.parameters['index']})",
                v,
            )
        return w

    for v in values:
        try:
            w = solve_same_branch(v, guess(v))
        except NoWaveError as exc:
            stopped, reason = float(v), str(exc)
            break
        if index0 is None:
            index0 = w.parameters["index"]
        vals.append(float(v))
        loads.append(w.parameters["load"])
        waves.append(w)
    limit = None
    if locate_end and stopped is not None and vals:
        good, bad = vals[-1], stopped
        g = loads[-1]
        while abs(bad - good) > end_tol * max(abs(good), abs(bad), 1e-300):
            mid = 0.5 * (good + bad)
            try:
                w = solve_same_branch(mid, g)
                good, g = mid, w.parameters["load"]
            except NoWaveError:
                bad = mid
        limit = 0.5 * (good + bad)
    return Branch(parameter, vals, loads, waves, stopped, reason, limit)


def box_wave(
    tube,
    *,
    speed: float,
    domain_length: float,
    n_waves: int = 1,
    flow_speed: float = 0.0,
    pressure: float = 0.0,
    amplitude_guess: float | None = None,
    rtol: float = 1e-12,
) -> PlanarWave:
    """Family (c) wave that fits a periodic box whose period equals its reference length.

    A straight periodic domain of reference length L with period vector L e_x (the
    simulator's ``topology="periodic"``) holds n waves only if the ξ-period and the spatial
    period are both L/n: Λ = D_x = L/n (the mean stretch compensates the waviness). Solves
    for the load P (N) and the amplitude θ_max (rad) by Newton's method on (ln P, θ_max).
    Inextensible waves (D < Λ) can never fit; extensible ones need a sliding tension
    (T = m_t c² + ρ m0²/Q) large enough to stretch the tube by ~θ_max²/4.
    """
    from scipy.optimize import root

    n = int(n_waves)
    if n < 1:
        raise ParameterError("n_waves", "must be an integer >= 1", n_waves)
    Lw = check_wavelength(domain_length) / n
    k = wave_constants(tube, speed, flow_speed, pressure)
    Keff = effective_bending_stiffness(tube, k)
    # first guess: mean stretch of the straight sliding state ~ θ_max²/4
    from flexitube.waves.existence import straight_state

    lam = straight_state(tube, speed, flow_speed, pressure, 0.0)[0]
    if not (math.isfinite(lam) and lam > 1.0):
        raise NoWaveError(
            "speed",
            "the sliding tension does not stretch the tube: no wave "
            "with spatial period equal to its reference period",
            speed,
        )
    th0 = amplitude_guess if amplitude_guess is not None else min(2.0 * math.sqrt(lam - 1), 2.0)
    scale_m = abs(Keff) * 10.0

    def F(v):
        P = math.copysign(math.exp(v[0]), Keff)
        th = float(v[1])
        if not 0 < th < math.pi:
            return [1e3, 1e3]
        try:
            Lam, _, _, shift = _orbit(tube, k, P, th, Lw, rtol, scale_m)
        except NoWaveError:
            return [1e3, 1e3]
        return [math.log(Lam / Lw), shift[0] / Lam - 1.0]

    mod = math.sin(th0 / 2)
    P0 = abs(Keff) * (4.0 * ellipk(mod * mod) / Lw) ** 2
    sol = root(F, [math.log(P0), th0], method="hybr", options=dict(xtol=1e-13))
    res = F(sol.x)
    if not (sol.success or max(abs(r) for r in res) < 1e-10) or max(abs(r) for r in res) > 1e-9:
        raise NoWaveError("speed", f"no wave fits the box (residual {res})", speed)
    P = math.copysign(math.exp(sol.x[0]), Keff)
    return general_wave(
        tube,
        speed=speed,
        amplitude=float(sol.x[1]),
        load=P,
        flow_speed=flow_speed,
        pressure=pressure,
        rtol=rtol,
    )
