"""Where travelling waves exist in parameter space (docs/theory/waves.md §4).

:func:`scan` evaluates any family function on a grid of two parameters and records whether a
wave exists and one derived value (by default the load P). The helpers give the curves that
bound the regions: characteristic speeds of the straight tube (bending, shear, axial; the
axial one with the fluid pumped by a_Γ, model.md (L1)), the curve where the effective bending
stiffness K − Jc² − 2A0 a_κ p0 changes sign (family (b): beyond it compressive waves exist only
because the area depends on curvature), the amplitude at which an elastica wave of a tube of
finite radius first touches itself, and, for family (c), the largest wave speed of a branch by
continuation (:func:`speed_limit`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from flexitube.waves.common import reference_pressure, wave_constants
from flexitube.waves.profile import NoWaveError

# ------------------------------------------------------------------------------ map object


@dataclasses.dataclass(frozen=True)
class ExistenceMap:
    """A 2D existence map: ``status[i, j]`` (1 exists, 0 not) at (y_values[i], x_values[j]).

    ``value`` holds the derived quantity ``value_name`` (unit ``value_unit``; NaN where no wave),
    ``curves`` maps a label to (x, y) arrays of bounding curves, ``fixed`` the other
    parameters, ``reasons`` one message per failed cell (the NoWaveError text).
    """

    family: str
    x_name: str
    x_unit: str
    x_values: np.ndarray
    y_name: str
    y_unit: str
    y_values: np.ndarray
    status: np.ndarray
    value: np.ndarray
    value_name: str
    value_unit: str
    fixed: dict
    curves: dict = dataclasses.field(default_factory=dict)
    reasons: dict = dataclasses.field(default_factory=dict)

    def to_xarray(self):
        """The map as an :class:`xarray.Dataset` (dims y_name, x_name; units in attrs)."""
        import json

        import xarray as xr

        from flexitube.waves.profile import _jsonable

        ds = xr.Dataset(
            {
                "status": (
                    (self.y_name, self.x_name),
                    self.status.astype("i1"),
                    {"long_name": "1 where a wave exists"},
                ),
                self.value_name: (
                    (self.y_name, self.x_name),
                    self.value,
                    {"units": self.value_unit},
                ),
            },
            coords={
                self.x_name: (self.x_name, self.x_values, {"units": self.x_unit}),
                self.y_name: (self.y_name, self.y_values, {"units": self.y_unit}),
            },
            attrs={"family": self.family, "fixed_json": json.dumps(_jsonable(self.fixed))},
        )
        return ds


_UNITS = {
    "speed": "m/s",
    "flow_speed": "m/s",
    "pressure": "Pa",
    "amplitude": "rad",
    "wavelength": "m",
    "load": "N",
    "length": "m",
    "a_stretch": "1",
    "a_curvature": "m2",
    "volume": "m3",
    "stretch": "1",
}


def scan(
    family_fn,
    tube_fn,
    x_name: str,
    x_values,
    y_name: str,
    y_values,
    *,
    value: str = "load",
    family: str = "",
    **fixed,
) -> ExistenceMap:
    """Evaluate ``family_fn(tube, **params)`` on the grid (x_values × y_values).

    ``tube_fn(params) -> Tube`` builds the tube for each cell (so cross-section coefficients
    can be axes: pass a_stretch / a_curvature in the grid and read them in ``tube_fn``);
    ``fixed`` are the other keyword arguments. ``value`` names an entry of the wave's
    ``parameters`` recorded in the map. Cells where ``family_fn`` raises
    :class:`NoWaveError` are marked 0.
    """
    xs, ys = np.asarray(x_values, float), np.asarray(y_values, float)
    status = np.zeros((ys.size, xs.size), dtype=np.int8)
    val = np.full((ys.size, xs.size), np.nan)
    reasons = {}
    tube_keys = {"a_stretch", "a_curvature"}
    for i, yv in enumerate(ys):
        for j, xv in enumerate(xs):
            params = dict(fixed)
            params[x_name], params[y_name] = float(xv), float(yv)
            tube = tube_fn(params)
            kw = {key: v for key, v in params.items() if key not in tube_keys}
            try:
                w = family_fn(tube, **kw)
            except NoWaveError as exc:
                reasons[(i, j)] = str(exc)
                continue
            status[i, j] = 1
            val[i, j] = float(w.parameters.get(value, np.nan))
    return ExistenceMap(
        family,
        x_name,
        _UNITS.get(x_name, ""),
        xs,
        y_name,
        _UNITS.get(y_name, ""),
        ys,
        status,
        val,
        value,
        _UNITS.get(value, ""),
        dict(fixed),
        {},
        reasons,
    )


# ------------------------------------------------------------------------ bounding curves


def linear_characteristic_speeds(tube, flow_speed: float, pressure: float = 0.0) -> dict:
    """Characteristic speeds (m/s) of the *unstretched* straight tube, closed forms of §4.

    With M = ρA0, w0 = u0 − c, P_eff = A0(1 + a_Γ)p0 and first-order area coefficients:
    bending K − Jc² − 2A0a_κp0 = 0; shear m_t c² + M w0² = k'GA − P_eff (model.md §4.4);
    axial m_t c² + M a_Γ² w0² = EA − 2A0 a_Γ p0 (model.md (L1) with ω = ck). These are the
    speeds of small disturbances of a tube at rest; a travelling wave instead lives on a tube
    stretched by its own sliding tension (see :func:`characteristic_speeds`).
    """
    from flexitube.model.cross_section import area_coefficients

    A0, aG, aK = area_coefficients(tube.area_law)
    M = float(tube.fluid_density) * A0
    mt = float(tube.mass_per_length)
    K, J = float(tube.bending_stiffness[2]), float(tube.rotary_inertia[2])
    EA, GA = float(tube.shear_stiffness[0]), float(tube.shear_stiffness[1])
    u0, p0 = float(flow_speed), float(pressure)
    out = {}
    kb = K - 2 * A0 * aK * p0
    out["bending"] = [] if J == 0 or kb <= 0 else [-math.sqrt(kb / J), math.sqrt(kb / J)]

    def quad_roots(m_wall, m_fl, stiff):
        # m_wall c² + m_fl (u0 − c)² − stiff = 0
        a = m_wall + m_fl
        b = -2 * m_fl * u0
        c = m_fl * u0 * u0 - stiff
        disc = b * b - 4 * a * c
        if a == 0 or disc < 0:
            return []
        r = math.sqrt(disc)
        return sorted([(-b - r) / (2 * a), (-b + r) / (2 * a)])

    out["shear"] = quad_roots(mt, M, GA - A0 * (1 + aG) * p0)
    out["axial"] = quad_roots(mt, M * aG * aG, EA - 2 * A0 * aG * p0)
    return out


def straight_state(
    tube,
    speed: float,
    flow_speed: float = 0.0,
    pressure: float = 0.0,
    load: float = 0.0,
    guess=None,
):
    """The straight sliding state of a wave: stretch Γ1 and the strain Hessian's diagonal.

    Solves the axial force integral n₁(Γ1) − T Γ1 = −P at κ = 0 (the tube is stretched by its
    sliding tension T = m_t c² + ρ m0²/Q minus the load P, N; Newton from ``guess`` =
    (Γ1, Γ2)), then returns (Γ1, d_bend (N m²), d_axial (N), d_shear (N)): the diagonal of
    ∂(residual)/∂(κ, Γ1, Γ2) (waves.md (2.10)). A zero of d_• is a characteristic speed of
    the straight state. Returns NaNs where the axial balance has no solution with Γ1 > 0.
    """
    import jax.numpy as jnp

    from flexitube.waves.planar import strain_hessian, turning_state

    k = wave_constants(tube, speed, flow_speed, pressure)
    Nc = np.array([-float(load), 0.0])
    try:
        mm, a = turning_state(tube, k, Nc, 0.0, False, guess=guess)
    except NoWaveError:
        return (math.nan,) * 4
    H = np.asarray(strain_hessian(tube, k, jnp.asarray(Nc), 0.0, mm, jnp.asarray(a), False))
    from flexitube.waves.reduced import tube_volume_density

    Q = float(tube_volume_density(tube, jnp.zeros(3), jnp.array([a[1], a[2], 0.0])))
    if not (np.all(np.isfinite(H)) and a[1] > 0 and Q > 0):
        return (math.nan,) * 4
    return float(a[1]), float(H[0, 0]), float(H[1, 1]), float(H[2, 2])


def characteristic_speeds(
    tube,
    flow_speed: float = 0.0,
    pressure: float = 0.0,
    *,
    load: float = 0.0,
    c_max: float = 100.0,
    n: int = 201,
) -> dict:
    """Wave speeds c ∈ [−c_max, c_max] (m/s) where the straight sliding state is singular.

    The straight state of :func:`straight_state` (stretched by the sliding tension) is
    followed from c = 0 towards ±c_max with warm starts; the speeds where d_bend, d_axial or
    d_shear change sign are refined by bisection. Where the axial balance stops having a
    solution (the stretch diverges as T → EA) the march ends and that speed is reported as
    "axial". Returns {"bending": [...], "axial": [...], "shear": [...]} (sorted).
    """
    out = {"bending": [], "axial": [], "shear": []}
    names = {1: "bending", 2: "axial", 3: "shear"}
    for direction in (+1.0, -1.0):
        cs = direction * np.linspace(0.0, c_max, int(n))
        g = np.array([1.0, 0.0])
        prev = straight_state(tube, cs[0], flow_speed, pressure, load, g)
        c_prev = cs[0]
        for c in cs[1:]:
            cur = straight_state(tube, c, flow_speed, pressure, load, g)
            if not math.isfinite(cur[0]):
                lo, hi = c_prev, c  # bisect the end of the straight branch
                for _ in range(40):
                    mid = 0.5 * (lo + hi)
                    st = straight_state(tube, mid, flow_speed, pressure, load, g)
                    if math.isfinite(st[0]):
                        lo, g = mid, np.array([st[0], 0.0])
                    else:
                        hi = mid
                out["axial"].append(float(0.5 * (lo + hi)))
                break
            for col, name in names.items():
                if prev[col] * cur[col] < 0:
                    lo, hi, flo = c_prev, c, prev[col]
                    for _ in range(50):
                        mid = 0.5 * (lo + hi)
                        fm = straight_state(tube, mid, flow_speed, pressure, load, g)[col]
                        if fm * flo > 0:
                            lo, flo = mid, fm
                        else:
                            hi = mid
                    out[name].append(float(0.5 * (lo + hi)))
            prev, c_prev, g = cur, c, np.array([cur[0], 0.0])
    return {key: sorted(v) for key, v in out.items()}


def stiffness_sign_curve(tube, speeds, flow_speed: float = 0.0) -> np.ndarray:
    """Pressure p0 (Pa) at which K − Jc² − 2A0 a_κ p0 = 0, for each speed c (m/s) (§4.2).

    On one side of this curve family-(b) waves under compression exist only because a_κ ≠ 0
    (with a_κ = 0 the sign of the load is set by K − Jc² alone). NaN where a_κ = 0.
    """
    from flexitube.model.cross_section import area_coefficients

    A0, _, aK = area_coefficients(tube.area_law)
    K, J = float(tube.bending_stiffness[2]), float(tube.rotary_inertia[2])
    c = np.asarray(speeds, float)
    if aK == 0:
        return np.full_like(c, np.nan)
    return (K - J * c * c) / (2 * A0 * aK)


def _lobe_gap(theta_max: float, n: int = 20001) -> float:
    """min over height of x_rise(y) + D − x_fall(y) for the unit elastica (ω_p = 1)."""
    from scipy.special import ellipk

    from flexitube.waves.elastica import elastica_closed_form

    mod = math.sin(theta_max / 2)
    L = 4 * ellipk(mod * mod)
    xi = np.linspace(0, L, n)
    _, x, y, _ = elastica_closed_form(xi, mod, 1.0)
    i = int(np.argmax(y))
    yr, xr = y[: i + 1], x[: i + 1]  # rising half (θ ≥ 0): y increases monotonically
    yf, xf = y[i:][::-1], x[i:][::-1]  # falling half, reordered by increasing y
    ys = np.linspace(0.05 * y[i], 0.9999 * y[i], 4000)
    return float(np.min(np.interp(ys, yr, xr) + x[-1] - np.interp(ys, yf, xf)))


def self_intersection_amplitude() -> float:
    """Amplitude (rad) beyond which the periodic elastica (zero thickness) crosses itself.

    Adjacent lobes (falling half of one period, rising half of the next, shifted by the
    spatial period D) first touch at θ_max ≈ 2.0515 rad (117.5°), before the figure-eight
    (130.7°, D = 0). Scale invariant; found by Brent's method on the lobe gap.
    """
    from scipy.optimize import brentq

    return float(brentq(_lobe_gap, 1.9, 2.2, xtol=1e-10))


def self_contact_amplitude(wavelength: float, tube_radius: float, tol: float = 1e-6) -> float:
    """Smallest amplitude θ_max (rad) at which an elastica wave of ξ-period Λ (m) touches itself.

    Geometry only (family (a) shapes): the centre line over three periods is sampled from
    the closed form and the tube (outer radius ``tube_radius``, m) is in contact when two
    points more than 2π·radius apart along the tube come closer than 2·radius. Returns the
    figure-eight amplitude if contact only happens there; bisection to ``tol`` rad.
    """
    from scipy.special import ellipk

    from flexitube.waves.elastica import FIGURE_EIGHT_AMPLITUDE, elastica_closed_form

    def touches(th):
        mod = math.sin(th / 2)
        omega = 4 * ellipk(mod * mod) / wavelength
        xi = np.linspace(0, 3 * wavelength, 1500)
        _, x, y, _ = elastica_closed_form(xi, mod, omega)
        P = np.stack([x, y], axis=1)
        d = np.linalg.norm(P[:, None] - P[None], axis=-1)
        sep = np.abs(xi[:, None] - xi[None])
        return bool(np.any(d[sep > 2 * math.pi * tube_radius] < 2 * tube_radius))

    lo, hi = 1e-3, FIGURE_EIGHT_AMPLITUDE
    if not touches(hi):
        return hi
    if touches(lo):
        return lo
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if touches(mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def speed_limit(
    tube,
    *,
    amplitude: float,
    wavelength: float,
    flow_speed: float = 0.0,
    pressure: float = 0.0,
    start: float = 0.0,
    step: float = 1.0,
    c_max: float = 200.0,
    tol: float = 1e-3,
    rtol: float = 1e-10,
) -> tuple[float, str]:
    """Largest wave speed (m/s) reached by continuation of family (c) from c = ``start``.

    Marches c upward in steps ``step`` (m/s) until no wave exists, then bisects to relative
    accuracy ``tol``. Returns (c_limit, reason at the first failure); c_max if never failed.
    """
    from flexitube.waves.shooting import continuation

    vals = np.arange(start, c_max + step, step)
    br = continuation(
        tube,
        "speed",
        vals,
        locate_end=True,
        end_tol=tol,
        amplitude=amplitude,
        wavelength=wavelength,
        flow_speed=flow_speed,
        pressure=pressure,
        rtol=rtol,
        tol=1e-10,
    )
    if br.stopped_at is None:
        return float(c_max), "completed"
    if br.limit is None:
        return float(start), br.reason
    return float(br.limit), br.reason


def flow_regime(tube, speed: float, flow_speed: float, pressure: float) -> dict:
    """Derived flow quantities of a wave: m0 (m³/s), P_B (Pa), relative speed w0 (m/s), p0."""
    k = wave_constants(tube, speed, flow_speed, pressure)
    return dict(m0=k.m0, PB=k.PB, w0=flow_speed - speed, p0=reference_pressure(tube, k))
