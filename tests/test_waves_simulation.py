"""Exact travelling waves as initial states of the nonlinear simulator (issue 4).

A family-(c) wave that fits the simulator's periodic box (spatial period = reference period,
:func:`flexitube.waves.shooting.box_wave`) is sampled at the nodes and elements
(:func:`flexitube.waves.initial_state.sample_wave`) and integrated for one period
T = Λ/c with the implicit midpoint scheme (second order in space and time, Δt ∝ Δs). The
shape must be preserved: r(s, T) = R(s − cT) to < 1e-3 of the wavelength at moderate N,
the error falling by ≈ 4 when N doubles.
"""

import numpy as np
import pytest

dyn = pytest.importorskip("flexitube.dynamics")

from flexitube.waves import general_wave, hose_tube  # noqa: E402
from flexitube.waves.initial_state import sample_wave, shape_error  # noqa: E402

C = 15.0  # m/s: the sliding tension stretches the hose ~9-20 %, enough to fit the box
# (amplitude, load) solving Λ = D = 0.5 m (box_wave, rtol 1e-10), without and with water
BOX = {
    "dry": (0.551617711860169, 3.192836748813384),
    "water": (0.5778032530710239, 2.214201615547267),
}


def _wave(kind):
    tube = hose_tube(fluid_density=0.0 if kind == "dry" else 1000.0)
    th, P = BOX[kind]
    w = general_wave(tube, speed=C, amplitude=th, load=P)
    assert abs(w.wavelength - 0.5) < 1e-8 and abs(w.shift[0] - w.wavelength) < 1e-8
    return tube, w


def _shape_error_after_one_period(tube, w, N):
    st = sample_wave(w, N, topology="periodic")
    system = dyn.tube_system(tube, w.wavelength, N, topology="periodic")
    kw = {"flow_speed": st.flow_speed} if float(tube.fluid_density) > 0 else {}
    s0 = dyn.initial_state(
        system,
        position=st.position,
        quaternion=st.quaternion,
        velocity=st.velocity,
        angular_velocity=st.angular_velocity,
        **kw,
    )
    T = w.wavelength / C
    n_steps = 2 * N
    sol = dyn.simulate(system, dyn.ImplicitMidpoint(T / n_steps), s0, t1=T, save_every=n_steps)
    assert sol["time"][-1] == pytest.approx(T)
    return shape_error(w, st.s_node, sol["position"][-1], sol["time"][-1])


@pytest.mark.slow
def test_wave_translates_without_changing_shape_second_order():
    tube, w = _wave("dry")
    e32 = _shape_error_after_one_period(tube, w, 32)
    e64 = _shape_error_after_one_period(tube, w, 64)
    assert e32 < 1e-3
    assert np.log2(e32 / e64) == pytest.approx(2.0, abs=0.3)


@pytest.mark.slow
def test_wave_with_flow_through_the_shape_translates():
    """Water at rest relative to the wall where Q = A0, i.e. streaming through the shape."""
    tube, w = _wave("water")
    assert abs(w.constants.m0) > 0
    assert _shape_error_after_one_period(tube, w, 48) < 1e-3
