"""Figures of docs/theory/geometric.md: how shear, rotary inertia and the cross-section law
move the stability thresholds of the geometric model.

Run from the repository root:  .venv/bin/python docs/figures/make_geometric_figures.py
Writes PNGs (and the numbers behind them, as JSON) to docs/figures/geometric/.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from flexitube.stability import dispersion as D
from flexitube.stability.classical import ClassicalModel, ClassicalPipe
from flexitube.stability.critical import stability_map
from flexitube.stability.geometric import dimensionless_spectrum_function
from flexitube.stability.geometric_plots import dispersion_plot, threshold_plot
from flexitube.stability.groups import dimensionless_base, dimensionless_tube

OUT = Path(__file__).parent / "geometric"
OUT.mkdir(exist_ok=True)
NUMBERS: dict = {}


def thin_wall_groups(slenderness: float, beta: float, shear_coefficient=0.5, nu=0.5):
    """Groups of a thin-walled tube of slenderness L/r (docs/theory/geometric.md §5)."""
    return dict(shear=shear_coefficient * slenderness**2 / (1 + nu), axial=2 * slenderness**2,
                rotary_inertia=(1 - beta) / (2 * slenderness**2))


def first_loss(spectrum, u_max, du=0.1):
    return stability_map(spectrum, u_max, du=du)


def fig_dispersion():
    beta, j = 0.5, 0.1
    tube = dimensionless_tube(beta, shear=1.0, axial=1e3, rotary_inertia=j)
    k = np.geomspace(1e-2, 1e2, 400)
    for ut in (0.3, 1.0):
        d = D.dispersion(tube, dimensionless_base(beta, ut), k)
        dispersion_plot(d, D.classical_dispersion(k, ut, beta),
                        title=f"infinite tube, β = {beta}, j = {j}, ũ = {ut} (model.md units)",
                        k_label="k ℓ", path=OUT / f"dispersion_u{ut}.png")


def fig_slenderness():
    ratios = np.array([8, 10, 14, 20, 30, 50, 80, 130, 200.0])
    curves, refs = {}, {}
    for beta in (0.2, 0.5):
        classical = first_loss(ClassicalModel(ClassicalPipe(beta=beta), u_max=14).spectrum, 14)
        refs[beta] = classical.u_cr
        for label, with_j in (("shear + rotary inertia", True), ("shear only (j = 0)", False)):
            ys = []
            for s in ratios:
                g = thin_wall_groups(s, beta)
                if not with_j:
                    g["rotary_inertia"] = 0.0
                spec = dimensionless_spectrum_function(beta, "clamped-free", resolution=30,
                                                       blocks=["transverse"], **g)
                ys.append(first_loss(spec, 1.4 * classical.u_cr, du=0.1).u_cr)
            curves[f"β = {beta}: {label}"] = np.array(ys)
    NUMBERS["slenderness"] = {"L_over_r": ratios.tolist(),
                              **{k: v.tolist() for k, v in curves.items()},
                              "classical": {str(k): v for k, v in refs.items()}}
    fig = threshold_plot(ratios, {k: v / refs[float(k.split()[2][:-1])]
                                  for k, v in curves.items()},
                         xlabel="slenderness L/r", ylabel="u_cr / u_cr(classical)",
                         reference=1.0, logx=True,
                         title="cantilever flutter threshold vs slenderness (thin wall)")
    fig.savefig(OUT / "slenderness.png", dpi=120)


def fig_pressure_and_area_law():
    """Pinned–pinned divergence: pressure thrust Π(1 + a_Γ) and pressure couple 1 − 2ã_κΠ."""
    beta, g = 0.3, dict(shear=1e4, axial=1e4, rotary_inertia=0.0)
    Pi = np.linspace(-4, 6, 11)
    curves, closed = {}, {}
    for aG in (0.0, -0.5, -1.0):
        ys = []
        for p in Pi:
            spec = dimensionless_spectrum_function(beta, "pinned-pinned", resolution=24,
                                                   blocks=["transverse"], a_stretch=aG,
                                                   pressure=p, **g)
            ys.append(first_loss(spec, 6.0, du=0.1).u_cr or np.nan)
        curves[f"a_Γ = {aG}"] = np.array(ys, dtype=float)
        closed[f"a_Γ = {aG}"] = np.sqrt(np.maximum(math.pi**2 - Pi * (1 + aG), 0))
    NUMBERS["pinned_pressure"] = {"Pi": Pi.tolist(),
                                  **{k: v.tolist() for k, v in curves.items()}}
    fig = threshold_plot(Pi, curves, xlabel="base pressure Π = p₀A₀L²/EI",
                         ylabel="divergence speed u_d",
                         title="pinned–pinned: the stretch law scales the pressure thrust")
    ax = fig.axes[0]
    for n, y in enumerate(closed.values()):
        ax.plot(Pi, y, f"C{n}:", lw=1)
    fig.savefig(OUT / "pressure_stretch_law.png", dpi=120)

    ak = np.linspace(-0.3, 0.15, 10)
    ys = []
    for a in ak:
        spec = dimensionless_spectrum_function(beta, "pinned-pinned", resolution=24,
                                               blocks=["transverse"], a_curvature=a,
                                               a_stretch=-1.0, pressure=2.0, **g)
        ys.append(first_loss(spec, 8.0, du=0.1).u_cr or np.nan)
    NUMBERS["pinned_curvature_law"] = {"a_kappa": ak.tolist(), "u_d": ys}
    fig = threshold_plot(ak, {"computed (σ_s = 10⁴)": np.array(ys, dtype=float)},
                         xlabel="ã_κ = a_κ/L²  (a_Γ = −1, Π = 2)",
                         ylabel="divergence speed u_d",
                         title="pinned–pinned: the curvature law makes a pressure couple")
    fig.axes[0].plot(ak, math.pi * np.sqrt(1 - 2 * ak * 2.0), "k:", lw=1,
                     label="π (1 − 2ã_κΠ)^{1/2}")
    fig.axes[0].legend(fontsize=8)
    fig.savefig(OUT / "pressure_curvature_law.png", dpi=120)


def fig_axial_divergence():
    beta, sigma_a = 0.483, 2.16e4
    aG = np.array([-1.5, -1.0, -0.7, -0.5])
    ys = []
    for a in aG:
        spec = dimensionless_spectrum_function(beta, "clamped-free", resolution=24,
                                               blocks=["longitudinal"], shear=3.6e3,
                                               axial=sigma_a, rotary_inertia=2.4e-5,
                                               a_stretch=a)
        guess = math.sqrt(sigma_a) / abs(a)
        ys.append(first_loss(spec, 1.2 * guess, du=guess / 20).u_cr)
    NUMBERS["axial_divergence"] = {"a_Gamma": aG.tolist(), "u_d": ys,
                                   "closed_form": (math.sqrt(sigma_a) / np.abs(aG)).tolist()}


def fig_neutral_curves():
    betas = np.linspace(0.05, 0.9, 18)
    curves = {}
    ref = []
    for beta in betas:
        ref.append(first_loss(ClassicalModel(ClassicalPipe(beta=float(beta)),
                                             u_max=22).spectrum, 22, du=0.05).u_cr)
    curves["classical"] = np.array(ref)
    for s in (100.0, 20.0, 10.0):
        ys = []
        for beta in betas:
            spec = dimensionless_spectrum_function(float(beta), "clamped-free", resolution=30,
                                                   blocks=["transverse"],
                                                   **thin_wall_groups(s, float(beta)))
            ys.append(first_loss(spec, 22.0, du=0.05).u_cr)
        curves[f"geometric, L/r = {s:g}"] = np.array(ys)
    NUMBERS["neutral"] = {"beta": betas.tolist(), **{k: v.tolist() for k, v in curves.items()}}
    fig = threshold_plot(betas, curves, xlabel="mass ratio β", ylabel="u_cr (first loss)",
                         title="cantilever: first loss of stability, classical vs geometric")
    fig.savefig(OUT / "neutral_curves.png", dpi=120)


if __name__ == "__main__":
    fig_dispersion()
    fig_slenderness()
    fig_pressure_and_area_law()
    fig_axial_divergence()
    fig_neutral_curves()
    (OUT / "numbers.json").write_text(json.dumps(NUMBERS, indent=1))
    print("figures written to", OUT)
