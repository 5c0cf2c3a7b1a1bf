"""flexitube: geometrically exact dynamics and stability of flexible tubes conveying fluid.

The public entry points for notebooks (heavier ones are imported on first use):

* :class:`Tube` and the cross-section laws -- the continuous model (:mod:`flexitube.model`);
* :class:`Case` (``Case.from_toml(path)``), :func:`simulate` (``simulate(case)``) and
  :func:`load` (results file → xarray Dataset) -- case files and results;
* the subpackages :mod:`flexitube.stability` (linear stability, classical and geometric),
  :mod:`flexitube.dynamics` (nonlinear simulation), :mod:`flexitube.waves` (travelling
  waves), :mod:`flexitube.viz` (plots and animations).
"""

__version__ = "0.1.0"

# Everything is imported on first use: the command line's light commands (help, check, plot,
# the classical stability) never import JAX. Every module that uses JAX imports it through
# flexitube._jax, which switches float64 on first.
_LAZY = {
    "Case": ("flexitube.case", "Case"),
    "simulate": ("flexitube.case", "simulate"),
    "load": ("flexitube.io", "load"),
    "Tube": ("flexitube.model", "Tube"),
    "ConstantArea": ("flexitube.model", "ConstantArea"),
    "CustomArea": ("flexitube.model", "CustomArea"),
    "ExponentialArea": ("flexitube.model", "ExponentialArea"),
    "StrainArea": ("flexitube.model", "StrainArea"),
}

__all__ = [
    "Case",
    "ConstantArea",
    "CustomArea",
    "ExponentialArea",
    "StrainArea",
    "Tube",
    "__version__",
    "load",
    "simulate",
]


def __getattr__(name: str):
    # Case files, results and the simulator pull in pydantic, xarray and the JAX dynamics;
    # import them when first asked for so that ``import flexitube`` stays light.
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'flexitube' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))

