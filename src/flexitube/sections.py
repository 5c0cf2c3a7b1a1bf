"""Cross-section properties of a tube wall, in plain Python (no JAX): what the model, the
classical stability (SI groups) and the case files' checks all need from the radii and the
material.

:func:`hollow_circle` is the one place where the thick-walled circular tube's stiffnesses and
inertias are computed (docs/theory/geometric.md): EI = E π(r_o⁴ − r_i⁴)/4, GJ = G·2I,
EA, k'GA with Cowper's (1966) shear coefficient, m = ρ_w π(r_o² − r_i²), rotary inertia
(ρ_w 2I, ρ_w I, ρ_w I), flow area π r_i².
"""

from __future__ import annotations

import dataclasses
import math


@dataclasses.dataclass(frozen=True)
class SectionProperties:
    """Per unit length, SI, body frame with tangent axis E1:

    * ``bending_stiffness`` -- (GJ, EI₂, EI₃), N m² (torsion first);
    * ``shear_stiffness`` -- (EA, k'GA₂, k'GA₃), N;
    * ``mass_per_length`` -- wall mass m, kg/m;
    * ``rotary_inertia`` -- (ρ_w J, ρ_w I₂, ρ_w I₃), kg m;
    * ``flow_area`` -- A0 = π r_i², m²;
    * ``shear_coefficient`` -- k', and ``poisson_ratio`` ν (both dimensionless).
    """

    bending_stiffness: tuple[float, float, float]
    shear_stiffness: tuple[float, float, float]
    mass_per_length: float
    rotary_inertia: tuple[float, float, float]
    flow_area: float
    shear_coefficient: float
    poisson_ratio: float

    @property
    def EI(self) -> float:
        """The smaller bending stiffness, N m²."""
        return min(self.bending_stiffness[1], self.bending_stiffness[2])


def cowper_shear_coefficient(poisson_ratio: float, radius_ratio: float) -> float:
    """k' = 6(1+ν)(1+m²)² / [(7+6ν)(1+m²)² + (20+12ν)m²] of a hollow circle with
    m = r_i/r_o (Cowper 1966), dimensionless."""
    nu, m2 = poisson_ratio, radius_ratio**2
    return 6 * (1 + nu) * (1 + m2) ** 2 / ((7 + 6 * nu) * (1 + m2) ** 2 + (20 + 12 * nu) * m2)


def hollow_circle(*, inner_radius: float, outer_radius: float, youngs_modulus: float,
                  wall_density: float, shear_modulus: float | None = None,
                  poisson_ratio: float | None = None,
                  shear_coefficient: float | None = None) -> SectionProperties:
    """Properties of a thick-walled circular tube from radii (m), Young's modulus and shear
    modulus (Pa) and wall density (kg/m³). At most one of ``shear_modulus`` and
    ``poisson_ratio`` (default ν = 0.5, rubber); ``shear_coefficient`` defaults to
    :func:`cowper_shear_coefficient`. Raises ``ValueError("name: what is allowed, got …")``.
    """
    ri, ro = float(inner_radius), float(outer_radius)
    E = float(youngs_modulus)
    if not ri >= 0:
        raise ValueError(f"inner_radius: must be >= 0 m, got {ri}")
    if not ro > ri:
        raise ValueError(f"outer_radius: must be > inner_radius ({ri} m), got {ro}")
    if not E > 0:
        raise ValueError(f"youngs_modulus: must be > 0 Pa, got {youngs_modulus}")
    if not wall_density > 0:
        raise ValueError(f"wall_density: must be > 0 kg/m^3, got {wall_density}")
    if shear_modulus is not None and poisson_ratio is not None:
        raise ValueError("shear_modulus: give either shear_modulus or poisson_ratio, not both")
    if shear_modulus is None:
        nu = 0.5 if poisson_ratio is None else float(poisson_ratio)
        if not -1.0 < nu <= 0.5:
            raise ValueError(f"poisson_ratio: must be in (-1, 0.5], got {nu}")
        G = E / (2.0 * (1.0 + nu))
    else:
        G = float(shear_modulus)
        if not G > 0:
            raise ValueError(f"shear_modulus: must be > 0 Pa, got {G}")
        nu = E / (2.0 * G) - 1.0
    aw = math.pi * (ro**2 - ri**2)  # wall area
    I = math.pi * (ro**4 - ri**4) / 4.0  # second moment of area
    k = cowper_shear_coefficient(nu, ri / ro) if shear_coefficient is None \
        else float(shear_coefficient)
    rho = float(wall_density)
    return SectionProperties(
        bending_stiffness=(G * 2 * I, E * I, E * I),
        shear_stiffness=(E * aw, k * G * aw, k * G * aw),
        mass_per_length=rho * aw,
        rotary_inertia=(rho * 2 * I, rho * I, rho * I),
        flow_area=math.pi * ri**2,
        shear_coefficient=k,
        poisson_ratio=nu,
    )
