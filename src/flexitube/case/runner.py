"""Running a case: simulator chunks → netCDF (+ VTK) as the run goes → end-of-run summary.

:func:`run_case` is what ``flexitube run`` calls; :func:`simulate` is the notebook form
(returns the results as an ``xarray.Dataset``). Both take the simulator through an
:class:`Engine` — the adapter :func:`flexitube.case.build.engine` builds one from a case with
:mod:`flexitube.dynamics`; any object with the same fields works (tests use a synthetic one).

A results directory holds::

    case.toml       the case file as written
    resolved.toml   every key with its value (defaults filled in)
    results.nc      netCDF4, appended and flushed per chunk (status: running → completed …)
    checkpoint.npz  the time loop's state after the last saved chunk, while the run is not
                    completed (:mod:`flexitube.case.checkpoint`; ``run_case(resume=DIR)``)
    tube.pvd, vtk/  VTK time series, if output.vtk = true
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from flexitube.case.case import Case
from flexitube.errors import ParameterError

Chunk = Mapping[str, np.ndarray]


@dataclasses.dataclass
class Engine:
    """A simulation ready to run, as the runner needs it.

    Attributes:

    * ``static`` -- ``s_node`` (node), ``s_element`` (element), optionally ``s_joint``, m, and
      ``reference_position`` (node, 3), m (the unperturbed configuration).
    * ``t_end`` -- final simulated time, s.
    * ``run`` -- ``run(callback)`` runs the simulation, calling ``callback(chunk)`` with each
      chunk of saved states (``time`` (n,) s plus the fields of the results contract, leading
      axis n); returns ``None`` when it finished, or a one-line reason when the integration
      failed (e.g. a Newton solve did not converge).
    * ``attrs`` -- extra global attributes for the results file (time step, integrator, …).
    * ``analyse`` -- optional ``analyse(ds)`` of the written results (an ``xarray.Dataset``)
      returning an object with ``apply(summary)`` (the run summary with the analysis) and
      ``attributes()`` (added to the results file): e.g. the measured speed and shape error
      of an exact travelling wave (:func:`flexitube.case.travelling.measure`).
    * ``compile`` -- optional ``compile()`` that compiles the time loop before ``run``
      (returns (seconds, whether it came from the persistent compilation cache)), so that it
      can be shown as its own phase.
    * ``checkpoint`` -- optional ``checkpoint()``, called after each chunk was given to the
      callback: the complete loop state the next chunk starts from, a dict with ``leaves``
      (list of arrays), ``done`` (frames computed) and ``stats`` (JSON-serialisable), or
      ``None`` when no chunk follows. An engine without it cannot be resumed.
    * ``restore`` -- optional ``restore(point)`` (a ``checkpoint()`` dict): the next ``run``
      continues from there instead of from the initial state.
    """

    static: dict[str, np.ndarray]
    t_end: float
    run: Callable[[Callable[[Chunk], None]], str | None]
    attrs: dict = dataclasses.field(default_factory=dict)
    analyse: Callable | None = None
    compile: Callable[[], tuple[float, bool]] | None = None
    checkpoint: Callable[[], dict | None] | None = None
    restore: Callable[[dict], None] | None = None


@dataclasses.dataclass(frozen=True)
class RunResult:
    """What :func:`run_case` did: ``directory``, ``results`` (the .nc path), ``status``
    ("completed", "failed"), the motion ``summary`` (:class:`~flexitube.viz.motion.MotionSummary`;
    its message includes the engine's analysis, e.g. of an exact travelling wave),
    ``saved_states`` and ``wall_time`` (s). A resumed run: ``resumed_from`` (s), the
    simulated time it continued from; ``already_completed`` when there was nothing to
    resume (the results are those of the earlier run, ``summary`` is None)."""

    directory: Path
    results: Path
    status: str
    summary: object
    saved_states: int
    wall_time: float
    vtk: Path | None = None
    resumed_from: float | None = None
    already_completed: bool = False


def as_case(case) -> Case:
    """A :class:`Case` from a Case, a path to a TOML file, or a dict of tables."""
    if isinstance(case, Case):
        return case
    if isinstance(case, dict):
        return Case.from_dict(case)
    if isinstance(case, str | Path):
        return Case.from_toml(case)
    raise ParameterError("case", "must be a Case, a TOML file path or a dict",
                         type(case).__name__)


def case_attributes(case: Case) -> dict:
    """Global attributes describing the case (for results files; SI units)."""
    from flexitube import __version__

    t = case.tube
    return {
        "title": case.title or case.name,
        "source": f"flexitube {__version__}",
        "flexitube_version": __version__,
        "case_name": case.name,
        "case_file": str(case.path) if case.path is not None else "",
        "case_toml": case.text,
        "case_resolved": case.to_toml(),
        "tube_length": t.length,
        "display_radius": t.display_radius(),
        "flow_area0": t.area0(),
        "topology": case.boundary.topology,
        "boundary_start": case.boundary.start,
        "boundary_end": case.boundary.end,
        "boundary_flow": case.boundary.flow,
        "fluid_density": case.fluid.density,
        "inflow": case.fluid.inflow_value(),
        "inflow_kind": "flux" if case.fluid.flux is not None else "speed",
    }


def default_engine(case: Case) -> Engine:
    """The simulator's :class:`Engine` for ``case`` (:func:`flexitube.case.build.engine`)."""
    from flexitube.case.build import engine

    return engine(case)


#: What a run writes into its results directory beside its results file (a re-run replaces
#: all of it).
RUN_OUTPUTS = ("case.toml", "resolved.toml", "tube.pvd", "vtk", "checkpoint.npz")


def prepare_directory(directory: Path, name: str) -> Path:
    """The results ``directory``, created if needed and checked writable before any work
    starts. If it holds an earlier run (a ``results.nc``), that run's results and other
    outputs (:data:`RUN_OUTPUTS`) are removed, so that no file of it (a VTK series) is left beside
    the new ones; other files are never touched. ``name`` (the option or key that chose
    it) names the one-line error otherwise."""
    import shutil

    from flexitube.io.netcdf import RESULTS_FILE
    from flexitube.io.paths import writable_directory

    directory = writable_directory(directory, name)
    if (directory / RESULTS_FILE).is_file():  # an earlier run's directory, not any folder
        for entry in (RESULTS_FILE, *RUN_OUTPUTS):
            old = directory / entry
            if old.is_dir() and not old.is_symlink():
                shutil.rmtree(old)
            elif old.exists() or old.is_symlink():
                old.unlink()
    return directory


def results_size(case: Case) -> tuple[int, int]:
    """(saved states, bytes) of a run's results file before compression: every saved field
    of :data:`flexitube.io.schema.VARIABLES` in float64 per state (an upper bound: the file
    is compressed losslessly), plus the VTK series when ``output.vtk``."""
    from flexitube.io.schema import COMPONENTS, VARIABLES

    n = case.discretisation.elements
    cyclic = case.boundary.topology != "open"
    sizes = {"node": n if cyclic else n + 1, "element": n, "joint": n if cyclic else n - 1,
             **{k: len(v) for k, v in COMPONENTS.items()}}
    fields = case.output.fields
    names = VARIABLES if "all" in fields else {*fields, "position"}
    per_state = sum(8 * math.prod(sizes.get(d, 1) for d in VARIABLES[k].dims) for k in names)
    states = int(case.run.duration / case.save_every + 1e-9) + 1
    total = states * per_state * (2 if case.output.vtk else 1)
    return states, total


def check_disk_space(case: Case, directory: Path) -> None:
    """Refuse (one line, output.every) a run whose results would not fit on the disk of
    ``directory``: better than a run that fails when the disk is full, hours in."""
    import shutil

    states, need = results_size(case)
    free = shutil.disk_usage(directory).free
    if need > free:
        raise ParameterError(
            "output.every", f"the results would take up to {need / 1e9:.3g} GB ({states} saved "
            f"states) and {directory} has {free / 1e9:.3g} GB free: save less often or fewer "
            "output.fields", case.save_every)


# Peak resident memory of `flexitube run` (the nonlinear simulator, implicit), measured on
# the project machine for N = 8 / 1000 / 4000 / 8000 elements (benchmarks/README.md):
# JAX and the compiled step, plus a part linear in N. Used to refuse, before any work, a
# run that cannot fit in the machine's memory (it would swap or be killed).
MEMORY_BASE = 1.3e9  # bytes
MEMORY_PER_ELEMENT = 1.5e5  # bytes


def available_memory() -> float | None:
    """Bytes of this machine's memory (Linux ``MemTotal``; what other processes hold may be
    freed or swapped, so only a run beyond the whole memory is sure to fail), or None."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return float(line.split()[1]) * 1024.0
    except OSError:
        return None
    return None


def resolved_text(case: Case) -> str:
    """The resolved case (every key) as TOML, headed by the command-line overrides applied
    to the file, if any, as comments (``resolved.toml`` of a results directory)."""
    head = ""
    if case.overrides:
        source = case.path.name if case.path is not None else "the case"
        head = (f"# {source} with the overrides\n"
                + "".join(f"#   --set {item}\n" for item in case.overrides) + "\n")
    return head + case.to_toml()


def check_memory(case: Case) -> None:
    """Refuse (one line, discretisation.elements) a run whose estimated peak memory
    (:data:`MEMORY_BASE` + :data:`MEMORY_PER_ELEMENT` × N) exceeds what is available."""
    n = case.discretisation.elements
    need = MEMORY_BASE + MEMORY_PER_ELEMENT * n
    have = available_memory()
    if have is not None and need > have:
        raise ParameterError(
            "discretisation.elements", f"a run of {n} elements needs about {need / 1e9:.3g} GB "
            f"of memory ({MEMORY_BASE / 1e9:g} GB + {MEMORY_PER_ELEMENT / 1e6:g} MB per element, "
            f"measured) and this machine has {have / 1e9:.3g} GB: use fewer elements", n)


def _resume_point(case: Case, directory: Path):
    """(frames kept, t of the last kept frame (s) or None, checkpoint dict or None) for
    continuing the run in ``directory`` (:func:`run_case` with ``resume``), after checking
    that it may be continued: its results file exists, was started from this case and was
    not completed (:class:`ParameterError` naming ``--resume`` otherwise; a completed run is
    returned as frames None)."""
    from flexitube import __version__
    from flexitube.case import checkpoint
    from flexitube.io.netcdf import RESULTS_FILE, load

    path = directory / RESULTS_FILE
    if not path.is_file():
        raise ParameterError("--resume", "is not a results directory (no results.nc): "
                             "nothing to resume", str(directory))
    try:
        ds = load(path, require_frames=False)
    except ParameterError as exc:
        raise ParameterError("--resume", f"cannot continue the run: {exc}") from None
    attrs = dict(ds.attrs)
    on_file = int(ds.sizes.get("time", 0))
    ds.close()
    status = attrs.get("status")
    if "case_sha256" not in attrs:
        raise ParameterError("--resume", f"the results in {directory} were not written by a "
                             "run that can be resumed (no case_sha256 attribute: an older "
                             "flexitube or another program)")
    if attrs["case_sha256"] != checkpoint.case_hash(case):
        raise ParameterError("--resume", f"{directory} holds a run of another case "
                             f"({attrs.get('case_name', '?')!r} from "
                             f"{attrs.get('case_file') or 'a dict'}, other values): resume it "
                             "with the case (and --set options) it was started with")
    if status == "completed":
        return None, None, None
    if status == "running":
        raise ParameterError("--resume", f"the run in {directory} is still running (process "
                             f"{attrs.get('writer_pid')} on {attrs.get('writer_host')}): stop "
                             "it first")
    where = directory / checkpoint.CHECKPOINT_FILE
    if not where.exists():  # killed before its first chunk was saved: start again
        return 0, None, None
    meta, leaves = checkpoint.read(where)
    if meta.get("flexitube_version") != __version__:
        raise ParameterError("--resume", f"the checkpoint {where} was written by flexitube "
                             f"{meta.get('flexitube_version')}, this is {__version__}: resume "
                             "it with that version, or run the case again without --resume")
    if meta.get("case_sha256") != attrs.get("case_sha256"):
        raise ParameterError("--resume", f"the checkpoint {where} belongs to another run: run "
                             "the case again without --resume")
    frames = int(meta["frames"])
    if frames > on_file:
        raise ParameterError("--resume", f"the checkpoint {where} is ahead of results.nc "
                             f"({frames} > {on_file} frames): run the case again without "
                             "--resume")
    return frames, float(meta["t"]), {"leaves": leaves, "done": meta["done"],
                                      "stats": meta["stats"]}


def _copy_frames(writer, source: Path, n: int, chunk: int) -> None:
    """Append the first ``n`` saved states of the results file ``source`` to ``writer``, in
    chunks of ``chunk`` states (bit for bit)."""
    from flexitube.io.netcdf import saved_frames

    frames = saved_frames(source, n)
    for i in range(0, n, max(chunk, 1)):
        writer.append({k: v[i:i + chunk] for k, v in frames.items()})


def run_case(case, out=None, *, progress: Callable[[float, float], None] | None = None,
             engine: Engine | None = None,
             on_compile: Callable[[str, float | None, bool], None] | None = None,
             resume=None) -> RunResult:
    """Run a case and write its results directory; returns a :class:`RunResult`.

    ``out`` overrides the results directory (default: ``case.results_dir()``). ``progress``
    is called as ``progress(t, t_end)`` (s) after every chunk; ``on_compile(phase,
    seconds, cached)`` before ("start", None, False) and after ("done", s, from the cache)
    the time loop is compiled (:attr:`Engine.compile`). ``engine`` defaults to
    :func:`default_engine` (the nonlinear simulator). On an exception
    (including Ctrl-C) the results file keeps every chunk written so far and is marked
    ``interrupted``/``failed``; the exception propagates. After every saved chunk the time
    loop's state is checkpointed (``checkpoint.npz``, :mod:`flexitube.case.checkpoint`;
    removed when the run completes).

    ``resume`` (a results directory; replaces ``out``) continues the interrupted or failed
    run there — killed by any signal or crashed — from its last checkpoint: the frames saved
    after it are dropped and computed again, and the results equal those of a run that was
    never interrupted. The case must be the one the run was started with (the SHA-256 of
    the resolved case is compared; :class:`ParameterError` naming ``--resume`` otherwise).
    A completed run is not run again (``already_completed``).
    """
    from flexitube import __version__
    from flexitube.case import checkpoint
    from flexitube.io.netcdf import RESULTS_FILE, ResultsWriter, load
    from flexitube.io.vtk import VTKSeriesWriter
    from flexitube.viz.motion import summarise

    case = as_case(case)
    if resume is not None and out is not None:
        raise ParameterError("--resume", "replaces --out (the run continues in its own "
                             "directory): give one of them", str(out))
    kept, resumed_from, point = 0, None, None
    if resume is not None:
        from flexitube.io.paths import writable_directory

        directory = Path(resume)
        if not (directory / RESULTS_FILE).is_file():
            raise ParameterError("--resume", "is not a results directory (no results.nc): "
                                 "nothing to resume", str(resume))
        directory = writable_directory(directory, "--resume")
        kept, resumed_from, point = _resume_point(case, directory)
        if kept is None:
            with load(directory / RESULTS_FILE) as ds:
                n = int(ds.sizes.get("time", 0))
            return RunResult(directory, directory / RESULTS_FILE, "completed", None, n, 0.0,
                             already_completed=True)
    else:
        directory = prepare_directory(case.results_dir(out),
                                      "--out" if out is not None else "output.directory")
    check_disk_space(case, directory)
    if engine is None:
        check_memory(case)
    (directory / "case.toml").write_text(case.text, encoding="utf-8")
    (directory / "resolved.toml").write_text(resolved_text(case), encoding="utf-8")
    if engine is None:
        engine = default_engine(case)
    if point is not None and getattr(engine, "restore", None) is None:
        raise ParameterError("--resume", "this engine cannot continue a run from a checkpoint")
    start = _time.perf_counter()
    digest = checkpoint.case_hash(case)
    attrs = {**case_attributes(case), **engine.attrs,
             "case_overrides": "\n".join(case.overrides), "case_sha256": digest}
    path = directory / RESULTS_FILE
    if resume is None:
        writer = ResultsWriter(path, static=engine.static, attrs=attrs,
                               fields=case.output.fields)
    else:
        # a new file holding the frames up to the checkpoint replaces the old one atomically
        # (netCDF cannot shrink a dimension in place); appending continues in it
        with load(path, require_frames=False) as old:
            created = old.attrs.get("created")
        if resumed_from is not None:
            attrs |= {"resumed_from_time_s": resumed_from, "resumed_at": _now_utc()}
        tmp = directory / f".{RESULTS_FILE}.resume.tmp"
        writer = ResultsWriter(tmp, static=engine.static, attrs=attrs,
                               fields=case.output.fields)
        _copy_frames(writer, path, kept, case.output.chunk)
        writer.set_attributes(created=created)
        writer.move_to(path)
        if point is not None:
            engine.restore(point)
    vtk = None
    if case.output.vtk:
        vtk = VTKSeriesWriter(directory / "vtk", radius=case.tube.display_radius(),
                              area0=case.tube.area0(),
                              closed=case.boundary.topology == "ring",
                              pvd=directory / "tube.pvd")
        if kept:  # the series up to the checkpoint is kept; later files are written again
            from flexitube.io.netcdf import saved_frames

            times = saved_frames(path, kept)["time"]
            vtk.entries = [(float(t), f"tube_{i:06d}.vtp") for i, t in enumerate(times)]
    save_point = getattr(engine, "checkpoint", None)
    where = directory / checkpoint.CHECKPOINT_FILE
    if resume is None or point is None:
        where.unlink(missing_ok=True)

    def callback(chunk: Chunk) -> None:
        writer.append(chunk)
        if vtk is not None:
            vtk.append(chunk)
        if save_point is not None and not writer.pending:
            state = save_point()
            if state is not None:
                checkpoint.write(where, leaves=state["leaves"], meta={
                    "case_sha256": digest, "flexitube_version": __version__,
                    "frames": writer.n_saved, "t": writer.t_last,
                    "done": state["done"], "stats": state["stats"]})
        if progress is not None and writer.t_last is not None:
            progress(writer.t_last, engine.t_end)

    try:
        compile_loop = getattr(engine, "compile", None)
        if compile_loop is not None:
            if on_compile is not None:
                on_compile("start", None, False)
            seconds, cached = compile_loop()
            if on_compile is not None:
                on_compile("done", seconds, cached)
        failure = engine.run(callback)
    except KeyboardInterrupt as exc:
        writer.close("interrupted", error=str(exc) or "interrupted by the user "
                     "(KeyboardInterrupt)")
        raise
    except BaseException as exc:
        writer.close("failed", error=f"{type(exc).__name__}: {exc}"[:2000])
        raise
    status = "completed" if failure is None else "failed"
    if failure is not None:
        writer.set_attributes(status="failed", error=failure)
    summary = None
    extra = {}
    if writer.n_saved:
        ds = load(path)
        summary = summarise(ds)
        if engine.analyse is not None:
            report = engine.analyse(ds)
            extra.update(report.attributes())
            summary = report.apply(summary)
    if summary is not None:
        extra |= {
            "summary": summary.message,
            "summary_kind": summary.kind,
            "summary_frequency_hz": summary.frequency,
            "summary_amplitude_m": summary.amplitude,
        }
    wall = _time.perf_counter() - start
    writer.close(status, wall_time_s=wall, error=failure, **extra)
    if status == "completed":
        where.unlink(missing_ok=True)
    return RunResult(directory, path, status, summary, writer.n_saved, wall,
                     vtk=None if vtk is None else vtk.pvd, resumed_from=resumed_from)


def _now_utc() -> str:
    import datetime as _dt

    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def simulate(case, out=None, *,
             progress: bool | Callable[[float, float], None] | None = True):
    """Run a case (a :class:`Case`, a TOML path or a dict) and return its results Dataset.

    Writes the results directory like ``flexitube run`` (``out`` or the case's default) and
    returns :func:`flexitube.io.load` of it: an ``xarray.Dataset`` with SI variables
    (position in m, time in s, …) and the run summary in ``ds.attrs["summary"]``.

    ``progress=True`` (default) reports on standard error like ``flexitube run``: set-up,
    the compile of the time loop as its own timed phase, then a live bar of the simulated
    time in a terminal or notebook, plain lines elsewhere
    (:class:`flexitube.progress.RunProgress`); ``False``/``None``: silent; a callable is
    called as ``progress(t, t_end)`` (s) after every saved chunk.
    """
    from flexitube.io.netcdf import load

    if progress is True:
        from flexitube.progress import RunProgress

        case = as_case(case)
        with RunProgress(case.name) as reporter:
            reporter.message(f"simulating {case.name}: setting up …")
            result = run_case(case, out, progress=reporter.update,
                              on_compile=reporter.compile)
        reporter.message(f"{result.status}: {result.results} "
                         f"({result.saved_states} states, {result.wall_time:.1f} s)")
    else:
        result = run_case(case, out, progress=progress or None)
    return load(result.results)
