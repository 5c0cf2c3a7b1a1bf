"""JAX configuration shared by every numerical module.

flexitube's accuracy targets (critical speeds to 1e-6, energy drift at round-off) need
double precision, so float64 is switched on before any array is created.
"""

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402  (must come after enabling x64)

__all__ = ["jax", "jnp"]
