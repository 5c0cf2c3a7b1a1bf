"""``initial.shape = "mode"``: the equilibrium plus an eigenmode of the linearisation about it.

The garden hose (the defaults) on 6 elements with water at 5 m/s, above its critical speed:
the least stable mode flutters (complex λ, Re λ > 0), so the mode is complex and both the
phase choice and the velocity Re(a λ v) are exercised. Checked against the linearisation of
flexitube.dynamics directly: the initial node displacement lies in the (real) span of the
mode's node displacements, its largest node norm is initial.perturbation, the velocity is
Re(λ × displacement), and mode n is the n-th of ``flexitube modes``. All to round-off: the
positions are the equilibrium translated by the mode (exactly linear in the chart).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("flexitube.dynamics")

from flexitube.case import Case  # noqa: E402
from flexitube.case.build import linear_modes, mode_state, system  # noqa: E402
from flexitube.errors import ParameterError  # noqa: E402

AMPLITUDE = 0.01  # m


def hose(mode: int = 1) -> Case:
    return Case.from_dict({
        "fluid": {"speed": 5.0},
        "discretisation": {"elements": 6},
        "initial": {"shape": "mode", "mode": mode, "perturbation": AMPLITUDE},
    })


@pytest.fixture(scope="module")
def first():
    case = hose()
    return case, mode_state(case)


def test_initial_displacement_is_the_mode_with_its_amplitude(first):
    from flexitube.dynamics import equilibrium, linearise, modes
    from flexitube.dynamics.state import project_velocity

    case, ms = first
    sys = system(case)
    # the linearisation, from the dynamics module directly
    eq = equilibrium(sys, steps=4)
    lin = linearise(sys, eq.state)
    md = modes(lin)
    k = int(np.argmax(md.lam.real))
    assert md.lam[k].real > 0 and md.lam[k].imag > 0  # flutter: the hose is above u_cr
    assert ms.number == 1 and ms.eigenvalue == pytest.approx(md.lam[k], rel=1e-9)
    nn, N = sys.n_nodes, sys.n_elements
    full = np.zeros(3 * nn + 3 * N + nn, dtype=complex)
    full[lin.free] = lin.Z @ md.shapes[:, k]
    mode = full[: 3 * nn]
    dr = (np.asarray(ms.state.config.r) - np.asarray(eq.state.config.r)).ravel()
    # amplitude honoured: the largest node displacement
    assert np.max(np.linalg.norm(dr.reshape(nn, 3), axis=1)) == pytest.approx(AMPLITUDE,
                                                                               rel=1e-12)
    # proportional to the (complex) mode: dr = Re(a v) = a_r Re v − a_i Im v
    basis = np.stack([mode.real, mode.imag], axis=1)
    coef, *_ = np.linalg.lstsq(basis, dr, rcond=None)
    assert np.abs(basis @ coef - dr).max() < 1e-12 * AMPLITUDE
    a = coef[0] - 1j * coef[1]
    np.testing.assert_allclose(ms.displacement.ravel(), a * mode, atol=1e-14)
    # moving with the mode: velocity Re(a λ v)
    v, _ = project_velocity(sys, ms.state.config, ms.state.momentum, ms.state.t)
    np.testing.assert_allclose(np.asarray(v.r).ravel(), (a * md.lam[k] * mode).real,
                               atol=1e-10 * abs(md.lam[k]) * AMPLITUDE)


def test_mode_number_follows_the_modes_command(first):
    """The column "#" of ``flexitube modes`` is the number ``initial.mode`` takes."""
    case, _ = first
    listed = linear_modes(case, count=1000).modes
    least = next(m for m in listed if 1 in m["numbers"])
    assert least["kind"] == "bending" and least["growth_rate"] > 0
    torsion = next(m for m in listed if m["kind"] == "torsion")["numbers"][0]
    bending = next(m for m in listed if m["kind"] == "bending" and min(m["numbers"]) > 2)
    ms = mode_state(hose(bending["numbers"][0]))
    assert ms.eigenvalue == pytest.approx(complex(*bending["eigenvalue"]), rel=1e-9)
    with pytest.raises(ParameterError, match=rf"^initial.mode: this mode does not move the "
                       rf"nodes \(a torsion mode: the sections only rotate\); the first that "
                       rf"does is mode 1; flexitube modes lists them, got {torsion}$"):
        mode_state(hose(torsion))
    with pytest.raises(ParameterError, match=r"^initial.mode: must be <= \d+ \(the number of"):
        mode_state(hose(1000))
