"""Results files: netCDF4 written as the run goes (:class:`ResultsWriter`), :func:`load`,
VTK time series for ParaView (:func:`write_vtk`), and the results schema (:data:`VARIABLES`:
names, dimensions, units and descriptions of every saved variable)."""

from flexitube.io.netcdf import ResultsWriter, load
from flexitube.io.schema import VARIABLES, Variable
from flexitube.io.vtk import VTKSeriesWriter, write_vtk

__all__ = ["VARIABLES", "ResultsWriter", "VTKSeriesWriter", "Variable", "load", "write_vtk"]
