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
* :mod:`.plots` -- Argand diagram, ω(u), u_cr(β), mode shapes (matplotlib, imported lazily).

The geometric model lives in :mod:`.geometric` and :mod:`.dispersion`.
"""

from flexitube.stability.classical import BOUNDARY_CONDITIONS, ClassicalModel, ClassicalPipe
from flexitube.stability.critical import Crossing, StabilityMap, stability_map

__all__ = [
    "BOUNDARY_CONDITIONS",
    "ClassicalModel",
    "ClassicalPipe",
    "Crossing",
    "StabilityMap",
    "stability_map",
]
