"""Benchmarks of flexitube.dynamics (issue 3): cost per step vs N for both integrators, and
side by side with PyElastica 1.0 on the rod of the issue (1 m, solid r = 1 cm, ρ = 1200 kg/m³,
E = 10 MPa, G = E/3, clamped, released from the horizontal under gravity).

    .venv/bin/python benchmarks/bench_dynamics.py scaling
    .venv/bin/python benchmarks/bench_dynamics.py pyelastica \
        --elastica-python /work/bench-venv/bin/python
    .venv/bin/python benchmarks/bench_dynamics.py steel \
        --elastica-python /work/bench-venv/bin/python

Script, not a test: prints JSON lines; results are pasted into benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def hose(E=1e7, rho=1200.0):
    from flexitube.model import Tube

    return Tube.hollow_circular(inner_radius=0.0, outer_radius=0.01, youngs_modulus=E,
                                wall_density=rho, shear_modulus=E / 3.0,
                                shear_coefficient=27.0 / 28.0)  # PyElastica's α_c


def rod_system(n, E=1e7, rho=1200.0, lumped=True):
    from flexitube.dynamics import tube_system

    return tube_system(hose(E, rho), 1.0, n, left="clamped", right="free",
                       gravity=[0.0, 0.0, -9.81], lumped_mass=lumped)


def hose_with_flow(n):
    """Garden hose for the implicit scaling: water, r_in = 8 mm, r_out = 11 mm, 2 m/s."""
    from flexitube.dynamics import Inflow, tube_system
    from flexitube.model import Tube

    tube = Tube.hollow_circular(inner_radius=0.008, outer_radius=0.011, youngs_modulus=3e6,
                                wall_density=1200.0, fluid_density=1000.0)
    return tube_system(tube, 1.0, n, left="clamped", right="free", gravity=[0, 0, -9.81],
                       inflow=Inflow.constant_speed(2.0))


def time_steps(sys_, integ, steps, repeat=3, state=None):
    """Median wall time per step (s) of `steps` jitted steps (after compilation), and the
    mean Newton iterations and Jacobian evaluations per step (implicit integrator)."""
    import jax

    from flexitube.dynamics import initial_state

    st = initial_state(sys_) if state is None else state
    if hasattr(integ, "prepare"):
        st = integ.prepare(sys_, st)

    @jax.jit
    def run(s):
        def body(c, _):
            c2, info = integ.step(sys_, c)
            return c2, (info["iterations"], info.get("jacobians", 0))

        return jax.lax.scan(body, s, None, length=steps)

    out = run(st)
    jax.block_until_ready(out)
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = run(st)
        jax.block_until_ready(out)
        ts.append((time.perf_counter() - t0) / steps)
    its, jacs = (np.asarray(a) for a in out[1])
    return float(np.median(ts)), float(its.mean()), float(np.mean(jacs))


def scaling(ns, steps):
    from flexitube.dynamics import ExplicitVerlet, ImplicitMidpoint

    for n in ns:
        s = rod_system(n)
        tex, _, _ = time_steps(s, ExplicitVerlet(1e-6), steps)
        s2 = hose_with_flow(n)
        tim, its, _ = time_steps(s2, ImplicitMidpoint(1e-3), max(5, steps // 20))
        print(json.dumps({"n": n, "explicit_s_per_step": tex, "implicit_s_per_step": tim,
                          "implicit_mean_newton_iterations": its}), flush=True)


def elastica(py, n, dt, t1, E=1e7, rho=1200.0, samples=50, repeat=3):
    cmd = [py, str(HERE / "bench_dynamics_pyelastica.py"), "--n", str(n), "--dt", str(dt),
           "--t1", str(t1), "--E", str(E), "--rho", str(rho), "--samples", str(samples),
           "--repeat", str(repeat)]
    return json.loads(subprocess.run(cmd, check=True, capture_output=True,
                                     text=True).stdout.strip().splitlines()[-1])


def explicit_vs_pyelastica(py, ns, dt):
    from flexitube.dynamics import ExplicitVerlet, initial_state

    for n in ns:
        s = rod_system(n)
        dt_stable = ExplicitVerlet.stable_time_step(s, initial_state(s))
        ours, _, _ = time_steps(s, ExplicitVerlet(dt), 2000)
        pe = elastica(py, n, dt, 2000 * dt)
        print(json.dumps({"n": n, "dt": dt, "flexitube_s_per_step": ours,
                          "pyelastica_s_per_step": pe["seconds_per_step"],
                          "ratio_pyelastica_over_flexitube": pe["seconds_per_step"] / ours,
                          "flexitube_stable_dt": dt_stable}), flush=True)


def tip_history(sys_, integ, t1, samples):
    from flexitube.dynamics import initial_state, simulate

    steps = int(round(t1 / float(integ.dt)))
    every = max(1, steps // samples)
    t0 = time.perf_counter()
    sol = simulate(sys_, integ, initial_state(sys_), t1=t1, save_every=every)
    wall = time.perf_counter() - t0
    return sol["time"], sol["position"][:, -1, :], wall


def steel(py, n, t1, tol):
    """Time to solution at equal accuracy: tip history over [0, t1] within `tol` (relative
    to the max deflection) of a converged reference (ImplicitMidpoint, Δt = 1e-6 s)."""
    from flexitube.dynamics import ExplicitVerlet, ImplicitMidpoint, initial_state

    E, rho = 200e9, 7850.0
    s = rod_system(n, E, rho, lumped=False)
    samples = 40
    tr, xr, _ = tip_history(s, ImplicitMidpoint(t1 / 20000), t1, samples)
    scale = np.abs(xr[:, 2]).max()

    def err(t, x):
        zi = np.interp(tr, t, x[:, 2])
        return float(np.abs(zi - xr[:, 2]).max() / scale)

    res = {"n": n, "t1": t1, "tol": tol}
    # implicit: largest Δt (halving) meeting the tolerance; time includes compilation once
    for k in (50, 100, 200, 400, 800):
        integ = ImplicitMidpoint(t1 / k)
        tip_history(s, integ, t1, samples)  # compile
        t, x, wall = tip_history(s, integ, t1, samples)
        e = err(t, x)
        res.setdefault("implicit", []).append({"steps": k, "error": e, "seconds": wall})
        if e < tol:
            break
    sl = rod_system(n, E, rho, lumped=True)
    dts = ExplicitVerlet.stable_time_step(sl, initial_state(sl))
    dt_pe = 0.9 * dts
    pe = elastica(py, n, dt_pe, t1, E, rho, samples=samples, repeat=1)
    tip = np.asarray(pe["tip"])
    res["pyelastica"] = {"dt": dt_pe, "steps": pe["steps"],
                         "seconds": pe["seconds_per_step"] * pe["steps"],
                         "error": err(tip[:, 0], tip[:, 1:])}
    best = [r for r in res["implicit"] if r["error"] < tol]
    if best:
        res["speedup_time_to_solution"] = res["pyelastica"]["seconds"] / best[0]["seconds"]
    print(json.dumps(res), flush=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["scaling", "pyelastica", "steel"])
    ap.add_argument("--elastica-python", default="/work/bench-venv/bin/python")
    ap.add_argument("--n", type=int, nargs="*", default=None)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--t1", type=float, default=0.05)
    ap.add_argument("--tol", type=float, default=1e-3)
    a = ap.parse_args()
    sys.path.insert(0, str(HERE.parent / "src"))
    if a.what == "scaling":
        scaling(a.n or [50, 100, 200, 400, 800, 1600], a.steps)
    elif a.what == "pyelastica":
        explicit_vs_pyelastica(a.elastica_python, a.n or [50, 100, 200], 1e-5)
    else:
        steel(a.elastica_python, (a.n or [100])[0], a.t1, a.tol)
