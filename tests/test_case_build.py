"""The adapter case → simulator: placement, perturbation shapes, wave speed, system mapping,
and the steady case of the linear analysis."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexitube.case import Case
from flexitube.case.build import (
    Placement,
    _qmul,
    _rotation_between,
    _shape,
    steady,
    system,
    wave_speed,
)
from flexitube.errors import ParameterError


def quat_matrix(q):
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def test_placement_maps_the_simulator_frame_to_the_laboratory():
    case = Case.from_dict({"initial": {"origin": [1.0, 2.0, 3.0], "direction": [0, 0, -2],
                                       "normal": [1.0, 0.0, 0.5]}})
    place = Placement.of(case)
    R = place.R
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R[:, 0], [0, 0, -1])  # the tube hangs down
    np.testing.assert_allclose(R[:, 1], [1, 0, 0])  # normal made orthogonal to it
    np.testing.assert_allclose(quat_matrix(place.quaternion), R, atol=1e-14)
    frames = {
        "position": np.array([[[0.0, 0, 0], [0.5, 0.1, 0]]]),
        "velocity": np.array([[[0.0, 1.0, 0], [0.0, 0, 2.0]]]),
        "quaternion": np.array([[[1.0, 0, 0, 0], [math.cos(0.2), 0, 0, math.sin(0.2)]]]),
        "momentum_linear": np.array([[0.0, 1.0, 0.0]]),
        "momentum_angular": np.array([[0.0, 0.0, 1.0]]),
    }
    lab = place.frame_to_lab(frames)
    np.testing.assert_allclose(lab["position"][0, 0], [1, 2, 3])
    np.testing.assert_allclose(lab["position"][0, 1], [1.1, 2.0, 2.5])
    np.testing.assert_allclose(lab["velocity"][0, 0], R @ [0, 1, 0])
    for k in range(2):  # frames: Λ_lab = R Λ_sim
        np.testing.assert_allclose(quat_matrix(lab["quaternion"][0, k]),
                                   R @ quat_matrix(frames["quaternion"][0, k]), atol=1e-14)
    # angular momentum about the laboratory origin: R L + origin × R p
    expected = R @ [0, 0, 1.0] + np.cross([1.0, 2.0, 3.0], R @ [0, 1.0, 0])
    np.testing.assert_allclose(lab["momentum_angular"][0], expected)


def test_rotation_between_and_product():
    a = np.array([[1.0, 0, 0], [0, 1.0, 0]])
    b = np.array([[0.0, 1.0, 0], [0, 0.6, 0.8]])
    q = _rotation_between(a, b)
    for k in range(2):
        np.testing.assert_allclose(quat_matrix(q[k]) @ a[k], b[k], atol=1e-14)
    p = q[0]
    np.testing.assert_allclose(quat_matrix(_qmul(p, q[1])), quat_matrix(p) @ quat_matrix(q[1]),
                               atol=1e-14)


def test_perturbation_shapes_follow_the_supports():
    s = np.linspace(0, 1, 11)
    cantilever = Case.from_dict({})
    np.testing.assert_allclose(_shape(cantilever, s), s**2)
    pinned = Case.from_dict({"boundary": {"start": "pinned", "end": "pinned-sliding"}})
    np.testing.assert_allclose(_shape(pinned, s), np.sin(np.pi * s), atol=1e-15)
    ring = Case.from_dict({"boundary": {"topology": "ring"}, "initial": {"wavenumber": 3}})
    np.testing.assert_allclose(_shape(ring, s), np.sin(6 * np.pi * s), atol=1e-12)


def test_wave_speed_solves_the_dispersion_relation():
    case = Case.from_dict({"boundary": {"topology": "periodic"}, "fluid": {"speed": 1.0},
                           "initial": {"shape": "wave", "wavenumber": 2}})
    g = case.dimensionless()
    EI, M, m = g["EI"], g["M"], g["m"]
    k, U = 4 * np.pi, 1.0
    c = wave_speed(case)
    w = c * k
    assert (m + M) * w**2 - 2 * M * U * k * w + (M * U**2 - EI * k**2) * k**2 == pytest.approx(
        0.0, abs=1e-9 * (m + M) * w**2)
    assert c > 0
    fast = case.with_value("fluid.speed", 50.0).with_value("initial.wavenumber", 1)
    with pytest.raises(ParameterError, match="^initial.wavenumber: this wave is unstable"):
        wave_speed(fast)
    assert wave_speed(case.with_value("wave.speed", 3.0)) == 3.0


def test_system_mapping():
    pytest.importorskip("flexitube.dynamics.system")
    case = Case.from_dict({
        "tube": {"length": 2.0},
        "fluid": {"speed": 3.0, "outlet_pressure": 100.0},
        "boundary": {"start": "pinned", "end": "pinned-sliding"},
        "loads": {"gravity": [0, 0, -9.81], "kelvin_voigt": 0.01, "external_damping": 0.5,
                  "point": [{"s": 1.0, "force": [0, 0, 1.0]}]},
        "initial": {"direction": [0, 0, 1], "normal": [1, 0, 0]},
        "discretisation": {"elements": 10},
    })
    sys = system(case)
    assert sys.n_elements == 10 and float(sys.length) == 2.0
    assert sys.left.kind == "pinned" and sys.right.kind == "pinned-sliding"
    # gravity −z in the laboratory is −x in the simulator's frame (the tube points up)
    np.testing.assert_allclose(np.asarray(sys.gravity), [-9.81, 0, 0], atol=1e-12)
    assert float(sys.outlet_pressure) == 100.0 and float(sys.drag) == 0.5
    assert sys.open_flow and float(sys.inflow.value) == 3.0
    load, moment = sys.loads
    assert load.index == 5 and load.kind == "force"
    np.testing.assert_allclose(np.asarray(load.value), [1.0, 0, 0], atol=1e-12)
    assert moment.kind == "moment" and not np.any(np.asarray(moment.value))


def test_steady_case_drops_the_wave_and_the_mode():
    wave = Case.from_dict({"boundary": {"topology": "periodic"}, "initial": {"shape": "wave"},
                           "wave": {"family": "general", "speed": 8.0}})
    assert steady(wave).initial.shape == "straight" and steady(wave).wave.family == "linear"
    mode = Case.from_dict({"initial": {"shape": "mode", "mode": 3, "perturbation": 0.01}})
    assert steady(mode).initial.shape == "straight" and steady(mode).initial.mode == 1


def test_steady_case_for_the_linear_analysis():
    case = Case.from_dict({"fluid": {"speed": [[0.0, 0.0], [1.0, 4.0]], "ramp_time": 0.5},
                           "loads": {"point": [{"force": [0, 1.0, 0], "start": 0.1,
                                                "stop": 0.2, "ramp_time": 0.05}]}})
    s = steady(case)
    assert s.fluid.speed == 4.0 and s.fluid.ramp_time == 0.0
    p = s.loads.point[0]
    assert (p.start, p.ramp_time, p.stop) == (0.0, 0.0, math.inf) and p.force == (0, 1.0, 0)
