"""The model-independent critical-speed / window finder (flexitube.stability.critical).

Synthetic spectra with known crossings: every crossing must be found to the requested xtol,
including windows narrower than the scan step, with the right kind and frequency.
"""

import json
import math

import numpy as np
import pytest

from flexitube.errors import ParameterError
from flexitube.stability.critical import margin, stability_map


def pair(w):
    """A mode and its mirror −ω̄ (real operators give both)."""
    return [w, -np.conj(w)]


def test_single_flutter_crossing():
    spec = lambda u: np.array(pair(5.0 + 1j * (1.234567 - u)) + pair(9.0 + 2.0j))  # noqa: E731
    # transversal crossing: located at Im ω = 0 exactly (the tolerance does not bias it)
    res = stability_map(spec, 3.0)
    assert res.kind == "flutter"
    assert abs(res.u_cr - 1.234567) < 1e-11
    assert res.omega_cr == pytest.approx(5.0)
    assert res.windows == []
    assert len(res.crossings) == 1 and res.crossings[0].loses


def test_divergence_kind():
    spec = lambda u: np.array([1j * (2.53 - u), 1j * (2.53 + u), 4.0 + 1j])  # noqa: E731
    res = stability_map(spec, 4.0)
    assert res.kind == "divergence"
    assert res.omega_cr == 0.0
    assert abs(res.u_cr - 2.53) < 1e-11


def test_narrow_window_between_samples():
    # unstable mode A on (1.03, 2.95); mode B loses at 2.951: window [2.95, 2.951] of width 1e-3,
    # ten times narrower than the scan step
    def spec(u):
        a = 3.0 - 1j * (u - 1.03) * (2.95 - u)
        b = 7.0 + 1j * (2.951 - u)
        return np.array(pair(a) + pair(b))

    res = stability_map(spec, 5.0, du=0.1)
    assert abs(res.u_cr - 1.03) < 1e-11
    assert len(res.windows) == 1
    lo, hi = res.windows[0]
    assert abs(lo - 2.95) < 1e-10 and abs(hi - 2.951) < 1e-10
    assert [c.loses for c in res.crossings] == [True, False, True]


def test_narrow_unstable_interval_inside_stable_range():
    # a mode dips below Im ω = 0 on (2.03, 2.032) only
    spec = lambda u: np.array(pair(4.0 + 1j * ((u - 2.031) ** 2 - 1e-6)))  # noqa: E731
    res = stability_map(spec, 4.0, du=0.1)
    assert abs(res.u_cr - 2.03) < 1e-9
    assert len(res.windows) == 1 and abs(res.windows[0][0] - 2.032) < 1e-9
    assert res.windows[0][1] is None  # still stable at u_max


def test_unstable_at_start_and_restabilised():
    spec = lambda u: np.array(pair(2.0 + 1j * (u - 0.53)))  # noqa: E731
    res = stability_map(spec, 2.0)
    assert res.u_cr == 0.0 and res.kind == "flutter"
    assert len(res.windows) == 1 and abs(res.windows[0][0] - 0.53) < 1e-11
    assert res.windows[0][1] is None


def test_neutral_modes_count_as_stable():
    # exactly neutral (Im ω = 0) and round-off-neutral modes are not unstable
    spec = lambda u: np.array([3.0 + 0j, 5.0 - 1e-12j, 7.0 + 0j])  # noqa: E731
    assert stability_map(spec, 5.0).u_cr is None
    assert margin(np.array([1.0 - 1e-12j])) > 0
    assert margin(np.array([1.0 - 1e-6j])) < 0
    assert margin(np.array([], dtype=complex)) == math.inf


def test_coalescence_frequency_is_cluster_mean():
    # undamped coalescence at u = 1.03: ω = 3 ± sqrt(1.03 − u) (real) then 3 ± i sqrt(u − 1.03);
    # the onset from exactly neutral modes is located with the tolerance: error (tol)² ~ 1e-18
    def spec(u):
        d = np.sqrt(complex(1.03 - u))
        w = [3.0 + d, 3.0 - d]
        return np.array(w + [-np.conj(x) for x in w])

    res = stability_map(spec, 2.0)
    assert abs(res.u_cr - 1.03) < 1e-12
    assert abs(res.omega_cr - 3.0) < 1e-9


def test_to_dict_is_json():
    spec = lambda u: np.array(pair(5.0 + 1j * (1.0 - u)))  # noqa: E731
    d = stability_map(spec, 2.0).to_dict()
    s = json.loads(json.dumps(d))
    assert set(["u_cr", "omega_cr", "kind", "windows"]) <= set(s)


def test_bad_range():
    spec = lambda u: np.array([1.0 + 1j])  # noqa: E731
    with pytest.raises(ParameterError):
        stability_map(spec, 0.0)
    with pytest.raises(ParameterError):
        stability_map(spec, 1.0, du=0.0)


def test_is_stable_follows_crossings():
    def spec(u):
        a = 3.0 - 1j * (u - 1.03) * (2.95 - u)
        return np.array(pair(a))

    res = stability_map(spec, 4.0)
    assert res.is_stable(0.5) and not res.is_stable(2.0) and res.is_stable(3.5)
    start = stability_map(lambda u: np.array(pair(2.0 + 1j * (u - 0.53))), 2.0)
    assert not start.is_stable(0.1) and start.is_stable(1.0)
