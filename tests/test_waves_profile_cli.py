"""Wave profiles as xarray/netCDF and the ``flexitube waves`` command."""

import json

import numpy as np
import pytest
import typer
import xarray as xr

from flexitube.errors import ParameterError
from flexitube.waves import elastica_wave, hose_tube


def _run(argv):
    """Exit code and stdout of ``flexitube waves ...`` with the CLI's error mapping."""
    import contextlib
    import io

    from flexitube.cli import waves as waves_cli

    app = typer.Typer()
    app.command()(waves_cli.waves)
    app.command("noop")(lambda: None)  # two commands: the first argument names the command
    cmd = typer.main.get_command(app)
    buf = io.StringIO()
    try:
        with contextlib.redirect_stdout(buf):
            rv = cmd.main(args=["waves", *argv], prog_name="flexitube", standalone_mode=False)
    except ParameterError as exc:
        return 2, str(exc)
    except typer.Exit as exc:
        return exc.exit_code, buf.getvalue()
    except Exception as exc:  # click usage errors
        code = getattr(exc, "exit_code", 1)
        return code, str(exc)
    return (rv if isinstance(rv, int) else 0), buf.getvalue()  # click returns Exit's code


def test_profile_to_netcdf_roundtrip(tmp_path):
    w = elastica_wave(
        hose_tube(area_law="constant"), speed=5.0, amplitude=1.0, wavelength=0.5, flow_speed=2.0
    )
    p = w.profile(n=33)
    path = tmp_path / "wave.nc"
    p.to_xarray().to_netcdf(path)
    ds = xr.load_dataset(path)
    assert ds["position"].attrs["units"] == "m" and ds["xi"].attrs["units"] == "m"
    assert ds["pressure"].attrs["units"] == "Pa"
    np.testing.assert_allclose(ds["position"].values, p.position)
    np.testing.assert_allclose(ds["curvature"].values, p.curvature)
    assert ds.attrs["family"] == "a" and ds.attrs["wavelength"] == pytest.approx(0.5)
    assert json.loads(ds.attrs["parameters_json"])["amplitude"] == 1.0


def test_cli_json_plot_and_netcdf(tmp_path):
    png, nc = tmp_path / "w.png", tmp_path / "w.nc"
    code, out = _run(
        [
            "a",
            "--speed",
            "5",
            "--flow-speed",
            "3",
            "--samples",
            "33",
            "--json",
            "--plot",
            str(png),
            "--out",
            str(nc),
        ]
    )
    assert code == 0, out
    s = json.loads(out)
    assert s["family"] == "a" and s["wavelength"] == pytest.approx(0.5)
    assert max(v for v in s["first_integral_variation"].values()) < 1e-10
    assert png.stat().st_size > 1000 and xr.load_dataset(nc)["xi"].size == 33
    code, out = _run(["ring", "--speed", "10", "--samples", "17"])
    assert code == 0 and "family d" in out


@pytest.mark.parametrize(
    "argv,option",
    [
        (["a", "--amplitude", "4"], "--amplitude"),
        (["a", "--a-curvature", "-1e-3"], "--a-curvature"),
        (["x"], "FAMILY"),
        (["a", "--speed", "50"], "--speed"),  # the bending speed sqrt(K/J) of the hose
        (["b", "--samples", "3"], "--samples"),
        (["d", "--speed", "60"], "--speed"),  # no ring beyond the axial speed
        (["a", "--plot", "w.pdf"], "--plot"),
        (["a", "--outer-radius", "0.001"], "--outer-radius"),
        (["elastica", "--wavelength", "inf"], "--wavelength"),
        (["a", "--speed", "inf"], "--speed"),
        (["d", "--flow-speed", "nan"], "--flow-speed"),
    ],
)
def test_cli_bad_input_is_one_line_exit_2(argv, option):
    code, msg = _run(argv)
    assert code == 2
    assert msg.startswith(option) and "\n" not in msg


def test_cli_never_prints_a_non_finite_wave():
    # a finite but absurd speed overflows float64 in the wave's load: exit 1, not inf/NaN output
    code, out = _run(["a", "--speed", "1e300"])
    assert code == 1 and "inf" not in out and "nan" not in out


def test_round_off_profile_is_drawn_flat_and_said_uniform():
    import dataclasses

    from flexitube.waves.plots import is_uniform, plot_profile

    w = elastica_wave(
        hose_tube(area_law="constant"), speed=5.0, amplitude=1.0, wavelength=0.5, flow_speed=2.0,
        pressure=1000.0,
    )
    p = w.profile(n=33)
    noise = 1e-14 * np.sin(np.arange(33.0))  # round-off of a uniform 1 kPa
    flat = dataclasses.replace(p, pressure=1000.0 + 1000.0 * noise)
    assert is_uniform(flat.pressure) and not is_uniform(1000.0 * (1 + 1e-6 * np.arange(3)))
    assert is_uniform(1e-14 * np.arange(3), scale=2000.0)  # zero mean: the Bernoulli constant
    assert not is_uniform([0.0, np.nan])
    import matplotlib.pyplot as plt

    fig = plot_profile(flat)
    ax = fig.axes[2]
    plt.close(fig)
    y = ax.get_lines()[0].get_ydata()
    assert np.ptp(y) == 0 and y[0] == pytest.approx(1.0)  # kPa, drawn flat
    texts = [t.get_text() for t in ax.texts]
    assert any(t.startswith("pressure uniform, p = 1000 Pa") for t in texts), texts
    wavy = dataclasses.replace(p, pressure=1000.0 + 10.0 * np.sin(p.xi))
    fig = plot_profile(wavy)
    ax = fig.axes[2]
    plt.close(fig)
    np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), wavy.pressure / 1e3)
    assert not ax.texts
