"""``flexitube sweep CASE --vary KEY=SPEC … --out DIR``: a parameter study on Dask.

Every case is validated before anything runs; the cases run on a local Dask cluster (one
single-threaded worker process per core) or on ``--scheduler``; ``DIR/sweep.nc`` collects
the summaries as cases finish. Re-running the same command resumes. See docs/user/sweeps.md.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated

import typer

from flexitube.cli.simulation import ALLOW_CODE_HELP, CASE_HELP, SetOption, load_case
from flexitube.errors import ParameterError

VARY_HELP = ("KEY=SPEC, repeatable: a range LOW:HIGH:N (N points, ends included), a TOML list "
             "[2, 4, 8], or a distribution uniform(LOW, HIGH), normal(MEAN, STD), "
             "lognormal(MEDIAN, SIGMA) sampled --samples times (Latin hypercube).")


def sweep(
    case: Annotated[Path, typer.Argument(help=CASE_HELP)],
    vary: Annotated[list[str], typer.Option("--vary", metavar="<KEY=SPEC>", help=VARY_HELP)],
    out: Annotated[str, typer.Option("--out", "-o", metavar="<path>",
                                     help="Sweep directory (sweep.nc, cases/<index>/).")],
    set_: SetOption = None,
    what: Annotated[str, typer.Option("--what", "-w",
                                      help="Analysis of each case: run, modes or critical.")
                    ] = "run",
    param: Annotated[str | None, typer.Option(
        "--param", "-p", help="With --what critical: the key searched (default: "
        "critical.param).")] = None,
    samples: Annotated[int | None, typer.Option(
        "--samples", "-n", min=1, help="Samples of the distributions in --vary.")] = None,
    seed: Annotated[int, typer.Option("--seed", min=0,
                                      help="Seed of the Latin-hypercube sampling.")] = 0,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", metavar="<tcp://HOST:PORT>",
        help="Run on this Dask scheduler's workers (they must see --out at the same path) "
        "instead of a local cluster.")] = None,
    workers: Annotated[int | None, typer.Option(
        "--workers", min=1, help="Worker processes of the local cluster (default: one per "
        "core).")] = None,
    batch: Annotated[int | None, typer.Option(
        "--batch", min=1, help="With --what run: cases of one structure per vmapped ensemble "
        "(default: the work shared evenly among the workers, at most 16; 1: every case "
        "alone).")] = None,
    restart: Annotated[bool, typer.Option(
        "--restart", help="Delete the sweep in --out and start over.")] = False,
    store: Annotated[str, typer.Option(
        "--store", help="Format of the sweep's dataset: netcdf (sweep.nc) or zarr "
        "(sweep.zarr, chunked, for large sweeps read lazily).")] = "netcdf",
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    allow_code_outside: Annotated[
        bool, typer.Option("--allow-code-outside", help=ALLOW_CODE_HELP)] = False,
) -> None:
    """Sweep a case over parameter values (grid, Monte Carlo, Latin hypercube) on Dask."""
    from rich.console import Console
    from rich.markup import escape

    from flexitube.sweep import parse_varies, prepare, run_sweep
    from flexitube.sweep.progress import SweepProgress

    if not out.strip():
        raise ParameterError("--out", "must name a directory", out)
    if scheduler is not None and not scheduler.strip():
        raise ParameterError("--scheduler", "must be an address such as tcp://HOST:PORT",
                             scheduler)
    varies = parse_varies(vary)
    base = load_case(case, allow_code_outside=allow_code_outside, overrides=set_)
    s = prepare(base, varies, what, samples=samples, seed=seed, param=param)
    from flexitube.sweep.dataset import STORES

    if store not in STORES:
        raise ParameterError("--store", "must be one of " + ", ".join(STORES), store)
    s = dataclasses.replace(s, store=store)
    console = Console(stderr=True, highlight=False)
    where = scheduler or "a local cluster"
    header = (f"[bold]flexitube sweep[/bold] {escape(base.name)}: {s.size} cases ({what}) on "
              f"{escape(where)}")
    reporter = None if quiet else SweepProgress(f"sweep {base.name}", console=console,
                                                header=header)
    from flexitube.cli.simulation import _sigterm_interrupts
    from flexitube.errors import Terminated

    try:
        with _sigterm_interrupts():
            result = run_sweep(s, Path(out), scheduler=scheduler, workers=workers,
                               restart=restart, progress=reporter, batch=batch)
    except KeyboardInterrupt as exc:
        how = "terminated" if isinstance(exc, Terminated) else "interrupted"
        console.print(f"{how}: the finished cases are recorded in {escape(out)}; run the same "
                      "command again to resume")
        raise typer.Exit(143 if isinstance(exc, Terminated) else 130) from None
    ran = f"{result.ran} case{'' if result.ran == 1 else 's'}"
    typer.echo(f"{ran} run, {result.skipped} kept from before, {result.failed} failed; wrote "
               f"{result.dataset} ({result.wall_time:.1f} s)")
