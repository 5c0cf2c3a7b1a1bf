"""The results of a sweep: ``sweep.nc``, one ``xarray.Dataset`` indexed by the swept keys.

A grid sweep has one dimension per swept key (its values the coordinate, with the key's
``units``); a sampled sweep has a ``sample`` dimension with each sampled key a coordinate
along it; a sweep of both has the grid dimensions and then ``sample``. Every case has an
entry from the start: ``status`` is ``pending`` until it has run, then ``completed`` or
``failed`` (with a one-line ``reason``). Numbers of a case that did not produce them are
NaN. The file is replaced atomically (written beside it, then renamed), so a reader or a
crash never sees half a file.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from flexitube.errors import ParameterError

SWEEP_FILE = "sweep.nc"
#: the same dataset as a zarr store (``--store zarr``): chunked, read lazily
#: (``xarray.open_zarr``) by whoever studies a large sweep without loading all of it
SWEEP_ZARR = "sweep.zarr"
STORES = ("netcdf", "zarr")
DEFINITION_FILE = "sweep.json"
CASES_DIR = "cases"
SUMMARY_FILE = "summary.json"

#: per analysis: the numeric quantities of a case summary → (units, long name)
QUANTITIES = {
    "run": {
        "frequency": ("Hz", "oscillation frequency of the monitored point"),
        "amplitude": ("m", "half peak-to-peak lateral motion over the final window"),
        "growth_rate": ("s-1", "envelope growth rate (< 0 decaying)"),
        "deflection": ("m", "final static displacement of the monitored point"),
        "energy_budget_error": ("1", "max |B(t) - B(0)| of the energy budget B, relative to "
                                "the energies involved"),
    },
    "modes": {
        "frequency": ("Hz", "frequency of the least stable mode"),
        "growth_rate": ("s-1", "growth rate Re(lambda) of the least stable mode (> 0 grows)"),
        "damping_ratio": ("1", "damping ratio of the least stable mode"),
        "bending_frequency": ("Hz", "frequency of the least stable bending mode"),
        "bending_growth_rate": ("s-1", "growth rate of the least stable bending mode"),
    },
    "critical": {
        "critical_value": (None, "critical value of the searched parameter (NaN: stable "
                           "over the interval)"),
        "frequency": ("Hz", "frequency of the critical mode (0: divergence)"),
    },
}

#: per analysis: the text quantities → long name
TEXTS = {
    "run": {"kind": "what happened: stable, oscillating, fluttering, diverged, unresolved, "
                    "failed"},
    "modes": {"kind": "stability of the equilibrium: stable, flutter or divergence",
              "mode_kind": "kind of the least stable mode: bending, torsion, axial, shear"},
    "critical": {"kind": "how stability is lost: flutter, divergence, or stable (not lost "
                         "over the interval)"},
}

ANALYSES = tuple(QUANTITIES)


def udunits(unit: str) -> str:
    """A case-schema unit in the UDUNITS form of the results files: "kg/m^3" → "kg m-3",
    "N s/m^2" → "N s m-2", "1/s" → "s-1", "m^2" → "m2"."""
    top, _, bottom = unit.partition("/")

    def terms(text: str, sign: int) -> list[str]:
        out = []
        for t in text.split():
            base, _, power = t.partition("^")
            n = sign * int(power or 1)
            if base != "1":
                out.append(base if n == 1 else f"{base}{n}")
        return out

    parts = terms(top, 1) + terms(bottom, -1)
    return " ".join(parts) if parts else ("1" if unit.strip() == "1" else "")


def key_unit(case, key: str) -> str:
    """The unit of the dotted case ``key`` in UDUNITS form (:func:`udunits`; "" when
    dimensionless or not a number), read from the case schema."""
    from flexitube.case.case import _unit

    return udunits(_unit(tuple(part.split("[")[0] for part in key.split("."))))


def new_dataset(design, what: str, *, units: dict[str, str], attrs: dict):
    """The Dataset of a sweep with every case ``pending``: the coordinates of ``design``
    (a :class:`flexitube.sweep.spec.Design`; ``units`` of each key), the quantities of
    ``what`` (:data:`QUANTITIES`, :data:`TEXTS`), ``status``, ``reason``, ``wall_time`` (s)
    and ``case`` (the number of each case's directory ``cases/<case>``)."""
    import xarray as xr

    dims, shape = design.dims, design.shape
    coords = {}
    for v in design.grid:
        coords[v.key] = xr.Variable((v.key,), np.asarray(v.values),
                                    {"units": units.get(v.key, ""), "long_name": v.key,
                                     "spec": v.spec})
    if design.sampled:
        coords["sample"] = ("sample", np.arange(len(design.samples)))
        for j, v in enumerate(design.sampled):
            coords[v.key] = xr.Variable(("sample",), design.samples[:, j],
                                        {"units": units.get(v.key, ""), "long_name": v.key,
                                         "spec": v.spec})
    data = {}
    for name, (unit, long_name) in QUANTITIES[what].items():
        if unit is None:
            unit = attrs.get("critical_units", "")
        data[name] = (dims, np.full(shape, np.nan), {"units": unit, "long_name": long_name})
    for name, long_name in TEXTS[what].items():
        data[name] = (dims, np.full(shape, "", dtype=object), {"long_name": long_name})
    data["status"] = (dims, np.full(shape, "pending", dtype=object),
                      {"long_name": "pending, completed or failed"})
    data["reason"] = (dims, np.full(shape, "", dtype=object),
                      {"long_name": "one-line reason of a failure"})
    data["wall_time"] = (dims, np.full(shape, np.nan),
                         {"units": "s", "long_name": "wall time of the case"})
    data["case"] = (dims, np.arange(design.size).reshape(shape),
                    {"long_name": "number of the case (its directory cases/<case>)"})
    return xr.Dataset(data, coords=coords, attrs=attrs)


def record(ds, index: int, summary: dict) -> None:
    """Put the summary of case number ``index`` (a dict of :func:`flexitube.sweep.execute.
    run_one`) into ``ds`` in place."""
    where = np.unravel_index(index, ds["case"].shape)
    for name in ds.data_vars:
        if name == "case" or name not in summary:
            continue
        value = summary[name]
        if ds[name].dtype == object:
            ds[name].values[where] = "" if value is None else str(value)
        else:
            ds[name].values[where] = np.nan if value is None else float(value)


def write(ds, directory) -> Path:
    """Write ``ds`` to ``directory/sweep.nc`` (or ``sweep.zarr`` when its ``sweep_store``
    attribute says so) atomically: a temporary file or store renamed over the old one, so a
    reader or a crash never sees half a dataset; returns the path."""
    counts = {s: int(np.sum(ds["status"].values == s)) for s in ("completed", "failed",
                                                               "pending")}
    out = ds.copy()
    out.attrs.update({f"cases_{k}": v for k, v in counts.items()})
    if out.attrs.get("sweep_store") == "zarr":
        return _write_zarr(out, Path(directory))
    from flexitube.io.netcdf import _netcdf4

    _netcdf4()
    path = Path(directory) / SWEEP_FILE
    tmp = path.with_name(f".{SWEEP_FILE}.{os.getpid()}.tmp")
    encoding = {name: {"dtype": str} for name in out.variables if out[name].dtype == object}
    try:
        out.to_netcdf(tmp, engine="netcdf4", encoding=encoding)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _write_zarr(out, directory: Path) -> Path:
    """``out`` as ``directory/sweep.zarr``: written beside it, then swapped in by two
    renames (a directory cannot be replaced in one), the old store removed after."""
    import shutil

    path = directory / SWEEP_ZARR
    tmp = directory / f".{SWEEP_ZARR}.{os.getpid()}.tmp"
    old = directory / f".{SWEEP_ZARR}.{os.getpid()}.old"
    for name in list(out.variables):
        if out[name].dtype == object:  # text: fixed-width unicode, which zarr stores as is
            out[name] = out[name].astype(str)
    try:
        # zarr format 2: its spec covers fixed-width text and consolidated metadata, so any
        # zarr reader opens the store (format 3 has neither yet)
        out.to_zarr(tmp, mode="w", consolidated=True, zarr_format=2)
        if path.exists():
            os.replace(path, old)
        os.replace(tmp, path)
    finally:
        for leftover in (tmp, old):
            if leftover.exists():
                shutil.rmtree(leftover)
    return path


def is_sweep(path) -> bool:
    """Whether ``path`` is a sweep directory (holds ``sweep.nc`` or ``sweep.zarr``), a
    ``sweep.nc`` file or a ``sweep.zarr`` store."""
    p = Path(path)
    if p.is_dir():
        return (p / SWEEP_FILE).is_file() or (p / SWEEP_ZARR).is_dir() or p.name == SWEEP_ZARR
    return p.is_file() and p.name == SWEEP_FILE


def load_sweep(path):
    """Read a sweep's dataset (``sweep.nc``, ``sweep.zarr``, or a sweep directory holding
    one) into memory as an ``xarray.Dataset``; ParameterError (RESULTS) when it is missing
    or unreadable."""
    from flexitube.io.netcdf import read_netcdf

    p = Path(path)
    if p.is_dir() and p.name != SWEEP_ZARR:
        p = p / SWEEP_ZARR if (p / SWEEP_ZARR).is_dir() else p / SWEEP_FILE
    if p.name == SWEEP_ZARR and p.is_dir():
        import xarray as xr

        try:
            ds = xr.open_zarr(p).load()
        except Exception as exc:  # zarr raises several kinds for a damaged store
            reason = " ".join(str(exc).split())[:200]
            raise ParameterError("RESULTS", f"not a readable zarr store ({reason})",
                                 str(p)) from None
    elif p.is_file():
        ds = read_netcdf(p)
    else:
        raise ParameterError("RESULTS", "no sweep.nc or sweep.zarr here", str(path))
    if "status" not in ds or ds.attrs.get("sweep_what") not in ANALYSES:
        raise ParameterError("RESULTS", "is a netCDF file but not a flexitube sweep", str(p))
    return ds
