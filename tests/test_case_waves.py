"""Exact travelling waves in case files (``initial.shape = "wave"`` with an exact ``[wave]``):
the initial state is the wave of flexitube.waves sampled at the nodes and elements, and a
short run translates at c without changing shape (docs/theory/waves.md §5).

The wave: family c (``box_wave``: the amplitude whose spatial period equals the tube's
reference length), the rubber hose with water, c = 8 m/s, one wave of Λ = 0.5 m on 16
elements; the tube is placed along +z with its waves in the z–x plane, so the comparison
goes through the laboratory frame. Half a period T/2 = Λ/(2c) in 16 implicit-midpoint steps.
Tolerances: the sampled state is the wave to round-off; the discrete wave differs from the
continuous one by O(Δs², Δt²) — at N = 32 per wave the shape error after one period is
~1e-3 for θ_max ≈ 0.55 (docs/theory/waves.md §5), so at N = 16, θ_max = 0.27, half a period,
a few 1e-4, and the speed, a phase drift of that order over cT/2 = Λ/2, is c to < 1e-2.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("flexitube.dynamics")

from flexitube.case import Case  # noqa: E402
from flexitube.case.build import Placement, initial_state, system  # noqa: E402
from flexitube.case.travelling import exact_wave  # noqa: E402
from flexitube.cli import run  # noqa: E402
from flexitube.io import load  # noqa: E402
from flexitube.waves.initial_state import sample_wave  # noqa: E402

C, LAM, N = 8.0, 0.5, 16
T = LAM / C

CASE = f"""\
title = "box-fitting wave"
[tube]
length = {LAM}
[fluid]
speed = 1.0
[boundary]
topology = "periodic"
[initial]
shape = "wave"
origin = [0.1, 0.2, 0.3]
direction = [0.0, 0.0, 1.0]
normal = [1.0, 0.0, 0.0]
[wave]
family = "general"
speed = {C}
[discretisation]
elements = {N}
[integrator]
time_step = {T / 32!r}
[run]
duration = {T / 2!r}
[output]
every = {T / 16!r}
"""


def quat_matrix(q):
    w, x, y, z = np.moveaxis(np.asarray(q), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


@pytest.fixture(scope="module")
def wave_run(tmp_path_factory):
    """The case, its exact wave, the sampled wave and the results of `flexitube run`."""
    mp = pytest.MonkeyPatch()
    mp.setenv("FLEXITUBE_CACHE_DIR", "")
    tmp = tmp_path_factory.mktemp("wave")
    path = tmp / "wave.toml"
    path.write_text(CASE)
    case = Case.from_toml(path)
    wave = exact_wave(case)
    assert abs(wave.wavelength - LAM) < 1e-9 and abs(wave.shift[0] - LAM) < 1e-9
    code = run(["run", str(path), "--out", str(tmp / "out"), "--quiet"])
    mp.undo()
    assert code == 0
    return case, wave, sample_wave(wave, N), load(tmp / "out")


def test_initial_state_is_the_sampled_wave(wave_run):
    case, wave, st, ds = wave_run
    place = Placement.of(case)
    R = place.R
    np.testing.assert_allclose(R[:, 0], [0, 0, 1])  # the tube along +z, the wave in z–x
    np.testing.assert_allclose(R[:, 1], [1, 0, 0])
    first = ds.isel(time=0)
    scale = np.abs(st.velocity).max()
    np.testing.assert_allclose(first["position"].values, place.origin + st.position @ R.T,
                               rtol=0, atol=1e-13)
    np.testing.assert_allclose(first["velocity"].values, st.velocity @ R.T, rtol=0,
                               atol=1e-10 * scale)
    np.testing.assert_allclose(quat_matrix(first["quaternion"].values),
                               R[None] @ quat_matrix(st.quaternion), rtol=0, atol=1e-13)
    np.testing.assert_allclose(first["angular_velocity"].values, st.angular_velocity,
                               rtol=0, atol=1e-9 * np.abs(st.angular_velocity).max())
    # the fluid: the mean node flux is the wave's (the free flux of a periodic tube); its
    # variation along the tube (0.2 % of the mean) comes from the simulator's discrete
    # continuity with the wall velocities: the wave's Q u = m0 + c Q to O(Δs²) (the
    # difference is 0.85 of the variation at N = 16, 0.21 at N = 32)
    flux = first["volume_flux"].values
    assert np.mean(flux) == pytest.approx(np.mean(st.flux), rel=1e-12)
    assert np.abs(flux - st.flux).max() < 2 * np.ptp(st.flux) < 5e-3 * np.mean(st.flux)


def test_short_run_translates_at_the_wave_speed(wave_run, capsys):
    case, wave, st, ds = wave_run
    a = ds.attrs
    assert a["status"] == "completed" and ds.sizes["time"] == 9
    assert a["wave_family"] == "general" and a["wave_speed_m_s"] == C
    assert a["wave_speed_measured_m_s"] == pytest.approx(C, rel=1e-2)
    assert 0 < a["wave_shape_error"] < 1e-3 and a["wave_shape_error_max"] >= a[
        "wave_shape_error"]
    assert a["summary_kind"] == "travelling"
    assert a["summary_frequency_hz"] == pytest.approx(C / LAM)
    assert a["summary"].startswith("travelling wave (general, exact): keeps its shape, "
                                   "moving at ")
    # the shape after T/2 is the initial one slid by half a wave along the material
    place = Placement.of(case)
    end = (ds["position"].values[-1] - place.origin) @ place.R
    half = st.position[np.arange(N) - N // 2] + (np.arange(N) < N // 2)[:, None] * [-LAM, 0, 0]
    assert np.abs(end - half).max() < 1e-3 * LAM
    # the run is not a standing or linear wave: at rest it would stay where it started
    assert np.abs(end - st.position).max() > 0.05 * LAM


def test_ring_initial_state_is_the_sampled_ring():
    from flexitube.dynamics.state import project_velocity

    case = Case.from_dict({
        "tube": {"natural_curvature": [0.0, 0.0, 2 * np.pi]},
        "fluid": {"speed": 1.0}, "boundary": {"topology": "ring"},
        "initial": {"shape": "wave"}, "wave": {"family": "ring", "speed": 3.0},
        "discretisation": {"elements": 8},
    })
    wave = exact_wave(case)
    st = sample_wave(wave, 8, topology="ring")
    assert wave.parameters["stretch"] > 1  # stretched by the sliding tension
    sys = system(case, wave=wave)
    state = initial_state(case, sys, wave=wave)
    np.testing.assert_allclose(np.asarray(state.config.r), st.position, atol=1e-14)
    np.testing.assert_allclose(quat_matrix(np.asarray(state.config.q)),
                               quat_matrix(st.quaternion), atol=1e-14)
    v, _ = project_velocity(sys, state.config, state.momentum, state.t)
    np.testing.assert_allclose(np.asarray(v.r), st.velocity, atol=1e-10 * C)
    np.testing.assert_allclose(np.asarray(v.chi), st.flux, rtol=1e-9)


@pytest.mark.parametrize("wave", [
    {"family": "elastica", "speed": 8.0, "amplitude": 0.3},
    {"family": "general", "speed": 8.0, "amplitude": 0.3},
])
def test_waves_of_any_spatial_period_fit_the_periodic_tube(wave):
    # the periodic tube takes the wave's own period vector: n·(R(L/n) − R(0)), shorter than
    # L for these waves (inextensible elastica; general wave with a given amplitude), and the
    # sampled state closes on it (node N would be node 0 shifted by the period)
    head, tail = CASE.split("[wave]")
    text = head + "[wave]\n" + "\n".join(
        f"{k} = {v!r}".replace("'", '"') for k, v in wave.items()) + "\n"
    text += tail[tail.index("[discretisation]"):]
    case = Case.from_string(text)
    w = exact_wave(case)
    sys = system(case, wave=w)
    D = np.asarray(sys.period_vector)
    span = case.initial.wavenumber * float(np.hypot(*np.asarray(w.shift)[:2]))
    assert abs(np.linalg.norm(D) - span) < 1e-12 * LAM
    assert np.linalg.norm(D) < (1 - 1e-3) * LAM  # shorter in space than along the tube
    # along the axis e_x of the simulator frame (the placement maps it to initial.direction)
    np.testing.assert_allclose(D / np.linalg.norm(D), [1.0, 0.0, 0.0], atol=1e-12)
    state = initial_state(case, sys, wave=w)
    r = np.asarray(state.config.r)
    chords = np.diff(np.vstack([r, r[:1] + D]), axis=0)
    st = sample_wave(w, N, topology="periodic")
    np.testing.assert_allclose(np.linalg.norm(chords, axis=1),
                               np.linalg.norm(np.diff(np.vstack([st.position, st.position[:1]
                                                                 + st.period_vector]),
                                                      axis=0), axis=1), rtol=1e-12)


def test_general_wave_that_cannot_fit_is_refused(tmp_path, capsys):
    # without amplitude, the general wave must have the spatial period L: impossible when the
    # sliding tension at this speed does not stretch the tube
    text = CASE.replace(f"speed = {C}", "speed = 1.0")
    path = tmp_path / "c.toml"
    path.write_text(text)
    assert run(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert __import__("re").match(r"^flexitube: error: wave.speed: no such wave", err), err
