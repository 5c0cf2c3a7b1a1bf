"""The case and results commands: exit codes, one-line errors, files written, summaries.

The simulator is replaced by the synthetic engine of ``_fake_results`` (a test fixture), so
these tests check the command-line layer, not the physics.
"""

from __future__ import annotations

import numpy as np
import pytest

import _fake_results as fake
from flexitube.case import runner
from flexitube.cli import run
from flexitube.io.netcdf import ResultsWriter, load

CASE = 'title = "cli hose"\n' + fake.HOSE_CASE


@pytest.fixture
def case_file(tmp_path):
    p = tmp_path / "hose.toml"
    p.write_text(CASE)
    return p


@pytest.fixture(autouse=True)
def _no_compilation_cache(monkeypatch):
    monkeypatch.setenv("FLEXITUBE_CACHE_DIR", "")  # keep JAX's configuration untouched


@pytest.fixture
def fake_engine(monkeypatch):
    engines = []

    def make(case, **kw):
        e = fake.FakeEngine(t_end=case.run.duration, **kw)
        engines.append(e)
        return e

    monkeypatch.setattr(runner, "default_engine", make)
    return engines


def test_run_writes_results_and_summarises(case_file, tmp_path, fake_engine, capsys):
    out = tmp_path / "out"
    assert run(["run", str(case_file), "--out", str(out)]) == 0
    text = "".join(capsys.readouterr().out.split())  # undo the table's wrapping
    assert "fluttering" in text and "2.5Hz" in text and "results.nc" in text
    assert (out / "case.toml").read_text() == CASE
    ds = load(out)
    assert ds.attrs["status"] == "completed" and ds.attrs["summary_kind"] == "fluttering"
    assert ds.attrs["summary_frequency_hz"] == pytest.approx(2.5, rel=1e-2)
    assert ds.sizes["time"] == len(fake_engine[0].times)


def test_quiet_prints_only_the_summary(case_file, tmp_path, fake_engine, capsys):
    assert run(["run", str(case_file), "-o", str(tmp_path / "q"), "--quiet"]) == 0
    captured = capsys.readouterr()
    assert captured.out.strip().startswith("fluttering") and len(captured.out.splitlines()) == 1
    assert captured.err == ""


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[tube]\ninner_radius = 0.012\n",
         "flexitube: error: tube.inner_radius: must be < tube.outer_radius (0.011 m), got 0.012"),
        ("[fluid]\nsped = 3\n", "flexitube: error: fluid.sped: unknown key; did you mean 'speed'?"),
        ("[tube\n", "flexitube: error: "),
    ],
)
def test_bad_case_is_one_line_exit_2(tmp_path, fake_engine, capsys, text, message):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    for command in (["run", str(p)], ["check", str(p)]):
        assert run(command) == 2
        err = capsys.readouterr().err
        assert err.startswith(message) and err.count("\n") == 1 and "Traceback" not in err
    assert not fake_engine  # nothing was simulated


def test_missing_file_and_bad_options_exit_2(tmp_path, capsys):
    assert run(["run", str(tmp_path / "none.toml")]) == 2
    assert "CASE: file not found" in capsys.readouterr().err
    assert run(["plot", str(tmp_path), "--dpi", "abc"]) == 2
    assert "--dpi" in capsys.readouterr().err


def test_interrupted_and_failed_runs(case_file, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(runner, "default_engine",
                        lambda case: fake.FakeEngine(t_end=2.0, fail_after=2))
    assert run(["run", str(case_file), "-o", str(tmp_path / "i")]) == 130
    assert "interrupted" in capsys.readouterr().err
    ds = load(tmp_path / "i")
    assert ds.attrs["status"] == "interrupted" and ds.sizes["time"] == 20
    monkeypatch.setattr(runner, "default_engine",
                        lambda case: fake.FakeEngine(t_end=2.0, fail_after=1, failure="no"))
    assert run(["run", str(case_file), "-o", str(tmp_path / "f"), "-q"]) == 1
    assert load(tmp_path / "f").attrs["status"] == "failed"


def test_check_describes_the_case(case_file, capsys):
    assert run(["check", str(case_file)]) == 0
    out = capsys.readouterr().out
    assert "valid" in out and "β = 0.48" in out
    assert run(["check", str(case_file), "--resolved"]) == 0
    assert "[integrator]" in capsys.readouterr().out


def test_output_paths_are_checked_before_any_work(case_file, tmp_path, fake_engine, capsys):
    # a file where the results directory should be, or a directory that cannot be created:
    # one line naming --out, exit 2, and no engine was even built
    a_file = tmp_path / "a_file"
    a_file.write_text("not a directory")
    for out, needle in ((a_file, "--out: is an existing file"),
                        (a_file / "sub", "--out: cannot be written"),
                        ("", "--out: must name a directory")):
        assert run(["run", str(case_file), "-o", str(out), "-q"]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith(f"flexitube: error: {needle}") and "\n" not in err, err
    assert fake_engine == [] and a_file.read_text() == "not a directory"


def test_rerun_replaces_the_earlier_runs_outputs_only(case_file, tmp_path, fake_engine):
    out = tmp_path / "r"
    assert run(["run", str(case_file), "-o", str(out), "-q"]) == 0
    (out / "vtk").mkdir()
    (out / "vtk" / "tube_000000.vtp").write_text("old frame")
    (out / "tube.pvd").write_text("old series")
    (out / "notes.txt").write_text("the user's own file")
    assert run(["run", str(case_file), "-o", str(out), "-q"]) == 0
    # the old VTK series is gone (this run wrote none), the user's file stays
    assert not (out / "vtk").exists() and not (out / "tube.pvd").exists()
    assert (out / "notes.txt").read_text() == "the user's own file"
    assert load(out).attrs["status"] == "completed"


def test_check_compares_the_flow_with_the_classical_critical_speed(tmp_path, capsys):
    # the hose with β = M/(M + m) = 0.5 (wall density chosen so): Gregory & Païdoussis'
    # clamped–free u_cr = 9.3224 (validation.md §3); U = u / (L √(M/EI))
    import math

    M = 1000.0 * math.pi * 0.008**2
    rho = M / (math.pi * (0.011**2 - 0.008**2))
    EI = 5e6 * math.pi * (0.011**4 - 0.008**4) / 4
    U_cr = 9.3224 / math.sqrt(M / EI)
    for speed, perturbation, side, warned in ((6.0, 0.0, "above", True),
                                              (6.0, 0.001, "above", False),
                                              (3.0, 0.0, "below", False)):
        p = tmp_path / "hose.toml"
        p.write_text(f"[tube]\nwall_density = {rho!r}\n[fluid]\nspeed = {speed}\n"
                     f"[initial]\nperturbation = {perturbation}\n")
        assert run(["check", str(p)]) == 0
        cap = capsys.readouterr()
        line = next(x for x in cap.out.splitlines() if "classical model" in x)
        u_cr = float(line.split("u_cr = ")[1].split()[0])
        U = float(line.split("(U = ")[1].split()[0])
        # printed to 4 digits
        assert u_cr == pytest.approx(9.3224, abs=1e-3) and U == pytest.approx(U_cr, rel=2e-4)
        assert "flutter" in line and f"is {side} it" in line
        # above u_cr a straight, unperturbed tube stays straight: say so before running
        assert ("stays straight" in cap.err or "starts straight" in cap.err) == warned
        assert "\n" not in cap.err.strip()


def test_results_commands(case_file, tmp_path, fake_engine, capsys):
    out = tmp_path / "r s"  # a space in the path: the hints and links quote it
    assert run(["run", str(case_file), "-o", str(out), "-q"]) == 0
    for what in ("tip", "energy", "spacetime", "snapshots"):
        assert run(["plot", str(out), "--what", what]) == 0
        assert (out / f"{what}.png").stat().st_size > 1000
    assert run(["plot", str(out / "results.nc"), "-w", "tip", "-o", str(tmp_path / "t.svg")]) == 0
    assert run(["animate", str(out), "--frames", "5"]) == 0
    assert (out / "animation.gif").exists()
    capsys.readouterr()
    assert run(["view", str(out)]) == 0
    assert (out / "view.html").exists()
    link = capsys.readouterr().out.splitlines()[-1]
    assert link == "open it in a browser: " + (out / "view.html").resolve().as_uri()
    assert "r%20s/view.html" in link
    assert run(["vtk", str(out)]) == 0
    assert (out / "tube.pvd").exists()
    capsys.readouterr()
    assert run(["plot", str(out), "--what", "pressure"]) == 2
    assert capsys.readouterr().err.strip() == (
        "flexitube: error: --what: must be one of tip, energy, spacetime, snapshots, "
        "got 'pressure'")
    assert run(["animate", str(out), "-o", str(tmp_path / "a.avi")]) == 2
    assert run(["view", str(tmp_path / "nowhere")]) == 2
    # the drawing frame's options: checked before any work, one line naming the option
    assert run(["plot", str(out), "-w", "snapshots", "--frame", "comoving", "--exaggerate",
                "20", "-o", str(tmp_path / "s.png")]) == 0
    assert run(["animate", str(out), "--frames", "3", "--frame", "lab", "--exaggerate", "5",
                "-o", str(tmp_path / "x.gif")]) == 0
    capsys.readouterr()
    for command in ("plot", "animate"):
        assert run([command, str(out), "--frame", "wave"]) == 2
        assert capsys.readouterr().err.strip() == (
            "flexitube: error: --frame: must be one of auto, lab, comoving, got 'wave'")
        assert run([command, str(out), "--exaggerate", "nan"]) == 2
        assert capsys.readouterr().err.strip().startswith(
            "flexitube: error: --exaggerate: must be in (0, 1e+06]")


def test_plot_while_the_run_is_still_writing(tmp_path):
    from flexitube.io.netcdf import ResultsWriter

    w = ResultsWriter(tmp_path / "results.nc", static=fake.static(8),
                      attrs={"tube_length": 1.0})
    for chunk in fake.chunks(np.arange(0, 1, 0.05), 8, chunk=10):
        w.append(chunk)
    assert load(tmp_path).attrs["status"] == "running"
    assert run(["plot", str(tmp_path), "--what", "snapshots"]) == 0


def test_demo_writes_results_figure_animation_and_viewer(tmp_path, fake_engine, capsys):
    out = tmp_path / "demo"
    assert run(["demo", "--out", str(out), "--elements", "8", "--duration", "1.0", "-q"]) == 0
    for name in ("results.nc", "snapshots.png", "tip.png", "animation.gif", "view.html"):
        assert (out / name).stat().st_size > 0, name
    assert load(out).attrs["title"] == "Garden hose fluttering (demo)"


def _one_line_error(capsys, needle):
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"flexitube: error: {needle}") and "\n" not in err, err


# a folder no user, not even root, can create: the check must say so, not XLA or matplotlib
UNWRITABLE = "/proc/flexitube-no-such-dir"


def test_results_commands_check_their_output_before_reading(case_file, tmp_path,
                                                            fake_engine, capsys):
    out = tmp_path / "r"
    assert run(["run", str(case_file), "-o", str(out), "-q"]) == 0
    capsys.readouterr()
    a_dir = tmp_path / "a_dir"
    a_dir.mkdir()
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    for command, suffix in (("plot", ".png"), ("animate", ".gif"), ("view", ".html")):
        for target, needle in ((a_dir, "--out: "), (f"{UNWRITABLE}/x{suffix}",
                                                    "--out: cannot be written")):
            assert run([command, str(out), "-o", str(target)]) == 2, (command, target)
            _one_line_error(capsys, needle)
    assert run(["vtk", str(out), "-o", str(a_file)]) == 2
    _one_line_error(capsys, "--out: is an existing file")
    assert run(["vtk", str(out), "-o", f"{UNWRITABLE}/vtk"]) == 2
    _one_line_error(capsys, "--out: cannot be written")
    # a missing parent folder is created
    target = tmp_path / "new" / "deeper" / "tip.png"
    assert run(["plot", str(out), "-o", str(target)]) == 0 and target.stat().st_size > 0


def test_results_commands_refuse_foreign_and_empty_files(tmp_path, capsys):
    import xarray as xr

    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"temperature": ("x", np.arange(3.0))}).to_netcdf(foreign)
    empty = tmp_path / "empty"  # a run that has not saved its first frame yet
    empty.mkdir()
    ResultsWriter(empty / "results.nc", static=fake.static(4))
    garbage = tmp_path / "garbage.nc"
    garbage.write_bytes(b"\x89HDF\r\n" + b"\x00" * 100)
    nans = tmp_path / "nans"  # every saved position NaN (written by an old version, say)
    nans.mkdir()
    writer = ResultsWriter(nans / "results.nc", static=fake.static(4))
    chunk = next(fake.chunks(np.arange(0.0, 0.1, 0.02), 4, 5))
    writer.append({k: np.full_like(v, np.nan) if k == "position" else v
                   for k, v in chunk.items()})
    writer.close("completed")
    for command in ("plot", "animate", "view", "vtk"):
        for path, needle in ((foreign, "RESULTS: is a netCDF file but not flexitube results"),
                             (empty, "RESULTS: holds no saved states yet (status 'running')"),
                             (garbage, "RESULTS: not a readable netCDF file"),
                             (nans, "RESULTS: has no saved state with finite positions")):
            assert run([command, str(path), "-o", str(tmp_path / f"o-{command}")
                        + {"plot": ".png", "animate": ".gif", "view": ".html"}.get(command, "")
                        ]) == 2, (command, path)
            _one_line_error(capsys, needle)


def test_figure_and_profile_options_are_checked_before_computing(tmp_path, capsys):
    a_dir = tmp_path / "a_dir"
    a_dir.mkdir()
    for argv, needle in (
            (["stability", "curve", "--plot", str(a_dir / "x.pdf")], "--plot: must be a file "
                                                                      "name ending in .png"),
            (["stability", "curve", "--plot", f"{UNWRITABLE}/c.png"], "--plot: cannot be written"),
            (["stability", "dispersion", "--beta", "0.3", "--u", "5", "--plot", str(a_dir)],
             "--plot: must be a file name ending in .png or .pdf or .svg"),
            (["stability", "dispersion", "--beta", "0.3", "--u", "5", "--plot",
              f"{UNWRITABLE}/d.png"], "--plot: cannot be written"),
            (["waves", "a", "--plot", f"{UNWRITABLE}/w.png"], "--plot: cannot be written"),
            (["waves", "a", "--out", str(a_dir)], "--out: is an existing directory")):
        assert run(argv) == 2, argv
        _one_line_error(capsys, needle)


def test_check_names_the_code_a_case_runs_and_never_runs_it(tmp_path, capsys):
    marker = tmp_path / "EXECUTED"
    (tmp_path / "law.py").write_text(f"open({str(marker)!r}, 'w').write('x')\n"
                                     "def area(dOmega, Gamma, A0):\n    return A0\n")
    law = '[cross_section]\nlaw = "custom"\nfunction = "{}"\n'
    inside = tmp_path / "inside.toml"
    inside.write_text(law.format("law.py:area"))
    (tmp_path / "sub").mkdir()
    outside = tmp_path / "sub" / "outside.toml"
    outside.write_text(law.format("../law.py:area"))
    assert run(["check", str(inside)]) == 0
    assert "runs Python code: the cross-section law is the function 'area' of" in (
        capsys.readouterr().out)
    assert run(["check", str(outside)]) == 2
    _one_line_error(capsys, "cross_section.function: is a file outside the case's folder")
    assert run(["check", str(outside), "--allow-code-outside"]) == 0
    assert not marker.exists()


class _SelfTerminating(fake.FakeEngine):
    """Sends this process SIGTERM after two chunks, as a scheduler stopping the job would."""

    def run(self, callback):
        import os
        import signal

        for i, c in enumerate(fake.chunks(self.times, self.n_elements, self.chunk)):
            if i == 2:
                os.kill(os.getpid(), signal.SIGTERM)
            callback(c)
        return None


def test_sigterm_closes_the_results_as_interrupted(case_file, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(runner, "default_engine", lambda case: _SelfTerminating(t_end=2.0))
    assert run(["run", str(case_file), "-o", str(tmp_path / "t")]) == 143
    assert "terminated" in capsys.readouterr().err
    ds = load(tmp_path / "t")
    assert ds.attrs["status"] == "interrupted" and "SIGTERM" in ds.attrs["error"]
    assert ds.sizes["time"] == 20  # the two chunks written before the signal


def test_a_run_whose_results_cannot_fit_on_the_disk_is_refused(case_file, tmp_path,
                                                               fake_engine, monkeypatch, capsys):
    import collections
    import shutil

    from flexitube.case import Case
    from flexitube.case.runner import results_size

    states, size = results_size(Case.from_toml(case_file))
    # the estimate is what a float64 file of these fields holds: position alone, N + 1 nodes
    c = Case.from_toml(case_file).with_value("output.fields", ["position"])
    nodes = c.discretisation.elements + 1
    assert results_size(c) == (states, states * nodes * 3 * 8)
    usage = collections.namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda path: usage(size, 0, size // 2))
    assert run(["run", str(case_file), "-o", str(tmp_path / "full"), "-q"]) == 2
    _one_line_error(capsys, "output.every: the results would take up to")
    assert fake_engine == [] and not (tmp_path / "full" / "results.nc").exists()
    monkeypatch.setattr(shutil, "disk_usage", lambda path: usage(size, 0, 2 * size))
    assert run(["run", str(case_file), "-o", str(tmp_path / "fits"), "-q"]) == 0


def test_a_run_too_large_for_the_memory_is_refused_before_any_work(tmp_path, monkeypatch,
                                                                   capsys):
    from flexitube.case.runner import MEMORY_BASE, MEMORY_PER_ELEMENT

    built = []
    monkeypatch.setattr(runner, "default_engine", lambda case: built.append(case))
    monkeypatch.setattr(runner, "available_memory", lambda: 4e9)
    big = tmp_path / "big.toml"
    big.write_text(CASE + "[discretisation]\nelements = 100000\n")
    assert MEMORY_BASE + MEMORY_PER_ELEMENT * 100000 > 4e9
    assert run(["run", str(big), "-o", str(tmp_path / "big"), "-q"]) == 2
    _one_line_error(capsys, "discretisation.elements: a run of 100000 elements needs about")
    assert built == []


def test_a_run_into_a_log_file_reports_its_progress_in_lines(case_file, tmp_path,
                                                             fake_engine, capsys):
    # pytest's captured stderr is not a terminal, like nohup or CI: a live bar would print
    # nothing until the end, so the run writes a line per tenth of the simulated time
    assert run(["run", str(case_file), "-o", str(tmp_path / "log")]) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if " %)" in ln]
    assert lines[-1].strip().startswith("t = 2 / 2 s (100 %)"), lines
    percents = [int(ln.split("(")[1].split(" %")[0]) for ln in lines]
    # 101 saved states in chunks of 10: every tenth is met by a chunk
    assert percents == sorted(percents) and len(percents) >= 9, lines
    assert all("elapsed" in ln for ln in lines)


def test_the_python_simulate_reports_progress_by_default(case_file, tmp_path, fake_engine,
                                                         capsys):
    import flexitube

    ds = flexitube.simulate(case_file, out=tmp_path / "py")
    err = capsys.readouterr().err
    assert "setting up" in err and "(100 %)" in err and "completed" in err, err
    assert ds.attrs["status"] == "completed"
    flexitube.simulate(case_file, out=tmp_path / "py2", progress=False)
    assert capsys.readouterr().err == ""


def test_the_demo_says_what_it_draws(tmp_path, fake_engine, capsys):
    assert run(["demo", "--out", str(tmp_path / "d"), "--elements", "8",
                "--duration", "1.0"]) == 0
    captured = capsys.readouterr()
    for what in ("snapshots figure", "tip-motion figure", "animation", "HTML viewer"):
        assert f"drawing the {what} …" in captured.err, captured.err
    assert "animation.gif (" in captured.out  # with the time it took


def test_set_overrides_a_run_and_is_recorded(case_file, tmp_path, fake_engine, capsys):
    out = tmp_path / "set"
    assert run(["run", str(case_file), "-o", str(out), "-q", "--set", "run.duration=1.5",
                "-s", "fluid.speed=7"]) == 0
    assert fake_engine[0].t_end == 1.5  # the engine was built from the overridden case
    resolved = (out / "resolved.toml").read_text()
    assert "#   --set run.duration=1.5\n#   --set fluid.speed=7\n" in resolved
    from flexitube.case import Case

    again = Case.from_string(resolved)  # the comments keep it a valid case
    assert (again.run.duration, again.fluid.speed) == (1.5, 7.0)
    assert (out / "case.toml").read_text() == CASE  # the file as written
    ds = load(out)
    assert ds.attrs["case_overrides"] == "run.duration=1.5\nfluid.speed=7"
    capsys.readouterr()
    assert run(["check", str(case_file), "--set", "fluid.speed=7"]) == 0
    assert "with fluid.speed=7: valid." in capsys.readouterr().out
    for argv, needle in ((["run", str(case_file), "--set", "fluid.sped=3"],
                          "fluid.sped: unknown case key; did you mean 'speed'?"),
                         (["modes", str(case_file), "--set", "speed"], "--set: must be"),
                         (["critical", str(case_file), "--set", "tube.length=-1"],
                          "tube.length: ")):
        assert run(argv) == 2, argv
        _one_line_error(capsys, needle)
