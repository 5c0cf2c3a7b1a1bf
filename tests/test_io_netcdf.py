"""Results files: netCDF written chunk by chunk, readable at any time, never losing data."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import _fake_results as fake
from flexitube import __version__
from flexitube.case import Case
from flexitube.case.runner import case_attributes, run_case
from flexitube.errors import ParameterError
from flexitube.io.netcdf import ResultsWriter, load
from flexitube.io.schema import COORDINATES, VARIABLES, attributes

TIMES = np.arange(0.0, 1.0, 0.05)


def write(path, n_chunks=None, **kw):
    w = ResultsWriter(path, static=fake.static(8), attrs={"case_toml": "x = 1\n"}, **kw)
    for i, chunk in enumerate(fake.chunks(TIMES, 8, chunk=5)):
        if n_chunks is not None and i == n_chunks:
            break
        w.append(chunk)
    return w


def test_every_variable_has_units_and_description(tmp_path):
    w = write(tmp_path / "r.nc")
    w.close()
    ds = load(tmp_path / "r.nc")
    assert ds.attrs["status"] == "completed" and ds.attrs["case_toml"] == "x = 1\n"
    assert ds.sizes["time"] == len(TIMES) and ds.sizes["node"] == 9 and ds.sizes["joint"] == 7
    for name in VARIABLES:
        assert name in ds, name
        assert ds[name].attrs["units"] == VARIABLES[name].units
        assert ds[name].attrs["description"] == VARIABLES[name].description
        assert ds[name].dims == ("time", *VARIABLES[name].dims)
    for name in ("s_node", "s_element", "s_joint", "time"):
        assert name in ds.coords and ds[name].attrs["units"] in ("m", "s")
    assert list(ds["xyz"].values) == ["x", "y", "z"]
    expected = np.stack([fake.state(t, 8)["position"] for t in TIMES])
    np.testing.assert_array_equal(ds["position"].values, expected)
    np.testing.assert_array_equal(ds["time"].values, TIMES)
    assert set(attributes("reference_position")) == {"units", "long_name", "description"}
    assert "reference_position" in COORDINATES


_READER_SCRIPT = """
import sys, time
import xarray as xr
ds = xr.open_dataset({path!r})  # opened lazily and kept open, as a notebook would
print(ds.sizes["time"], flush=True)
sys.stdin.readline()
ds.close()
"""


def test_readable_between_chunks_while_another_process_holds_it_open(tmp_path):
    path = tmp_path / "r.nc"
    w = ResultsWriter(path, static=fake.static(8), attrs={})
    chunks = list(fake.chunks(TIMES, 8, chunk=5))
    w.append(chunks[0])
    reader = subprocess.Popen([sys.executable, "-c", _READER_SCRIPT.format(path=str(path))],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert reader.stdout.readline().strip() == "5"
        for i, chunk in enumerate(chunks[1:], start=2):
            w.append(chunk)
            with xr.open_dataset(path) as ds:
                assert ds.sizes["time"] == 5 * i
                assert ds.attrs["status"] == "running"
    finally:
        reader.communicate("done\n", timeout=30)
    w.close()
    assert load(path).sizes["time"] == len(TIMES)


def test_fields_filter_and_contract_errors(tmp_path):
    w = write(tmp_path / "r.nc", fields=["pressure"])
    w.close()
    ds = load(tmp_path / "r.nc")
    assert set(ds.data_vars) == {"position", "pressure", "reference_position"}
    w = ResultsWriter(tmp_path / "bad.nc", static=fake.static(8))
    with pytest.raises(KeyError, match="unknown result field 'presure'"):
        w.append({"time": np.zeros(1), "presure": np.zeros((1, 8))})
    with pytest.raises(ValueError, match="dimension element must have size 8"):
        w.append({"time": np.zeros(1), "pressure": np.zeros((1, 5))})


def test_interrupted_run_keeps_the_chunks_written(tmp_path):
    case = Case.from_dict({"title": "fake"})
    engine = fake.FakeEngine(t_end=2.0, dt_save=0.02, chunk=10, fail_after=3)
    with pytest.raises(KeyboardInterrupt):
        run_case(case, tmp_path / "run", engine=engine)
    ds = load(tmp_path / "run")
    assert ds.attrs["status"] == "interrupted"
    assert ds.sizes["time"] == 30
    np.testing.assert_allclose(ds["time"].values, engine.times[:30])
    assert ds.attrs["case_toml"] == case.text and ds.attrs["flexitube_version"] == __version__


def test_failed_integration_is_recorded(tmp_path):
    engine = fake.FakeEngine(t_end=2.0, fail_after=2, failure="Newton did not converge")
    result = run_case(Case.from_dict({}), tmp_path / "run", engine=engine)
    assert result.status == "failed" and result.saved_states == 20
    ds = load(result.results)
    assert ds.attrs["status"] == "failed" and "Newton" in ds.attrs["error"]
    assert ds.attrs["summary_kind"] == "failed"


_WRITER_SCRIPT = """
import sys, time
sys.path.insert(0, {tests!r})
import numpy as np
import _fake_results as fake
from flexitube.io.netcdf import ResultsWriter
w = ResultsWriter({path!r}, static=fake.static(8), attrs={{}})
for chunk in fake.chunks(np.arange(0.0, 100.0, 0.05), 8, chunk=5):
    w.append(chunk)
    print("chunk", flush=True)
    time.sleep(0.2)
"""


def test_file_of_a_killed_process_is_readable(tmp_path):
    path = tmp_path / "killed.nc"
    script = _WRITER_SCRIPT.format(tests=str(Path(__file__).parent), path=str(path))
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        for _ in range(3):
            assert proc.stdout.readline().strip() == "chunk"
        time.sleep(0.05)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    import netCDF4

    with netCDF4.Dataset(path) as raw:
        assert raw.getncattr("status") == "running"  # never closed properly …
        assert raw.getncattr("writer_pid") == proc.pid
    ds = load(path)
    # … the reader knows its writer is gone and says so, instead of "running" forever
    assert ds.attrs["status"] == "interrupted"
    assert f"(pid {proc.pid}) ended without closing the file" in ds.attrs["error"]
    assert ds.sizes["time"] >= 15 and ds.sizes["time"] % 5 == 0  # … but every chunk is there
    assert np.all(np.isfinite(ds["position"].values))


def test_file_of_a_live_writer_reads_as_running(tmp_path):
    import _fake_results as fake

    writer = ResultsWriter(tmp_path / "live.nc", static=fake.static(4))
    writer.append(next(fake.chunks(np.arange(0.0, 0.1, 0.02), 4, 5)))
    assert load(tmp_path / "live.nc").attrs["status"] == "running"  # this process writes it


def test_case_attributes_and_load_errors(tmp_path):
    attrs = case_attributes(Case.from_dict({"tube": {"length": 2.0}}))
    assert attrs["tube_length"] == 2.0 and attrs["display_radius"] == 0.011
    assert "[tube]" in attrs["case_resolved"]
    with pytest.raises(ParameterError, match="^RESULTS: no such results file"):
        load(tmp_path / "nothing")
    (tmp_path / "junk.nc").write_text("not netcdf")
    with pytest.raises(ParameterError, match="^RESULTS: not a readable netCDF file"):
        load(tmp_path / "junk.nc")


@pytest.mark.parametrize("inflow, kind, unit", [({"speed": 3.0}, "speed", "m s-1"),
                                                ({"flux": 2e-4}, "flux", "m3 s-1")])
def test_numeric_global_attributes_have_units(tmp_path, inflow, kind, unit):
    """Every numeric global attribute names its unit: in a suffix or in ``<name>_units``."""
    from flexitube.io.schema import GLOBAL_UNITS

    case = Case.from_dict({"tube": {"length": 2.0}, "fluid": {"density": 998.0, **inflow}})
    path = tmp_path / "r.nc"
    w = ResultsWriter(path, static=fake.static(8),
                      attrs={**case_attributes(case), "time_step_s": 1e-3})
    w.append(next(fake.chunks(TIMES, 8, chunk=5)))
    w.close(wall_time_s=0.5)
    ds = load(path)
    assert ds.attrs["inflow_kind"] == kind and ds.attrs["inflow_units"] == unit
    assert ds.attrs["inflow"] == next(iter(inflow.values()))
    assert ds.attrs["tube_length"] == 2.0 and ds.attrs["tube_length_units"] == "m"
    assert ds.attrs["fluid_density"] == 998.0 and ds.attrs["fluid_density_units"] == "kg m-3"
    assert ds.attrs["flow_area0_units"] == "m2" and ds.attrs["display_radius_units"] == "m"
    suffixed = ("_s", "_hz", "_m", "_m_s", "_steps", "_states", "_pid")
    for name, value in ds.attrs.items():
        if isinstance(value, float | np.floating) and not name.endswith(suffixed):
            assert name in GLOBAL_UNITS or name == "inflow", name
            assert f"{name}_units" in ds.attrs, name
