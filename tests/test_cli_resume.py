"""``flexitube run CASE --resume DIR``: continuing an interrupted run from its checkpoint.

The command-line checks use a synthetic engine that can be checkpointed (the frames of
``_fake_results``); the end-to-end test kills a real run (SIGKILL, in a subprocess) and
compares every saved frame of the resumed file with an uninterrupted run.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import _fake_results as fake
from flexitube.case import checkpoint, runner
from flexitube.cli import run
from flexitube.io.netcdf import ResultsWriter, load

CASE = 'title = "resumed hose"\n' + fake.HOSE_CASE


@pytest.fixture(autouse=True)
def _no_compilation_cache(monkeypatch):
    monkeypatch.setenv("FLEXITUBE_CACHE_DIR", "")


@pytest.fixture
def case_file(tmp_path):
    p = tmp_path / "hose.toml"
    p.write_text(CASE)
    return p


class Resumable(fake.FakeEngine):
    """The synthetic engine with a checkpoint: the number of chunks delivered."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.skip = 0
        self.delivered = 0
        self.total = len(list(fake.chunks(self.times, self.n_elements, self.chunk)))

    def run(self, callback):
        for i, c in enumerate(fake.chunks(self.times, self.n_elements, self.chunk)):
            if i < self.skip:
                continue
            if self.fail_after is not None and i == self.fail_after:
                raise KeyboardInterrupt
            self.delivered = i + 1
            callback(c)
        return None

    def checkpoint(self):
        if self.delivered == self.total:
            return None
        return {"leaves": [np.array([self.delivered])], "done": self.delivered * self.chunk,
                "stats": {"status": "ok"}}

    def restore(self, point):
        self.skip = int(point["leaves"][0][0])


@pytest.fixture
def engines(monkeypatch):
    """default_engine → Resumable; ``engines.fail_after`` sets where the next one stops."""
    made = []

    class Factory(list):
        fail_after = None

    factory = Factory()

    def make(case):
        e = Resumable(t_end=case.run.duration, fail_after=factory.fail_after)
        made.append(e)
        factory.append(e)
        return e

    monkeypatch.setattr(runner, "default_engine", make)
    return factory


def _one_line_error(capsys, needle):
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"flexitube: error: {needle}") and "\n" not in err, err


def _interrupted(case_file, out, engines, capsys, after=2):
    engines.fail_after = after
    assert run(["run", str(case_file), "-o", str(out), "-q"]) == 130
    engines.fail_after = None
    capsys.readouterr()
    assert (out / checkpoint.CHECKPOINT_FILE).is_file()


def test_an_interrupted_run_resumes_to_the_uninterrupted_results(case_file, tmp_path,
                                                                 engines, capsys):
    assert run(["run", str(case_file), "-o", str(tmp_path / "ref"), "-q"]) == 0
    assert not (tmp_path / "ref" / checkpoint.CHECKPOINT_FILE).exists()  # removed when done
    out = tmp_path / "cut"
    _interrupted(case_file, out, engines, capsys)
    assert load(out).sizes["time"] == 20
    assert run(["run", str(case_file), "--resume", str(out), "-q"]) == 0
    ref, ds = load(tmp_path / "ref"), load(out)
    assert ds.attrs["status"] == "completed"
    assert ds.attrs["resumed_from_time_s"] == float(ref["time"][19])
    assert engines[-1].skip == 2  # the restored checkpoint: two chunks done
    for name in ("time", "position", "velocity", "pressure"):
        np.testing.assert_array_equal(ds[name].values, ref[name].values)
    assert not (out / checkpoint.CHECKPOINT_FILE).exists()


def test_a_resumed_run_can_be_interrupted_and_resumed_again(case_file, tmp_path, engines,
                                                            capsys):
    assert run(["run", str(case_file), "-o", str(tmp_path / "ref"), "-q"]) == 0
    out = tmp_path / "cut"
    _interrupted(case_file, out, engines, capsys, after=2)
    engines.fail_after = 6
    assert run(["run", str(case_file), "--resume", str(out), "-q"]) == 130
    engines.fail_after = None
    assert load(out).sizes["time"] == 60
    assert run(["run", str(case_file), "--resume", str(out), "-q"]) == 0
    ds, ref = load(out), load(tmp_path / "ref")
    assert ds.attrs["resumed_from_time_s"] == float(ref["time"][59])
    np.testing.assert_array_equal(ds["position"].values, ref["position"].values)


def test_resuming_continues_the_vtk_series(case_file, tmp_path, engines, capsys):
    case_file.write_text(CASE + "[output]\nvtk = true\n")
    assert run(["run", str(case_file), "-o", str(tmp_path / "ref"), "-q"]) == 0
    out = tmp_path / "cut"
    _interrupted(case_file, out, engines, capsys)
    assert run(["run", str(case_file), "--resume", str(out), "-q"]) == 0
    assert (out / "tube.pvd").read_text() == (tmp_path / "ref" / "tube.pvd").read_text()
    assert len(list((out / "vtk").glob("*.vtp"))) == 101
    for name in ("tube_000000.vtp", "tube_000019.vtp", "tube_000020.vtp", "tube_000100.vtp"):
        assert (out / "vtk" / name).read_text() == (tmp_path / "ref" / "vtk" / name).read_text()


def test_a_run_killed_before_its_first_checkpoint_starts_again(case_file, tmp_path, engines,
                                                                capsys):
    assert run(["run", str(case_file), "-o", str(tmp_path / "ref"), "-q"]) == 0
    out = tmp_path / "cut"
    engines.fail_after = 0
    assert run(["run", str(case_file), "-o", str(out), "-q"]) == 130
    engines.fail_after = None
    assert not (out / checkpoint.CHECKPOINT_FILE).exists()
    assert run(["run", str(case_file), "--resume", str(out), "-q"]) == 0
    ds, ref = load(out), load(tmp_path / "ref")
    assert ds.attrs["status"] == "completed" and "resumed_from_time_s" not in ds.attrs
    np.testing.assert_array_equal(ds["position"].values, ref["position"].values)


def test_a_checkpoint_of_another_version_is_refused(case_file, tmp_path, engines, capsys):
    out = tmp_path / "cut"
    _interrupted(case_file, out, engines, capsys)
    path = out / checkpoint.CHECKPOINT_FILE
    meta, leaves = checkpoint.read(path)
    checkpoint.write(path, leaves=leaves, meta={**meta, "flexitube_version": "0.0.1"})
    assert run(["run", str(case_file), "--resume", str(out), "-q"]) == 2
    _one_line_error(capsys, f"--resume: the checkpoint {path} was written by flexitube 0.0.1")


def test_resuming_with_another_case_is_refused(case_file, tmp_path, engines, capsys):
    out = tmp_path / "cut"
    _interrupted(case_file, out, engines, capsys)
    other = tmp_path / "other.toml"
    other.write_text(CASE.replace("speed = 5.0", "speed = 5.5"))
    assert run(["run", str(other), "--resume", str(out), "-q"]) == 2
    _one_line_error(capsys, f"--resume: {out} holds a run of another case")
    assert run(["run", str(case_file), "--resume", str(out), "-o", str(tmp_path / "x"),
                "-q"]) == 2
    _one_line_error(capsys, "--resume: replaces --out")
    assert run(["run", str(case_file), "--resume", str(tmp_path / "none"), "-q"]) == 2
    _one_line_error(capsys, "--resume: is not a results directory")


def test_resuming_a_completed_run_leaves_it_as_it_is(case_file, tmp_path, engines, capsys):
    out = tmp_path / "done"
    assert run(["run", str(case_file), "-o", str(out), "-q"]) == 0
    capsys.readouterr()
    before = (out / "results.nc").read_bytes()
    assert run(["run", str(case_file), "--resume", str(out)]) == 0
    assert "already completed (101 saved states): nothing to resume" in capsys.readouterr().out
    assert (out / "results.nc").read_bytes() == before
    other = tmp_path / "other.toml"
    other.write_text(CASE.replace("duration = 2.0", "duration = 3.0"))
    assert run(["run", str(other), "--resume", str(out), "-q"]) == 2
    _one_line_error(capsys, f"--resume: {out} holds a run of another case")


def test_a_run_still_being_written_is_not_resumed(case_file, tmp_path, engines, capsys):
    out = tmp_path / "live"
    out.mkdir()
    # a results file whose writer (this process) is alive: status running
    ResultsWriter(out / "results.nc", static=fake.static(), attrs={"case_name": "x"})
    assert run(["run", str(case_file), "--resume", str(out), "-q"]) == 2
    _one_line_error(capsys, f"--resume: the results in {out} were not written by a run that "
                    "can be resumed")
    from flexitube.case import Case

    ResultsWriter(out / "results.nc", static=fake.static(), attrs={
        "case_sha256": checkpoint.case_hash(Case.from_toml(case_file))})
    assert run(["run", str(case_file), "--resume", str(out), "-q"]) == 2
    _one_line_error(capsys, f"--resume: the run in {out} is still running (process "
                    f"{os.getpid()}")


@pytest.mark.parametrize("damage", ["truncate", "garbage", "empty"])
def test_a_damaged_checkpoint_is_a_one_line_error(case_file, tmp_path, engines, capsys,
                                                  damage):
    out = tmp_path / "cut"
    _interrupted(case_file, out, engines, capsys)
    path = out / checkpoint.CHECKPOINT_FILE
    data = path.read_bytes()
    path.write_bytes({"truncate": data[: len(data) // 2], "garbage": b"\x00not a zip" * 50,
                      "empty": b""}[damage])
    assert run(["run", str(case_file), "--resume", str(out), "-q"]) == 2
    _one_line_error(capsys, f"--resume: the checkpoint {path} is unreadable (truncated or "
                    "corrupt")


def test_the_checkpoint_is_replaced_atomically(tmp_path, monkeypatch):
    """A write that dies before the rename (here: the flush to disk fails) leaves the
    previous checkpoint whole and no temporary file."""
    path = tmp_path / checkpoint.CHECKPOINT_FILE
    checkpoint.write(path, leaves=[np.arange(3.0)], meta={"t": 1.0})

    def dies(fd):
        raise OSError("disk gone")

    monkeypatch.setattr(os, "fsync", dies)
    with pytest.raises(OSError, match="disk gone"):
        checkpoint.write(path, leaves=[np.arange(5.0)], meta={"t": 2.0})
    meta, leaves = checkpoint.read(path)
    assert meta["t"] == 1.0 and np.array_equal(leaves[0], np.arange(3.0))
    assert sorted(p.name for p in tmp_path.iterdir()) == [checkpoint.CHECKPOINT_FILE]


# --------------------------------------------------------------------------------------------
# the real simulator, killed outright

RINGING = """\
title = "empty hose, killed and resumed"
[tube]
length = 0.5
[fluid]
density = 0.0
[initial]
perturbation = 0.002
[discretisation]
elements = 6
[integrator]
time_step = 0.005
[run]
duration = 0.6
[output]
every = 0.02
chunk = 5
"""

# the CLI, each chunk's append followed by a pause so that the test can kill the process
# after a chunk was written to results.nc and before its checkpoint replaced the last one
CHILD = """\
import sys, time
from flexitube.io import netcdf
append = netcdf.ResultsWriter.append
def slow(self, chunk):
    append(self, chunk)
    time.sleep(float(sys.argv[1]))
netcdf.ResultsWriter.append = slow
from flexitube.cli import run
sys.exit(run(sys.argv[2:]))
"""


def _frames_on_disk(path: Path) -> int:
    import netCDF4

    try:
        with netCDF4.Dataset(path) as ds:
            return len(ds.dimensions["time"])
    except (OSError, KeyError):
        return 0


def test_a_killed_run_resumes_to_the_uninterrupted_results_bit_for_bit(tmp_path):
    """SIGKILL after the third chunk reached results.nc (15 frames) and before its checkpoint
    was written (the child pauses 3 s there): the resumed run drops those frames, continues
    from the checkpoint of the second chunk (t = 0.18 s) and its file equals an
    uninterrupted run's in every saved frame and field, exactly: the continuation gets the
    loop state bit for bit (including the chord Newton's factorised matrix and the
    predictor's history) and runs the same compiled loop, so not even round-off differs.
    (Restarting from the saved frame's state alone, with fresh solver data, differs by
    6e-11 m in this case: at the Newton tolerance, not at round-off.)"""
    case = tmp_path / "ringing.toml"
    case.write_text(RINGING)
    env = {**os.environ, "FLEXITUBE_CACHE_DIR": str(tmp_path / "jax-cache"),
           "PYTHONPATH": os.pathsep.join(sys.path)}

    def cli(*args, pause=0.0, **kw):
        return subprocess.Popen([sys.executable, "-c", CHILD, str(pause), "run", str(case),
                                 *args, "--quiet"], env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True, **kw)

    ref = cli("--out", str(tmp_path / "ref"))  # compiles, filling the shared cache
    assert ref.wait(timeout=600) == 0, ref.stdout.read()
    cut = tmp_path / "cut"
    child = cli("--out", str(cut), pause=3.0)
    deadline = time.monotonic() + 600
    while _frames_on_disk(cut / "results.nc") < 15:
        assert child.poll() is None, child.stdout.read()
        assert time.monotonic() < deadline
        time.sleep(0.05)
    child.send_signal(signal.SIGKILL)
    child.wait(timeout=60)
    killed = load(cut)
    assert killed.attrs["status"] == "interrupted" and "SIGKILL" in killed.attrs["error"]
    meta, _ = checkpoint.read(cut / checkpoint.CHECKPOINT_FILE)
    # the chunk on disk past the checkpoint is dropped (15 and 10 unless the machine stalled
    # the test for the child's whole pause)
    assert meta["frames"] < killed.sizes["time"] and meta["frames"] % 5 == 0

    resumed = cli("--resume", str(cut))
    assert resumed.wait(timeout=600) == 0, resumed.stdout.read()
    a, b = load(tmp_path / "ref"), load(cut)
    assert b.attrs["status"] == "completed"
    assert b.attrs["resumed_from_time_s"] == float(a["time"][meta["frames"] - 1])
    assert b.sizes["time"] == a.sizes["time"] == 31
    for name, var in a.data_vars.items():
        if "time" in var.dims:
            np.testing.assert_array_equal(b[name].values, var.values, err_msg=name)
    np.testing.assert_array_equal(b["time"].values, a["time"].values)
    assert not (cut / checkpoint.CHECKPOINT_FILE).exists()
