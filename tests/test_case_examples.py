"""The example case files, the demo case and the generated case-file reference."""

from __future__ import annotations

from pathlib import Path

import pytest

from flexitube.case import Case
from flexitube.case.demo import demo_case
from flexitube.case.reference import markdown

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.toml"))
REQUIRED = {"garden_hose_flutter", "hanging_hose", "pinned_pipe_divergence", "ring_with_flow",
            "travelling_wave", "steel_pipe", "collapsing_hose"}


def test_every_required_example_exists():
    assert REQUIRED <= {p.stem for p in EXAMPLES}


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_example_is_valid_and_documented(path):
    case = Case.from_toml(path)
    assert case.title and len(case.description.split()) >= 20
    case.tube_model()  # the model accepts it too


def test_examples_say_what_they_show():
    g = {p.stem: Case.from_toml(p) for p in EXAMPLES}
    hose = g["garden_hose_flutter"].dimensionless()
    assert hose["u"] > 9.4 and 0.4 < hose["beta"] < 0.6  # above u_cr ≈ 9.3 (β = 0.5)
    assert g["pinned_pipe_divergence"].dimensionless()["u"] > 3.2  # above π
    assert g["hanging_hose"].dimensionless()["gamma"] > 50
    assert g["collapsing_hose"].cross_section.a_curvature < 0
    assert g["ring_with_flow"].boundary.topology == "ring"
    assert g["travelling_wave"].initial.shape == "wave"
    assert g["steel_pipe"].tube.youngs_modulus >= 1e11


def test_demo_is_the_garden_hose_at_demo_resolution():
    demo = demo_case()
    full = Case.from_toml(ROOT / "examples" / "garden_hose_flutter.toml")
    for section in ("tube", "fluid", "cross_section", "boundary", "loads"):
        assert getattr(demo, section) == getattr(full, section), section
    assert demo.discretisation.elements < full.discretisation.elements
    small = demo_case(elements=8, duration=0.5)
    assert small.discretisation.elements == 8 and small.run.duration == 0.5


def test_committed_case_reference_is_current():
    page = ROOT / "docs" / "reference" / "case-file.md"
    assert page.read_text(encoding="utf-8") == markdown(), (
        "docs/reference/case-file.md is stale: run .venv/bin/mkdocs build (docs/hooks.py "
        "regenerates it)")


def test_tutorial_script_runs(tmp_path):
    # the whole tutorial, in its coarse mode (8 elements, 0.2 s): every step a reader runs,
    # from the case file through the simulation, the results file, the plots, the modes and
    # the critical speed to the ensemble and the gradient
    import os
    import subprocess
    import sys

    env = {**os.environ, "FLEXITUBE_TUTORIAL_FAST": "1",
           "FLEXITUBE_TUTORIAL_OUT": str(tmp_path / "tutorial"), "MPLBACKEND": "Agg"}
    done = subprocess.run([sys.executable, str(ROOT / "examples" / "tutorial.py")],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    out = done.stdout
    for needle in ("beta = 0.483", "final tip position", "growth rate", "d(growth)/dU"):
        assert needle in out, out
    assert (tmp_path / "tutorial" / "results.nc").stat().st_size > 0
