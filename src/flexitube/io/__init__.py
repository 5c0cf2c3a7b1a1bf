"""Results files: netCDF4 written as the run goes, VTK time series, and :func:`load`."""

from flexitube.io.schema import VARIABLES, Variable

__all__ = ["VARIABLES", "Variable"]
