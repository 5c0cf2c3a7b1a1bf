"""Test fixture: synthetic saved states that follow the results contract.

NOT a simulator. It produces arrays with the names, shapes and units of
docs/dev/results-contract.md for a cantilever along x whose free end flutters in y:

    y(s, t) = a(t) (s/L)² sin(2π f t − k s),   a(t) = a_f / √(1 + (a_f²/a₀² − 1) e^{−2σt})

(a Stuart–Landau envelope growing from a₀ to the limit-cycle amplitude a_f), so that the
results layer (netCDF, VTK, plots, viewer, run summary) can be tested without the dynamics.
"""

from __future__ import annotations

import numpy as np

L = 1.0
A0 = 2.0e-4
RADIUS = 0.011


def static(n_elements: int = 8, ring: bool = False) -> dict[str, np.ndarray]:
    """Reference arc lengths (m) and the reference configuration (straight along x)."""
    n_nodes = n_elements if ring else n_elements + 1
    s_node = np.linspace(0.0, L, n_elements + 1)[:n_nodes]
    s_el = (np.arange(n_elements) + 0.5) * L / n_elements
    ref = np.stack([s_node, 0 * s_node, 0 * s_node], axis=1)
    return {"s_node": s_node, "s_element": s_el, "s_joint": s_node[1:-1] if not ring else s_node,
            "reference_position": ref}


def envelope(t, a0=1e-3, af=0.1, sigma=2.0):
    """Stuart–Landau amplitude a(t), m."""
    return af / np.sqrt(1 + (af**2 / a0**2 - 1) * np.exp(-2 * sigma * t))


def state(t: float, n_elements: int = 8, *, f: float = 2.5, a0=1e-3, af=0.1, sigma=2.0,
          k: float = 1.0) -> dict[str, np.ndarray]:
    """One saved state at time t (s) with every field of the contract."""
    s = np.linspace(0.0, L, n_elements + 1)
    w = 2 * np.pi * f
    a = envelope(t, a0, af, sigma)
    dadt = sigma * a * (1 - (a / af) ** 2)
    phase = w * t - k * s
    y = a * (s / L) ** 2 * np.sin(phase)
    vy = dadt * (s / L) ** 2 * np.sin(phase) + a * (s / L) ** 2 * w * np.cos(phase)
    pos = np.stack([s, y, 0 * s], axis=1)
    vel = np.stack([0 * s, vy, 0 * s], axis=1)
    ds = L / n_elements
    dr = np.diff(pos, axis=0)
    theta = np.arctan2(dr[:, 1], dr[:, 0])
    quat = np.stack([np.cos(theta / 2), 0 * theta, 0 * theta, np.sin(theta / 2)], axis=1)
    c, sn = np.cos(theta), np.sin(theta)
    gamma = np.stack([(c * dr[:, 0] + sn * dr[:, 1]) / ds, (-sn * dr[:, 0] + c * dr[:, 1]) / ds,
                      0 * theta], axis=1)
    kappa = np.diff(theta) / ds
    omega_joint = np.stack([0 * kappa, 0 * kappa, kappa], axis=1)
    dtheta = np.gradient(theta) * 0 + w * 0.1 * np.cos(w * t)
    ang = np.stack([0 * theta, 0 * theta, dtheta], axis=1)
    U = 5.0
    m = 0.4
    ke = 0.5 * m * np.sum(vel[:-1, 1] ** 2) * ds
    ee = 0.5 * 0.04 * np.sum(kappa**2) * ds
    return {
        "time": np.float64(t),
        "position": pos,
        "velocity": vel,
        "quaternion": quat,
        "angular_velocity": ang,
        "strain_Gamma": gamma,
        "strain_Omega": omega_joint,
        "area": np.full(n_elements, A0) * (1 - 0.1 * (s[1:] / L) * np.sin(w * t) * a / af),
        "flow_speed": np.full(n_elements, U),
        "volume_flux": np.full(n_elements + 1, U * A0),
        "pressure": 1e3 * (1 - s[1:] / L),
        "energy_kinetic": np.float64(ke),
        "energy_elastic": np.float64(ee),
        "energy_gravity": np.float64(0.0),
        "energy_total": np.float64(ke + ee),
        "energy_inflow_work": np.float64(ke + ee),
        # the split by end: a steady discharge, ½ρA0U³ per second in at the inlet and out
        # at the outlet, on top of the net work (fake data, only consistent in the sum)
        "energy_inlet_work": np.float64(ke + ee + 0.5 * 1000.0 * A0 * U**3 * t),
        "energy_outlet_work": np.float64(-0.5 * 1000.0 * A0 * U**3 * t),
        "momentum_linear": np.array([0.0, m * np.sum(vel[:, 1]) * ds, 0.0]),
        "momentum_angular": np.zeros(3),
        "fluid_volume": np.float64(A0 * L),
        "constraint_residual": np.float64(1e-16),
        "energy_dissipated": np.float64(0.0),
        "energy_load_work": np.float64(0.0),
        "newton_iterations": np.int64(3),
        "newton_failures": np.int64(0),
    }


def chunks(times, n_elements: int = 8, chunk: int = 10, **kw):
    """Yield chunks (dict of arrays with a leading time axis) of :func:`state`."""
    times = np.asarray(times, dtype=float)
    for i in range(0, len(times), chunk):
        states = [state(t, n_elements, **kw) for t in times[i:i + chunk]]
        yield {key: np.stack([np.asarray(st[key]) for st in states]) for key in states[0]}


class FakeEngine:
    """An engine (flexitube.case.runner.Engine fields) replaying :func:`chunks`.

    ``fail_after`` chunks: raise KeyboardInterrupt (or return a failure reason when
    ``failure`` is a string) to test interrupted runs.
    """

    def __init__(self, n_elements=8, t_end=4.0, dt_save=0.02, chunk=10, fail_after=None,
                 failure=None, **kw):
        self.static = static(n_elements)
        self.t_end = t_end
        self.times = np.arange(0.0, t_end + 0.5 * dt_save, dt_save)
        self.n_elements, self.chunk, self.kw = n_elements, chunk, kw
        self.fail_after, self.failure = fail_after, failure
        self.attrs = {"integrator": "fake"}
        self.analyse = None  # no analysis of the written results

    def run(self, callback):
        for i, c in enumerate(chunks(self.times, self.n_elements, self.chunk, **self.kw)):
            if self.fail_after is not None and i == self.fail_after:
                if self.failure is not None:
                    return self.failure
                raise KeyboardInterrupt
            callback(c)
        return None


#: the body of a small case file (the defaults' garden hose above its critical speed) for
#: the command-line tests that run it on :class:`FakeEngine`
HOSE_CASE = """\
[fluid]
speed = 5.0
[initial]
perturbation = 0.001
[run]
duration = 2.0
"""
