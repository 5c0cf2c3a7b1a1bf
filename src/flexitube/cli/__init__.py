"""Command-line interface (``flexitube``), built with Typer.

Each command group lives in its own module and is registered here. Errors in user input
(click usage errors and :class:`flexitube.errors.ParameterError`) are reported as one line on
stderr with exit code 2, never as a traceback.
"""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from flexitube.cli._typer import Command, RootGroup

app = typer.Typer(
    name="flexitube",
    help="Dynamics and stability of flexible tubes conveying fluid.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    cls=RootGroup,
)


def version() -> str:
    """The installed package's version (its metadata; the source tree's when not installed)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("flexitube")
    except PackageNotFoundError:
        from flexitube import __version__

        return __version__


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"flexitube {version()}")
        raise typer.Exit()


@app.callback()
def _root(
    show_version: Annotated[
        bool,
        typer.Option("--version", is_eager=True, callback=_print_version,
                     help="Print the version and exit."),
    ] = False,
) -> None:
    """Dynamics and stability of flexible tubes conveying fluid."""


def _register() -> None:
    from flexitube.cli import dispersion, stability

    stability.app.command("dispersion", cls=Command)(dispersion.dispersion)
    app.add_typer(stability.app, name="stability")

    from flexitube.cli import results, simulation, waves

    # listed in flexitube --help in the order of _typer.ORDER
    for command in (simulation.run, simulation.modes, simulation.critical, simulation.check,
                    simulation.demo, results.plot, results.animate, results.view, results.vtk,
                    waves.waves):
        app.command(cls=Command)(command)

    from flexitube.cli import sweep

    app.command(cls=Command)(sweep.sweep)


_register()


def run(argv: list[str] | None = None) -> int:
    """Run the CLI on ``argv`` (default: ``sys.argv[1:]``) and return the exit code."""
    from flexitube import _cpu_threads
    from flexitube.errors import ParameterError

    command = typer.main.get_command(app)
    try:
        # checked before any command (most never import JAX, which reads it)
        _cpu_threads.requested_threads()
        rv = command.main(args=argv, prog_name="flexitube", standalone_mode=False)
    except ParameterError as exc:
        print(f"flexitube: error: {exc}", file=sys.stderr)
        return 2
    except typer.Exit as exc:
        return exc.exit_code
    except typer.Abort:
        print("flexitube: aborted", file=sys.stderr)
        return 1
    except typer.TyperException as exc:  # usage errors: bad option, bad value (exit code 2)
        message = " ".join(exc.format_message().split())
        if message:  # an empty message means help was shown (no arguments)
            print(f"flexitube: error: {message}", file=sys.stderr)
        return exc.exit_code
    return rv if isinstance(rv, int) else 0


def main() -> None:
    """Entry point of the ``flexitube`` console script."""
    sys.exit(run())
