"""ExplicitVerlet.advance, the explicit integrator's loop in ``simulate``: it merges the half
drifts of consecutive steps (an exact flow composes exactly), so n steps of ``advance`` must
reproduce n calls of ``step`` to round-off — positions, frames, momenta, time and the work
of every non-conservative load — also with damping, drag and time-dependent loads, and for a
non-axisymmetric section (where it loops ``step``)."""

import jax
import numpy as np
import pytest

from flexitube._jax import jnp
from flexitube.dynamics import (
    ExplicitVerlet,
    initial_state,
    point_force,
    point_moment,
    simulate,
    tube_system,
)
from flexitube.model import Tube


def _system(rotary_inertia):
    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=1e2, mass_per_length=1.0,
                       rotary_inertia=rotary_inertia)
    loads = [point_force(-1, function=lambda t: jnp.array([0.0, 0.3 * jnp.sin(40.0 * t),
                                                           -1.0])),
             point_moment(-1, [0.05, 0.0, 0.02])]
    return tube_system(tube, 1.0, 8, left="clamped", right="free", gravity=[0.0, 0.0, -9.81],
                       kelvin_voigt=2e-3, drag=0.1, drag_rotational=1e-3, loads=loads,
                       lumped_mass=True)


_STEP = {}


def _by_steps(sys, integ, state, n):
    key = (id(sys), integ.dt)
    if key not in _STEP:  # one compile per system (the reference loop runs eagerly)
        _STEP[key] = (sys, jax.jit(lambda s: integ.step(sys, s)))
    step = _STEP[key][1]
    work = None
    for _ in range(n):
        state, info = step(state)
        w = info["work"]
        work = w if work is None else {k: work[k] + w[k] for k in w}
    return state, work


@pytest.mark.parametrize("rotary_inertia", [[2e-3, 1e-3, 1e-3], [2e-3, 1e-3, 0.6e-3]],
                         ids=["axisymmetric", "general"])
def test_advance_is_n_steps(rotary_inertia):
    sys = _system(rotary_inertia)
    assert sys.axisymmetric == (rotary_inertia[1] == rotary_inertia[2])
    integ = ExplicitVerlet(2e-4)
    st0 = initial_state(sys)
    n = 150  # 0.03 s: the tip moves by ~ 1 cm, frames turn, every load does work
    ref, work_ref = _by_steps(sys, integ, st0, n)
    got, work = jax.jit(lambda s, k: integ.advance(sys, s, k))(st0, n)
    scale = np.abs(np.asarray(ref.config.r - st0.config.r)).max()
    assert scale > 1e-3
    # round-off of 150 steps (each drift merged or not: the same flows)
    assert np.abs(np.asarray(got.config.r - ref.config.r)).max() < 1e-12
    assert np.abs(np.asarray(got.config.q - ref.config.q)).max() < 1e-12
    assert np.abs(np.asarray(got.momentum.r - ref.momentum.r)).max() < 1e-11
    assert np.abs(np.asarray(got.momentum.w - ref.momentum.w)).max() < 1e-13
    assert float(got.t) == pytest.approx(float(ref.t), rel=1e-14)
    assert set(work) == set(work_ref) == {"dissipation", "loads"}
    for k in work:
        assert abs(float(work[k])) > 1e-6
        assert float(work[k]) == pytest.approx(float(work_ref[k]), rel=1e-10, abs=1e-15)


def test_advance_zero_steps_is_the_identity():
    sys = _system([2e-3, 1e-3, 1e-3])
    st0 = initial_state(sys)
    got, work = jax.jit(lambda s, k: ExplicitVerlet(2e-4).advance(sys, s, k))(st0, 0)
    for a, b in zip(jax.tree.leaves(got), jax.tree.leaves(st0), strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    assert all(float(v) == 0.0 for v in work.values())


def test_simulate_uses_the_merged_loop_with_the_same_budget():
    # simulate's frames (every 7 steps) against the step-by-step reference at the same times,
    # and its load/dissipation budget against the summed work of the reference steps
    sys = _system([2e-3, 1e-3, 1e-3])
    integ = ExplicitVerlet(2e-4)
    st0 = initial_state(sys)
    sol = simulate(sys, integ, st0, t1=70 * 2e-4, save_every=7, chunk_frames=4)
    ref, work = st0, {"dissipation": 0.0, "loads": 0.0}
    for k in range(1, 11):
        ref, w = _by_steps(sys, integ, ref, 7)
        work = {key: work[key] + float(w[key]) for key in work}
        assert np.abs(sol["position"][k] - np.asarray(ref.config.r)).max() < 1e-12
    assert sol["energy_load_work"][-1] == pytest.approx(work["loads"], rel=1e-10)
    assert sol["energy_dissipated"][-1] == pytest.approx(-work["dissipation"], rel=1e-10)
    assert sol.stats["steps"] == 70
