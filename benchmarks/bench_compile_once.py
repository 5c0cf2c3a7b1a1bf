"""Time to answer: the targets of "compile once, parameters as data" (benchmarks/README.md).

Every command is run as a fresh process with the persistent compilation cache off (cold
cache: ``FLEXITUBE_CACHE_DIR=""``), so compilation is part of the time, as for a new user.
``--src DIR`` runs another source tree of flexitube (e.g. a ``git worktree`` of an older
commit) with the same interpreter, for before/after ratios on one machine in one run::

    .venv/bin/python benchmarks/bench_compile_once.py all --repeat 3
    git worktree add /tmp/ft-old 6f81b82
    .venv/bin/python benchmarks/bench_compile_once.py all --src /tmp/ft-old/src --repeat 1

Script, not a test: prints one JSON line per measurement (wall seconds, median of
``--repeat`` runs, and the minimum).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
EXAMPLE = ROOT / "examples" / "garden_hose_flutter.toml"


def _env(src: str | None) -> dict:
    env = dict(os.environ, FLEXITUBE_CACHE_DIR="")
    if src:
        env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _cli(args, src, cwd):
    code = "import sys; from flexitube.cli import main; sys.argv[0] = 'flexitube'; main()"
    return [sys.executable, "-c", code, *map(str, args)]


def timed(cmd, env, cwd, repeat):
    """(median, min) wall seconds of ``cmd`` over ``repeat`` runs (it must succeed)."""
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
        ts.append(time.perf_counter() - t0)
        if res.returncode != 0:
            raise RuntimeError(f"{cmd} failed:\n{res.stderr[-2000:]}")
    return statistics.median(ts), min(ts), res.stdout.strip().splitlines()[-1:]


def case_file(tmp: Path, name: str, **changes) -> Path:
    """The flagship example with some keys changed (duration, elements), written to tmp."""
    text = EXAMPLE.read_text()
    for key, value in changes.items():
        lines = [ln for ln in text.splitlines() if not ln.strip().startswith(f"{key} =")]
        section = {"duration": "[run]", "elements": "[discretisation]", "vtk": "[output]"}[key]
        i = lines.index(section)
        lines.insert(i + 1, f"{key} = {json.dumps(value)}")
        text = "\n".join(lines) + "\n"
    path = tmp / f"{name}.toml"
    path.write_text(text)
    return path


def report(what, med, mn, tail, src):
    print(json.dumps({"what": what, "wall_s": round(med, 2), "min_s": round(mn, 2),
                      "src": src or "this tree", "last_line": tail}), flush=True)


SESSION = textwrap.dedent("""
    import json, sys, time
    from flexitube.case import Case
    from flexitube.case.build import critical_value, linear_modes
    case = Case.from_toml(sys.argv[1])
    t0 = time.perf_counter(); linear_modes(case, count=1); first = time.perf_counter() - t0
    t0 = time.perf_counter()
    for k in range(20):
        linear_modes(case.with_value("fluid.speed", 2.0 + 0.2 * k), count=1)
    print(json.dumps({"first": first, "twenty_more": time.perf_counter() - t0}))
""")

ENSEMBLE = textwrap.dedent("""
    import json, sys, time
    import numpy as np
    from flexitube.case import Case
    from flexitube.case.build import integrator, initial_state, system
    from flexitube.dynamics import simulate, simulate_ensemble
    case = Case.from_toml(sys.argv[1]); B = int(sys.argv[2]); T = float(sys.argv[3])
    members = [case.with_value("fluid.speed", float(u)) for u in np.linspace(4.0, 7.0, B)]
    systems = [system(c) for c in members]
    integ = integrator(case, systems[0])
    states = [initial_state(c, s) for c, s in zip(members, systems)]
    simulate(systems[0], integ, states[0], t1=0.02, save_every=20)
    simulate_ensemble(systems, integ, states, t1=0.02, save_every=20)
    t0 = time.perf_counter(); simulate(systems[-1], integ, states[-1], t1=T, save_every=20)
    one = time.perf_counter() - t0
    t0 = time.perf_counter(); simulate_ensemble(systems, integ, states, t1=T, save_every=20)
    ens = time.perf_counter() - t0
    print(json.dumps({"members": B, "one_s": one, "ensemble_s": ens, "ratio": ens / one}))
""")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["startup", "critical", "session", "run", "demo",
                                     "ensemble", "all"])
    ap.add_argument("--src", default=None, help="source tree to run (default: installed)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--members", type=int, default=64)
    a = ap.parse_args()
    env = _env(a.src)
    todo = ["startup", "critical", "session", "run", "demo", "ensemble"] \
        if a.what == "all" else [a.what]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        results = tmp / "results"
        if "startup" in todo:
            short = case_file(tmp, "short", duration=0.1)
            subprocess.run(_cli(["run", short, "--out", results / "short", "-q"], a.src, tmp),
                           env=env, cwd=tmp, check=True, capture_output=True)
            for name, args in [
                ("--help", ["--help"]), ("check", ["check", EXAMPLE]),
                ("plot", ["plot", results / "short", "--out", tmp / "p.png"]),
                ("view", ["view", results / "short", "--out", tmp / "v.html"]),
                ("vtk", ["vtk", results / "short", "--out", tmp / "vtk"]),
                ("stability critical", ["stability", "critical", "--bc", "clamped-free",
                                        "--beta", "0.2"]),
                ("stability curve (191 points)", ["stability", "curve", "--beta-min", "0",
                                                   "--beta-max", "0.95", "--points", "191"]),
            ]:
                report(f"start-up: {name}", *timed(_cli(args, a.src, tmp), env, tmp, a.repeat),
                       a.src)
        if "critical" in todo:
            cmd = _cli(["critical", EXAMPLE, "--param", "fluid.speed"], a.src, tmp)
            report("flexitube critical, 40-element hose, cold cache",
                   *timed(cmd, env, tmp, a.repeat), a.src)
        if "session" in todo:
            script = tmp / "session.py"
            script.write_text(SESSION)
            med, mn, tail = timed([sys.executable, script, EXAMPLE], env, tmp, a.repeat)
            report("one Python session: first analysis, then 20 more values", med, mn, tail,
                   a.src)
        if "run" in todo:
            for n, t in ((40, 15.0), (100, 10.0)):
                path = case_file(tmp, f"hose{n}", elements=n, duration=t, vtk=False)
                cmd = _cli(["run", path, "--out", results / f"hose{n}", "-q"], a.src, tmp)
                report(f"flexitube run, hose N = {n}, {t} s simulated, cold cache",
                       *timed(cmd, env, tmp, a.repeat), a.src)
        if "demo" in todo:
            cmd = _cli(["demo", "--out", results / "demo", "-q"], a.src, tmp)
            report("flexitube demo, cold cache", *timed(cmd, env, tmp, a.repeat), a.src)
        if "ensemble" in todo:
            script = tmp / "ensemble.py"
            script.write_text(ENSEMBLE)
            for B in sorted({4, 16, a.members}):
                med, mn, tail = timed([sys.executable, script, EXAMPLE, str(B), "1.0"], env, tmp, 1)
                report(f"ensemble of {B} hoses (N = 40, 1 s simulated) vs one", med, mn,
                       tail, a.src)


if __name__ == "__main__":
    main()
