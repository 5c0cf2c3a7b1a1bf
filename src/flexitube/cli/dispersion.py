"""``flexitube stability dispersion``: dispersion relation of an infinite straight tube.

Dimensionless with a reference length L (the groups of ``stability critical``): wavenumber
k L, flow speed u = U L (M/EI)^{1/2}, frequency ω L² ((M+m)/EI)^{1/2}; perturbations
∝ exp(i(kξ − ωτ)), growth rate = Im ω. ``--shear 1`` gives the units of model.md §4.3 (T2)
(L = ℓ = (EI/k'GA)^{1/2}).
"""

from __future__ import annotations

import json
import math

import numpy as np
import typer

from flexitube.cli.stability import _INT, _number
from flexitube.errors import ParameterError, check_range
from flexitube.io.paths import writable_file

_BLOCKS = ("transverse", "longitudinal", "torsion")


def _num(name, text, lo=None, hi=None, **kw) -> float:
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise ParameterError(name, "must be a number", text) from None
    v = check_range(name, v, lo, hi, **kw)
    if not math.isfinite(v):
        raise ParameterError(name, "must be finite", text)
    return v


def dispersion(
    beta: str = _number("0.5", "--beta", "Mass ratio β = M/(M+m) in (0, 1)."),
    u: str = _number("1", "--u", "Flow speed u ≥ 0."),
    model: str = typer.Option("geometric", "--model", help="Model: geometric or classical."),
    shear: str = _number("3600", "--shear", "Shear group k'GA L²/EI > 0."),
    axial: str = _number("21600", "--axial", "Axial group EA L²/EI > 0."),
    rotary_inertia: str = _number("2.4e-5", "--rotary-inertia",
                                  "Rotary inertia j = I/((m+M)L²) ≥ 0."),
    a_stretch: str = _number("0", "--a-stretch", "Cross-section coefficient a_Γ."),
    a_curvature: str = _number("0", "--a-curvature", "Cross-section coefficient a_κ/L²."),
    pressure: str = _number("0", "--pressure", "Base pressure Π = p A L²/EI."),
    tension: str = _number("0", "--tension", "Wall tension Γ = T L²/EI."),
    block: str = typer.Option("transverse", "--block",
                              help="Perturbation block: " + ", ".join(_BLOCKS) + "."),
    k_min: str = _number("0.01", "--k-min", "Smallest wavenumber k L > 0."),
    k_max: str = _number("100", "--k-max", "Largest wavenumber k L > k-min."),
    points: str = _number("200", "--points", "Number of wavenumbers in [2, 10000].", _INT),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    plot: str = typer.Option(None, "--plot", metavar="<path>",
                             help="Write a PNG figure to this file."),
):
    """Branches ω(k), unstable band, maximal growth, phase/group and characteristic speeds."""
    from flexitube.stability import dispersion as D
    from flexitube.stability.groups import dimensionless_base, dimensionless_tube

    b = _num("--beta", beta, 0.0, 1.0, lo_open=True, hi_open=True)
    uu = _num("--u", u, 0.0, 1e3)  # beyond, k⁴ − (1 − β) u² k² overflows at the k range's top
    kmin = _num("--k-min", k_min, 0.0, lo_open=True)
    kmax = _num("--k-max", k_max, kmin, 1e4, lo_open=True)
    try:
        npts = int(points)
    except ValueError:
        raise ParameterError("--points", "must be an integer in [2, 10000]", points) from None
    if not 2 <= npts <= 10000:
        raise ParameterError("--points", "must be an integer in [2, 10000]", points)
    if model not in ("geometric", "classical"):
        raise ParameterError("--model", "must be one of geometric, classical", model)
    if block not in _BLOCKS:
        raise ParameterError("--block", "must be one of " + ", ".join(_BLOCKS), block)
    if plot:
        writable_file(plot, "--plot", (".png", ".pdf", ".svg"))
    k = np.geomspace(kmin, kmax, npts)
    out: dict = {"model": model, "beta": b, "u": uu, "block": block,
                 "convention": "exp(i(k xi - omega tau)); growth rate = Im omega"}
    classical = D.classical_dispersion(k, uu, b)
    if model == "classical":
        if block != "transverse":
            raise ParameterError("--block", "the classical model has only 'transverse'", block)
        omega = classical
        band_hi = uu * math.sqrt(1 - b)
        out["unstable_bands"] = [[0.0, band_hi]] if uu > 0 else []
        out["max_growth"] = (1 - b) * uu**2 / 2
        out["k_max_growth"] = uu * math.sqrt((1 - b) / 2)
        out["characteristic_speeds"] = None  # unbounded: ω/k ~ ±k
        group = np.gradient(omega.real, k, axis=0)
        disp = None
    else:
        tube = dimensionless_tube(
            b, shear=_num("--shear", shear, 0.0, lo_open=True),
            axial=_num("--axial", axial, 0.0, lo_open=True),
            rotary_inertia=_num("--rotary-inertia", rotary_inertia, 0.0),
            a_stretch=_num("--a-stretch", a_stretch), a_curvature=_num("--a-curvature",
                                                                       a_curvature))
        base = dimensionless_base(b, uu, pressure=_num("--pressure", pressure),
                                  tension=_num("--tension", tension))
        disp = D.dispersion(tube, base, k, block=block)
        omega, group = disp.omega, disp.group_speed
        bands = D.unstable_bands(tube, base, block=block, k_max=kmax)
        out["unstable_bands"] = [[bd.k_low, bd.k_high] for bd in bands]
        best = max(bands, key=lambda bd: bd.max_growth, default=None)
        out["max_growth"] = None if best is None else best.max_growth
        out["k_max_growth"] = None if best is None else best.k_max_growth
        c = D.characteristic_speeds(tube, base, block=block)
        out["characteristic_speeds"] = [[float(z.real), float(z.imag)] for z in c]
        out["well_posed"] = D.is_well_posed(tube, base, block=block)
        thr = D.well_posedness_threshold(tube, dimensionless_base(b, 0.0, pressure=float(
            pressure), tension=float(tension)), block=block)
        # reference speed u₀ → Païdoussis u = u₀ β^{1/2}
        out["u_ill_posed"] = None if thr is None else thr * math.sqrt(b)
    out["k"] = k.tolist()
    out["omega"] = [[[float(w.real), float(w.imag)] for w in row] for row in omega]
    out["group_speed"] = np.asarray(group).real.tolist()
    if plot:
        from flexitube.stability.dispersion import Dispersion
        from flexitube.stability.geometric_plots import dispersion_plot

        d = disp or Dispersion("transverse", k, classical, np.asarray(group).real)
        dispersion_plot(d, classical if model == "geometric" and block == "transverse"
                        else None, title=f"{model}, β = {b:g}, u = {uu:g}",
                        k_label="k L", path=plot)
    if as_json:
        print(json.dumps(out))
        return
    print(f"{model} model, {block} waves, beta = {b:g}, u = {uu:g}")
    if out["unstable_bands"]:
        for lo, hi in out["unstable_bands"]:
            print(f"  unstable for {lo:.6g} < k L < {hi:.6g}")
        print(f"  maximal growth {out['max_growth']:.6g} at k L = {out['k_max_growth']:.6g}")
    else:
        print("  no unstable wavenumber in the range")
    if out.get("characteristic_speeds"):
        cs = ", ".join(f"{a:.5g}" + (f"{b_:+.3g}i" if abs(b_) > 1e-9 * (1 + abs(a)) else "")
                       for a, b_ in out["characteristic_speeds"])
        print(f"  characteristic speeds (k → ∞): {cs}")
        state = "well-posed" if out["well_posed"] else "ILL-POSED (all short waves grow)"
        print(f"  {state}; short waves become ill-posed at u = {out['u_ill_posed']}")
    if plot:
        print(f"  figure written to {plot}")
