"""A 25-case sweep of the flagship hose against 25 × one case's stepping time / 2 cores.

    .venv/bin/python benchmarks/bench_sweep.py [--cases 25] [--duration 5] [--workers 2]

The case: examples/garden_hose_flutter.toml (N = 40, implicit, Δt = 1 ms) with
``run.duration`` = 5 s and no VTK, swept over ``fluid.speed`` from 4 to 8 m/s.

* one case's stepping time: the same case run twice in this process with
  :func:`flexitube.case.runner.run_case`; the second run finds its programs compiled, so
  its wall time is the stepping plus the writing and the summary (what a sweep's case
  costs once its worker has compiled);
* the sweep: ``flexitube sweep … --what run --workers 2`` in a fresh process, persistent
  compilation cache off (``FLEXITUBE_CACHE_DIR=""``), so each worker compiles — the cold
  cost a user pays.

Prints both and the ratio sweep / (cases × one / workers); the target is ≤ 1.3.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "examples" / "garden_hose_flutter.toml"


def one_case(duration: float) -> tuple[float, float]:
    """(first, second) wall time (s) of the case at 6 m/s run twice in this process."""
    from flexitube.case import Case, run_case

    case = Case.from_toml(CASE).with_overrides([f"run.duration={duration}",
                                                "output.vtk=false"])
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(2):
            start = time.perf_counter()
            run_case(case, Path(tmp) / f"run{k}")
            times.append(time.perf_counter() - start)
    return times[0], times[1]


def sweep(cases: int, duration: float, workers: int, batch: int | None) -> float:
    """Wall time (s) of the sweep in a fresh process (``batch``: its --batch)."""
    exe = Path(sys.executable).with_name("flexitube")
    env = {**os.environ, "FLEXITUBE_CACHE_DIR": ""}
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run([str(exe), "sweep", str(CASE), "--vary", f"fluid.speed=4:8:{cases}",
                        "--set", f"run.duration={duration}", "--set", "output.vtk=false",
                        "--what", "run", "--workers", str(workers), "--out",
                        str(Path(tmp) / "sweep"), "-q",
                        *([] if batch is None else ["--batch", str(batch)])],
                       check=True, env=env)
        return time.perf_counter() - start


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, default=25)
    p.add_argument("--duration", type=float, default=5.0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--batch", type=int, nargs="*", default=[0],
                   help="sweeps to time by their --batch (0: the default batching)")
    a = p.parse_args()
    first, one = one_case(a.duration)
    print(f"one case: first run {first:.1f} s (with its compile), second {one:.1f} s")
    ideal = a.cases * one / a.workers
    for batch in a.batch:
        total = sweep(a.cases, a.duration, a.workers, batch or None)
        print(f"sweep of {a.cases} cases on {a.workers} workers, --batch "
              f"{batch or 'default'}: {total:.1f} s; {a.cases} × one / {a.workers} = "
              f"{ideal:.1f} s; ratio {total / ideal:.2f} (target ≤ 1.3)")


if __name__ == "__main__":
    main()
