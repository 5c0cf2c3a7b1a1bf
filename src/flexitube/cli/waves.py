"""``flexitube waves FAMILY ...``: exact nonlinear travelling waves (issue 4, docs/theory/waves.md).

The command is the function :func:`waves`; register it with ``app.command()(waves.waves)``.
Bad input raises :class:`flexitube.errors.ParameterError` naming the option; the CLI runner
turns it into exit code 2.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated

import typer

from flexitube.errors import ParameterError, check_range
from flexitube.io.paths import writable_file

FAMILIES = {
    "a": "a",
    "elastica": "a",
    "b": "b",
    "quadrature": "b",
    "c": "c",
    "general": "c",
    "d": "d",
    "ring": "d",
    "helix": "helix",
}

_HELP = (
    "Travelling wave of family a (elastica, constant area), b (area A(kappa), quadrature), "
    "c (extensible/shearable, any area law: shooting), d (sliding/rotating ring) or helix. "
    "Default tube: the rubber garden hose of model.md 7F (water)."
)


def _opt_name(name: str) -> str:
    return "--" + name.replace("_", "-") if not name.startswith("-") else name


def waves(
    family: Annotated[
        str, typer.Argument(help="Family: a|elastica, b|quadrature, c|general, d|ring or helix.")
    ],
    speed: Annotated[float, typer.Option(help="Wave speed c relative to the material, m/s.")] = 0.0,
    amplitude: Annotated[
        float, typer.Option(help="Largest tangent angle theta_max, rad (a, b, c).")
    ] = 1.0,
    wavelength: Annotated[
        float | None,
        typer.Option(help="Period in xi (reference arc length of one wave), m "
                          "(a, b, c; default 0.5)."),
    ] = None,
    load: Annotated[
        float | None, typer.Option(help="Compressive load P, N (instead of wavelength).")
    ] = None,
    flow_speed: Annotated[
        float, typer.Option(help="Fluid speed relative to the wall u0, m/s.")
    ] = 0.0,
    pressure: Annotated[
        float | None,
        typer.Option(help="Gauge pressure p0 at the reference section, Pa (default 0)."),
    ] = None,
    length: Annotated[float, typer.Option(help="Ring: reference length L, m (d).")] = 1.0,
    volume: Annotated[
        float | None, typer.Option(help="Ring: enclosed fluid volume, m^3 (d).")
    ] = None,
    curvature: Annotated[float, typer.Option(help="Helix: body curvature Omega_3, 1/m.")] = 5.0,
    twist: Annotated[float, typer.Option(help="Helix: body twist Omega_1, 1/m.")] = 2.0,
    a_stretch: Annotated[
        float, typer.Option(help="Area law coefficient a_Gamma (dimensionless).")
    ] = 0.0,
    a_curvature: Annotated[float, typer.Option(help="Area law coefficient a_kappa, m^2.")] = 0.0,
    area_law: Annotated[
        str, typer.Option(help="Area law: strain, exponential or constant.")] = "strain",
    inner_radius: Annotated[float, typer.Option(help="Tube inner radius, m.")] = 8e-3,
    outer_radius: Annotated[float, typer.Option(help="Tube outer radius, m.")] = 11e-3,
    youngs_modulus: Annotated[float, typer.Option(help="Young's modulus, Pa.")] = 3e6,
    wall_density: Annotated[float, typer.Option(help="Wall density, kg/m^3.")] = 1200.0,
    fluid_density: Annotated[float, typer.Option(help="Fluid density, kg/m^3.")] = 1000.0,
    samples: Annotated[int, typer.Option(help="Number of samples along xi.")] = 257,
    periods: Annotated[float, typer.Option(help="Number of periods sampled.")] = 1.0,
    json_output: Annotated[bool, typer.Option("--json", help="Print a JSON summary.")] = False,
    plot: Annotated[
        Path | None, typer.Option(help="Write the shape, curvature and pressure figure (PNG).")
    ] = None,
    out: Annotated[Path | None, typer.Option(help="Write the profile as netCDF.")] = None,
) -> None:
    """Compute an exact travelling wave and print, plot or save its profile."""
    from flexitube.waves import (
        elastica_wave,
        general_wave,
        helix_wave,
        hose_tube,
        quadrature_wave,
        ring_wave,
    )

    numbers = {"speed": speed, "amplitude": amplitude, "wavelength": wavelength, "load": load,
               "flow_speed": flow_speed, "pressure": pressure, "length": length,
               "volume": volume, "curvature": curvature, "twist": twist,
               "a_stretch": a_stretch, "a_curvature": a_curvature,
               "inner_radius": inner_radius, "outer_radius": outer_radius,
               "youngs_modulus": youngs_modulus, "wall_density": wall_density,
               "fluid_density": fluid_density, "periods": periods}
    for name, value in numbers.items():
        if value is not None and not math.isfinite(value):
            raise ParameterError(_opt_name(name), "must be a finite number", value)
    fam = FAMILIES.get(family.lower())
    if fam is None:
        raise ParameterError(
            "FAMILY", "one of a, b, c, d (or elastica, quadrature, general, ring) and helix", family
        )
    check_range("--inner-radius", inner_radius, 0.0, None, lo_open=True)
    check_range("--outer-radius", outer_radius, inner_radius, None, lo_open=True)
    check_range("--youngs-modulus", youngs_modulus, 0.0, None, lo_open=True)
    check_range("--wall-density", wall_density, 0.0, None, lo_open=True)
    check_range("--fluid-density", fluid_density, 0.0, None)
    if not 8 <= samples <= 100000:
        raise ParameterError("--samples", "must be in [8, 100000]", samples)
    check_range("--periods", periods, 0.0, 100.0, lo_open=True)
    if area_law not in ("strain", "exponential", "constant"):
        raise ParameterError("--area-law", "one of strain, exponential, constant", area_law)
    if plot is not None:
        writable_file(plot, "--plot", (".png",))
    if out is not None:
        writable_file(out, "--out")
    if fam == "a":
        if a_stretch or a_curvature or area_law == "exponential":
            raise ParameterError(
                "--a-curvature",
                "family a needs a constant area (a_stretch = a_curvature = 0); use family b or c",
                a_curvature or a_stretch,
            )
        area_law = "constant"
    try:
        tube = hose_tube(
            a_stretch=a_stretch,
            a_curvature=a_curvature,
            area_law=area_law,
            inner_radius=inner_radius,
            outer_radius=outer_radius,
            youngs_modulus=youngs_modulus,
            wall_density=wall_density,
            fluid_density=fluid_density,
        )
    except ParameterError as exc:
        raise ParameterError(_opt_name(exc.name), exc.allowed, exc.got) from None
    except ValueError as exc:  # Tube validation (one-line "name: ..." messages)
        name, _, rest = str(exc).partition(":")
        raise ParameterError(_opt_name(name.strip()), rest.strip()) from None
    p0 = 0.0 if pressure is None else pressure
    if wavelength is None and load is None:
        wavelength = 0.5
    try:
        if fam == "a":
            wave = elastica_wave(
                tube,
                speed=speed,
                amplitude=amplitude,
                wavelength=wavelength,
                load=load,
                flow_speed=flow_speed,
                pressure=p0,
            )
        elif fam == "b":
            wave = quadrature_wave(
                tube,
                speed=speed,
                amplitude=amplitude,
                wavelength=wavelength,
                load=load,
                flow_speed=flow_speed,
                pressure=p0,
            )
        elif fam == "c":
            wave = general_wave(
                tube,
                speed=speed,
                amplitude=amplitude,
                wavelength=wavelength,
                load=load,
                flow_speed=flow_speed,
                pressure=p0,
            )
        elif fam == "d":
            if volume is not None and pressure is not None:
                raise ParameterError("--volume", "give either --pressure or --volume", volume)
            wave = ring_wave(
                tube,
                length=length,
                speed=speed,
                flow_speed=flow_speed,
                pressure=None if volume is not None else p0,
                volume=volume,
            )
        else:
            wave = helix_wave(
                tube,
                curvature=curvature,
                twist=twist,
                speed=speed,
                flow_speed=flow_speed,
                pressure=p0,
            )
        profile = wave.profile(n=samples, periods=periods)
    except ParameterError as exc:
        raise type(exc)(_opt_name(exc.name), exc.allowed, exc.got) from None
    summary = profile.summary()
    bad = _first_non_finite(summary)
    if bad is not None:  # e.g. a finite but absurd --speed 1e300: never exit 0 with inf/NaN
        typer.echo(f"flexitube: error: the wave's {bad[0]} is {bad[1]}: these inputs are "
                   "beyond what double precision represents", err=True)
        raise typer.Exit(1)
    if json_output:
        typer.echo(json.dumps(summary, indent=2))
    else:
        _print_summary(summary)
    if plot is not None:
        from flexitube.waves.plots import plot_profile

        plot_profile(profile, plot)
    if out is not None:
        profile.to_xarray().to_netcdf(out)


def _first_non_finite(value, key: str = ""):
    """(key, value) of the first non-finite number in a nested summary, or None."""
    if isinstance(value, dict):
        items = value.items()
    elif isinstance(value, list | tuple):
        items = ((f"{key}[{i}]", v) for i, v in enumerate(value))
    elif (isinstance(value, float) and not math.isfinite(value)) or value in (
            "inf", "-inf", "nan"):  # Profile.summary writes non-finite numbers as text
        return key, value
    else:
        return None
    for k, v in items:
        found = _first_non_finite(v, k if isinstance(value, list | tuple) else str(k))
        if found is not None:
            return found
    return None


def _print_summary(s: dict) -> None:
    fmt = lambda v: f"{v:.6g}" if isinstance(v, float) else str(v)  # noqa: E731
    typer.echo(f"family {s['family']}: travelling wave, speed {fmt(s['speed'])} m/s")
    lines = [
        ("wavelength (xi-period)", s["wavelength"], "m"),
        ("spatial period", s["shift"][0] if s["shift"] else math.nan, "m"),
        ("height", s["height"], "m"),
        ("load N_x", s["load"][0], "N"),
        ("volume flux m0", s["volume_flux"], "m^3/s"),
        ("Bernoulli constant", s["bernoulli"], "Pa"),
        ("curvature range", f"{fmt(s['curvature_min'])} .. {fmt(s['curvature_max'])}", "1/m"),
        ("pressure range", f"{fmt(s['pressure_min'])} .. {fmt(s['pressure_max'])}", "Pa"),
        ("stretch range", f"{fmt(s['stretch_min'])} .. {fmt(s['stretch_max'])}", ""),
    ]
    for name, v, unit in lines:
        typer.echo(f"  {name:24s} {fmt(v)} {unit}")
    var = ", ".join(
        f"{k} {v:.1e}" for k, v in s["first_integral_variation"].items() if isinstance(v, float)
    )
    typer.echo(f"  first integrals (relative variation): {var}")
