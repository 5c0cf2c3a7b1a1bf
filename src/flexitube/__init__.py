"""flexitube: geometrically exact dynamics and stability of flexible tubes conveying fluid."""

from flexitube import _jax  # noqa: F401  (enables float64 before anything else)
from flexitube.model import (
    ConstantArea,
    CustomArea,
    ExponentialArea,
    StrainArea,
    Tube,
)

__version__ = "0.1.0"

__all__ = [
    "ConstantArea",
    "CustomArea",
    "ExponentialArea",
    "StrainArea",
    "Tube",
    "__version__",
]
