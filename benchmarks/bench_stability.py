"""Benchmark of the classical stability solvers (issue 2). Not a test: prints timings.

    .venv/bin/python benchmarks/bench_stability.py [--repeat 7]

Times (median and min of ``--repeat`` runs, wall clock, after one warm-up run):

1. one critical flow speed u_cr at β = 0.2 to 1e-6 (first loss only, u ≤ 10 and u ≤ 20), and the
   full stability map up to u_max = 20 (all windows);
2. the full neutral curve: 191 β values on [0, 0.95], u ≤ 22, continuation with all S-segment
   branches and folds, envelope and windows (target ≤ 2 s on the 2-core machine).

Accuracy is checked alongside (u_cr against the converged value, number of folds), and the
machine's load average is printed: other processes inflate wall-clock numbers.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

from flexitube.stability.classical import ClassicalModel, ClassicalPipe
from flexitube.stability.critical import stability_map
from flexitube.stability.neutral import neutral_curve

U_CR_02 = 5.5914043788  # converged (n = 24 … 96 agree to 1e-7), tests/test_classical_convergence


def timed(fn, repeat):
    fn()  # warm-up (caches of the Chebyshev matrices, imports)
    ts, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), min(ts), out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args(argv)
    print(f"python {platform.python_version()}, {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.2f} (1 min) at start")
    pipe = ClassicalPipe(beta=0.2)

    def one(u_max):
        def run():
            m = ClassicalModel(pipe, u_max=u_max)
            return m.n, stability_map(m.spectrum, u_max, du=0.25, xtol=1e-9, first_only=True)
        return run

    for u_max in (10.0, 20.0):
        med, best, (n, res) = timed(one(u_max), args.repeat)
        print(f"u_cr(β=0.2), first loss, u ≤ {u_max:g} (n = {n}): median {med * 1e3:.1f} ms, "
              f"min {best * 1e3:.1f} ms; u_cr = {res.u_cr:.9f} "
              f"(error {abs(res.u_cr - U_CR_02):.1e})")

    def full():
        m = ClassicalModel(pipe, u_max=20.0)
        return stability_map(m.spectrum, 20.0, du=0.1)

    med, best, res = timed(full, args.repeat)
    print(f"stability map β=0.2, u ≤ 20, all windows: median {med * 1e3:.1f} ms, "
          f"min {best * 1e3:.1f} ms; u_cr = {res.u_cr:.9f}, windows {res.windows}")

    def curve():
        return neutral_curve(ClassicalPipe(), 0.0, 0.95, 191, u_max=22.0)

    med, best, nc = timed(curve, args.repeat)
    print(f"neutral curve, 191 β in [0, 0.95], u ≤ 22: median {med:.3f} s, min {best:.3f} s; "
          f"{len(nc.branches)} branches, {len(nc.folds)} folds, "
          f"{sum(len(b.u) for b in nc.branches)} continuation points, "
          f"{sum(len(w) > 0 for w in nc.windows)} β with windows, direct scans at {nc.direct}")
    print(f"load average {os.getloadavg()[0]:.2f} (1 min) at end")


if __name__ == "__main__":
    main()
