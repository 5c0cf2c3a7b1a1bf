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

# Submodules are imported on first use: the classical model is NumPy/SciPy only, and its
# command-line tools must not wait for JAX, which the geometric model needs.
_LAZY = {
    "BOUNDARY_CONDITIONS": "classical", "ClassicalModel": "classical",
    "ClassicalPipe": "classical", "stability": "classical",
    "Crossing": "critical", "StabilityMap": "critical", "stability_map": "critical",
    "Dispersion": "dispersion", "characteristic_speeds": "dispersion",
    "unstable_bands": "dispersion", "well_posedness_threshold": "dispersion",
    "FiniteTube": "geometric", "dimensionless_stability": "geometric",
    "finite_spectrum": "geometric", "geometric_stability": ("geometric", "stability"),
    "dimensionless_base": "groups", "dimensionless_tube": "groups",
    "BaseState": "linearisation", "NeutralCurve": "neutral", "neutral_curve": "neutral",
    "SIPipe": "si",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        where = _LAZY[name]
        module, attr = (where, name) if isinstance(where, str) else where
        value = getattr(importlib.import_module(f"flexitube.stability.{module}"), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'flexitube.stability' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
