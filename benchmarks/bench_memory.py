"""Memory of a long run: does `flexitube run` stay flat over 10⁶ steps?

Runs a small case (an 8-element hose, implicit, Δt = 1 ms, one saved state every 100 steps)
as a fresh `flexitube run` process and samples its resident memory (VmRSS from /proc) and
the results file's size every half second. Prints the curve (CSV) and the verdict: the RSS
growth from the first saved chunk to the end, against the target (< 10 MB; the results go to
disk chunk by chunk, so nothing should accumulate in memory).

    .venv/bin/python benchmarks/bench_memory.py --steps 1000000 [--csv memory.csv]

Linux only (/proc).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CASE = """\
title = "memory benchmark"
[tube]
length = 0.5
[fluid]
speed = 2.0
[initial]
perturbation = 1e-3
[discretisation]
elements = 8
[integrator]
method = "implicit"
time_step = 1e-3
[run]
duration = {duration}
[output]
every = 0.1
chunk = 100
"""


def rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except (FileNotFoundError, ProcessLookupError):
        return None
    return None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--csv", type=Path, default=None)
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="flexitube-memory-"))
    case = work / "case.toml"
    case.write_text(CASE.format(duration=args.steps * 1e-3))
    out = work / "out"
    exe = Path(sys.executable).with_name("flexitube")
    start = time.perf_counter()
    proc = subprocess.Popen([str(exe), "run", str(case), "-o", str(out), "-q"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "FLEXITUBE_CACHE_DIR": ""})
    rows = []
    results = out / "results.nc"
    while proc.poll() is None:
        rss = rss_mb(proc.pid)
        size = results.stat().st_size / 1e6 if results.exists() else 0.0
        if rss is not None:
            rows.append((time.perf_counter() - start, rss, size))
        time.sleep(0.5)
    stdout, stderr = proc.communicate()
    if proc.returncode != 0:
        print(stderr, file=sys.stderr)
        return proc.returncode
    lines = ["seconds,rss_mb,results_mb"] + [f"{t:.1f},{r:.1f},{s:.2f}" for t, r, s in rows]
    if args.csv is not None:
        args.csv.write_text("\n".join(lines) + "\n")
    else:
        print("\n".join(lines[:: max(1, len(lines) // 40)]))
    # stepping: from the first sample after the first chunk reached the file (the header
    # alone is ~20 kB) to the last sample before the file stopped growing; the end adds
    # the final analysis, which reads the whole results file into memory
    final_size = rows[-1][2]
    stepping = [r for r in rows if 0.05 < r[2] < final_size] or rows
    first, last = stepping[0], stepping[-1]
    growth = last[1] - first[1]
    print(f"{args.steps} steps in {rows[-1][0]:.0f} s; summary: {stdout.strip()}")
    print(f"stepping: RSS {first[1]:.1f} MB at {first[0]:.0f} s (file {first[2]:.2f} MB) -> "
          f"{last[1]:.1f} MB at {last[0]:.0f} s (file {last[2]:.2f} MB): growth "
          f"{growth:+.1f} MB while the file grew {last[2] - first[2]:.2f} MB (target: "
          f"< 10 MB beyond it); end (final analysis) {rows[-1][1]:.1f} MB, peak "
          f"{max(r[1] for r in rows):.1f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
