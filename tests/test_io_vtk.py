"""VTK export: the .vtp files decode to the saved arrays; the .pvd index lists every state."""

from __future__ import annotations

import base64
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import _fake_results as fake
from flexitube.case import Case
from flexitube.case.runner import run_case
from flexitube.io.netcdf import load
from flexitube.io.vtk import VTKSeriesWriter, drawing_radius, element_to_node, write_vtk


def decode(da: ET.Element) -> np.ndarray:
    """Decode a binary inline DataArray (UInt64 header + little-endian data, one base64 run)."""
    raw = base64.b64decode(da.text)
    n = int(np.frombuffer(raw[:8], "<u8")[0])
    dtype = {"Float64": "<f8", "Int64": "<i8"}[da.get("type")]
    data = np.frombuffer(raw[8:8 + n], dtype)
    ncomp = int(da.get("NumberOfComponents", "1"))
    return data.reshape(-1, ncomp) if ncomp > 1 else data


def arrays(path) -> dict[str, np.ndarray]:
    root = ET.parse(path).getroot()
    assert root.get("type") == "PolyData" and root.get("header_type") == "UInt64"
    return {da.get("Name"): decode(da) for da in root.iter("DataArray")}


def test_polyline_points_and_fields_round_trip(tmp_path):
    w = VTKSeriesWriter(tmp_path / "vtk", radius=0.011, area0=fake.A0)
    times = np.arange(0, 0.5, 0.1)
    for chunk in fake.chunks(times, 8, chunk=2):
        w.append(chunk)
    pvd = ET.parse(tmp_path / "tube.pvd").getroot()
    entries = list(pvd.iter("DataSet"))
    assert [float(e.get("timestep")) for e in entries] == pytest.approx(times)
    last = arrays(tmp_path / entries[-1].get("file"))
    state = fake.state(times[-1], 8)
    np.testing.assert_array_equal(last["Points"], state["position"])
    np.testing.assert_array_equal(last["connectivity"], np.arange(9))
    np.testing.assert_array_equal(last["offsets"], [9])
    np.testing.assert_array_equal(last["velocity"], state["velocity"])
    np.testing.assert_allclose(last["pressure"], element_to_node(state["pressure"], 9))
    np.testing.assert_allclose(
        last["radius"], drawing_radius(element_to_node(state["area"], 9), 0.011, fake.A0))


def test_element_to_node_and_radius():
    v = np.array([1.0, 3.0, 5.0])
    np.testing.assert_allclose(element_to_node(v, 4), [1, 2, 4, 5])  # open tube
    np.testing.assert_allclose(element_to_node(v, 3), [3, 2, 4])  # ring: periodic
    # the wall area is kept: r² − A/π is the same for every radius
    r = drawing_radius([1e-4, 2e-4], 0.011, 2e-4)
    np.testing.assert_allclose(r**2 - np.array([1e-4, 2e-4]) / np.pi,
                               0.011**2 - 2e-4 / np.pi)


def test_ring_polyline_is_closed_and_runner_writes_vtk(tmp_path):
    w = VTKSeriesWriter(tmp_path / "vtk", radius=0.01, closed=True)
    pos = np.stack([np.cos(np.arange(6)), np.sin(np.arange(6)), np.zeros(6)], axis=1)
    w.append({"time": np.array([0.0]), "position": pos[None]})
    a = arrays(tmp_path / "vtk" / "tube_000000.vtp")
    np.testing.assert_array_equal(a["connectivity"], [0, 1, 2, 3, 4, 5, 0])
    result = run_case(Case.from_dict({"output": {"vtk": True}}), tmp_path / "run",
                      engine=fake.FakeEngine(t_end=0.4, dt_save=0.1))
    assert result.vtk == tmp_path / "run" / "tube.pvd"
    assert len(list((tmp_path / "run" / "vtk").glob("tube_*.vtp"))) == 5
    pvd = write_vtk(load(result.results), tmp_path / "export" / "vtk")
    assert len(list(ET.parse(pvd).getroot().iter("DataSet"))) == 5
