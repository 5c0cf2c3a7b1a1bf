"""Running a sweep: every case validated first, then run on a Dask distributed cluster.

:func:`prepare` turns a base case and the ``--vary`` options into the list of cases
(each ``Case.with_overrides`` of the base, validated like the file: a bad value is a
one-line error before any work) and the sweep's definition hash. :func:`run_sweep` runs
the cases that have not finished yet on a ``LocalCluster`` (one single-threaded worker
process per core) or on the cluster of ``--scheduler``; each case runs in
:func:`run_one`, which writes the case's directory ``DIR/cases/<index>/`` (the analysis'
own output and ``summary.json``) and never raises: a failure is a summary with
``status = "failed"`` and a one-line ``reason``. ``DIR/sweep.nc`` is rewritten as cases
finish.

A sweep directory holds::

    sweep.json       the definition (base case text, --vary, --what, samples, seed) and its hash
    sweep.lock       while a sweep runs: its process id and host
    sweep.nc         the Dataset of every case's summary (flexitube.sweep.dataset)
    cases/<index>/   one directory per case: summary.json, and the run's results directory
                     (--what run), modes.json or critical.json

Resuming: a case whose ``summary.json`` exists is finished and not run again; a directory
whose definition hash differs is refused unless ``restart`` (``--restart``) is given.

Ensembles (``--what run``): the cases that share one structure, integrator settings, save
interval, duration and chunk size (:func:`flexitube.case.build.ensemble_key`) run in
batches, each one task and one vmapped ensemble (:func:`run_batch`,
:func:`flexitube.dynamics.simulate_ensemble`); each member's directory is written by
:func:`flexitube.case.runner.run_case` as a run of its own would be. Cases with a custom
cross-section law or a curvature-dependent flow area (the well-posedness watch, which
ensembles do not run) run alone, one per task, as ``modes`` and ``critical`` cases do.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import shutil
import time
from pathlib import Path

from flexitube.errors import ParameterError, one_line
from flexitube.sweep import dataset as sweepdata
from flexitube.sweep.spec import Design, Vary, design

#: bumped when the layout of a sweep directory changes (part of the definition hash)
FORMAT = 1

#: sweep.nc is rewritten after a case finishes, at most this often (s), and at the end
WRITE_INTERVAL = 1.0


@dataclasses.dataclass(frozen=True)
class Sweep:
    """A validated sweep: the ``base`` case, its ``varies`` and ``design``, the analysis
    ``what`` (run, modes, critical), ``param`` (the key ``critical`` searches), the
    ``overrides`` of each case, the ``definition`` (JSON-friendly) and its ``digest``
    (sha256, hex)."""

    base: object
    varies: tuple[Vary, ...]
    design: Design
    what: str
    param: str | None
    overrides: tuple[tuple[str, ...], ...]
    definition: dict
    digest: str
    #: the sweep dataset's format, "netcdf" (sweep.nc) or "zarr" (sweep.zarr); not part of
    #: the definition: it does not change any case
    store: str = "netcdf"

    @property
    def size(self) -> int:
        """Number of cases."""
        return self.design.size


def prepare(base, varies: list[Vary], what: str = "run", *, samples: int | None = None,
            seed: int = 0, param: str | None = None) -> Sweep:
    """Validate a sweep before any work: the keys exist in ``base`` (a
    :class:`flexitube.case.Case`, perhaps with overrides of its own, ``--set``), every
    case (``base.with_overrides``) is a valid case, ``what`` is one of
    :data:`flexitube.sweep.dataset.ANALYSES`, ``param`` (``critical``: default
    ``critical.param``) is a numeric key that is not swept. One-line ParameterError
    otherwise."""
    if what not in sweepdata.ANALYSES:
        raise ParameterError("--what", "must be one of " + ", ".join(sweepdata.ANALYSES), what)
    if seed < 0:
        raise ParameterError("--seed", "must be >= 0", seed)
    for v in varies:
        try:
            base.get(v.key)  # an unknown key: one line naming it, with the closest key
        except ParameterError as exc:
            raise ParameterError(f"--vary {exc.name}", exc.allowed, exc.got) from None
    if what == "critical":
        param = param or base.critical.param
        base.numeric(param)
        if param in {v.key for v in varies}:
            raise ParameterError("--param", "is varied by --vary; critical searches over it, "
                                 "so sweep another key", param)
    elif param is not None:
        raise ParameterError("--param", "applies only with --what critical", param)
    base.custom_code()  # code that is not allowed: refused before anything runs
    d = design(varies, samples, seed)
    from flexitube.case.runner import check_memory

    overrides = []
    for i in range(d.size):
        items = d.overrides(i)
        try:
            case = base.with_overrides(items)
            if what == "run":
                check_memory(case)
        except ParameterError as exc:
            where = f"case {i} of the sweep ({', '.join(items)})"
            raise ParameterError(exc.name, f"{exc.allowed} in {where}", exc.got) from None
        overrides.append(tuple(items))
    definition = {
        "format": FORMAT,
        "case": base.text,
        "case_file": str(base.path) if base.path is not None else "",
        "set": list(base.overrides),
        "vary": [f"{v.key}={v.spec}" for v in varies],
        "what": what,
        "param": param,
        "samples": samples,
        "seed": seed if samples is not None else None,
    }
    digest = hashlib.sha256(json.dumps(definition, sort_keys=True).encode()).hexdigest()
    return Sweep(base, tuple(varies), d, what, param, tuple(overrides), definition, digest)


# ---------------------------------------------------------------------------------------------
# one case (runs on a worker)


def _atomic_json(path: Path, data: dict) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(data, indent=2, allow_nan=True, ensure_ascii=False) + "\n",
                   encoding="utf-8")
    os.replace(tmp, path)


def _finite(x) -> float | None:
    return None if x is None or not math.isfinite(float(x)) else float(x)


def _energy_budget_error(results) -> float | None:
    """max |B(t) − B(0)| / (the energies involved) of a run's results file (1), or None
    without energy diagnostics (:func:`flexitube.viz.plots.energy_balance`)."""
    import numpy as np

    from flexitube.io.netcdf import load
    from flexitube.viz.plots import energy_balance, energy_scale

    ds = load(results, require_frames=False)
    balance = energy_balance(ds)
    if balance is None or not len(balance):
        return None
    scale = energy_scale(ds)
    worst = float(np.nanmax(np.abs(balance - balance[0])))
    return worst / scale if scale > 0 else None


def _run(case, directory: Path, engine=None) -> dict:
    from flexitube.case.runner import run_case
    from flexitube.io.netcdf import load

    result = run_case(case, directory, engine=engine)
    s = result.summary
    out = {"status": result.status, "reason": ""}
    if result.status != "completed":
        attrs = load(result.results, require_frames=False).attrs
        out["reason"] = one_line(attrs.get("error", "") or "the run failed", 300)
    if s is not None:
        out |= {"kind": s.kind, "frequency": _finite(s.frequency),
                "amplitude": _finite(s.amplitude), "growth_rate": _finite(s.growth_rate),
                "deflection": _finite(s.deflection), "message": s.message}
    out["energy_budget_error"] = _energy_budget_error(result.results)
    return out


def _modes(case, directory: Path) -> dict:
    from flexitube.case.build import linear_modes

    result = linear_modes(case)
    _atomic_json(directory / "modes.json", result.to_dict())
    least = next((m for m in result.modes if 1 in m["numbers"]), result.modes[0])
    if result.stable:
        kind = "stable"
    else:
        kind = "divergence" if result.verdict.startswith("unstable by divergence") else "flutter"
    bending = [m for m in result.modes if m["kind"] == "bending"]
    lateral = max(bending, key=lambda m: (m["growth_rate"], -m["frequency_hz"]), default=None)
    return {"status": "completed", "reason": "", "kind": kind, "mode_kind": least["kind"],
            "frequency": least["frequency_hz"], "growth_rate": least["growth_rate"],
            "damping_ratio": least["damping_ratio"],
            "bending_frequency": None if lateral is None else lateral["frequency_hz"],
            "bending_growth_rate": None if lateral is None else lateral["growth_rate"],
            "message": result.verdict}


def _critical(case, directory: Path, param: str) -> dict:
    from flexitube.case.build import critical_value

    result = critical_value(case, param)
    _atomic_json(directory / "critical.json", result.to_dict())
    return {"status": "completed", "reason": "", "kind": result.kind or "stable",
            "critical_value": _finite(result.value), "frequency": _finite(result.frequency_hz),
            "message": result.message}


def _task_case(task: dict):
    from flexitube.case import Case

    base = Case.from_string(task["text"], path=task["path"],
                            allow_code_outside=task["allow_code_outside"])
    return base.with_overrides(task["overrides"])


def run_one(task: dict, *, engine=None, shared: float = 0.0, members: int = 1) -> dict:
    """Run one case of a sweep and return its summary (never raises for the case's own
    failures). ``task``: ``index``, ``text`` and ``path`` of the base case file,
    ``allow_code_outside``, ``overrides`` (``KEY=VALUE``), ``values`` ({key: value}),
    ``what``, ``param``, ``directory`` (the case's directory, absolute) and ``digest``.

    Writes ``directory/summary.json``: the ``values`` and ``overrides``, ``status``
    (completed, failed), ``reason`` (one line), ``wall_time`` (s), ``message`` and the
    quantities of :data:`flexitube.sweep.dataset.QUANTITIES` (SI; None where the case
    has none), and returns it. ``engine`` (``--what run``): a member's engine of an
    ensemble (:func:`run_batch`) instead of the case's own run; ``shared`` (s) is its share
    of the ensemble's time, added to ``wall_time``; ``members`` the ensemble's size
    (``ensemble_size`` of the summary)."""
    from flexitube.cli.simulation import enable_compilation_cache

    start = time.perf_counter()
    directory = Path(task["directory"])
    directory.mkdir(parents=True, exist_ok=True)
    summary = {"index": task["index"], "values": task["values"],
               "overrides": list(task["overrides"]), "what": task["what"],
               "digest": task["digest"]}
    if task["what"] == "run":
        summary["ensemble_size"] = members
    try:
        enable_compilation_cache()
        case = _task_case(task)
        if task["what"] == "run":
            summary |= _run(case, directory, engine)
        elif task["what"] == "modes":
            summary |= _modes(case, directory)
        else:
            summary |= _critical(case, directory, task["param"])
    except ParameterError as exc:
        summary |= {"status": "failed", "reason": one_line(str(exc), 300)}
    except Exception as exc:  # noqa: BLE001  (a failing case never stops the sweep)
        summary |= {"status": "failed", "reason": one_line(f"{type(exc).__name__}: {exc}", 300)}
    if summary["status"] == "failed" and not summary.get("kind"):
        summary["kind"] = "failed"
    summary["wall_time"] = time.perf_counter() - start + shared
    _atomic_json(directory / sweepdata.SUMMARY_FILE, summary)
    return summary


def run_batch(tasks: list[dict]) -> list[dict]:
    """Run the ``--what run`` cases of ``tasks`` (one ensemble key,
    :func:`flexitube.case.build.ensemble_key`) as one vmapped ensemble
    (:func:`flexitube.case.build.ensemble_engines`) and write each case's directory as
    :func:`run_one` would; returns their summaries. If the ensemble cannot be run (the
    members' structures differ after all, an initial state or the ensemble itself fails),
    every case runs on its own (:func:`run_one`), so that a case's failure is reported as
    its own."""
    if len(tasks) == 1:
        return [run_one(tasks[0])]
    try:
        from flexitube.case.build import ensemble_engines
        from flexitube.cli.simulation import enable_compilation_cache

        enable_compilation_cache()
        engines, seconds = ensemble_engines([_task_case(t) for t in tasks])
    except Exception:  # noqa: BLE001  (each case then runs, and fails, on its own)
        return [run_one(t) for t in tasks]
    n = len(tasks)
    return [run_one(t, engine=e, shared=seconds / n, members=n)
            for t, e in zip(tasks, engines, strict=True)]


#: most members of one ensemble (benchmarks/README.md: on the 2-core machine 16 members
#: cost 9.2 runs, 64 members more than 64 runs)
MAX_BATCH = 16

#: most bytes of saved frames (estimated as for the disk space check,
#: :func:`flexitube.case.runner.results_size`) that one ensemble holds in memory: fewer
#: members per batch where its cases save more
ENSEMBLE_MEMORY = 2e9


def batches(sweep: Sweep, todo: list[int], workers: int, batch: int | None) -> list[list[int]]:
    """The unfinished cases ``todo`` of a ``--what run`` sweep split into the lists of cases
    that run as one task: cases of one ensemble key
    (:func:`flexitube.case.build.ensemble_key`) in ensembles of ``batch`` members (default:
    the cases to run over the ``workers``, at most :data:`MAX_BATCH`; a group split into
    batches of even sizes), the others alone;
    ``batch`` 1, or another analysis than run: every case alone. Fewer members where
    their saved frames would exceed :data:`ENSEMBLE_MEMORY`."""
    if sweep.what != "run" or batch == 1 or len(todo) < 2:
        return [[i] for i in todo]
    from flexitube.case.build import ensemble_key
    from flexitube.case.runner import results_size

    groups: dict = {}
    alone = []
    room = {}
    for i in todo:
        try:
            case = sweep.base.with_overrides(sweep.overrides[i])
            key = ensemble_key(case)
        except Exception:  # noqa: BLE001  (the case's own run reports it)
            key = None
        if key is None:
            alone.append([i])
        else:
            groups.setdefault(key, []).append(i)
            # the ensemble holds its members' frames until it ends
            room.setdefault(key, int(ENSEMBLE_MEMORY // max(results_size(case)[1], 1)))
    out = []
    for key, members in groups.items():
        size = batch or min(MAX_BATCH, math.ceil(len(todo) / max(workers, 1)))
        size = max(1, min(size, room[key]))
        n = math.ceil(len(members) / size)  # as even as the size allows
        out += [members[k * len(members) // n:(k + 1) * len(members) // n] for k in range(n)]
    return out + alone


# ---------------------------------------------------------------------------------------------
# the sweep directory


def _read_json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


LOCK_FILE = "sweep.lock"


class _Lock:
    """``DIR/sweep.lock`` held while a sweep runs in ``DIR``: a second sweep there is refused
    (one line, ``--out``) while the process that holds it is alive on this host; a lock left
    by a process that ended (killed) is taken over."""

    def __init__(self, directory: Path, out):
        self.path, self.out = directory / LOCK_FILE, out

    def _holder_alive(self) -> bool:
        import socket

        held = _read_json(self.path)
        if held is None:
            return False
        if held.get("host") != socket.gethostname():
            return True  # another machine's process: it cannot be checked, assume alive
        try:
            os.kill(int(held["pid"]), 0)
        except ProcessLookupError:
            return False
        except (PermissionError, OverflowError, ValueError, KeyError, TypeError):
            return True
        return int(held["pid"]) != os.getpid()

    def __enter__(self):
        import socket

        if self.path.exists() and self._holder_alive():
            held = _read_json(self.path) or {}
            raise ParameterError("--out", "another sweep is running in this directory "
                                 f"(process {held.get('pid')} on {held.get('host')}); wait for "
                                 f"it, or remove {LOCK_FILE} if it is gone", str(self.out))
        _atomic_json(self.path, {"pid": os.getpid(), "host": socket.gethostname()})
        return self

    def __exit__(self, *exc):
        try:
            self.path.unlink()
        except OSError:
            pass
        return False


def open_directory(sweep: Sweep, out, *, restart: bool = False) -> tuple[Path, dict]:
    """The sweep directory ``out`` made ready: created if needed; its definition written;
    with ``restart`` an earlier sweep's files (sweep.json, sweep.nc, cases/) removed; a
    directory of another definition refused (one line naming ``--restart``). Returns
    (directory, {index: summary} of the cases already finished)."""
    from flexitube.io.paths import writable_directory

    directory = writable_directory(out, "--out").resolve()
    definition_file = directory / sweepdata.DEFINITION_FILE
    old = _read_json(definition_file) if definition_file.exists() else None
    cases = directory / sweepdata.CASES_DIR
    if definition_file.exists() and not restart and (old is None
                                                     or old.get("digest") != sweep.digest):
        raise ParameterError(
            "--out", "holds a sweep of another definition (base case, --set, --vary, --what, "
            "--param, --samples or --seed differ): pass --restart to delete it and start over, or "
            "choose another --out", str(out))
    if restart:
        for path in (definition_file, directory / sweepdata.SWEEP_FILE):
            if path.exists():
                path.unlink()
        if (directory / sweepdata.SWEEP_ZARR).is_dir():
            shutil.rmtree(directory / sweepdata.SWEEP_ZARR)
        if cases.is_dir():
            shutil.rmtree(cases)
    _atomic_json(definition_file, {"digest": sweep.digest, "definition": sweep.definition,
                                   "cases": sweep.size})
    finished = {}
    for i in range(sweep.size):
        s = _read_json(cases / str(i) / sweepdata.SUMMARY_FILE)
        if s is not None and s.get("digest") == sweep.digest and not s.get("rerun"):
            finished[i] = s
    return directory, finished


def attributes(sweep: Sweep) -> dict:
    """Global attributes of ``sweep.nc``."""
    from flexitube import __version__

    attrs = {
        "title": f"{sweep.base.title or sweep.base.name}: sweep ({sweep.what})",
        "source": f"flexitube {__version__}",
        "flexitube_version": __version__,
        "sweep_what": sweep.what,
        "sweep_vary": "\n".join(sweep.definition["vary"]),
        "sweep_keys": "\n".join(v.key for v in sweep.varies),
        "sweep_digest": sweep.digest,
        "sweep_store": sweep.store,
        "sweep_samples": -1 if sweep.definition["samples"] is None else sweep.definition["samples"],
        "sweep_seed": -1 if sweep.definition["seed"] is None else sweep.definition["seed"],
        "case_name": sweep.base.name,
        "case_file": sweep.definition["case_file"],
        "case_toml": sweep.base.text,
    }
    if sweep.what == "critical":
        attrs["critical_param"] = sweep.param
        attrs["critical_units"] = sweepdata.key_unit(sweep.base, sweep.param)
    return attrs


# ---------------------------------------------------------------------------------------------
# the cluster


def default_workers() -> int:
    """One worker per CPU this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


class _Cluster:
    """A Dask client on a new LocalCluster (``workers`` single-threaded processes) or on
    the scheduler at ``address``; closed on exit."""

    def __init__(self, address: str | None, workers: int | None):
        self.address, self.workers = address, workers
        self.cluster = self.client = None

    def __enter__(self):
        import logging

        from distributed import Client, LocalCluster

        if self.address is None:
            self.cluster = LocalCluster(n_workers=self.workers or default_workers(),
                                        threads_per_worker=1, processes=True,
                                        # ":0": any free port (None still binds 8787,
                                        # and warns when another cluster holds it)
                                        dashboard_address=":0", silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(self.address, timeout=5)
            except (OSError, TimeoutError, ValueError) as exc:
                raise ParameterError("--scheduler", "cannot connect to a Dask scheduler "
                                     f"there ({one_line(str(exc), 160)})",
                                     self.address) from None
        return self.client

    def __exit__(self, *exc):
        for thing in (self.client, self.cluster):
            if thing is not None:
                try:
                    thing.close()
                except Exception:  # noqa: BLE001  (closing never hides the real error)
                    pass
        return False


@dataclasses.dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` did: the sweep ``directory``, the ``dataset`` path
    (sweep.nc), how many cases ``ran`` now, were ``skipped`` (finished earlier), ``failed``
    (in all) and the ``wall_time`` (s)."""

    directory: Path
    dataset: Path
    ran: int
    skipped: int
    failed: int
    wall_time: float


def run_sweep(sweep: Sweep, out, *, scheduler: str | None = None, workers: int | None = None,
              restart: bool = False, progress=None, batch: int | None = None) -> SweepResult:
    """Run the unfinished cases of ``sweep`` into the directory ``out`` (see the module's
    docstring) on a LocalCluster of ``workers`` processes (default: one per CPU) or on the
    Dask scheduler at ``scheduler`` (``tcp://HOST:PORT``; its workers must see ``out`` at
    the same path). ``progress`` (optional) has ``start(total, done)``, ``advance(summary)``
    and ``close()`` (:class:`flexitube.sweep.progress.SweepProgress`). ``sweep.nc`` is
    written before the first case, after cases finish (at most every
    :data:`WRITE_INTERVAL` s) and at the end, also when interrupted. ``batch``
    (``--what run``): members per ensemble of the cases that share a structure
    (:func:`batches`; default: about even work per worker, at most :data:`MAX_BATCH`; 1:
    every case alone)."""
    if batch is not None and batch < 1:
        raise ParameterError("--batch", "must be >= 1", batch)
    if batch is not None and sweep.what != "run":
        raise ParameterError("--batch", "applies only with --what run", batch)
    if scheduler is not None and workers is not None:
        raise ParameterError("--workers", "applies only to the local cluster (without "
                             "--scheduler)", workers)
    if workers is not None and workers < 1:
        raise ParameterError("--workers", "must be >= 1", workers)
    from flexitube.io.paths import writable_directory

    start = time.perf_counter()
    with _Lock(writable_directory(out, "--out").resolve(), out):
        return _run_sweep(sweep, out, start, scheduler=scheduler, workers=workers,
                          restart=restart, progress=progress, batch=batch)


def _run_sweep(sweep, out, start, *, scheduler, workers, restart, progress,
               batch) -> SweepResult:
    directory, finished = open_directory(sweep, out, restart=restart)
    base = sweep.base
    units = {v.key: sweepdata.key_unit(base, v.key) for v in sweep.varies}
    ds = sweepdata.new_dataset(sweep.design, sweep.what, units=units,
                               attrs=attributes(sweep))
    for i, s in finished.items():
        sweepdata.record(ds, i, s)
    path = sweepdata.write(ds, directory)
    todo = [i for i in range(sweep.size) if i not in finished]
    if progress is not None:
        progress.start(len(todo), len(finished))
    ran = 0
    if todo:
        tasks = {i: {"index": i, "text": base.text,
                  "path": None if base.path is None else str(Path(base.path).resolve()),
                  "allow_code_outside": base._allow_code_outside,
                  "overrides": [*base.overrides, *sweep.overrides[i]],
                  "values": sweep.design.values(i),
                  "what": sweep.what, "param": sweep.param,
                  "directory": str(directory / sweepdata.CASES_DIR / str(i)),
                  "digest": sweep.digest} for i in todo}
        last_write = time.perf_counter()
        dirty = False
        try:
            with _Cluster(scheduler, workers) as client:
                import secrets

                from distributed import as_completed

                run_id = secrets.token_hex(4)  # two sweeps on one scheduler never share keys
                n_workers = (workers or default_workers()) if scheduler is None else \
                    len(client.scheduler_info().get("workers", {})) or 1
                groups = batches(sweep, todo, n_workers, batch)
                prefix = f"flexitube-case-{sweep.digest[:8]}-{run_id}"
                futures = [client.submit(run_one, tasks[g[0]], key=f"{prefix}-{g[0]}",
                                         pure=False, retries=0) if len(g) == 1 else
                           client.submit(run_batch, [tasks[i] for i in g],
                                         key=f"{prefix}-batch-{g[0]}", pure=False, retries=0)
                           for g in groups]
                indices_of = {f.key: g for f, g in zip(futures, groups, strict=True)}
                for future in as_completed(futures):
                    group = indices_of[future.key]
                    try:
                        summaries = future.result()
                        if len(group) == 1:
                            summaries = [summaries]
                    except Exception as exc:  # noqa: BLE001  (a lost worker: its cases fail)
                        summaries = []
                        for i in group:
                            summary = {"index": i, "status": "failed", "kind": "failed",
                                       "reason": one_line(f"{type(exc).__name__}: {exc}", 300),
                                       "rerun": True, "digest": sweep.digest}
                            case_dir = directory / sweepdata.CASES_DIR / str(i)
                            case_dir.mkdir(parents=True, exist_ok=True)
                            _atomic_json(case_dir / sweepdata.SUMMARY_FILE, summary)
                            summaries.append(summary)
                    future.release()
                    for i, summary in zip(group, summaries, strict=True):
                        sweepdata.record(ds, i, summary)
                        ran += 1
                        dirty = True
                        if progress is not None:
                            progress.advance(summary)
                    if time.perf_counter() - last_write >= WRITE_INTERVAL:
                        sweepdata.write(ds, directory)
                        last_write, dirty = time.perf_counter(), False
        finally:
            if dirty:
                sweepdata.write(ds, directory)
            if progress is not None:
                progress.close()
    elif progress is not None:
        progress.close()
    failed = int((ds["status"].values == "failed").sum())
    return SweepResult(directory, path, ran, len(finished), failed,
                       time.perf_counter() - start)
