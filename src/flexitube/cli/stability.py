"""``flexitube stability ...``: linear stability of straight tubes (issue 2).

Commands (dimensionless Païdoussis groups, validation.md; β ∈ [0, 1], β = 1 being the
massless-wall limit):

* ``critical`` -- critical flow speed u_cr, its kind (flutter/divergence) and frequency ω_cr,
  and every window of restored stability [u_regain, u_lose] up to ``--u-max``;
* ``curve`` -- the neutral curve u_cr(β) by continuation (all branches, folds, envelope).

Model choice: ``--model`` maps to a factory ``(options) -> spectrum(u)`` (:data:`MODELS`), so any
model honouring the contract of :mod:`flexitube.stability.critical` plugs in.  The geometric
model becomes available when :mod:`flexitube.stability.geometric` provides
``cli_spectrum_function(options: dict) -> Callable[[float], ndarray]`` (options: the parsed
values of this command, keys as the option names without dashes, e.g. ``beta``, ``bc``,
``tension``); until then ``--model geometric`` exits with code 2.

Bad input is reported as one line naming the option and its allowed range (exit code 2,
through :func:`flexitube.cli.run`).
"""

from __future__ import annotations

import json
import math

import typer

from flexitube.cli._typer import Command, Group
from flexitube.errors import ParameterError
from flexitube.io.paths import writable_file

app = typer.Typer(help="Linear stability: critical flow speeds, neutral curves, dispersion.",
                  no_args_is_help=True, cls=Group)

_BCS = ("clamped-free", "pinned-pinned", "clamped-clamped", "clamped-pinned")


def _num(name: str, text, lo=None, hi=None, *, lo_open=False, hi_open=False) -> float:
    """Parse a number and check lo ≤ x ≤ hi; ParameterError naming the option and the range."""
    left = "(" if lo_open else "["
    left = "(" if lo is None else left
    right = ")" if hi_open or hi is None else "]"
    rng = f"{left}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{right}"
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise ParameterError(name, f"must be a number in {rng}", text) from None
    bad = not math.isfinite(v)
    if lo is not None:
        bad |= v <= lo if lo_open else v < lo
    if hi is not None:
        bad |= v >= hi if hi_open else v > hi
    if bad:
        raise ParameterError(name, f"must be a number in {rng}", text)
    return v


def _int(name: str, text, lo: int, hi: int) -> int:
    try:
        v = int(str(text))
    except ValueError:
        raise ParameterError(name, f"must be an integer in [{lo}, {hi}]", text) from None
    if not lo <= v <= hi:
        raise ParameterError(name, f"must be an integer in [{lo}, {hi}]", text)
    return v


def _bc(text: str) -> str:
    if text not in _BCS:
        raise ParameterError("--bc", "must be one of " + ", ".join(_BCS), text)
    return text


def _physics(bc, beta, gamma, alpha, sigma, foundation, end_mass, end_spring, tension,
             pressure) -> dict:
    opts = {
        "bc": _bc(bc),
        "beta": _num("--beta", beta, 0, 1),
        "gamma": _num("--gamma", gamma),
        "alpha": _num("--alpha", alpha, 0),
        "sigma": _num("--sigma", sigma, 0),
        "foundation": _num("--foundation", foundation, 0),
        "end_mass": _num("--end-mass", end_mass, 0),
        "end_spring": _num("--end-spring", end_spring, 0),
        "tension": _num("--tension", tension),
        "pressure": _num("--pressure", pressure),
    }
    if not opts["bc"].endswith("-free") and (opts["end_mass"] or opts["end_spring"]):
        raise ParameterError("--end-mass/--end-spring", "only with --bc clamped-free",
                             opts["bc"])
    return opts


def _classical_pipe(opts: dict):
    from flexitube.stability.classical import ClassicalPipe

    keys = ("bc", "beta", "gamma", "alpha", "sigma", "foundation", "tension", "pressure",
            "end_mass", "end_spring")
    return ClassicalPipe(**{k: opts[k] for k in keys})


def _classical_factory(opts: dict):
    from flexitube.stability.classical import ClassicalModel

    model = ClassicalModel(_classical_pipe(opts), opts.get("resolution"), u_max=opts["u_max"])
    opts["resolution"] = model.n
    return model.spectrum


def _geometric_factory(opts: dict):
    try:
        from flexitube.stability import geometric
    except ImportError:
        geometric = None
    factory = getattr(geometric, "cli_spectrum_function", None)
    if factory is None:
        raise ParameterError("--model geometric", "not available yet (use --model classical)")
    return factory(opts)


#: ``--model`` value → factory(options) -> spectrum(u) (see module doc).
MODELS = {"classical": _classical_factory, "geometric": _geometric_factory}

#: help type of the numeric options: they are parsed here (:func:`_num`, :func:`_int`), as text,
#: so that a bad value is reported with the option's allowed range
_FLOAT, _INT = "<float>", "<int>"


def _number(default: str | None, flag: str, help: str, metavar: str = _FLOAT):
    return typer.Option(default, flag, metavar=metavar, help=help)


_OPT = {
    "bc": typer.Option("clamped-free", "--bc",
                       help="Boundary conditions: " + ", ".join(_BCS) + "."),
    "beta": _number("0.2", "--beta", "Mass ratio β = M/(M+m) in [0, 1]."),
    "gamma": _number("0", "--gamma", "Gravity γ (> 0 hanging, < 0 standing)."),
    "alpha": _number("0", "--alpha", "Kelvin–Voigt damping α ≥ 0."),
    "sigma": _number("0", "--sigma", "External viscous damping σ ≥ 0."),
    "foundation": _number("0", "--foundation", "Winkler foundation k ≥ 0."),
    "end_mass": _number("0", "--end-mass", "Free-end point mass μ_e ≥ 0."),
    "end_spring": _number("0", "--end-spring", "Free-end spring k_e ≥ 0."),
    "tension": _number("0", "--tension", "Imposed tension Γ."),
    "pressure": _number("0", "--pressure", "Pressurisation Π."),
    "resolution": _number(None, "--resolution",
                          "Chebyshev degree in [12, 200] (default: automatic).", _INT),
}


@app.command(cls=Command)
def critical(
    bc: str = _OPT["bc"],
    beta: str = _OPT["beta"],
    gamma: str = _OPT["gamma"],
    alpha: str = _OPT["alpha"],
    sigma: str = _OPT["sigma"],
    foundation: str = _OPT["foundation"],
    end_mass: str = _OPT["end_mass"],
    end_spring: str = _OPT["end_spring"],
    tension: str = _OPT["tension"],
    pressure: str = _OPT["pressure"],
    u_max: str = _number("20", "--u-max", "Largest flow speed scanned, > 0."),
    model: str = typer.Option("classical", "--model", help="Model: classical or geometric."),
    resolution: str = _OPT["resolution"],
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
):
    """Critical flow speed, kind and frequency, and every stability window up to --u-max."""
    opts = _physics(bc, beta, gamma, alpha, sigma, foundation, end_mass, end_spring, tension,
                    pressure)
    opts["u_max"] = _num("--u-max", u_max, 0, None, lo_open=True)
    opts["resolution"] = None if resolution is None else _int("--resolution", resolution,
                                                              12, 200)
    if model not in MODELS:
        raise ParameterError("--model", "must be one of " + ", ".join(MODELS), model)
    opts["model"] = model
    spectrum = MODELS[model](opts)

    from flexitube.stability.critical import stability_map

    res = stability_map(spectrum, opts["u_max"], du=0.1)
    out = {
        "u_cr": res.u_cr,
        "omega_cr": res.omega_cr,
        "kind": res.kind,
        "windows": res.windows,
        "u_max": opts["u_max"],
        "model": model,
        "bc": opts["bc"],
        "beta": opts["beta"],
        "resolution": opts.get("resolution"),
    }
    if as_json:
        print(json.dumps(out))
        return
    head = f"{opts['bc']}, beta = {opts['beta']:g} ({model} model)"
    if res.u_cr is None:
        print(f"{head}: stable for 0 <= u <= {opts['u_max']:g}")
        return
    print(f"{head}: {res.kind} at u_cr = {res.u_cr:.8g}, omega_cr = {res.omega_cr:.6g}")
    if res.windows:
        for a, b in res.windows:
            end = f"{b:.8g}" if b is not None else f"u_max = {opts['u_max']:g} (still stable)"
            print(f"  stable again for {a:.8g} < u < {end}")
    else:
        print(f"  no restabilisation up to u_max = {opts['u_max']:g}")


@app.command(cls=Command)
def curve(
    bc: str = _OPT["bc"],
    beta_min: str = _number("0", "--beta-min", "Smallest β, in [0, 1)."),
    beta_max: str = _number("0.95", "--beta-max", "Largest β, in (beta-min, 1]."),
    points: str = _number("191", "--points", "Number of β values, in [2, 10000].", _INT),
    gamma: str = _OPT["gamma"],
    alpha: str = _OPT["alpha"],
    sigma: str = _OPT["sigma"],
    foundation: str = _OPT["foundation"],
    end_mass: str = _OPT["end_mass"],
    end_spring: str = _OPT["end_spring"],
    tension: str = _OPT["tension"],
    pressure: str = _OPT["pressure"],
    u_max: str = _number("22", "--u-max", "Top of the u range, > 0."),
    resolution: str = _OPT["resolution"],
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    plot: str = typer.Option(None, "--plot", metavar="<path>",
                             help="Write the u_cr(β) figure to this PNG file."),
):
    """Neutral curve u_cr(β) by continuation: all branches, folds, envelope and windows."""
    opts = _physics(bc, "0", gamma, alpha, sigma, foundation, end_mass, end_spring, tension,
                    pressure)
    lo = _num("--beta-min", beta_min, 0, 1, hi_open=True)
    hi = _num("--beta-max", beta_max, 0, 1)
    if hi <= lo:
        raise ParameterError("--beta-max", f"must be in ({lo:g}, 1]", beta_max)
    npts = _int("--points", points, 2, 10000)
    umax = _num("--u-max", u_max, 0, None, lo_open=True)
    n = None if resolution is None else _int("--resolution", resolution, 12, 200)
    if plot is not None:
        writable_file(plot, "--plot", (".png",))

    from flexitube.stability.neutral import neutral_curve

    nc = neutral_curve(_classical_pipe(opts), lo, hi, npts, u_max=umax, n=n)
    if plot is not None:
        from flexitube.stability.plots import neutral_plot

        neutral_plot(nc, path=plot)
    if as_json:
        print(json.dumps(nc.to_dict()))
        return
    print(f"neutral curve, {opts['bc']}, beta in [{lo:g}, {hi:g}] ({npts} points), "
          f"u <= {umax:g}: {len(nc.branches)} branches, {len(nc.folds)} folds")
    for b, u in nc.folds:
        print(f"  fold at beta = {b:.6f}, u = {u:.6f}")
    step = max(1, npts // 10)
    for j in range(0, npts, step):
        u = nc.u_cr[j]
        text = "stable" if math.isnan(u) else f"u_cr = {u:.6f} ({nc.kind[j]})"
        wins = "".join(f" [{a:.4f}, {'-' if b is None else f'{b:.4f}'}]"
                       for a, b in nc.windows[j])
        print(f"  beta = {nc.beta[j]:.4f}: {text}" + (f"; windows{wins}" if wins else ""))
    if plot is not None:
        print(f"figure written to {plot}")
