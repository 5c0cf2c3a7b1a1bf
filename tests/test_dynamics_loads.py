"""Non-conservative loads of the discrete model against closed forms: Kelvin–Voigt damping
and linear drag in the linearisation (proportional damping) and in time (uniform
translation decaying under drag), time-dependent point forces and moments in the implicit
integrator (momentum balance, load work), and the static sag of a cantilever under gravity."""

import numpy as np

from flexitube._jax import jnp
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

# EI = 1, m = 1, L = 1; shear/axial stiffness 1e3 and rotary inertia 1e-3 keep the system
# small and well conditioned (every statement below is exact for any stiffness)
TUBE = Tube.create(bending_stiffness=1.0, shear_stiffness=1e3, mass_per_length=1.0,
                   rotary_inertia=1e-3)


def _paired(lam_damped, lam_ref, tol):
    """Every reference eigenvalue has a damped one within ``tol`` (relative)."""
    for z in lam_ref:
        d = np.min(np.abs(lam_damped - z)) / abs(z)
        assert d < tol, (z, d)


def test_kelvin_voigt_and_drag_are_proportional_damping():
    # Kelvin–Voigt with one retardation time α on every strain makes C = αK (K the elastic
    # stiffness of the unloaded straight rod); linear drag with c/m = c_r/J and a diagonal
    # (lumped) mass makes C = (c/m)M. Both are proportional damping: each undamped mode ω
    # becomes the roots of λ² + (α ω² + c/m) λ + ω² = 0 (Rayleigh damping). This checks the
    # damping matrix C of the linearisation, assembled from the dissipation by autodiff,
    # against the undamped K and M of the same system.
    N, alpha, c = 12, 2e-3, 0.4
    base = tube_system(TUBE, 1.0, N, left="clamped", right="free", lumped_mass=True)
    ref = linearise(base, initial_state(base))
    w = np.sqrt(np.linalg.eigvals(np.linalg.solve(ref.M, ref.K)).real)
    w = np.sort(w)[:12]  # the bending/torsion modes up to ≈ 1e3 rad/s
    for kv, drag in ((alpha, 0.0), (0.0, c), (alpha, c)):
        s = tube_system(TUBE, 1.0, N, left="clamped", right="free", lumped_mass=True,
                        kelvin_voigt=kv, drag=drag, drag_rotational=drag * 1e-3)
        lin = linearise(s, initial_state(s))
        assert np.allclose(lin.K, ref.K, rtol=0, atol=1e-9 * np.abs(ref.K).max())
        assert np.allclose(lin.M, ref.M, rtol=0, atol=1e-12 * np.abs(ref.M).max())
        z = kv * w**2 + drag
        lam_ref = np.concatenate([(-z + np.sqrt(z**2 - 4 * w**2 + 0j)) / 2,
                                  (-z - np.sqrt(z**2 - 4 * w**2 + 0j)) / 2])
        lam = modes(lin).lam
        # dense eigenvalues of a well-conditioned 100-dof pencil: 1e-8 is round-off × κ
        _paired(np.concatenate([lam, np.conj(lam)]), lam_ref, 1e-8)


def test_drag_decays_a_uniform_translation_at_the_cayley_rate():
    # free–free rod translating uniformly at v0 with drag c per length: v(t) = v0 e^{−ct/m}
    # exactly; the implicit midpoint rule gives the Cayley factor (1 − cΔt/2m)/(1 + cΔt/2m)
    # per step to round-off (the elastic forces stay zero: no strain), and the dissipated
    # energy is ½ m L (v0² − v²)
    N, c, dt, n = 6, 2.0, 0.01, 40
    s = tube_system(TUBE, 1.0, N, left="free", right="free", drag=c)
    v0 = np.array([0.3, -0.2, 0.5])
    st = initial_state(s, velocity=np.tile(v0, (N + 1, 1)))
    sol = simulate(s, ImplicitMidpoint(dt), st, t1=n * dt, save_every=1)
    k = np.arange(len(sol["time"]))
    factor = ((1 - 0.5 * c * dt) / (1 + 0.5 * c * dt)) ** k
    v = sol["velocity"]
    # to the Newton tolerance (1e-12 on the scaled update; measured 3e-13 after 40 steps)
    assert np.abs(v - factor[:, None, None] * v0).max() < 2e-12
    assert np.abs(sol["momentum_linear"] - factor[:, None] * v0).max() < 1e-12
    diss = 0.5 * np.sum(v0**2) * (1 - factor**2)
    assert np.abs(sol["energy_dissipated"] - diss).max() < 1e-12
    q = sol["quaternion"]
    assert np.abs(np.linalg.norm(q, axis=-1) - 1).max() < 1e-14


def test_time_dependent_force_and_moment_balance_momenta():
    # free–free rod in space pushed by a dead force F(t) on node 2 and a dead moment M(t) on
    # element 4: the discrete Noether theorem with forcing gives
    #   P_k = P_0 + Σ_j Δt F(t_j + Δt/2)                     (to the Newton tolerance)
    # (the implicit rule applies dead loads at the half step); the angular momentum about the
    # origin follows Σ Δt (M + r × F) to O(Δt²); the energy gained is the load work. |q| stays
    # 1 to round-off (frames are updated on the group).
    N, dt, n = 8, 5e-3, 200
    F = lambda t: jnp.array([0.2 * jnp.sin(3.0 * t), 0.0, 0.1 * t])  # noqa: E731
    M = lambda t: jnp.array([0.0, 0.05 * jnp.cos(2.0 * t), 0.02])  # noqa: E731
    s = tube_system(TUBE, 1.0, N, left="free", right="free",
                    loads=[point_force(2, function=F), point_moment(4, function=M)])
    sol = simulate(s, ImplicitMidpoint(dt), initial_state(s), t1=n * dt, save_every=1)
    assert sol.stats["newton_failures"] == 0
    t = sol["time"]
    mid = t[:-1] + 0.5 * dt
    Fm = np.array([np.asarray(F(x)) for x in mid])
    P_ref = np.concatenate([[np.zeros(3)], np.cumsum(dt * Fm, axis=0)])
    assert np.abs(sol["momentum_linear"] - P_ref).max() < 1e-9 * np.abs(P_ref).max()
    # angular momentum: fine quadrature of M + r₂ × F along the computed trajectory
    r2 = sol["position"][:, 2]
    tq = np.array([np.asarray(M(x)) for x in t]) + np.cross(
        r2, np.array([np.asarray(F(x)) for x in t]))
    L_ref = np.concatenate([[np.zeros(3)], np.cumsum(0.5 * dt * (tq[1:] + tq[:-1]), axis=0)])
    err = np.abs(sol["momentum_angular"] - L_ref).max() / np.abs(L_ref).max()
    # O(Δt²) — trapezoid sums vs the scheme's midpoint impulses, (3 rad/s · Δt)² ≈ 2e-4 —
    # measured 2.5e-5
    assert err < 1e-3, err
    # the energy gained is the work of the loads, to O(Δt²) (measured 3e-6 relative)
    dE = sol["energy_total"] - sol["energy_total"][0]
    W = sol["energy_load_work"]
    assert np.abs(dE - W).max() < 1e-4 * np.abs(W).max(), np.abs(dE - W).max()
    assert np.abs(np.linalg.norm(sol["quaternion"], axis=-1) - 1).max() < 1e-13


def test_cantilever_sag_under_gravity():
    # small uniform load q = m g on a clamped–free beam: tip deflection q L⁴ / (8 EI) (Euler–
    # Bernoulli), plus the shear deflection q L² / (2 GA); the geometric nonlinearity changes
    # it by O((qL³/EI)²) = 1e-6 relative. The discrete error is O(Δs²) (≈ 1e-3 at N = 32):
    # order 2 between N = 16 and 32, and the Richardson extrapolation of the two hits the
    # closed form to the 1e-6 of the neglected nonlinearity (measured 1.2e-8).
    g = 1e-3
    GA = 1e3
    ref = g / 8 + g / (2 * GA)
    tip = {}
    for N in (16, 32):
        s = tube_system(TUBE, 1.0, N, left="clamped", right="free",
                        gravity=[0.0, 0.0, -g])
        tip[N] = -float(equilibrium(s).state.config.r[-1, 2])
    order = np.log2((tip[16] - ref) / (tip[32] - ref))
    assert abs(order - 2) < 0.05, (order, tip)
    assert abs((4 * tip[32] - tip[16]) / 3 / ref - 1) < 1e-6, tip


def test_buckled_column_matches_the_elastica():
    # post-buckling equilibrium: pinned column, right end sliding along x, end thrust
    # P = 1.2 π² EI/L². The inextensible elastica (Euler) gives, with α = √(P/EI) and the
    # modulus k = sin(θ₀/2) from 2K(k) = αL: midspan deflection 2k/α and end shortening
    # L − 2(2E(k) − K(k))/α. Extension and shear change these by O(P/EA) = 1e-6; the discrete
    # error is O(Δs²): Richardson extrapolation of N = 16 and 32 against the closed form.
    from scipy.optimize import brentq
    from scipy.special import ellipe, ellipk

    from flexitube.dynamics import Pinned
    from flexitube.model.rotations import quat_from_matrix

    rod = Tube.create(bending_stiffness=1.0, shear_stiffness=1e7, mass_per_length=1.0,
                      rotary_inertia=1e-6)
    P = 1.2 * np.pi**2
    alpha = np.sqrt(P)
    m = brentq(lambda m: 2 * ellipk(m) - alpha, 1e-9, 0.99)
    k = np.sqrt(m)
    defl_ref = 2 * k / alpha
    short_ref = 1.0 - 2 * (2 * ellipe(m) - ellipk(m)) / alpha
    vals = {}
    for N in (16, 32):
        s = tube_system(rod, 1.0, N, left=Pinned(), right=Pinned(sliding=True),
                        loads=[point_force(-1, [-P, 0.0, 0.0])])
        # guess on the buckled branch: a half sine of amplitude 0.3 L in the x–z plane
        x = np.linspace(0.0, 1.0, N + 1)
        r = np.stack([0.9 * x, 0 * x, 0.3 * np.sin(np.pi * x)], axis=1)
        d = np.diff(r, axis=0)
        th = np.arctan2(d[:, 2], d[:, 0])
        R = np.zeros((N, 3, 3))
        R[:, 0, 0] = R[:, 2, 2] = np.cos(th)
        R[:, 2, 0], R[:, 0, 2] = np.sin(th), -np.sin(th)
        R[:, 1, 1] = 1.0
        guess = initial_state(s, position=r, quaternion=np.asarray(quat_from_matrix(R)))
        eq = equilibrium(s, guess, steps=1)
        rr = np.asarray(eq.state.config.r)
        vals[N] = (abs(rr[N // 2, 2]), 1.0 - rr[-1, 0])  # midspan node, sliding end
    for i, ref in ((0, defl_ref), (1, short_ref)):
        e16, e32 = vals[16][i] - ref, vals[32][i] - ref
        assert abs(np.log2(e16 / e32) - 2) < 0.1, (i, e16, e32)
        assert abs((4 * vals[32][i] - vals[16][i]) / 3 - ref) < 1e-5 * ref, (i, vals, ref)


def test_a_heavy_cantilever_hangs_along_gravity():
    # γ = mgL³/EI = 1000, clamped at 30° to gravity: the continuation's fixed four load
    # steps failed at the first (Newton from the reference shape), the halved steps reach
    # the hanging equilibrium. Beyond a boundary layer of length ℓ = √(EI/T), T ≈ mgL the
    # tension at the clamp, the tube hangs along g, offset sideways by ℓ sin 30° (linear
    # boundary-layer theory, relative corrections O(ℓ/L) = 3 %, and O(Δs/ℓ)² with Δs ≈ ℓ
    # here: 10 % allowed, measured 4 %); stretched by T/EA ≈ 1 % at the clamp.
    G = 1000.0
    down = np.array([np.cos(np.pi / 6), 0.0, -np.sin(np.pi / 6)])  # 30° from the axis
    tube = Tube.create(bending_stiffness=1.0, shear_stiffness=1e5, mass_per_length=1.0,
                       rotary_inertia=1e-3)
    s = tube_system(tube, 1.0, 32, left="clamped", right="free", gravity=list(G * down))
    eq = equilibrium(s, steps=4)
    tip = np.asarray(eq.state.config.r)[-1]
    along = tip @ down
    offset = np.linalg.norm(tip - along * down)
    ell = np.sqrt(1.0 / (G * 1.0))
    assert abs(offset / (ell * np.sin(np.pi / 6)) - 1) < 0.1, offset
    assert 1.0 < along < 1.01, along
