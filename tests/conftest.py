"""Test configuration: float64 everywhere, strict dtype promotion in JAX."""

import flexitube  # noqa: F401  (enables x64)
import jax

jax.config.update("jax_numpy_rank_promotion", "allow")
