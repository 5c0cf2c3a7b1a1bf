# %% [markdown]
# # flexitube tutorial: a garden hose, from case file to critical flow speed
#
# Run as a script (`python examples/tutorial.py`) or open as a notebook (percent format).
# Set FLEXITUBE_TUTORIAL_FAST=1 for a coarse, quick version (used by the test suite).
# Units are SI throughout: m, s, kg, Pa.

# %%
import os
from pathlib import Path

from flexitube.case import Case, simulate
from flexitube.io import load

FAST = os.environ.get("FLEXITUBE_TUTORIAL_FAST") == "1"
HERE = Path(__file__).resolve().parent
OUT = Path(os.environ.get("FLEXITUBE_TUTORIAL_OUT", "results/tutorial"))

# %% [markdown]
# ## 1. A case file
# Read the example and look at Païdoussis' dimensionless groups: the mass ratio
# β = M/(M+m) and the flow speed u = U L √(M/EI).

# %%
case = Case.from_toml(HERE / "garden_hose_flutter.toml")
groups = case.dimensionless()
print(f"beta = {groups['beta']:.3f}, u = {groups['u']:.2f}, EI = {groups['EI']:.4f} N m^2")

# %% [markdown]
# Cases are immutable; `with_value` returns a re-validated copy. Here: a shorter,
# coarser run without the VTK output.

# %%
run = case.with_value("output.vtk", False)
if FAST:
    run = (run.with_value("discretisation.elements", 8)
              .with_value("run.duration", 0.2)
              .with_value("integrator.time_step", 0.002)
              .with_value("output.every", 0.02))
else:
    run = run.with_value("discretisation.elements", 20).with_value("run.duration", 8.0)

# %% [markdown]
# ## 2. Simulate
# `simulate` writes the results directory (netCDF written as the run goes) and returns the
# results as an `xarray.Dataset`.

# %%
ds = simulate(run, out=OUT)
print(ds.attrs["summary"])
tip = ds["position"].isel(node=-1)          # (time, xyz), m
print("final tip position (m):", tip.isel(time=-1).values)

# %% [markdown]
# ## 3. The results file
# Every variable has units and a description; the case is stored in the file.

# %%
ds = load(OUT)
for name in ("position", "pressure", "flow_speed", "energy_total"):
    if name in ds:
        print(f"{name:14s} [{ds[name].attrs['units']}]  {ds[name].attrs['description']}")
print(ds.attrs["case_toml"][:200], "…")

# %% [markdown]
# ## 4. Figures
# The plotting functions take the Dataset and an optional matplotlib `Axes`.

# %%
from flexitube.viz.plots import save_figure  # noqa: E402

for what in ("tip", "snapshots"):
    print("wrote", save_figure(ds, OUT / f"{what}.png", what))

# %% [markdown]
# ## 5. Linear analysis: modes and the critical flow speed
# The case linearised about its equilibrium (no time stepping). Each row is one motion:
# a complex-conjugate pair of eigenvalues is one row (frequency ≥ 0), and the two bending
# planes of this straight, round hose, which share every eigenvalue, are one row of
# multiplicity 2. The rows are the least stable mode and every growing one, then the lowest
# of each kind (bending, torsion, axial, shear), grouped by kind; `kind="bending"` keeps one
# kind. `flexitube modes CASE --plot modes.png` draws their shapes.

# %%
from flexitube.case.build import critical_value, linear_modes  # noqa: E402

modes = linear_modes(run, count=4)
for m in modes.modes:
    print(f"{m['kind']:8s} ×{m['multiplicity']}  f = {m['frequency_hz']:.3f} Hz, "
          f"growth rate = {m['growth_rate']:+.3f} 1/s")
print(modes.verdict)
if not FAST:
    crit = critical_value(run, "fluid.speed", low=0.0, high=8.0)
    print(crit.message)

# %% [markdown]
# ## 6. Compile once, then every value is data
# A tube's *structure* (elements, ends, which terms exist) decides the compiled code; every
# number is data. After the first analysis of a structure, new values cost no compilation:
# a parameter study is a loop.

# %%
import time  # noqa: E402

for U in (3.0, 4.0, 5.0):
    start = time.perf_counter()
    m = linear_modes(run.with_value("fluid.speed", U), count=1, kind="bending").modes[0]
    print(f"U = {U} m/s: least stable bending mode {m['frequency_hz']:.3f} Hz, growth rate "
          f"{m['growth_rate']:+.3f} 1/s ({time.perf_counter() - start:.2f} s)")

# %% [markdown]
# ## 7. Ensembles: many systems of one structure in one call
# `simulate_ensemble` runs a list of systems that differ only in values (here the flow
# speed) side by side in one compiled, vmapped loop; the frames get a leading member axis.

# %%
import numpy as np  # noqa: E402

from flexitube.case.build import initial_state as case_state  # noqa: E402
from flexitube.case.build import integrator, steady, system  # noqa: E402
from flexitube.dynamics import simulate_ensemble  # noqa: E402

short = run.with_value("run.duration", 0.1 if FAST else 1.0)
members = [short.with_value("fluid.speed", U) for U in (3.0, 5.0, 7.0)]
systems = [system(c) for c in members]
ens = simulate_ensemble(systems, integrator(short, systems[0]),
                        [case_state(c, s) for c, s in zip(members, systems, strict=True)],
                        t1=short.run.duration, save_every=10)
tips = ens.frames["position"][:, -1, -1, 1]  # lateral tip position at t1, per member (m)
print("tip deflection at t1 (m):", np.round(tips, 5))

# %% [markdown]
# ## 8. Derivatives with respect to physical parameters
# The JAX core differentiates outputs: the growth rate of the least stable mode against the
# flow speed (`dynamics.sensitivity`, the derivative of a simple eigenvalue), or a time
# run's output (`ImplicitMidpoint(differentiable=True)` with `dynamics.run_steps`).

# %%
import jax  # noqa: E402

from flexitube.dynamics import least_stable_eigenvalue  # noqa: E402

# the steady version of the case (no ramp): its inflow_factor scales the 1 m/s
base = system(steady(short.with_value("fluid.speed", 1.0)))


def growth(U):
    """Growth rate (1/s) of the least stable mode at flow speed U (m/s)."""
    return least_stable_eigenvalue(base.replace(inflow_factor=U), max_frequency=500.0)[0]


U = 5.0
print(f"growth rate {float(jax.jit(growth)(U)):+.3f} 1/s at {U} m/s, "
      f"d(growth)/dU = {float(jax.jit(jax.grad(growth))(U)):.3f} 1/m")
