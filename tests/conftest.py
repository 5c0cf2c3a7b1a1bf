"""Test configuration: float64 everywhere, strict dtype promotion in JAX."""

import jax

import flexitube  # noqa: F401  (enables x64)

jax.config.update("jax_numpy_rank_promotion", "allow")
