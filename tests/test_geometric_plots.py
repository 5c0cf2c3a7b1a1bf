"""Figures of the geometric model: they draw what was computed."""

import numpy as np

from flexitube.stability import plots
from flexitube.stability.dispersion import classical_dispersion, dispersion
from flexitube.stability.geometric import dimensionless_spectrum_function, finite_spectrum
from flexitube.stability.geometric_plots import (
    dispersion_plot,
    mode_shapes_plot,
    threshold_plot,
)
from flexitube.stability.groups import dimensionless_base, dimensionless_tube


def test_dispersion_plot_draws_the_branches(tmp_path):
    tube = dimensionless_tube(0.5, shear=1.0, axial=1e3, rotary_inertia=0.1)
    k = np.geomspace(0.01, 10, 30)
    d = dispersion(tube, dimensionless_base(0.5, 0.3), k)
    fig = dispersion_plot(d, classical_dispersion(k, 0.3, 0.5), path=tmp_path / "d.png")
    growth_line = fig.axes[0].lines[0]
    np.testing.assert_allclose(growth_line.get_ydata(), np.maximum(d.omega[:, 0].imag, 0))
    assert (tmp_path / "d.png").stat().st_size > 1000


def test_argand_and_mode_shapes_of_the_geometric_model(tmp_path):
    spec = dimensionless_spectrum_function(0.2, "clamped-free", shear=3.6e3, axial=2e4,
                                           rotary_inertia=2.4e-5, resolution=24,
                                           blocks=["transverse"])
    u = np.linspace(0, 7, 8)
    fig = plots.argand(spec, u, count=3, path=tmp_path / "a.png")
    w = plots.track_modes(spec, u, 3)
    pts = fig.axes[0].collections[0].get_offsets()
    np.testing.assert_allclose(pts[:, 1], w[:, 0].imag)
    sp = finite_spectrum(dimensionless_tube(0.2, shear=3.6e3, axial=2e4,
                                            rotary_inertia=2.4e-5), 1.0,
                         dimensionless_base(0.2, 3.0), resolution=24, modes=True)
    fig = mode_shapes_plot(sp, count=2, path=tmp_path / "m.png")
    y = fig.axes[0].lines[0].get_ydata()
    assert abs(y[0]) < 1e-8 and np.max(np.abs(y)) <= 1 + 1e-9  # clamped, normalised
    fig = threshold_plot([1, 2], {"a": np.array([3.0, 4.0])}, xlabel="x", reference=3.5)
    assert fig.axes[0].lines[0].get_ydata().tolist() == [3.0, 4.0]
