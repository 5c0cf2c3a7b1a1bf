"""Validation section: the classical Gregory–Païdoussis model (validation.md §1–4), computed live.

References: the printed values of validation.md (digits as printed), exact characteristic
equations (flexitube.stability.exact), and the Galerkin method in beam modes as an independent
second discretisation.  Rows marked ✗ are reference values found wrong (see the notes and
docs/theory/classical.md §7).
"""

from __future__ import annotations

import math

import numpy as np

from flexitube.stability import exact
from flexitube.stability.classical import ClassicalModel, ClassicalPipe, stability
from flexitube.stability.critical import stability_map
from flexitube.stability.galerkin import galerkin_omega
from flexitube.stability.neutral import neutral_curve


def _row(name, computed, reference, source):
    err = abs(computed - reference) / max(abs(reference), 1e-300)
    return f"| {name} | {computed:.8g} | {reference:.8g} | {err:.1e} | {source} |"


def _lowest(pipe, u, count):
    w = ClassicalModel(pipe, 30).omega(u)
    return np.sort(w[w.real > 0].real)[:count]


def _galerkin_ucr(pipe, lo, hi, modes=40):
    def spec(u):
        w = galerkin_omega(pipe, u, modes=modes)
        return w[np.abs(w) < 3000]

    return stability_map(spec, hi, u_min=lo, du=0.05, xtol=1e-10)


def section() -> str:
    rows = []
    # §1 beams
    for bc, printed in (("clamped-free", (1.87510407, 4.69409113, 7.85475744)),
                        ("pinned-pinned", (math.pi, 2 * math.pi, 3 * math.pi)),
                        ("clamped-clamped", (4.73004074, 7.85320462, 10.99560784)),
                        ("clamped-pinned", (3.92660231, 7.06858275, 10.21017612))):
        lam = np.sqrt(_lowest(ClassicalPipe(bc=bc), 0.0, 3))
        for k, (got, ref) in enumerate(zip(lam, printed, strict=True), 1):
            rows.append(_row(f"§1 λ{k}, {bc}", got, ref, "validation.md §1 (exact)"))
    # §2 supported pipes
    for bc, ref in (("pinned-pinned", math.pi), ("clamped-clamped", 2 * math.pi),
                    ("clamped-pinned", exact.clamped_pinned_divergence())):
        for beta in (0.1, 0.5):
            r = stability(ClassicalPipe(bc=bc, beta=beta), u_max=ref + 0.5)
            rows.append(_row(f"§2 divergence u, {bc}, β = {beta} ({r.kind})", r.u_cr, ref,
                             "exact"))
    for u in (1.0, 2.0, 3.0):
        w = _lowest(ClassicalPipe(bc="pinned-pinned"), u, 2)
        for n in (1, 2):
            rows.append(_row(f"§2 pinned–pinned β = 0, u = {u:g}, ω{n}", w[n - 1],
                             n * math.pi * math.sqrt(n * n * math.pi**2 - u * u), "exact"))
    table = {1.0: (9.3469, 38.985), 2.0: (7.5789, 37.469), 3.0: (2.8985, 34.808)}
    for u, refs in table.items():
        w = _lowest(ClassicalPipe(bc="pinned-pinned", beta=0.1), u, 2)
        g = galerkin_omega(ClassicalPipe(bc="pinned-pinned", beta=0.1), u, modes=80, quad=600)
        g = np.sort(g[g.real > 0].real)[:2]
        for n in (1, 2):
            note = "validation.md §2 (comp)"
            if u == 2.0 and n == 2:
                note = "✗ validation.md prints 37.469; 37.46848 by both methods"
            rows.append(_row(f"§2 pinned–pinned β = 0.1, u = {u:g}, ω{n}", w[n - 1], refs[n - 1],
                             note))
            rows.append(_row("  same, Galerkin 80 sine modes", w[n - 1], g[n - 1],
                             "second method"))
    for u, ref in ((0.0, 22.373), (2.0, 21.182), (4.0, 17.138), (6.0, 6.482)):
        w = _lowest(ClassicalPipe(bc="clamped-clamped", beta=0.1), u, 1)[0]
        rows.append(_row(f"§2 clamped–clamped β = 0.1, u = {u:g}, ω1", w, ref,
                         "validation.md §2 (comp)"))
    # §3 cantilever
    u_b, w_b = exact.beck_critical()
    r0 = stability(ClassicalPipe(beta=0.0), u_max=6.0)
    rows.append(_row("§3 u_cf, β = 0 (Beck)", r0.u_cr, 4.4778, "validation.md §3"))
    rows.append(_row("§3 u_cf², β = 0", r0.u_cr**2, 20.05, "lit (Beck)"))
    rows.append(_row("§3 u_cf, β = 0, exact determinant", r0.u_cr, u_b, "exact"))
    rows.append(_row("§3 ω_cf, β = 0", r0.omega_cr, 11.05,
                     "✗ validation.md prints 11.05; exact double root 11.0156 (model.md: 11.016)"))
    rows.append(_row("§3 ω_cf, β = 0, exact determinant", r0.omega_cr, w_b, "exact"))
    for beta, (u_ref, w_ref) in {0.1: (4.7499, 14.22), 0.2: (5.5914, 13.71),
                                 0.5: (9.3224, 26.50)}.items():
        r = stability(ClassicalPipe(beta=beta), u_max=12.0)
        rows.append(_row(f"§3 u_cf, β = {beta}", r.u_cr, u_ref, "validation.md §3 (comp)"))
        rows.append(_row(f"§3 ω_cf, β = {beta}", r.omega_cr, w_ref, "validation.md §3 (comp)"))
        g = _galerkin_ucr(ClassicalPipe(beta=beta), u_ref - 0.3, u_ref + 0.3)
        rows.append(_row(f"  u_cf, β = {beta}, Galerkin 40 beam modes", r.u_cr, g.u_cr,
                         "second method (algebraic convergence)"))
    r6 = stability(ClassicalPipe(beta=1e-6), u_max=6.0)
    g6 = _galerkin_ucr(ClassicalPipe(beta=1e-6), 4.0, 4.4)
    rows.append(_row("§3 u_cf, β = 1e-6 (destabilisation paradox)", r6.u_cr, 4.1908,
                     "✗ validation.md prints 4.1908; 4.190246 by both methods"))
    rows.append(_row("  u_cf, β = 1e-6, Galerkin 40 beam modes", r6.u_cr, g6.u_cr,
                     "second method"))
    rows.append(_row("§3 ω_cf, β = 1e-6", r6.omega_cr, 14.6, "validation.md §3"))
    nc = neutral_curve(ClassicalPipe(), 0.0, 0.95, 191, u_max=22.0)
    for near in (0.30, 0.69, 0.92):
        fl = sorted((f for f in nc.folds if abs(f[0] - near) < 0.08), key=lambda f: f[1])[:2]
        for b, u in fl:
            rows.append(_row(f"§3 fold of u_cf(β) near β ≈ {near} (at u = {u:.4f})", b, near,
                             "lit (location only, ≈)"))
    # §4 gravity
    rh = stability(ClassicalPipe(beta=0.23e-3, gamma=61.1), u_max=8.0)
    gh = _galerkin_ucr(ClassicalPipe(beta=0.23e-3, gamma=61.1), 5.9, 6.4)
    rows.append(_row("§4 hanging u_cf, β = 0.23e-3, γ = 61.1", rh.u_cr, 6.15,
                     "P98 Table 3.4 (3 digits; γ rounded: du/dγ = 0.028)"))
    rows.append(_row("§4 hanging ω_cf", rh.omega_cr, 21.3, "P98 Table 3.4"))
    rows.append(_row("  hanging u_cf, Galerkin 40 beam modes", rh.u_cr, gh.u_cr, "second method"))
    gam = exact.standing_buckling_gamma()
    lo, hi = -7.9, -7.8

    def mu(g):
        w = ClassicalModel(ClassicalPipe(gamma=g), 24).omega(0.0)
        m = (w * w).real
        return m[np.argmin(np.abs(m))]

    from scipy.optimize import brentq

    gc = brentq(mu, lo, hi, xtol=1e-14)
    rows.append(_row("§4 standing buckling γ at u = 0", gc, -7.837, "validation.md §4"))
    rows.append(_row("§4 standing buckling γ, −(9/4) j²₋₁/₃", gc, gam, "exact (Bessel)"))
    head = [
        "## Classical (Gregory–Païdoussis) model",
        "",
        "Chebyshev collocation (automatic degree, docs/theory/classical.md), Païdoussis units.",
        "Printed references are compared as printed (rel. error ~ their rounding); ✗ marks a",
        "reference found wrong by an exact or independent computation. Windows and folds of",
        f"the neutral curve: {len(nc.branches)} branches, {len(nc.folds)} folds on β ∈ [0, 0.95].",
        "",
        "| quantity | computed | reference | rel. error | reference source |",
        "|---|---|---|---|---|",
    ]
    return "\n".join(head + rows) + "\n"


if __name__ == "__main__":
    print(section())
