"""Parameter sweeps and Monte-Carlo studies of a case on a Dask cluster.

* :mod:`flexitube.sweep.spec` -- ``--vary KEY=SPEC`` (ranges, lists, distributions) and the
  design of the cases (a Cartesian grid times Latin-hypercube samples);
* :mod:`flexitube.sweep.execute` -- validating every case, running them on Dask
  distributed, resuming;
* :mod:`flexitube.sweep.dataset` -- ``sweep.nc``, the summaries of every case indexed by the
  swept keys.
"""

from flexitube.sweep.execute import Sweep, SweepResult, prepare, run_one, run_sweep
from flexitube.sweep.spec import Design, Vary, design, parse_varies, parse_vary

__all__ = ["Design", "Sweep", "SweepResult", "Vary", "design", "parse_varies", "parse_vary",
           "prepare", "run_one", "run_sweep"]
