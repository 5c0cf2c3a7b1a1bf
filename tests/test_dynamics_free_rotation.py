"""The explicit integrator's rotational drift against the free rigid body integrated by SciPy.

For an axisymmetric section (J₂ = J₃) the drift is the exact flow (closed form); otherwise a
symmetric splitting of second order. Reference: Euler's equations π̇ = π × J⁻¹π with the
quaternion kinematics q̇ = ½ q ⊗ (0, J⁻¹π), integrated by DOP853 to 1e-13.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flexitube._jax import jnp
from flexitube.dynamics.explicit import _free_rotation
from flexitube.model.rotations import half_angle_cos_sinc, quat_mul


def _reference(q0, pi0, J, t):
    def rhs(_, y):
        q, pi = y[:4], y[4:]
        w = pi / J
        dq = 0.5 * np.asarray(quat_mul(jnp.asarray(q), jnp.concatenate([jnp.zeros(1),
                                                                       jnp.asarray(w)])))
        return np.concatenate([dq, np.cross(pi, w)])

    sol = solve_ivp(rhs, (0.0, t), np.concatenate([q0, pi0]), method="DOP853", rtol=1e-13,
                    atol=1e-14)
    return sol.y[:4, -1], sol.y[4:, -1]


def _flow(q0, pi0, J, t, steps, axisymmetric=False):
    q, pi = jnp.asarray(q0)[None], jnp.asarray(pi0)[None]
    for _ in range(steps):
        q, pi = _free_rotation(q, pi, jnp.asarray(J), t / steps, axisymmetric)
    return np.asarray(q[0]), np.asarray(pi[0])


def _q_error(q, q_ref):
    return min(np.linalg.norm(q - q_ref), np.linalg.norm(q + q_ref))


Q0 = np.array([0.8, 0.2, -0.4, 0.4]) / np.linalg.norm([0.8, 0.2, -0.4, 0.4])
PI0 = np.array([0.7, -1.3, 0.9])


@pytest.mark.parametrize("steps", [1, 40])
def test_axisymmetric_drift_is_the_exact_flow(steps):
    J = np.array([2.0, 1.0, 1.0])  # circular section: polar = 2 × bending inertia
    q_ref, pi_ref = _reference(Q0, PI0, J, 1.7)
    for axisymmetric in (True, False):  # the general path's T₃ rotations are by zero here
        # 1.7 s = 3 radians of precession: in one step (angles > 1 rad, libm sin/cos) or in
        # 40 (0.08 rad per step, the series branch); an exact flow composes exactly
        q, pi = _flow(Q0, PI0, J, 1.7, steps, axisymmetric)
        # exact up to the reference's tolerance and round-off
        assert _q_error(q, q_ref) < 1e-10
        assert np.abs(pi - pi_ref).max() < 1e-10


def test_general_inertia_drift_is_second_order_and_conservative():
    J = np.array([2.0, 1.0, 0.6])
    T = 1.0
    q_ref, pi_ref = _reference(Q0, PI0, J, T)
    errs = []
    for steps in (8, 16, 32):
        q, pi = _flow(Q0, PI0, J, T, steps)
        errs.append(_q_error(q, q_ref) + np.abs(pi - pi_ref).max())
        # every sub-flow is a rotation of π about a body axis: |π| (Casimir) is exact
        assert np.linalg.norm(pi) == pytest.approx(np.linalg.norm(PI0), rel=1e-13)
        # the spatial angular momentum Λπ is exact too (each piece is an exact flow)
        Lam = np.asarray(quat_mul(quat_mul(jnp.asarray(q), jnp.concatenate(
            [jnp.zeros(1), jnp.asarray(pi)])), jnp.asarray(q) * jnp.array([1., -1, -1, -1])))
        Lam0 = np.asarray(quat_mul(quat_mul(jnp.asarray(Q0), jnp.concatenate(
            [jnp.zeros(1), jnp.asarray(PI0)])), jnp.asarray(Q0) * jnp.array([1., -1, -1, -1])))
        assert np.abs(Lam - Lam0).max() < 1e-12
    slope = np.polyfit(np.log([8, 16, 32]), np.log(errs), 1)[0]
    assert -2.2 < slope < -1.8, (slope, errs)


def test_axisymmetric_flag_follows_the_tube():
    # the static flag that selects the exact drift is derived from the rotary inertia, also
    # when the tube of a system is replaced (a stale True would drop the T₃ correction)
    from flexitube.dynamics import tube_system
    from flexitube.model import Tube

    circ = Tube.create(bending_stiffness=1.0, shear_stiffness=10.0, mass_per_length=1.0,
                       rotary_inertia=[2e-3, 1e-3, 1e-3])
    s = tube_system(circ, 1.0, 4, lumped_mass=True)
    assert s.axisymmetric
    flat = circ.replace(rotary_inertia=jnp.array([2e-3, 1e-3, 0.6e-3]))
    assert not s.replace(tube=flat).axisymmetric
    assert not tube_system(flat, 1.0, 4, lumped_mass=True).axisymmetric


def test_half_angle_coefficients_to_round_off_on_both_branches():
    # series (every θ ≤ 1 rad) and libm (any θ > 1 rad in the array) against NumPy's libm
    theta = np.concatenate([[0.0, 1e-12, 1e-6, 1e-4], np.linspace(1e-3, 1.0, 997)])
    for th in (theta, np.concatenate([theta, [1.0 + 1e-12, 2.0, 3.1, 6.0]])):
        c, s = (np.asarray(a) for a in half_angle_cos_sinc(jnp.asarray(th**2)))
        c_ref = np.cos(0.5 * th)
        s_ref = np.where(th > 0, np.sin(0.5 * th) / np.where(th > 0, th, 1.0), 0.5)
        # a few ulp of numbers ≤ 1 (Horner's rule over 9 terms; libm's own rounding)
        assert np.abs(c - c_ref).max() < 4e-16
        assert np.abs(s - s_ref).max() < 4e-16
        # the unit quaternion (cos(θ/2), sin(θ/2) n̂) stays on the sphere to round-off
        assert np.abs(c**2 + (s * th) ** 2 - 1.0).max() < 4e-16
