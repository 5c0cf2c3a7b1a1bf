"""Cost of the resume checkpoint: the time ``run_case`` spends writing ``checkpoint.npz``
(after every saved chunk) against the run's wall time.

    .venv/bin/python benchmarks/bench_checkpoint.py [CASE] --elements 40 --duration 3

Runs the case (default: the garden hose example, VTK off) into a temporary directory with
``checkpoint.write`` timed, and prints the run's wall time (s), the number of checkpoints,
their total and mean time (s, ms), their share of the wall time excluding the compile, and
the checkpoint's size (bytes).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    """Run the benchmark (arguments: see the module docstring)."""
    ap = argparse.ArgumentParser()
    ap.add_argument("case", nargs="?", default=str(ROOT / "examples" / "garden_hose_flutter.toml"))
    ap.add_argument("--elements", type=int, default=40)
    ap.add_argument("--duration", type=float, default=3.0)
    args = ap.parse_args()

    from flexitube.case import Case, checkpoint, runner

    case = Case.from_toml(args.case).with_overrides([
        f"discretisation.elements={args.elements}", f"run.duration={args.duration}",
        "output.vtk=false"])
    spent, sizes = [], []
    write = checkpoint.write

    def timed(path, **kw):
        t = time.perf_counter()
        write(path, **kw)
        spent.append(time.perf_counter() - t)
        sizes.append(Path(path).stat().st_size)

    checkpoint.write = timed
    compiled = {}

    def on_compile(phase, seconds, cached):
        if phase == "done":
            compiled["s"] = seconds

    with tempfile.TemporaryDirectory() as out:
        result = runner.run_case(case, out, on_compile=on_compile)
    loop = result.wall_time - compiled.get("s", 0.0)
    total = sum(spent)
    print(f"{case.name}: N = {args.elements}, {args.duration} s simulated, "
          f"{result.saved_states} states, wall {result.wall_time:.2f} s "
          f"(compile {compiled.get('s', 0.0):.2f} s)")
    print(f"checkpoints: {len(spent)}, total {total:.3f} s, mean {1e3 * total / len(spent):.2f} "
          f"ms, {100 * total / loop:.2f} % of the run after the compile; "
          f"size {max(sizes)} bytes")


if __name__ == "__main__":
    main()
