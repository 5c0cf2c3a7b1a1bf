"""Size of XLA's CPU thread pool, chosen before JAX creates its CPU client.

Why: flexitube's compiled loops are chains of many small kernels (≈ 90 per explicit step at
N = 100, each a few µs of work). XLA's CPU runtime dispatches them onto its intra-op thread
pool, one thread per schedulable CPU, and on small problems the hand-offs between threads
cost more than the parallelism gains. On the project's 2-core machine a one-thread pool makes
the explicit step 1.4–1.9× faster, the implicit steel benchmark ≈ 1.4× faster and compiles
no slower (benchmarks/README.md, "Round of 2026-12-13 (2)").

How: XLA sizes the pool from the process's CPU affinity when the client is created, and has
no option for it. So JAX's registered CPU backend factory is wrapped: whenever JAX creates
the client (its first array; flexitube's module constants make one at import), the CPU set
is narrowed for that moment and then restored on every thread of the process (threads
created meanwhile, e.g. XLA's compiler workers, get the original set back, so compilation
stays parallel). flexitube itself initialises nothing earlier than JAX would.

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


def _narrowed(n: int, create):
    """``create()`` run with this thread's CPU set narrowed to its first ``n`` CPUs (threads
    it starts inherit that set), then every thread's CPU set restored."""
    cpus = sorted(os.sched_getaffinity(0))
    before = {}
    for tid in _tasks():
        try:
            before[tid] = os.sched_getaffinity(tid)
        except OSError:
            pass
    os.sched_setaffinity(0, cpus[:n])
    try:
        return create()
    finally:
        for tid in _tasks():
            try:
                os.sched_setaffinity(tid, before.get(tid, cpus))
            except OSError:  # a thread that ended meanwhile
                pass


def init_cpu_backend(jax) -> bool:
    """Make JAX create its CPU client with an XLA pool of :func:`requested_threads` threads
    (wraps the registered CPU backend factory; nothing is created here). Returns True if it
    will, False if JAX's default applies (not Linux, ``all``, the CPU backend already
    created, or at least as many threads as CPUs requested)."""
    n = requested_threads()
    if n is None or not hasattr(os, "sched_setaffinity"):
        return False
    if n >= len(os.sched_getaffinity(0)):
        return False
    from jax._src import xla_bridge

    reg = xla_bridge._backend_factories.get("cpu")
    if reg is None or xla_bridge.backends_are_initialized():
        return False
    create = reg.factory
    reg.factory = lambda: _narrowed(n, create)
    return True
