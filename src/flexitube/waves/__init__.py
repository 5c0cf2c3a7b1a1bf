"""Exact nonlinear travelling waves of fluid-conveying tubes (issue 4; docs/theory/waves.md).

Families (all SI; ξ = s − ct):

* (a) :func:`elastica_wave` -- inextensible, unshearable, constant area: elastica in closed form;
* (b) :func:`quadrature_wave` -- inextensible, area A(κ): the quadrature family;
* (c) :func:`general_wave` -- extensible and shearable, any A(Ω, Γ): shooting + continuation;
* (d) :func:`ring_wave` -- the sliding/rotating ring (closed loop), exact for the full model;
  :func:`helix_wave` -- its 3D generalisation (sliding helices), and :func:`spatial_wave` for
  general 3D orbits of the reduced equations.

Each returns a wave object with ``.profile(n)`` → :class:`WaveProfile` (``.to_xarray()``).
"""

from flexitube.waves.common import hose_tube, wave_constants
from flexitube.waves.elastica import elastica_closed_form, elastica_wave
from flexitube.waves.existence import (
    ExistenceMap,
    characteristic_speeds,
    linear_characteristic_speeds,
    scan,
    speed_limit,
)
from flexitube.waves.planar import PlanarWave
from flexitube.waves.profile import NoWaveError, WaveProfile
from flexitube.waves.quadrature import quadrature_wave
from flexitube.waves.reduced import WaveConstants, first_integrals
from flexitube.waves.shooting import Branch, continuation, general_wave
from flexitube.waves.spatial import SpatialWave, spatial_wave
from flexitube.waves.uniform import UniformWave, helix_wave, ring_wave

__all__ = [
    "Branch",
    "ExistenceMap",
    "NoWaveError",
    "PlanarWave",
    "SpatialWave",
    "UniformWave",
    "WaveConstants",
    "WaveProfile",
    "characteristic_speeds",
    "continuation",
    "elastica_closed_form",
    "elastica_wave",
    "first_integrals",
    "general_wave",
    "helix_wave",
    "hose_tube",
    "linear_characteristic_speeds",
    "quadrature_wave",
    "ring_wave",
    "scan",
    "spatial_wave",
    "speed_limit",
    "wave_constants",
]
