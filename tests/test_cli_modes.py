"""``flexitube modes``: rows grouped by kind, degenerate pairs once with their multiplicity,
the ``--kind`` filter, the mode-shape figure, bad options as one-line errors.

The case is ``examples/pinned_pipe_divergence.toml`` as shipped (30 elements, water at 2 m/s,
above the divergence speed): a straight isotropic tube, so its two bending planes are mirror
images — every bending eigenvalue is double (multiplicity 2, exactly: the planes' blocks
are the same matrices up to signs) while a torsion or axial eigenvalue is simple (one
twist, one stretch per eigenvalue). The linear analysis is run for real.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("flexitube.dynamics")

from flexitube.case import Case  # noqa: E402
from flexitube.case.build import MODE_KINDS, linear_modes  # noqa: E402
from flexitube.cli import run  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "pinned_pipe_divergence.toml"


@pytest.fixture(autouse=True)
def _no_cache(monkeypatch):
    monkeypatch.setenv("FLEXITUBE_CACHE_DIR", "")  # leave JAX's configuration alone


@pytest.fixture(scope="module")
def every_mode():
    return linear_modes(Case.from_toml(EXAMPLE), count=1000)


def test_degenerate_bending_pairs_are_one_row(every_mode):
    """Bending rows have multiplicity 2 (planes y and z), torsion and axial rows 1; the rows
    partition the spectrum (every eigenvalue with Im λ ≥ 0 in exactly one row); within a row
    the members agree far inside the merge tolerance and distinct rows of one kind lie far
    outside it (so the tolerance decides nothing borderline)."""
    from flexitube.case.build import _analysis_state, steady, system
    from flexitube.dynamics.linearise import linearise, modes

    rows = every_mode.modes
    assert {m["kind"] for m in rows} == set(MODE_KINDS)
    for m in rows:
        assert m["eigenvalue"][1] >= 0 and m["multiplicity"] == len(m["numbers"])
        if m["kind"] == "bending":
            assert m["multiplicity"] == 2 and m["plane"] == "y, z", m
        if m["kind"] in ("torsion", "axial"):
            assert m["multiplicity"] == 1 and m["plane"] is None, m
    numbers = sorted(n for m in rows for n in m["numbers"])
    case = Case.from_toml(EXAMPLE)
    sys = system(steady(case))
    lam = modes(linearise(sys, _analysis_state(case, sys))).lam
    assert numbers == list(range(1, len(lam) + 1))
    by_number = {n: m for m in rows for n in m["numbers"]}
    # the least stable mode, number 1: the divergence, a static bending pair that grows
    assert by_number[1]["kind"] == "bending" and by_number[1]["static"]
    assert by_number[1]["growth_rate"] > 0 and by_number[1]["multiplicity"] == 2
    lam_sorted = np.sort_complex(lam)
    for m in rows:
        value = complex(*m["eigenvalue"])
        members = lam_sorted[np.abs(lam_sorted - value) <= 1e-7 * abs(value) + 1e-10 * abs(
            lam).max()]
        assert len(members) == m["multiplicity"]
        assert np.ptp(members.real) + np.ptp(members.imag) <= 1e-11 * max(abs(value), 1.0)
    for kind in MODE_KINDS:
        values = np.array([complex(*m["eigenvalue"]) for m in rows if m["kind"] == kind])
        gaps = np.abs(values[:, None] - values[None, :]) / np.abs(values).max()
        assert gaps[~np.eye(len(values), dtype=bool)].min() > 1e-5, kind


def test_default_table_shows_each_kind_least_stable_first(every_mode, capsys):
    """The pinned example's default table (modes.count = 8 rows): the divergent bending
    pair first, then the lowest modes of every kind, grouped by kind; asked for the bending
    kind only, the lowest bending rows by |λ| (and the growing one)."""
    assert run(["modes", str(EXAMPLE), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    rows = out["modes"]
    assert len(rows) == 8 and rows[0]["kind"] == "bending" and rows[0]["growth_rate"] > 0
    kinds = [m["kind"] for m in rows]
    assert set(kinds) == set(MODE_KINDS)
    assert kinds == sorted(kinds, key=MODE_KINDS.index)  # grouped, in the documented order
    assert "unstable by divergence" in out["verdict"] and not out["stable"]
    assert run(["modes", str(EXAMPLE), "--kind", "bending", "-n", "4", "--json"]) == 0
    bending = json.loads(capsys.readouterr().out)["modes"]
    assert [m["kind"] for m in bending] == ["bending"] * 4
    lowest = sorted((m for m in every_mode.modes if m["kind"] == "bending"),
                    key=lambda m: abs(complex(*m["eigenvalue"])))
    assert {tuple(m["numbers"]) for m in bending} == {tuple(m["numbers"]) for m in lowest[:4]}
    assert run(["modes", str(EXAMPLE), "--kind", "torsion", "-n", "3"]) == 0
    table = capsys.readouterr().out
    assert "torsion" in table and "bending" not in table and "mult." in table


@pytest.mark.parametrize("argv, message", [
    (["--kind", "bend"], "flexitube: error: --kind: must be one of bending, torsion, axial, "
                         "shear, got 'bend'"),
    (["--plot", "modes.txt"], "flexitube: error: --plot: must be a file name ending in .png "
                              "or .pdf or .svg, got 'modes.txt'"),
])
def test_bad_options_are_one_line_errors(argv, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert run(["modes", str(EXAMPLE), *argv]) == 2
    err = capsys.readouterr().err
    assert err.strip() == message and "Traceback" not in err


def test_mode_shape_figure(tmp_path, capsys):
    """``--plot``: a PNG with one panel per kind listed, the shapes at the case's
    perturbation (1 mm: the largest node displacement; torsion and shear: r_out × the
    largest section rotation)."""
    from flexitube.viz.modes import mode_figure

    target = tmp_path / "figs" / "modes.png"
    assert run(["modes", str(EXAMPLE), "--plot", str(target)]) == 0
    assert f"wrote {target}" in capsys.readouterr().out.replace("\n", "")
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    result = linear_modes(Case.from_toml(EXAMPLE))
    fig = mode_figure(result, "pinned")
    titles = [ax.get_title(loc="left") for ax in fig.axes]
    assert titles == [f"{k} modes" for k in MODE_KINDS]
    assert fig.axes[-1].get_xlabel() == "arc length s (m)"
    for m, shape in zip(result.modes, result.shapes, strict=True):
        peak = np.abs(shape["value"]).max()
        if m["kind"] in ("torsion", "shear"):
            assert shape["unit"] == "rad" and peak == pytest.approx(0.001 / 0.011, rel=1e-12)
        else:
            assert shape["unit"] == "m" and peak == pytest.approx(0.001, rel=1e-12)
