"""The case-file schema: every key with its unit, default, allowed range and meaning.

A case file is TOML in SI units; its tables mirror the objects the simulator builds
(``[tube]``, ``[fluid]``, ``[cross_section]``, ``[boundary]``, ``[loads]``, ``[initial]``,
``[discretisation]``, ``[integrator]``, ``[run]``, ``[output]``, ``[modes]``, ``[critical]``).
This module is the single source of truth: validation (:mod:`flexitube.case.case`) and the
generated reference page (``docs/reference/case-file.md``, :mod:`flexitube.case.reference`)
both read it.

Every section is a frozen pydantic v2 model with ``extra="forbid"`` (unknown keys are errors)
and strict scalar types (a string is not a number, ``true`` is not a number). Each field
carries its unit in ``json_schema_extra["unit"]`` ("1" = dimensionless, "" = not a quantity).
Cross-field rules (inner radius < outer radius, one of speed/flux, …) are checked in
``model_validator`` methods that raise :class:`ConsistencyError`, whose message names the key.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator
from pydantic_core import PydanticCustomError

# ---------------------------------------------------------------------------------------------
# Helpers: fields with units, vector and schedule types with one-line error messages


def field(default, unit: str, description: str, *, type_text: str | None = None,
          allowed: str | None = None, **constraints):
    """A pydantic ``Field`` carrying its unit (and optional type/allowed text for the docs)."""
    extra: dict[str, Any] = {"unit": unit}
    if type_text is not None:
        extra["type_text"] = type_text
    if allowed is not None:
        extra["allowed_text"] = allowed
    return Field(default, description=description, json_schema_extra=extra, **constraints)


def _custom(message: str, **ctx):
    """A pydantic error whose message is exactly ``message`` (used for our own checks)."""
    return PydanticCustomError("flexitube", message, ctx or None)


def _is_number(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _is_finite(x) -> bool:
    return _is_number(x) and math.isfinite(x)


def _vec3(value):
    """Accept a list of three finite numbers; return a tuple of floats."""
    if isinstance(value, list | tuple) and len(value) == 3 and all(map(_is_finite, value)):
        return tuple(float(v) for v in value)
    raise _custom("must be a list of 3 finite numbers [x, y, z]")


def _scalar_or_vec3(value):
    """Accept one finite number (broadcast to 3 components) or a list of three."""
    if _is_finite(value):
        return (float(value),) * 3
    if isinstance(value, list | tuple) and len(value) == 3 and all(map(_is_finite, value)):
        return tuple(float(v) for v in value)
    raise _custom("must be a finite number or a list of 3 finite numbers")


def _schedule(value):
    """A constant or a piecewise-linear table [[t0, v0], [t1, v1], …], t increasing; finite."""
    if _is_finite(value):
        return float(value)
    msg = ("must be a finite number or a list of finite [time (s), value] pairs with "
           "increasing times")
    if not isinstance(value, list | tuple) or len(value) == 0:
        raise _custom(msg)
    rows = []
    for row in value:
        if not (isinstance(row, list | tuple) and len(row) == 2 and all(map(_is_finite, row))):
            raise _custom(msg)
        rows.append((float(row[0]), float(row[1])))
    times = [r[0] for r in rows]
    if any(b <= a for a, b in zip(times, times[1:], strict=False)) or times[0] < 0:
        raise _custom(msg)
    return tuple(rows)


def _finite(value):
    if _is_number(value) and not math.isfinite(value):
        raise _custom("must be a finite number")
    return value


Vec3 = Annotated[tuple[float, float, float], BeforeValidator(_vec3)]
Vec3OrScalar = Annotated[tuple[float, float, float], BeforeValidator(_scalar_or_vec3)]
Schedule = Annotated[float | tuple[tuple[float, float], ...], BeforeValidator(_schedule)]
Finite = Annotated[float, BeforeValidator(_finite)]


# What the model can represent: beyond these the derived quantities (EI = E I, the time scale
# L² √(m/EI), step counts) overflow or lose all precision in float64, and no tube is near
# them (the stiffest solids have E ≈ 1e12 Pa, the densest ρ ≈ 2.3e4 kg/m³).
MAX_LENGTH = 1e5  # m
MAX_RADIUS = 1e2  # m
MAX_MODULUS = 1e13  # Pa
MAX_DENSITY = 1e5  # kg/m³
MAX_DURATION = 1e9  # s
MAX_STEPS = 1e10  # run.duration / integrator.time_step


class ConsistencyError(ValueError):
    """A physically inconsistent combination of values; ``key`` is the offending key."""

    def __init__(self, key: str, allowed: str, got=None):
        self.key = key
        self.allowed = allowed
        self.got = got
        super().__init__(f"{key}: {allowed}" + ("" if got is None else f", got {got!r}"))


class Section(BaseModel):
    """Base of every case-file table: unknown keys forbidden, strict scalars, immutable."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)

    def given(self, name: str) -> bool:
        """True when ``name`` was written in the case file (not a default)."""
        return name in self.model_fields_set


# ---------------------------------------------------------------------------------------------
# Sections


class TubeSection(Section):
    """`[tube]`: geometry, material and inertia of the tube wall.

    Either a hollow circular section from radii and moduli (`section = "hollow_circular"`,
    the default; `flexitube.Tube.hollow_circular`) or the section properties directly
    (`section = "properties"`; `flexitube.Tube.create`). Keys marked (hollow_circular) or
    (properties) belong to one of the two.
    """

    length: Finite = field(1.0, "m", "Reference (unstretched) length L of the tube.", gt=0,
                           le=MAX_LENGTH)
    section: Literal["hollow_circular", "properties"] = field(
        "hollow_circular", "", "How the section is described: from radii and moduli, or by its "
        "stiffnesses and inertias directly."
    )
    inner_radius: Finite = field(
        0.008, "m", "Inner radius r_in; the undeformed flow area is A0 = π r_in². "
        "(hollow_circular)", ge=0, le=MAX_RADIUS
    )
    outer_radius: Finite = field(
        0.011, "m", "Outer radius r_out (> inner_radius). Also used to draw the tube.", gt=0,
        le=MAX_RADIUS
    )
    youngs_modulus: Finite = field(
        5.0e6, "Pa", "Young's modulus E of the wall. (hollow_circular)", gt=0, le=MAX_MODULUS
    )
    shear_modulus: Finite | None = field(
        None, "Pa", "Shear modulus G; default E / (2 (1 + ν)). Give either this or "
        "poisson_ratio. (hollow_circular)", gt=0, le=MAX_MODULUS
    )
    poisson_ratio: Finite | None = field(
        None, "1", "Poisson's ratio ν (default 0.5, rubber). (hollow_circular)", gt=-1, le=0.5
    )
    shear_coefficient: Finite | None = field(
        None, "1", "Timoshenko shear coefficient k'; default Cowper's hollow-circle value. "
        "(hollow_circular)", gt=0, le=2
    )
    wall_density: Finite = field(
        1200.0, "kg/m^3", "Density of the wall material. (hollow_circular)", gt=0,
        le=MAX_DENSITY
    )
    bending_stiffness: Vec3OrScalar | None = field(
        None, "N m^2", "(GJ, EI₂, EI₃): torsional and the two bending stiffnesses; one number "
        "is used for all three. (properties)", type_text="number or [3 numbers]",
        allowed="> 0 (each)"
    )
    shear_stiffness: Vec3OrScalar | None = field(
        None, "N", "(EA, k'GA₂, k'GA₃): axial and the two shear stiffnesses. (properties)",
        type_text="number or [3 numbers]", allowed="> 0 (each)"
    )
    mass_per_length: Finite | None = field(
        None, "kg/m", "Wall mass per unit reference length m_t. (properties)", gt=0
    )
    rotary_inertia: Vec3OrScalar | None = field(
        None, "kg m", "Diagonal of the wall's rotary inertia per unit length. (properties)",
        type_text="number or [3 numbers]", allowed="≥ 0 (each)"
    )
    flow_area: Finite | None = field(
        None, "m^2", "Undeformed flow area A0. (properties)", ge=0
    )
    natural_curvature: Vec3 = field(
        (0.0, 0.0, 0.0), "1/m", "Strain-free (twist, curvature about E₂, curvature about E₃) Ω₀; "
        "a ring made of a straight tube has 0, a stress-free ring 2π/L about E₃.",
        type_text="[3 numbers]"
    )

    @model_validator(mode="after")
    def _consistent(self):
        hollow = ("inner_radius", "youngs_modulus", "shear_modulus", "poisson_ratio",
                  "shear_coefficient", "wall_density")
        props = ("bending_stiffness", "shear_stiffness", "mass_per_length", "rotary_inertia",
                 "flow_area")
        if self.section == "hollow_circular":
            for name in props:
                if self.given(name):
                    raise ConsistencyError(
                        name, 'only used with tube.section = "properties"'
                    )
            if not self.outer_radius > self.inner_radius:
                raise ConsistencyError(
                    "inner_radius",
                    f"must be < tube.outer_radius ({self.outer_radius:g} m)",
                    self.inner_radius,
                )
            if self.shear_modulus is not None and self.poisson_ratio is not None:
                raise ConsistencyError(
                    "poisson_ratio", "give either tube.shear_modulus or tube.poisson_ratio, "
                    "not both"
                )
            if self.shear_modulus is not None:
                nu = self.youngs_modulus / (2 * self.shear_modulus) - 1
                if not -1 < nu <= 0.5 + 1e-12:
                    raise ConsistencyError(
                        "shear_modulus",
                        f"must be in [E/3, ∞) = [{self.youngs_modulus / 3:g}, ∞) Pa "
                        f"(Poisson's ratio in (-1, 0.5]); it implies ν = {nu:.3g}",
                        self.shear_modulus,
                    )
        else:
            for name in hollow:
                if self.given(name):
                    raise ConsistencyError(
                        name, 'only used with tube.section = "hollow_circular"'
                    )
            for name in props:
                if getattr(self, name) is None:
                    raise ConsistencyError(
                        name, 'required with tube.section = "properties"'
                    )
            for name, strict in (("bending_stiffness", True), ("shear_stiffness", True),
                                 ("rotary_inertia", False)):
                vals = getattr(self, name)
                if any((v <= 0) if strict else (v < 0) for v in vals) or not all(
                    map(math.isfinite, vals)
                ):
                    raise ConsistencyError(
                        name, "every component must be " + ("> 0" if strict else ">= 0"),
                        list(vals),
                    )
        return self

    def poisson(self) -> float:
        """Poisson's ratio ν implied by the hollow-circular data (dimensionless)."""
        if self.shear_modulus is not None:
            return self.youngs_modulus / (2 * self.shear_modulus) - 1
        return 0.5 if self.poisson_ratio is None else self.poisson_ratio

    def area0(self) -> float:
        """Undeformed flow area A0, m²."""
        if self.section == "hollow_circular":
            return math.pi * self.inner_radius**2
        return float(self.flow_area)

    def display_radius(self) -> float:
        """Radius used to draw the tube (outer radius, or √(A0/π) for "properties"), m."""
        if self.section == "hollow_circular" or self.given("outer_radius"):
            return self.outer_radius
        return max(math.sqrt(self.area0() / math.pi), 1e-3 * self.length)


class FluidSection(Section):
    """`[fluid]`: the fluid inside the tube and how it enters and leaves."""

    density: Finite = field(
        1000.0, "kg/m^3", "Fluid density ρ; 0 for an empty tube.", ge=0, le=MAX_DENSITY
    )
    speed: Schedule | None = field(
        None, "m/s", "Flow speed relative to the tube (reference arc length per time). Open "
        "tube with through-flow: the prescribed inflow speed at s = 0, a constant or a "
        "piecewise-linear table [[t, u], …]. Ring/periodic tube: the initial uniform flow "
        "speed. Default 0.", type_text="number or [[t, value], …]", allowed="t ≥ 0, increasing"
    )
    flux: Schedule | None = field(
        None, "m^3/s", "Prescribed inflow volume flux Q u at s = 0 instead of speed (open "
        "tube with through-flow).", type_text="number or [[t, value], …]",
        allowed="t ≥ 0, increasing"
    )
    ramp_time: Finite = field(
        0.0, "s", "The inflow rises linearly from 0 to its prescribed value over this time "
        "(avoids a water-hammer start).", ge=0
    )
    outlet_pressure: Finite = field(
        0.0, "Pa", "External (gauge) pressure at a free discharging outlet."
    )

    @model_validator(mode="after")
    def _consistent(self):
        if self.speed is not None and self.flux is not None:
            raise ConsistencyError("flux", "give either fluid.speed or fluid.flux, not both")
        return self

    def inflow_value(self) -> float:
        """Final (or constant) prescribed inflow value (m/s or m³/s)."""
        v = self.flux if self.flux is not None else self.speed
        if v is None:
            return 0.0
        return v if isinstance(v, float) else v[-1][1]

    def uses_schedule(self) -> bool:
        """True when the inflow is a time table rather than a constant."""
        v = self.flux if self.flux is not None else self.speed
        return isinstance(v, tuple)


class CrossSectionSection(Section):
    """`[cross_section]`: how the flow area A(Ω, Γ) changes as the tube deforms (theory §3)."""

    law: Literal["constant", "strain", "exponential", "custom"] = field(
        "constant", "", "constant: A = A0 (rigid section). strain: A = A0 [1 + a_stretch "
        "(|Γ| − 1) + a_curvature κ²]. exponential: A = A0 exp[a_stretch (|Γ| − 1) + "
        "a_curvature κ²] (collapses smoothly, stays positive). custom: a Python function."
    )
    a_stretch: Finite = field(
        0.0, "1", "a_Γ: relative area change per unit stretch; Poisson thinning of a rubber "
        "wall gives about −1.", ge=-20, le=20
    )
    a_curvature: Finite = field(
        0.0, "m^2", "a_κ: relative area change per unit squared curvature κ²; ovalisation "
        "(Brazier) gives a_κ < 0."
    )
    function: str | None = field(
        None, "", 'custom law: "file.py:function" (path relative to the case file, inside its '
        'folder) or "module:function", with signature function(dOmega, Gamma, A0) -> area, '
        "written with jax.numpy. It is code, run by run/modes/critical (never by check); a "
        "file outside the case's folder or a module needs --allow-code-outside."
    )

    @model_validator(mode="after")
    def _consistent(self):
        if self.law == "constant":
            for name in ("a_stretch", "a_curvature"):
                if getattr(self, name) != 0.0:
                    raise ConsistencyError(
                        name,
                        'only used with cross_section.law = "strain" or "exponential"',
                        getattr(self, name),
                    )
        if self.law == "custom":
            if not self.function or ":" not in self.function:
                raise ConsistencyError(
                    "function",
                    'required with law = "custom": "module:function" or "file.py:function"',
                    self.function,
                )
        elif self.function is not None:
            raise ConsistencyError("function", 'only used with law = "custom"')
        return self


EndKind = Literal["clamped", "pinned", "free", "clamped-sliding", "pinned-sliding"]


class BoundarySection(Section):
    """`[boundary]`: the ends of the tube and whether fluid flows through them (theory §2.8)."""

    topology: Literal["open", "periodic", "ring"] = field(
        "open", "", "open: a tube with two ends. periodic: a straight tube whose ends are "
        "identified (an infinite tube of period L). ring: a closed loop of circumference L."
    )
    start: EndKind = field(
        "clamped", "", "Support at s = 0 (the inlet when fluid flows through). -sliding: "
        "free to slide along the reference axis (initial.direction). (open)"
    )
    end: EndKind = field(
        "free", "", "Support at s = L (the outlet: free = discharging into the surroundings "
        "at fluid.outlet_pressure). (open)"
    )
    flow: Literal["through", "closed"] = field(
        "through", "", "through: fluid enters at s = 0 and leaves at s = L (open tube) or "
        "circulates (ring, periodic). closed: the ends are capped and the fluid is trapped."
    )

    @model_validator(mode="after")
    def _consistent(self):
        if self.topology != "open":
            for name in ("start", "end"):
                if self.given(name):
                    raise ConsistencyError(
                        name, f'not used with boundary.topology = "{self.topology}"'
                    )
        return self


class PointLoad(Section):
    """`[[loads.point]]`: a force and/or moment applied at one node, switched on and off in time.

    The load is multiplied by a time factor that rises linearly from 0 to 1 over `ramp_time`
    after `start` and drops to 0 at `stop` (a short pulse is a tap that starts a motion).
    """

    s: Finite | None = field(None, "m", "Arc length where the load acts; default L (the tip).",
                             ge=0)
    force: Vec3 = field((0.0, 0.0, 0.0), "N", "Force on the node nearest to s (laboratory "
                        "frame; a dead load).", type_text="[3 numbers]")
    moment: Vec3 = field((0.0, 0.0, 0.0), "N m", "Moment on the element containing s "
                         "(laboratory frame; a dead load).", type_text="[3 numbers]")
    start: Finite = field(0.0, "s", "Time at which the load starts acting.", ge=0)
    stop: float = field(math.inf, "s", "Time at which the load is removed (inf: never).", gt=0)
    ramp_time: Finite = field(0.0, "s", "Linear rise time after start.", ge=0)

    @model_validator(mode="after")
    def _consistent(self):
        if not self.stop > self.start:
            raise ConsistencyError("stop", f"must be > start ({self.start:g} s)", self.stop)
        return self


class LoadsSection(Section):
    """`[loads]`: gravity, damping and point loads."""

    gravity: Vec3 = field(
        (0.0, 0.0, 0.0), "m/s^2", "Gravity vector g (spatial frame), e.g. [0, 0, -9.81].",
        type_text="[3 numbers]"
    )
    kelvin_voigt: Finite = field(
        0.0, "s", "Kelvin–Voigt retardation time τ of the wall: internal stresses get the "
        "extra term τ × (stiffness × strain rate).", ge=0
    )
    external_damping: Finite = field(
        0.0, "N s/m^2", "Linear drag c per unit length: force per length −c ṙ.", ge=0
    )
    point: list[PointLoad] = field(
        [], "", "Point loads, each a [[loads.point]] table (keys below).",
        type_text="array of tables"
    )


class InitialSection(Section):
    """`[initial]`: placement of the tube and the initial state (straight + perturbation)."""

    shape: Literal["straight", "equilibrium", "wave", "mode"] = field(
        "straight", "", "straight: the reference configuration (straight, or a circle for a "
        "ring). equilibrium: the static equilibrium of the case (e.g. sag under gravity), "
        "found by Newton continuation. wave: a travelling wave, described by the [wave] "
        "table (periodic tube or ring). mode: the static equilibrium plus its eigenmode "
        "number `mode` (the list of `flexitube modes`), scaled so that the largest node "
        "displacement is `perturbation`, moving with the mode's own velocity: a state on the "
        "linear mode, which then grows, decays or oscillates at its eigenvalue."
    )
    origin: Vec3 = field((0.0, 0.0, 0.0), "m", "Position of the node at s = 0.",
                         type_text="[3 numbers]")
    direction: Vec3 = field(
        (1.0, 0.0, 0.0), "1", "Tangent of the reference configuration at s = 0 (normalised); "
        "e.g. [0, 0, -1] for a hanging hose.", type_text="[3 numbers]"
    )
    normal: Vec3 = field(
        (0.0, 1.0, 0.0), "1", "Direction of the body axis E₂ at s = 0 (made orthogonal to "
        "direction); a ring lies in the plane of direction and normal; a planar wave bends "
        "in the plane of direction and normal.", type_text="[3 numbers]"
    )
    perturbation: Finite = field(
        0.0, "m", "Amplitude of the lateral displacement added to the initial shape, along "
        "`normal` (outwards on a ring), shaped to the supports: (s/L)² with a free end, "
        "sin(πs/L) between supports, sin(2πns/L) on a periodic tube or ring (n = wavenumber). "
        "shape = \"wave\" with wave.family = \"linear\": the wave amplitude. "
        "shape = \"mode\": the largest node displacement of the mode (required).", ge=0
    )
    perturbation_velocity: Finite = field(
        0.0, "m/s", "Amplitude of a lateral initial velocity along `normal`.", ge=0
    )
    wavenumber: int = field(1, "", "Number n of wavelengths along the tube (periodic, ring, "
                            "wave: each wave has the reference length L/n).", ge=1, le=10000)
    mode: int = field(1, "", "With shape = \"mode\": which eigenmode of the linearisation "
                      "about the equilibrium shapes the perturbation: its number in the "
                      "column # of `flexitube modes`, which counts the eigenvalues least "
                      "stable first (1 = the least stable; a degenerate pair has two numbers, "
                      "one per plane).", ge=1, le=1000)

    @model_validator(mode="after")
    def _consistent(self):
        d = self.direction
        nd = math.sqrt(sum(x * x for x in d))
        if nd == 0:
            raise ConsistencyError("direction", "must be a non-zero vector", list(d))
        n = self.normal
        cross = (d[1] * n[2] - d[2] * n[1], d[2] * n[0] - d[0] * n[2], d[0] * n[1] - d[1] * n[0])
        nn = math.sqrt(sum(x * x for x in n))
        if nn == 0 or math.sqrt(sum(x * x for x in cross)) < 1e-9 * nd * nn:
            raise ConsistencyError(
                "normal", "must not be parallel to initial.direction", list(n)
            )
        # value-based rules (not "was the key written"): a resolved case, with every key
        # written out, must validate the same way
        if self.mode != 1 and self.shape != "mode":
            raise ConsistencyError("mode", 'only used with initial.shape = "mode"', self.mode)
        if self.shape == "mode":
            if not self.perturbation > 0:
                raise ConsistencyError(
                    "perturbation", 'must be > 0 with initial.shape = "mode" (the largest '
                    "node displacement of the mode, m)", self.perturbation
                )
            if self.perturbation_velocity != 0:
                raise ConsistencyError(
                    "perturbation_velocity", 'not used with initial.shape = "mode" (the '
                    "mode's own velocity is used)", self.perturbation_velocity
                )
        return self


#: the exact families of flexitube.waves, as the ``flexitube waves`` command names them
EXACT_WAVE_FAMILIES = ("elastica", "quadrature", "general", "ring")


class WaveSection(Section):
    """`[wave]`: the travelling wave of `initial.shape = "wave"` (theory: travelling waves).

    `linear`: a small sinusoidal wave of amplitude `initial.perturbation` (m) started with the
    velocity of a wave moving at the phase speed of the linear (Euler–Bernoulli) dispersion
    relation: an approximation. The other families are the exact nonlinear travelling waves
    of `flexitube.waves` (the `flexitube waves` command), sampled at the nodes and elements
    (positions, frames, velocities, angular velocities, fluid flux): `elastica` (family a:
    inextensible, constant area, closed form), `quadrature` (b: inextensible, area A(κ)),
    `general` (c: extensible and shearable, any area law; exact for the simulator's model)
    on a periodic tube, `ring` (d: the sliding, rigidly rotating ring) on a ring. Each wave
    has the reference length L/n (n = `initial.wavenumber`) and bends in the plane of
    `initial.direction` and `initial.normal`; its flow speed u0 is `fluid.speed` (the fluid
    speed relative to the wall where the flow area is A0). The run summary reports the
    measured translation speed and the shape error against the exact profile. On a
    periodic tube the period vector is the wave's own spatial period (n times R(L/n) − R(0)):
    inextensible waves (elastica, quadrature) are shorter in space than along the tube. The
    `general` wave without `amplitude` is the one whose spatial period equals its reference
    length, L along `initial.direction` (amplitude and load solved for it; it needs a wave
    speed whose sliding tension stretches the tube).
    """

    family: Literal["linear", "elastica", "quadrature", "general", "ring"] = field(
        "linear", "", "Which wave: linear (approximate, small amplitude) or one of the exact "
        "families elastica, quadrature, general, ring."
    )
    speed: Finite | None = field(
        None, "m/s", "Wave speed c relative to the material (reference arc length per time; "
        "the shape moves towards increasing s). linear: default the phase speed of the "
        "dispersion relation at that wavenumber. elastica, quadrature, general: required. "
        "ring: default 0 (the ring rotates at −2πc/L rad/s)."
    )
    amplitude: Finite | None = field(
        None, "rad", "Largest tangent angle θ_max of the wave (elastica, quadrature, "
        "general). general: leave it out for the wave whose spatial period is its reference "
        "length (see [wave]); "
        "elastica, quadrature: required.", gt=0, lt=math.pi
    )
    pressure: Finite = field(
        0.0, "Pa", "Gauge pressure p0 of the fluid where the flow area is A0 (exact "
        "families; with the flow speed it sets the Bernoulli constant)."
    )


class DiscretisationSection(Section):
    """`[discretisation]`: spatial resolution."""

    elements: int = field(40, "", "Number N of elements (N + 1 nodes on an open tube).",
                          ge=2, le=100000)


class IntegratorSection(Section):
    """`[integrator]`: time stepping."""

    method: Literal["implicit", "explicit"] = field(
        "implicit", "", "implicit: structure-preserving variational integrator with Newton "
        "solves (any stiffness). explicit: symplectic, cheap per step, for soft tubes; its "
        "stable time step is reported."
    )
    time_step: Finite | None = field(
        None, "s", "Time step Δt; default: output.every / 10 (implicit) or the stable step "
        "times `safety` (explicit).", gt=0
    )
    safety: Finite = field(0.5, "1", "Fraction of the stable time step used by the explicit "
                           "integrator when time_step is not given.", gt=0, le=1)
    tolerance: Finite = field(1e-10, "1", "Relative tolerance of the Newton solves.", gt=0,
                              le=1e-2)
    max_iterations: int = field(25, "", "Newton iterations per step before the step fails.",
                                ge=1, le=500)


class RunSection(Section):
    """`[run]`: how long to simulate."""

    duration: Finite = field(1.0, "s", "Simulated time t_end.", gt=0, le=MAX_DURATION)


OUTPUT_FIELDS_ALL = "all"


class OutputSection(Section):
    """`[output]`: what is saved, how often, and where."""

    every: Finite | None = field(
        None, "s", "Interval between saved states; default run.duration / 200.", gt=0
    )
    chunk: int = field(20, "", "Saved states per chunk: each chunk is appended to the results "
                       "file and flushed to disk as the run goes.", ge=1, le=100000)
    fields: list[str] = field(
        ["all"], "", 'Result variables to save (names from the results reference), or ["all"]. '
        "position is always saved.", type_text="list of names"
    )
    vtk: bool = field(False, "", "Also write a VTK time series (vtk/tube_*.vtp + tube.pvd) "
                      "for ParaView.")
    directory: str | None = field(
        None, "", "Results directory, inside the case file's folder (relative, no ..); default "
        "results/<case name> in the working directory. The command line's --out wins."
    )

    @model_validator(mode="after")
    def _consistent(self):
        from flexitube.io.schema import VARIABLES

        for name in self.fields:
            if name != OUTPUT_FIELDS_ALL and name not in VARIABLES:
                import difflib

                close = difflib.get_close_matches(name, list(VARIABLES), n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise ConsistencyError("fields", f"unknown result variable {name!r}{hint}")
        if self.directory is not None:
            from pathlib import PurePath

            # a case file decides where results go only inside its own folder: one from
            # elsewhere must not write (or clear an earlier run's outputs) anywhere else
            p = PurePath(self.directory)
            if not self.directory.strip() or p.is_absolute() or ".." in p.parts:
                raise ConsistencyError(
                    "directory", "must be a folder inside the case's folder (a relative path "
                    "without ..); write elsewhere with --out", self.directory)
        return self


class ModesSection(Section):
    """`[modes]`: the linearisation about the equilibrium (``flexitube modes``)."""

    count: int = field(8, "", "Number of rows `flexitube modes` reports (a degenerate pair "
                       "is one row): the least stable and every growing mode, then the lowest "
                       "of each kind in turn (bending, torsion, axial, shear).", ge=1, le=1000)


class CriticalSection(Section):
    """`[critical]`: search for the critical value of a parameter (``flexitube critical``)."""

    param: str = field("fluid.speed", "", "Dotted key of the numeric case parameter varied, "
                       "e.g. fluid.speed, loads.gravity[2], tube.length.")
    low: Finite | None = field(None, "", "Lower end of the search interval (unit of param); "
                               "default 0.")
    high: Finite | None = field(None, "", "Upper end of the search interval; default: grown "
                                "from the case value until stability is lost.")
    tolerance: Finite = field(1e-4, "1", "Relative tolerance on the critical value.", gt=0, lt=1)


class CaseModel(Section):
    """A whole case file (all tables optional; every key has a default)."""

    title: str = field("", "", "Short title, shown in plots and the viewer.")
    description: str = field("", "", "Free text describing the case.")
    tube: TubeSection = TubeSection()
    fluid: FluidSection = FluidSection()
    cross_section: CrossSectionSection = CrossSectionSection()
    boundary: BoundarySection = BoundarySection()
    loads: LoadsSection = LoadsSection()
    initial: InitialSection = InitialSection()
    wave: WaveSection = WaveSection()
    discretisation: DiscretisationSection = DiscretisationSection()
    integrator: IntegratorSection = IntegratorSection()
    run: RunSection = RunSection()
    output: OutputSection = OutputSection()
    modes: ModesSection = ModesSection()
    critical: CriticalSection = CriticalSection()

    @model_validator(mode="after")
    def _consistent(self):
        L = self.tube.length
        for i, p in enumerate(self.loads.point):
            if p.s is not None and p.s > L:
                raise ConsistencyError(
                    f"loads.point[{i}].s", f"must be in [0, tube.length] = [0, {L:g}] m", p.s
                )
        b, f = self.boundary, self.fluid
        through = b.topology == "open" and b.flow == "through"
        if not through and f.uses_schedule():
            key = "fluid.flux" if f.flux is not None else "fluid.speed"
            raise ConsistencyError(
                key, "a time table needs an open tube with boundary.flow = \"through\""
            )
        if b.flow == "closed" and f.inflow_value() != 0:
            key = "fluid.flux" if f.flux is not None else "fluid.speed"
            raise ConsistencyError(key, 'must be 0 with boundary.flow = "closed"',
                                   f.inflow_value())
        if b.topology != "open" and f.flux is not None:
            raise ConsistencyError("fluid.flux", "only for an open tube; give fluid.speed")
        area_key = "tube.inner_radius" if self.tube.section == "hollow_circular" else (
            "tube.flow_area")
        if f.inflow_value() != 0 and f.density == 0:
            raise ConsistencyError("fluid.density", "must be > 0 when the fluid moves", 0.0)
        if f.density > 0 and self.tube.area0() == 0:
            raise ConsistencyError(
                area_key, "must be > 0 when fluid.density > 0 (set fluid.density = 0 for an "
                "empty or solid tube)", 0.0
            )
        if self.initial.shape == "wave" and b.topology == "open":
            raise ConsistencyError(
                "initial.shape", '"wave" needs boundary.topology = "periodic" or "ring"', "wave"
            )
        self._wave_consistent()
        if self.initial.shape == "mode":
            self._mode_consistent()
        dt = self.integrator.time_step
        if dt is not None and dt > self.run.duration:
            raise ConsistencyError(
                "integrator.time_step", f"must be <= run.duration ({self.run.duration:g} s)", dt
            )
        if dt is not None and self.run.duration / dt > MAX_STEPS:
            raise ConsistencyError(
                "integrator.time_step", f"must be >= run.duration / {MAX_STEPS:.0e} = "
                f"{self.run.duration / MAX_STEPS:g} s (at most {MAX_STEPS:.0e} steps)", dt
            )
        every = self.output.every
        if every is not None:
            if every > self.run.duration:
                raise ConsistencyError(
                    "output.every", f"must be <= run.duration ({self.run.duration:g} s)", every
                )
            if dt is not None and every < dt * (1 - 1e-9):
                raise ConsistencyError(
                    "output.every", f"must be >= integrator.time_step ({dt:g} s)", every
                )
        return self

    def _wave_consistent(self) -> None:
        """Rules of the [wave] table (raise ConsistencyError naming the key)."""
        w, ini = self.wave, self.initial
        # value-based like InitialSection's rules (resolved cases validate the same way)
        if ini.shape != "wave":
            for name, info in WaveSection.model_fields.items():
                if getattr(w, name) != info.default:
                    raise ConsistencyError(f"wave.{name}", 'only used with initial.shape = "wave"',
                                           getattr(w, name))
            return
        fam = f'wave.family = "{w.family}"'
        topology = self.boundary.topology
        if w.family == "ring" and topology != "ring":
            raise ConsistencyError("wave.family", '"ring" needs boundary.topology = "ring"',
                                   w.family)
        if w.family in ("elastica", "quadrature", "general") and topology != "periodic":
            raise ConsistencyError(
                "wave.family", f'"{w.family}" needs boundary.topology = "periodic" (on a ring: '
                '"ring" or "linear")', w.family
            )
        if w.family == "linear":
            for name in ("amplitude", "pressure"):
                if getattr(w, name) not in (None, 0.0):
                    raise ConsistencyError(
                        f"wave.{name}", "only used with the exact families (elastica, "
                        "quadrature, general, ring); the linear wave's amplitude is "
                        "initial.perturbation (m)"
                    )
            return
        for name in ("perturbation", "perturbation_velocity"):
            if getattr(ini, name) != 0:
                raise ConsistencyError(
                    f"initial.{name}", f"not used with {fam} (the exact wave sets the whole "
                    "initial state; its amplitude is wave.amplitude, rad)"
                )
        if w.family != "ring" and w.speed is None:
            raise ConsistencyError("wave.speed", f"required with {fam} (m/s)")
        if w.family in ("elastica", "quadrature") and w.amplitude is None:
            raise ConsistencyError("wave.amplitude", f"required with {fam} (rad)")
        if w.family == "ring":
            if w.amplitude is not None:
                raise ConsistencyError("wave.amplitude", 'not used with wave.family = "ring" '
                                       "(a uniform wave: a circle)")
            if ini.wavenumber != 1:
                raise ConsistencyError("initial.wavenumber", 'not used with wave.family = '
                                       '"ring" (a uniform wave: a circle)')

    def _mode_consistent(self) -> None:
        """shape = "mode" perturbs the steady equilibrium: inflow and loads must be steady."""
        f = self.fluid
        key = "fluid.flux" if f.flux is not None else "fluid.speed"
        if f.uses_schedule():
            raise ConsistencyError(key, 'must be a constant with initial.shape = "mode" (the '
                                   "mode is one of the steady flow)")
        if f.ramp_time > 0:
            raise ConsistencyError("fluid.ramp_time", 'must be 0 with initial.shape = "mode" '
                                   "(the mode is one of the steady flow)", f.ramp_time)
        for i, p in enumerate(self.loads.point):
            for name in ("start", "stop", "ramp_time"):
                if getattr(p, name) != PointLoad.model_fields[name].default:
                    raise ConsistencyError(
                        f"loads.point[{i}].{name}", 'not used with initial.shape = "mode" '
                        "(the mode is one of the equilibrium under steady loads)"
                    )

    @property
    def save_every(self) -> float:
        """Interval between saved states, s (output.every or run.duration / 200)."""
        return self.output.every if self.output.every is not None else self.run.duration / 200


SECTIONS: dict[str, type[Section]] = {
    name: info.annotation  # type: ignore[misc]
    for name, info in CaseModel.model_fields.items()
    if isinstance(info.annotation, type) and issubclass(info.annotation, Section)
}
