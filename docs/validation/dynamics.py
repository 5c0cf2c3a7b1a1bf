"""Validation section: the nonlinear discrete model (flexitube.dynamics), computed live.

References: validation.md §1 (beam frequencies), §3 (cantilever flutter), §2 (supported
pipes), §5 (large-deflection elastica), §6 / model.md §4.3 (periodic tube dispersion).
"""

from __future__ import annotations

import numpy as np


def _row(name, computed, reference, source):
    err = abs(computed - reference) / max(abs(reference), 1e-300)
    return f"| {name} | {computed:.6g} | {reference:.6g} | {err:.1e} | {source} |"


def section() -> str:
    from flexitube.dynamics import (
        Inflow,
        critical_parameter,
        equilibrium,
        initial_state,
        linearise,
        modes,
        point_force,
        tube_system,
    )
    from flexitube.model import ConstantArea, Tube

    rows = []
    rod = Tube.create(bending_stiffness=1.0, shear_stiffness=1e7, mass_per_length=1.0,
                      rotary_inertia=1e-6)
    vals = {}
    for N in (16, 32):
        s = tube_system(rod, 1.0, N, loads=[point_force(-1, [0.0, 0.0, -1.0])])
        r = np.asarray(equilibrium(s, steps=2).state.config.r[-1])
        vals[N] = (-r[2], 1 - r[0])
    rows.append(_row("tip deflection / L, P L²/EI = 1 (N = 32)", vals[32][0], 0.30172,
                     "validation.md §5"))
    rows.append(_row("  Richardson N = 16, 32", (4 * vals[32][0] - vals[16][0]) / 3, 0.30172,
                     "validation.md §5"))
    rows.append(_row("axial shortening / L (Richardson)", (4 * vals[32][1] - vals[16][1]) / 3,
                     0.05643, "validation.md §5"))
    s = tube_system(rod, 1.0, 50)
    md = modes(linearise(s, initial_state(s)), max_frequency=3000.0)
    w = np.sort(md.lam.imag[md.lam.imag > 1.0])
    w = [w[i] for i in range(len(w) - 1) if abs(w[i + 1] - w[i]) < 1e-6 * w[i]]
    for n, lam in enumerate([1.87510407, 4.69409113, 7.85475744]):
        rows.append(_row(f"cantilever √ω_{n + 1} (N = 50)", np.sqrt(w[n]), lam,
                         "validation.md §1"))
    A0 = 0.01
    for beta, u_ref in ((0.1, 4.7499), (0.2, 5.5914), (0.5, 9.3224)):
        tube = Tube.create(bending_stiffness=1.0, shear_stiffness=1e6,
                           mass_per_length=1 - beta, rotary_inertia=1e-6,
                           fluid_density=beta / A0, area_law=ConstantArea(A0))
        s0 = tube_system(tube, 1.0, 30, inflow=Inflow.constant_speed(1.0))
        c = critical_parameter(lambda u, s0=s0, b=beta: s0.with_flow_speed(u / np.sqrt(b)),
                               0.97 * u_ref, 1.03 * u_ref, n_scan=2, xtol=1e-4,
                               max_frequency=400.0)
        rows.append(_row(f"cantilever u_cr, β = {beta} (N = 30)", c.value, u_ref,
                         "validation.md §3"))
    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=1e6, mass_per_length=0.9,
                       rotary_inertia=1e-6, fluid_density=0.1 / A0, area_law=ConstantArea(A0))
    s0 = tube_system(tube, 1.0, 24, left="pinned", right="pinned",
                     inflow=Inflow.constant_speed(1.0))
    c = critical_parameter(lambda u: s0.with_flow_speed(u / np.sqrt(0.1)), 0.95 * np.pi,
                           1.05 * np.pi, n_scan=2, xtol=1e-5, metric="stiffness")
    rows.append(_row("pinned–pinned divergence u (N = 24)", c.value, np.pi, "validation.md §2"))
    head = [
        "## Nonlinear discrete model (flexitube.dynamics)",
        "",
        "Discrete linearisation and statics of the model of docs/theory/discretisation.md, "
        "classical limit by stiff shear/axial strain (S = 1e6–1e7 EI/L²) and rotary inertia "
        "1e-6 m L². Errors are discretisation errors O(Δs²).",
        "",
        "| quantity | computed | reference | rel. error | source |",
        "|---|---|---|---|---|",
    ]
    return "\n".join(head + rows) + "\n"


if __name__ == "__main__":
    print(section())
