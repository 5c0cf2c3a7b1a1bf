"""Fuzzing the command line's contract with hypothesis (deterministic seed).

Case files are generated from the schema itself: any section, any key (and misspelt or
unknown ones), with values that are plausible (near the default), hostile (NaN, ±inf, 1e308,
negative, zero), of the wrong type (strings, booleans, lists, tables) or deeply nested. Each
goes through ``flexitube check`` in-process, options through the classical ``flexitube
stability`` commands, and a few hostile values through short runs of one tube structure.
The contract of docs/user/results.md: exit 0 with only finite numbers in the output, exit 1
with the cause (runs), or exit 2 with one line that names a key or an option — never a
traceback (an exception escaping the CLI fails the test), never a hang (each command must
end within :data:`HANG_S`), never inf/NaN printed as a result.
"""

from __future__ import annotations

import json
import math
import re
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flexitube.case.case import _toml_value as scalar_toml
from flexitube.case.schema import SECTIONS
from flexitube.cli import run

# ≥ 500 generated inputs per CI run (check: ~40 ms each; a classical spectrum scan: ~0.5 s)
N_CASES = 500
N_OPTIONS = 30
FUZZ = settings(max_examples=N_CASES, derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])

HOSTILE = [math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-308, 0.0, -1.0, 1e30, -0.0]
KEYS = {name: list(model.model_fields) for name, model in SECTIONS.items()}
DEFAULTS = {(s, k): model.model_fields[k].default for s, model in SECTIONS.items()
            for k in model.model_fields}

scalars = st.one_of(
    st.sampled_from(HOSTILE),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.integers(min_value=-10**6, max_value=10**6),
    st.booleans(),
    st.text(alphabet=st.characters(min_codepoint=32, max_codepoint=0x2FF), max_size=12),
)
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.sampled_from(["x", "force", "s"]), inner,
                                                 max_size=2)), max_leaves=8)


@st.composite
def plausible(draw, section: str, key: str):
    """A value near the key's default (scaled, sign-flipped) or a hostile one."""
    d = DEFAULTS[(section, key)]
    if isinstance(d, bool) or d is None or isinstance(d, str):
        return draw(values)
    if isinstance(d, int | float):
        scale = draw(st.sampled_from([1.0, 0.5, 2.0, 10.0, 1e3, 1e-3, -1.0, 0.0]))
        return type(d)(d * scale) if not isinstance(d, int) or scale.is_integer() else d
    if isinstance(d, tuple | list):
        return [draw(st.sampled_from([0.0, 1.0, -9.81, math.nan, 1e308])) for _ in d]
    return draw(values)


@st.composite
def case_tables(draw):
    tables: dict = {}
    for section in draw(st.lists(st.sampled_from([*KEYS, "tubes", "discretization"]),
                                 max_size=5, unique=True)):
        keys = KEYS.get(section, ["length", "elements"])
        chosen = draw(st.lists(st.sampled_from([*keys, "lenght", "bad\nkey"]), max_size=4,
                               unique=True))
        tables[section] = {k: draw(st.one_of(plausible(section, k), values))
                           if (section, k) in DEFAULTS else draw(values) for k in chosen}
    return tables


def _toml_value(v) -> str:
    """TOML for any generated value: strings with any character (JSON escapes are TOML's),
    inline tables anywhere; numbers and booleans as the resolved case writes them."""
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(map(_toml_value, v)) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    return scalar_toml(v)


def to_toml(tables: dict) -> str:
    lines = []
    for section, keys in tables.items():
        lines.append(f"[{json.dumps(section)}]")
        lines += [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in keys.items()]
    return "\n".join(lines) + "\n"


NON_FINITE = re.compile(r"(?<![A-Za-z_])(nan|-?inf)(?![A-Za-z_])", re.IGNORECASE)


# "never a hang": no input may keep a command busy for long (check takes ~40 ms, a classical
# scan ≤ 1 s here; a run of one structure ≤ 30 s with its compile)
HANG_S = 60.0


def timed_run(argv) -> int:
    start = time.perf_counter()
    code = run(argv)
    assert time.perf_counter() - start < HANG_S, ("hang", argv)
    return code


def assert_contract(code: int, out: str, err: str, argv) -> None:
    assert code in (0, 2), (code, argv, err)
    if code == 2:
        line = err.strip()
        assert line.startswith("flexitube: error: ") and "\n" not in line, (argv, err)
        assert len(line) < 1000, (argv, len(line))
    else:
        assert not NON_FINITE.search(out), (argv, out)


@FUZZ
@given(tables=case_tables())
def test_check_keeps_the_contract_on_generated_case_files(tables, tmp_path, capsys):
    path = tmp_path / "fuzz.toml"
    path.write_text(to_toml(tables), encoding="utf-8")
    code = timed_run(["check", str(path)])
    cap = capsys.readouterr()
    assert_contract(code, cap.out, cap.err, tables)
    if code == 2:  # the line names the dotted key (or the case / its file)
        assert re.match(r"flexitube: error: [\w.\[\]\-/\\'\"…]+", cap.err), cap.err


numbers = st.one_of(st.sampled_from(["nan", "inf", "-inf", "1e308", "-1e308", "0", "-3000",
                                     "abc", ""]),
                    st.floats(min_value=-1e4, max_value=1e4).map(repr))


@settings(max_examples=N_OPTIONS, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(command=st.sampled_from(["critical", "dispersion"]),
       options=st.dictionaries(st.sampled_from(["--beta", "--gamma", "--tension", "--pressure",
                                                "--u-max", "--alpha", "--u", "--k-max"]),
                               numbers, max_size=3))
def test_stability_options_keep_the_contract(command, options, capsys):
    if command == "dispersion":
        options = {"--beta": "0.3", "--u": "5", **options}
        options.pop("--u-max", None)
        options.pop("--gamma", None)
        options.pop("--alpha", None)
    else:
        options.pop("--u", None)
        options.pop("--k-max", None)
    argv = ["stability", command, "--json"] + [f"{k}={v}" for k, v in options.items()]
    code = timed_run(argv)
    cap = capsys.readouterr()
    assert_contract(code, cap.out.replace("NaN", "nan"), cap.err, argv)


@pytest.mark.parametrize("tables", [{"tube": {"length": 1e308}},
                                    {"integrator": {"time_step": 1e-300}},
                                    {"run": {"bad\nkey": 1}}])
def test_known_hostile_cases_are_one_line_errors(tables, tmp_path, capsys):
    # a few of the cases by name, so they stay covered whatever hypothesis draws
    path = tmp_path / "c.toml"
    path.write_text(to_toml(tables))
    code = run(["check", str(path)])
    cap = capsys.readouterr()
    assert code == 2
    assert_contract(code, cap.out, cap.err, tables)


RUN_CASE = """\
[tube]
length = 0.5
youngs_modulus = {E!r}
[fluid]
speed = {U!r}
[initial]
perturbation = {a!r}
[discretisation]
elements = 4
[integrator]
time_step = {dt!r}
[run]
duration = 0.01
[output]
every = 0.005
"""


@settings(max_examples=5, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(E=st.sampled_from([1e3, 5e6, 2e11, 1e13]), U=st.sampled_from([0.0, 3.0, 40.0, 300.0]),
       a=st.sampled_from([0.0, 1e-3, 0.3]), dt=st.sampled_from([1e-3, 2.5e-4]))
def test_short_runs_keep_the_contract(E, U, a, dt, tmp_path, capsys):
    # one tube structure, so one compile: the values are data. Whatever they are, the run
    # ends in exit 0 (finite summary), 1 (one line naming the cause) or 2 (one line naming
    # the key), and its results file holds finite saved states only
    from flexitube.io.netcdf import load

    path = tmp_path / "run.toml"
    path.write_text(RUN_CASE.format(E=E, U=U, a=a, dt=dt))
    out = tmp_path / "out"
    code = timed_run(["run", str(path), "-o", str(out), "-q"])
    cap = capsys.readouterr()
    assert code in (0, 1, 2), (code, cap.err)
    if code == 0:
        assert not NON_FINITE.search(cap.out), cap.out
    if code == 1:  # the summary says why (stdout with --quiet)
        assert (cap.out + cap.err).strip() and "Traceback" not in cap.err, (cap.out, cap.err)
    if code == 2:
        assert_contract(code, cap.out, cap.err, (E, U, a, dt))
    if (out / "results.nc").exists():
        ds = load(out, require_frames=False)
        if "position" in ds:
            assert np.isfinite(ds["position"].values).all()
