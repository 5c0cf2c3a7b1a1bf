"""The continuous model of a fluid-conveying tube: properties, cross-section laws, energies."""

from flexitube.model.cross_section import (
    ConstantArea,
    CustomArea,
    ExponentialArea,
    StrainArea,
    area_coefficients,
)
from flexitube.model.lagrangian import (
    elastic_energy_density,
    flow_area,
    internal_force_and_moment,
    lagrangian_density,
    tube_volume_density,
)
from flexitube.model.tube import Tube

__all__ = [
    "ConstantArea",
    "CustomArea",
    "ExponentialArea",
    "StrainArea",
    "Tube",
    "area_coefficients",
    "elastic_energy_density",
    "flow_area",
    "internal_force_and_moment",
    "lagrangian_density",
    "tube_volume_density",
]
