"""Stability figures: each function returns a Figure and writes a valid PNG."""

import numpy as np

from flexitube.stability.classical import ClassicalPipe
from flexitube.stability.neutral import neutral_curve
from flexitube.stability.plots import argand, mode_shapes, neutral_plot, omega_curves, track_modes

PNG = b"\x89PNG\r\n\x1a\n"


def test_track_modes_continuous():
    u = np.linspace(0, 6, 61)
    w = track_modes(ClassicalPipe(beta=0.2), u, count=3)
    assert w.shape == (61, 3)
    # the tracked second mode crosses Im ω = 0 near u_cr = 5.59
    im = w[1:, 1].imag  # u > 0 (at u = 0 every mode is exactly neutral)
    k = np.nonzero(np.diff(np.sign(im)))[0] + 1
    assert len(k) == 1 and 5.5 <= u[k[0]] <= 5.6


def test_figures_written(tmp_path):
    pipe = ClassicalPipe(beta=0.2)
    u = np.linspace(0, 7, 36)
    for name, fig in {
        "argand": argand(pipe, u, path=tmp_path / "argand.png"),
        "omega": omega_curves(pipe, u, path=tmp_path / "omega.png"),
        "modes": mode_shapes(pipe, 5.5914, path=tmp_path / "modes.png"),
        "curve": neutral_plot(neutral_curve(ClassicalPipe(), 0.0, 0.95, 12),
                              path=tmp_path / "curve.png"),
    }.items():
        assert fig.axes, name
        data = (tmp_path / f"{name}.png").read_bytes()
        assert data[:8] == PNG and len(data) > 5000
