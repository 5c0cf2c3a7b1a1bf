"""Compile once per tube structure: a new physical value never compiles anew.

Every number of a case (stiffness, densities, flow speed and its table, pressures, damping,
loads and their time windows, gravity, the time step, the run length) is data of the compiled
functions; only the structure (elements, topology, kinds of ends, which terms exist) is part
of their cache key. XLA compilations are counted with JAX's monitoring events.
"""

import jax
import numpy as np

from flexitube.case import Case
from flexitube.case.build import engine, linear_modes

_COMPILES: list[str] = []
_ACTIVE = [False]


def _listener(event, duration, **kw):
    if _ACTIVE[0] and event.endswith("backend_compile_duration"):
        _COMPILES.append(str(kw.get("fun_name")))


jax.monitoring.register_event_duration_secs_listener(_listener)


def compiles(fn):
    """Names of the functions XLA compiled while ``fn()`` ran."""
    _COMPILES.clear()
    _ACTIVE[0] = True
    try:
        fn()
    finally:
        _ACTIVE[0] = False
    return list(_COMPILES)


HOSE = {
    "tube": {"length": 0.5, "inner_radius": 0.008, "outer_radius": 0.011,
             "youngs_modulus": 5e6, "wall_density": 1200.0},
    "fluid": {"density": 1000.0, "speed": 2.0},
    "boundary": {"start": "clamped", "end": "free"},
    "initial": {"perturbation": 1e-3},
    "discretisation": {"elements": 6},
    "integrator": {"method": "implicit", "time_step": 1e-3},
    "run": {"duration": 0.01},
    "output": {"every": 0.005},
}


def _run(case):
    frames = []
    engine(case).run(frames.append)
    assert frames and np.isfinite(frames[-1]["position"]).all()


def test_linear_analysis_compiles_once():
    base = Case.from_dict(HOSE)
    compiles(lambda: linear_modes(base))  # the structure's first analysis compiles
    changed = [("fluid.speed", 3.0), ("fluid.speed", 4.5), ("tube.youngs_modulus", 9e6),
               ("tube.wall_density", 900.0), ("fluid.outlet_pressure", 500.0),
               ("fluid.outlet_pressure", -300.0), ("loads.gravity", [0.0, -1.0, -2.0]),
               ("tube.outer_radius", 0.012)]
    for key, v in changed:
        assert compiles(lambda key=key, v=v: linear_modes(base.with_value(key, v))) == [], key


def test_time_run_compiles_once_for_new_values_step_and_length():
    case = Case.from_dict({**HOSE, "fluid": {"density": 1000.0, "speed": [[0.0, 0.0],
                                                                           [0.005, 2.0]],
                                             "ramp_time": 0.002},
                           "loads": {"kelvin_voigt": 1e-3,
                                     "point": [{"force": [0.0, 0.01, 0.0], "start": 0.002,
                                                "stop": 0.006, "ramp_time": 0.001}]}})
    assert compiles(lambda: _run(case))
    changed = [("fluid.speed", [[0.0, 0.0], [0.004, 3.0]]), ("fluid.ramp_time", 0.004),
               ("tube.youngs_modulus", 7e6), ("loads.kelvin_voigt", 2e-3),
               ("loads.point[0].force", [0.0, 0.0, 0.02]), ("loads.point[0].stop", 0.008),
               ("integrator.time_step", 5e-4), ("run.duration", 0.02)]
    for key, v in changed:
        assert compiles(lambda key=key, v=v: _run(case.with_value(key, v))) == [], key


def test_reading_the_same_case_twice_compiles_once(tmp_path):
    # a user area law in a file beside the case: loaded twice it is a new function object
    # with the same code, which must key the same compiled code
    (tmp_path / "law.py").write_text(
        "import jax.numpy as jnp\n\n"
        "def area(dOmega, Gamma, A0):\n"
        "    return A0 * (1.0 - 0.5 * (jnp.sqrt(jnp.sum(Gamma**2, axis=-1)) - 1.0))\n")
    text = """
[tube]
length = 0.5
inner_radius = 0.008
outer_radius = 0.011
youngs_modulus = 5e6
wall_density = 1200.0
[fluid]
density = 1000.0
speed = [[0.0, 0.0], [0.004, 1.5]]
[cross_section]
law = "custom"
function = "law.py:area"
[initial]
perturbation = 1e-3
[discretisation]
elements = 6
[integrator]
time_step = 1e-3
[run]
duration = 0.01
[output]
every = 0.005
"""
    path = tmp_path / "hose.toml"
    path.write_text(text)
    assert compiles(lambda: _run(Case.from_toml(path)))
    assert compiles(lambda: _run(Case.from_toml(path))) == []
