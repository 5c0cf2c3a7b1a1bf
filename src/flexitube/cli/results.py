"""``flexitube plot | animate | view | vtk RESULTS``: pictures and exports of a results file.

These commands only read results (a results directory or its ``results.nc``), so figures can
be redone without rerunning anything, also while a run is still writing the file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from flexitube.errors import ParameterError
from flexitube.io.paths import writable_directory, writable_file

RESULTS_HELP = "Results directory (or its results.nc file)."


def _out_path(results: Path, out: Path | None, default_name: str) -> Path:
    if out is not None:
        return out
    base = results if results.is_dir() else results.parent
    return base / default_name


def _echo_written(path: Path) -> None:
    typer.echo(f"wrote {path}")


FRAME_HELP = ("Drawing frame: auto, lab or comoving (comoving removes the material's mean "
              "drift; the default for a travelling wave). Gravity always points down the "
              "picture.")
EXAGGERATE_HELP = "Multiply the displacement from the reference shape (stated on the picture)."


def plot(
    results: Annotated[Path, typer.Argument(help=RESULTS_HELP)],
    what: Annotated[
        str, typer.Option("--what", "-w", help="What to plot: tip, energy, spacetime or snapshots.")
    ] = "tip",
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", "-o", help="Image file (.png, .pdf, .svg); default RESULTS/<what>.png."
        ),
    ] = None,
    dpi: Annotated[int, typer.Option(min=20, max=1200, help="Resolution of raster images.")] = 120,
    frame: Annotated[str, typer.Option("--frame", help=FRAME_HELP)] = "auto",
    exaggerate: Annotated[float, typer.Option("--exaggerate", help=EXAGGERATE_HELP)] = 1.0,
    reference: Annotated[float | None, typer.Option(
        "--reference", help="On a sweep of one key: mark this value of the key (e.g. the "
        "critical speed) and add a top axis of key / value.")] = None,
) -> None:
    """Plot a run: tip motion, energy budget, space–time map or snapshots of the tube.

    On a sweep directory: its quantities against the swept keys (--what: one of them).
    """
    from flexitube.io.netcdf import drawable, load
    from flexitube.sweep.dataset import is_sweep
    from flexitube.viz.plots import KINDS, check_frame, save_figure

    if is_sweep(results):
        from flexitube.sweep.dataset import load_sweep
        from flexitube.viz.sweep import quantities, save_sweep_figure

        ds = load_sweep(results)
        quantity = None if what == "tip" else what  # "tip", the default: the usual ones
        quantities(ds, quantity)
        target = writable_file(_out_path(results, out, "sweep.png"), "--out",
                               (".png", ".pdf", ".svg"))
        _echo_written(save_sweep_figure(ds, target, quantity, dpi=dpi, reference=reference))
        return
    if reference is not None:
        raise ParameterError("--reference", "is for a sweep directory (flexitube sweep)",
                             reference)
    if what not in KINDS:
        raise ParameterError("--what", f"must be one of {', '.join(KINDS)}", what)
    check_frame(frame, exaggerate)
    target = writable_file(_out_path(results, out, f"{what}.png"), "--out",
                           (".png", ".pdf", ".svg"))
    ds = drawable(load(results))
    _echo_written(save_figure(ds, target, what, dpi=dpi, frame=frame, exaggerate=exaggerate))


def animate(
    results: Annotated[Path, typer.Argument(help=RESULTS_HELP)],
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            "-o",
            help=("Animation file, .gif or .mp4 (MP4 needs imageio-ffmpeg); "
                  "default RESULTS/animation.gif."),
        ),
    ] = None,
    fps: Annotated[int, typer.Option(min=1, max=120, help="Frames per second.")] = 25,
    frames: Annotated[
        int, typer.Option(min=2, max=5000, help="Most frames (real time if enough, else faster).")
    ] = 300,
    start: Annotated[float | None, typer.Option(help="Start at this time (s).")] = None,
    end: Annotated[float | None, typer.Option(help="End at this time (s).")] = None,
    frame: Annotated[str, typer.Option("--frame", help=FRAME_HELP)] = "auto",
    exaggerate: Annotated[float, typer.Option("--exaggerate", help=EXAGGERATE_HELP)] = 1.0,
) -> None:
    """Animate a run (side view in the plane of motion) as a GIF or MP4."""
    from flexitube.io.netcdf import drawable, load
    from flexitube.viz.animate import animate as make
    from flexitube.viz.plots import check_frame

    check_frame(frame, exaggerate)
    target = writable_file(_out_path(results, out, "animation.gif"), "--out", (".gif", ".mp4"))
    ds = drawable(load(results))
    _echo_written(make(ds, target, fps=fps, max_frames=frames, start=start, end=end,
                       frame=frame, exaggerate=exaggerate))


def view(
    results: Annotated[Path, typer.Argument(help=RESULTS_HELP)],
    out: Annotated[
        Path | None, typer.Option("--out", "-o", help="HTML file; default RESULTS/view.html.")
    ] = None,
    frames: Annotated[int, typer.Option(min=2, max=20000, help="Number of frames kept.")] = 300,
) -> None:
    """Write a self-contained interactive HTML page: 3D tube, time slider, play, rotate."""
    from flexitube.io.netcdf import drawable, load
    from flexitube.viz.viewer import write_viewer

    target = writable_file(_out_path(results, out, "view.html"), "--out", (".html", ".htm"))
    ds = drawable(load(results))
    path = write_viewer(ds, target, max_frames=frames)
    _echo_written(path)
    typer.echo(f"open it in a browser: {path.resolve().as_uri()}")  # spaces etc. %-quoted


def vtk(
    results: Annotated[Path, typer.Argument(help=RESULTS_HELP)],
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            "-o",
            help="Directory for the .vtp files; default RESULTS/vtk (index: tube.pvd beside it).",
        ),
    ] = None,
) -> None:
    """Export a run as a VTK time series (tube.pvd + vtk/*.vtp) for ParaView."""
    from flexitube.io.netcdf import drawable, load
    from flexitube.io.vtk import write_vtk

    directory = writable_directory(_out_path(results, out, "vtk"), "--out")
    writable_file(directory.parent / "tube.pvd", "--out")
    ds = drawable(load(results))
    _echo_written(write_vtk(ds, directory, pvd=directory.parent / "tube.pvd"))
