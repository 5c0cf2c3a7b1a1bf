"""Validation section: linear stability of the geometric model (computed live).

References: model.md §4.9 (relation (T2) solved independently), closed forms derived by hand
in docs/theory/geometric.md, and the classical Gregory–Païdoussis solver for the classical
limit (validation.md §2–3).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from flexitube.stability import dispersion as D
from flexitube.stability.classical import ClassicalModel, ClassicalPipe
from flexitube.stability.critical import margin, stability_map
from flexitube.stability.geometric import FiniteTube, dimensionless_spectrum_function
from flexitube.stability.groups import dimensionless_base, dimensionless_tube
from flexitube.stability.linearisation import BaseState


def _row(name, computed, reference, source):
    err = abs(computed - reference) / max(abs(reference), 1e-300)
    return f"| {name} | {computed:.8g} | {reference:.8g} | {err:.1e} | {source} |"


def _limit(bc, beta):
    """Classical limit by Richardson extrapolation in 1/σ_s (σ_s = 1e4, 2e4, 4e4)."""
    ref = stability_map(ClassicalModel(ClassicalPipe(bc=bc, beta=beta), u_max=12).spectrum,
                        12.0, du=0.1)
    us = []
    for sigma in (1e4, 2e4, 4e4):
        spec = dimensionless_spectrum_function(beta, bc, shear=sigma, axial=sigma,
                                               rotary_inertia=0.0, resolution=30,
                                               blocks=["transverse"])
        us.append(brentq(lambda u, f=spec: margin(f(u)), 0.9 * ref.u_cr, 1.1 * ref.u_cr,
                         xtol=1e-12))
    return (8 * us[2] - 6 * us[1] + us[0]) / 3, ref.u_cr


def section() -> str:
    rows = []
    beta, j = 0.5, 0.1
    tube = dimensionless_tube(beta, shear=1.0, axial=1e3, rotary_inertia=j)
    cases = [
        ("ũ = 0.3", tube, 0.3, 0.0, 0.022785, 0.15287, 0.21756),
        ("ũ = 1.0", tube, 1.0, 0.0, 0.296961, 0.65745, 1.02529),
        ("ũ = 0.3, π̃ = 0.05", tube, 0.3, 0.05, 0.048681, 0.22648, 0.32472),
        ("ũ = 0.3, κ̃ = 2", dimensionless_tube(beta, shear=1.0, axial=1e3, rotary_inertia=j,
                                               a_stretch=-1.0, a_curvature=-0.5), 0.3, 1.0,
         0.016102, 0.10800, 0.15367),
    ]
    for label, t, ut, p0, g, kg, edge in cases:
        (band,) = D.unstable_bands(t, dimensionless_base(beta, ut, pressure=p0))
        rows.append(_row(f"max growth, {label}", band.max_growth, g, "model.md §4.9"))
        rows.append(_row(f"k at max growth, {label}", band.k_max_growth, kg, "model.md §4.9"))
        rows.append(_row(f"band edge, {label}", band.k_high, edge, "model.md §4.9"))
    for b, ref in ((0.2, 1.1180), (0.5, 1.4142), (0.8, 2.2361)):
        t = dimensionless_tube(b, shear=1.0, axial=1e3, rotary_inertia=j)
        u0 = D.well_posedness_threshold(t, dimensionless_base(b, 0.0))
        rows.append(_row(f"shear ill-posedness ũ_c, β = {b}", u0 * math.sqrt(b), ref,
                         "model.md §4.9"))
    c = D.characteristic_speeds(tube, dimensionless_base(beta, 0.3))
    refs = (-math.sqrt(10), -0.7651, 1.1894, math.sqrt(10))
    for got, ref in zip(np.sort(c.real), refs, strict=True):
        rows.append(_row("characteristic speed, ũ = 0.3", got, ref, "model.md §4.4/4.9"))
    # finite tube: closed forms (docs/theory/geometric.md §4)
    soft = dimensionless_tube(0.4, shear=8.0, axial=50.0, rotary_inertia=0.02, a_stretch=-0.8)
    w = np.sort(np.abs(FiniteTube(soft, 1.0, blocks=["longitudinal"]).physical_omega(
        BaseState())))[::2][0]
    rows.append(_row("axial ω₁, fluid added mass M a_Γ², clamped–free", w,
                     math.pi / 2 * math.sqrt(50.0 / (0.6 + 0.4 * 0.64)), "closed form §4.3"))
    spec = dimensionless_spectrum_function(0.483, "clamped-free", resolution=24,
                                           blocks=["longitudinal"], shear=3.6e3, axial=2.16e4,
                                           rotary_inertia=2.4e-5, a_stretch=-1.0)
    ud = stability_map(spec, 180.0, du=5.0).u_cr
    rows.append(_row("axial divergence u_d, a_Γ = −1, σ_a = 2.16e4", ud, math.sqrt(2.16e4),
                     "closed form §4.3"))
    for bc, b in (("clamped-free", 0.1), ("clamped-free", 0.2), ("clamped-free", 0.5),
                  ("pinned-pinned", 0.1), ("clamped-clamped", 0.1), ("clamped-pinned", 0.1)):
        got, ref = _limit(bc, b)
        rows.append(_row(f"classical limit u_cr, {bc}, β = {b}", got, ref,
                         "classical solver (part 1)"))
    head = [
        "## Geometric model, linear stability",
        "",
        "Infinite tube in the units of model.md §4.3 (β = 0.5, j = 0.1 unless stated); finite",
        "tubes in Païdoussis units. The classical limit is the Richardson extrapolation",
        "σ_s → ∞ of the geometric model (σ_s = 10⁴, 2·10⁴, 4·10⁴; j = 0), compared with the",
        "classical collocation solver.",
        "",
        "| quantity | computed | reference | rel. error | reference source |",
        "|---|---|---|---|---|",
    ]
    return "\n".join(head + rows) + "\n"


if __name__ == "__main__":
    print(section())
