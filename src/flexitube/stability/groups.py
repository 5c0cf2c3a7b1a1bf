"""Dimensionless groups of the linear theory, and tubes built from them.

The linear equations are dimensionally consistent, so a tube with bending stiffness K = 1,
total mass per length m_t + M = 1 and length unit 1 has SI values equal to the dimensionless
groups. With the length unit L (tube length) these are Païdoussis' groups (validation.md):

* u = U L (M/EI)^{1/2}, β = M/(M + m_t), ω = Ω L² ((M + m_t)/EI)^{1/2},
* Π = p₀ A₀ L²/EI (pressurisation), Γ_T = T L²/EI (wall tension),

and the geometric model adds (docs/theory/geometric.md §2):

* shear stiffness σ_s = k'GA L²/EI, axial stiffness σ_a = EA L²/EI (both → ∞ classically),
* rotary inertia j = 𝕀₂/((m_t + M) L²) (→ 0 classically), torsion ratio GJ/EI,
* cross-section coefficients a_Γ (dimensionless) and ã_κ = a_κ/L².

With the length unit ℓ = (EI/k'GA)^{1/2} instead (σ_s = 1) they are the groups of model.md
§4.3 (T2): ũ, β, j, π̃ = P_eff ℓ²/K.
"""

from __future__ import annotations

import math

from flexitube.errors import ParameterError, check_range
from flexitube.model.cross_section import StrainArea
from flexitube.model.tube import Tube
from flexitube.stability.linearisation import BaseState


def dimensionless_tube(
    beta: float,
    *,
    shear: float,
    axial: float,
    rotary_inertia: float,
    torsion: float = 1.0 / 1.5,
    a_stretch: float = 0.0,
    a_curvature: float = 0.0,
) -> Tube:
    """Tube whose SI values equal the dimensionless groups (EI = 1, m_t + M = 1, A₀ = 1).

    Parameters (all dimensionless, see module docstring): ``beta`` ∈ (0, 1) mass ratio,
    ``shear`` σ_s > 0, ``axial`` σ_a > 0, ``rotary_inertia`` j ≥ 0, ``torsion`` GJ/EI > 0
    (default 1/(1+ν) with ν = 0.5), ``a_stretch`` a_Γ, ``a_curvature`` ã_κ.
    """
    beta = check_range("beta", beta, 0.0, 1.0, lo_open=True, hi_open=True)
    shear = check_range("shear", shear, 0.0, None, lo_open=True)
    axial = check_range("axial", axial, 0.0, None, lo_open=True)
    j = check_range("rotary_inertia", rotary_inertia, 0.0, None)
    torsion = check_range("torsion", torsion, 0.0, None, lo_open=True)
    return Tube.create(
        bending_stiffness=[torsion, 1.0, 1.0],
        shear_stiffness=[axial, shear, shear],
        mass_per_length=1.0 - beta,
        rotary_inertia=[2.0 * j, j, j],
        fluid_density=beta,
        area_law=StrainArea(1.0, float(a_stretch), float(a_curvature)),
    )


def dimensionless_base(beta: float, u: float, *, pressure: float = 0.0, tension: float = 0.0):
    """Base state for Païdoussis' flow speed u, pressurisation Π and wall tension Γ_T.

    In the units of :func:`dimensionless_tube` M = β, so the reference flow speed is
    u₀ = u/β^{1/2} (u ≥ 0 required).
    """
    u = check_range("u", u, 0.0, None)
    if not beta > 0:
        raise ParameterError("beta", "must be > 0 for the geometric model", beta)
    return BaseState(flow_speed=u / math.sqrt(beta), pressure=float(pressure),
                     tension=float(tension))
