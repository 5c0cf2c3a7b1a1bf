"""SI ⇄ dimensionless Païdoussis groups for the classical model.

:class:`SIPipe` holds a pipe in SI units and gives its :class:`~.classical.ClassicalPipe`
(validation.md header; docs/theory/classical.md §1):

    u = U L (M/EI)^{1/2},  β = M/(M+m),  γ = (M+m) g L³/EI,  α = E*/t₀,  σ = c L⁴/(EI t₀),
    k = K_f L⁴/EI,  Γ = T L²/EI,  Π = p̄ A L²/EI,  μ_e = M_e/((M+m) L),  k_e = K_e L³/EI,

with the time unit t₀ = L² ((M+m)/EI)^{1/2} (τ = t/t₀) so that a dimensionless frequency ω is
Ω = ω/t₀ rad/s.  ``g_axial`` is the component of gravity along the pipe from the end ξ = 0 to the
end ξ = 1 (> 0: hanging cantilever, clamp on top; < 0: standing).
"""

from __future__ import annotations

import dataclasses
import math

from flexitube.errors import ParameterError, check_range
from flexitube.stability.classical import ClassicalPipe

__all__ = ["SIPipe"]


@dataclasses.dataclass(frozen=True)
class SIPipe:
    """A pipe conveying fluid, SI units.

    * ``EI`` flexural rigidity, N m²; ``M`` fluid mass per length, kg/m; ``m`` wall mass per
      length, kg/m; ``L`` length, m;
    * ``g_axial`` gravity along the pipe from ξ = 0 to ξ = 1, m/s²;
    * ``retardation`` Kelvin–Voigt E*/E, s; ``damping`` external viscous coefficient c, N s/m²;
    * ``foundation`` Winkler stiffness K_f, N/m²; ``tension`` T, N; ``pressure_force`` p̄A, N;
    * ``end_mass`` M_e, kg; ``end_spring`` K_e, N/m (free end only).
    """

    EI: float
    M: float
    m: float
    L: float
    g_axial: float = 0.0
    retardation: float = 0.0
    damping: float = 0.0
    foundation: float = 0.0
    tension: float = 0.0
    pressure_force: float = 0.0
    end_mass: float = 0.0
    end_spring: float = 0.0

    def __post_init__(self):
        check_range("EI", self.EI, 0.0, None, lo_open=True)
        check_range("M", self.M, 0.0, None)
        check_range("m", self.m, 0.0, None)
        check_range("L", self.L, 0.0, None, lo_open=True)
        if self.M + self.m <= 0:
            raise ParameterError("M + m", "must be > 0", self.M + self.m)

    @property
    def time_unit(self) -> float:
        """t₀ = L² ((M+m)/EI)^{1/2}, s (τ = t/t₀)."""
        return self.L**2 * math.sqrt((self.M + self.m) / self.EI)

    def groups(self, bc: str = "clamped-free") -> ClassicalPipe:
        """The dimensionless :class:`ClassicalPipe` (module doc formulas) with boundary ``bc``."""
        EI, L, mt, t0 = self.EI, self.L, self.M + self.m, self.time_unit
        return ClassicalPipe(
            bc=bc,
            beta=self.M / mt,
            gamma=mt * self.g_axial * L**3 / EI,
            alpha=self.retardation / t0,
            sigma=self.damping * L**4 / (EI * t0),
            foundation=self.foundation * L**4 / EI,
            tension=self.tension * L**2 / EI,
            pressure=self.pressure_force * L**2 / EI,
            end_mass=self.end_mass / (mt * L),
            end_spring=self.end_spring * L**3 / EI,
        )

    def u_of_speed(self, U: float) -> float:
        """Dimensionless u = U L (M/EI)^{1/2} of a flow speed U (m/s)."""
        return U * self.L * math.sqrt(self.M / self.EI)

    def speed_of_u(self, u: float) -> float:
        """Flow speed U (m/s) of a dimensionless u (inverse of :meth:`u_of_speed`)."""
        if self.M <= 0:
            raise ParameterError("M", "must be > 0 to convert u to a flow speed", self.M)
        return u / (self.L * math.sqrt(self.M / self.EI))

    def rad_per_s(self, omega: complex) -> complex:
        """Ω = ω/t₀ (rad/s) of a dimensionless ω."""
        return omega / self.time_unit

    def hertz(self, omega: float) -> float:
        """Frequency f = Re ω /(2π t₀) in Hz of a dimensionless ω."""
        return float(complex(omega).real) / (2 * math.pi * self.time_unit)

    @classmethod
    def hollow_circular(cls, *, E: float, r_in: float, r_out: float, rho_wall: float,
                        rho_fluid: float, L: float, **kw) -> SIPipe:
        """From Young's modulus E (Pa), radii r_in < r_out (m), densities (kg/m³), length L (m).

        EI = E π (r_out⁴ − r_in⁴)/4, m = ρ_wall π (r_out² − r_in²), M = ρ_fluid π r_in².
        Other keywords as in the class.
        """
        from flexitube.sections import hollow_circle

        check_range("r_in", r_in, 0.0, None)
        if not r_out > r_in:
            raise ParameterError("r_out", f"must be > r_in = {r_in}", r_out)
        sec = hollow_circle(inner_radius=r_in, outer_radius=r_out, youngs_modulus=E,
                            wall_density=1.0)  # m ∝ ρ_wall: ρ_wall = 0 is allowed here
        return cls(EI=sec.EI, M=rho_fluid * sec.flow_area, m=rho_wall * sec.mass_per_length,
                   L=L, **kw)
