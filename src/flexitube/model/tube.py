"""Section, material and fluid properties of a tube, per unit reference length (SI).

A :class:`Tube` carries everything the energy and the Lagrangian density need
(model.md §1–3). It is a JAX pytree, so it can be passed through ``jit`` and ``vmap``
(e.g. parameter sweeps). Build it with :meth:`Tube.hollow_circular` from radii and moduli, or
directly from the stiffnesses.
"""

from __future__ import annotations

import dataclasses
from functools import partial

import jax

from flexitube._jax import jnp
from flexitube.model.cross_section import AreaLaw, ConstantArea, check_area_law


def _vec3(x, name: str):
    a = jnp.asarray(x, dtype=float)
    if a.shape == ():
        a = jnp.full(3, a)
    if a.shape != (3,):
        raise ValueError(f"{name}: expected a scalar or 3 components, got shape {a.shape}")
    return a


@partial(
    jax.tree_util.register_dataclass,
    data_fields=[
        "bending_stiffness",
        "shear_stiffness",
        "mass_per_length",
        "rotary_inertia",
        "fluid_density",
        "area_law",
        "natural_curvature",
    ],
    meta_fields=[],
)
@dataclasses.dataclass(frozen=True)
class Tube:
    """Properties of a tube per unit reference length (body frame, tangent axis E1).

    Fields (SI):

    * ``bending_stiffness`` -- (GJ, EI₂, EI₃): torsional and the two bending stiffnesses, N m².
    * ``shear_stiffness`` -- (EA, k'GA₂, k'GA₃): axial and the two shear stiffnesses, N.
    * ``mass_per_length`` -- wall mass per unit reference length m_t, kg/m.
    * ``rotary_inertia`` -- diagonal of the wall's rotary inertia per unit length 𝕀, kg m.
    * ``fluid_density`` -- ρ, kg/m³ (0 for an empty tube).
    * ``area_law`` -- the cross-section law A(ΔΩ, Γ) (see :mod:`flexitube.model.cross_section`);
      its ``A0`` is the flow area of the undeformed tube, m².
    * ``natural_curvature`` -- Ω₀, the strain-free (twist, curvature₂, curvature₃), 1/m.

    The elastic energy density is F = ½ Σ K_i (Ω_i − Ω₀ᵢ)² + ½ Σ S_i (Γ_i − δ_i1)²
    (model.md §1, Simo–Reissner quadratic law), with K = ``bending_stiffness`` and
    S = ``shear_stiffness``.
    """

    bending_stiffness: jax.Array
    shear_stiffness: jax.Array
    mass_per_length: float
    rotary_inertia: jax.Array
    fluid_density: float = 0.0
    area_law: AreaLaw = dataclasses.field(default_factory=lambda: ConstantArea(0.0))
    natural_curvature: jax.Array = dataclasses.field(default_factory=lambda: jnp.zeros(3))

    @classmethod
    def create(
        cls,
        *,
        bending_stiffness,
        shear_stiffness,
        mass_per_length: float,
        rotary_inertia,
        fluid_density: float = 0.0,
        area_law: AreaLaw | None = None,
        natural_curvature=0.0,
    ) -> Tube:
        """Validated constructor; scalars are broadcast to the three components."""
        K = _vec3(bending_stiffness, "bending_stiffness")
        S = _vec3(shear_stiffness, "shear_stiffness")
        J = _vec3(rotary_inertia, "rotary_inertia")
        for name, arr in (("bending_stiffness", K), ("shear_stiffness", S)):
            if not bool(jnp.all(arr > 0)):
                raise ValueError(f"{name}: must be > 0 (N m^2 / N), got {list(map(float, arr))}")
        if not bool(jnp.all(J >= 0)):
            raise ValueError("rotary_inertia: must be >= 0 kg m")
        if not mass_per_length > 0:
            raise ValueError(f"mass_per_length: must be > 0 kg/m, got {mass_per_length}")
        if not fluid_density >= 0:
            raise ValueError(f"fluid_density: must be >= 0 kg/m^3, got {fluid_density}")
        law = ConstantArea(0.0) if area_law is None else area_law
        if fluid_density > 0:
            check_area_law(law)
        return cls(
            bending_stiffness=K,
            shear_stiffness=S,
            mass_per_length=float(mass_per_length),
            rotary_inertia=J,
            fluid_density=float(fluid_density),
            area_law=law,
            natural_curvature=_vec3(natural_curvature, "natural_curvature"),
        )

    @classmethod
    def hollow_circular(
        cls,
        *,
        inner_radius: float,
        outer_radius: float,
        youngs_modulus: float,
        wall_density: float,
        shear_modulus: float | None = None,
        poisson_ratio: float | None = None,
        shear_coefficient: float | None = None,
        fluid_density: float = 0.0,
        a_stretch: float = 0.0,
        a_curvature: float = 0.0,
        natural_curvature=0.0,
    ) -> Tube:
        """Thick-walled circular tube from radii (m), moduli (Pa) and densities (kg/m³):
        the properties of :func:`flexitube.sections.hollow_circle` (at most one of
        ``shear_modulus`` and ``poisson_ratio``, default ν = 0.5, rubber; ``shear_coefficient``
        k' by default Cowper's). The flow area is π r_in² with the
        :class:`~flexitube.model.cross_section.StrainArea` law of coefficients ``a_stretch``
        (dimensionless) and ``a_curvature`` (m²).
        """
        from flexitube.model.cross_section import StrainArea
        from flexitube.sections import hollow_circle

        sec = hollow_circle(inner_radius=inner_radius, outer_radius=outer_radius,
                            youngs_modulus=youngs_modulus, wall_density=wall_density,
                            shear_modulus=shear_modulus, poisson_ratio=poisson_ratio,
                            shear_coefficient=shear_coefficient)
        return cls.create(
            bending_stiffness=list(sec.bending_stiffness),
            shear_stiffness=list(sec.shear_stiffness),
            mass_per_length=sec.mass_per_length,
            rotary_inertia=list(sec.rotary_inertia),
            fluid_density=fluid_density,
            area_law=StrainArea(sec.flow_area, a_stretch, a_curvature),
            natural_curvature=natural_curvature,
        )

    @property
    def flow_area(self):
        """Undeformed flow area A0, m²."""
        return self.area_law.A0

    @property
    def fluid_mass_per_length(self):
        """M = ρ A0, kg/m (fluid mass per unit length of the undeformed tube)."""
        return self.fluid_density * self.area_law.A0

    @property
    def mass_ratio(self):
        """β = M / (M + m_t) (validation.md), dimensionless."""
        M = self.fluid_mass_per_length
        return M / (M + self.mass_per_length)

    def replace(self, **changes) -> Tube:
        """Copy with some fields changed (no re-validation)."""
        return dataclasses.replace(self, **changes)
