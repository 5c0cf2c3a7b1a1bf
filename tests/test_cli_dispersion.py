"""CLI contract of ``flexitube stability dispersion`` and ``critical --model geometric``."""

import json

import pytest

from flexitube.cli import run


def _json(capsys, argv):
    assert run(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_dispersion_json_reproduces_band_and_threshold(capsys):
    out = _json(capsys, ["stability", "dispersion", "--beta", "0.5", "--u", "0.3", "--shear",
                         "1", "--axial", "1000", "--rotary-inertia", "0.1", "--points", "20",
                         "--json"])
    assert out["unstable_bands"][0][1] == pytest.approx(0.21756, abs=1.5e-5)
    assert out["max_growth"] == pytest.approx(0.022785, abs=1.5e-6)
    assert out["u_ill_posed"] == pytest.approx(2**0.5, rel=1e-8)  # (1 − β)^{-1/2}
    assert len(out["k"]) == 20 and len(out["omega"][0]) == 4
    assert out["well_posed"] is True


def test_dispersion_classical_closed_form(capsys):
    out = _json(capsys, ["stability", "dispersion", "--model", "classical", "--beta", "0.2",
                         "--u", "2", "--points", "3", "--json"])
    assert out["unstable_bands"] == [[0.0, pytest.approx(2 * 0.8**0.5)]]
    assert out["max_growth"] == pytest.approx(0.8 * 4 / 2)


def test_dispersion_plot(tmp_path, capsys):
    png = tmp_path / "d.png"
    assert run(["stability", "dispersion", "--points", "20", "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, option", [
    (["--beta", "1.2"], "--beta"),
    (["--beta", "x"], "--beta"),
    (["--u", "-1"], "--u"),
    (["--k-min", "0"], "--k-min"),
    (["--block", "bogus"], "--block"),
    (["--points", "1"], "--points"),
    (["--model", "other"], "--model"),
])
def test_dispersion_bad_input(capsys, argv, option):
    assert run(["stability", "dispersion", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and option in err and "Traceback" not in err


def test_critical_geometric_json(capsys):
    out = _json(capsys, ["stability", "critical", "--model", "geometric", "--beta", "0.2",
                         "--u-max", "7", "--json"])
    assert out["kind"] == "flutter"
    # a garden hose (σ_s = 3600): shear lowers the classical 5.5914 by about 0.5 %
    assert 5.50 < out["u_cr"] < 5.5914
    assert set(out) >= {"u_cr", "omega_cr", "kind", "windows"}


def test_critical_geometric_rejects_classical_only_terms(capsys):
    assert run(["stability", "critical", "--model", "geometric", "--gamma", "10"]) == 2
    assert "--gamma" in capsys.readouterr().err
