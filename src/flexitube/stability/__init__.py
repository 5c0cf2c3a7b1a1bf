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

The geometric model lives in :mod:`.geometric` and :mod:`.dispersion`.
"""

from flexitube.stability.classical import (
    BOUNDARY_CONDITIONS,
    ClassicalModel,
    ClassicalPipe,
    stability,
)
from flexitube.stability.critical import Crossing, StabilityMap, stability_map
from flexitube.stability.neutral import NeutralCurve, neutral_curve
from flexitube.stability.si import SIPipe

__all__ = [
    "BOUNDARY_CONDITIONS",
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
