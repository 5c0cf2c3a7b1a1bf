"""Periodic and closed tubes with flow: dispersion relation (validation.md §6, model.md §4.3
T1), conservation over 10⁴ steps, dynamic cross-section (volume, flux, Bernoulli), and the
banded Jacobian against a dense one."""

import numpy as np
import pytest

from flexitube.dynamics import (
    ImplicitMidpoint,
    Inflow,
    equilibrium,
    initial_state,
    linearise,
    modes,
    point_force,
    simulate,
    tube_system,
)
from flexitube.dynamics.linearise import perturbed_state
from flexitube.model import ConstantArea, StrainArea, Tube

A0 = 0.01


def t1_growth(tube, k, u0):
    """max Im ω of the transverse dispersion relation (T1) with p0 = T0 = 0 (model.md §4.3):
    [(m+M)ω² − 2Mu0kω + (Mu0² − λ2)k²][Jω² − Kk² − λ2] − λ2²k² = 0, perturbation e^{i(ks−ωt)}."""
    M = tube.fluid_density * A0
    m = tube.mass_per_length
    l2 = float(tube.shear_stiffness[1])
    K = float(tube.bending_stiffness[2])
    J = float(tube.rotary_inertia[2])
    a = np.poly1d([m + M, -2 * M * u0 * k, (M * u0**2 - l2) * k**2])
    b = np.poly1d([J, 0.0, -K * k**2 - l2])
    w = (a * b - np.poly1d([l2**2 * k**2])).roots
    return w.imag.max()


@pytest.fixture(scope="module", params=[(1e6, 1e-7), (300.0, 2e-3)],
                ids=["classical", "geometric"])
def periodic_flow(request):
    """Periodic straight tube of length 1 (k = 2π), β = 0.5, u0 = 16 m/s, N = 48: only the
    n = 1 transverse wave is unstable; classical limit (stiff shear, J → 0) and geometric
    model. Returns (tube, system, base state, linearisation, modes)."""
    shear, J = request.param
    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=shear, mass_per_length=0.5,
                       rotary_inertia=J, fluid_density=0.5 / A0, area_law=ConstantArea(A0))
    s = tube_system(tube, 1.0, 48, topology="periodic")
    st = initial_state(s, flow_speed=16.0)
    lin = linearise(s, st)
    return tube, s, st, lin, modes(lin, max_frequency=2000.0)


def test_periodic_growth_rate_matches_dispersion(periodic_flow):
    tube, s, st, lin, md = periodic_flow
    u0 = 16.0
    g_disc = md.lam.real.max()
    g_ref = t1_growth(tube, 2 * np.pi, u0)
    if float(tube.shear_stiffness[1]) > 1e5:  # validation.md §6: growth κ√((1−β)u² − κ²)
        beta, kap = 0.5, 2 * np.pi
        u = u0 * np.sqrt(0.5)  # u = U L √(M/EI)
        g_cl = kap * np.sqrt((1 - beta) * u**2 - kap**2) / 1.0
        assert abs(g_ref / g_cl - 1) < 1e-3
    assert abs(g_disc / g_ref - 1) < 0.01, (g_disc, g_ref)


def _fourier_transverse(s, lin, x):
    """|FFT| over the nodes of the transverse (y, z) node displacements of a reduced vector."""
    nn, N = s.n_nodes, s.n_elements
    full = np.zeros(3 * nn + 3 * N + nn, complex)
    full[lin.free] = lin.Z @ x
    return np.abs(np.fft.fft(full[:3 * nn].reshape(nn, 3)[:, 1:], axis=0)).sum(axis=1)


def test_periodic_growth_rate_in_time_domain(periodic_flow):
    """Nonlinear time integration (ImplicitMidpoint) of a small unstable wave on the periodic
    flowing tube: the exponential growth of its n = 1 amplitude equals (T1) within 1 %.

    Why the initial state also carries a stable n = 2 travelling wave of larger amplitude b:
    a closed periodic tube with a constant flow area and a fixed period holds a fixed fluid
    volume, so Σ|d_e| = V/A0 is fixed, and Σ|d_e| ≥ |period| with equality only for the
    straight tube. A transverse wave of amplitude a needs the extra length a²k²L/4: started on
    the unstable mode alone, the tube is *locked* (the mean pressure adjusts to stop the
    growth; at a ~ 1e-8 L the constraint is even degenerate to round-off and Newton fails).
    This is the model, not the scheme (docs/theory/discretisation.md §8). The travelling
    n = 2 wave has a constant length and supplies the length the n = 1 wave takes while
    a ≪ b; its effect on the n = 1 growth is O((a/b)², (bk)²) ≲ 1e-5 here. Linear modes
    of different n do not couple, and the n = 1 Fourier amplitude of a pure growing travelling
    wave is exactly ∝ e^{Re λ t}.

    Δt: the midpoint DEL is the implicit midpoint rule on (q, p), so each linear mode
    e^{λt} is advanced by the Cayley factor (1 + λΔt/2)/(1 − λΔt/2), i.e. the measured rate
    is Re λ_Δt = Re log(Cayley)/Δt = Re λ (1 + O((|λ|Δt)²)); with |λ| ≈ 60 s⁻¹ and
    Δt = 2 ms the shift from Re λ is ≈ 0.2 %, and the time-domain rate is compared with the
    Cayley-mapped discrete eigenvalue to 1e-4 (measured ≈ 1e-5 and 3e-7) and with (T1) to 1 %."""
    tube, s, st, lin, md = periodic_flow
    k = int(np.argmax(md.lam.real))
    lam = md.lam[k]
    # reservoir: a neutral mode whose transverse shape is the n = 2 wave
    res = None
    for j in np.argsort(np.abs(md.lam.imag)):
        lj = md.lam[j]
        if abs(lj.real) < 1e-6 * abs(lj) and lj.imag > 1.0:
            F = _fourier_transverse(s, lin, md.shapes[:, j])
            if F[2] + F[-2] > 0.9 * F.sum():
                res = j
                break
    assert res is not None
    # amplitudes: max reduced component (rotations ≈ k × displacement) 1e-8 and 1e-3
    st0 = perturbed_state(s, st, lin, np.stack([md.shapes[:, k], md.shapes[:, res]], 1),
                          [lam, md.lam[res]], [1e-8, 1e-3])
    dt = 2e-3
    n_steps = int(round(4.0 / lam.real / dt))  # four e-foldings
    sol = simulate(s, ImplicitMidpoint(dt), st0, t1=n_steps * dt, save_every=2)
    assert sol.stats["newton_failures"] == 0
    t = sol["time"]
    c = np.fft.fft(sol["position"][:, :, 1:], axis=1)
    amp = np.sqrt((np.abs(c[:, 1]) ** 2 + np.abs(c[:, -1]) ** 2).sum(axis=1))
    assert amp.max() < 1e-5 * s.n_nodes  # node amplitude ≪ 1e-3 L: linear regime
    slope, icpt = np.polyfit(t, np.log(amp), 1)
    assert np.abs(np.log(amp) - (slope * t + icpt)).max() < 1e-3  # a clean exponential
    lam_dt = np.log((1 + lam * dt / 2) / (1 - lam * dt / 2)) / dt
    assert abs(slope / lam_dt.real - 1) < 1e-4, (slope, lam_dt)
    g_ref = t1_growth(tube, 2 * np.pi, 16.0)
    assert abs(slope / g_ref - 1) < 0.01, (slope, g_ref)


@pytest.mark.parametrize("law,dt,t1", [
    (ConstantArea(A0), 5e-3, 50.0),
    (StrainArea(A0, a_stretch=-0.5, a_curvature=-0.005), 2.5e-3, 5.0),
], ids=["constant-area", "strain-area"])
def test_ring_with_flow_conserves_over_1e4_steps(law, dt, t1):
    # closed ring with flow, perturbed: conservative. Constant area: 1e4 steps of 5 ms.
    # Strain-dependent area (a_Γ, a_κ ≠ 0, K_eff > 0 throughout): 2000 steps of 2.5 ms. At
    # 5 ms the strain-dependent ring drifts (0.2 % → 0.4 % over 10 s), which this criterion
    # catches: the area law couples the fast axial/shear modes (≈ 400 rad/s at N = 12, ωΔt ≈ 2
    # at 5 ms) to the flow, and a symplectic step that does not resolve them only keeps the
    # energy bounded once ωΔt ≲ 1 (docs/theory/discretisation.md §8). Short-time energy
    # errors are O(Δt²) (measured 3.0e-5, 7.6e-6, 1.9e-6 at Δt = 1, 0.5, 0.25 ms over 0.1 s).
    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=200.0, mass_per_length=1.0,
                       rotary_inertia=1e-2, fluid_density=0.5 / A0, area_law=law,
                       natural_curvature=[0.0, 0.0, 2 * np.pi])
    N = 12
    s = tube_system(tube, 1.0, N, topology="ring")
    ref = initial_state(s)
    r = np.asarray(ref.config.r).copy()
    phi = 2 * np.pi * np.arange(N) / N
    r[:, 2] += 0.01 * np.sin(2 * phi)
    v = np.zeros_like(r)
    v[:, 0] = 0.05 * np.cos(3 * phi)
    st = initial_state(s, position=r, velocity=v, flow_speed=1.0)
    n_steps = int(round(t1 / dt))
    sol = simulate(s, ImplicitMidpoint(dt), st, t1=t1, save_every=n_steps // 100)
    assert sol.stats["newton_failures"] == 0 and len(sol["time"]) == 101
    E = sol["energy_total"]
    dE = np.abs(E - E[0]) / E[0]
    # bounded O((ωΔt)²) error (fastest excited modes ωΔt ≈ 0.5) with no secular growth: a
    # linear drift would make the second half's error about twice the first half's
    assert dE.max() < 1e-2
    assert dE[50:].max() < 2.0 * dE[:50].max()
    V = sol["fluid_volume"]
    assert np.abs(V - V[0]).max() < 1e-13 * V[0]
    assert sol["constraint_residual"].max() < 1e-11 * A0 / N  # Newton tolerance × A0 Δs
    # discrete Noether momenta: exact up to the Newton tolerance accumulated over 1e4 steps;
    # scale = momentum of the circulating fluid ρ A0 U L (the net momenta are ~0 here)
    pscale = 0.5 * 1.0 * 1.0
    for name in ("momentum_linear", "momentum_angular"):
        P = sol[name]
        assert np.abs(P - P[0]).max() < 1e-9 * pscale, name


def test_dynamic_cross_section_volume_flux_and_bernoulli():
    # hose with a_Γ, a_κ ≠ 0 bent by a tip load with steady flow: steady pressure obeys
    # Bernoulli p + ½ρU² = const (exactly, in the discrete steady state) and p = p_ext at the
    # outlet; the flow speed varies along the bent tube because A does
    rho = 1000.0
    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=1e4, mass_per_length=1.0,
                       rotary_inertia=1e-3, fluid_density=rho,
                       area_law=StrainArea(A0, a_stretch=-0.8, a_curvature=-0.1))
    s = tube_system(tube, 1.0, 16, left="clamped", right="free",
                    inflow=Inflow.constant_speed(0.5), outlet_pressure=50.0,
                    loads=[point_force(-1, [0.0, 0.0, -2.0])])
    eq = equilibrium(s, steps=3)
    from flexitube.dynamics import frame_numpy

    f = frame_numpy(s, eq.state)
    p, U = f["pressure"], f["flow_speed"]
    H = p + 0.5 * rho * U**2
    assert np.ptp(U) > 1e-3 * U.mean()
    assert np.abs(H - H[-1]).max() < 1e-9 * abs(H).max()
    assert abs(p[-1] - 50.0) < 1e-8 * 50.0 + 1e-9 * 0.5 * rho * U[-1] ** 2
    assert np.allclose(f["volume_flux"], f["volume_flux"][0], rtol=1e-12)
    # release the load: unsteady flow, volume and continuity hold exactly at every step
    s2 = s.replace(loads=(point_force(-1, [0.0, 0.0, 0.0]),))
    dt = 2e-3
    # (the well-posedness watch is tested in test_dynamics_collapse.py; here p ≈ 50 Pa, so
    # K_eff = EI − 2a_κA0p ≈ EI, and its per-frame power iteration would only cost time)
    sol = simulate(s2, ImplicitMidpoint(dt), eq.state, t1=0.1, save_every=1,
                   check_wellposed=False)
    assert sol["constraint_residual"].max() < 1e-11 * A0 / 16  # Newton tol × A0Δs
    # discrete continuity at the final state: node fluxes (RATTLE velocities) differ along
    # the tube by exactly −V̇_e, V̇_e the rate of A(Ω̄,Γ)|Γ|Δs along the wall velocity
    import jax

    from flexitube.dynamics import discrete as dd
    from flexitube.dynamics import project_velocity

    fin = sol.final
    v, _ = project_velocity(s2, fin.config, fin.momentum, fin.t)
    wall = dd.Tangent(v.r, v.w, 0 * v.chi)
    Vdot = jax.jvp(lambda e: dd.geometric_volumes(s2, dd.retract(fin.config, e)),
                   (dd.zeros_like_tangent(fin.config),), (wall,))[1]
    dPhi = np.diff(np.asarray(v.chi))
    assert np.abs(dPhi + np.asarray(Vdot)).max() < 1e-10 * np.abs(v.chi).max()
    assert np.abs(dPhi).max() > 1e-4 * np.abs(v.chi).max()  # the flux does vary


@pytest.mark.parametrize("kind", ["open-flow-curvature", "ring-flow"])
def test_banded_jacobian_matches_dense(kind):
    import jax

    from flexitube._jax import jnp
    from flexitube.dynamics import banded
    from flexitube.dynamics.layout import blocks, make_layout, unblocks

    law = StrainArea(A0, a_stretch=-0.5, a_curvature=-0.1)
    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=100.0, mass_per_length=1.0,
                       rotary_inertia=1e-2, fluid_density=100.0, area_law=law)
    if kind == "ring-flow":
        s = tube_system(tube, 1.0, 6, topology="ring")
    else:
        s = tube_system(tube, 1.0, 7, left="clamped", right="free",
                        inflow=Inflow.constant_speed(1.0))
    lay = make_layout(s)
    st = initial_state(s)
    # the step residual as a function of X, as the integrator builds it
    F, X0, _, _ = ImplicitMidpoint(1e-2)._problem(s, st)
    X0 = X0 + 1e-3
    fb = lambda Xb: blocks(lay, F(unblocks(lay, Xb))[0])  # noqa: E731
    # jitted: op-by-op evaluation would compile every primitive separately
    lo, d, up = jax.jit(lambda Xb: banded.jacobian_blocks(fb, Xb, s.cyclic))(blocks(lay, X0))
    n, B = lo.shape[0], lo.shape[1]
    J = np.asarray(jax.jit(jax.jacfwd(lambda x: fb(x.reshape(n, B)).ravel()))(
        blocks(lay, X0).ravel()))
    Jb = np.zeros_like(J)
    for k in range(n):
        Jb[k * B:(k + 1) * B, k * B:(k + 1) * B] = d[k]
        for off, blk in ((-1, lo), (1, up)):
            kk = k + off
            if s.cyclic or 0 <= kk < n:
                kk %= n
                Jb[k * B:(k + 1) * B, kk * B:(kk + 1) * B] += np.asarray(blk[k])
    assert np.abs(Jb - J).max() < 1e-10 * np.abs(J).max()
    x = jax.jit(lambda lo, d, up: banded.solve(banded.factor(lo, d, up, s.cyclic),
                                               jnp.ones((n, B))))(lo, d, up)
    assert np.abs(J @ np.asarray(x).ravel() - 1).max() < 1e-8


def test_cyclic_frames_report_flow_and_rigid_motion():
    # uniform flow U in a ring and in a periodic tube whose period vector is tilted and
    # shorter than L (compressed straight tube): frame_numpy reports flow speed U and volume
    # flux A0·U on every element/node (ConstantArea: Q = A0|Γ|, so U = Φ/A0 whatever the
    # stretch), the rigid rotation of the ring its exact node velocities W e_z × (r − c) and
    # body angular velocities W E3; the flowing straight periodic tube is a relative
    # equilibrium: it stays at rest, straight along the period, with the same flow
    from flexitube.dynamics import frame_numpy

    U, W, N = 1.7, 0.8, 8
    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=200.0, mass_per_length=1.0,
                       rotary_inertia=1e-2, fluid_density=0.5 / A0,
                       area_law=ConstantArea(A0), natural_curvature=[0.0, 0.0, 2 * np.pi])
    s = tube_system(tube, 1.0, N, topology="ring")
    r = np.asarray(initial_state(s).config.r)
    v = W * np.cross([0.0, 0.0, 1.0], r - r.mean(axis=0))
    w = np.tile([0.0, 0.0, W], (N, 1))
    f = frame_numpy(s, initial_state(s, velocity=v, angular_velocity=w, flow_speed=U))
    assert np.abs(f["flow_speed"] - U).max() < 1e-13 * U
    assert np.abs(f["volume_flux"] - A0 * U).max() < 1e-13 * A0 * U
    assert np.abs(f["velocity"] - v).max() < 1e-13 * W
    assert np.abs(f["angular_velocity"] - w).max() < 1e-13 * W

    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=200.0, mass_per_length=1.0,
                       rotary_inertia=1e-2, fluid_density=0.5 / A0, area_law=ConstantArea(A0))
    D = 0.9 * np.array([0.6, 0.0, 0.8])
    s = tube_system(tube, 1.0, N, topology="periodic", period_vector=D)
    assert np.allclose(s.period_vector, D)
    st = initial_state(s, flow_speed=U)
    r0 = np.asarray(st.config.r)
    assert np.allclose(r0[1] - r0[0], D / N) and np.allclose(r0[-1] + D / N - r0[0], D)
    sol = simulate(s, ImplicitMidpoint(1e-2), st, t1=0.2, save_every=5)
    assert np.abs(sol["flow_speed"] - U).max() < 1e-12 * U
    assert np.abs(sol["volume_flux"] - A0 * U).max() < 1e-12 * A0 * U
    assert np.abs(sol["position"] - r0).max() < 1e-12
    assert np.abs(sol["velocity"]).max() < 1e-10
    np.testing.assert_allclose(sol["strain_Gamma"][..., 0], 0.9, rtol=1e-12)
    # a translating periodic tube: the node velocities are reported as given
    vt = np.tile([0.3, -0.2, 0.1], (N, 1))
    f = frame_numpy(s, initial_state(s, velocity=vt, flow_speed=U))
    assert np.abs(f["velocity"] - vt).max() < 1e-13
    assert np.abs(f["flow_speed"] - U).max() < 1e-13 * U


def test_ring_initial_velocity_is_made_consistent_with_the_closed_volume():
    # a radially breathing ring with a stretch-dependent area would change the total tube
    # volume, which the incompressible fluid of a closed ring forbids: initial_state projects
    # the velocity onto the constraint, so that the reported fluxes satisfy discrete
    # continuity Φ_{e+1} − Φ_e = −V̇_e on every element, the wrap-around one included
    import jax

    from flexitube.dynamics import discrete as dd
    from flexitube.dynamics import frame_numpy

    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=200.0, mass_per_length=1.0,
                       rotary_inertia=1e-2, fluid_density=0.5 / A0,
                       area_law=StrainArea(A0, a_stretch=-0.5),
                       natural_curvature=[0.0, 0.0, 2 * np.pi])
    N = 8
    s = tube_system(tube, 1.0, N, topology="ring")
    cfg = initial_state(s).config
    r = np.asarray(cfg.r)
    er = r - r.mean(axis=0)
    er /= np.linalg.norm(er, axis=1, keepdims=True)
    phi = 2 * np.pi * np.arange(N) / N
    v = 0.1 * er + 0.05 * np.sin(2 * phi)[:, None] * er
    st = initial_state(s, velocity=v, flow_speed=1.0)
    f = frame_numpy(s, st)
    wall = dd.Tangent(jax.numpy.asarray(f["velocity"]), jax.numpy.asarray(f["angular_velocity"]),
                      jax.numpy.zeros(N))
    Vdot = np.asarray(jax.jvp(lambda e: dd.geometric_volumes(s, dd.retract(st.config, e)),
                              (dd.zeros_like_tangent(st.config),), (wall,))[1])
    Phi = f["volume_flux"]
    assert np.abs(np.roll(Phi, -1) - Phi + Vdot).max() < 1e-12 * A0
    assert abs(Vdot.sum()) < 1e-14 * A0  # the total volume is kept
    assert np.abs(Vdot).max() > 1e-3 * A0  # the n = 2 part of the breathing is kept
