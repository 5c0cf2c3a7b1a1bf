"""Linear stability of straight tubes conveying fluid (issue 2).

Classical Gregory–Païdoussis model (dimensionless Païdoussis groups, validation.md):

* :mod:`.chebyshev` -- Chebyshev collocation on [0, 1] (nodes, differentiation matrices);
* :mod:`.classical` -- the model (:class:`ClassicalPipe`) and its discretisation
  (:class:`ClassicalModel`: ω(u), modes, divergence speeds);
* :mod:`.si` -- SI ⇄ dimensionless groups;
* :mod:`.critical` -- critical flow speed, kind, frequency and stability windows of any
  ``spectrum(u)`` callable (model independent);
* :mod:`.neutral` -- the neutral curve u_cr(β) by continuation, folds, lower envelope;
* :mod:`.galerkin` -- second discretisation (beam eigenfunctions) for validation;
* :mod:`.exact` -- closed-form references (beam roots, Beck's column, self-weight buckling);
* :mod:`.plots` -- Argand diagram, ω(u), u_cr(β), mode shapes (matplotlib, imported lazily).

Geometric model (SI; docs/theory/geometric.md), linearised by autodiff of the model's
Lagrangian density:

* :mod:`.linearisation` -- base state (:class:`BaseState`) and the linear operator;
* :mod:`.dispersion` -- infinite tube: branches ω(k) (``dispersion.dispersion``, not
  re-exported so that the module name stays free), unstable bands, characteristic speeds,
  well-posedness thresholds, the classical closed form;
* :mod:`.geometric` -- finite tube (:class:`FiniteTube`), spectra, mode shapes and stability
  maps in SI (:func:`geometric_stability`) or Païdoussis groups (:func:`dimensionless_stability`);
* :mod:`.groups` -- tubes and base states from the dimensionless groups;
* :mod:`.geometric_plots` -- dispersion, threshold and mode-shape figures.
"""

from flexitube.stability.classical import (
    BOUNDARY_CONDITIONS,
    ClassicalModel,
    ClassicalPipe,
    stability,
)
from flexitube.stability.critical import Crossing, StabilityMap, stability_map
from flexitube.stability.dispersion import (
    Dispersion,
    characteristic_speeds,
    unstable_bands,
    well_posedness_threshold,
)
from flexitube.stability.geometric import (
    FiniteTube,
    dimensionless_stability,
    finite_spectrum,
)
from flexitube.stability.geometric import stability as geometric_stability
from flexitube.stability.groups import dimensionless_base, dimensionless_tube
from flexitube.stability.linearisation import BaseState
from flexitube.stability.neutral import NeutralCurve, neutral_curve
from flexitube.stability.si import SIPipe

__all__ = [
    "BOUNDARY_CONDITIONS",
    "BaseState",
    "Dispersion",
    "FiniteTube",
    "characteristic_speeds",
    "dimensionless_base",
    "dimensionless_stability",
    "dimensionless_tube",
    "finite_spectrum",
    "geometric_stability",
    "unstable_bands",
    "well_posedness_threshold",
    "ClassicalModel",
    "ClassicalPipe",
    "Crossing",
    "NeutralCurve",
    "SIPipe",
    "StabilityMap",
    "neutral_curve",
    "stability",
    "stability_map",
]
