"""Neutral curve u_cr(β) by continuation (validation.md §3: S-segments near β ≈ 0.30, 0.69, 0.92).

The continuation's envelope is compared with independent direct scans (critical.stability_map
on the eigenvalues, no continuation) to 1e-6; folds are checked by the appearance and
disappearance of the restabilisation window on either side of them.
"""

import json
import math

import numpy as np
import pytest

from flexitube.errors import ParameterError
from flexitube.stability.classical import ClassicalPipe, stability
from flexitube.stability.neutral import neutral_curve


@pytest.fixture(scope="module")
def curve():
    return neutral_curve(ClassicalPipe(), 0.0, 0.95, 191, u_max=22.0)


def test_grid_and_beck_point(curve):
    assert len(curve.beta) == 191 and curve.beta[0] == 0.0 and curve.beta[-1] == 0.95
    assert abs(curve.u_cr[0] - 4.47782912) < 1e-6  # β = 0: Beck's column
    assert curve.kind[0] == "flutter"
    assert all(k == "flutter" for k in curve.kind)
    assert curve.direct == [0]  # only the degenerate β = 0 line needed a direct scan


def test_paradox_branch_end(curve):
    # the branch that reaches β → 0⁺ ends near u = 4.19, not at Beck's 4.4778
    ends = [(b.beta[i], b.u[i]) for b in curve.branches for i in (0, -1)]
    beta_end, u_end = min(ends)
    assert beta_end < 1e-3
    assert abs(u_end - 4.1902) < 2e-3


@pytest.mark.parametrize("near,width", [(0.30, 0.02), (0.69, 0.06), (0.92, 0.08)])
def test_s_segments_are_folds(curve, near, width):
    folds = [f for f in curve.folds if abs(f[0] - near) < width]
    assert len(folds) >= 2, curve.folds
    # one fold turns back (β maximum, lower u), the other forward (β minimum, higher u)
    (b1, u1), (b2, u2) = sorted(folds, key=lambda f: f[1])[:2]
    assert b1 > b2 and u1 < u2


def test_three_branches_at_an_s_segment(curve):
    j = int(np.argmin(np.abs(curve.beta - 0.295)))
    c = [u for u, _ in curve.crossings[j] if 7.0 < u < 8.5]
    assert len(c) == 3
    assert [lo for _, lo in curve.crossings[j] if 7.0 < _ < 8.5] == [True, False, True]
    assert len(curve.windows[j]) == 1


@pytest.mark.parametrize("beta", [0.1, 0.295, 0.5, 0.67, 0.9, 0.95])
def test_envelope_matches_direct_scan(curve, beta):
    j = int(np.argmin(np.abs(curve.beta - beta)))
    assert abs(curve.beta[j] - beta) < 1e-12
    direct = stability(ClassicalPipe(beta=beta), u_max=22.0)
    assert abs(curve.u_cr[j] - direct.u_cr) < 1e-6
    assert len(curve.windows[j]) == len(direct.windows)
    for (a, b), (c, d) in zip(curve.windows[j], direct.windows, strict=True):
        assert abs(a - c) < 1e-6
        assert (b is None and d is None) or abs(b - d) < 1e-6


def test_fold_location(curve):
    # the S-segment at β ≈ 0.30: window present just inside the fold, absent just outside
    (bmax, umax), (bmin, umin) = sorted(
        [f for f in curve.folds if abs(f[0] - 0.30) < 0.02], key=lambda f: f[1])[:2]
    assert bmin < bmax
    inside = stability(ClassicalPipe(beta=bmax - 2e-4), u_max=9.0, du=0.02)
    outside = stability(ClassicalPipe(beta=bmax + 2e-4), u_max=9.0, du=0.02)
    assert len(inside.windows) == 1 and len(outside.windows) == 0
    inside = stability(ClassicalPipe(beta=bmin + 2e-4), u_max=9.0, du=0.02)
    outside = stability(ClassicalPipe(beta=bmin - 2e-4), u_max=9.0, du=0.02)
    assert len(inside.windows) == 1 and len(outside.windows) == 0


def test_verified_small_grid():
    nc = neutral_curve(ClassicalPipe(), 0.05, 0.95, 10, u_max=22.0, verify=True)
    assert nc.direct == []  # every β passed the direct eigenvalue check of each interval


def test_damped_supported_pipe_divergence_line():
    nc = neutral_curve(ClassicalPipe(bc="pinned-pinned", sigma=0.1), 0.0, 0.9, 4, u_max=4.0)
    np.testing.assert_allclose(nc.u_cr, math.pi, atol=1e-9)
    assert all(k == "divergence" for k in nc.kind)
    assert nc.direct == []


def test_undamped_supported_pipe_falls_back_to_scans():
    nc = neutral_curve(ClassicalPipe(bc="clamped-clamped"), 0.1, 0.5, 3, u_max=7.0)
    np.testing.assert_allclose(nc.u_cr, 2 * math.pi, atol=1e-8)
    assert nc.direct == [0, 1, 2]


def test_to_dict_json(curve):
    d = json.loads(json.dumps(curve.to_dict()))
    assert len(d["beta"]) == 191 and len(d["u_cr"]) == 191
    assert d["folds"] and d["branches"]


def test_bad_arguments():
    with pytest.raises(ParameterError):
        neutral_curve(ClassicalPipe(), 0.5, 0.4)
    with pytest.raises(ParameterError):
        neutral_curve(ClassicalPipe(), -0.1, 0.4)
    with pytest.raises(ParameterError):
        neutral_curve(ClassicalPipe(), 0.0, 0.4, points=1)
