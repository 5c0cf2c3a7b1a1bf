"""``flexitube stability ...``: linear stability of straight tubes (issue 2)."""

from __future__ import annotations

import typer

app = typer.Typer(help="Linear stability: critical flow speeds, neutral curves, dispersion.",
                  no_args_is_help=True)


@app.command()
def hello(beta: float = typer.Option(0.2, help="mass ratio")):
    """placeholder"""
    from flexitube.errors import check_range
    check_range("--beta", beta, 0, 1)
    print(beta)
