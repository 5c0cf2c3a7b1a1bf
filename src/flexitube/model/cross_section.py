"""Cross-section laws A(Ω, Γ): the area available to the fluid as the tube deforms.

The seed theory (Gay-Balmaz & Putkaradze 2014, §2; model.md §3) lets the flow area depend on
the strains, A = A(Ω, Γ), so that the incompressibility constraint Q = A(Ω, Γ)|Γ| couples the
flow to the shape. Every law here is a pure ``jax.numpy`` function of the strains, so forces,
pressures and linearisations follow by automatic differentiation.

Arguments of every law (body frame, tangent axis E1):

* ``dOmega`` -- curvature/twist *change* from the natural state, Ω − Ω₀, shape (..., 3), 1/m;
  components (twist, bending about E2, bending about E3).
* ``Gamma`` -- stretch/shear strain Γ = Λᵀ r_s, shape (..., 3), dimensionless; Γ = E1 undeformed.

Returned: area in m².  All laws give A = A0 in the undeformed state.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from functools import partial

import jax

from flexitube._jax import jnp


def stretch(Gamma):
    """Stretch |Γ| (dimensionless); |Γ| − 1 is the axial strain of the centre line."""
    return jnp.sqrt(jnp.sum(Gamma * Gamma, axis=-1))


def bending_curvature_sq(dOmega):
    """Squared bending curvature κ² = ΔΩ₂² + ΔΩ₃² (1/m²); twist ΔΩ₁ is excluded."""
    return dOmega[..., 1] ** 2 + dOmega[..., 2] ** 2


@partial(jax.tree_util.register_dataclass, data_fields=["A0"], meta_fields=[])
@dataclasses.dataclass(frozen=True)
class ConstantArea:
    """A = A0: rigid cross-section (classical pipe theory).

    Parameters: ``A0`` flow area, m².
    """

    A0: float

    def __call__(self, dOmega, Gamma):
        return self.A0 * jnp.ones(jnp.shape(Gamma)[:-1])

    @property
    def a_stretch(self) -> float:
        return 0.0

    @property
    def a_curvature(self) -> float:
        return 0.0


@partial(
    jax.tree_util.register_dataclass,
    data_fields=["A0", "a_stretch", "a_curvature"],
    meta_fields=[],
)
@dataclasses.dataclass(frozen=True)
class StrainArea:
    """Polynomial law A = A0 [1 + a_Γ (|Γ| − 1) + a_κ κ²]  (model.md §3).

    Parameters:
    * ``A0`` -- flow area of the undeformed tube, m².
    * ``a_stretch`` -- a_Γ, dimensionless; Poisson thinning of a thin wall gives a_Γ ≈ −2ν
      (≈ −1 for rubber).
    * ``a_curvature`` -- a_κ, m²; ovalisation under bending (Brazier) gives a_κ < 0.

    The polynomial can become non-positive at large strain; use :class:`ExponentialArea`
    when strains are large.
    """

    A0: float
    a_stretch: float = 0.0
    a_curvature: float = 0.0

    def __call__(self, dOmega, Gamma):
        return self.A0 * (
            1.0
            + self.a_stretch * (stretch(Gamma) - 1.0)
            + self.a_curvature * bending_curvature_sq(dOmega)
        )


@partial(
    jax.tree_util.register_dataclass,
    data_fields=["A0", "a_stretch", "a_curvature"],
    meta_fields=[],
)
@dataclasses.dataclass(frozen=True)
class ExponentialArea:
    """A = A0 exp[a_Γ (|Γ| − 1) + a_κ κ²]: same first-order coefficients as
    :class:`StrainArea` but positive at any strain (a tube that collapses smoothly).

    Parameters as in :class:`StrainArea` (A0 in m², a_Γ dimensionless, a_κ in m²).
    """

    A0: float
    a_stretch: float = 0.0
    a_curvature: float = 0.0

    def __call__(self, dOmega, Gamma):
        return self.A0 * jnp.exp(
            self.a_stretch * (stretch(Gamma) - 1.0)
            + self.a_curvature * bending_curvature_sq(dOmega)
        )


@partial(jax.tree_util.register_dataclass, data_fields=["A0"], meta_fields=["function"])
@dataclasses.dataclass(frozen=True)
class CustomArea:
    """A user law ``function(dOmega, Gamma, A0) -> area`` written with jax.numpy.

    Parameters: ``A0`` undeformed area (m²) and ``function``, static for ``jax.jit`` and
    compared by its code and constants (:class:`flexitube._static.StaticFunction`: the same
    law loaded twice reuses the compiled code). The function must return A0 in the
    undeformed state (dOmega = 0, Gamma = E1); :func:`check_area_law` verifies this.
    """

    A0: float
    function: Callable

    def __post_init__(self):
        from flexitube._static import StaticFunction

        if not isinstance(self.function, StaticFunction):
            object.__setattr__(self, "function", StaticFunction(self.function))

    def __call__(self, dOmega, Gamma):
        return self.function(dOmega, Gamma, self.A0)


AreaLaw = ConstantArea | StrainArea | ExponentialArea | CustomArea


def check_area_law(law, rtol: float = 1e-12) -> None:
    """Raise ``ValueError`` unless ``law`` returns A0 (> 0) in the undeformed state."""
    a = float(law(jnp.zeros(3), jnp.array([1.0, 0.0, 0.0])))
    if not a > 0:
        raise ValueError(f"area_law: undeformed area must be > 0 m^2, got {a}")
    if abs(a - float(law.A0)) > rtol * abs(float(law.A0)):
        raise ValueError(f"area_law: undeformed area {a} differs from A0 = {law.A0}")


def area_coefficients(law) -> tuple[float, float, float]:
    """First-order coefficients (A0, a_Γ, a_κ) of any law, by automatic differentiation.

    a_Γ = (1/A0) ∂A/∂|Γ| and a_κ = (1/A0) ∂A/∂(κ²) at the undeformed state; these are what
    the linear theory of a straight tube sees (model.md §3, §4).
    """
    z = jnp.zeros(3)
    e1 = jnp.array([1.0, 0.0, 0.0])
    A0 = float(law(z, e1))
    a_g = float(jax.grad(lambda g: law(z, jnp.array([g, 0.0, 0.0])))(1.0)) / A0
    # ∂A/∂κ² = ½ ∂²A/∂κ² at κ = 0 for a law even in κ.
    a_k = 0.5 * float(jax.grad(jax.grad(lambda k: law(jnp.array([0.0, 0.0, k]), e1)))(0.0)) / A0
    return A0, a_g, a_k
