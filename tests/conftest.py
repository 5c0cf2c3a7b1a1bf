"""Test configuration: float64 everywhere, strict dtype promotion in JAX, fast compiles."""

import gc
import os

# Most of the suite's time is XLA compiling each tube structure's functions (a few per test
# module), little is running them: LLVM's optimisation level 0 compiles ~35 % faster, and
# its code computes the same operations (no fast-math at any level; results agree to
# rounding). Set before JAX starts its backend; subprocesses of the CLI tests inherit it.
# Users' runs keep XLA's default level.
if "--xla_backend_optimization_level" not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "")
                               + " --xla_backend_optimization_level=0").strip()

import jax  # noqa: E402
import pytest  # noqa: E402

import flexitube  # noqa: F401  (enables x64)

jax.config.update("jax_numpy_rank_promotion", "allow")


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_code():
    """Drop JAX's compiled executables after each test module.

    Every XLA:CPU executable keeps its own memory mappings; a long-lived xdist worker that
    compiles a few hundred of them reached the kernel's vm.max_map_count (65 530) and the
    next compile segfaulted inside LLVM (twice in two full runs on 2026-12-16, both late in
    the run). Executables are rarely shared across modules, so clearing costs little."""
    yield
    jax.clear_caches()
    gc.collect()
