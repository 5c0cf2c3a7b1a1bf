"""PyElastica side of benchmarks/bench_dynamics.py (run with the benchmark venv's Python,
e.g. /work/bench-venv/bin/python; PyElastica is never a dependency of flexitube).

Rod of issue 3: 1 m, solid circular r = 1 cm, clamped at s = 0 (position and first director),
released from the horizontal under gravity, no damping. Prints one JSON line:
{"n": N, "dt": dt, "steps": n, "seconds_per_step": median, "tip": [[t, x, y, z], ...]}.
"""

import argparse
import gc
import json
import time

import elastica as ea
import numpy as np


class Sim(ea.BaseSystemCollection, ea.Constraints, ea.Forcing):
    pass


def run(n, dt, t1, E, rho, samples, repeat):
    times, cpus, tips = [], [], None
    for rep in range(repeat + 1):  # the first pass only compiles numba kernels (warm-up)
        sim = Sim()
        rod = ea.CosseratRod.straight_rod(
            n, np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), 1.0, 0.01,
            rho, youngs_modulus=E, shear_modulus=E / 3.0)
        sim.append(rod)
        sim.constrain(rod).using(ea.OneEndFixedBC, constrained_position_idx=(0,),
                                 constrained_director_idx=(0,))
        sim.add_forcing_to(rod).using(ea.GravityForces, acc_gravity=np.array([0.0, 0.0, -9.81]))
        sim.finalize()
        stepper = ea.PositionVerlet()
        steps = int(round(t1 / dt)) if rep else 20
        every = max(1, steps // samples)
        t = 0.0
        tip = [[0.0, *rod.position_collection[:, -1]]]
        gc.collect()  # as on the flexitube side: each timed run from the same collector state
        t0, c0 = time.perf_counter(), time.process_time()
        for k in range(steps):
            t = stepper.step(sim, t, dt)
            if (k + 1) % every == 0:
                tip.append([t, *rod.position_collection[:, -1]])
        if rep:
            times.append((time.perf_counter() - t0) / steps)
            cpus.append((time.process_time() - c0) / steps)
            tips = tip
    return {"n": n, "dt": dt, "steps": steps, "seconds_per_step": float(np.median(times)),
            "seconds_per_step_all": times, "cpu_seconds_per_step": float(np.median(cpus)),
            "tip": tips}


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--dt", type=float, required=True)
    ap.add_argument("--t1", type=float, required=True)
    ap.add_argument("--E", type=float, default=1e7)
    ap.add_argument("--rho", type=float, default=1200.0)
    ap.add_argument("--samples", type=int, default=50)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    print(json.dumps(run(a.n, a.dt, a.t1, a.E, a.rho, a.samples, a.repeat)))
