"""Finite-length linear stability of the geometric model.

Independent references: exact solutions of the Timoshenko-type equations for special boundary
conditions (derived by hand in docs/theory/geometric.md §4), the classical
Gregory–Païdoussis model (flexitube.stability.classical, a separate discretisation of a
separate equation) for the classical limit σ_s → ∞, j → 0, and a resolution-doubling check.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from flexitube.stability import dispersion as D
from flexitube.stability.classical import ClassicalModel, ClassicalPipe
from flexitube.stability.critical import margin, stability_map
from flexitube.stability.geometric import FiniteTube, dimensionless_spectrum_function
from flexitube.stability.groups import dimensionless_base, dimensionless_tube
from flexitube.stability.linearisation import BaseState

# A soft, thick tube where every non-classical effect is large.
SOFT = dict(shear=8.0, axial=30.0, rotary_inertia=0.02, a_stretch=-0.5, a_curvature=-0.3)


def test_pinned_pinned_at_rest_has_the_sine_modes_of_the_dispersion_relation():
    """Without flow, sin(nπs/L), cos(nπs/L) solve the pinned–pinned problem exactly, so the
    finite spectrum is ω(k = nπ/L) of the infinite tube, for any shear, rotary inertia,
    stretch, pressure and cross-section law."""
    tube = dimensionless_tube(0.3, **SOFT)
    base = BaseState(flow_speed=0.0, pressure=0.2, tension=0.3)
    w = FiniteTube(tube, 1.0, "pinned-pinned", resolution=40,
                   blocks=["transverse"]).physical_omega(base)
    w_t = np.sort(np.abs(w[np.abs(w) < 60]))
    ref = np.sort(np.concatenate([
        np.abs(D.dispersion(tube, base, [n * math.pi]).omega[0]) for n in (1, 2, 3)]))
    # transverse bending branch of n = 1, 2, 3 (the shear branch lies above 60 here)
    bending = ref[ref < 60]
    for r in bending:
        assert np.min(np.abs(w_t - r)) < 1e-9 * r


def _pp_divergence_speed(tube, base_wo_flow):
    """u at which ω = 0 at k = π for pinned–pinned (static sine mode; docs §4.2):
    ρq u₀² = n₁/λ + G K'k²/(K'k² + λ²G)."""
    law = tube.area_law
    T, p0 = base_wo_flow.tension, base_wo_flow.pressure
    lam = 1 + T / float(tube.shear_stiffness[0])
    q = law.A0 * (1 + law.a_stretch * (lam - 1)) * lam
    n1 = T - p0 * law.A0 * (1 + law.a_stretch * (2 * lam - 1))
    G = float(tube.shear_stiffness[1]) - T / lam
    K = float(tube.bending_stiffness[2]) - 2 * p0 * law.A0 * law.a_curvature * lam
    k = math.pi
    rho_q_u2 = n1 / lam + G * K * k**2 / (K * k**2 + lam**2 * G)
    return math.sqrt(rho_q_u2 / (tube.fluid_density * q))


@pytest.mark.parametrize("pressure, tension", [(0.0, 0.0), (0.5, 1.0), (-0.4, 0.0)])
def test_pinned_pinned_divergence_closed_form(pressure, tension):
    beta = 0.3
    tube = dimensionless_tube(beta, **SOFT)
    base = BaseState(pressure=pressure, tension=tension)
    U_d = _pp_divergence_speed(tube, base)
    model = FiniteTube(tube, 1.0, "pinned-pinned", resolution=30, blocks=["transverse"])

    def spectrum(U):
        return model.physical_omega(BaseState(flow_speed=U, pressure=pressure, tension=tension))

    sm = stability_map(spectrum, 1.2 * U_d, du=0.05 * U_d)
    assert sm.kind == "divergence"
    assert sm.u_cr == pytest.approx(U_d, rel=1e-9)


def test_clamped_free_axial_modes_with_fluid_added_mass():
    """Longitudinal block at rest with a stretch-dependent area: the fluid is pumped by the
    stretching and adds mass M a_Γ²: ω_n = (2n−1)π/2 (EA/(m + M a_Γ²))^{1/2} (docs §4.3)."""
    beta, aG, ax = 0.4, -0.8, 50.0
    tube = dimensionless_tube(beta, shear=8.0, axial=ax, rotary_inertia=0.02, a_stretch=aG)
    w = FiniteTube(tube, 1.0, "clamped-free", resolution=30,
                   blocks=["longitudinal"]).physical_omega(BaseState())
    w = np.sort(np.abs(w))[::2][:3]
    c = math.sqrt(ax / ((1 - beta) + beta * aG**2))
    np.testing.assert_allclose(w, [(2 * n - 1) * math.pi / 2 * c for n in (1, 2, 3)],
                               rtol=1e-10)


def test_cross_section_law_has_no_effect_at_zero_base_pressure():
    """model.md §3: about a straight tube at p₀ = 0, a_Γ and a_κ drop out of the transverse
    problem; the longitudinal one changes (fluid pumping)."""
    plain = dimensionless_tube(0.3, shear=8.0, axial=30.0, rotary_inertia=0.02)
    law = dimensionless_tube(0.3, **SOFT)
    base = BaseState(flow_speed=7.0)

    def spectra(tube, block):
        return FiniteTube(tube, 1.0, blocks=[block]).physical_omega(base)

    np.testing.assert_allclose(np.sort_complex(spectra(plain, "transverse")),
                               np.sort_complex(spectra(law, "transverse")), rtol=1e-10)
    la, lb = (np.sort(np.abs(spectra(t, "longitudinal"))) for t in (plain, law))
    assert np.all(np.abs(la[:4] / lb[:4] - 1) > 1e-2)


def _u_cr_near(spectrum, guess, width=0.05):
    """Root of the stability margin of flexitube.stability.critical near ``guess``."""

    def g(u):
        return margin(spectrum(u))

    return brentq(g, guess - width, guess + width, xtol=1e-12)


CLASSICAL_CASES = [
    ("clamped-free", 0.1),
    ("clamped-free", 0.2),
    ("clamped-free", 0.5),
    ("pinned-pinned", 0.1),
    ("clamped-clamped", 0.1),
    ("clamped-pinned", 0.1),
]


@pytest.mark.parametrize("bc, beta", CLASSICAL_CASES)
def test_classical_limit_reproduces_classical_model(bc, beta):
    """σ_s, σ_a → ∞, j → 0, a_Γ = a_κ = 0: u_cr and ω_cr of part 1 to 1e-4 (issue 2).

    The shear correction is analytic in h = 1/σ_s; u_cr at σ_s = 1e4, 2e4, 4e4 (where the
    collocation is well conditioned) is extrapolated to h = 0 by two Richardson steps,
    leaving O(h³) ≈ 1e-12 -- the comparison is then limited by the solvers (< 1e-8)."""
    classical = ClassicalModel(ClassicalPipe(bc=bc, beta=beta), u_max=12.0)
    ref = stability_map(classical.spectrum, 12.0, du=0.1)
    us, ws = [], []
    for sigma in (1e4, 2e4, 4e4):
        spec = dimensionless_spectrum_function(beta, bc, shear=sigma, axial=sigma,
                                               rotary_inertia=0.0, resolution=30,
                                               blocks=["transverse"])
        u = _u_cr_near(spec, ref.u_cr, width=0.05 * ref.u_cr)
        w = spec(u)
        us.append(u)
        ws.append(abs(w[np.argmin(w.imag)].real))
    u_lim = (8 * us[2] - 6 * us[1] + us[0]) / 3
    w_lim = (8 * ws[2] - 6 * ws[1] + ws[0]) / 3
    assert u_lim == pytest.approx(ref.u_cr, rel=1e-6)
    assert w_lim == pytest.approx(ref.omega_cr, abs=1e-5 * max(1.0, ref.omega_cr))
    # and the first-order approach is monotone in 1/σ_s (shear softens the tube)
    assert us[0] < us[1] < us[2] < ref.u_cr + 1e-9


def test_realistic_hose_converges_spectrally():
    """Issue 2: u_cr changes by < 1e-6 when the resolution doubles (hose of model.md §7F)."""
    groups = dict(shear=3.6e3, axial=2.16e4, rotary_inertia=2.4e-5, a_stretch=-1.0,
                  a_curvature=-0.2)
    beta = 0.483
    u = []
    for n in (24, 48):
        spec = dimensionless_spectrum_function(beta, "clamped-free", resolution=n,
                                               blocks=["transverse"], **groups)
        u.append(_u_cr_near(spec, 8.9, width=0.6))
    assert abs(u[1] - u[0]) < 1e-6


def test_cantilever_with_pressure_and_area_law_is_a_rescaled_classical_pipe():
    """Near the classical limit, pressure p₀ enters as Π(1 + a_Γ) (thrust) and the curvature
    law as K' = 1 − 2ã_κΠ (pressure couple): u_cr = K'^{1/2} u_cr^cl(β, Π(1+a_Γ)/K')."""
    beta, Pi, aG, ak = 0.2, 1.5, -0.4, -0.3
    Keff = 1 - 2 * ak * Pi
    classical = ClassicalModel(ClassicalPipe(bc="clamped-free", beta=beta,
                                             pressure=Pi * (1 + aG) / Keff), u_max=12.0)
    ref = stability_map(classical.spectrum, 12.0, du=0.1)
    us = []
    for sigma in (1e4, 2e4, 4e4):
        spec = dimensionless_spectrum_function(
            beta, "clamped-free", shear=sigma, axial=sigma, rotary_inertia=0.0,
            a_stretch=aG, a_curvature=ak, pressure=Pi, resolution=30, blocks=["transverse"])
        us.append(_u_cr_near(spec, math.sqrt(Keff) * ref.u_cr, width=0.3))
    u_lim = (8 * us[2] - 6 * us[1] + us[0]) / 3
    assert u_lim == pytest.approx(math.sqrt(Keff) * ref.u_cr, rel=1e-6)


def test_mode_shapes_satisfy_clamped_end():
    from flexitube.stability.geometric import finite_spectrum

    tube = dimensionless_tube(0.2, **SOFT)
    sp = finite_spectrum(tube, 1.0, dimensionless_base(0.2, 3.0), "clamped-free",
                         resolution=30, modes=True)
    assert sp.fields == ("r2", "theta3")
    shapes = sp.modes[:, :, :4]
    assert np.max(np.abs(shapes[:, 0, :])) < 1e-10 * np.max(np.abs(shapes))


@pytest.mark.parametrize("a_stretch", [-1.0, -0.5])
def test_axial_divergence_from_fluid_pumping(a_stretch):
    """A stretch-dependent area pumps fluid; its momentum flux cancels the axial stiffness at
    M a_Γ² u₀² = EA, i.e. u_d = σ_a^{1/2}/|a_Γ| in Païdoussis units (docs §4.3) -- below the
    infinite tube's short-wave threshold u² = σ_a(β/(1 − β) + 1/a_Γ²) (model.md §4.6)."""
    beta, sigma_a = 0.483, 2.16e4
    spec = dimensionless_spectrum_function(beta, "clamped-free", resolution=24,
                                           blocks=["longitudinal"], shear=3.6e3,
                                           axial=sigma_a, rotary_inertia=2.4e-5,
                                           a_stretch=a_stretch)
    u_d = math.sqrt(sigma_a) / abs(a_stretch)
    sm = stability_map(spec, 1.2 * u_d, du=u_d / 20)
    # At u_d the operator changes type and every mode crosses at once (Im ω ∝ u − u_d, the
    # same for all); there the eigenvalues converge only to ~1e-5 (N = 32 vs 48), and with
    # |∂Im ω/∂(u/u_d)| ≈ 4.5e3 that places the crossing within ~2e-8 of u_d.
    assert sm.u_cr == pytest.approx(u_d, rel=1e-7)
    above = spec(1.001 * u_d)
    static = above[np.abs(above.real) < 1e-9 * np.max(np.abs(above))]
    assert len(static) and np.min(static.imag) < 0  # a non-oscillatory mode grows
    below = spec(0.999 * u_d)
    # one decay rate for all modes (higher modes resolved to ~1e-5 at N = 24)
    np.testing.assert_allclose(below.imag, below.imag[0], rtol=1e-5)
    assert below.imag[0] > 0
    assert u_d**2 < sigma_a * (beta / (1 - beta) + 1 / a_stretch**2)
