"""The results schema: one table of every saved variable with its dimensions, unit and meaning.

This table is the single source of the units and descriptions used by the netCDF writer
(variable attributes ``units``, ``long_name``, ``description``), the VTK writer (array names)
and the generated results reference in the docs. It follows the simulator–results contract
(``docs/dev/results-contract.md``): at each saved time the simulator hands over NumPy arrays
with these names and per-time shapes; N elements, N + 1 nodes (open tube), N − 1 interior joints.

Units are written in the UDUNITS/CF syntax ("m s-1", "1" for dimensionless) so that CF tools
read them; :func:`pretty_unit` gives the human form used in the docs.
"""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class Variable:
    """One saved variable.

    Attributes:

    * ``name`` -- variable name in the results file and in the simulator's state mapping.
    * ``dims`` -- dimensions of one saved state (the file adds a leading ``time``).
    * ``units`` -- UDUNITS/CF unit string ("1" = dimensionless).
    * ``long_name`` -- short human label (plots, ParaView).
    * ``description`` -- one sentence: what the quantity is, frame and grid location.
    """

    name: str
    dims: tuple[str, ...]
    units: str
    long_name: str
    description: str


def _v(name, dims, units, long_name, description):
    return Variable(name, tuple(dims), units, long_name, description)


#: Component coordinates of the small dimensions.
COMPONENTS: dict[str, tuple[str, ...]] = {
    "xyz": ("x", "y", "z"),
    "body": ("E1", "E2", "E3"),
    "wxyz": ("w", "x", "y", "z"),
}

#: Descriptions of the dimensions / coordinates.
DIMENSIONS: dict[str, str] = {
    "time": "saved time (unlimited dimension, grows as the run goes)",
    "node": "centre-line node i = 0 … N (N on a ring or periodic tube)",
    "element": "element e = 0 … N − 1 between nodes e and e + 1",
    "joint": "joint between consecutive elements (interior joints of an open tube)",
    "xyz": "spatial (laboratory-frame) component x, y, z",
    "body": "body-frame component along E1 (tangent), E2, E3",
    "wxyz": "unit-quaternion component w, x, y, z",
}

#: Static variables written once: the time coordinate, reference arc lengths and the
#: reference configuration.
COORDINATES: dict[str, Variable] = {
    v.name: v
    for v in [
        _v("time", ["time"], "s", "time", "Simulated time of the saved state."),
        _v("s_node", ["node"], "m", "arc length (nodes)",
           "Reference arc length of each node, measured from the start of the tube."),
        _v("s_element", ["element"], "m", "arc length (elements)",
           "Reference arc length of each element's midpoint."),
        _v("s_joint", ["joint"], "m", "arc length (joints)",
           "Reference arc length of each joint between two elements."),
        _v("reference_position", ["node", "xyz"], "m", "reference position",
           "Node positions of the reference (unperturbed) configuration; displacements in "
           "plots and the run summary are measured from it."),
    ]
}

#: Every variable the simulator may hand over, in the order of the contract.
VARIABLES: dict[str, Variable] = {
    v.name: v
    for v in [
        _v("position", ["node", "xyz"], "m", "position",
           "Centre-line node position r_i in the laboratory frame."),
        _v("velocity", ["node", "xyz"], "m s-1", "velocity",
           "Node velocity dr_i/dt in the laboratory frame."),
        _v("quaternion", ["element", "wxyz"], "1", "frame quaternion",
           "Element frame Λ_e as a unit quaternion (w, x, y, z), mapping body to spatial "
           "components."),
        _v("angular_velocity", ["element", "body"], "s-1", "angular velocity",
           "Body-frame angular velocity ω_e = (Λᵀ dΛ/dt)^∨ of each element."),
        _v("strain_Gamma", ["element", "body"], "1", "stretch/shear strain Γ",
           "Γ_e = Λ_eᵀ (r_{i+1} − r_i)/Δs: stretch (E1) and shears (E2, E3); (1, 0, 0) "
           "undeformed."),
        _v("strain_Omega", ["joint", "body"], "m-1", "curvature/twist Ω",
           "Ω at joints: twist (E1) and bending curvatures about E2 and E3."),
        _v("area", ["element"], "m2", "flow area",
           "Flow area A(Ω, Γ) of each element, from the cross-section law."),
        _v("flow_speed", ["element"], "m s-1", "flow speed",
           "Fluid speed relative to the tube, |u Γ|, in each element."),
        _v("volume_flux", ["node"], "m3 s-1", "volume flux",
           "Fluid volume flux through the cross-section at each node."),
        _v("pressure", ["element"], "Pa", "pressure",
           "Gauge pressure p = −μ of the fluid in each element (μ the volume-constraint "
           "multiplier)."),
        _v("energy_kinetic", [], "J", "kinetic energy",
           "Kinetic energy of wall and fluid."),
        _v("energy_elastic", [], "J", "elastic energy",
           "Elastic (strain) energy of the wall."),
        _v("energy_gravity", [], "J", "gravitational energy",
           "Gravitational potential energy of wall and fluid."),
        _v("energy_total", [], "J", "total energy",
           "Kinetic + elastic + gravitational energy."),
        _v("energy_inflow_work", [], "J", "net inflow work",
           "Cumulative ∫ (power in at the inlet − power out at the outlet) dt; for an open "
           "system energy_total − energy_inflow_work is conserved up to damping."),
        _v("energy_inlet_work", [], "J", "inlet work",
           "Cumulative ∫ (power in at the inlet) dt: work of the inlet reaction, the "
           "prescribed volume flux times the head (½ρ|v|² + p) there."),
        _v("energy_outlet_work", [], "J", "outlet work",
           "Cumulative work done on the system at the discharging outlet, "
           "−∫ Φ_N (½ρ|v|² + p_ext) dt (≤ 0 while fluid leaves); energy_inflow_work is "
           "energy_inlet_work + energy_outlet_work."),
        _v("energy_dissipated", [], "J", "dissipated energy",
           "Cumulative energy dissipated by Kelvin–Voigt damping and external drag."),
        _v("energy_load_work", [], "J", "point-load work",
           "Cumulative work done by the point loads."),
        _v("momentum_linear", ["xyz"], "kg m s-1", "linear momentum",
           "Total linear momentum of wall and fluid."),
        _v("momentum_angular", ["xyz"], "kg m2 s-1", "angular momentum",
           "Total angular momentum of wall and fluid about the origin."),
        _v("fluid_volume", [], "m3", "fluid volume",
           "Fluid volume Σ A|Γ| Δs inside the tube."),
        _v("constraint_residual", [], "m3", "constraint residual",
           "Maximum over elements of the volume-constraint residual |Q − A|Γ|| Δs."),
        _v("newton_iterations", [], "1", "Newton iterations",
           "Largest number of Newton iterations of a time step since the previous saved state "
           "(implicit integrator)."),
        _v("newton_failures", [], "1", "Newton failures",
           "Number of time steps since the previous saved state whose Newton solve did not "
           "converge."),
    ]
}

#: UDUNITS/CF units of the numeric global attributes whose name does not end in their unit
#: (``time_step_s``, ``wall_time_s``, ``summary_frequency_hz``, ``summary_amplitude_m`` do):
#: the results writer gives each one present a companion attribute ``<name>_units``.
#: ``inflow`` is a speed or a volume flux after ``inflow_kind`` (:func:`global_units`).
GLOBAL_UNITS = {
    "tube_length": "m",
    "display_radius": "m",
    "flow_area0": "m2",
    "fluid_density": "kg m-3",
}


def global_units(attrs) -> dict[str, str]:
    """The ``<name>_units`` attributes of the global attributes ``attrs`` (see
    :data:`GLOBAL_UNITS`)."""
    units = {f"{k}_units": u for k, u in GLOBAL_UNITS.items() if k in attrs}
    if "inflow" in attrs:
        units["inflow_units"] = "m3 s-1" if attrs.get("inflow_kind") == "flux" else "m s-1"
    return units


_PRETTY = {
    "1": "–", "m s-1": "m/s", "s-1": "1/s", "m-1": "1/m", "m2": "m²", "m3": "m³",
    "m3 s-1": "m³/s", "kg m s-1": "kg m/s", "kg m2 s-1": "kg m²/s", "kg m-3": "kg/m³",
}


def pretty_unit(units: str) -> str:
    """Human-readable form of a CF unit string ("m s-1" → "m/s")."""
    return _PRETTY.get(units, units)


def variable(name: str) -> Variable:
    """The :class:`Variable` called ``name`` (a saved variable or a coordinate)."""
    if name in VARIABLES:
        return VARIABLES[name]
    if name in COORDINATES:
        return COORDINATES[name]
    import difflib

    close = difflib.get_close_matches(name, [*VARIABLES, *COORDINATES], n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise KeyError(f"unknown result variable {name!r}{hint}; add it to flexitube.io.schema")


def attributes(name: str) -> dict[str, str]:
    """netCDF/CF attributes (units, long_name, description) of a variable or coordinate."""
    v = variable(name)
    return {"units": v.units, "long_name": v.long_name, "description": v.description}


def markdown_table() -> str:
    """The results reference as a Markdown table (name, dims, unit, meaning) for the docs."""
    lines = ["| name | dims | unit | meaning |", "|---|---|---|---|"]
    for v in [*COORDINATES.values(), *VARIABLES.values()]:
        dims = ", ".join(("time", *v.dims)) if v.name not in COORDINATES else ", ".join(v.dims)
        lines.append(f"| `{v.name}` | ({dims}) | {pretty_unit(v.units)} | {v.description} |")
    return "\n".join(lines)
