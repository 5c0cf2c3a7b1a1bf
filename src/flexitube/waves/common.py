"""Shared parameter handling for the wave families (docs/theory/waves.md §1).

Flow parameters are given as the user thinks of them and converted to the constants of the
first integrals:

* ``speed`` c -- wave speed relative to the material (reference length per time), m/s;
* ``flow_speed`` u0 -- fluid speed relative to the wall where the flow area is the reference
  area (Q = A0), m/s; the mass integral gives m0 = A0 (u0 − c);
* ``pressure`` p0 -- gauge pressure at that reference section, Pa; the Bernoulli constant is
  P_B = p0 + ½ρ(u0 − c)².

For a tube of constant area and no stretch, u ≡ u0 and p ≡ p0 along the whole wave.
"""

from __future__ import annotations

import math

import numpy as np

from flexitube.errors import ParameterError, check_range
from flexitube.model.cross_section import StrainArea
from flexitube.model.tube import Tube
from flexitube.waves.reduced import E1, WaveConstants


def wave_constants(
    tube, speed: float, flow_speed: float = 0.0, pressure: float = 0.0
) -> WaveConstants:
    """(c, m0, P_B) from wave speed c (m/s), flow speed u0 (m/s) and pressure p0 (Pa).

    m0 = A0 (u0 − c) (m³/s), P_B = p0 + ½ρ(u0 − c)² (Pa) (waves.md (1.3)).
    """
    c = check_range("speed", speed)
    u0 = check_range("flow_speed", flow_speed)
    p0 = check_range("pressure", pressure)
    A0 = float(tube.area_law.A0)
    rho = float(tube.fluid_density)
    w0 = u0 - c
    return WaveConstants(c=c, m0=A0 * w0, PB=p0 + 0.5 * rho * w0 * w0)


def reference_pressure(tube, k: WaveConstants) -> float:
    """p0 = P_B − ½ρ(m0/A0)²: the pressure at the reference section (Pa)."""
    A0 = float(tube.area_law.A0)
    w0 = k.m0 / A0 if A0 > 0 else 0.0
    return float(k.PB - 0.5 * float(tube.fluid_density) * w0 * w0)


def bending_speed(tube) -> float:
    """c_bend = sqrt(EI₃/J₃), m/s: where K − Jc² vanishes (inf without rotary inertia)."""
    K = float(tube.bending_stiffness[2])
    J = float(tube.rotary_inertia[2])
    return math.inf if J == 0 else math.sqrt(K / J)


def effective_bending_stiffness(tube, k: WaveConstants) -> float:
    """∂(m₃ − c²J₃κ)/∂κ at the straight inextensible state, N m² (waves.md (3.9)).

    Equals K − J c² − 2 A0 a_κ p0 for the polynomial law (the pressure couple, model.md §3);
    computed by autodiff of the model.
    """
    from flexitube.waves.reduced import bending_stiffness_at

    return float(bending_stiffness_at(tube, k, 0.0))


def check_amplitude(theta_max: float, hi: float = math.pi) -> float:
    """Amplitude θ_max (rad) must lie in (0, hi)."""
    return check_range("amplitude", theta_max, 0.0, hi, lo_open=True, hi_open=True)


def check_wavelength(wavelength: float) -> float:
    """Wavelength (reference arc length per period, m) must be > 0."""
    return check_range("wavelength", wavelength, 0.0, None, lo_open=True)


def hose_tube(
    *,
    a_stretch: float = 0.0,
    a_curvature: float = 0.0,
    area_law: str = "strain",
    inner_radius: float = 8e-3,
    outer_radius: float = 11e-3,
    youngs_modulus: float = 3e6,
    wall_density: float = 1200.0,
    fluid_density: float = 1000.0,
) -> Tube:
    """The rubber garden hose of model.md §7F (SI): r = 8/11 mm, E = 3 MPa, ν = 0.5, k' = 0.5.

    EI = 2.485e-2 N m², EA = 537 N, k'GA = 89.5 N, m_t = 0.2149 kg/m, J = 9.94e-6 kg m,
    water (ρ = 1000 kg/m³, A0 = 2.011e-4 m²). ``area_law``: "strain" (polynomial
    :class:`~flexitube.model.cross_section.StrainArea`), "exponential" or "constant";
    coefficients a_Γ (dimensionless) and a_κ (m²).
    """
    from flexitube.model.cross_section import ConstantArea, ExponentialArea

    t = Tube.hollow_circular(
        inner_radius=inner_radius,
        outer_radius=outer_radius,
        youngs_modulus=youngs_modulus,
        wall_density=wall_density,
        poisson_ratio=0.5,
        shear_coefficient=0.5,
        fluid_density=fluid_density,
        a_stretch=a_stretch,
        a_curvature=a_curvature,
    )
    A0 = math.pi * inner_radius**2
    if area_law == "strain":
        law = StrainArea(A0, a_stretch, a_curvature)
    elif area_law == "exponential":
        law = ExponentialArea(A0, a_stretch, a_curvature)
    elif area_law == "constant":
        if a_stretch or a_curvature:
            raise ParameterError("area_law", "'constant' takes no coefficients", area_law)
        law = ConstantArea(A0)
    else:
        raise ParameterError("area_law", "one of 'strain', 'exponential', 'constant'", area_law)
    return t.replace(area_law=law)


def stiff_limit(tube, factor: float = 1e6) -> Tube:
    """Copy of ``tube`` with axial and shear stiffness multiplied by ``factor`` (→ inextensible)."""
    return tube.replace(shear_stiffness=tube.shear_stiffness * factor)


def straight_strains(tube, k: WaveConstants, load_x: float) -> np.ndarray:
    """Γ1 of the straight tube under the axial load N = (load_x, 0) (extensible), dimensionless."""
    from flexitube.waves.planar import turning_state

    _, a = turning_state(tube, k, np.array([load_x, 0.0]), 0.0, False)
    return np.asarray(a)


__all__ = [
    "E1",
    "bending_speed",
    "check_amplitude",
    "check_wavelength",
    "effective_bending_stiffness",
    "hose_tube",
    "reference_pressure",
    "stiff_limit",
    "straight_strains",
    "wave_constants",
]
