"""Validation section for the exact travelling waves (issue 4; docs/theory/waves.md §6).

``section()`` computes every entry (about half a minute on 2 cores) and returns a markdown
section: closed forms against the reduced ODE, limits, the linear theory, first integrals.
"""

from __future__ import annotations

import math

import numpy as np


def _rows():
    import jax.numpy as jnp

    from flexitube.waves import (
        elastica_wave,
        general_wave,
        helix_wave,
        hose_tube,
        linear_characteristic_speeds,
        quadrature_wave,
        ring_wave,
        spatial_wave,
    )
    from flexitube.waves.common import stiff_limit, wave_constants
    from flexitube.waves.elastica import FIGURE_EIGHT_AMPLITUDE, FIGURE_EIGHT_MODULUS
    from flexitube.waves.existence import self_intersection_amplitude
    from flexitube.waves.planar import strain_hessian
    from flexitube.waves.quadrature import QuadratureOrbit

    rows = []
    fi_var = {}

    def add(check, computed, reference, tol, source, rel=False):
        err = abs(computed - reference) / (abs(reference) if rel else 1.0)
        rows.append((check, computed, reference, err, tol, source, err <= tol))

    # (a) closed form vs ODE
    tc = hose_tube(area_law="constant")
    wa = elastica_wave(tc, speed=5.0, amplitude=1.5, wavelength=0.5, flow_speed=3.0, pressure=2e4)
    xi = np.linspace(0, 1.0, 257)
    a, b = wa.evaluate(xi, method="closed_form"), wa.evaluate(xi, method="ode")
    L = 1 / wa.parameters["omega_p"]
    add(
        "(a) max abs(θ closed form − θ ODE), 2 periods (rad)",
        float(np.max(np.abs(a["theta"] - b["theta"]))),
        0.0,
        1e-9,
        "exact (3.2)",
    )
    add(
        "(a) max abs(x closed form − x ODE)·ω_p",
        float(np.max(np.abs(a["x"] - b["x"])) / L),
        0.0,
        1e-9,
        "exact (3.2)",
    )
    add(
        "(a) figure-eight modulus, 2E(k) = K(k)",
        FIGURE_EIGHT_MODULUS,
        0.909,
        5e-4,
        "model.md §5.3(a)",
    )
    add(
        "(a) figure-eight amplitude (deg)",
        math.degrees(FIGURE_EIGHT_AMPLITUDE),
        130.7,
        0.05,
        "classical elastica",
    )
    rows.append(
        (
            "(a) lobes of the periodic wave touch (deg)",
            math.degrees(self_intersection_amplitude()),
            math.nan,
            math.nan,
            math.nan,
            "derived here (§3.1)",
            True,
        )
    )
    fi_var["a"] = max(wa.profile(n=129).first_integral_variation().values())

    # (b) quadrature vs ODE, constant area vs (a)
    tb = hose_tube(a_curvature=-1e-3)
    wb = quadrature_wave(tb, speed=5.0, amplitude=1.2, wavelength=0.5, flow_speed=4.0, pressure=1e5)
    orbit = QuadratureOrbit(tb, wb.constants, wb.parameters["load"], 1.2)
    th = np.linspace(0.02, 1.199, 15)
    xq, _, yq = orbit.partial(th)
    ev = wb.evaluate(xq, method="ode")
    add(
        "(b) max abs(θ quadrature − θ ODE) (rad)",
        float(np.max(np.abs(ev["theta"] - th))),
        0.0,
        1e-9,
        "quadrature (3.7)",
    )
    wb0 = quadrature_wave(
        tc, speed=5.0, amplitude=1.5, wavelength=0.5, flow_speed=3.0, pressure=2e4
    )
    add(
        "(b) constant area: load / load of (a)",
        wb0.parameters["load"] / wa.parameters["load"],
        1.0,
        1e-10,
        "family (a)",
    )
    fi_var["b"] = max(wb.profile(n=129).first_integral_variation().values())

    # (c) 3D vs planar, stiff limit
    tg = hose_tube(a_stretch=-0.5, a_curvature=-1e-3)
    wc = general_wave(tg, speed=5.0, amplitude=1.0, wavelength=0.5, flow_speed=3.0, pressure=1e4)
    s0 = wc.strains0
    sp = spatial_wave(
        tg,
        speed=5.0,
        flow_speed=3.0,
        pressure=1e4,
        load=[wc.load[0], wc.load[1], 0.0],
        Omega0=[0, 0, s0[0]],
        Gamma0=[s0[1], s0[2], 0],
        length=0.5,
    )
    xi = np.linspace(0, 0.5, 17)
    Z, _ = sp.integrate(xi)
    evc = wc.evaluate(xi)
    add(
        "(c) planar vs 3D reduced ODE, max abs(Δr)/Λ",
        float(np.max(np.hypot(Z[:, 0] - evc["x"], Z[:, 1] - evc["y"])) / 0.5),
        0.0,
        1e-9,
        "two implementations",
    )
    errs = []
    for f in (1e2, 1e3):
        w = general_wave(
            stiff_limit(tc, f),
            speed=5.0,
            amplitude=1.5,
            wavelength=0.5,
            flow_speed=3.0,
            pressure=2e4,
        )
        errs.append(abs(w.parameters["load"] / wa.parameters["load"] - 1))
    add("(c) → (a): relative load error at EA, k'GA × 10³", errs[1], 0.0, 2e-3, "stiff limit")
    add(
        "(c) → (a): error ratio per decade of stiffness",
        errs[0] / errs[1],
        10.0,
        0.2,
        "O(compliance)",
    )
    fi_var["c"] = max(wc.profile(n=129).first_integral_variation().values())

    # (d) ring closed form, helix
    t = hose_tube(a_curvature=-1e-3)
    c, u0, p0 = 10.0, 5.0, 1e5
    wr = ring_wave(t, length=1.0, speed=c, flow_speed=u0, pressure=p0)
    EA, mt, A0 = float(t.shear_stiffness[0]), t.mass_per_length, float(t.area_law.A0)
    alpha = 1 - 1e-3 * (2 * math.pi) ** 2
    m0 = A0 * (u0 - c)
    pbar = p0 + 0.5 * 1000 * (u0 - c) ** 2 - 0.5 * 1000 * m0**2 / (A0 * alpha) ** 2
    lam = (EA + pbar * A0 * alpha + 1000 * m0**2 / (A0 * alpha)) / (EA - mt * c * c)
    add(
        "(d) ring stretch Γ1 vs closed form (3.11)",
        float(wr.Gamma[0]),
        lam,
        1e-12,
        "exact (3.11)",
        rel=True,
    )
    fi_var["d"] = max(wr.profile(n=65).first_integral_variation().values())
    wh = helix_wave(
        hose_tube(a_stretch=-0.5, a_curvature=-1e-3),
        curvature=5.0,
        twist=2.0,
        speed=3.0,
        flow_speed=2.0,
        pressure=5e4,
    )
    fi_var["helix"] = max(wh.profile(n=65).first_integral_variation().values())

    # straight-state Hessian vs the linear theory (L1), (T1)
    aG, aK = -0.7, -1e-3
    th_ = hose_tube(a_stretch=aG, a_curvature=aK)
    K, J = float(th_.bending_stiffness[2]), float(th_.rotary_inertia[2])
    GA = float(th_.shear_stiffness[1])
    M = 1000.0 * A0
    c, u0, p0 = 7.0, 3.0, 1e5
    H = np.asarray(
        strain_hessian(
            th_,
            wave_constants(th_, c, u0, p0),
            jnp.zeros(2),
            0.0,
            0.0,
            jnp.array([0.0, 1.0, 0.0]),
            False,
        )
    )
    w0 = u0 - c
    ref = [
        K - J * c * c - 2 * A0 * aK * p0,
        EA - 2 * A0 * aG * p0 - mt * c * c - M * aG * aG * w0 * w0,
        GA - A0 * (1 + aG) * p0 - mt * c * c - M * w0 * w0,
    ]
    add(
        "Hessian at straight state vs (L1) axial",
        float(H[1, 1]),
        ref[1],
        1e-12,
        "model.md (L1)",
        rel=True,
    )
    add(
        "Hessian at straight state vs (T1) shear",
        float(H[2, 2]),
        ref[2],
        1e-12,
        "model.md (T1)",
        rel=True,
    )
    add(
        "shear characteristic speed of the hose (m/s)",
        linear_characteristic_speeds(hose_tube(), 0.0)["shear"][1],
        14.7,
        0.05,
        "model.md §7F",
    )
    for fam, v in fi_var.items():
        rows.append(
            (
                f"first integrals from ℒ, max relative variation, family {fam}",
                v,
                0.0,
                v,
                1e-10,
                "constancy (§2)",
                v <= 1e-10,
            )
        )
    return rows


def _fmt(v):
    if isinstance(v, float) and math.isnan(v):
        return "–"
    if isinstance(v, float):
        return f"{v:.6g}" if (v == 0 or 1e-3 <= abs(v) < 1e6) else f"{v:.2e}"
    return str(v)


def section() -> str:
    """Markdown section: computed vs reference values for the travelling waves (issue 4)."""
    rows = _rows()
    lines = [
        "## Exact travelling waves (issue 4)",
        "",
        "Computed by `docs/validation/waves.py` with the garden hose of model.md §7F; theory "
        "in `docs/theory/waves.md`.",
        "",
        "| check | computed | reference | error | tolerance | source | pass |",
        "|---|---|---|---|---|---|---|",
    ]
    for check, comp, ref, err, tol, src, ok in rows:
        lines.append(
            f"| {check} | {_fmt(comp)} | {_fmt(ref)} | {_fmt(err)} | {_fmt(tol)} | "
            f"{src} | {'yes' if ok else '**no**'} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(section())
