"""Run summary: the tip-motion analysis on synthetic signals with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from flexitube.viz.motion import analyse_motion, monitored_node

T = np.linspace(0.0, 10.0, 2001)  # 200 samples per second
F = 3.2  # Hz
W = 2 * np.pi * F


def stuart_landau(t, a0, af, sigma):
    """Envelope growing at rate σ from a₀ and saturating at a_f (closed form)."""
    return af / np.sqrt(1 + (af**2 / a0**2 - 1) * np.exp(-2 * sigma * t))


def test_limit_cycle_flutter_frequency_and_amplitude():
    y = stuart_landau(T, 1e-3, 0.1, 1.5) * np.sin(W * T)
    s = analyse_motion(T, y)
    assert s.kind == "fluttering" and "limit cycle" in s.message
    assert s.frequency == pytest.approx(F, rel=5e-3)
    assert s.amplitude == pytest.approx(0.1, rel=1e-2)
    assert f"{F:.3g} Hz" in s.message


def test_growing_flutter_rate():
    s = analyse_motion(T, 1e-4 * np.exp(0.4 * T) * np.sin(W * T))
    assert s.kind == "fluttering" and "growing" in s.message
    assert s.growth_rate == pytest.approx(0.4, rel=0.05)


def test_decaying_oscillation_is_stable():
    s = analyse_motion(T, 1e-2 * np.exp(-0.5 * T) * np.sin(W * T + 0.3))
    assert s.kind == "stable"
    assert s.growth_rate == pytest.approx(-0.5, rel=0.05)
    assert s.frequency == pytest.approx(F, rel=5e-3)


def test_neutral_oscillation_and_whirl_in_two_planes():
    s = analyse_motion(T, 2e-3 * np.sin(W * T))
    assert s.kind == "oscillating" and s.amplitude == pytest.approx(2e-3, rel=1e-3)
    whirl = np.stack([0.07 * np.cos(W * T), 0.07 * np.sin(W * T), 0 * T], axis=1)
    s = analyse_motion(T, whirl)
    assert s.amplitude == pytest.approx(0.07, rel=1e-3)
    assert s.frequency == pytest.approx(F, rel=5e-3)


def test_static_divergence():
    # logistic growth from 0.1 mm to a buckled deflection of 5 cm, with a small ripple
    y = 0.05 / (1 + (0.05 / 1e-4 - 1) * np.exp(-3 * T))
    s = analyse_motion(T, np.stack([0 * T, y, 0 * T], axis=1))
    assert s.kind == "diverged" and s.deflection == pytest.approx(0.05, rel=1e-3)
    assert "settled" in s.message
    s = analyse_motion(T, 1e-4 * np.exp(0.8 * T))
    assert s.kind == "diverged" and "still growing" in s.message


def test_rest_blow_up_and_failure():
    assert analyse_motion(T, 1e-14 * np.sin(37 * T)).kind == "stable"
    assert analyse_motion(T, np.full_like(T, 1e-4)).kind == "stable"
    blown = analyse_motion(T, np.exp(T), length=1.0)
    assert blown.kind == "diverged" and "100 L" in blown.message
    y = np.sin(W * T)
    y[1500] = np.nan
    failed = analyse_motion(T, y)
    assert failed.kind == "failed" and "t = 7.5 s" in failed.message


def test_monitored_node_is_the_one_moving_most():
    pos = np.zeros((5, 4, 3))
    pos[:, 2, 1] = np.arange(5) * 1e-3
    pos[:, 3, 1] = np.arange(5) * 2e-3
    assert monitored_node(pos) == 3


def test_too_slow_to_classify():
    s = analyse_motion(T, 1e-3 * np.cos(2 * np.pi * 0.15 * T))  # 1.5 periods in the run
    assert s.kind == "oscillating" and "run longer" in s.message
    assert s.frequency == pytest.approx(0.15, rel=0.1)


def test_beating_modes_are_irregular_not_decaying():
    rng = np.random.default_rng(0)
    y = sum(rng.uniform(0.5, 1.0) * np.sin(2 * np.pi * f * T + rng.uniform(0, 6))
            for f in (3.2, 4.1, 7.7, 11.3)) * 1e-3
    s = analyse_motion(T, y)
    assert s.kind == "oscillating" and "irregularly" in s.message


def test_a_decayed_motion_with_a_fast_remainder_is_stable():
    # a tube below its critical speed sampled at 50 Hz: the 1 mm start (2 Hz, decaying at
    # 3 1/s) dies away and a 16 Hz remainder of 1e-7 m (3 states per period) is left; the
    # motion is over, however poorly the frames resolve what is left of it
    t = np.arange(0.0, 15.0, 0.02)
    y = 1e-3 * np.exp(-3.0 * t) * np.sin(2 * np.pi * 2.0 * t) + 1e-7 * np.sin(
        2 * np.pi * 16.0 * t)
    s = analyse_motion(t, y)
    assert s.kind == "stable" and s.message.startswith("stable: the motion decayed from")
    assert s.amplitude == pytest.approx(1e-7, rel=0.2) and s.frequency is None
    # the remainder in another direction than the start's motion (the flagship hose's)
    d = np.stack([y - 1e-7 * np.sin(2 * np.pi * 16.0 * t),
                  1e-7 * np.sin(2 * np.pi * 16.0 * t)], axis=1)
    assert analyse_motion(t, d).kind == "stable"
    # without the decay the same remainder is unresolved, as below
    assert analyse_motion(t, 1e-7 * np.sin(2 * np.pi * 16.0 * t)).kind == "unresolved"


def test_motion_faster_than_the_frames_is_unresolved():
    # 45 Hz sampled at 100 Hz: 2.2 states per period, near the frames' Nyquist limit, where
    # a faster motion (55 Hz, 145 Hz, …) would look the same: no verdict on it
    t = np.arange(0.0, 2.0, 0.01)
    s = analyse_motion(t, 1e-3 * np.sin(2 * np.pi * 45.0 * t))
    assert s.kind == "unresolved" and "save more often" in s.message
    assert s.frequency == pytest.approx(45.0, rel=0.05) and s.growth_rate is None
    # the same motion sampled at 1 kHz (22 states per period) is analysed as usual
    t = np.arange(0.0, 2.0, 0.001)
    s = analyse_motion(t, 1e-3 * np.sin(2 * np.pi * 45.0 * t))
    assert s.kind == "oscillating" and s.frequency == pytest.approx(45.0, rel=5e-3)


def test_the_amplitude_names_the_times_it_is_measured_over():
    """A decaying swing (0.45 m at the start) is summarised by its amplitude in the final
    window, and the message says which times that is: here the last quarter of 10 s."""
    y = 0.45 * np.exp(-0.5 * T) * np.cos(W * T)
    s = analyse_motion(T, y)
    assert s.kind == "stable" and s.window == (7.5, 10.0)
    # half the peak-to-peak range after t = 7.5 s, not the 0.45 m of the start
    assert s.amplitude == pytest.approx(0.45 * np.exp(-0.5 * 7.5), rel=0.1)
    assert f"amplitude {s.amplitude:.3g} m over t = 7.5 to 10 s" in s.message
    cycle = analyse_motion(T, stuart_landau(T, 1e-3, 0.1, 1.5) * np.sin(W * T))
    assert cycle.message.endswith("m over t = 7.5 to 10 s (limit cycle)"), cycle.message
