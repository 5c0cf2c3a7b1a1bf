"""The discrete nonlinear model linearised about its equilibrium agrees with the continuous
linearisation (flexitube.stability.geometric) for a pressurised hose whose flow area depends
on stretch and curvature (issue 3: agreement for the geometric model with shear, rotary
inertia, a_Γ and a_κ, not only in the classical limit).

At base pressure p0 = 0 the cross-section law has no effect on a straight tube
(docs/theory/geometric.md): the test compares at p0 = 0 (shear and rotary inertia) and at an
outlet gauge pressure p0 = 100 Pa, where the
pressure acts through a_κ on bending and, with a_Γ, stretches the tube (wall tension T with
zero total axial force at the free end). Two independent discretisations of the same
Lagrangian: finite elements on SO(3) (dynamics) and Chebyshev collocation of the linearised
field equations (stability).
"""

import numpy as np

from flexitube.dynamics import Inflow, equilibrium, linearise, modes, tube_system
from flexitube.model import StrainArea, Tube
from flexitube.stability.geometric import physical_omega
from flexitube.stability.linearisation import (
    BaseState,
    axial_force,
    force_free_base_state,
)

A0 = 0.01


def _lowest(om, fmax=60.0):
    return om[(np.abs(om) < fmax) & (om.real >= -1e-9)]


def test_pressurised_hose_with_changing_cross_section():
    tube = Tube.create(bending_stiffness=[0.8, 1.0, 1.0], shear_stiffness=[200.0, 60.0, 60.0],
                       mass_per_length=0.6, rotary_inertia=[0.004, 0.002, 0.002],
                       fluid_density=0.4 / A0,
                       area_law=StrainArea(A0, a_stretch=-0.8, a_curvature=-0.05))
    U, p0 = 4.0, 100.0

    def discrete(p):
        s = tube_system(tube, 1.0, 40, left="clamped", right="free",
                        inflow=Inflow.constant_speed(U), outlet_pressure=p)
        lam = modes(linearise(s, equilibrium(s).state), max_frequency=200.0).lam
        return lam[np.abs(lam) > 1e-6]

    # unpressurised first (p0 = 0: the law has no effect; shear and rotary inertia do), on
    # the same compiled functions (the outlet pressure is a value, not a structure)
    lam0 = discrete(0.0)
    for w in _lowest(physical_omega(tube, 1.0, BaseState(flow_speed=U), "clamped-free")):
        err = np.min(np.abs(lam0 - 1j * w)) / abs(w)
        assert err < 5e-3, (w, err)
    lam = discrete(p0)

    # continuous base state: uniform p0, wall tension T balancing the pressure thrust
    # (n1 = T − p0 ∂(A|Γ|)/∂Γ1 = 0 at the free, discharging end)
    base = force_free_base_state(tube, U, p0)
    assert abs(axial_force(tube, base)) < 1e-12
    assert base.tension > 0.1  # the a_Γ term makes the pressure stretch the wall
    om = _lowest(physical_omega(tube, 1.0, base, "clamped-free"))
    # transverse (bending–shear) block alone, with and without the pressure
    bend = _lowest(physical_omega(tube, 1.0, base, "clamped-free", blocks=["transverse"]))
    bend0 = _lowest(physical_omega(tube, 1.0, BaseState(flow_speed=U), "clamped-free",
                                   blocks=["transverse"]))
    assert len(om) >= 5
    # λ = iω (exp(λt) = exp(iωt)). Measured: ≤ 0.21 % at N = 40 (O(Δs²) discretisation
    # error of the elements; 0.15 % at N = 60); 0.5 % leaves room for that and nothing else:
    # the pressure moves the three lowest bending modes by 2.5–5 %
    for w in om:
        err = np.min(np.abs(lam - 1j * w)) / abs(w)
        assert err < 5e-3, (w, err)
    bend = sorted(bend, key=abs)[:3]
    assert all(np.min(np.abs(om - w)) < 1e-9 * abs(w) for w in bend)
    shifts = [np.min(np.abs(bend0 - w)) / abs(w) for w in bend]
    assert min(shifts) > 2e-2, shifts
