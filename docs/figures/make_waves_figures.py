"""Figures of docs/theory/waves.md: wave shapes, profiles and existence maps (PNG).

Run from the repository root:  ``.venv/bin/python docs/figures/make_waves_figures.py``
(``--quick`` for coarse grids, ~1 min; the full set takes ~10 min on 2 cores). Writes
``docs/figures/waves/*.png``. Tube: the rubber garden hose of model.md §7F with water.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import pathlib
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from flexitube.waves import (  # noqa: E402
    NoWaveError,
    characteristic_speeds,
    elastica_wave,
    general_wave,
    hose_tube,
    quadrature_wave,
    ring_wave,
    scan,
)
from flexitube.waves.common import bending_speed  # noqa: E402
from flexitube.waves.elastica import FIGURE_EIGHT_AMPLITUDE  # noqa: E402
from flexitube.waves.existence import (  # noqa: E402
    self_contact_amplitude,
    self_intersection_amplitude,
    stiffness_sign_curve,
)
from flexitube.waves.plots import plot_map, plot_shapes  # noqa: E402

OUT = pathlib.Path(__file__).resolve().parent / "waves"
LAM = 0.5  # ξ-period of the waves, m


def fig_shapes_a():
    t = hose_tube(area_law="constant")
    amps = [0.3, 0.8, 1.3, 1.8, self_intersection_amplitude(), FIGURE_EIGHT_AMPLITUDE]
    profs = [
        elastica_wave(t, speed=5.0, amplitude=a, wavelength=LAM).profile(n=401, periods=3)
        for a in amps
    ]
    labels = [f"θmax = {math.degrees(a):.1f}°" for a in amps]
    labels[-2] += " (lobes touch)"
    labels[-1] += " (figure-eight)"
    plot_shapes(
        profs,
        OUT / "shapes_a.png",
        labels=labels,
        title="family (a): elastica waves, three periods of Λ = 0.5 m",
    )


def fig_profiles_b():
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 9.0), sharex=True, constrained_layout=True)
    kw = dict(speed=0.0, amplitude=1.2, wavelength=LAM, pressure=1e5)
    cases = [
        ("a_κ = 0, u0 = 4 m/s", hose_tube(), dict(flow_speed=4.0)),
        ("a_κ = −1e-3 m², u0 = 0", hose_tube(a_curvature=-1e-3), dict(flow_speed=0.0)),
        ("a_κ = −1e-3 m², u0 = 4 m/s", hose_tube(a_curvature=-1e-3), dict(flow_speed=4.0)),
        ("a_κ = −1e-3 m², u0 = 6 m/s", hose_tube(a_curvature=-1e-3), dict(flow_speed=6.0)),
    ]
    for label, tube, extra in cases:
        p = quadrature_wave(tube, **kw, **extra).profile(n=301)
        axes[0].plot(p.xi, p.curvature, label=label)
        axes[1].plot(p.xi, p.area / p.area.max(), label=label)
        axes[2].plot(p.xi, p.flow_speed, label=label)
        axes[3].plot(p.xi, p.pressure / 1e3, label=label)
    axes[0].set_ylabel("curvature (1/m)")
    axes[1].set_ylabel("A / A_max")
    axes[2].set_ylabel("|uΓ| (m/s)")
    axes[3].set_ylabel("p (kPa)")
    axes[3].set_xlabel("ξ (m)")
    axes[0].legend(fontsize=8)
    axes[0].set_title("family (b): θmax = 1.2 rad, Λ = 0.5 m, c = 0, p0 = 1 bar")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.savefig(OUT / "profiles_b.png", dpi=120)


def fig_profiles_c():
    t = hose_tube(a_stretch=-0.5)
    fig, axes = plt.subplots(5, 1, figsize=(7.0, 11.0), constrained_layout=True)
    for c in (0.0, 6.0, 10.0, 13.0, 15.0):
        p = general_wave(
            t, speed=c, amplitude=1.0, wavelength=LAM, flow_speed=2.0, pressure=2e4
        ).profile(n=301)
        lab = f"c = {c:g} m/s"
        axes[0].plot(p.position[:, 0], p.position[:, 1], label=lab)
        axes[1].plot(p.xi, p.curvature, label=lab)
        axes[2].plot(p.xi, p.stretch, label=lab)
        axes[3].plot(p.xi, p.Gamma[:, 1], label=lab)
        axes[4].plot(p.xi, p.pressure / 1e3, label=lab)
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].set_xlabel("x (m)")
    axes[0].set_ylabel("y (m)")
    axes[1].set_ylabel("curvature (1/m)")
    axes[2].set_ylabel("stretch |Γ|")
    axes[3].set_ylabel("shear Γ2")
    axes[4].set_ylabel("p (kPa)")
    axes[4].set_xlabel("ξ (m)")
    axes[0].legend(fontsize=8, ncol=3)
    axes[0].set_title(
        "family (c): a_Γ = −0.5, θmax = 1 rad, Λ = 0.5 m, u0 = 2 m/s, p0 = 0.2 bar"
        " (shear speed of the sliding state 15.85 m/s)",
        fontsize=9,
    )
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.savefig(OUT / "profiles_c.png", dpi=120)


def fig_map_a(quick):
    t = hose_tube(area_law="constant")
    speeds = np.linspace(0, 80, 17 if quick else 41)
    amps = np.linspace(0.1, 2.35, 8 if quick else 24)
    m = scan(
        elastica_wave, lambda p: t, "speed", speeds, "amplitude", amps, wavelength=LAM, family="a"
    )
    cb = bending_speed(t)
    th_touch = self_contact_amplitude(LAM, 0.011, tol=1e-4)
    curves = {
        "c = sqrt(K/J)": (np.array([cb, cb]), np.array([amps.min(), amps.max()])),
        "hose touches itself (r = 11 mm)": (speeds, np.full_like(speeds, th_touch)),
        "lobes cross (117.5°)": (speeds, np.full_like(speeds, self_intersection_amplitude())),
        "figure-eight (130.7°)": (speeds, np.full_like(speeds, FIGURE_EIGHT_AMPLITUDE)),
    }
    plot_map(
        m,
        OUT / "map_a.png",
        curves=curves,
        symmetric=True,
        value_label="load P (N)",
        title="family (a): load of elastica waves, Λ = 0.5 m (any flow)",
    )


def fig_map_b_flow(quick):
    flows = np.linspace(0.0, 12.0, 9 if quick else 25)
    amps = np.linspace(0.1, 2.4, 8 if quick else 24)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    for ax, p0 in zip(axes, (0.0, 1e5), strict=True):
        m = scan(
            quadrature_wave,
            lambda p: hose_tube(a_curvature=-1e-3),
            "flow_speed",
            flows,
            "amplitude",
            amps,
            speed=0.0,
            wavelength=LAM,
            pressure=p0,
            family="b",
        )
        plot_map(
            m,
            ax=ax,
            value_label="load P (N)",
            title=f"family (b): a_κ = −1e-3 m², c = 0, p0 = {p0 / 1e5:g} bar",
        )
    fig.suptitle(
        "grey: no smooth wave (the bending law G(κ) loses convexity); "
        "with a_κ = 0 waves exist everywhere",
        fontsize=9,
    )
    fig.savefig(OUT / "map_b_flow.png", dpi=120)


def fig_map_b_speed(quick):
    speeds = np.linspace(20, 80, 13 if quick else 31)
    pressures = np.linspace(-2e5, 4e5, 7 if quick else 25)

    def comoving(tube, **kw):
        return quadrature_wave(tube, flow_speed=kw["speed"], **kw)

    t = hose_tube(a_curvature=-1e-3)
    m = scan(
        comoving,
        lambda p: t,
        "speed",
        speeds,
        "pressure",
        pressures,
        amplitude=0.5,
        wavelength=LAM,
        family="b",
    )
    cb = bending_speed(t)
    curves = {
        "K − Jc² − 2A0 a_κ p0 = 0": (speeds, stiffness_sign_curve(t, speeds)),
        "c = sqrt(K/J) (a_κ = 0)": (
            np.array([cb, cb]),
            np.array([pressures.min(), pressures.max()]),
        ),
    }
    plot_map(
        m,
        OUT / "map_b_speed.png",
        curves=curves,
        symmetric=True,
        value_label="load P (N)  (> 0 compressive)",
        title="family (b): θmax = 0.5, fluid co-moving; between the curves the sign of P "
        "is set by the pressure couple",
    )


def fig_map_c(quick):
    speeds = np.linspace(0, 22, 12 if quick else 45)
    amps = np.array([0.25, 0.75, 1.25, 1.75]) if quick else np.linspace(0.2, 2.0, 10)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    for ax, aG in zip(axes, (0.0, -1.0), strict=True):
        tube = hose_tube(a_stretch=aG)

        def fam(tube, **kw):
            return general_wave(tube, rtol=1e-9, tol=1e-9, **kw)

        m = scan(
            fam,
            lambda p, tube=tube: tube,
            "speed",
            speeds,
            "amplitude",
            amps,
            wavelength=LAM,
            flow_speed=2.0,
            family="c",
            value="load",
        )
        cs = characteristic_speeds(tube, 2.0, 0.0, c_max=30.0, n=121)
        curves = {
            f"straight-state shear speed {v:.2f} m/s": (
                np.array([v, v]),
                np.array([amps.min(), amps.max()]),
            )
            for v in cs["shear"]
            if 0 < v < 30
        }
        plot_map(
            m,
            ax=ax,
            curves=curves,
            value_label="load P (N)",
            title=f"family (c): a_Γ = {aG:g}, u0 = 2 m/s, Λ = 0.5 m",
        )
    fig.savefig(OUT / "map_c.png", dpi=120)


def fig_map_d(quick):
    speeds = np.linspace(-70, 70, 29 if quick else 71)
    flows = np.linspace(-30, 30, 13 if quick else 41)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    for ax, aG in zip(axes, (0.0, -1.0), strict=True):
        tube = hose_tube(a_stretch=aG)
        m = scan(
            ring_wave,
            lambda p, tube=tube: tube,
            "speed",
            speeds,
            "flow_speed",
            flows,
            length=1.0,
            pressure=1e5,
            family="d",
            value="stretch",
        )
        m = dataclasses.replace(m, value=np.log10(m.value))
        cs = characteristic_speeds(tube, 0.0, 1e5, c_max=70.0, n=141)["axial"]
        curves = {}
        if cs:
            curves["axial speed (u0 = 0)"] = (
                np.array([cs[-1]] * 2),
                np.array([flows.min(), flows.max()]),
            )
        plot_map(
            m,
            ax=ax,
            value_label="log10 stretch Γ1",
            curves=curves,
            title=f"family (d): ring L = 1 m, p0 = 1 bar, a_Γ = {aG:g}",
        )
    fig.savefig(OUT / "map_d.png", dpi=120)


def fig_simulated():
    """Box-fitting wave (hose, empty, c = 15 m/s) simulated for one period (N = 32)."""
    from flexitube.dynamics import ImplicitMidpoint, initial_state, simulate, tube_system
    from flexitube.waves.initial_state import exact_positions, sample_wave, shape_error
    from flexitube.waves.shooting import box_wave

    tube = hose_tube(fluid_density=0.0)
    c, N = 15.0, 32
    w = box_wave(tube, speed=c, domain_length=0.5)
    st = sample_wave(w, N, topology="periodic")
    system = tube_system(tube, w.wavelength, N, topology="periodic")
    s0 = initial_state(system, position=st.position, quaternion=st.quaternion,
                       velocity=st.velocity, angular_velocity=st.angular_velocity)
    T = w.wavelength / c
    sol = simulate(system, ImplicitMidpoint(T / (2 * N)), s0, t1=T, save_every=N // 4)
    fig, ax = plt.subplots(figsize=(8, 6), constrained_layout=True)
    dy = 1.5 * np.ptp(st.position[:, 1])
    xi = np.linspace(-0.1, 1.05, 600)
    for i, t in enumerate(sol["time"]):
        off = -i * dy
        ref = exact_positions(w, xi, 0.0)
        ax.plot(ref[:, 0], ref[:, 1] + off, "-", color="0.75", lw=4)
        r = sol["position"][i]
        for shift in (0.0, 0.5, 1.0):  # periodic copies of the box
            ax.plot(r[:, 0] + shift, r[:, 1] + off, "o", ms=3, color="C0")
            if shift == 0.5:
                ax.plot(r[0, 0] + shift, r[0, 1] + off, "o", ms=7, color="C3")
        err = shape_error(w, st.s_node, r, t)
        ax.text(1.02, off, f"t = {t / T:.2f} T\nerror {err:.1e}", va="center", fontsize=8,
                clip_on=False)
    ax.set_xlim(-0.02, 1.0)
    ax.set_aspect("equal")
    ax.set_yticks([])
    ax.set_xlabel("x (m)")
    ax.set_title("simulated wave, N = 32 per wavelength: nodes (blue) slide along the exact\n"
                 "shape (grey) at −c; red: one material point", fontsize=9)
    fig.savefig(OUT / "simulated.png", dpi=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarse grids")
    ap.add_argument("--only", nargs="*", help="names of figures to make")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    figs = {
        "shapes_a": fig_shapes_a,
        "profiles_b": fig_profiles_b,
        "profiles_c": fig_profiles_c,
        "map_a": lambda: fig_map_a(args.quick),
        "map_b_flow": lambda: fig_map_b_flow(args.quick),
        "map_b_speed": lambda: fig_map_b_speed(args.quick),
        "map_c": lambda: fig_map_c(args.quick),
        "map_d": lambda: fig_map_d(args.quick),
        "simulated": fig_simulated,
    }
    for name, fn in figs.items():
        if args.only and name not in args.only:
            continue
        t0 = time.time()
        try:
            fn()
        except NoWaveError as exc:  # a figure whose parameters left the existence region
            print(f"{name}: skipped ({exc})")
            continue
        except ImportError as exc:  # the simulator is optional for these figures
            print(f"{name}: skipped ({exc})")
            continue
        print(f"{name}: {time.time() - t0:.1f} s")
        plt.close("all")


if __name__ == "__main__":
    main()
