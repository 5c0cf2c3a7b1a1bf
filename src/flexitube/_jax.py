"""JAX configuration shared by every numerical module.

flexitube's accuracy targets (critical speeds to 1e-6, energy drift at round-off) need
double precision, so float64 is switched on before any array is created. JAX's CPU backend
is then created (when JAX first needs it) with a one-thread XLA pool
(:mod:`flexitube._cpu_threads`: faster for flexitube's many small kernels;
``FLEXITUBE_CPU_THREADS`` changes it).
"""

import jax

from flexitube import _cpu_threads

jax.config.update("jax_enable_x64", True)
try:
    CPU_POOL_SIZED = _cpu_threads.init_cpu_backend(jax)
except ValueError as exc:  # a bad FLEXITUBE_CPU_THREADS: the CLI's one-line error, exit 2
    if not _cpu_threads.invoked_as_cli():
        raise
    import sys

    print(f"flexitube: error: {exc}", file=sys.stderr)
    raise SystemExit(2) from None

import jax.numpy as jnp  # noqa: E402  (must come after enabling x64)

#: XLA options of programs that run once or a few times per command (the initial state's
#: fluxes, momenta and velocity projection): their compile time is what the user waits for,
#: and XLA's LLVM optimisations take 40 % of it (benchmarks/README.md). The time loop keeps
#: the default optimisation; inside a traced program these options do not apply.
ONCE = {"xla_backend_optimization_level": 0}


def jit_once(fun):
    """``jax.jit`` with the :data:`ONCE` compiler options when called on concrete values;
    inside a trace (another ``jit``, ``grad``, ``vmap``: JAX accepts compiler options on
    top-level programs only) a plain ``jax.jit``."""
    import functools

    once, plain = jax.jit(fun, compiler_options=ONCE), jax.jit(fun)

    @functools.wraps(fun)
    def call(*args, **kwargs):
        traced = any(isinstance(x, jax.core.Tracer) for x in jax.tree.leaves((args, kwargs)))
        return (plain if traced else once)(*args, **kwargs)

    return call


__all__ = ["jax", "jit_once", "jnp"]
