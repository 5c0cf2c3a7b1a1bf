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
import gc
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


def compiled_steps(sys_, integ, steps, state=None):
    """(run, state): ``run(state)`` is the jitted loop of ``steps`` integrator steps, already
    compiled: the integrator's ``advance`` where it has one (as in ``simulate``), else a
    ``lax.scan`` of ``step``; it returns (final state, (Newton iterations, Jacobians) per
    step)."""
    import jax

    from flexitube._jax import jnp
    from flexitube.dynamics import initial_state

    st = initial_state(sys_) if state is None else state
    if hasattr(integ, "prepare"):
        st = integ.prepare(sys_, st)

    if hasattr(integ, "advance") and not sys_.has_fluid:
        # the explicit integrator's own loop, the one simulate() runs (merged half drifts)
        @jax.jit
        def run(s):
            return integ.advance(sys_, s, steps)[0], (jnp.ones(1, int), jnp.zeros(1, int))

        jax.block_until_ready(run(st))
        return run, st

    @jax.jit
    def run(s):
        def body(c, _):
            c2, info = integ.step(sys_, c)
            return c2, (info["iterations"], info.get("jacobians", 0))

        return jax.lax.scan(body, s, None, length=steps)

    jax.block_until_ready(run(st))
    return run, st


def timed_call(run, st, steps):
    """(wall s/step, CPU s/step, output) of one call of a compiled ``run``."""
    import jax

    gc.collect()  # every timed run starts from the same collector state (both codes)
    t0, c0 = time.perf_counter(), time.process_time()
    out = run(st)
    jax.block_until_ready(out)
    return (time.perf_counter() - t0) / steps, (time.process_time() - c0) / steps, out


def time_steps(sys_, integ, steps, repeat=3, state=None):
    """Median wall time and CPU time (process time, all threads) per step (s) of `steps`
    jitted steps (after compilation), and the mean Newton iterations and Jacobian
    evaluations per step (implicit integrator). The CPU time is less inflated than the wall
    time when other jobs share the cores."""
    run, st = compiled_steps(sys_, integ, steps, state)
    ts, cs = [], []
    for _ in range(repeat):
        w, c, out = timed_call(run, st, steps)
        ts.append(w)
        cs.append(c)
    its, jacs = (np.asarray(a) for a in out[1])
    return {"wall": float(np.median(ts)), "wall_min": float(np.min(ts)),
            "cpu": float(np.median(cs)),
            "iterations": float(its.mean()), "jacobians": float(np.mean(jacs))}


def scaling(ns, steps, implicit_steps):
    from flexitube.dynamics import ExplicitVerlet, ImplicitMidpoint

    for n in ns:
        ex = time_steps(rod_system(n), ExplicitVerlet(1e-6), steps)
        im = time_steps(hose_with_flow(n), ImplicitMidpoint(1e-3), implicit_steps)
        print(json.dumps({"n": n, "explicit_s_per_step": ex["wall"],
                          "explicit_min_s_per_step": ex["wall_min"],
                          "explicit_cpu_s_per_step": ex["cpu"],
                          "implicit_s_per_step": im["wall"],
                          "implicit_min_s_per_step": im["wall_min"],
                          "implicit_cpu_s_per_step": im["cpu"],
                          "implicit_mean_newton_iterations": im["iterations"],
                          "implicit_jacobians_per_step": im["jacobians"]}), flush=True)


def elastica(py, n, dt, t1, E=1e7, rho=1200.0, samples=50, repeat=3):
    cmd = [py, str(HERE / "bench_dynamics_pyelastica.py"), "--n", str(n), "--dt", str(dt),
           "--t1", str(t1), "--E", str(E), "--rho", str(rho), "--samples", str(samples),
           "--repeat", str(repeat)]
    return json.loads(subprocess.run(cmd, check=True, capture_output=True,
                                     text=True).stdout.strip().splitlines()[-1])


def explicit_vs_pyelastica(py, ns, dt, steps=2000, rounds=7):
    """Explicit step vs PyElastica, timed round robin: each of ``rounds`` rounds times one
    flexitube run of ``steps`` steps and then one PyElastica run (a subprocess, after its
    own warm-up pass), so that both sides of a round see the same load on a shared machine.
    The verdict is the median over rounds of the per-round ratio PyElastica / flexitube."""
    from flexitube.dynamics import ExplicitVerlet, initial_state

    for n in ns:
        s = rod_system(n)
        dt_stable = ExplicitVerlet.stable_time_step(s, initial_state(s))
        # the same step for both codes, inside both stability limits: `dt`, halved until
        # it is below 0.8 of flexitube's estimate (an unstable run would time overflow)
        dt_n = dt
        while dt_n > 0.8 * dt_stable:
            dt_n /= 2
        run, st = compiled_steps(s, ExplicitVerlet(dt_n), steps)
        ours, ours_cpu, pe, pe_cpu = [], [], [], []
        for _ in range(rounds):
            w, c, out = timed_call(run, st, steps)
            ours.append(w)
            ours_cpu.append(c)
            p = elastica(py, n, dt_n, steps * dt_n, repeat=1)
            pe.append(p["seconds_per_step"])
            pe_cpu.append(p.get("cpu_seconds_per_step", np.nan))
        finite = {"flexitube": bool(np.isfinite(np.asarray(out[0].config.r)).all()),
                  "pyelastica": bool(np.isfinite(np.asarray(p["tip"])).all())}
        ours, pe = np.asarray(ours), np.asarray(pe)
        print(json.dumps({"n": n, "dt": dt_n, "rounds": rounds, "finite": finite,
                          "flexitube_s_per_step": float(np.median(ours)),
                          "flexitube_min_s_per_step": float(ours.min()),
                          "flexitube_cpu_s_per_step": float(np.median(ours_cpu)),
                          "pyelastica_s_per_step": float(np.median(pe)),
                          "pyelastica_min_s_per_step": float(pe.min()),
                          "pyelastica_cpu_s_per_step": float(np.median(pe_cpu)),
                          "ratio_per_round": [round(float(x), 3) for x in pe / ours],
                          "ratio_median_per_round": float(np.median(pe / ours)),
                          "ratio_of_minima": float(pe.min() / ours.min()),
                          "flexitube_stable_dt": dt_stable}), flush=True)


def tip_history(sys_, integ, t1, samples):
    from flexitube.dynamics import initial_state, simulate

    steps = int(round(t1 / float(integ.dt)))
    every = max(1, steps // samples)
    st0 = initial_state(sys_)  # set-up, like PyElastica's rod construction (not timed there)
    gc.collect()
    t0 = time.perf_counter()
    sol = simulate(sys_, integ, st0, t1=t1, save_every=every)
    wall = time.perf_counter() - t0
    return sol["time"], sol["position"][:, -1, :], wall


def bare_loop(sys_, integ, steps, kmax):
    """A zero-argument callable that runs the bare time-stepping loop (jitted and compiled
    here) recording the tip at every step, as PyElastica's loop does — no frames, energies
    or Python work — and returns its wall time (s)."""
    import jax

    from flexitube._jax import jnp
    from flexitube.dynamics import initial_state

    st = initial_state(sys_)
    if hasattr(integ, "prepare"):
        st = integ.prepare(sys_, st)

    @jax.jit
    def run(s, k):
        def body(i, c):
            c0, tips = c
            c1, _ = integ.step(sys_, c0)
            return c1, tips.at[i].set(c1.config.r[-1])

        return jax.lax.fori_loop(0, k, body, (s, jnp.zeros((kmax, 3))))[1]

    jax.block_until_ready(run(st, steps))

    def timed():
        gc.collect()
        t0 = time.perf_counter()
        jax.block_until_ready(run(st, steps))
        return time.perf_counter() - t0

    return timed


def round_robin(calls, repeat):
    """Median of the wall times (s) returned by each zero-argument callable, called in turn
    for ``repeat`` rounds: a slow spell of a shared machine then hits every candidate alike
    instead of one rung of a ladder."""
    ts = [[] for _ in calls]
    for _ in range(repeat):
        for k, call in enumerate(calls):
            ts[k].append(call())
    return [float(np.median(t)) for t in ts]


def steel(py, n, t1, targets, pe_fracs=(0.9, 0.45), tol=1e-12):
    """Time to solution at equal accuracy on the steel rod: tip-deflection history over
    [0, t1] against a converged reference (ImplicitMidpoint, Δt = t1/20000); error = max
    |z − z_ref| / max |z_ref|. For each accuracy target, the cheapest run of each code whose
    error is ≤ the target: flexitube's ImplicitMidpoint over a ladder of step counts (wall
    time after compilation, median of 9 rounds in which every rung runs in turn: round
    robin, for `simulate()` and for the bare loop), PyElastica's PositionVerlet at
    fractions of the stable step (after numba warm-up, median of 3); each code's run with
    the fewest steps meeting the target.
    ``None`` as a target means PyElastica's best error over its runs. ``tol``: the Newton
    tolerance of flexitube's runs (a solver setting, like Δt: the error is measured)."""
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
    imp = []
    # a fine ladder near PyElastica's error floor (≈ 3.5 %), so the cheapest run meeting a
    # target is not overstated by a factor-2 gap between rungs
    ladder = (5, 8, 10, 11, 12, 13, 14, 16, 20, 50, 100, 200)
    integs = [ImplicitMidpoint(t1 / k, tol=tol) for k in ladder]
    for k, integ in zip(ladder, integs, strict=True):
        t, x, _ = tip_history(s, integ, t1, samples)  # compile (once) / warm up
        imp.append({"steps": k, "dt": t1 / k, "error": err(t, x)})
    # rungs timed in turn (round robin), 9 rounds: simulate() and the bare loop
    sims = [lambda integ=integ: tip_history(s, integ, t1, samples)[2] for integ in integs]
    loops = [bare_loop(s, integ, k, max(ladder)) for k, integ in zip(ladder, integs,
                                                                     strict=True)]
    for r, sec, loop in zip(imp, round_robin(sims, 9), round_robin(loops, 9), strict=True):
        r["seconds"], r["loop_seconds"] = sec, loop
    res["implicit"] = imp
    sl = rod_system(n, E, rho, lumped=True)
    dts = ExplicitVerlet.stable_time_step(sl, initial_state(sl))
    pes = []
    for frac in pe_fracs:
        pe = elastica(py, n, frac * dts, t1, E, rho, samples=samples, repeat=3)
        tip = np.asarray(pe["tip"])
        pes.append({"dt": frac * dts, "fraction_of_stable": frac, "steps": pe["steps"],
                    "seconds": pe["seconds_per_step"] * pe["steps"],
                    "error": err(tip[:, 0], tip[:, 1:])})
    res["pyelastica"] = pes
    res["comparisons"] = []
    for tgt in targets:
        target = min(p["error"] for p in pes) if tgt is None else tgt
        ok_i = [r for r in imp if r["error"] <= target]
        ok_p = [p for p in pes if p["error"] <= target]
        if not ok_i or not ok_p:
            res["comparisons"].append({"target": target, "speedup": None})
            continue
        # the run with the fewest steps meeting the target (cost grows with the step count;
        # taking the cheapest *measured* run instead would pick rungs by their timing noise)
        bi = bl = min(ok_i, key=lambda r: r["steps"])
        bp = min(ok_p, key=lambda r: r["steps"])
        res["comparisons"].append({"target": target, "implicit_steps": bi["steps"],
                                   "implicit_seconds": bi["seconds"],
                                   "pyelastica_steps": bp["steps"],
                                   "pyelastica_seconds": bp["seconds"],
                                   "speedup": bp["seconds"] / bi["seconds"],
                                   "implicit_loop_steps": bl["steps"],
                                   "implicit_loop_seconds": bl["loop_seconds"],
                                   "speedup_loop": bp["seconds"] / bl["loop_seconds"]})
    print(json.dumps(res), flush=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["scaling", "pyelastica", "steel"])
    ap.add_argument("--elastica-python", default="/work/bench-venv/bin/python")
    ap.add_argument("--n", type=int, nargs="*", default=None)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--t1", type=float, default=0.05)
    ap.add_argument("--implicit-steps", type=int, default=50)
    ap.add_argument("--tol", type=float, default=1e-12, help="Newton tolerance (steel)")
    ap.add_argument("--targets", type=float, nargs="*", default=[0.036, 0.05, 0.01, 1e-3],
                    help="accuracy targets (besides PyElastica's best error)")
    a = ap.parse_args()
    sys.path.insert(0, str(HERE.parent / "src"))
    if a.what == "scaling":
        scaling(a.n or [50, 100, 200, 400, 800, 1600], a.steps, a.implicit_steps)
    elif a.what == "pyelastica":
        explicit_vs_pyelastica(a.elastica_python, a.n or [50, 100, 200], 1e-5)
    else:
        steel(a.elastica_python, (a.n or [100])[0], a.t1, [None, *a.targets], tol=a.tol)
