"""Convergence of the collocation (issue 2: u_cr changes by < 1e-6 when the resolution doubles).

Each crossing (first loss, window ends) is computed at the degree n that
classical.auto_resolution picks for its u and at 2n, in a short u-bracket around it.  The
measured changes are 1e-8 … 1e-7 (round-off of the fourth-derivative matrix); required: 1e-6.
"""

import pytest

from flexitube.stability.classical import ClassicalModel, ClassicalPipe, auto_resolution
from flexitube.stability.critical import stability_map

CASES = {
    "beta=0.1": (ClassicalPipe(beta=0.1), [(4.6, 4.9)]),
    "beta=0.2": (ClassicalPipe(beta=0.2), [(5.5, 5.7)]),
    "beta=0.5": (ClassicalPipe(beta=0.5), [(9.2, 9.4)]),
    "beta=0.9": (ClassicalPipe(beta=0.9), [(14.2, 14.4)]),
    # S-segment near β ≈ 0.92: first loss, regain, loss again
    "beta=0.92": (ClassicalPipe(beta=0.92), [(14.6, 14.7), (15.0, 15.2), (17.2, 17.4)]),
    "hanging": (ClassicalPipe(beta=0.23e-3, gamma=61.1), [(6.1, 6.2)]),
    "end mass": (ClassicalPipe(beta=0.2, end_mass=0.1), [(4.1, 4.3)]),
    "end spring": (ClassicalPipe(beta=0.2, end_spring=5.0), [(5.0, 7.0)]),
}


def crossing(pipe, n, lo, hi):
    m = ClassicalModel(pipe, n, u_max=hi)
    res = stability_map(m.spectrum, hi, u_min=lo, du=0.05, xtol=1e-12)
    assert len(res.crossings) == 1, (lo, hi, res.crossings)
    return res.crossings[0]


@pytest.mark.parametrize("case", list(CASES))
def test_crossings_change_less_than_1e6_when_resolution_doubles(case):
    pipe, brackets = CASES[case]
    for lo, hi in brackets:
        n = auto_resolution(pipe, hi)
        a = crossing(pipe, n, lo, hi)
        b = crossing(pipe, 2 * n, lo, hi)
        assert a.loses == b.loses
        assert abs(a.u - b.u) < 1e-6, (case, n, a.u, b.u)
        assert abs(a.omega - b.omega) < 1e-5
