"""Rotation utilities on SO(3), written with jax.numpy so they can be differentiated.

Conventions: ``hat(a) @ b == cross(a, b)``; rotation matrices map body to spatial
components (columns are the body axes expressed in the spatial frame).
"""

from __future__ import annotations

from flexitube._jax import jnp


def hat(a):
    """Skew matrix of a 3-vector: ``hat(a) @ b = a x b``."""
    a1, a2, a3 = a[..., 0], a[..., 1], a[..., 2]
    z = jnp.zeros_like(a1)
    return jnp.stack(
        [
            jnp.stack([z, -a3, a2], axis=-1),
            jnp.stack([a3, z, -a1], axis=-1),
            jnp.stack([-a2, a1, z], axis=-1),
        ],
        axis=-2,
    )


def vee(A):
    """Inverse of :func:`hat` (takes the skew part of ``A``)."""
    return 0.5 * jnp.stack(
        [A[..., 2, 1] - A[..., 1, 2], A[..., 0, 2] - A[..., 2, 0], A[..., 1, 0] - A[..., 0, 1]],
        axis=-1,
    )


def _sinc_terms(theta2):
    """Return sin(t)/t and (1-cos t)/t^2 as smooth functions of t^2 (safe at t = 0)."""
    small = theta2 < 1e-8
    t2 = jnp.where(small, 1.0, theta2)
    t = jnp.sqrt(t2)
    a = jnp.where(small, 1.0 - theta2 / 6.0 + theta2**2 / 120.0, jnp.sin(t) / t)
    b = jnp.where(small, 0.5 - theta2 / 24.0 + theta2**2 / 720.0, (1.0 - jnp.cos(t)) / t2)
    return a, b


def expm_so3(phi):
    """Rodrigues formula ``exp(hat(phi))``; exact, and smooth (all derivatives) at phi = 0."""
    theta2 = jnp.sum(phi * phi, axis=-1)
    a, b = _sinc_terms(theta2)
    K = hat(phi)
    eye = jnp.broadcast_to(jnp.eye(3), K.shape)
    return eye + a[..., None, None] * K + b[..., None, None] * (K @ K)
