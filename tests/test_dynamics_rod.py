"""Discrete rod without flow: statics (validation.md §5), beam frequencies (§1), Euler
buckling (§5), conservation and convergence order of the implicit integrator."""

import numpy as np
import pytest

from flexitube.dynamics import (
    ImplicitMidpoint,
    equilibrium,
    initial_state,
    linearise,
    modes,
    point_force,
    point_moment,
    simulate,
    tube_system,
)
from flexitube.model import Tube

# nearly inextensible, unshearable rod: EI = 1, L = 1; axial/shear stiffness 1e7 EI/L² keeps
# the extensibility correction to tip deflections ~1e-7 L (far below the asserted tolerances)
ROD = Tube.create(bending_stiffness=1.0, shear_stiffness=1e7, mass_per_length=1.0,
                  rotary_inertia=1e-6)


def tip_load_system(N, P=1.0):
    return tube_system(ROD, 1.0, N, left="clamped", right="free",
                       loads=[point_force(-1, [0.0, 0.0, -P])])


def test_large_deflection_tip_load_converges_at_second_order():
    # validation.md §5: P L²/EI = 1 → tip deflection 0.30172, shortening 0.05643, rotation
    # 0.46135 (inextensible elastica)
    errs = []
    vals = {}
    for N in (16, 32):
        eq = equilibrium(tip_load_system(N), steps=2)
        r = np.asarray(eq.state.config.r[-1])
        vals[N] = (-r[2], 1.0 - r[0])
        errs.append(abs(-r[2] - 0.30172))
    order = np.log2(errs[0] / errs[1])
    assert 1.8 < order < 2.2, order
    # Richardson extrapolation (second order) hits the 5-digit reference values
    defl = (4 * vals[32][0] - vals[16][0]) / 3
    short = (4 * vals[32][1] - vals[16][1]) / 3
    assert abs(defl - 0.30172) < 2e-5
    assert abs(short - 0.05643) < 2e-5
    assert errs[1] < 5e-4  # N = 32 alone: O(Δs²) ≈ 3.5e-4 L


def test_tip_rotation_tip_load():
    eq = equilibrium(tip_load_system(32), steps=2)
    q = np.asarray(eq.state.config.q[-1])  # last element, at s = L − Δs/2
    # rotation about −y: angle of the element tangent; the tip angle differs by O(Δs·κ(L))=0
    t = np.asarray(eq.state.config.r[-1] - eq.state.config.r[-2])
    ang = np.arctan2(-t[2], t[0])
    assert abs(ang - 0.46135) < 2e-3
    assert abs(2 * np.arcsin(np.linalg.norm(q[1:])) - 0.46135) < 2e-3


@pytest.mark.parametrize("turn", [0.25, 1.0])
def test_roll_up_by_end_moment(turn):
    # validation.md §5: uniform curvature M/EI; t = ML/EI; tip u = L(sin t/t − 1),
    # v = (L/t)(1 − cos t); t = 2π closes the circle
    N = 16
    tt = 2 * np.pi * turn
    s = tube_system(ROD, 1.0, N, left="clamped", right="free",
                    loads=[point_moment(-1, [0.0, -tt, 0.0])])
    eq = equilibrium(s, steps=4)
    r = np.asarray(eq.state.config.r[-1])
    Om = np.asarray(eq.state.config.q)
    ex, ez = np.sin(tt) / tt, (1 - np.cos(tt)) / tt
    # chords of the exact circle: tip error O(Δs²) ≈ (tt/N)²/24 relative
    assert np.hypot(r[0] - ex, r[2] - ez) < 0.5 * (tt / N) ** 2 / 6 + 1e-6
    if turn == 1.0:
        # the discrete polygon closes exactly (equally spaced chord directions)
        assert np.linalg.norm(r) < 1e-6
    assert Om.shape == (N, 4)


def test_shearable_cantilever_small_tip_force():
    # validation.md §5: δ = F L/S + F L³/(3 EI) (Timoshenko cantilever, small load)
    S = 20.0
    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=[1e7, S, S], mass_per_length=1.0,
                       rotary_inertia=1e-6)
    F = 1e-4
    vals = []
    for N in (16, 32):
        s = tube_system(tube, 1.0, N, left="clamped", right="free",
                        loads=[point_force(-1, [0.0, 0.0, -F])])
        vals.append(-float(equilibrium(s).state.config.r[-1, 2]))
    d = (4 * vals[1] - vals[0]) / 3
    exact = F / S + F / 3.0
    assert abs(d / exact - 1) < 1e-4


# ---------------------------------------------------------------- frequencies and buckling

BC = {
    # (left, right, index of the loaded node, axial direction of the compressive load)
    "clamped-free": ("clamped", "free", [1.8751040687, 4.6940911330, 7.8547574382], 0.25),
    "pinned-pinned": ("pinned", "pinned-sliding", [np.pi, 2 * np.pi, 3 * np.pi], 1.0),
    "clamped-clamped": ("clamped", "clamped-sliding", [4.7300407449, 7.8532046241,
                                                       10.9956078380], 4.0),
}


def bending_frequencies(lin):
    md = modes(lin, max_frequency=3000.0)
    w = np.sort(md.lam.imag[md.lam.imag > 1.0])
    # transverse modes come in (y, z) pairs; drop torsion/axial by taking the pairs
    pairs = [w[i] for i in range(len(w) - 1) if abs(w[i + 1] - w[i]) < 1e-6 * w[i]]
    return np.array(pairs[::1])


@pytest.mark.parametrize("name", list(BC))
def test_beam_frequencies_and_euler_buckling(name):
    left, right, lams, pcoef = BC[name]
    N = 50
    s0 = tube_system(ROD, 1.0, N, left=left, right=right,
                     loads=[point_force(-1, [0.0, 0.0, 0.0])])
    lin = linearise(s0, initial_state(s0))
    w = bending_frequencies(lin)
    # validation.md §1: ω_n = λ_n² √(EI/(m L⁴)); rotary inertia 1e-6 shifts by < 1e-5
    rel = w[:3] / np.array(lams) ** 2 - 1
    assert np.all(np.abs(rel) < 5e-3), rel
    # Euler buckling (validation.md §5): P_cr = pcoef π² EI/L². K(P) is affine in the dead
    # load up to O(P/EA) = 1e-6, so P_cr is the smallest positive root of det(K0 + P K1).
    P1 = 1.0
    s1 = s0.replace(loads=(point_force(-1, [-P1, 0.0, 0.0]),))
    eq = equilibrium(s1)
    K0, K1 = lin.K, (linearise(s1, eq.state).K - lin.K) / P1
    import scipy.linalg as sla

    ev = sla.eigvals(K0, -K1)
    ev = np.real(ev[np.isfinite(ev) & (np.abs(ev.imag) < 1e-8 * np.abs(ev))])
    Pcr = ev[ev > 1e-6].min()
    assert abs(Pcr / (pcoef * np.pi**2) - 1) < 5e-3, Pcr


# ---------------------------------------------------------------- time integration


def test_energy_momentum_conservation_free_rod():
    # free–free rod tumbling in space: conservative; energy bounded (no drift), linear and
    # angular momentum exact to the Newton tolerance (discrete Noether theorem)
    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=100.0, mass_per_length=1.0,
                       rotary_inertia=1e-2)
    N = 8
    s = tube_system(tube, 1.0, N, left="free", right="free")
    x = np.linspace(0, 1, N + 1)
    v = np.stack([0.1 + 0 * x, 0.5 * np.sin(np.pi * x), 0.3 * (x - 0.5)], axis=1)
    st = initial_state(s, velocity=v, angular_velocity=np.tile([0.5, 0.0, 0.2], (N, 1)))
    sol = simulate(s, ImplicitMidpoint(5e-3), st, t1=20.0, save_every=50)
    E = sol["energy_total"]
    assert sol.stats["newton_failures"] == 0
    # energy error bounded by O(Δt²) and not drifting: compare the two halves of the run
    dE = np.abs(E - E[0]) / E[0]
    assert dE.max() < 2e-4
    half = len(E) // 2
    assert abs(dE[half:].max() - dE[:half].max()) < 0.5 * dE.max() + 1e-9
    P = sol["momentum_linear"]
    Lm = sol["momentum_angular"]
    assert np.abs(P - P[0]).max() < 1e-10 * np.abs(P[0]).max()
    assert np.abs(Lm - Lm[0]).max() < 1e-9 * np.abs(Lm[0]).max()


def test_time_convergence_order_two():
    # cantilever released under gravity: tip position at t = 0.5 for Δt, Δt/2, Δt/4 against
    # Δt/4 /4; the declared order of ImplicitMidpoint is 2
    # soft shear/rotary inertia keep every mode resolved at these steps (asymptotic regime)
    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=1e2, mass_per_length=1.0,
                       rotary_inertia=1e-2)
    s = tube_system(tube, 1.0, 8, left="clamped", right="free", gravity=[0.0, 0.0, -9.81])
    st = initial_state(s)

    def tip(dt):
        sol = simulate(s, ImplicitMidpoint(dt), st, t1=0.5, save_every=int(round(0.5 / dt)))
        return sol["position"][-1, -1]

    ref = tip(0.5 / 1024)
    errs = [np.linalg.norm(tip(0.5 / n) - ref) for n in (64, 128, 256)]
    slope = np.polyfit(np.log([1, 0.5, 0.25]), np.log(errs), 1)[0]
    assert abs(slope - ImplicitMidpoint.order) < 0.2, (slope, errs)


def test_space_convergence_order_two_in_time():
    # the cantilever of the time-order test released under gravity, tip position at
    # t = 0.25 s for N = 8, 16 against N = 32, all with the same Δt: the time error is
    # then (to leading order) the same for every N and cancels in the differences, which
    # measure the O(Δs²) error of the elements (consistent mass, bending stencil)
    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=1e2, mass_per_length=1.0,
                       rotary_inertia=1e-2)

    def tip(N):
        s = tube_system(tube, 1.0, N, left="clamped", right="free",
                        gravity=[0.0, 0.0, -9.81])
        sol = simulate(s, ImplicitMidpoint(0.25 / 128), initial_state(s), t1=0.25,
                       save_every=128)
        return sol["position"][-1, -1]

    ref = tip(32)
    errs = [np.linalg.norm(tip(n) - ref) for n in (8, 16)]
    # against the N = 32 reference, |tip_N − tip_32| ≈ C (Δs_N² − Δs_32²) = C Δs_N² (1 − (N/32)²)
    # for a second-order method: divide that factor out before measuring the order
    corr = [e / (1 - (n / 32) ** 2) for e, n in zip(errs, (8, 16), strict=True)]
    order = np.log2(corr[0] / corr[1])
    assert abs(order - 2) < 0.2, (order, errs)


def test_explicit_verlet_order_stability_and_conservation():
    from flexitube.dynamics import ExplicitVerlet

    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=1e2, mass_per_length=1.0,
                       rotary_inertia=1e-2)
    s = tube_system(tube, 1.0, 8, left="clamped", right="free", gravity=[0.0, 0.0, -9.81],
                    lumped_mass=True)
    st = initial_state(s)
    dts = ExplicitVerlet.stable_time_step(s, st)
    assert 1e-4 < dts < 1e-1
    # the reported step is 2/ω_max of the linearisation (dense eigenvalues of M⁻¹K at the
    # straight state, gravity off so that it is an equilibrium): power iteration converged
    s0 = tube_system(tube, 1.0, 8, left="clamped", right="free", lumped_mass=True)
    lin = linearise(s0, initial_state(s0))
    w_max = np.sqrt(np.max(np.linalg.eigvals(np.linalg.solve(lin.M, lin.K)).real))
    assert abs(ExplicitVerlet.stable_time_step(s0, initial_state(s0)) * w_max / 2 - 1) < 1e-3
    # and it is the limit: with every mode seeded (1e-6 random velocities; the planar release
    # alone never excites torsion), 10 % above it the fastest mode grows (|z| ≈ 2.4 per
    # step for ωΔt = 2.2) until the nonlinearity caps it with the energy 1e6 times the
    # gravity energy (measured 2e6; the rotations keep it finite); 10 % below it the energy
    # error stays at 3e-4 of it
    rng = np.random.default_rng(1)
    seeded = initial_state(s, velocity=1e-6 * rng.standard_normal((9, 3)),
                           angular_velocity=1e-6 * rng.standard_normal((8, 3)))
    for f, bounded in ((0.9, True), (1.1, False)):
        run_f = simulate(s, ExplicitVerlet(f * dts), seeded, t1=600 * f * dts,
                         save_every=100, throw=False)
        E = run_f["energy_total"]
        ratio = np.abs(E - E[0]).max() / np.abs(run_f["energy_gravity"]).max()
        assert (ratio < 1e-2) if bounded else (ratio > 1e3), (f, ratio)

    def run(dt, t1=0.5):
        sol = simulate(s, ExplicitVerlet(dt), st, t1=t1, save_every=int(round(t1 / dt)))
        return sol

    # convergence order 2 (tip position at t = 0.5 against Δt/16)
    n0 = int(np.ceil(0.5 / (0.5 * dts)))
    ref = run(0.5 / (16 * n0))["position"][-1, -1]
    errs = [np.linalg.norm(run(0.5 / (k * n0))["position"][-1, -1] - ref) for k in (1, 2, 4)]
    slope = np.polyfit(np.log([1, 0.5, 0.25]), np.log(errs), 1)[0]
    assert abs(slope - ExplicitVerlet.order) < 0.2, (slope, errs)
    # the same discrete Lagrangian as the implicit scheme: trajectories agree to O(Δt²)
    imp = simulate(s, ImplicitMidpoint(0.5 / (4 * n0)), st, t1=0.5, save_every=4 * n0)
    assert np.linalg.norm(imp["position"][-1, -1] - ref) < 10 * errs[-1] + 1e-9
    # energy bounded at 0.9 of the reported stable step over many steps, no drift
    sol = simulate(s, ExplicitVerlet(0.9 * dts), st, t1=2000 * 0.9 * dts, save_every=100)
    E = sol["energy_total"]
    scale = np.abs(sol["energy_gravity"]).max()
    assert np.abs(E - E[0]).max() < 0.05 * scale
    with pytest.raises(ValueError):
        ExplicitVerlet.check(tube_system(tube, 1.0, 8))  # consistent mass refused
