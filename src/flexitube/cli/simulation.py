"""``flexitube run | modes | critical | check | demo``: commands that take a case file.

``run`` simulates with a progress bar (simulated time, ETA) and ends with a summary of what
happened (stable, oscillating, fluttering at f Hz, diverged); results are written as the run
goes. ``modes`` and ``critical`` linearise the case about its equilibrium. ``check`` validates
a case file. ``demo`` runs the garden hose of the README. Bad input: one line, exit code 2.
"""

from __future__ import annotations

import json
import math
import shlex
from pathlib import Path
from typing import Annotated

import typer

from flexitube.errors import ParameterError

CASE_HELP = "Case file (TOML, SI units; see docs/reference/case-file.md)."
ALLOW_CODE_HELP = ("Let a custom cross-section law be code from outside the case's folder "
                   "(a file elsewhere, or an installed module).")
SET_HELP = ("Override a case key, KEY=VALUE with VALUE in TOML (fluid.speed=7, "
            "boundary.end=free, loads.gravity=[0, 0, -9.81]); repeatable, applied in order "
            "and validated like the file.")
SetOption = Annotated[list[str] | None,
                      typer.Option("--set", "-s", metavar="<key=value>", help=SET_HELP)]


def load_case(path, *, allow_code_outside: bool, overrides: list[str] | None):
    """The case file at ``path`` with the ``--set`` overrides applied
    (:meth:`flexitube.case.Case.with_overrides`)."""
    from flexitube.case import Case

    case = Case.from_toml(path, allow_code_outside=allow_code_outside)
    return case.with_overrides(overrides or [])


def enable_compilation_cache() -> str | None:
    """Keep JAX's compiled simulation loops on disk between runs (a first run compiles for
    tens of seconds; later runs of a case of the same structure start at once).

    Directory: ``$FLEXITUBE_CACHE_DIR`` or ``~/.cache/flexitube/jax``; an empty
    ``FLEXITUBE_CACHE_DIR`` turns the cache off. Returns the directory used (or None).
    """
    import os

    directory = os.environ.get("FLEXITUBE_CACHE_DIR")
    if directory is None:
        directory = str(Path.home() / ".cache" / "flexitube" / "jax")
    if not directory:
        return None
    import jax

    try:
        Path(directory).mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    jax.config.update("jax_compilation_cache_dir", directory)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)
    return directory


def _console(stderr: bool = True):
    from rich.console import Console

    return Console(stderr=stderr, highlight=False)


class _sigterm_interrupts:
    """While active, SIGTERM (a job scheduler's or ``kill``'s stop) raises
    :class:`~flexitube.errors.Terminated` in the main thread like Ctrl-C raises
    KeyboardInterrupt, so that the results file is closed as ``interrupted`` instead of
    staying ``running``. A no-op outside the main thread."""

    def __enter__(self):
        import signal
        import threading

        self._old = None
        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGTERM, self._raise)
        return self

    @staticmethod
    def _raise(signum, frame):
        from flexitube.errors import Terminated

        raise Terminated("terminated by a signal (SIGTERM)")

    def __exit__(self, *exc):
        import signal

        if self._old is not None:
            signal.signal(signal.SIGTERM, self._old)
        return False


def execute(case, out: Path | None, *, quiet: bool = False, engine=None,
            resume: Path | None = None):
    """Run a case with the progress bar and summary of ``flexitube run``; returns RunResult.
    ``resume``: continue the interrupted run in that results directory instead
    (:func:`~flexitube.case.runner.run_case`)."""
    from flexitube.case.runner import as_case, run_case

    case = as_case(case)
    warning = case.stays_straight_above_critical()
    if warning is not None:
        typer.echo(f"warning: {warning}", err=True)
    if engine is None:
        enable_compilation_cache()
    from flexitube.progress import RunProgress

    console = _console()
    reporter = RunProgress(case.name, console=console)
    if not quiet:
        from rich.markup import escape

        reporter.message(f"[bold]flexitube run[/bold] {escape(case.name)}: setting up …")
    try:
        with _sigterm_interrupts():
            result = run_case(case, out, progress=None if quiet else reporter.update,
                              engine=engine, on_compile=None if quiet else reporter.compile,
                              resume=resume)
    except KeyboardInterrupt as exc:
        from flexitube.errors import Terminated

        where = resume if resume is not None else case.results_dir(out)
        how = "terminated" if isinstance(exc, Terminated) else "interrupted"
        console.print(f"{how}: the results saved so far are in {where} (--resume continues "
                      "the run)")
        raise typer.Exit(143 if isinstance(exc, Terminated) else 130) from None
    finally:
        reporter.close()
    if result.already_completed:
        typer.echo(f"{result.directory}: the run is already completed ({result.saved_states} "
                   "saved states): nothing to resume")
        return result
    _report(result, case, quiet)
    return result


def _report(result, case, quiet: bool) -> None:
    summary = result.summary.message if result.summary is not None else "no saved states"
    if quiet:
        typer.echo(summary)
        return
    from rich.table import Table
    from rich.text import Text

    table = Table(show_header=False, box=None, pad_edge=False)
    table.add_column(style="bold")
    table.add_column(overflow="fold")  # long paths are folded, never cut
    # Text, not markup: a title or path with brackets is printed as it is
    table.add_row("case", Text(case.title or case.name))
    table.add_row("status", result.status)
    table.add_row("summary", Text(summary))
    table.add_row("saved", f"{result.saved_states} states, wall time {result.wall_time:.1f} s")
    table.add_row("results", Text(str(result.results)))
    if result.vtk is not None:
        table.add_row("ParaView", Text(str(result.vtk)))
    table.add_row("next", Text("\n".join(next_commands(result.directory))))
    _console(stderr=False).print(table)


def next_commands(directory: Path) -> list[str]:
    """The commands suggested after a run, one per line, ready to paste into a shell (the
    directory quoted when it needs to be)."""
    d = shlex.quote(str(directory))
    return [f"flexitube plot {d} --what snapshots", f"flexitube view {d}"]


def run(
    case: Annotated[Path, typer.Argument(help=CASE_HELP)],
    out: Annotated[
        str | None,
        typer.Option(
            "--out",
            "-o",
            metavar="<path>",
            help="Results directory (default: output.directory or results/<case name>).",
        ),
    ] = None,
    quiet: Annotated[
        bool,
        typer.Option("--quiet", "-q", help="No progress bar; print only the one-line summary."),
    ] = False,
    allow_code_outside: Annotated[
        bool, typer.Option("--allow-code-outside", help=ALLOW_CODE_HELP)] = False,
    overrides: SetOption = None,
    resume: Annotated[
        Path | None,
        typer.Option(
            "--resume",
            metavar="<path>",
            help="Continue the interrupted run (Ctrl-C, SIGTERM, SIGKILL, a crash) in this "
                 "results directory from its last checkpoint, with the case it was started "
                 "with; replaces --out. The results equal an uninterrupted run's. A "
                 "completed run is left as it is (exit 0).",
        ),
    ] = None,
) -> None:
    """Simulate a case; results (netCDF, optional VTK) are written as the run goes."""

    if out is not None and not out.strip():  # an empty --out would be the working directory
        raise ParameterError("--out", "must name a directory (use --out . for this one)", out)
    result = execute(load_case(case, allow_code_outside=allow_code_outside,
                               overrides=overrides),
                     None if out is None else Path(out), quiet=quiet, resume=resume)
    if result.status != "completed":
        raise typer.Exit(1)


def check(
    # path_type=str: the file name as typed, echoed verbatim (a Path would normalise it)
    case: Annotated[Path, typer.Argument(help=CASE_HELP, path_type=str)],
    resolved: Annotated[
        bool, typer.Option("--resolved", help="Print the case with every default filled in.")
    ] = False,
    allow_code_outside: Annotated[
        bool, typer.Option("--allow-code-outside", help=ALLOW_CODE_HELP)] = False,
    overrides: SetOption = None,
) -> None:
    """Validate a case file (unknown keys, types, ranges, consistency) and describe it.

    A custom cross-section law is located and checked, never run (run, modes, critical do).
    """

    c = load_case(Path(case), allow_code_outside=allow_code_outside, overrides=overrides)
    code = c.custom_code()
    if resolved:
        typer.echo(c.to_toml(), nl=False)
        return
    g = c.dimensionless()
    wave = None
    from flexitube.case.build import has_exact_wave

    if has_exact_wave(c):  # does the wave exist, and fit the tube? (seconds)
        from flexitube.case.build import system
        from flexitube.case.travelling import describe, exact_wave

        wave = exact_wave(c)
        system(c, wave=wave)
    given = f" with {', '.join(c.overrides)}" if c.overrides else ""
    typer.echo(f"{case}{given}: valid. {c.title or c.name}")
    if code is not None:
        typer.echo(f"  runs Python code: the cross-section law is the {code} (not run by check)")
    typer.echo(
        f"  β = {g['beta']:.4g}, u = {g['u']:.4g}, γ = {g['gamma']:.4g} "
        f"(Païdoussis' groups), time scale L²√((M+m)/EI) = {g['time_scale']:.4g} s"
    )
    if wave is not None:
        typer.echo(f"  {describe(c, wave)}")
    ref = c.classical_critical()
    if ref is not None:
        if ref["u_cr"] is None:
            typer.echo(f"  classical model ({ref['bc']}, this β and γ): stable up to "
                       f"u = {ref['u_max']:.4g}")
        else:
            side = "above" if g["u"] > ref["u_cr"] else "below"
            typer.echo(f"  classical model ({ref['bc']}, this β and γ): {ref['kind']} at "
                       f"u_cr = {ref['u_cr']:.4g} (U = {ref['U_cr']:.4g} m/s); this case's "
                       f"u = {g['u']:.4g} is {side} it")
    warning = c.stays_straight_above_critical(ref) if ref is not None else None
    if warning is not None:
        typer.echo(f"warning: {warning}", err=True)


def _modes_json(result) -> str:
    return json.dumps(result.to_dict(), indent=2, allow_nan=True, ensure_ascii=False)


def modes(
    case: Annotated[Path, typer.Argument(help=CASE_HELP)],
    count: Annotated[
        int | None,
        typer.Option(
            "--count", "-n", min=1, max=1000,
            help="Number of rows in all (a degenerate pair is one row; default: modes.count).",
        ),
    ] = None,
    kind: Annotated[
        str | None,
        typer.Option("--kind", metavar="<kind>",
                     help="Only modes of this kind: bending, torsion, axial, shear."),
    ] = None,
    plot: Annotated[
        str | None,
        typer.Option("--plot", metavar="<path>",
                     help="Write the shapes of the listed modes to this figure (.png, .pdf or "
                     ".svg)."),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    allow_code_outside: Annotated[
        bool, typer.Option("--allow-code-outside", help=ALLOW_CODE_HELP)] = False,
    overrides: SetOption = None,
) -> None:
    """Modes of the case linearised about its equilibrium, grouped by kind (bending, torsion,
    axial, shear): the least stable and the growing ones, then the lowest of each kind."""
    from flexitube.case.build import MODE_KINDS, linear_modes, significant_growth

    if kind is not None and kind not in MODE_KINDS:
        raise ParameterError("--kind", "must be one of " + ", ".join(MODE_KINDS), kind)
    if plot is not None:
        from flexitube.io.paths import writable_file

        writable_file(plot, "--plot", (".png", ".pdf", ".svg"))
    c = load_case(case, allow_code_outside=allow_code_outside, overrides=overrides)
    enable_compilation_cache()
    result = linear_modes(c, count=count, kind=kind)
    written = None
    if plot is not None:
        from flexitube.viz.modes import save_mode_figure

        written = save_mode_figure(result, plot, title=c.title or c.name)
    if as_json:
        typer.echo(_modes_json(result))
        if written is not None:
            typer.echo(f"wrote {written}", err=True)
        return
    from rich import box
    from rich.table import Table

    table = Table(title=f"{c.title or c.name}: modes about the equilibrium",
                  box=box.SIMPLE_HEAD, padding=(0, 1), pad_edge=False)
    # "#": the mode's number(s) in the list initial.mode counts (1 = the least stable);
    # "judged": the mode lies in the band in which the grid decides stability
    # (docs/theory/discretisation.md §9); the verdict is made on those modes only
    # short headers and no wrapping: the table fits 80 columns (a log file, a pipe) without
    # cutting a number
    for col in ("#", "kind", "plane", "mult.", "f (Hz)", "growth (1/s)", "damping",
                "judged"):
        table.add_column(col, justify="left" if col in ("kind", "plane") else "right",
                         no_wrap=True)
    for i, m in enumerate(result.modes):
        if i and m["kind"] != result.modes[i - 1]["kind"]:
            table.add_section()
        table.add_row(
            ",".join(str(n) for n in m["numbers"]),
            m["kind"],
            m["plane"] or "",
            str(m["multiplicity"]),
            f"{m['frequency_hz']:.4g}",
            f"{significant_growth(complex(*m['eigenvalue'])) + 0.0:.4g}",
            f"{m['damping_ratio'] if significant_growth(complex(*m['eigenvalue'])) else 0.0:.4g}",
            "yes" if m["resolved"] else "no",
        )
    console = _console(stderr=False)
    console.print(table)
    if not all(m["resolved"] for m in result.modes):
        console.print("judged = no: above the band in which this grid decides stability; "
                      "such a mode's damping is a discretisation error (refine the grid)")
    console.print(result.verdict)
    if written is not None:
        console.print(f"wrote {written}")


def critical(
    case: Annotated[Path, typer.Argument(help=CASE_HELP)],
    param: Annotated[
        str | None,
        typer.Option(
            "--param",
            "-p",
            help="Dotted case key to vary, e.g. fluid.speed (default: critical.param).",
        ),
    ] = None,
    low: Annotated[float | None, typer.Option(help="Lower end of the search interval.")] = None,
    high: Annotated[float | None, typer.Option(help="Upper end of the search interval.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    allow_code_outside: Annotated[
        bool, typer.Option("--allow-code-outside", help=ALLOW_CODE_HELP)] = False,
    overrides: SetOption = None,
) -> None:
    """Critical value of a case parameter: where the equilibrium first loses stability."""
    from flexitube.case.build import critical_value

    c = load_case(case, allow_code_outside=allow_code_outside, overrides=overrides)
    key = param or c.critical.param
    c.numeric(key)  # a numeric key, or a one-line error
    for name, v in (("--low", low), ("--high", high)):
        if v is not None and not math.isfinite(v):
            raise ParameterError(name, "must be a finite number", v)
    enable_compilation_cache()
    result = critical_value(c, key, low=low, high=high)
    if as_json:
        typer.echo(json.dumps(result.to_dict(), indent=2, allow_nan=True, ensure_ascii=False))
        return
    typer.echo(result.message)
    for warning in result.warnings:
        typer.echo(f"warning: {warning}", err=True)


def demo(
    out: Annotated[Path, typer.Option("--out", "-o", help="Results directory.")] = Path(
        "results/demo"
    ),
    elements: Annotated[
        int | None, typer.Option(min=4, max=400, help="Override the number of elements.")
    ] = None,
    duration: Annotated[
        float | None, typer.Option(min=0.01, help="Override the simulated time (s).")
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
) -> None:
    """Run the garden-hose demo: results, a figure, an animation and the HTML viewer."""
    import time

    from flexitube.case.demo import demo_case
    from flexitube.io.netcdf import load
    from flexitube.viz.animate import animate as make_animation
    from flexitube.viz.plots import save_figure
    from flexitube.viz.viewer import write_viewer

    c = demo_case(elements=elements, duration=duration)
    result = execute(c, out, quiet=quiet)
    ds = load(result.results)
    products = [
        ("the snapshots figure", lambda: save_figure(ds, out / "snapshots.png", "snapshots")),
        ("the tip-motion figure", lambda: save_figure(ds, out / "tip.png", "tip")),
        ("the animation", lambda: make_animation(ds, out / "animation.gif")),
        ("the HTML viewer", lambda: write_viewer(ds, out / "view.html")),
    ]
    for what, make in products:
        # each product takes seconds (the GIF most): say what is being made before, and
        # how long it took after, so the demo never waits silently
        if not quiet:
            typer.echo(f"  drawing {what} …", err=True)
        start = time.perf_counter()
        path = make()
        took = "" if quiet else f" ({time.perf_counter() - start:.1f} s)"
        typer.echo(f"wrote {path}{took}")
    if result.status != "completed":
        raise typer.Exit(1)
