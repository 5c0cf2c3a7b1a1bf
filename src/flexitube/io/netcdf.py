"""netCDF4 results files written as the run goes, and :func:`load`.

The simulator delivers saved states in chunks; :class:`ResultsWriter` appends each chunk along
the unlimited ``time`` dimension and closes the file again, so that

* the file on disk is complete and readable (``xarray.open_dataset``) between chunks, also while
  the run continues and after it was killed: at most the chunk in flight is lost;
* another process (a notebook, ``flexitube plot``) may read it during the run.

Layout: coordinates ``time`` (s), ``node``, ``element``, ``joint`` with the reference arc lengths
``s_node``, ``s_element``, ``s_joint`` (m); component coordinates ``xyz``, ``body``, ``wxyz``;
every variable with ``units``, ``long_name`` and ``description`` from
:mod:`flexitube.io.schema`. Global attributes: the case file text (``case_toml``), the resolved
case (``case_resolved``), ``flexitube_version``, ``status`` (running → completed / interrupted /
failed) and the end-of-run summary; a numeric attribute names its unit in a suffix
(``wall_time_s``) or has a companion ``<name>_units`` (``tube_length_units = "m"``,
:data:`flexitube.io.schema.GLOBAL_UNITS`).
"""

from __future__ import annotations

import datetime as _dt
import logging
import os
import socket
import time as _time
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from flexitube.io.schema import COMPONENTS, COORDINATES, VARIABLES, attributes, global_units

log = logging.getLogger(__name__)

RESULTS_FILE = "results.nc"

_STATIC = {"node": "s_node", "element": "s_element", "joint": "s_joint"}


def _netcdf4():
    # A reader holding the file open (a notebook) must not make the writer fail: HDF5's file
    # locking would refuse the writer's re-open. The variable is read by HDF5 at each open,
    # so it has to be set before the first one; an explicit user setting wins.
    os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")
    import netCDF4

    return netCDF4


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def stack_states(states) -> dict[str, np.ndarray]:
    """Stack a sequence of per-time state mappings into one chunk (leading time axis)."""
    states = list(states)
    if not states:
        return {}
    return {k: np.stack([np.asarray(s[k]) for s in states]) for k in states[0]}


class ResultsWriter:
    """Append chunks of saved states to a netCDF4 file, flushing (closing) after each chunk.

    Parameters:

    * ``path`` -- the ``.nc`` file to create (overwritten).
    * ``static`` -- reference arc lengths: ``s_node`` (node), ``s_element`` (element) and
      optionally ``s_joint`` (joint), m; optionally ``reference_position`` (node, xyz), m.
    * ``attrs`` -- global attributes (strings or numbers), e.g. from :func:`case_attributes`.
    * ``fields`` -- names to save (default: every field of the contract the chunks contain);
      ``position`` is always saved.
    * ``compress`` -- zlib level 4 with shuffle (lossless).

    Each chunk is a mapping with ``time`` of shape (n,) (s) and, for every field, an array of
    shape (n, *dims) following :data:`flexitube.io.schema.VARIABLES` (dims without time).
    Fields not in the schema raise ``KeyError`` at the first chunk (the contract is the schema).

    Use as a context manager: leaving it by an exception marks the file ``interrupted``.
    """

    def __init__(self, path, *, static: Mapping[str, np.ndarray], attrs: Mapping | None = None,
                 fields=None, compress: bool = True):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fields = None if fields is None or "all" in fields else {*fields, "position"}
        self.compress = compress
        self.n_saved = 0
        self.t_last = None
        self._created_vars = False
        self._pending: list[dict[str, np.ndarray]] = []
        self._static = {k: np.asarray(v, dtype=float) for k, v in static.items()}
        for k in ("s_node", "s_element"):
            if k not in self._static:
                raise ValueError(f"static: {k} (m) is required")
        nc4 = _netcdf4()
        with nc4.Dataset(self.path, "w", format="NETCDF4") as ds:
            ds.createDimension("time", None)
            t = ds.createVariable("time", "f8", ("time",))
            t.setncatts(attributes("time"))
            for name, comps in COMPONENTS.items():
                ds.createDimension(name, len(comps))
                v = ds.createVariable(name, str, (name,))
                for i, c in enumerate(comps):
                    v[i] = c
            for dim, coord in _STATIC.items():
                if coord in self._static:
                    self._add_static(ds, dim, coord)
            if "reference_position" in self._static:
                ref = ds.createVariable("reference_position", "f8", ("node", "xyz"))
                ref[:] = self._static["reference_position"].reshape(len(ds.dimensions["node"]), 3)
                ref.setncatts(attributes("reference_position"))
                ref.coordinates = "s_node"
            meta = {
                "Conventions": "CF-1.10",
                "created": _now(),
                "status": "running",
                # who writes it: a reader can tell a run that was killed (SIGKILL, a crash)
                # from one still running (:func:`load`)
                "writer_pid": os.getpid(),
                "writer_host": socket.gethostname(),
            }
            meta.update({k: v for k, v in (attrs or {}).items() if v is not None})
            meta.update(global_units(meta))  # tube_length_units = "m", …
            ds.setncatts({k: _attr(v) for k, v in meta.items()})

    def _add_static(self, ds, dim: str, coord: str):
        values = self._static[coord]
        ds.createDimension(dim, len(values))
        idx = ds.createVariable(dim, "i4", (dim,))
        idx[:] = np.arange(len(values))
        idx.long_name = f"{dim} index"
        v = ds.createVariable(coord, "f8", (dim,))
        v[:] = values
        v.setncatts(attributes(coord))
        # CF: auxiliary coordinates not attached to any variable are listed globally
        listed = ds.getncattr("coordinates").split() if "coordinates" in ds.ncattrs() else []
        ds.setncattr("coordinates", " ".join([*listed, coord]))

    # -- appending ----------------------------------------------------------------------------

    def append(self, chunk: Mapping[str, np.ndarray]) -> None:
        """Append one chunk (``time`` (n,) in s plus fields (n, *dims)) and flush it to disk."""
        chunk = {k: np.asarray(v) for k, v in chunk.items()}
        if "time" not in chunk:
            raise KeyError("chunk: 'time' (s) is required")
        n = len(np.atleast_1d(chunk["time"]))
        if n == 0:
            return
        chunk["time"] = np.atleast_1d(chunk["time"]).astype(float)
        for name in chunk:
            if name != "time" and name not in VARIABLES and name not in COORDINATES:
                raise KeyError(f"chunk: unknown result field {name!r}; add it to "
                               "flexitube.io.schema.VARIABLES")
        self._pending.append(chunk)
        self._flush()

    def _flush(self, attempts: int = 5) -> None:
        nc4 = _netcdf4()
        for attempt in range(attempts):
            try:
                with nc4.Dataset(self.path, "a") as ds:
                    while self._pending:
                        self._write(ds, self._pending[0])
                        self._pending.pop(0)
                return
            except OSError as exc:  # e.g. the file is busy; keep the data and retry
                log.warning("could not write %s (%s); retrying", self.path, exc)
                _time.sleep(0.05 * 2**attempt)
        log.error("results kept in memory; will retry at the next chunk: %s", self.path)

    def _write(self, ds, chunk):
        t = chunk["time"]
        n = len(t)
        if not self._created_vars:
            self._create_variables(ds, chunk, n)
        i0 = self.n_saved
        ds.variables["time"][i0:i0 + n] = t
        for name, arr in chunk.items():
            if name == "time" or name not in ds.variables:
                continue
            ds.variables[name][i0:i0 + n, ...] = arr.reshape((n, *ds.variables[name].shape[1:]))
        self.n_saved += n
        self.t_last = float(t[-1])
        ds.setncattr("saved_states", self.n_saved)

    def _create_variables(self, ds, chunk, n):
        for name, arr in chunk.items():
            if name == "time" or name in COORDINATES:
                continue
            if self.fields is not None and name not in self.fields:
                continue
            var = VARIABLES[name]
            shape = arr.shape[1:]
            if len(shape) != len(var.dims):
                raise ValueError(f"chunk: {name} must have dims (time, {', '.join(var.dims)}), "
                                 f"got shape {arr.shape}")
            for dim, size in zip(var.dims, shape, strict=True):
                if dim not in ds.dimensions:
                    if dim == "joint":  # joints known only from the data (e.g. no s_joint)
                        s = self._static.get("s_joint")
                        if s is None or len(s) != size:
                            s_n = self._static["s_node"]
                            if size == len(s_n) - 2:  # open tube: the interior nodes
                                s = s_n[1:-1]
                            elif size == len(s_n):  # ring, periodic: every node
                                s = s_n
                            else:
                                s = np.arange(size, dtype=float)
                        self._static["s_joint"] = np.asarray(s, dtype=float)
                        self._add_static(ds, "joint", "s_joint")
                    else:
                        raise ValueError(f"chunk: {name} has unknown dimension {dim!r}")
                if len(ds.dimensions[dim]) != size:
                    raise ValueError(f"chunk: {name} dimension {dim} must have size "
                                     f"{len(ds.dimensions[dim])}, got {size}")
            dtype = "f8" if np.issubdtype(arr.dtype, np.floating) or arr.dtype == bool else "i8"
            v = ds.createVariable(
                name, dtype, ("time", *var.dims), zlib=self.compress, shuffle=self.compress,
                complevel=4, chunksizes=(max(n, 1), *shape),
            )
            v.setncatts(attributes(name))
            coords = [_STATIC[d] for d in var.dims if d in _STATIC]
            if coords:  # CF: the reference arc lengths are auxiliary coordinates
                v.coordinates = " ".join(coords)
        self._created_vars = True

    # -- finishing ----------------------------------------------------------------------------

    def close(self, status: str = "completed", **attrs) -> None:
        """Flush what is pending and record ``status`` (and other attributes) in the file."""
        if self._pending:
            self._flush(attempts=10)
        nc4 = _netcdf4()
        with nc4.Dataset(self.path, "a") as ds:
            meta = {"status": status, "finished": _now(), "saved_states": self.n_saved}
            meta.update({k: v for k, v in attrs.items() if v is not None})
            ds.setncatts({k: _attr(v) for k, v in meta.items()})
        if self._pending:
            raise OSError(f"could not write {len(self._pending)} chunk(s) to {self.path}")

    @property
    def pending(self) -> int:
        """How many appended chunks are not on disk yet (kept in memory after a failed
        write, retried at the next chunk)."""
        return len(self._pending)

    def move_to(self, path) -> None:
        """Rename the file to ``path`` (``os.replace``: atomic, replacing a file there) and
        keep appending to it there."""
        path = Path(path)
        os.replace(self.path, path)
        self.path = path

    def set_attributes(self, **attrs) -> None:
        """Write global attributes now (e.g. progress notes)."""
        nc4 = _netcdf4()
        with nc4.Dataset(self.path, "a") as ds:
            ds.setncatts({k: _attr(v) for k, v in attrs.items() if v is not None})

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close("completed")
        else:
            why = "interrupted" if issubclass(exc_type, KeyboardInterrupt) else "failed"
            try:
                self.close(why, error=f"{exc_type.__name__}: {exc}"[:2000])
            except Exception:  # noqa: BLE001  (never mask the original error)
                log.exception("could not finalise %s", self.path)
        return False


def _attr(v):
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, int | float | str | np.number):
        return v
    if isinstance(v, list | tuple | np.ndarray):
        arr = np.asarray(v)
        return arr if arr.dtype.kind in "fiu" else str(list(v))
    return str(v)


def results_path(path) -> Path:
    """The results file for ``path``: the file itself, or ``results.nc`` inside a directory."""
    p = Path(path)
    if p.is_dir():
        p = p / RESULTS_FILE
    return p


def saved_frames(path, stop: int) -> dict[str, np.ndarray]:
    """The first ``stop`` saved states of a results file as written: ``time`` (s) and every
    variable along ``time`` (no decoding, no fill-value masking), e.g. to copy them into a
    new file bit for bit."""
    nc4 = _netcdf4()
    with nc4.Dataset(path, "r") as ds:
        ds.set_auto_mask(False)
        return {name: np.asarray(v[:stop]) for name, v in ds.variables.items()
                if v.dimensions[:1] == ("time",)}


def _writer_gone(attrs) -> bool:
    """True when the process that writes a ``running`` file is known to have ended: it ran on
    this host and no process has its id any more."""
    pid, host = attrs.get("writer_pid"), attrs.get("writer_host")
    if pid is None or host != socket.gethostname():
        return False
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return True
    except (PermissionError, OverflowError, ValueError):  # someone else's process: alive
        return False
    return False


def drawable(ds):
    """``ds`` if at least one saved state has finite positions, else :class:`ParameterError`
    (RESULTS): a file written by another program, or by an old version that saved a
    blow-up's NaNs, has nothing to draw."""
    from flexitube.errors import ParameterError

    if not np.isfinite(ds["position"].values).all(axis=(1, 2)).any():
        raise ParameterError("RESULTS", "has no saved state with finite positions to draw")
    return ds


def read_netcdf(path):
    """The netCDF file at ``path`` read into memory (``xarray.Dataset``); ParameterError
    (RESULTS) with the reader's reason, on one line, when it is not a readable netCDF file."""
    import xarray as xr

    from flexitube.errors import ParameterError

    _netcdf4()  # sets the locking policy before the first open
    try:
        return xr.load_dataset(path)
    except (OSError, ValueError) as exc:
        reason = " ".join(str(exc).split())[:200]
        raise ParameterError("RESULTS", f"not a readable netCDF file ({reason})",
                             str(path)) from None


def load(path, *, require_frames: bool = True):
    """Read a results file (or a results directory) into memory as an ``xarray.Dataset``.

    Variables carry ``units`` and ``description`` attributes (SI; see the results reference);
    coordinates are ``time`` (s), ``node``, ``element``, ``joint`` with ``s_node`` etc. (m).
    The file is closed afterwards, so a running simulation can keep appending to it. A file
    still being written (``ds.attrs["status"] == "running"``) holds the chunks saved so far.
    A missing or unreadable file, a netCDF file that is not flexitube results, and (with
    ``require_frames``) one with no saved state yet raise :class:`ParameterError` (RESULTS).
    """

    from flexitube.errors import ParameterError

    p = results_path(path)
    if not p.exists():
        raise ParameterError("RESULTS", "no such results file or directory", str(path))
    ds = read_netcdf(p)
    if ds.attrs.get("status") == "running" and _writer_gone(ds.attrs):
        ds.attrs["status"] = "interrupted"
        ds.attrs["error"] = (f"the run's process (pid {ds.attrs['writer_pid']}) ended without "
                             "closing the file: killed (SIGKILL) or crashed")
    if "s_node" not in ds.variables or "status" not in ds.attrs:
        raise ParameterError("RESULTS", "is a netCDF file but not flexitube results (no s_node "
                             "coordinate or status attribute)", str(p))
    if require_frames and ("position" not in ds.variables or ds.sizes.get("time", 0) == 0):
        raise ParameterError("RESULTS", f"holds no saved states yet (status "
                             f"{ds.attrs['status']!r})", str(p))
    return ds
