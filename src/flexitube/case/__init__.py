"""Case files: the TOML description of a simulation, validated against a documented schema.

* :class:`Case` -- a validated case (``Case.from_toml(path)``), with the model objects it
  describes (``case.tube_model()``) and dotted-key access (``case.with_value("fluid.speed", 8)``).
* :mod:`flexitube.case.schema` -- every key with unit, default and allowed range.
* :mod:`flexitube.case.reference` -- the generated Markdown reference of the schema.
"""

from flexitube.case.case import Case, parameter_error, to_toml

__all__ = ["Case", "parameter_error", "to_toml"]
