"""Rotation utilities on SO(3), written with jax.numpy so they can be differentiated.

Conventions: ``hat(a) @ b == cross(a, b)``; rotation matrices map body to spatial
components (columns are the body axes expressed in the spatial frame).
"""

from __future__ import annotations

import math

import jax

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


# --------------------------------------------------------------------------------------------
# Unit quaternions q = (w, x, y, z), body -> spatial (the rotation of a vector v is q v q*).
# All functions are smooth (every derivative finite) at the identity so that JAX autodiff of a
# discrete Lagrangian through them is exact; see docs/theory/discretisation.md §1.
# --------------------------------------------------------------------------------------------


def _hamilton_tensor():
    import numpy as np

    C = np.zeros((4, 4, 4))
    # basis products e_i e_j = sign e_k for (1, i, j, k)
    table = {(0, 0): (1, 0), (0, 1): (1, 1), (0, 2): (1, 2), (0, 3): (1, 3),
             (1, 0): (1, 1), (1, 1): (-1, 0), (1, 2): (1, 3), (1, 3): (-1, 2),
             (2, 0): (1, 2), (2, 1): (-1, 3), (2, 2): (-1, 0), (2, 3): (1, 1),
             (3, 0): (1, 3), (3, 1): (1, 2), (3, 2): (-1, 1), (3, 3): (-1, 0)}
    for (i, j), (sg, k) in table.items():
        C[i, j, k] = sg
    return C


_HAMILTON = _hamilton_tensor()


def _xp(*arrays):
    """NumPy for NumPy inputs (no JAX dispatch: the analyses' Newton updates run in NumPy),
    jax.numpy otherwise."""
    import numpy as np

    return np if all(isinstance(a, np.ndarray) for a in arrays) else jnp


def quat_mul(p, q):
    """Hamilton product p ⊗ q (rotation q followed by p in the body-to-spatial sense).

    Written as one contraction with the structure constants (few XLA ops → fast compiles).
    NumPy in, NumPy out.
    """
    return _xp(p, q).einsum("...i,...j,ijk->...k", p, q, _HAMILTON)


def quat_conj(q):
    """Conjugate (= inverse for a unit quaternion)."""
    return q * jnp.array([1.0, -1.0, -1.0, -1.0])


# Taylor series of cos(θ/2) and sin(θ/2)/θ in x = −θ²/4, terms k ≤ 8. For θ² ≤ 1 rad² the
# first omitted term is (1/4)⁹/18! < 1e-21: the series is exact to round-off there.
_HALF_ANGLE_SERIES_MAX = 1.0  # rad², largest θ² of the series branch
_HALF_ANGLE_TERMS = 8


def _half_angle_series(t2):
    x = -0.25 * t2
    k = _HALF_ANGLE_TERMS
    c = jnp.full_like(t2, 1.0 / math.factorial(2 * k))
    s = jnp.full_like(t2, 1.0 / math.factorial(2 * k + 1))
    for k in range(_HALF_ANGLE_TERMS - 1, -1, -1):
        c = c * x + 1.0 / math.factorial(2 * k)
        s = s * x + 1.0 / math.factorial(2 * k + 1)
    return c, 0.5 * s


def _half_angle_libm(t2):
    small = t2 < 1e-8
    t = jnp.sqrt(jnp.where(small, 1.0, t2))
    s = jnp.where(small, 0.5 - t2 / 48.0 + t2**2 / 3840.0, jnp.sin(0.5 * t) / t)
    c = jnp.where(small, 1.0 - t2 / 8.0 + t2**2 / 384.0, jnp.cos(0.5 * t))
    return c, s


def half_angle_cos_sinc(theta2):
    """(cos(θ/2), sin(θ/2)/θ) as functions of θ² (rad², any shape) — the coefficients of
    the unit quaternion (cos(θ/2), (sin(θ/2)/θ) φ) of a rotation vector φ with |φ| = θ
    (:func:`quat_exp`).

    When every θ ≤ 1 rad (``max θ²`` decides: one branch for the whole array, ``lax.cond``)
    both come from their Taylor series in θ² by Horner's rule, exact to round-off (|error| <
    1e-21 plus ~1 ulp); otherwise from libm ``sin``/``cos``. Why: XLA:CPU evaluates float64
    ``sin``/``cos`` at about 10–25 ns per element, several times the cost of the whole
    series (benchmarks/README.md, round 3); the explicit integrator's drift turns every frame
    by a small angle every step. Each branch is smooth in θ² (also at θ = 0) and the two
    agree to round-off at the switch."""
    theta2 = jnp.asarray(theta2)
    return jax.lax.cond(jnp.max(theta2) <= _HALF_ANGLE_SERIES_MAX, _half_angle_series,
                        _half_angle_libm, theta2)


def quat_exp(phi):
    """Unit quaternion of the rotation vector ``phi`` (rad): exp(hat(phi)) as a quaternion.

    Exact on the group (|q| = 1 to round-off), smooth at phi = 0. NumPy in, NumPy out.
    """
    xp = _xp(phi)
    theta2 = xp.sum(phi * phi, axis=-1)
    small = theta2 < 1e-8
    t2 = xp.where(small, 1.0, theta2)
    t = xp.sqrt(t2)
    # sin(t/2)/t and cos(t/2), series below 1e-4 rad
    s = xp.where(small, 0.5 - theta2 / 48.0 + theta2**2 / 3840.0, xp.sin(0.5 * t) / t)
    c = xp.where(small, 1.0 - theta2 / 8.0 + theta2**2 / 384.0, xp.cos(0.5 * t))
    return xp.concatenate([c[..., None], s[..., None] * phi], axis=-1)


def quat_log(q):
    """Rotation vector (rad) of a unit quaternion, |result| ≤ π (shortest rotation).

    Inverse of :func:`quat_exp`; smooth at the identity. ``q`` and ``−q`` give the same result.
    """
    sign = jnp.where(q[..., 0] < 0.0, -1.0, 1.0)
    w = sign * q[..., 0]
    v = sign[..., None] * q[..., 1:]
    n2 = jnp.sum(v * v, axis=-1)
    small = n2 < 1e-8
    n = jnp.sqrt(jnp.where(small, 1.0, n2))
    x2 = n2 / (w * w)
    # 2 atan2(n, w)/n ; series of 2 atan(x)/(x w) with x = n/w for small n
    f = jnp.where(
        small,
        2.0 / w * (1.0 - x2 / 3.0 + x2 * x2 / 5.0),
        2.0 * jnp.arctan2(n, w) / n,
    )
    return f[..., None] * v


def _matrix_tensor():
    import numpy as np

    T = np.zeros((4, 4, 3, 3))
    for i in range(4):
        for j in range(4):
            e_i = np.eye(4)[i]
            e_j = np.eye(4)[j]
            # symmetric bilinear form B(q, q) = R(q): polarise the quadratic formula
            T[i, j] = 0.5 * (_quat_matrix_np(e_i + e_j) - _quat_matrix_np(e_i)
                             - _quat_matrix_np(e_j))
    return T


def _quat_matrix_np(q):
    import numpy as np

    w, x, y, z = q
    return np.array([
        [w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z],
    ])


_MATRIX = _matrix_tensor()


def quat_to_matrix(q):
    """Rotation matrix Λ (columns = body axes in the spatial frame) of a unit quaternion.

    Homogeneous quadratic form (exact for unit q; one contraction)."""
    return jnp.einsum("...i,...j,ijab->...ab", q, q, _MATRIX)


def quat_from_matrix(R):
    """Unit quaternion (w ≥ 0) of a rotation matrix (Shepperd's method, NumPy or JAX input)."""
    import numpy as np

    R = np.asarray(R, dtype=float)
    out = np.empty(R.shape[:-2] + (4,))
    flat_R = R.reshape(-1, 3, 3)
    flat_o = out.reshape(-1, 4)
    for k, M in enumerate(flat_R):
        tr = np.trace(M)
        cand = np.array([tr, M[0, 0], M[1, 1], M[2, 2]])
        i = int(np.argmax(cand))
        if i == 0:
            w = 0.5 * np.sqrt(1 + tr)
            q = [w, (M[2, 1] - M[1, 2]) / (4 * w), (M[0, 2] - M[2, 0]) / (4 * w),
                 (M[1, 0] - M[0, 1]) / (4 * w)]
        elif i == 1:
            x = 0.5 * np.sqrt(1 + 2 * M[0, 0] - tr)
            q = [(M[2, 1] - M[1, 2]) / (4 * x), x, (M[0, 1] + M[1, 0]) / (4 * x),
                 (M[0, 2] + M[2, 0]) / (4 * x)]
        elif i == 2:
            y = 0.5 * np.sqrt(1 + 2 * M[1, 1] - tr)
            q = [(M[0, 2] - M[2, 0]) / (4 * y), (M[0, 1] + M[1, 0]) / (4 * y), y,
                 (M[1, 2] + M[2, 1]) / (4 * y)]
        else:
            z = 0.5 * np.sqrt(1 + 2 * M[2, 2] - tr)
            q = [(M[1, 0] - M[0, 1]) / (4 * z), (M[0, 2] + M[2, 0]) / (4 * z),
                 (M[1, 2] + M[2, 1]) / (4 * z), z]
        q = np.asarray(q)
        flat_o[k] = q if q[0] >= 0 else -q
    return out


def quat_rotate(q, v):
    """Spatial components Λ v of the body vector ``v`` (rotation by the unit quaternion q)."""
    return jnp.einsum("...i,...j,ijab,...b->...a", q, q, _MATRIX, v)


def quat_rotate_inv(q, v):
    """Body components Λᵀ v of the spatial vector ``v``."""
    return jnp.einsum("...i,...j,ijab,...a->...b", q, q, _MATRIX, v)


def log_so3(R):
    """Rotation vector of a rotation matrix (via the quaternion; |result| ≤ π)."""
    return quat_log(_quat_from_matrix_jax(R))


def _quat_from_matrix_jax(R):
    # Branch-free variant valid away from 180° rotations (used for small relative rotations).
    w = 0.5 * jnp.sqrt(jnp.maximum(1.0 + R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2], 1e-300))
    return jnp.stack(
        [w, (R[..., 2, 1] - R[..., 1, 2]) / (4 * w), (R[..., 0, 2] - R[..., 2, 0]) / (4 * w),
         (R[..., 1, 0] - R[..., 0, 1]) / (4 * w)],
        axis=-1,
    )


def dexp_so3(phi):
    """Right-trivialised tangent of exp on SO(3): d/dt exp(φ) = exp(φ) hat(dexp(−φ)... ).

    Returns T(φ) with exp(−hat φ) d exp(hat φ) = hat(T(φ) dφ) (body angular velocity of a
    curve Λ = exp(hat φ(t))):  T(φ) = I − (1−cos θ)/θ² hat φ + (θ − sin θ)/θ³ hat φ².
    """
    theta2 = jnp.sum(phi * phi, axis=-1)
    small = theta2 < 1e-8
    t2 = jnp.where(small, 1.0, theta2)
    t = jnp.sqrt(t2)
    b = jnp.where(small, 0.5 - theta2 / 24.0, (1.0 - jnp.cos(t)) / t2)
    c = jnp.where(small, 1.0 / 6.0 - theta2 / 120.0, (t - jnp.sin(t)) / (t2 * t))
    K = hat(phi)
    eye = jnp.broadcast_to(jnp.eye(3), K.shape)
    return eye - b[..., None, None] * K + c[..., None, None] * (K @ K)
