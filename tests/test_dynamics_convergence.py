"""A convergence study users can trust (issue 17): the discrete critical flow speed of the
clamped–free hose approaches the continuous geometric model of the same tube monotonically
at second order, and time runs near it decay below and grow above it.

The continuum is the Chebyshev collocation of the linearised geometric model
(:mod:`flexitube.stability.geometric`, converged to 1e-11 at degree 30), the discrete model
the linearisation of :mod:`flexitube.dynamics` judged on the modes its grid resolves
(docs/theory/discretisation.md §9)."""

import numpy as np

from flexitube.dynamics import (
    ImplicitMidpoint,
    Inflow,
    equilibrium,
    linearise,
    modes,
    simulate,
    tube_system,
)
from flexitube.dynamics.linearise import critical_parameter, perturbed_state
from flexitube.model import Tube
from flexitube.stability.critical import stability_map
from flexitube.stability.geometric import spectrum_function

R_IN, R_OUT, RHO_FLUID = 0.008, 0.011, 1000.0


def hose(beta):
    """The 1 m garden hose of issue 17 (E = 5 MPa, water) with the wall density that gives
    the mass ratio β = M/(M + m)."""
    M = RHO_FLUID * np.pi * R_IN**2
    rho_wall = M * (1 - beta) / (beta * np.pi * (R_OUT**2 - R_IN**2))
    return Tube.hollow_circular(inner_radius=R_IN, outer_radius=R_OUT, youngs_modulus=5e6,
                                wall_density=rho_wall, fluid_density=RHO_FLUID)


def continuum_critical(tube):
    smap = stability_map(spectrum_function(tube, 1.0, "clamped-free", resolution=30), 8.0,
                         u_min=1.0, du=0.5, xtol=1e-10, first_only=True)
    return smap.u_cr


def discrete_critical(tube, N, near):
    s0 = tube_system(tube, 1.0, N, inflow=Inflow.constant_speed(1.0))
    crit = critical_parameter(lambda U: s0.replace(inflow_factor=U), 0.95 * near, 1.01 * near,
                              n_scan=2, xtol=1e-10)
    assert crit is not None and crit.kind == "flutter"
    return crit.value


GRIDS = (20, 40, 80, 160, 320)
BETAS = (0.12, 0.35, 0.5, 0.8)


def test_critical_speed_converges_to_the_continuum_at_second_order():
    # every mass ratio on every grid; the grids are the structures, the mass ratio is data,
    # so each N compiles once for all of them. N = 320 is where a growing mode of the second
    # (Timoshenko) spectrum used to enter the judged band and cut the critical speed by 5 %
    # (β = 0.35; docs/theory/discretisation.md §9)
    errors = {N: [] for N in GRIDS}
    refs = [continuum_critical(hose(beta)) for beta in BETAS]
    for N in GRIDS:
        for beta, U_ref in zip(BETAS, refs, strict=True):
            errors[N].append((discrete_critical(hose(beta), N, U_ref) - U_ref) / U_ref)
    for i, beta in enumerate(BETAS):
        err = np.array([errors[N][i] for N in GRIDS])
        # monotone: one sign, shrinking; second order: halving Δs divides the error by ≥ 4
        # (measured 4.1–12 on these grids; the O(Δs⁴) term has the same sign)
        assert np.all(err < 0) and np.all(np.abs(err[1:]) < np.abs(err[:-1])), (beta, err)
        order = np.log2(err[:-1] / err[1:])
        assert np.all(order > 1.9), (beta, err, order)
        # within 0.2 % at N = 160 (measured 0.6–1.9·10⁻⁴)
        assert abs(err[GRIDS.index(160)]) < 2e-3, (beta, err)


def test_time_runs_decay_below_and_grow_above_the_critical_speed():
    # N = 160, β = 0.35: started on the flutter mode with 0.1 mm at the tip, the lateral
    # tip motion decays at 0.97 U_cr and grows at 1.03 U_cr, at the rate of the eigenvalue
    # (the midpoint rule's Cayley image differs by O((λΔt)²) ~ 1e-5)
    tube, N, U_cr = hose(0.35), 160, 3.84194  # the discrete value at N = 160 (test above)
    dt = 1e-3
    for factor in (0.97, 1.03):
        s = tube_system(tube, 1.0, N, inflow=Inflow.constant_speed(factor * U_cr))
        eq = equilibrium(s)
        lin = linearise(s, eq)
        md = modes(lin)
        # the flutter mode: the resolved mode nearest the critical 1.06 Hz (6.66 rad/s)
        j = int(np.argmin(np.where(md.resolved, np.abs(md.lam.imag - 6.66), np.inf)))
        lam = md.lam[j]
        st = perturbed_state(s, eq.state, lin, md.shapes[:, j], lam, 1e-4)
        sol = simulate(s, ImplicitMidpoint(dt), st, t1=2.0, save_every=5)
        y, v, t = sol["position"][:, -1, 1], sol["velocity"][:, -1, 1], sol["time"]
        # envelope of a damped oscillation at ω = Im λ: y² + (ẏ/ω)² = A² e^{2σt} up to a
        # term of relative size σ/ω at 2ω, which the fit over two periods averages out
        amplitude = np.sqrt(y**2 + (v / lam.imag) ** 2)
        rate = np.polyfit(t, np.log(amplitude), 1)[0]
        assert np.sign(rate) == np.sign(lam.real), (factor, rate, lam)
        # measured 1.2 % (decay) and 0.2 % (growth) from the eigenvalue
        assert abs(rate - lam.real) < 0.05 * abs(lam.real), (factor, rate, lam)


def test_shift_invert_finds_the_dense_spectrums_nearest_eigenvalues():
    # the critical search follows its mode by shift-invert on the sparse constrained pencil
    # (linearise.eigenvalues_near); against the dense block spectrum of the same
    # linearisation: the bending flutter mode near 6.7 rad/s (unconstrained block) and an
    # axial mode near 3000 rad/s (the block with the fluid's constraint rows)
    from flexitube.dynamics.linearise import eigenvalues_near, spectrum

    s = tube_system(hose(0.35), 1.0, 20, inflow=Inflow.constant_speed(3.8))
    lin = linearise(s, equilibrium(s))
    lam, _, _ = spectrum(lin)
    for sigma in (0.01 + 6.7j, complex(lam[np.argmin(np.abs(lam - 3000j))]) + 5.0):
        near = eigenvalues_near(lin, sigma, k=4)
        dense = lam[np.argsort(np.abs(lam - sigma))][:4]
        # ARPACK to 1e-13 of |θ| = 1/|λ − σ|: measured ≤ 5e-10 absolute
        assert np.abs(near - dense).max() < 1e-8 * max(1.0, abs(sigma)), (near, dense)
