"""``flexitube sweep``: --vary specs, the design of the cases, the Dask runs, sweep.nc,
failures, resuming, an external scheduler, the sweep plot.

The cluster tests share one sweep (``--what critical`` of a 4-element pinned pipe, a few
seconds a case once compiled) and a persistent compilation cache, so that each new set
of worker processes loads the compiled code instead of compiling it again.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from flexitube.case import Case
from flexitube.cli import run
from flexitube.errors import ParameterError
from flexitube.sweep import dataset as sweepdata
from flexitube.sweep.execute import prepare, run_one, run_sweep
from flexitube.sweep.progress import SweepProgress
from flexitube.sweep.spec import design, parse_varies, parse_vary

ROOT = Path(__file__).resolve().parents[1]

BASE = (ROOT / "examples" / "pinned_pipe_divergence.toml").read_text().replace(
    "elements = 30", "elements = 4")

#: the shared sweep: 2 × 2 cases; critical.high = 0 = critical.low fails at once
VARY = ["tube.youngs_modulus=[1e6, 2e6]", "critical.high=[3.0, 0.0]"]


@pytest.fixture(scope="module")
def base_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("sweep_case") / "pipe.toml"
    p.write_text(BASE)
    return p


@pytest.fixture(scope="module", autouse=True)
def _shared_compilation_cache(tmp_path_factory):
    old = os.environ.get("FLEXITUBE_CACHE_DIR")
    os.environ["FLEXITUBE_CACHE_DIR"] = str(tmp_path_factory.mktemp("jax_cache"))
    yield
    if old is None:
        os.environ.pop("FLEXITUBE_CACHE_DIR", None)
    else:
        os.environ["FLEXITUBE_CACHE_DIR"] = old


def _one_line_error(capsys, *parts):
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("flexitube: error: "), err
    for part in parts:
        assert part in err, err
    return err


# ---------------------------------------------------------------------------------------------
# specs and the design


def test_ranges_lists_and_distributions_parse():
    v = parse_vary("fluid.speed=2:8:25")
    assert v.key == "fluid.speed" and len(v.values) == 25
    assert v.values[0] == 2.0 and v.values[-1] == 8.0 and v.values[1] == pytest.approx(2.25)
    assert parse_vary("discretisation.elements=4:8:5").values == (4, 5, 6, 7, 8)
    assert all(isinstance(x, float) for x in parse_vary("fluid.speed=4:8:3").values) is False
    assert parse_vary("fluid.speed=4.0:8:3").values == (4.0, 6.0, 8.0)
    assert parse_vary("fluid.speed=[2, 4, 8]").values == (2, 4, 8)
    assert parse_vary('boundary.end=["free", "pinned"]').values == ("free", "pinned")
    assert parse_vary("loads.gravity[2]=[-9.81, 0]").key == "loads.gravity[2]"
    n = parse_vary("tube.youngs_modulus=normal(5e6, 2e5)")
    assert n.sampled and n.distribution == ("normal", (5e6, 2e5))
    assert parse_vary("fluid.speed = uniform(2, 8)").distribution == ("uniform", (2.0, 8.0))
    assert parse_vary("tube.length=lognormal(1, 0.1)").ppf(np.array([0.5]))[0] == (
        pytest.approx(1.0))


@pytest.mark.parametrize("text", [
    "fluid.speed", "fluid.speed=", "=2:8:3", "fluid.speed=2:8", "fluid.speed=2:8:0",
    "fluid.speed=2:8:1", "fluid.speed=a:b:3", "fluid.speed=[]", "fluid.speed=[1, [2]]",
    "fluid.speed=[1, 1]", "fluid.speed=[1, 'a']", "fluid.speed=gamma(1, 2)",
    "fluid.speed=normal(1, 0)", "fluid.speed=uniform(3, 2)", "fluid.speed=lognormal(-1, 1)",
    "fluid.speed=normal(1)", "flu id=1:2:3", "fluid.speed=[1, nan]",
])
def test_bad_specs_are_one_line_errors_naming_vary(text):
    with pytest.raises(ParameterError) as info:
        parse_vary(text)
    msg = str(info.value)
    assert msg.startswith("--vary: ") and "\n" not in msg and "LOW:HIGH:N" in msg


def test_latin_hypercube_has_one_sample_in_each_stratum():
    varies = parse_varies(["tube.youngs_modulus=normal(5e6, 2e5)", "fluid.speed=uniform(2, 8)",
                           "tube.length=lognormal(1, 0.2)"])
    n = 40
    d = design(varies, samples=n, seed=7)
    assert d.samples.shape == (n, 3) and d.dims == ("sample",) and d.size == n
    cdfs = [stats.norm(5e6, 2e5).cdf, stats.uniform(2, 6).cdf, stats.lognorm(s=0.2).cdf]
    for j, cdf in enumerate(cdfs):
        strata = np.floor(cdf(d.samples[:, j]) * n).astype(int)
        assert sorted(strata) == list(range(n))  # each of the n strata exactly once
    again = design(varies, samples=n, seed=7).samples
    np.testing.assert_array_equal(again, d.samples)  # the seed fixes the samples
    assert not np.allclose(design(varies, samples=n, seed=8).samples, d.samples)


def test_units_are_written_as_in_the_results_files():
    from flexitube.sweep.dataset import udunits

    assert [udunits(u) for u in ("kg/m^3", "N s/m^2", "1/s", "m^2", "m/s^2", "N m^2", "Pa",
                                 "1", "")] == ["kg m-3", "N s m-2", "s-1", "m2", "m s-2",
                                               "N m2", "Pa", "1", ""]
    from flexitube.viz.sweep import pretty

    assert [pretty(u) for u in ("m s-2", "kg m-3", "N s m-2", "s-1", "Pa", "N m2")] == [
        "m/s²", "kg/m³", "N s/m²", "1/s", "Pa", "N m²"]


def test_grid_times_samples_in_c_order():
    varies = parse_varies(["fluid.speed=[1, 2, 3]", "tube.youngs_modulus=normal(5e6, 1e5)",
                           "loads.external_damping=[0.1, 0.2]"])
    d = design(varies, samples=4, seed=0)
    assert d.dims == ("fluid.speed", "loads.external_damping", "sample")
    assert d.shape == (3, 2, 4) and d.size == 24
    v = d.values(1 * 8 + 1 * 4 + 2)  # speed 2, damping 0.2, sample 2
    assert v["fluid.speed"] == 2 and v["loads.external_damping"] == 0.2
    assert v["tube.youngs_modulus"] == d.samples[2, 0]
    assert d.overrides(0)[:2] == ["fluid.speed=1", "loads.external_damping=0.1"]
    with pytest.raises(ParameterError, match="^--samples: is required"):
        design(parse_varies(["fluid.speed=uniform(1, 2)"]))
    with pytest.raises(ParameterError, match="^--samples: applies only"):
        design(parse_varies(["fluid.speed=1:2:3"]), samples=3)
    with pytest.raises(ParameterError, match="^--vary: each key may be varied once"):
        parse_varies(["fluid.speed=1:2:3", "fluid.speed=[4]"])


def test_every_case_is_validated_before_work(base_file, tmp_path, capsys):
    base = Case.from_toml(base_file)
    with pytest.raises(ParameterError, match=r"^tube\.youngs_modulus: must be > 0 Pa in case 1 "
                       r"of the sweep \(tube\.youngs_modulus=-1"):
        prepare(base, parse_varies(["tube.youngs_modulus=[1e6, -1]"]), "modes")
    out = tmp_path / "never"
    assert run(["sweep", str(base_file), "--vary", "tube.youngs_modulus=[1e6, -1]",
                "--out", str(out)]) == 2
    _one_line_error(capsys, "tube.youngs_modulus: must be > 0", "case 1 of the sweep")
    assert not out.exists()
    assert run(["sweep", str(base_file), "--vary", "fluid.sped=1:2:3", "--out", str(out)]) == 2
    _one_line_error(capsys, "--vary fluid.sped: unknown case key; did you mean 'speed'?")
    assert run(["sweep", str(base_file), "--vary", "fluid.speed=1:2", "--out", str(out)]) == 2
    _one_line_error(capsys, "--vary: must be KEY=SPEC")
    assert run(["sweep", str(base_file), "--vary", "fluid.speed=[1, 2]", "--what", "critical",
                "--out", str(out)]) == 2
    _one_line_error(capsys, "--param: is varied by --vary")
    assert run(["sweep", str(base_file), "--vary", "fluid.speed=[1, 2]", "--what", "nothing",
                "--out", str(out)]) == 2
    _one_line_error(capsys, "--what: must be one of run, modes, critical")
    assert not out.exists()


def test_set_changes_every_case_and_the_definition(base_file):
    base = Case.from_toml(base_file)
    varies = parse_varies(["fluid.speed=[1, 2]"])
    plain = prepare(base, varies, "modes")
    finer = prepare(base.with_overrides(["discretisation.elements=6"]), varies, "modes")
    assert finer.definition["set"] == ["discretisation.elements=6"]
    assert finer.digest != plain.digest
    with pytest.raises(ParameterError, match="^discretisation.elements: must be"):
        prepare(base.with_overrides(["discretisation.elements=0"]), varies, "modes")


def test_run_one_summarises_a_run_and_records_failures(base_file, tmp_path, monkeypatch):
    import _fake_results as fake
    from flexitube.case import runner

    monkeypatch.setenv("FLEXITUBE_CACHE_DIR", "")  # in this process: JAX's config untouched
    monkeypatch.setattr(runner, "default_engine",
                        lambda case: fake.FakeEngine(t_end=case.run.duration))
    task = {"index": 0, "text": BASE, "path": str(base_file), "allow_code_outside": False,
            "overrides": ["fluid.speed=5.0"], "values": {"fluid.speed": 5.0}, "what": "run",
            "param": None, "directory": str(tmp_path / "cases" / "0"), "digest": "d"}
    s = run_one(task)
    assert s["status"] == "completed" and s["kind"] == "fluttering"
    assert Case.from_toml(base_file).with_overrides(["fluid.speed=5.0"]).to_toml() in (
        tmp_path / "cases" / "0" / "resolved.toml").read_text()
    assert s["frequency"] == pytest.approx(2.5, rel=0.02) and s["amplitude"] > 0
    assert json.loads((tmp_path / "cases" / "0" / "summary.json").read_text()) == s
    assert (tmp_path / "cases" / "0" / "results.nc").is_file()
    monkeypatch.setattr(runner, "default_engine", lambda case: fake.FakeEngine(
        t_end=case.run.duration, fail_after=2, failure="Newton did not converge at t = 0.4 s"))
    s = run_one(task | {"directory": str(tmp_path / "cases" / "1")})
    assert s["status"] == "failed" and s["reason"] == "Newton did not converge at t = 0.4 s"

    def broken(case):
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(runner, "default_engine", broken)
    s = run_one(task | {"directory": str(tmp_path / "cases" / "2")})
    assert s["status"] == "failed" and s["kind"] == "failed"
    assert s["reason"] == "RuntimeError: boom\\nsecond line"


def test_plain_progress_lines_with_eta():
    from rich.console import Console

    console = Console(file=__import__("io").StringIO(), width=200)
    now = [0.0]
    p = SweepProgress("sweep", console=console, live=False, clock=lambda: now[0],
                      header="flexitube sweep x: 10 cases")
    p.start(10, 3)
    for i in range(10):
        now[0] += 2.0
        p.advance({"status": "failed" if i == 0 else "completed"})
    p.close()
    lines = console.file.getvalue().splitlines()
    assert lines[0] == "flexitube sweep x: 10 cases"
    assert lines[1] == "  3 cases finished earlier are kept; 10 to run"
    assert lines[2] == "  1 / 10 cases (10 %), 1 failed, 2.0 s elapsed, about 18.0 s left"
    assert lines[-1] == "  10 / 10 cases (100 %), 1 failed, 20.0 s elapsed"
    assert len(lines) == 12
    live = Console(file=__import__("io").StringIO(), width=200, force_terminal=True)
    p = SweepProgress("sweep x", console=live)
    assert p.live
    p.start(3, 0)
    for _ in range(3):
        p.advance({"status": "completed"})
    p.close()
    assert "3/3" in live.file.getvalue() and "ETA" in live.file.getvalue()


# ---------------------------------------------------------------------------------------------
# on a cluster


def _cli_sweep(base_file, out, *extra):
    return run(["sweep", str(base_file), *sum((["--vary", v] for v in VARY), []),
                "--what", "critical", "--out", str(out), "-q", *extra])


@pytest.fixture(scope="module")
def local_sweep(base_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweeps") / "local"
    start = time.perf_counter()
    assert _cli_sweep(base_file, out, "--workers", "2") == 0
    return out, time.perf_counter() - start


def _same(a, b):
    """Two sweep datasets equal but for the wall times and the definition's paths."""
    assert a.sizes == b.sizes
    for name in a.variables:
        if name == "wall_time":
            continue
        x, y = a[name].values, b[name].values
        if x.dtype.kind == "f":
            np.testing.assert_allclose(x, y, rtol=1e-9, equal_nan=True)
        else:
            np.testing.assert_array_equal(x, y)


def test_sweep_on_a_local_cluster_equals_each_case_alone(local_sweep, base_file):
    from flexitube.case.build import critical_value

    out, _ = local_sweep
    ds = sweepdata.load_sweep(out)
    assert ds.attrs["sweep_what"] == "critical" and ds.attrs["critical_param"] == "fluid.speed"
    assert ds["critical_value"].attrs["units"] == "m s-1"
    assert ds["tube.youngs_modulus"].attrs["units"] == "Pa"
    assert list(ds.dims) == ["tube.youngs_modulus", "critical.high"]
    base = Case.from_toml(base_file)
    for E in (1e6, 2e6):
        alone = critical_value(base.with_overrides([f"tube.youngs_modulus={E}"]), "fluid.speed")
        row = ds.sel({"tube.youngs_modulus": E, "critical.high": 3.0})
        assert str(row["status"].values) == "completed"
        assert str(row["kind"].values) == alone.kind
        np.testing.assert_allclose(float(row["critical_value"]), alone.value, rtol=1e-9)
        np.testing.assert_allclose(float(row["frequency"]), alone.frequency_hz, rtol=1e-9,
                                   atol=1e-12)
        case_dir = out / "cases" / str(int(row["case"]))
        assert json.loads((case_dir / "critical.json").read_text())["value"] == pytest.approx(
            alone.value, rel=1e-9)


TINY = """\
title = "tiny hose"
[fluid]
speed = 2.0
[initial]
perturbation = 0.001
[discretisation]
elements = 4
[run]
duration = 0.02
[output]
every = 0.002
"""


@pytest.mark.slow
def test_a_run_sweep_equals_each_run_alone(tmp_path):
    # 2 x 2 cases of one structure on one worker: one vmapped ensemble of 4 members
    from flexitube.case.runner import run_case
    from flexitube.io.netcdf import load
    from flexitube.viz.plots import energy_balance, energy_scale

    case_file = tmp_path / "tiny.toml"
    case_file.write_text(TINY)
    out = tmp_path / "runs"
    assert run(["sweep", str(case_file), "--vary", "fluid.speed=[1.0, 3.0]", "--vary",
                "tube.youngs_modulus=[5e6, 8e6]", "--out", str(out), "--workers", "1",
                "-q"]) == 0
    ds = sweepdata.load_sweep(out)
    assert list(ds["status"].values.ravel()) == ["completed"] * 4
    for speed in (1.0, 3.0):
        for E in (5e6, 8e6):
            case = Case.from_string(TINY).with_overrides([f"fluid.speed={speed}",
                                                          f"tube.youngs_modulus={E}"])
            alone = run_case(case, tmp_path / f"alone-{speed}-{E:g}")
            row = ds.sel({"fluid.speed": speed, "tube.youngs_modulus": E})
            case_dir = out / "cases" / str(int(row["case"]))
            summary = json.loads((case_dir / "summary.json").read_text())
            assert summary["ensemble_size"] == 4
            assert str(row["kind"].values) == alone.summary.kind
            # the members' Newton iterations share their Jacobian refreshes, so their
            # iterates differ from a run of their own at the Newton tolerance (the case's
            # integrator.tolerance 1e-10 on the update relative to the element length, 0.25 m
            # here): positions agree to a few 1e-11 m at worst (measured 1e-14 to 5e-12 m),
            # and so do the amplitudes and deflections (made of positions): 1e-9 m
            np.testing.assert_allclose(float(row["amplitude"]), alone.summary.amplitude,
                                       rtol=0, atol=1e-9)
            np.testing.assert_allclose(float(row["deflection"]), alone.summary.deflection,
                                       rtol=0, atol=1e-9)
            with load(case_dir / "results.nc") as member, load(alone.results) as own:
                assert member.attrs["ensemble_member"] == 1
                assert member.attrs["ensemble_size"] == 4
                assert member.attrs["summary_kind"] == own.attrs["summary_kind"]
                assert member.attrs["case_sha256"] == own.attrs["case_sha256"]
                assert set(member.data_vars) == set(own.data_vars)
                assert member.sizes == own.sizes
                np.testing.assert_allclose(member["position"].values, own["position"].values,
                                           rtol=0, atol=1e-9)
                np.testing.assert_allclose(member["time"].values, own["time"].values,
                                           rtol=0, atol=0)
                # energies to ~1e-12 of their scale: the budget error (a small difference
                # of them) to that scale
                b = energy_balance(own)
                scale = energy_scale(own)
                expected = float(np.max(np.abs(b - b[0]))) / scale
            np.testing.assert_allclose(float(row["energy_budget_error"]), expected, rtol=0,
                                       atol=1e-10)
    assert ds["amplitude"].attrs["units"] == "m" and ds["wall_time"].attrs["units"] == "s"


def test_a_batch_whose_ensemble_fails_runs_each_case_alone(base_file, tmp_path, monkeypatch):
    import _fake_results as fake
    from flexitube.case import build, runner
    from flexitube.sweep.execute import run_batch

    monkeypatch.setenv("FLEXITUBE_CACHE_DIR", "")  # in this process: JAX's config untouched
    monkeypatch.setattr(runner, "default_engine",
                        lambda case: fake.FakeEngine(t_end=case.run.duration))

    def refused(cases):
        raise ParameterError("systems", "must all have one structure")

    monkeypatch.setattr(build, "ensemble_engines", refused)
    tasks = [{"index": i, "text": BASE, "path": str(base_file), "allow_code_outside": False,
              "overrides": [f"fluid.speed={u}"], "values": {"fluid.speed": u}, "what": "run",
              "param": None, "directory": str(tmp_path / "cases" / str(i)), "digest": "d"}
             for i, u in enumerate((4.0, 5.0))]
    out = run_batch(tasks)
    assert [s["index"] for s in out] == [0, 1]
    assert all(s["status"] == "completed" and s["ensemble_size"] == 1 for s in out)
    assert all((tmp_path / "cases" / str(i) / "results.nc").is_file() for i in (0, 1))


def test_run_cases_are_batched_by_structure(tmp_path):
    # two grids: two groups of 4, on 1 or 2 workers each one ensemble, on 4 workers split
    # in two; --batch 1 (and critical) runs every case alone
    from flexitube.sweep.execute import batches

    base = Case.from_string(TINY)
    s = prepare(base, parse_varies(["discretisation.elements=[4, 5]",
                                    "fluid.speed=[1.0, 2.0, 3.0, 4.0]"]))
    assert sorted(batches(s, list(range(8)), 1, None)) == [[0, 1, 2, 3], [4, 5, 6, 7]]
    assert sorted(batches(s, list(range(8)), 2, None)) == [[0, 1, 2, 3], [4, 5, 6, 7]]
    assert sorted(batches(s, list(range(8)), 4, None)) == [[0, 1], [2, 3], [4, 5], [6, 7]]
    assert sorted(batches(s, [0, 2, 3, 5], 1, None)) == [[0, 2, 3], [5]]
    assert sorted(batches(s, list(range(8)), 1, 3)) == [[0, 1], [2, 3], [4, 5], [6, 7]]
    assert batches(s, list(range(8)), 1, 1) == [[i] for i in range(8)]
    # a duration or save interval of their own, or the well-posedness watch: alone
    s = prepare(base, parse_varies(["run.duration=[0.02, 0.03]", "fluid.speed=[1.0, 2.0]"]))
    assert sorted(batches(s, list(range(4)), 1, None)) == [[0, 1], [2, 3]]
    watched = base.with_overrides(["cross_section.law=exponential",
                                   "cross_section.a_curvature=-0.0015"])
    s = prepare(watched, parse_varies(["fluid.speed=[1.0, 2.0]"]))
    assert batches(s, [0, 1], 1, None) == [[0], [1]]
    with pytest.raises(ParameterError, match="--batch"):
        run_sweep(prepare(base, parse_varies(["fluid.speed=[1.0, 2.0]"]), "modes"),
                  tmp_path / "x", batch=2)


def test_a_failing_case_is_recorded_and_does_not_stop_the_sweep(local_sweep):
    out, _ = local_sweep
    ds = sweepdata.load_sweep(out)
    bad = ds.sel({"critical.high": 0.0})
    assert list(bad["status"].values) == ["failed", "failed"]
    assert all(r == "--high: must differ from the lower end (0), got 0.0"
               for r in bad["reason"].values)
    assert np.isnan(bad["critical_value"].values).all()
    assert ds.attrs["cases_completed"] == 2 and ds.attrs["cases_failed"] == 2
    assert ds.attrs["cases_pending"] == 0


def test_resume_skips_finished_cases_and_refuses_another_definition(local_sweep, base_file,
                                                                    tmp_path, capsys):
    import shutil

    src, _ = local_sweep
    out = tmp_path / "resumed"
    shutil.copytree(src, out)
    before = sweepdata.load_sweep(out)
    base = Case.from_toml(base_file)
    sweep = prepare(base, parse_varies(VARY), "critical")
    lock = out / "sweep.lock"
    lock.write_text(json.dumps({"pid": os.getppid(), "host": socket.gethostname()}))
    with pytest.raises(ParameterError, match="^--out: another sweep is running in this "
                       f"directory \\(process {os.getppid()} "):
        run_sweep(sweep, out)
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    lock.write_text(json.dumps({"pid": int(gone.stdout), "host": socket.gethostname()}))
    result = run_sweep(sweep, out)  # a lock left by a process that ended is taken over
    assert (result.ran, result.skipped) == (0, 4) and not lock.exists()
    (out / "cases" / "3" / "summary.json").unlink()  # a case that had not finished
    result = run_sweep(sweep, out, workers=1)
    assert (result.ran, result.skipped, result.failed) == (1, 3, 2)
    _same(sweepdata.load_sweep(out), before)
    capsys.readouterr()
    assert run(["sweep", str(base_file), "--vary", "critical.high=[0.0]", "--what",
                "critical", "--out", str(out)]) == 2
    _one_line_error(capsys, "--out: holds a sweep of another definition", "--restart")
    assert run(["sweep", str(base_file), "--vary", "critical.high=[0.0]", "--what",
                "critical", "--out", str(out), "--restart", "-q", "--workers", "1"]) == 0
    assert sorted(p.name for p in (out / "cases").iterdir()) == ["0"]
    ds = sweepdata.load_sweep(out)
    assert ds.sizes == {"critical.high": 1} and str(ds["status"].values[0]) == "failed"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_an_external_scheduler_gives_the_same_dataset(local_sweep, base_file, tmp_path):
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT / "src"), *filter(None, [os.environ.get("PYTHONPATH")])]))
    dask = [sys.executable, "-m", "dask"]
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": env}
    procs = [subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], **quiet)]
    try:
        for _ in range(2):
            procs.append(subprocess.Popen([*dask, "worker", address, "--nthreads", "1",
                                           "--nworkers", "1", "--no-dashboard"], **quiet))
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
            files = client.run(lambda: __import__("flexitube").__file__)
            assert set(files.values()) == {str(ROOT / "src" / "flexitube" / "__init__.py")}
        out = tmp_path / "remote"
        assert _cli_sweep(base_file, out, "--scheduler", address) == 0
        _same(sweepdata.load_sweep(out), sweepdata.load_sweep(local_sweep[0]))
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def test_an_unreachable_scheduler_is_a_one_line_error(base_file, tmp_path, capsys):
    address = f"tcp://127.0.0.1:{_free_port()}"
    assert run(["sweep", str(base_file), "--vary", "critical.high=[0.0]", "--what",
                "critical", "--out", str(tmp_path / "s"), "--scheduler", address,
                "-q"]) == 2
    _one_line_error(capsys, "--scheduler: cannot connect to a Dask scheduler there")


# ---------------------------------------------------------------------------------------------
# the sweep plot


def _synthetic(tmp_path, vary, what, samples=None):
    """A sweep directory whose sweep.nc is filled with made-up summaries (no cluster)."""
    from flexitube.sweep.execute import attributes

    base = Case.from_string(BASE)
    sweep = prepare(base, parse_varies(vary), what, samples=samples)
    units = {v.key: sweepdata.key_unit(base, v.key) for v in sweep.varies}
    ds = sweepdata.new_dataset(sweep.design, what, units=units, attrs=attributes(sweep))
    rng = np.random.default_rng(1)
    for i in range(sweep.size):
        x = float(sum(float(v) for v in sweep.design.values(i).values() if not isinstance(v, str)))
        kind = ("stable", "fluttering", "diverged")[i % 3]
        s = {"status": "failed" if i == 1 else "completed", "kind": kind,
             "amplitude": 1e-3 * x, "frequency": 2.0 + rng.random(), "growth_rate": x - 3,
             "critical_value": x, "energy_budget_error": 1e-9, "wall_time": 1.0,
             "bending_frequency": 1.0 / (1.0 + abs(x))}
        sweepdata.record(ds, i, s)
    out = tmp_path / what
    out.mkdir()
    sweepdata.write(ds, out)
    return out


def test_sweep_plot_of_one_key_draws_each_quantity_against_it(tmp_path, capsys):
    from flexitube.viz.sweep import sweep_figure

    out = _synthetic(tmp_path, ["fluid.speed=1:3:7"], "run")
    assert run(["plot", str(out)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out / 'sweep.png'}"
    assert (out / "sweep.png").stat().st_size > 10_000
    fig = sweep_figure(sweepdata.load_sweep(out))
    assert [ax.get_ylabel() for ax in fig.axes] == ["amplitude (m)", "frequency (Hz)"]
    assert fig.axes[-1].get_xlabel() == "fluid.speed (m/s)"
    assert "sweep (run)" in fig._suptitle.get_text()
    assert "1 failed" in fig._suptitle.get_text()
    fig = sweep_figure(sweepdata.load_sweep(out), "growth_rate")
    assert [ax.get_ylabel() for ax in fig.axes] == ["growth rate (1/s)"]
    assert run(["plot", str(out), "--what", "nothing"]) == 2
    _one_line_error(capsys, "--what: for a sweep: one of frequency, amplitude")
    sampled = _synthetic(tmp_path, ["tube.youngs_modulus=normal(5e6, 2e5)"], "modes",
                         samples=12)
    assert run(["plot", str(sampled / "sweep.nc"), "--out", str(tmp_path / "mc.png")]) == 0
    fig = sweep_figure(sweepdata.load_sweep(sampled))
    assert [ax.get_ylabel() for ax in fig.axes] == ["growth rate (1/s)",
                                                    "bending frequency (Hz)"]


def test_sweep_plot_marks_a_reference_value_with_a_ratio_axis(tmp_path, capsys):
    from flexitube.viz.sweep import sweep_figure

    out = _synthetic(tmp_path, ["fluid.speed=1:3:7"], "run")
    fig = sweep_figure(sweepdata.load_sweep(out), reference=2.0)
    top = [c for ax in fig.axes for c in ax.child_axes if c.get_xlabel() == "fluid.speed / 2"]
    assert len(top) == 1  # the secondary axis of U / U_ref
    # its scale is the key's divided by the reference: 3 m/s reads 1.5
    assert top[0]._functions[0](3.0) == 1.5
    dashed = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(dashed) == 2 and all(ln.get_xdata()[0] == 2.0 for ln in dashed)
    assert run(["plot", str(out), "--reference", "4.13", "--out",
                str(tmp_path / "r.png")]) == 0
    capsys.readouterr()
    assert run(["plot", str(out), "--reference", "-1"]) == 2
    _one_line_error(capsys, "--reference: must be a positive number")


def test_sweep_plot_of_two_keys_draws_a_map_per_quantity(tmp_path):
    from flexitube.viz.sweep import sweep_figure

    out = _synthetic(tmp_path, ["tube.youngs_modulus=1e6:3e6:5", "fluid.density=[500, 1000]"],
                     "critical")
    assert run(["plot", str(out)]) == 0
    fig = sweep_figure(sweepdata.load_sweep(out))
    maps = [ax for ax in fig.axes if ax.get_xlabel() == "tube.youngs_modulus (Pa)"]
    assert [ax.get_title() for ax in maps] == ["critical value", "frequency"]
    assert all(ax.get_ylabel() == "fluid.density (kg/m³)" for ax in maps)
    assert len(fig.axes) == 4  # two maps and their colour bars
    bars = [ax.get_ylabel() for ax in fig.axes if ax not in maps]
    assert bars == ["critical fluid.speed (m/s)", "frequency (Hz)"]


def test_a_zarr_store_holds_the_same_dataset(local_sweep, base_file, tmp_path, capsys):
    import shutil

    src, _ = local_sweep
    out = tmp_path / "zarr"
    shutil.copytree(src, out)
    # the store is not part of the definition: every case is kept, the dataset rewritten
    assert _cli_sweep(base_file, out, "--store", "zarr", "--workers", "1") == 0
    assert (out / "sweep.zarr").is_dir()
    zarr_ds = sweepdata.load_sweep(out / "sweep.zarr")
    assert zarr_ds.attrs["sweep_store"] == "zarr"
    _same(zarr_ds, sweepdata.load_sweep(src / "sweep.nc"))
    assert run(["plot", str(out / "sweep.zarr"), "--out", str(tmp_path / "z.png")]) == 0
    assert (tmp_path / "z.png").stat().st_size > 0
    capsys.readouterr()
    assert _cli_sweep(base_file, tmp_path / "bad", "--store", "hdf") == 2
    _one_line_error(capsys, "--store: must be one of netcdf, zarr", "'hdf'")
