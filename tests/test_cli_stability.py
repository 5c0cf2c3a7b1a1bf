"""CLI contract of ``flexitube stability critical|curve`` (issue 2): JSON keys, exit codes."""

import json
import os
import shutil
import subprocess
import sys

import pytest

from flexitube.cli import run


def run_json(capsys, argv):
    code = run(argv)
    out = capsys.readouterr()
    assert code == 0, out.err
    lines = [line for line in out.out.splitlines() if line.strip()]
    assert len(lines) == 1  # exactly one JSON object
    return json.loads(lines[0])


def test_critical_json(capsys):
    d = run_json(capsys, ["stability", "critical", "--bc", "clamped-free", "--beta", "0.2",
                          "--json"])
    assert {"u_cr", "omega_cr", "kind", "windows"} <= set(d)
    assert d["kind"] == "flutter"
    assert abs(d["u_cr"] - 5.5914) < 0.5e-4
    assert abs(d["omega_cr"] - 13.71) < 0.5e-2
    assert d["windows"] == []


def test_critical_windows_and_options(capsys):
    d = run_json(capsys, ["stability", "critical", "--beta", "0.295", "--u-max", "9", "--json"])
    assert len(d["windows"]) == 1
    a, b = d["windows"][0]
    assert d["u_cr"] < a < b < 9
    d = run_json(capsys, ["stability", "critical", "--bc", "pinned-pinned", "--beta", "0.5",
                          "--u-max", "4", "--json"])
    assert d["kind"] == "divergence" and d["omega_cr"] == 0.0
    assert abs(d["u_cr"] - 3.14159265) < 1e-7
    d = run_json(capsys, ["stability", "critical", "--beta", "0.2", "--gamma", "-7.9", "--alpha",
                          "1e-4", "--sigma", "0.1", "--foundation", "1", "--end-mass", "0.1",
                          "--end-spring", "0.5", "--tension", "0.3", "--pressure", "0.2",
                          "--u-max", "8", "--resolution", "30", "--json"])
    assert d["resolution"] == 30
    assert d["u_cr"] is not None
    d = run_json(capsys, ["stability", "critical", "--beta", "1", "--u-max", "3", "--json"])
    assert d["u_cr"] is None and d["kind"] is None and d["windows"] == []


def test_critical_human_readable(capsys):
    assert run(["stability", "critical", "--beta", "0.2"]) == 0
    out = capsys.readouterr().out
    assert "flutter" in out and "5.5914" in out


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["--beta", "-0.1"], "--beta"),
        (["--beta", "1.5"], "[0, 1]"),
        (["--beta", "abc"], "--beta"),
        (["--bc", "free-free"], "--bc"),
        (["--u-max", "0"], "--u-max"),
        (["--u-max", "nan"], "--u-max"),
        (["--alpha", "-1"], "--alpha"),
        (["--sigma", "x"], "--sigma"),
        (["--end-mass", "-1"], "--end-mass"),
        (["--bc", "clamped-clamped", "--end-spring", "1"], "--end-mass/--end-spring"),
        (["--resolution", "5"], "--resolution"),
        (["--resolution", "3.5"], "--resolution"),
        (["--model", "other"], "--model"),
        (["--nonsense"], "--nonsense"),
    ],
)
def test_critical_bad_input(capsys, argv, needle):
    code = run(["stability", "critical", *argv])
    err = capsys.readouterr().err
    assert code == 2
    assert needle in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_model_choice_maps_to_spectrum_factory(capsys, monkeypatch):
    # --model geometric goes through flexitube.stability.geometric.cli_spectrum_function
    # (contract in flexitube.cli.stability); a stand-in spectrum checks the plumbing only
    import numpy as np

    from flexitube.stability import geometric

    seen = {}

    def fake(opts):
        seen.update(opts)
        return lambda u: np.array([4.0 + 1j * (1.25 - u), -4.0 + 1j * (1.25 - u)])

    monkeypatch.setattr(geometric, "cli_spectrum_function", fake, raising=False)
    d = run_json(capsys, ["stability", "critical", "--model", "geometric", "--beta", "0.3",
                          "--u-max", "3", "--json"])
    assert d["model"] == "geometric" and abs(d["u_cr"] - 1.25) < 1e-10
    assert d["kind"] == "flutter" and abs(d["omega_cr"] - 4.0) < 1e-12
    assert seen["beta"] == 0.3 and seen["bc"] == "clamped-free"
    monkeypatch.delattr(geometric, "cli_spectrum_function")
    assert run(["stability", "critical", "--model", "geometric"]) == 2
    assert "--model geometric: not available yet" in capsys.readouterr().err


def test_curve_json_and_plot(capsys, tmp_path):
    png = tmp_path / "curve.png"
    d = run_json(capsys, ["stability", "curve", "--bc", "clamped-free", "--beta-min", "0",
                          "--beta-max", "0.95", "--points", "20", "--json", "--plot", str(png)])
    assert len(d["beta"]) == 20 and len(d["u_cr"]) == 20 and len(d["windows"]) == 20
    assert abs(d["u_cr"][0] - 4.4778) < 0.5e-4
    assert len(d["folds"]) >= 6
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["--beta-min", "-1"], "--beta-min"),
        (["--beta-min", "0.5", "--beta-max", "0.4"], "--beta-max"),
        (["--beta-max", "1.2"], "--beta-max"),
        (["--points", "1"], "--points"),
        (["--points", "many"], "--points"),
        (["--plot", "out.jpg"], "--plot"),
    ],
)
def test_curve_bad_input(capsys, argv, needle):
    code = run(["stability", "curve", *argv])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and "Traceback" not in err


def test_installed_script_subprocess():
    exe = shutil.which("flexitube", path=os.path.dirname(sys.executable)) or \
        shutil.which("flexitube")
    assert exe, "console script flexitube not installed"
    p = subprocess.run([exe, "stability", "critical", "--beta", "0.1", "--json"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert abs(d["u_cr"] - 4.7499) < 0.5e-4 and d["kind"] == "flutter"
    p = subprocess.run([exe, "stability", "critical", "--beta", "2"], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 2
    assert p.stderr.strip().startswith("flexitube: error: --beta")
    assert "Traceback" not in p.stderr
