"""Case files: the TOML description of a simulation, validated against a documented schema.

* :class:`Case` -- a validated case (``Case.from_toml(path)``), with the model objects it
  describes (``case.tube_model()``) and dotted-key access (``case.with_value("fluid.speed", 8)``).
* :func:`simulate` -- run a case and get its results as an ``xarray.Dataset``;
  :func:`run_case` -- the same, returning where the files went and the run summary.
* :mod:`flexitube.case.schema` -- every key with unit, default and allowed range;
  :mod:`flexitube.case.reference` -- the generated Markdown reference of the schema;
  :mod:`flexitube.case.build` -- the adapter from a case to the nonlinear simulator.
"""

from flexitube.case.case import Case, parameter_error, to_toml
from flexitube.case.runner import Engine, RunResult, run_case, simulate

__all__ = ["Case", "Engine", "RunResult", "parameter_error", "run_case", "simulate", "to_toml"]
