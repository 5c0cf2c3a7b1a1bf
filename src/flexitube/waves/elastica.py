"""Family (a): inextensible, unshearable tube of constant area — elastica waves in closed form.

With Γ ≡ E1 and A ≡ A0 the moment integral reduces to the pendulum
(K − J c²) θ'' + P sin θ = 0 (docs/theory/waves.md (3.1); model.md §5.3(a)), N = (−P, 0).
Every inflectional elastica is an exact travelling wave for any wave speed c ≠ sqrt(K/J) and
any flow; the flow only changes the tangential reaction T − P cos θ. With modulus
k = sin(θ_max/2) and ω_p = sqrt(P/(K − Jc²)):

    θ = 2 arcsin(k sn(ω_p ξ | k²)),      κ = 2 k ω_p cn(ω_p ξ | k²),
    x = [2 E(am(ω_p ξ) | k²) − ω_p ξ]/ω_p,  y = 2k [1 − cn(ω_p ξ | k²)]/ω_p,

ξ-period Λ = 4K(k)/ω_p, spatial period D = [8E(k) − 4K(k)]/ω_p (zero at the figure-eight,
k ≈ 0.9089, θ_max ≈ 130.7°).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipe, ellipj, ellipk, elliprd, elliprf

from flexitube.errors import ParameterError
from flexitube.model.cross_section import ConstantArea
from flexitube.waves.common import (
    bending_speed,
    check_amplitude,
    check_wavelength,
    effective_bending_stiffness,
    wave_constants,
)
from flexitube.waves.planar import PlanarWave
from flexitube.waves.profile import NoWaveError
from flexitube.waves.reduced import bending_moment

#: modulus of the figure-eight elastica, 2E(k) = K(k)
FIGURE_EIGHT_MODULUS = float(
    brentq(lambda k: 2 * ellipe(k * k) - ellipk(k * k), 0.5, 0.99, xtol=1e-15)
)
#: its amplitude θ_max = 2 arcsin k (rad)
FIGURE_EIGHT_AMPLITUDE = 2.0 * math.asin(FIGURE_EIGHT_MODULUS)


def incomplete_ellipe(phi, m: float):
    """Incomplete elliptic integral of the second kind E(φ | m) for any real φ (rad).

    Carlson's form E = sin φ R_F(cos²φ, 1 − m sin²φ, 1) − (m/3) sin³φ R_D(…) on the reduced
    angle, plus 2n E(m) for φ = φ_r + nπ. Used instead of ``scipy.special.ellipeinc``, which
    in SciPy 1.17.1 returns wrong values at isolated arguments (e.g. φ = 0.7688286198767376,
    m = 0.22984884706593015 gives 0.8453 instead of 0.7531).
    """
    phi = np.asarray(phi, dtype=float)
    n = np.round(phi / np.pi)
    r = phi - n * np.pi
    s, c = np.sin(r), np.cos(r)
    x, y = c * c, 1.0 - m * s * s
    return s * elliprf(x, y, 1.0) - (m / 3.0) * s**3 * elliprd(x, y, 1.0) + 2.0 * n * ellipe(m)


def elastica_closed_form(xi, modulus: float, omega_p: float):
    """θ (rad), x, y (m), κ (1/m) of the inflectional elastica at ξ (m) (waves.md (3.2)).

    ``modulus`` k ∈ (0, 1) = sin(θ_max/2); ``omega_p`` = sqrt(P/(K − Jc²)) in 1/m. SciPy's
    elliptic functions take the parameter m = k².
    """
    xi = np.asarray(xi, dtype=float)
    m = modulus * modulus
    u = omega_p * xi
    sn, cn, dn, ph = ellipj(u, m)
    theta = 2.0 * np.arcsin(modulus * sn)
    kappa = 2.0 * modulus * omega_p * cn
    x = (2.0 * incomplete_ellipe(ph, m) - u) / omega_p
    y = 2.0 * modulus * (1.0 - cn) / omega_p
    return theta, x, y, kappa


def elastica_wave(
    tube,
    *,
    speed: float,
    amplitude: float,
    wavelength: float | None = None,
    load: float | None = None,
    flow_speed: float = 0.0,
    pressure: float = 0.0,
) -> PlanarWave:
    """Family (a): the elastica travelling wave of amplitude θ_max (waves.md §3.1).

    Parameters (SI): ``speed`` c (m/s, ≠ sqrt(K/J)); ``amplitude`` θ_max ∈ (0, π) rad
    (θ_max < 130.7° gives a positive spatial wavelength; larger values are self-intersecting
    elasticas); exactly one of ``wavelength`` Λ (ξ-period, m) and ``load`` P (N, compressive
    along −x; its sign must be that of K − Jc²); ``flow_speed`` u0 (m/s) and ``pressure`` p0
    (Pa) set the (uniform) flow. The tube must have a :class:`ConstantArea` law (or no
    fluid); the wave is inextensible and unshearable (Γ ≡ E1) whatever the tube's EA, k'GA.

    Returns a :class:`~flexitube.waves.planar.PlanarWave` sampled by the closed form
    (``method="ode"`` integrates the reduced ODE instead, for verification).
    """
    if tube.fluid_density > 0 and not isinstance(tube.area_law, ConstantArea):
        raise ParameterError(
            "area_law",
            "family (a) needs a ConstantArea law; use family (b) or (c)",
            type(tube.area_law).__name__,
        )
    th_max = check_amplitude(amplitude)
    k = wave_constants(tube, speed, flow_speed, pressure)
    Keff = effective_bending_stiffness(tube, k)  # = K − J c² here (no pressure couple)
    if abs(Keff) <= 1e-12 * float(tube.bending_stiffness[2]):
        raise NoWaveError(
            "speed",
            f"must differ from the bending speed sqrt(K/J) = {bending_speed(tube):.6g} m/s"
            " (there K - J c^2 = 0 and only P = 0, arbitrary shapes, remain)",
            speed,
        )
    mod = math.sin(th_max / 2.0)
    Kk, Ek = ellipk(mod * mod), ellipe(mod * mod)
    if (wavelength is None) == (load is None):
        raise ParameterError("wavelength", "give exactly one of wavelength and load", wavelength)
    if wavelength is not None:
        Lam = check_wavelength(wavelength)
        omega = 4.0 * Kk / Lam
        P = Keff * omega * omega
    else:
        P = float(load)
        if not P * Keff > 0:
            sign = "> 0 (compressive)" if Keff > 0 else "< 0 (tensile)"
            raise NoWaveError(
                "load", f"must be {sign}: K - J c^2 = {Keff:.6g} N m^2 sets its sign", load
            )
        omega = math.sqrt(P / Keff)
        Lam = 4.0 * Kk / omega
    Nc = np.array([-P, 0.0])
    kappa0 = 2.0 * mod * omega
    # 𝔪₃ at ξ = 0 from the model (m₃ − c²J₃κ at κ0), so the ODE start matches the closed form.
    mm0 = float(bending_moment(tube, k, kappa0))
    D = (8.0 * Ek - 4.0 * Kk) / omega

    def closed_form(xi):
        return elastica_closed_form(xi, mod, omega)

    return PlanarWave(
        family="a",
        tube=tube,
        constants=k,
        load=Nc,
        inextensible=True,
        state0=np.array([0.0, 0.0, 0.0, mm0]),
        strains0=np.array([kappa0]),
        wavelength=float(Lam),
        shift=np.array([D, 0.0]),
        parameters=dict(
            family="a",
            speed=speed,
            amplitude=th_max,
            wavelength=float(Lam),
            load=float(P),
            flow_speed=flow_speed,
            pressure=pressure,
            modulus=mod,
            omega_p=omega,
            spatial_wavelength=float(D),
            height=float(4.0 * mod / omega),
        ),
        closed_form=closed_form,
        scale_moment=abs(Keff) * omega,
    )
