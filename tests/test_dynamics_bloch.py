"""The discrete model's spectrum at every wavelength (Bloch analysis of the straight tube as
discretised, docs/theory/discretisation.md §9): no discrete wave grows where the continuum's
(T1)/(L1) relations are stable, up to the grid's Nyquist wavenumber; long waves converge at
second order; and the band the grid resolves is that of the bending branch."""

import numpy as np
import pytest

from flexitube.dynamics import tube_system
from flexitube.dynamics.bloch import ELEMENTS_PER_WAVELENGTH, dispersion, resolved_frequency
from flexitube.dynamics.bloch import symbol as bloch_symbol
from flexitube.dynamics.derivatives import residual_and_jacobian
from flexitube.dynamics.state import consistent_config, reference_config
from flexitube.model import Tube
from flexitube.stability.dispersion import dispersion as continuum_dispersion
from flexitube.stability.linearisation import BaseState

BLOCKS = ("transverse", "longitudinal", "torsion")


def slender(a_stretch=0.0, a_curvature=0.0):
    """The garden hose of issue 17: L/r_out ≈ 91 for a 1 m tube, β = 0.35."""
    return Tube.hollow_circular(inner_radius=0.008, outer_radius=0.011, youngs_modulus=5e6,
                                wall_density=2085.2, fluid_density=1000.0,
                                a_stretch=a_stretch, a_curvature=a_curvature)


def stocky():
    """A thick rubber tube, r_out = 5 cm: L/r_out = 10 for a 0.5 m tube, β ≈ 0.3."""
    return Tube.hollow_circular(inner_radius=0.03, outer_radius=0.05, youngs_modulus=5e6,
                                wall_density=1200.0, fluid_density=1000.0)


def discrete_symbol(tube, N, length, u0, p0):
    """Bloch symbol of a periodic straight tube of N elements at flow speed u0 (m/s of
    reference length) and pressure p0 (Pa): uniform flux A0 u0, μ = −p0 (any uniform μ is a
    steady state of the straight periodic tube; its axial force is −p0 A0(1 + a_Γ))."""
    s = tube_system(tube, length, N, topology="periodic")
    ref = reference_config(s)
    cfg = consistent_config(s, ref.r, ref.q)
    A0 = float(tube.area_law.A0)
    _, blocks = residual_and_jacobian(s, cfg, np.full(N, -p0), A0 * u0, 0.0)
    return s, bloch_symbol(s, blocks)


def continuum_growth(tube, k, u0, p0):
    """max Im ω over every branch of the continuum at each k (e^{i(ks − ωt)})."""
    base = BaseState(flow_speed=u0, pressure=p0, tension=0.0)
    return np.max(np.concatenate([continuum_dispersion(tube, base, k, b).omega.imag
                                  for b in BLOCKS], axis=1), axis=1)


CASES = [
    ("slender at rest", slender(), 1.0, 0.0, 0.0),
    ("slender, flow", slender(), 1.0, 3.8, 0.0),
    ("slender, fast flow", slender(), 1.0, 12.0, 0.0),
    ("slender, flow, pressure, area law", slender(-0.5, -1e-4), 1.0, 4.0, 2e4),
    ("slender, suction within well-posedness", slender(-0.5, -1e-4), 1.0, 2.0, -3e4),
    ("stocky, flow", stocky(), 0.5, 6.0, 0.0),
    ("stocky, flow, pressure", stocky(), 0.5, 6.0, 5e4),
]


@pytest.mark.parametrize("name,tube,length,u0,p0", CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("N", [16, 64])
def test_no_discrete_wave_grows_where_the_continuum_is_stable(name, tube, length, u0, p0, N):
    s, sym = discrete_symbol(tube, N, length, u0, p0)
    k = np.linspace(0.02, 1.0, 120) * np.pi / float(s.ds)  # up to the Nyquist wavenumber
    lam = dispersion(sym, k)
    growth = np.array([lm.real.max() for lm in lam])
    cont = continuum_growth(tube, k, u0, p0)
    # round-off of the 16 × 16 complex Bloch problem: ~1e-12 of the largest |λ|
    noise = 1e-9 * np.array([np.abs(lm).max() for lm in lam])
    stable = cont <= 0.0
    # resolved waves (≥ 8 elements per wavelength): stable wherever the continuum is;
    # unresolved ones too, unless the continuum's unstable band itself reaches beyond the
    # resolved range (then its edge is not resolved: at N = 16 and 12 m/s the long-wave band
    # of the infinite tube ends at k ≈ 23 1/m, beyond k_res = 12.6 1/m, and the discrete
    # band edge, at k ≈ 30 1/m = 3.3 elements per wavelength, is a discretisation error)
    k_res = 2 * np.pi / (ELEMENTS_PER_WAVELENGTH * float(s.ds))
    check = stable & ((k <= k_res) | np.all(stable[k > k_res]))
    assert np.all(growth[check] <= noise[check]), (name, N, k[check][
        np.argmax(growth[check] - noise[check])], growth[check].max())


def test_long_waves_converge_at_second_order():
    tube, u0 = slender(), 3.8
    k = np.array([2.0, 5.0, 10.0])  # 1/m: the unstable band of the infinite tube and beyond
    base = BaseState(flow_speed=u0)
    cont = continuum_dispersion(tube, base, k, "transverse").omega  # e^{i(ks−ωt)}
    errors = []
    for N in (16, 64):  # the structures of the test above: no new compilation
        _, sym = discrete_symbol(tube, N, 1.0, u0, 0.0)
        err = 0.0
        for lam, w in zip(dispersion(sym, k), cont, strict=True):
            omega = 1j * lam  # λ = −iω
            for wc in w[np.abs(w.real) < 2000]:  # the bending branches
                err = max(err, np.min(np.abs(omega - wc)) / abs(wc))
        errors.append(err)
    order = np.log(errors[0] / errors[1]) / np.log(4.0)
    assert order > 1.9, (errors, order)


def test_resolved_band_is_the_bending_branch_at_eight_elements_per_wavelength():
    # the band is a property of the grid: the tube at rest (the linearisation uses the
    # symbol without flow, so that the Doppler shift of the waves does not move it)
    tube = slender()
    for N in (16, 64):
        s, sym = discrete_symbol(tube, N, 1.0, 0.0, 0.0)
        w_res = resolved_frequency(sym)
        k_res = 2 * np.pi / (ELEMENTS_PER_WAVELENGTH * float(s.ds))
        cont = continuum_dispersion(tube, BaseState(0.0), [k_res], "transverse").omega[0]
        # the discrete bending wave at 8 elements per wavelength is within a few % of the
        # continuum's (its O((kΔs)²) error)
        assert abs(w_res / np.min(np.abs(cont.real)) - 1) < 0.05, (N, w_res)


def test_growing_mode_above_the_band_is_reported_by_one_rule():
    # the rule shared by `flexitube modes` and the critical search: the fastest growth rate
    # above the band, counted only beyond the search's round-off margin ATOL + RTOL |λ|
    import scipy.sparse as sp

    from flexitube.dynamics.linearise import ATOL, RTOL, LinearSystem, growing_outside_band

    z = sp.csr_matrix((1, 1))
    lin = LinearSystem(z, z, z, sp.csr_matrix((0, 1)), np.zeros(1, int), omega_resolved=10.0)
    inside = 0.3 + 5j  # grows faster, but inside the band: not this rule's business
    out_slow, out_fast = 0.1 + 20j, 0.5 - 40j
    noise = 0.5 * (ATOL + RTOL * 30.0) + 30j  # below the margin: round-off
    assert growing_outside_band(lin, [inside, out_slow, out_fast, noise, -1 + 50j]) == out_fast
    assert growing_outside_band(lin, [inside, noise, -0.2 + 60j]) is None


def test_mirrored_bending_plane_shares_the_spectrum_and_flipped_modes(monkeypatch):
    # about the straight isotropic hose with flow the two bending planes are mirror images
    # (y = r_y, θ_z; z = r_z, −θ_y): one eigenproblem serves both, and its eigenvalues and
    # (sign-flipped) modes are those a separate solve of the second plane gives
    import importlib

    from flexitube.dynamics import Inflow, equilibrium

    lz = importlib.import_module("flexitube.dynamics.linearise")
    s = tube_system(slender(), 1.0, 12, left="clamped", right="free",
                    inflow=Inflow.constant_speed(3.0))
    lin = lz.linearise(s, equilibrium(s))
    solves = []
    block_eig = lz._block_eig
    monkeypatch.setattr(lz, "_block_eig", lambda *a: solves.append(1) or block_eig(*a))
    lam, _, X = lz.spectrum(lin, vectors=True)
    n_blocks = len(lz.components(lin))
    assert len(solves) == n_blocks - 1
    monkeypatch.setattr(lz, "_mirror_signs", lambda *a, **k: None)
    lam2, _, _ = lz.spectrum(lin)
    scale = np.abs(lam2).max()
    assert np.abs(np.sort_complex(lam) - np.sort_complex(lam2)).max() <= 1e-12 * scale
    M, C, K = (A.toarray() for A in (lin.M_full, lin.C_full, lin.K_full))
    for j in range(len(lam)):  # every mode, the mirrored plane's included
        x, lj = X[:, j], lam[j]
        res = (lj**2 * M + lj * C + K) @ x
        size = (abs(lj) ** 2 * np.abs(M).max() + abs(lj) * np.abs(C).max() + np.abs(K).max())
        assert np.linalg.norm(res) <= 1e-10 * size * np.linalg.norm(x)
