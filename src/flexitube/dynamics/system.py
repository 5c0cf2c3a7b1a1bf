"""The discrete tube problem: tube, grid, boundary conditions, inflow, outlet and loads.

:class:`TubeSystem` is an immutable JAX pytree validated at construction
(:class:`flexitube.errors.ParameterError`). Numerical values (stiffnesses, loads, speeds) are
data leaves, so systems differing only in values share compiled code; the grid size, the
boundary-condition kinds and user callables are static metadata.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from functools import partial

import jax
import numpy as np

from flexitube._jax import jnp
from flexitube._static import StaticFunction
from flexitube.errors import ParameterError
from flexitube.model.cross_section import ConstantArea, CustomArea, ExponentialArea, StrainArea
from flexitube.model.tube import Tube

# ------------------------------------------------------------------------------- ends


@dataclasses.dataclass(frozen=True)
class End:
    """Support of one tube end (static description).

    * ``position``: which spatial components of the end node are held fixed, e.g. (True, True,
      True) for a pinned or clamped end, (False, True, True) for an end free to slide along x.
    * ``clamped``: the end cross-section keeps the orientation ``frame`` (a unit quaternion,
      body → spatial; ``None`` = the reference frame of the end element).

    Use :func:`Clamped`, :func:`Pinned`, :func:`Free`.
    """

    position: tuple[bool, bool, bool] = (False, False, False)
    clamped: bool = False
    frame: tuple[float, float, float, float] | None = None

    @property
    def kind(self) -> str:
        if self.clamped:
            return "clamped" if all(self.position) else "clamped-sliding"
        if any(self.position):
            return "pinned" if all(self.position) else "pinned-sliding"
        return "free"


def Clamped(sliding: bool = False, frame=None) -> End:
    """Clamped end: position and orientation fixed (``sliding=True``: free to slide along x)."""
    fr = None if frame is None else tuple(float(x) for x in frame)
    return End(position=(not sliding, True, True), clamped=True, frame=fr)


def Pinned(sliding: bool = False) -> End:
    """Pinned end: position fixed, rotation free (``sliding=True``: free to slide along x)."""
    return End(position=(not sliding, True, True), clamped=False)


def Free() -> End:
    """Free end: no kinematic constraint (n = 0, m = 0 come out as natural conditions)."""
    return End()


def _end(x, name):
    if isinstance(x, End):
        return x
    table = {"clamped": Clamped(), "pinned": Pinned(), "free": Free(),
             "clamped-sliding": Clamped(True), "pinned-sliding": Pinned(True)}
    if isinstance(x, str) and x in table:
        return table[x]
    raise ParameterError(name, f"must be an End or one of {sorted(table)}", x)


def _static(function):
    return None if function is None else StaticFunction(function)


# ------------------------------------------------------------------------------- inflow

_NO_TABLE = (0.0,)


@partial(jax.tree_util.register_dataclass,
         data_fields=["value", "ramp_time", "times", "values"],
         meta_fields=["kind", "quantity", "function"])
@dataclasses.dataclass(frozen=True)
class Inflow:
    """Prescribed inflow at s = 0 (docs/theory/discretisation.md §4).

    ``quantity`` is ``"speed"`` (m/s, flux = A0·U) or ``"flux"`` (m³/s). ``kind``:

    * ``"constant"``: ``value``;
    * ``"ramp"``: linear from 0 to ``value`` over ``ramp_time`` s, then constant;
    * ``"table"``: piecewise linear through (``times`` s, ``values``), constant beyond the
      table, multiplied by the ramp min(t/``ramp_time``, 1) when ``ramp_time`` > 0;
    * ``"function"``: ``function(t)`` written with jax.numpy (a :class:`StaticFunction`).

    Every number, the table included, is a data leaf: changing it reuses the compiled code
    (only the table's length is structure). Build with :meth:`constant_speed`,
    :meth:`constant_flux`, :meth:`ramp`, :meth:`table`, :meth:`from_function`.
    """

    value: float = 0.0
    ramp_time: float = 1.0
    times: jax.Array | tuple = _NO_TABLE
    values: jax.Array | tuple = _NO_TABLE
    kind: str = "constant"
    quantity: str = "speed"
    function: StaticFunction | None = None

    @classmethod
    def constant_speed(cls, speed: float) -> Inflow:
        return cls(value=float(speed), kind="constant", quantity="speed")

    @classmethod
    def constant_flux(cls, flux: float) -> Inflow:
        return cls(value=float(flux), kind="constant", quantity="flux")

    @classmethod
    def ramp(cls, speed: float, ramp_time: float) -> Inflow:
        if not ramp_time > 0:
            raise ParameterError("ramp_time", "must be > 0 s", ramp_time)
        return cls(value=float(speed), ramp_time=float(ramp_time), kind="ramp",
                   quantity="speed")

    @classmethod
    def table(cls, times, values, *, quantity: str = "speed",
              ramp_time: float = 0.0) -> Inflow:
        """Piecewise-linear inflow through the points (``times`` s, increasing;
        ``values`` m/s or m³/s), times a ramp over ``ramp_time`` s (0: none)."""
        if quantity not in ("speed", "flux"):
            raise ParameterError("quantity", "must be 'speed' or 'flux'", quantity)
        t = np.asarray(times, dtype=float).ravel()
        v = np.asarray(values, dtype=float).ravel()
        if t.size == 0 or t.shape != v.shape:
            raise ParameterError("values", "must have one value per time", values)
        if np.any(np.diff(t) <= 0):
            raise ParameterError("times", "must be strictly increasing", times)
        if not ramp_time >= 0:
            raise ParameterError("ramp_time", "must be >= 0 s", ramp_time)
        return cls(value=float(v[-1]), ramp_time=float(ramp_time), times=jnp.asarray(t),
                   values=jnp.asarray(v), kind="table", quantity=quantity)

    @classmethod
    def from_function(cls, function: Callable, quantity: str = "speed") -> Inflow:
        if quantity not in ("speed", "flux"):
            raise ParameterError("quantity", "must be 'speed' or 'flux'", quantity)
        if not callable(function):
            raise ParameterError("function", "must be callable f(t)", function)
        return cls(kind="function", quantity=quantity, function=StaticFunction(function))

    def _raw(self, t):
        if self.kind == "constant":
            return self.value + 0.0 * t
        if self.kind == "ramp":
            return self.value * jnp.clip(t / self.ramp_time, 0.0, 1.0)
        if self.kind == "table":
            u = jnp.interp(t, jnp.asarray(self.times), jnp.asarray(self.values))
            ramp = jnp.asarray(self.ramp_time)
            rise = jnp.clip(t / jnp.where(ramp > 0, ramp, 1.0), 0.0, 1.0)
            return u * jnp.where(ramp > 0, rise, 1.0)
        return jnp.asarray(self.function(t), dtype=float)

    def flux(self, t, A0):
        """Volume flux Φ₀(t) into the tube, m³/s (A0: undeformed flow area, m²)."""
        raw = self._raw(t)
        return raw * A0 if self.quantity == "speed" else raw

    def volume_increment(self, t0, dt, A0):
        """∫_{t0}^{t0+dt} Φ₀ dt (m³) by 3-point Gauss–Legendre (exact for cubic Φ₀)."""
        x = np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)])
        w = np.array([5.0, 8.0, 5.0]) / 18.0
        vals = jnp.stack([self.flux(t0 + 0.5 * dt * (1 + xi), A0) for xi in x])
        return dt * jnp.sum(jnp.asarray(w) * vals)


# ------------------------------------------------------------------------------- loads


@partial(jax.tree_util.register_dataclass,
         data_fields=["value", "start", "stop", "ramp_time"],
         meta_fields=["index", "kind", "function"])
@dataclasses.dataclass(frozen=True)
class PointLoad:
    """Dead point force (N, on node ``index``) or moment (N m, on element ``index``).

    Spatial-frame vector ``value`` switched on at ``start`` s (raised linearly over
    ``ramp_time`` s, 0: a step) and off at ``stop`` s (default: always on), or
    ``function(t) -> (3,)`` (jax.numpy, a :class:`StaticFunction`). The vector and the
    times are data (changing them reuses the compiled code). Negative indices count from the
    end (−1: the tip). Build with :func:`point_force`, :func:`point_moment`.
    """

    value: jax.Array
    index: int
    kind: str  # "force" | "moment"
    function: StaticFunction | None = None
    start: float = 0.0
    stop: float = math.inf
    ramp_time: float = 0.0

    def window(self, t):
        """The on/off factor of the load at time t (s): 0 before ``start`` and from
        ``stop`` on, rising linearly over ``ramp_time`` (a step when it is 0)."""
        start, ramp = jnp.asarray(self.start), jnp.asarray(self.ramp_time)
        rise = jnp.clip((t - start) / jnp.where(ramp > 0, ramp, 1.0), 0.0, 1.0)
        on = jnp.where(ramp > 0, rise, (t >= start) * 1.0)
        return on * (t < self.stop)

    def at(self, t):
        if self.function is not None:
            return jnp.asarray(self.function(t), dtype=float)
        return self.window(t) * self.value


def _load(index, vec, function, kind, start, stop, ramp_time):
    v = jnp.zeros(3) if vec is None else jnp.asarray(vec, dtype=float)
    unit = "N" if kind == "force" else "N m"
    if v.shape != (3,):
        raise ParameterError(kind, f"must have 3 components ({unit})", vec)
    if not (float(ramp_time) >= 0 and float(stop) > float(start)):
        raise ParameterError("stop", "must exceed start, with ramp_time >= 0 s", stop)
    return PointLoad(value=v, index=int(index), kind=kind, function=_static(function),
                     start=float(start), stop=float(stop), ramp_time=float(ramp_time))


def point_force(index: int, force=None, function: Callable | None = None, *,
                start: float = 0.0, stop: float = math.inf,
                ramp_time: float = 0.0) -> PointLoad:
    """Dead force (N, spatial frame) on node ``index``: constant ``force`` on from ``start``
    to ``stop`` s (raised over ``ramp_time`` s), or ``function(t)``."""
    return _load(index, force, function, "force", start, stop, ramp_time)


def point_moment(index: int, moment=None, function: Callable | None = None, *,
                 start: float = 0.0, stop: float = math.inf,
                 ramp_time: float = 0.0) -> PointLoad:
    """Dead moment (N m, spatial frame) on element ``index``: constant ``moment`` on from
    ``start`` to ``stop`` s (raised over ``ramp_time`` s), or ``function(t)``."""
    return _load(index, moment, function, "moment", start, stop, ramp_time)


# ------------------------------------------------------------------------------- system

_DATA = ["tube", "length", "outlet_pressure", "gravity", "kv_bending", "kv_shear",
         "drag", "drag_rotational", "loads", "inflow", "frame_left", "frame_right",
         "load_factor", "inflow_factor", "period"]
_META = ["n_elements", "topology", "left", "right", "has_fluid", "area_uses_curvature",
         "open_flow", "has_kv", "nonconservative", "lumped_mass", "axisymmetric",
         "has_torques"]


@partial(jax.tree_util.register_dataclass, data_fields=_DATA, meta_fields=_META)
@dataclasses.dataclass(frozen=True)
class TubeSystem:
    """A tube of reference length ``length`` (m) cut into ``n_elements`` elements.

    Build with :func:`tube_system` (validated). Fields (SI):

    * ``tube`` -- :class:`flexitube.model.Tube` properties per unit length;
    * ``topology`` -- ``"open"`` (two ends), ``"periodic"`` (node N is node 0 shifted by
      the period vector ``period``, default ``length``·e_x) or ``"ring"`` (closed loop);
    * ``left``, ``right`` -- :class:`End` supports at s = 0 and s = L (open tubes);
    * ``inflow`` -- :class:`Inflow` at s = 0 with a free discharging outlet at s = L, or
      ``None`` (closed ends, no through-flow);
    * ``outlet_pressure`` -- p_ext at the outlet, Pa (gauge);
    * ``gravity`` -- gravity vector g, m/s² (spatial);
    * ``kv_bending``, ``kv_shear`` -- Kelvin–Voigt retardation times (s) of the
      bending/torsion and shear/axial strains: damping couple α_K K Ω̇, force α_S S Γ̇;
    * ``drag``, ``drag_rotational`` -- external linear drag per length: force −c ṙ
      (c in N s/m²) and couple −c_r ω (c_r in N s);
    * ``loads`` -- tuple of :class:`PointLoad`;
    * ``load_factor`` -- multiplies gravity and point loads (continuation, default 1);
    * ``inflow_factor`` -- multiplies the inflow (continuation in flow speed, default 1).
    """

    tube: Tube
    length: float
    n_elements: int
    topology: str
    left: End
    right: End
    inflow: Inflow | None
    outlet_pressure: float
    gravity: jax.Array
    kv_bending: float
    kv_shear: float
    drag: float
    drag_rotational: float
    loads: tuple
    frame_left: jax.Array
    frame_right: jax.Array
    load_factor: float
    inflow_factor: float
    period: jax.Array
    has_fluid: bool
    area_uses_curvature: bool
    open_flow: bool
    has_kv: bool = False
    nonconservative: bool = False
    lumped_mass: bool = False
    axisymmetric: bool = False
    has_torques: bool = False

    # -- grid ----------------------------------------------------------------------
    @property
    def cyclic(self) -> bool:
        return self.topology in ("periodic", "ring")

    @property
    def n_nodes(self) -> int:
        return self.n_elements if self.cyclic else self.n_elements + 1

    @property
    def ds(self):
        """Reference element length Δs = L/N, m."""
        return self.length / self.n_elements

    @property
    def period_vector(self):
        """Position of node N minus node 0 for cyclic topologies (m): the system's ``period``
        for periodic tubes (set by :func:`tube_system`), 0 for rings (and open tubes)."""
        if self.topology == "periodic":
            return self.period
        return jnp.zeros(3)

    def s_node(self) -> np.ndarray:
        """Reference arc length of the nodes, m."""
        return np.arange(self.n_nodes) * float(self.length) / self.n_elements

    def s_element(self) -> np.ndarray:
        """Reference arc length of the element centres, m."""
        return (np.arange(self.n_elements) + 0.5) * float(self.length) / self.n_elements

    def replace(self, **changes) -> TubeSystem:
        """Copy with fields changed. The flags that follow from values (which terms exist:
        fluid, a curvature-dependent area, Kelvin–Voigt damping, non-conservative forces, an
        axisymmetric section) are derived again from the new values, so that a value that
        switches a term on or off changes the structure (and compiles anew) instead of being
        ignored. Values that are traced (inside ``jit``, ``vmap`` or ``grad``) keep the
        structure of this system."""
        new = dataclasses.replace(self, **changes)
        return dataclasses.replace(new, **_derived_flags(new, fallback=self))

    def with_flow_speed(self, speed: float) -> TubeSystem:
        """Copy with a constant inflow speed (m/s), keeping the structure."""
        return dataclasses.replace(self, inflow=Inflow.constant_speed(speed))


def _derived_flags(sys: TubeSystem, fallback: TubeSystem | None = None) -> dict:
    """The structure flags that follow from the values of ``sys``; those that cannot be
    decided (traced values) are taken from ``fallback``."""
    def concrete(*xs):
        try:
            return [float(np.asarray(x)) for x in xs]
        except (jax.errors.TracerArrayConversionError, jax.errors.ConcretizationTypeError,
                TypeError):
            return None

    out = {}
    tube = sys.tube
    fl = concrete(tube.fluid_density, tube.area_law.A0)
    if fl is not None:
        out["has_fluid"] = fl[0] > 0 and fl[1] > 0
        try:
            out["area_uses_curvature"] = out["has_fluid"] and _uses_curvature(tube.area_law)
        except (jax.errors.TracerArrayConversionError, jax.errors.ConcretizationTypeError):
            pass
    kv = concrete(sys.kv_bending, sys.kv_shear, sys.drag, sys.drag_rotational)
    if kv is not None:
        out["has_kv"] = kv[0] > 0 or kv[1] > 0
        out["nonconservative"] = any(v > 0 for v in kv) or len(sys.loads) > 0 \
            or sys.inflow is not None
        out["has_torques"] = out["has_kv"] or kv[3] > 0 or _has_moments(sys.loads)
    if fallback is not None:
        try:
            out["axisymmetric"] = _axisymmetric(tube)
        except (jax.errors.TracerArrayConversionError, jax.errors.ConcretizationTypeError):
            pass
        for k in ("has_fluid", "area_uses_curvature", "has_kv", "nonconservative",
                  "axisymmetric", "has_torques"):
            out.setdefault(k, getattr(fallback, k))
    return out


def _has_moments(loads) -> bool:
    return any(ld.kind == "moment" for ld in loads)


def _axisymmetric(tube: Tube) -> bool:
    """J₂ = J₃ (every circular section): the explicit drift is then the exact free-rigid-body
    flow and skips its T₃ correction (explicit.py). False — the general drift, correct for
    any J — when the inertia is not concrete (traced)."""
    try:
        J = np.asarray(tube.rotary_inertia)
    except jax.errors.TracerArrayConversionError:
        return False
    return bool(J[1] == J[2])


def _uses_curvature(law) -> bool:
    if isinstance(law, ConstantArea):
        return False
    if isinstance(law, StrainArea | ExponentialArea):
        return float(law.a_curvature) != 0.0
    if isinstance(law, CustomArea):
        return True
    return True


def tube_system(
    tube: Tube,
    length: float,
    n_elements: int,
    *,
    left: End | str = "clamped",
    right: End | str = "free",
    topology: str = "open",
    inflow: Inflow | None = None,
    outlet_pressure: float = 0.0,
    gravity=None,
    kelvin_voigt: float | tuple[float, float] = 0.0,
    drag: float = 0.0,
    drag_rotational: float = 0.0,
    loads=(),
    lumped_mass: bool = False,
    period_vector=None,
) -> TubeSystem:
    """Validated constructor of :class:`TubeSystem` (all values SI; see its table).

    ``kelvin_voigt`` is one retardation time α (s) for all strains or a pair
    (α_bending/torsion, α_shear/axial). ``lumped_mass`` samples the kinetic densities at the
    nodes (diagonal mass, needed by :class:`~flexitube.dynamics.explicit.ExplicitVerlet`)
    instead of the consistent two-point Gauss rule. ``period_vector`` (m, periodic tubes only):
    node N = node 0 + period_vector; default ``length``·e_x (|period_vector| ≠ ``length``
    makes the straight reference state stretched or compressed). The reference configuration
    is straight along +x (open), along the period vector (periodic) or a circle in the x–y
    plane (ring); clamped ends keep the reference frame unless ``End.frame`` is given.
    """
    if not isinstance(tube, Tube):
        raise ParameterError("tube", "must be a flexitube.Tube", type(tube).__name__)
    if not (isinstance(n_elements, int | np.integer) and n_elements >= 2):
        raise ParameterError("n_elements", "must be an integer >= 2", n_elements)
    n_elements = int(n_elements)
    length = float(length)
    if not length > 0:
        raise ParameterError("length", "must be > 0 m", length)
    if topology not in ("open", "periodic", "ring"):
        raise ParameterError("topology", "must be 'open', 'periodic' or 'ring'", topology)
    left, right = _end(left, "left"), _end(right, "right")
    has_fluid = float(tube.fluid_density) > 0 and float(tube.area_law.A0) > 0
    curv = has_fluid and _uses_curvature(tube.area_law)
    if topology != "open":
        left, right = Free(), Free()
        if inflow is not None:
            raise ParameterError("inflow", "must be None for periodic/ring tubes (the flux is "
                                 "set by the initial state)", inflow)
        nc = n_elements
        if curv and nc % 2:
            raise ParameterError("n_elements", "must be even for a cyclic tube whose area "
                                 "depends on curvature", n_elements)
        if (nc // (2 if curv else 1)) < 3:
            raise ParameterError("n_elements", "too small for a cyclic tube (>= 6)", n_elements)
    if inflow is not None:
        if not isinstance(inflow, Inflow):
            raise ParameterError("inflow", "must be an Inflow or None", inflow)
        if not has_fluid:
            raise ParameterError("inflow", "needs a tube with fluid_density > 0 and A0 > 0",
                                 inflow)
    g = jnp.zeros(3) if gravity is None else jnp.asarray(gravity, dtype=float)
    if g.shape != (3,):
        raise ParameterError("gravity", "must be a 3-vector (m/s^2)", gravity)
    kv = (kelvin_voigt, kelvin_voigt) if np.ndim(kelvin_voigt) == 0 else tuple(kelvin_voigt)
    for name, v in (("kelvin_voigt", kv[0]), ("kelvin_voigt", kv[1]), ("drag", drag),
                    ("drag_rotational", drag_rotational)):
        if not float(v) >= 0:
            raise ParameterError(name, "must be >= 0", v)
    if period_vector is None:
        period = jnp.array([length, 0.0, 0.0])
    else:
        if topology != "periodic":
            raise ParameterError("period_vector", "only for topology='periodic'",
                                 period_vector)
        period = jnp.asarray(period_vector, dtype=float)
        if period.shape != (3,) or not float(jnp.linalg.norm(period)) > 0:
            raise ParameterError("period_vector", "must be a non-zero 3-vector (m)",
                                 period_vector)
    loads = tuple(loads)
    for ld in loads:
        if not isinstance(ld, PointLoad):
            raise ParameterError("loads", "must be PointLoad objects", ld)
        n = n_elements + (0 if topology != "open" else 1) if ld.kind == "force" else n_elements
        if not -n <= ld.index < n:
            raise ParameterError("loads", f"index must be in [-{n}, {n})", ld.index)
    ident = (1.0, 0.0, 0.0, 0.0)
    return TubeSystem(
        tube=tube,
        length=length,
        n_elements=n_elements,
        topology=topology,
        left=left,
        right=right,
        inflow=inflow,
        outlet_pressure=float(outlet_pressure),
        gravity=g,
        kv_bending=float(kv[0]),
        kv_shear=float(kv[1]),
        drag=float(drag),
        drag_rotational=float(drag_rotational),
        loads=loads,
        frame_left=jnp.asarray(left.frame or ident, dtype=float),
        frame_right=jnp.asarray(right.frame or ident, dtype=float),
        load_factor=1.0,
        inflow_factor=1.0,
        period=period,
        has_fluid=bool(has_fluid),
        area_uses_curvature=bool(curv),
        open_flow=inflow is not None,
        has_kv=bool(float(kv[0]) > 0 or float(kv[1]) > 0),
        nonconservative=bool(float(kv[0]) > 0 or float(kv[1]) > 0 or float(drag) > 0
                             or float(drag_rotational) > 0 or len(loads) > 0
                             or inflow is not None),
        lumped_mass=bool(lumped_mass),
        axisymmetric=_axisymmetric(tube),
        has_torques=bool(float(kv[0]) > 0 or float(kv[1]) > 0 or float(drag_rotational) > 0
                         or _has_moments(loads)),
    )
