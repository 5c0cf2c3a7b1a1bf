"""Family (b): inextensible, unshearable tube with curvature-dependent area A(κ) — quadratures.

With Γ ≡ E1, Q = A(κ), u − c = m0/A(κ) and μ(κ) = ½ρ m0²/A(κ)² − P_B (mass and Bernoulli
integrals), the moment integral becomes (docs/theory/waves.md §3.2; model.md §5.3(b))

    d/dξ G(κ) = −P sin θ,    G(κ) = m₃(κ) − J c² κ = (K − J c²) κ + μ(κ) A'(κ),

with N = (−P, 0). Multiplying by κ = θ' gives the energy integral H(κ) − P cos θ = E with
H(κ) = κ G(κ) − ∫₀^κ G = ∫₀^κ G'(k) k dk, and the wave follows by quadrature,
ξ = ∫ dθ / κ(θ). Inflectional waves of amplitude θ_max have E = −P cos θ_max, so
H(κ) = P (cos θ − cos θ_max). The flow (m0, P_B) renormalises the bending law through μ(κ)A'(κ):
the effective stiffness G'(κ) is K − Jc² − 2A0 a_κ p0 at κ = 0 (polynomial law) and varies
with κ. A smooth wave exists iff G'(κ) keeps the sign of P and A(κ) > 0 on the orbit.

G is computed from the model (``internal_force_and_moment`` via the reduced residual); the
quadratures use Gauss–Legendre rules in φ with θ = θ_max sin φ, which removes the square-root
singularity at the turning points (the integrand is analytic in φ).
"""

from __future__ import annotations

import math
from functools import partial

import jax
import numpy as np
from scipy.optimize import brentq

from flexitube._jax import jnp
from flexitube.errors import ParameterError
from flexitube.waves.common import (
    check_amplitude,
    check_wavelength,
    effective_bending_stiffness,
    wave_constants,
)
from flexitube.waves.planar import PlanarWave
from flexitube.waves.profile import NoWaveError
from flexitube.waves.reduced import bending_moment, flow_fields, planar_residual

_GL_W = 48  # Gauss–Legendre nodes for W(κ) = ∫₀^κ G (G is analytic: exponential convergence)


def _G(tube, k, kappa):
    """G(κ) = m₃ − c²J₃κ at Γ = E1 (N m), from the model."""
    return planar_residual(jnp.array([kappa]), tube, k, jnp.zeros(2), 0.0, 0.0, True)[0]


@jax.jit
def bending_law(tube, k, kappa):
    """G(κ) (N m), G'(κ) (N m²), H(κ) = κG − ∫₀^κ G (N) and A(κ) (m²) at an array of κ (1/m).

    waves.md (3.5)–(3.6); the integral ∫₀^κ G by a 48-point Gauss–Legendre rule.
    """
    x, w = np.polynomial.legendre.leggauss(_GL_W)
    x, w = jnp.asarray(0.5 * (x + 1.0)), jnp.asarray(0.5 * w)

    def one(kap):
        G = _G(tube, k, kap)
        dG = jax.grad(lambda q: _G(tube, k, q))(kap)
        W = kap * jnp.sum(w * jax.vmap(lambda t: _G(tube, k, t * kap))(x))
        Q, _, _, _ = flow_fields(tube, k, jnp.array([0.0, 0.0, kap]), jnp.array([1.0, 0.0, 0.0]))
        return G, dG, kap * G - W, Q

    return jax.vmap(one)(jnp.atleast_1d(kappa))


@partial(jax.jit, static_argnames=("iters",))
def _solve_branch(tube, k, h, kap_edge, iters=90):
    """κ ∈ [0, κ_edge] with H(κ) = h (vectorised bisection then Newton polish)."""
    lo = jnp.zeros_like(h)
    hi = jnp.full_like(h, kap_edge)
    s = jnp.sign(bending_law(tube, k, jnp.array([kap_edge]))[2][0])

    def bis(_, lh):
        lo, hi = lh
        mid = 0.5 * (lo + hi)
        Hm = bending_law(tube, k, mid)[2]
        up = s * (Hm - h) > 0
        return jnp.where(up, lo, mid), jnp.where(up, mid, hi)

    lo, hi = jax.lax.fori_loop(0, iters, bis, (lo, hi))
    kap = 0.5 * (lo + hi)
    for _ in range(2):
        _, dG, H, _ = bending_law(tube, k, kap)
        step = (H - h) / (kap * dG)
        kap = jnp.where(jnp.abs(kap) > 0, kap - jnp.where(jnp.isfinite(step), step, 0.0), kap)
    return kap


def _h_of_phi(P, theta_max, phi):
    """h = P (cos θ − cos θ_max) at θ = θ_max sin φ, written without cancellation."""
    d = 2.0 * theta_max * np.sin(np.pi / 4 - phi / 2) ** 2  # θ_max − θ
    s = 2.0 * theta_max - d  # θ_max + θ
    return 2.0 * P * np.sin(d / 2) * np.sin(s / 2)


class QuadratureOrbit:
    """The (b) orbit for given constants, load P (N) and amplitude θ_max (rad).

    Attributes: ``kappa_plus`` / ``kappa_minus`` (the curvature at θ = 0 on the two branches,
    1/m), ``wavelength`` Λ (m), ``shift`` (D_x, D_y) (m), ``height`` (m, peak to peak),
    ``stiffness_margin`` min over the orbit of sign(P)·G'(κ) (N m²).
    Raises :class:`NoWaveError` (naming the critical amplitude) if G' changes sign or A
    vanishes before the orbit closes.
    """

    def __init__(self, tube, k, P: float, theta_max: float, n_nodes: int = 48):
        self.tube, self.k, self.P, self.theta_max = tube, k, float(P), float(theta_max)
        if self.P == 0:
            raise NoWaveError("load", "must be nonzero (P = 0 gives only straight tubes and rings)")
        self.h_max = 2.0 * self.P * math.sin(theta_max / 2) ** 2  # P (1 − cos θ_max)
        self.n_nodes = int(n_nodes)
        self.kappa_plus, m_plus = self._edge(+1.0)
        self.kappa_minus, m_minus = self._edge(-1.0)
        self.stiffness_margin = min(m_plus, m_minus)
        self.plus = self._branch(+1.0)
        self.minus = self._branch(-1.0)
        self.wavelength = self.plus[0] + self.minus[0]
        self.shift = np.array([self.plus[1] + self.minus[1], self.plus[2] + self.minus[2]])
        self.height = self.plus[3] + self.minus[3]

    def _edge(self, s):
        """κ on branch s (sign) at θ = 0, where H(κ) = h_max, and the margin of sign(P)G'."""
        tube, k, P = self.tube, self.k, self.P
        g0 = float(bending_law(tube, k, jnp.array([0.0]))[1][0])
        if not g0 * P > 0:
            raise NoWaveError(
                "load", f"must have the sign of G'(0) = K - J c^2 - 2 A0 a_k p0 = {g0:.6g} N m^2", P
            )
        kap_est = math.sqrt(2.0 * self.h_max / g0)
        span = 1.5 * kap_est
        for _ in range(40):
            kap = s * np.linspace(0.0, span, 401)
            _, dG, H, Q = (np.asarray(v) for v in bending_law(tube, k, jnp.asarray(kap)))
            bad = (dG * np.sign(P) <= 0) | (Q <= 0) | ~np.isfinite(H)
            reach = np.sign(P) * H >= abs(self.h_max)
            i_bad = int(np.argmax(bad)) if bad.any() else None
            i_reach = int(np.argmax(reach)) if reach.any() else None
            if i_reach is not None and (i_bad is None or i_reach < i_bad):
                lo, hi = kap[i_reach - 1], kap[i_reach]
                kap_edge = brentq(
                    lambda q: float(bending_law(tube, k, jnp.array([q]))[2][0]) - self.h_max,
                    lo,
                    hi,
                    xtol=1e-16,
                    rtol=1e-15,
                )
                inside = s * np.linspace(0.0, abs(kap_edge), 401)
                dGi = np.asarray(bending_law(tube, k, jnp.asarray(inside))[1])
                return kap_edge, float(np.min(dGi * np.sign(P)))
            if i_bad is not None:
                kb = kap[max(i_bad - 1, 0)]
                Hb = float(bending_law(tube, k, jnp.array([kb]))[2][0])
                ratio = min(max(Hb / (2.0 * P), 0.0), 1.0)
                th_crit = 2.0 * math.asin(math.sqrt(ratio))
                why = "the area vanishes" if Q[i_bad] <= 0 else "the bending law loses convexity"
                raise NoWaveError(
                    "amplitude",
                    f"must be < {th_crit:.6g} rad for this load: {why} at curvature "
                    f"{kap[i_bad]:.6g} 1/m (G' changes sign)",
                    self.theta_max,
                )
            span *= 2.0
        raise NoWaveError(
            "amplitude", "the orbit does not reach its turning curvature", self.theta_max
        )

    def _kappa(self, s, phi):
        kap_edge = self.kappa_plus if s > 0 else self.kappa_minus
        h = _h_of_phi(self.P, self.theta_max, np.asarray(phi, float))
        return np.asarray(_solve_branch(self.tube, self.k, jnp.asarray(h), kap_edge))

    def _branch(self, s):
        """(Δξ, Δx, Δy, y rise from θ = 0 to θ_max) over the branch of sign s (θ: −θm → θm)."""
        x, w = np.polynomial.legendre.leggauss(self.n_nodes)
        phi = 0.5 * np.pi * x  # φ ∈ (−π/2, π/2)
        w = 0.5 * np.pi * w
        kap = self._kappa(s, phi)
        th = self.theta_max * np.sin(phi)
        jac = self.theta_max * np.cos(phi) / np.abs(kap)  # dξ/dφ along the branch
        dxi = float(np.sum(w * jac))
        dx = float(np.sum(w * jac * np.cos(th)))
        dy = float(s * np.sum(w * jac * np.sin(th)))
        # y rise from the lowest point (θ = 0 on the + branch) to θ = θ_max, or from θ_max
        # back to the highest point (θ = 0 on the − branch): their sum is the height
        rise = float(self.partial(np.array([self.theta_max]), branch=s)[2][0])
        return dxi, dx, dy, rise

    def partial(self, theta, branch: float = 1.0):
        """(ξ, x, y) reached from θ = 0 (at ξ = 0, R = 0) to each θ ∈ [0, θ_max] along a branch.

        On the + branch θ increases with ξ; on the − branch (κ < 0) it decreases and the
        values refer to going from θ = 0 to −θ. Units m. Gauss–Legendre rule on [0, φ].
        """
        theta = np.atleast_1d(np.asarray(theta, float))
        phis = np.arcsin(np.clip(theta / self.theta_max, -1.0, 1.0))
        x, w = np.polynomial.legendre.leggauss(self.n_nodes)
        out = np.zeros((3, theta.size))
        for j, pj in enumerate(phis):
            phi = 0.5 * pj * (x + 1.0)
            ww = 0.5 * pj * w
            kap = self._kappa(branch, phi)
            th = self.theta_max * np.sin(phi)
            jac = self.theta_max * np.cos(phi) / np.abs(kap)
            out[0, j] = np.sum(ww * jac)
            out[1, j] = np.sum(ww * jac * np.cos(th))
            out[2, j] = np.sum(ww * jac * np.sin(th))
        return out


def _root_in_log_load(f, q0: float, wavelength) -> float:
    """Root of f(q) = Λ(P = ±e^q) − Λ_target; f is NaN where no wave exists (at large |P|).

    Λ decreases with |P|: bracket by stepping q down until f > 0 and up until f < 0; where
    the waves stop existing before f < 0, bisect to the existence limit and report it.
    """
    lo, flo = q0, f(q0)
    if math.isnan(flo):  # start inside the non-existence region: walk down
        for _ in range(60):
            lo -= 0.5
            flo = f(lo)
            if not math.isnan(flo):
                break
        else:
            raise NoWaveError(
                "wavelength", "no load gives a smooth wave of this amplitude", wavelength
            )
    hi, fhi = lo, flo
    step = 0.5
    for _ in range(80):
        if flo > 0 and fhi < 0:
            break
        if flo <= 0:
            hi, fhi = lo, flo
            lo -= step
            flo = f(lo)
            continue
        trial = hi + step
        ft = f(trial)
        if math.isnan(ft):
            step *= 0.5
            if step < 1e-10:
                raise NoWaveError(
                    "wavelength",
                    f"must be > {wavelength + fhi:.6g} m at this amplitude (shorter waves need "
                    "curvatures where the bending law loses convexity)",
                    wavelength,
                )
            continue
        hi, fhi = trial, ft
    else:
        raise NoWaveError("wavelength", "no load gives this wavelength", wavelength)
    return brentq(f, lo, hi, xtol=1e-15, rtol=1e-15)


def quadrature_wave(
    tube,
    *,
    speed: float,
    amplitude: float,
    wavelength: float | None = None,
    load: float | None = None,
    flow_speed: float = 0.0,
    pressure: float = 0.0,
    n_nodes: int = 48,
) -> PlanarWave:
    """Family (b): the inextensible wave with area A(κ) by quadrature (waves.md §3.2).

    Parameters (SI): ``speed`` c (m/s), ``amplitude`` θ_max ∈ (0, π) rad, exactly one of
    ``wavelength`` Λ (ξ-period, m; P is then found by root finding) and ``load`` P (N,
    compressive along −x, sign of G'(0)), ``flow_speed`` u0 (m/s), ``pressure`` p0 (Pa) at
    the reference section, ``n_nodes`` of the Gauss rules. Any area law is accepted; only its
    dependence on the bending curvature matters (Γ ≡ E1). A ConstantArea law gives family (a).

    Returns a :class:`~flexitube.waves.planar.PlanarWave` (sampled by the reduced ODE, which
    the quadrature verifies); ``parameters`` records P, Λ, spatial wavelength, height and the
    stiffness margin min sign(P) G'(κ) over the orbit. Raises :class:`NoWaveError` where no
    smooth wave exists.
    """
    th_max = check_amplitude(amplitude)
    k = wave_constants(tube, speed, flow_speed, pressure)
    g0 = effective_bending_stiffness(tube, k)
    if (wavelength is None) == (load is None):
        raise ParameterError("wavelength", "give exactly one of wavelength and load", wavelength)
    if g0 == 0:
        raise NoWaveError("speed", "G'(0) = K - J c^2 - 2 A0 a_k p0 vanishes: no inflectional wave")
    if load is not None:
        orbit = QuadratureOrbit(tube, k, float(load), th_max, n_nodes)
    else:
        Lam = check_wavelength(wavelength)
        from scipy.special import ellipk

        mod = math.sin(th_max / 2)
        P_est = g0 * (4.0 * ellipk(mod * mod) / Lam) ** 2
        sgn = math.copysign(1.0, P_est)

        def f(q):
            try:
                return QuadratureOrbit(tube, k, sgn * math.exp(q), th_max, n_nodes).wavelength - Lam
            except NoWaveError:
                return math.nan

        q = _root_in_log_load(f, math.log(abs(P_est)), wavelength)
        orbit = QuadratureOrbit(tube, k, sgn * math.exp(q), th_max, n_nodes)
    P = orbit.P
    Nc = np.array([-P, 0.0])
    kap0 = orbit.kappa_plus
    mm0 = float(bending_moment(tube, k, kap0))
    return PlanarWave(
        family="b",
        tube=tube,
        constants=k,
        load=Nc,
        inextensible=True,
        state0=np.array([0.0, 0.0, 0.0, mm0]),
        strains0=np.array([kap0]),
        wavelength=float(orbit.wavelength),
        shift=orbit.shift,
        parameters=dict(
            family="b",
            speed=speed,
            amplitude=th_max,
            wavelength=float(orbit.wavelength),
            load=P,
            flow_speed=flow_speed,
            pressure=pressure,
            spatial_wavelength=float(orbit.shift[0]),
            height=float(orbit.height),
            kappa_max=float(kap0),
            kappa_min=float(orbit.kappa_minus),
            stiffness_margin=float(orbit.stiffness_margin),
            stiffness_at_zero=g0,
        ),
        scale_moment=abs(g0) * abs(kap0) + 1e-300,
    )
