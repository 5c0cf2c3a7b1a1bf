"""Test configuration: float64 everywhere, strict dtype promotion in JAX."""

import gc

import jax
import pytest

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
