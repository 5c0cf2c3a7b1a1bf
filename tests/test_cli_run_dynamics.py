"""``flexitube run`` end to end with the real simulator (small grid): the case file's
placement, the results file in the laboratory frame, and the run summary's frequency against
the first bending frequency of a cantilever, f₁ = λ₁² √(EI/m) / (2π L²) (validation.md §1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("flexitube.dynamics")

from flexitube.cli import run  # noqa: E402
from flexitube.io import load  # noqa: E402

CASE = """\
title = "empty hose ringing"
[tube]
length = 0.5
[fluid]
density = 0.0
[initial]
direction = [0.0, 0.0, -1.0]   # hanging down (no gravity: only the placement matters)
normal = [1.0, 0.0, 0.0]
perturbation = 0.002
[discretisation]
elements = 10
[integrator]
time_step = 0.01
[run]
duration = 6.0
[output]
every = 0.02
chunk = 50
"""


def test_run_rings_at_the_first_bending_frequency(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("FLEXITUBE_CACHE_DIR", "")
    case = tmp_path / "ring.toml"
    case.write_text(CASE)
    assert run(["run", str(case), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    ds = load(tmp_path / "out")
    assert ds.attrs["status"] == "completed" and ds.sizes["time"] == 301
    ref = ds["reference_position"].values
    np.testing.assert_allclose(ref[:, 2], -ds["s_node"].values, atol=1e-12)  # along −z
    tip = ds["position"].values[:, -1]
    assert tip[0, 0] == pytest.approx(0.002, rel=1e-9)  # the perturbation along +x (normal)
    ro, ri, E = 0.011, 0.008, 5e6
    EI = E * math.pi * (ro**4 - ri**4) / 4
    m = 1200 * math.pi * (ro**2 - ri**2)
    f1 = 1.87510407**2 * math.sqrt(EI / m) / (2 * math.pi * 0.5**2)
    assert ds.attrs["summary_kind"] == "oscillating"
    assert ds.attrs["summary_frequency_hz"] == pytest.approx(f1, rel=0.02)
    assert capsys.readouterr().out.startswith("oscillating at")


def test_run_whose_newton_solves_fail_is_a_failure(tmp_path, monkeypatch, capsys):
    """The ringing hose with one Newton iteration per step: no step from the perturbed
    state converges, so the run fails at once — status "failed", the reason in one line,
    exit 1, and only the frame computed before the failed step kept (no state that is not
    a solution of the scheme is written)."""
    monkeypatch.setenv("FLEXITUBE_CACHE_DIR", "")
    case = tmp_path / "one_iteration.toml"
    case.write_text(CASE.replace("time_step = 0.01", "time_step = 0.01\nmax_iterations = 1"))
    assert run(["run", str(case), "--out", str(tmp_path / "out"), "--quiet"]) == 1
    line = capsys.readouterr().out.strip()
    assert line.startswith("failed: Newton did not converge") and "\n" not in line
    ds = load(tmp_path / "out")
    assert ds.attrs["status"] == "failed" and "Newton did not converge" in ds.attrs["error"]
    assert ds.sizes["time"] == 1 and np.isfinite(ds["position"].values).all()


LOADED = """\
[tube]
length = 0.5
[fluid]
density = 0.0
[[loads.point]]
force = [0.0, 0.0, 0.0]   # a dead tip force along the axis, varied by `critical`
[discretisation]
elements = 8
[critical]
param = "loads.point[0].force[0]"
low = 0.0
high = -1.0
tolerance = 1e-5
"""


def test_modes_and_critical_tip_load(tmp_path, monkeypatch, capsys):
    """Beam frequency λ₁²√(EI/m)/(2πL²) and Euler's load π²EI/(4L²) of the cantilever
    (validation.md §1, §5), through ``flexitube modes/critical --json``."""
    import json

    monkeypatch.setenv("FLEXITUBE_CACHE_DIR", "")
    case = tmp_path / "loaded.toml"
    case.write_text(LOADED)
    ro, ri, E = 0.011, 0.008, 5e6
    EI = E * math.pi * (ro**4 - ri**4) / 4
    m = 1200 * math.pi * (ro**2 - ri**2)
    assert run(["modes", str(case), "--json", "--count", "2"]) == 0
    modes = json.loads(capsys.readouterr().out)
    f1 = 1.87510407**2 * math.sqrt(EI / m) / (2 * math.pi * 0.5**2)
    assert modes["stable"] and modes["modes"][0]["frequency_hz"] == pytest.approx(f1, rel=0.02)
    # the table marks which modes the verdict judges: the first (least stable) is inside the
    # band; asking for every mode reaches the grid-scale ones above it, and the table says so
    assert modes["modes"][0]["resolved"]
    assert run(["modes", str(case), "--count", "1000"]) == 0
    table = capsys.readouterr().out
    assert "judged" in table and "judged = no: above the band" in table
    assert run(["critical", str(case), "--json"]) == 0
    crit = json.loads(capsys.readouterr().out)
    assert crit["kind"] == "divergence" and crit["unit"] == "N"
    assert crit["value"] == pytest.approx(-math.pi**2 * EI / (4 * 0.5**2), rel=0.02)


def test_critical_warns_when_its_mode_is_not_resolved(tmp_path, monkeypatch, capsys):
    """The flagship hose on 6 elements: its flutter mode (≈ 1.2 Hz) lies above the 1.1 Hz
    this grid resolves at 8 elements per wavelength, and its critical speed is 12 % below
    the converged one (docs/theory/discretisation.md §9) — `critical` must say so; on 20
    elements it is resolved and no warning is given."""
    import json
    from pathlib import Path

    monkeypatch.setenv("FLEXITUBE_CACHE_DIR", "")
    text = (Path(__file__).parents[1] / "examples" / "garden_hose_flutter.toml").read_text()
    assert "elements = 40" in text
    out = {}
    for n in (6, 20):
        case = tmp_path / f"hose{n}.toml"
        case.write_text(text.replace("elements = 40", f"elements = {n}"))
        assert run(["critical", str(case), "--param", "fluid.speed", "--json"]) == 0
        out[n] = json.loads(capsys.readouterr().out)
    assert out[6]["kind"] == out[20]["kind"] == "flutter"
    assert any("fewer than 8 elements per wavelength" in w for w in out[6]["warnings"])
    assert not any("elements per wavelength" in w for w in out[20]["warnings"])
    assert out[6]["value"] < 0.95 * out[20]["value"]
