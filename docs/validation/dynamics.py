"""Validation section: the nonlinear discrete model (flexitube.dynamics), computed live.

References: validation.md §1 (beam frequencies), §3 (cantilever flutter), §2 (supported
pipes), §5 (large-deflection elastica), §6 / model.md §4.3 (periodic tube dispersion).
"""

from __future__ import annotations

import numpy as np


def _row(name, computed, reference, source):
    err = abs(computed - reference) / max(abs(reference), 1e-300)
    return f"| {name} | {computed:.6g} | {reference:.6g} | {err:.1e} | {source} |"


def _periodic_growth_rows():
    """Periodic tube with flow (β = 0.5, u0 = 16 m/s, k = 2π): largest growth rate of the
    discrete linearisation vs the transverse dispersion relation of the continuous geometric
    model (flexitube.stability.dispersion; model.md (T1) for this base state), in the classical
    limit and for a shearable tube with rotary inertia."""
    from flexitube.dynamics import initial_state, linearise, modes, tube_system
    from flexitube.model import ConstantArea, Tube
    from flexitube.stability.dispersion import dispersion
    from flexitube.stability.linearisation import BaseState

    A0, u0, k = 0.01, 16.0, 2 * np.pi
    rows = []
    for label, shear, J in (("classical limit", 1e6, 1e-7), ("shear 300 EI/L², J = 2e-3", 300.0,
                                                              2e-3)):
        tube = Tube.create(bending_stiffness=1.0, shear_stiffness=shear, mass_per_length=0.5,
                           rotary_inertia=J, fluid_density=0.5 / A0, area_law=ConstantArea(A0))
        s = tube_system(tube, 1.0, 48, topology="periodic")
        g = modes(linearise(s, initial_state(s, flow_speed=u0)),
                  max_frequency=2000.0).lam.real.max()
        ref = dispersion(tube, BaseState(flow_speed=u0), k).max_growth()[0]
        rows.append(_row(f"periodic tube growth rate (1/s), {label} (N = 48)", g, ref,
                         "dispersion (T1), continuous"))
    return rows


def _pressurised_hose_rows():
    """Cantilever hose at outlet pressure 100 Pa with a_Γ = −0.8, a_κ = −0.05: the lowest
    bending eigenvalue of the discrete model vs the Chebyshev geometric model (stretched,
    pressurised base state; tests/test_geometric_pressure_agreement.py)."""
    from flexitube.dynamics import Inflow, equilibrium, linearise, modes, tube_system
    from flexitube.model import StrainArea, Tube
    from flexitube.stability.geometric import physical_omega
    from flexitube.stability.linearisation import force_free_base_state

    A0, U, p0 = 0.01, 4.0, 100.0
    tube = Tube.create(bending_stiffness=[0.8, 1.0, 1.0], shear_stiffness=[200.0, 60.0, 60.0],
                       mass_per_length=0.6, rotary_inertia=[0.004, 0.002, 0.002],
                       fluid_density=0.4 / A0,
                       area_law=StrainArea(A0, a_stretch=-0.8, a_curvature=-0.05))
    s = tube_system(tube, 1.0, 40, left="clamped", right="free",
                    inflow=Inflow.constant_speed(U), outlet_pressure=p0)
    lam = modes(linearise(s, equilibrium(s).state), max_frequency=200.0).lam
    om = physical_omega(tube, 1.0, force_free_base_state(tube, U, p0), "clamped-free",
                        blocks=["transverse"])
    w = om[np.argmin(np.where(om.real > 0, np.abs(om), np.inf))]
    d = lam[np.argmin(np.abs(lam - 1j * w))]
    return [_row("pressurised hose, a_Γ, a_κ: lowest bending mode, abs(λ) (1/s, N = 40)", abs(d),
                 abs(w), "geometric model (Chebyshev)")]


def _convergence_rows():
    """Clamped–free garden hose (1 m, radii 8/11 mm, E = 5 MPa, water) at four mass ratios:
    the discrete critical flow speed at N = 20 … 320 against the continuous geometric model
    of the same tube (Chebyshev collocation, degree 30), judged on the resolved modes
    (docs/theory/discretisation.md §9); the last column is the observed order."""
    from flexitube.dynamics import Inflow, tube_system
    from flexitube.dynamics.linearise import critical_parameter
    from flexitube.model import Tube
    from flexitube.stability.critical import stability_map
    from flexitube.stability.geometric import spectrum_function

    r_in, r_out = 0.008, 0.011
    M = 1000.0 * np.pi * r_in**2
    rows = []
    for beta in (0.12, 0.35, 0.5, 0.8):
        rho_wall = M * (1 - beta) / (beta * np.pi * (r_out**2 - r_in**2))
        tube = Tube.hollow_circular(inner_radius=r_in, outer_radius=r_out,
                                    youngs_modulus=5e6, wall_density=rho_wall,
                                    fluid_density=1000.0)
        ref = stability_map(spectrum_function(tube, 1.0, "clamped-free", resolution=30), 8.0,
                            u_min=1.0, du=0.5, xtol=1e-10, first_only=True).u_cr
        prev = None
        for N in (20, 40, 80, 160, 320):
            s0 = tube_system(tube, 1.0, N, inflow=Inflow.constant_speed(1.0))
            c = critical_parameter(lambda U, s0=s0: s0.replace(inflow_factor=U), 0.95 * ref,
                                   1.01 * ref, n_scan=2, xtol=1e-10)
            err = c.value - ref
            order = "" if prev is None else f"order {np.log2(prev / err):.2f}"
            prev = err
            rows.append(_row(f"hose U_cr (m/s), β = {beta}, N = {N}", c.value, ref,
                             f"geometric model, Chebyshev; {order}"))
    return rows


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
    rows += _periodic_growth_rows() + _pressurised_hose_rows() + _convergence_rows()
    head = [
        "## Nonlinear discrete model (flexitube.dynamics)",
        "",
        "Discrete linearisation and statics of the model of docs/theory/discretisation.md, "
        "classical limit by stiff shear/axial strain (S = 1e6–1e7 EI/L²) and rotary inertia "
        "1e-6 m L². The last three rows compare with the continuous geometric model: the "
        "growth rate of a flowing periodic tube (classical limit, and with shear and rotary "
        "inertia) and a pressurised hose with a changing cross-section; then the convergence "
        "of the critical flow speed of a slender hose (L/r = 91) to the continuous model of "
        "the same tube at four mass ratios. Errors are discretisation errors O(Δs²).",
        "",
        "| quantity | computed | reference | rel. error | source |",
        "|---|---|---|---|---|",
    ]
    return "\n".join(head + rows) + "\n"


if __name__ == "__main__":
    print(section())
