"""VTK time series of the tube for ParaView: one ``.vtp`` per saved state plus a ``.pvd`` index.

Each ``.vtp`` (VTK XML PolyData, binary inline, little endian) holds the centre line as one
polyline (closed for a ring) with point data:

* ``radius`` (m) -- drawing radius: the outer radius, widened or narrowed so that the flow
  area change is visible, r = √(r_out² + (A − A0)/π) (wall area kept), interpolated to nodes;
* the node fields of the results schema (``velocity``, ``volume_flux``);
* the element fields (``pressure``, ``area``, ``flow_speed``, ``strain_Gamma``, …) interpolated
  to the nodes (mean of the adjacent elements).

In ParaView: open ``tube.pvd``, add a *Tube* filter with *Vary Radius: By Absolute Scalar*
on ``radius``. The netCDF file stays the exact store; VTK is a viewing export.
The ``.pvd`` index is rewritten (atomically) after every chunk, so a running simulation can be
followed in ParaView (*File → Reload*).
"""

from __future__ import annotations

import base64
import os
from collections.abc import Mapping
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from flexitube.io.schema import VARIABLES

_NODE_FIELDS = ("velocity", "volume_flux")
_ELEMENT_FIELDS = ("pressure", "area", "flow_speed", "strain_Gamma", "angular_velocity")


def _b64(arr: np.ndarray) -> str:
    data = np.ascontiguousarray(arr).tobytes()
    header = np.array([len(data)], dtype="<u8").tobytes()
    return base64.b64encode(header + data).decode("ascii")


def _data_array(name: str, arr: np.ndarray) -> str:
    arr = np.asarray(arr)
    if arr.dtype.kind == "f":
        arr, vtype = arr.astype("<f8"), "Float64"
    else:
        arr, vtype = arr.astype("<i8"), "Int64"
    ncomp = 1 if arr.ndim == 1 else arr.shape[1]
    return (f'<DataArray type="{vtype}" Name={quoteattr(name)} NumberOfComponents="{ncomp}" '
            f'format="binary">{_b64(arr.reshape(-1))}</DataArray>')


def element_to_node(values: np.ndarray, n_nodes: int) -> np.ndarray:
    """Interpolate element values (E, …) to nodes (n_nodes, …): mean of the adjacent elements.

    Open tube (n_nodes = E + 1): the end nodes take their single element's value. Ring or
    periodic tube (n_nodes = E): node i lies between elements i − 1 and i (periodic).
    """
    v = np.asarray(values, dtype=float)
    if n_nodes == len(v):
        return 0.5 * (v + np.roll(v, 1, axis=0))
    out = np.empty((n_nodes, *v.shape[1:]))
    out[0], out[-1] = v[0], v[-1]
    out[1:-1] = 0.5 * (v[:-1] + v[1:])
    return out


def drawing_radius(area_nodes, radius: float, area0: float) -> np.ndarray:
    """r = √(r_out² + (A − A0)/π), m, floored at 0.2 r_out: the tube swells/narrows with A."""
    r2 = radius**2 + (np.asarray(area_nodes, dtype=float) - area0) / np.pi
    return np.sqrt(np.maximum(r2, (0.2 * radius) ** 2))


def polydata(state: Mapping[str, np.ndarray], *, radius: float, area0: float,
             closed: bool = False) -> str:
    """VTK XML PolyData text of one saved state (``position`` (node, 3) m, other fields)."""
    pos = np.asarray(state["position"], dtype=float)
    n = len(pos)
    ids = np.arange(n, dtype=np.int64)
    if closed:
        ids = np.append(ids, 0)
    point_arrays = []
    if "area" in state and area0 > 0:
        rad = drawing_radius(element_to_node(state["area"], n), radius, area0)
    else:
        rad = np.full(n, radius)
    point_arrays.append(_data_array("radius", rad))
    for name in _NODE_FIELDS:
        if name in state and np.shape(state[name])[0] == n:
            point_arrays.append(_data_array(name, np.asarray(state[name])))
    for name in _ELEMENT_FIELDS:
        if name in state:
            point_arrays.append(_data_array(name, element_to_node(state[name], n)))
    return (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" '
        'header_type="UInt64">\n<PolyData>\n'
        f'<Piece NumberOfPoints="{n}" NumberOfVerts="0" NumberOfLines="1" '
        'NumberOfStrips="0" NumberOfPolys="0">\n'
        f'<PointData Scalars="radius">\n{chr(10).join(point_arrays)}\n</PointData>\n'
        f'<Points>{_data_array("Points", pos)}</Points>\n'
        f'<Lines>{_data_array("connectivity", ids)}'
        f'{_data_array("offsets", np.array([len(ids)], dtype=np.int64))}</Lines>\n'
        "</Piece>\n</PolyData>\n</VTKFile>\n"
    )


class VTKSeriesWriter:
    """Write ``<directory>/tube_NNNNNN.vtp`` per saved state and the index ``<pvd>``.

    Parameters: ``directory`` for the ``.vtp`` files, ``pvd`` path of the index (default
    ``<directory>/../tube.pvd``), ``radius`` drawing radius (m), ``area0`` undeformed flow
    area (m²), ``closed`` (ring: close the polyline).
    """

    def __init__(self, directory, *, radius: float, area0: float = 0.0, closed: bool = False,
                 pvd=None):
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.pvd = Path(pvd) if pvd is not None else self.directory.parent / "tube.pvd"
        self.radius, self.area0, self.closed = float(radius), float(area0), closed
        self.entries: list[tuple[float, str]] = []

    def append(self, chunk: Mapping[str, np.ndarray]) -> None:
        """Write one ``.vtp`` per time in the chunk (``time`` (n,) s, fields (n, …))."""
        times = np.atleast_1d(np.asarray(chunk["time"], dtype=float))
        names = [k for k in chunk if k in VARIABLES]
        for j, t in enumerate(times):
            state = {k: np.asarray(chunk[k])[j] for k in names}
            name = f"tube_{len(self.entries):06d}.vtp"
            text = polydata(state, radius=self.radius, area0=self.area0, closed=self.closed)
            (self.directory / name).write_text(text, encoding="ascii")
            self.entries.append((float(t), name))
        self._write_index()

    def _write_index(self) -> None:
        rel = os.path.relpath(self.directory, self.pvd.parent)
        rows = "\n".join(
            f'<DataSet timestep="{t!r}" group="" part="0" '
            f"file={quoteattr(Path(rel, name).as_posix())}/>"
            for t, name in self.entries
        )
        text = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" '
                f'byte_order="LittleEndian">\n<Collection>\n{rows}\n</Collection>\n</VTKFile>\n')
        tmp = self.pvd.with_suffix(".pvd.tmp")
        tmp.write_text(text, encoding="ascii")
        os.replace(tmp, self.pvd)


def write_vtk(ds, directory, *, pvd=None) -> Path:
    """Export a results Dataset (:func:`flexitube.io.load`) as a VTK series; returns the .pvd.

    Uses the global attributes ``display_radius`` (m), ``flow_area0`` (m²) and ``topology``
    written by the runner (defaults: radius 1 % of the tube length, no area scaling).
    """
    pos = ds["position"].values
    L = float(ds.attrs.get("tube_length", np.ptp(ds["s_node"].values) or 1.0))
    w = VTKSeriesWriter(
        directory,
        radius=float(ds.attrs.get("display_radius", 0.01 * L)),
        area0=float(ds.attrs.get("flow_area0", 0.0)),
        closed=ds.attrs.get("topology") == "ring",
        pvd=pvd,
    )
    chunk = {"time": ds["time"].values, "position": pos}
    for name in (*_NODE_FIELDS, *_ELEMENT_FIELDS):
        if name in ds:
            chunk[name] = ds[name].values
    w.append(chunk)
    return w.pvd
