"""Short-wave well-posedness of the shear and axial waves of a flowing tube
(docs/theory/discretisation.md §8.1): the thresholds (1 − β)MU² < k'GA − P_eff and
mMa_Γ²U²/(m + Ma_Γ²) < EA − 2A0a_Γp of :mod:`flexitube.dynamics.wellposed` are where the
continuum's dispersion relations (T1)/(L1) (:mod:`flexitube.stability.dispersion`, an
independent implementation) turn Hadamard ill-posed — growth ∝ k without bound — and a
simulation that crosses one stops with the reason."""

import numpy as np
import pytest

from flexitube.dynamics import ImplicitMidpoint, Inflow, initial_state, simulate, tube_system
from flexitube.dynamics.wellposed import critical_flow_speeds, flow_margins
from flexitube.model import Tube
from flexitube.stability.dispersion import dispersion
from flexitube.stability.linearisation import BaseState


def hose(a_stretch=0.0, a_curvature=0.0):
    return Tube.hollow_circular(inner_radius=0.008, outer_radius=0.011, youngs_modulus=5e6,
                                wall_density=2085.2, fluid_density=1000.0,
                                a_stretch=a_stretch, a_curvature=a_curvature)


CASES = [  # (name, tube, pressure Pa, branch of the continuum)
    ("shear", hose(), 0.0, "transverse"),
    ("shear, pressure and area law", hose(-0.5, -1e-4), 2e4, "transverse"),
    ("axial, pressure", hose(-0.5, -1e-4), 2e4, "longitudinal"),
    ("axial, suction", hose(-0.5), -3e4, "longitudinal"),
]


@pytest.mark.parametrize("name,tube,p,branch", CASES, ids=[c[0] for c in CASES])
def test_thresholds_are_where_the_continuum_turns_ill_posed(name, tube, p, branch):
    u_shear, u_axial = critical_flow_speeds(tube, p)
    u_c = u_shear if branch == "transverse" else u_axial
    assert 10 < u_c < 1e3  # m/s: the hose's 36 m/s (shear) and 142 m/s (axial)
    k = np.array([1e4, 1e5])  # 1/m: short waves, far beyond any physical band
    for f, ill in ((0.99, False), (1.01, True)):
        base = BaseState(flow_speed=f * u_c, pressure=p, tension=0.0)
        growth = dispersion(tube, base, k, branch).omega.imag.max(axis=1)
        # the margins' sign is the verdict
        shear, axial = flow_margins(tube, f * u_c, p)
        assert (float(shear if branch == "transverse" else axial) < 0) == ill
        if ill:  # growth ∝ k: Im ω = k·Im c with the complex characteristic speed, up to
            # the lower-order terms of the symbol (measured 0.1 % at k = 1e4 1/m); a
            # well-posed branch would give a ratio of 1 (bounded growth)
            assert growth[0] > 1e3 and growth[1] / growth[0] == pytest.approx(10, rel=1e-2)
        else:  # real characteristic speeds: neutral to round-off of |ω| ~ 1e5–1e7 1/s
            assert np.all(growth < 1e-6 * k), growth


def test_a_run_beyond_the_shear_threshold_stops_with_the_reason():
    # one structure, two flow speeds (data): 3 % below the threshold the run completes,
    # 3 % above it stops at its first frame with a one-line reason
    tube = hose()
    u_c, _ = critical_flow_speeds(tube, 0.0)
    base = tube_system(tube, 1.0, 6, inflow=Inflow.constant_speed(1.0))
    integ = ImplicitMidpoint(1e-4)
    for f in (0.97, 1.03):
        s = base.replace(inflow_factor=f * u_c)
        sol = simulate(s, integ, initial_state(s), t1=4e-4, throw=False)
        if f < 1:
            assert sol.stats["status"] == "ok", sol.stats
        else:
            status = sol.stats["status"]
            assert status.startswith("ill-posed") and "shear waves" in status
            assert f"limit {u_c:.4g} m/s" in status and "\n" not in status
            assert len(sol["time"]) == 1 and np.isfinite(sol["position"]).all()


def test_a_state_without_flow_area_stops_the_run_with_the_reason():
    # a stretch law A = A0[1 + a_Γ(|Γ| − 1)] with a_Γ = −20 has no flow area beyond 5 %
    # stretch; a hose stretched by 6 % has A = A0(1 − 20·0.06) = −0.2 A0 < 0 in every
    # element: not a state of the model, so the run stops at its first frame and says why
    # (it used to integrate it and report "completed")
    from flexitube.dynamics.state import reference_config

    tube = Tube.hollow_circular(inner_radius=0.008, outer_radius=0.011, youngs_modulus=5e6,
                                wall_density=1200.0, fluid_density=1000.0, a_stretch=-20.0)
    s = tube_system(tube, 1.0, 6, inflow=Inflow.constant_speed(1.0))
    st = initial_state(s, position=np.asarray(reference_config(s).r) * 1.06)
    sol = simulate(s, ImplicitMidpoint(1e-3), st, t1=5e-3, throw=False)
    status = sol.stats["status"]
    assert status.startswith("outside the model's domain at t = 0 s: the flow area"), status
    assert "\n" not in status and len(sol["time"]) == 1
    A0 = np.pi * 0.008**2
    np.testing.assert_allclose(sol["area"][0], -0.2 * A0, rtol=1e-9)
