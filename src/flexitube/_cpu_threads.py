"""Size of XLA's CPU thread pool, chosen before JAX creates its CPU client.

Why: flexitube's compiled loops are chains of many small kernels (≈ 90 per explicit step at
N = 100, each a few µs of work). XLA's CPU runtime dispatches them onto its intra-op thread
pool, one thread per schedulable CPU, and on small problems the hand-offs between threads
cost more than the parallelism gains. On the project's 2-core machine a one-thread pool makes
the explicit step 1.4–1.9× faster, the implicit steel benchmark ≈ 1.4× faster and compiles
no slower (benchmarks/README.md, "Round of 2026-12-13 (2)").

How: XLA sizes the pool from the process's CPU affinity when the client is created, and has
no option for it. So the CPU set is narrowed for the moment the client is created and then
restored on every thread of the process (threads created meanwhile, e.g. XLA's compiler
workers, get the original set back, so compilation stays parallel).

``FLEXITUBE_CPU_THREADS`` (environment): the pool size, a positive integer, default 1;
``all`` keeps JAX's default (one per CPU). Only effective if flexitube is imported before
anything initialises a JAX backend, and only on Linux (elsewhere JAX's default is kept).
"""

from __future__ import annotations

import os

ENV = "FLEXITUBE_CPU_THREADS"


def requested_threads() -> int | None:
    """Pool size from ``FLEXITUBE_CPU_THREADS`` (None: JAX's default). Raises
    :class:`~flexitube.errors.ParameterError` (one line naming the variable) otherwise."""
    from flexitube.errors import ParameterError

    raw = os.environ.get(ENV, "1").strip()
    if raw.lower() == "all":
        return None
    try:
        n = int(raw)
    except ValueError:
        n = 0
    if n < 1:
        raise ParameterError(ENV, "must be a positive integer or 'all'", raw)
    return n


def invoked_as_cli() -> bool:
    """Whether this process is the ``flexitube`` console script (errors → exit code 2)."""
    import sys

    return os.path.basename(sys.argv[0] if sys.argv else "") in ("flexitube", "flexitube.exe")


def _tasks() -> list[int]:
    try:
        return [int(t) for t in os.listdir("/proc/self/task")]
    except OSError:
        return []


def init_cpu_backend(jax) -> bool:
    """Create JAX's backends with an XLA CPU pool of :func:`requested_threads` threads.
    Returns True if the pool was sized here, False if JAX's default applies (not Linux,
    ``all``, a backend already initialised, or as many threads as CPUs requested)."""
    n = requested_threads()
    if n is None or not hasattr(os, "sched_setaffinity"):
        return False
    from jax._src import xla_bridge

    if xla_bridge.backends_are_initialized():
        return False
    cpus = sorted(os.sched_getaffinity(0))
    if n >= len(cpus):
        return False
    before = {}
    for tid in _tasks():
        try:
            before[tid] = os.sched_getaffinity(tid)
        except OSError:
            pass
    os.sched_setaffinity(0, cpus[:n])
    try:
        jax.devices()
    finally:
        for tid in _tasks():
            try:
                os.sched_setaffinity(tid, before.get(tid, cpus))
            except OSError:  # a thread that ended meanwhile
                pass
    return True
