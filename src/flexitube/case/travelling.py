"""Exact travelling waves in case files: ``initial.shape = "wave"`` with an exact ``[wave]``.

* :func:`exact_wave` -- the wave of ``flexitube.waves`` the case asks for (family, speed c,
  amplitude θ_max, pressure p0; the reference length L/n of one wave from ``tube.length``
  and ``initial.wavenumber``; the flow speed u0 from ``fluid.speed``);
* :func:`wave_state` -- the simulator's initial state sampled from it
  (:func:`flexitube.waves.initial_state.sample_wave`: positions, frames, velocities −cΛΓ,
  angular velocities −cΩ, and the mean fluid flux);
* :func:`measure` -- what the run did with it: the translation speed measured from the saved
  positions and the shape error against the exact profile r(s, t) = R(s − ct)
  (:func:`flexitube.waves.initial_state.shape_error`), reported in the run summary.

Everything is in the simulator's frame (the wave bends in its x–y plane, i.e. in the plane of
``initial.direction`` and ``initial.normal``); results files are in the laboratory frame and
are mapped back by :class:`flexitube.case.build.Placement`. Theory: docs/theory/waves.md §1, §5.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from flexitube.case.case import Case
from flexitube.errors import ParameterError

#: names of the parameters of flexitube.waves → the case key to change
_KEYS = {
    "speed": "wave.speed",
    "amplitude": "wave.amplitude",
    "pressure": "wave.pressure",
    "flow_speed": "fluid.speed",
    "wavelength": "initial.wavenumber",
    "length": "tube.length",
    "load": "wave.speed",
    "area_law": "cross_section.law",
    "volume": "wave.pressure",
}


def _case_error(exc: ParameterError) -> ParameterError:
    """A waves-module error (or NoWaveError) renamed to the case key that controls it."""
    from flexitube.waves import NoWaveError

    key = _KEYS.get(exc.name, f"wave.{exc.name}")
    prefix = "no such wave: " if isinstance(exc, NoWaveError) else ""
    return ParameterError(key, prefix + exc.allowed, exc.got)


_CACHE: dict[str, object] = {}  # the last few waves: solving one takes seconds


def exact_wave(case: Case):
    """The exact travelling wave of ``case`` (a ``PlanarWave`` or ``UniformWave``, SI).

    ``wave.family``: "elastica" (:func:`~flexitube.waves.elastica_wave`), "quadrature"
    (:func:`~flexitube.waves.quadrature_wave`), "general" (:func:`~flexitube.waves.general_wave`;
    without ``wave.amplitude``: :func:`~flexitube.waves.shooting.box_wave`, the wave whose
    spatial period equals its reference length L/n) or "ring"
    (:func:`~flexitube.waves.ring_wave` of reference length L). The tube is the case's
    (:meth:`Case.tube_model`), the flow speed u0 = ``fluid.speed`` (m/s) and the pressure
    p0 = ``wave.pressure`` (Pa). Raises :class:`ParameterError` naming the case key when no
    such wave exists. The last few waves are kept (keyed by the case's physics), so a check,
    a run and its analysis solve for a wave once.
    """
    w = case.wave
    if case.initial.shape != "wave" or w.family == "linear":
        raise ParameterError("wave.family", 'an exact family with initial.shape = "wave"',
                             w.family)
    key = case.model_dump_json(include={"tube", "fluid", "cross_section", "boundary",
                                        "initial", "wave"})
    if case.cross_section.law == "custom":  # the law's file is relative to the case file
        key += str(case.base_dir.resolve())
    if key not in _CACHE:
        if len(_CACHE) >= 4:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = _solve(case)
    return _CACHE[key]


def _solve(case: Case):
    from flexitube import waves

    w = case.wave
    tube = case.tube_model()
    L = case.tube.length
    n = case.initial.wavenumber
    u0 = case.fluid.inflow_value()
    try:
        if w.family == "ring":
            return waves.ring_wave(tube, length=L, speed=w.speed or 0.0, flow_speed=u0,
                                   pressure=w.pressure)
        if w.family == "general" and w.amplitude is None:
            from flexitube.waves.shooting import box_wave

            return box_wave(tube, speed=w.speed, domain_length=L, n_waves=n, flow_speed=u0,
                            pressure=w.pressure)
        make = {"elastica": waves.elastica_wave, "quadrature": waves.quadrature_wave,
                "general": waves.general_wave}[w.family]
        return make(tube, speed=w.speed, amplitude=w.amplitude, wavelength=L / n,
                    flow_speed=u0, pressure=w.pressure)
    except ParameterError as exc:
        raise _case_error(exc) from None


def describe(case: Case, wave) -> str:
    """One line about the exact wave of ``case`` (family, c, θ_max, load, periods; SI)."""
    p = wave.parameters
    c = float(wave.constants.c)
    if case.wave.family == "ring":
        return (f"exact ring (family d): c = {c:.4g} m/s, stretch {p['stretch']:.6g}, radius "
                f"{p['radius']:.4g} m, rotating at {p['angular_velocity']:.4g} rad/s")
    letter = {"elastica": "a", "quadrature": "b", "general": "c"}[case.wave.family]
    T = wave.wavelength / abs(c) if c else math.inf
    fit = " (fits the periodic tube)" if case.wave.amplitude is None else ""
    return (f"exact {case.wave.family} wave (family {letter}){fit}: c = {c:.4g} m/s, "
            f"θ_max = {p['amplitude']:.4g} rad, load P = {p['load']:.4g} N, reference period "
            f"{wave.wavelength:.4g} m, spatial period {float(wave.shift[0]):.4g} m, "
            f"period in time {T:.4g} s")


def period_vector(case: Case, wave) -> np.ndarray:
    """R(L) − R(0) of the sampled wave over the whole tube (m, simulator frame)."""
    if case.wave.family == "ring":
        return np.zeros(3)
    D = np.zeros(3)
    D[:2] = np.asarray(wave.shift, dtype=float)[:2]
    return case.initial.wavenumber * D


def periodic_system_kwargs(case: Case, wave) -> dict:
    """Extra keyword arguments of :func:`flexitube.dynamics.tube_system` for this wave: on a
    periodic tube, the wave's own period vector R(L) − R(0) (m), so that every wave fits
    (inextensible waves are shorter in space than along the tube); nothing for a ring."""
    if case.boundary.topology != "periodic":
        return {}
    return {"period_vector": tuple(period_vector(case, wave).tolist())}


def wave_state(case: Case, sys, wave):
    """The initial :class:`~flexitube.dynamics.state.State` sampled from ``wave``.

    ``sys`` is the case's :class:`~flexitube.dynamics.system.TubeSystem` (N elements, periodic
    or ring). Node positions R(s_i) − R(0) (so node 0 is at the simulator's origin), element
    frames Λ(s_e), node velocities −cΛΓ(s_i), body angular velocities −cΩ(s_e), and the mean
    fluid flux of the wave (``flow_speed`` = mean flux / A0, m/s).
    """
    from flexitube.dynamics.state import initial_state as make_state
    from flexitube.waves.initial_state import sample_wave

    topology = sys.topology
    n_waves = 1 if case.wave.family == "ring" else case.initial.wavenumber
    st = sample_wave(wave, sys.n_elements, n_waves=n_waves, topology=topology)
    L = case.tube.length
    if abs(st.length - L) > 1e-8 * L:  # the waves module failed to hit the wavelength
        raise ParameterError("initial.wavenumber", f"the wave's length {st.length:.9g} m "
                             f"differs from tube.length ({L:g} m)", case.initial.wavenumber)
    if topology == "periodic":
        D = np.asarray(sys.period_vector, dtype=float)
        if np.linalg.norm(st.period_vector - D) > 1e-8 * L:
            raise ParameterError("wave.family", "the wave's period vector "
                                 f"{st.period_vector.tolist()} m differs from the periodic "
                                 f"tube's {D.tolist()} m", case.wave.family)
    kwargs = {}
    if sys.has_fluid:
        kwargs["flow_speed"] = st.flow_speed
    return make_state(sys, position=st.position - st.position[0], quaternion=st.quaternion,
                      velocity=st.velocity, angular_velocity=st.angular_velocity, **kwargs)


# ---------------------------------------------------------------------------------------------
# what the run did with the wave


class _Centreline:
    """R(ξ) − R(0) of a periodic wave by a periodic cubic spline of R(ξ) − ξD/Λ on 1024
    points per wavelength (interpolation error ~ (Λ/1024)⁴ R'''' ≪ 1e-9 Λ); m."""

    def __init__(self, wave, n: int = 1024):
        from scipy.interpolate import CubicSpline

        from flexitube.waves.initial_state import exact_positions

        lam = float(wave.wavelength)
        xi = np.linspace(0.0, lam, n + 1)
        R = exact_positions(wave, xi, 0.0)
        R = R - R[0]
        self.D = R[-1].copy()
        P = R - (xi / lam)[:, None] * self.D[None]
        P[-1] = P[0]
        self.lam = lam
        self.spline = CubicSpline(xi, P, axis=0, bc_type="periodic")

    def __call__(self, xi):
        xi = np.asarray(xi, dtype=float)
        return self.spline(xi) + (xi / self.lam)[:, None] * self.D[None]


@dataclasses.dataclass(frozen=True)
class WaveMeasurement:
    """What a run did with an exact wave (SI).

    ``speed`` c of the exact wave (m/s); ``measured_speed`` (m/s; None when the saved states
    are too sparse to follow the wave), the least-squares slope of the shift δ(t) that best
    fits the simulated node positions r_i(t) ≈ R(s_i − δ); ``shape_error`` =
    max_i |r_i − R(s_i − ct)| / Λ at the last saved time ``time`` (s) (relative to the reference
    wavelength Λ, :func:`flexitube.waves.initial_state.shape_error`); ``max_shape_error`` the
    largest such value over the saved states; ``kind`` "travelling" when the wave kept its
    shape (largest shape error < 5 % of Λ, measured speed within 5 % of c, or of Λ/T_run
    when c = 0), else None; ``frequency`` |c|/Λ (Hz, the rate at which the wave passes a
    material point); ``height`` half the lateral extent of the exact shape (m); ``message``
    one line.
    """

    family: str
    speed: float
    measured_speed: float | None
    shape_error: float
    max_shape_error: float
    time: float
    kind: str | None
    frequency: float
    height: float
    message: str

    def apply(self, summary):
        """The run's :class:`~flexitube.viz.motion.MotionSummary` with this measurement: a
        wave that kept its shape is summarised by it alone (the motion of one material
        point, sliding along the shape, says little), otherwise it is appended."""
        if self.kind is None or summary.kind == "failed":
            return dataclasses.replace(summary, message=f"{summary.message}; {self.message}")
        return dataclasses.replace(summary, kind=self.kind, frequency=self.frequency,
                                   amplitude=self.height, growth_rate=None,
                                   message=self.message)

    def attributes(self) -> dict:
        """Global attributes of the results file (NaN for values not measured)."""
        nan = float("nan")
        return {
            "wave_family": self.family,
            "wave_speed_m_s": self.speed,
            "wave_speed_measured_m_s": nan if self.measured_speed is None
            else self.measured_speed,
            "wave_shape_error": self.shape_error,
            "wave_shape_error_max": self.max_shape_error,
        }


def measure(case: Case, wave, time, position_sim, s_node, *, max_frames: int = 20000
            ) -> WaveMeasurement:
    """Translation speed and shape error of a simulated exact wave.

    ``time`` (n,) s, ``position_sim`` (n, nodes, 3) m in the simulator's frame with node 0 of
    the first state at the origin (as :func:`wave_state` places it), ``s_node`` (nodes,) m.
    The shift δ(t_k) minimises Σ_i |r_i(t_k) − [R(s_i − δ) − R(0)]|² near the previous shift
    plus c Δt (followed frame by frame, so saved states must be closer than Λ/(8|c|) in time);
    the measured speed is the slope of δ(t). See :class:`WaveMeasurement`.
    """
    from scipy.optimize import minimize_scalar

    from flexitube.waves.initial_state import exact_positions

    t = np.asarray(time, dtype=float)
    r = np.asarray(position_sim, dtype=float)
    s = np.asarray(s_node, dtype=float)
    c = float(wave.constants.c)
    lam = float(wave.wavelength)
    R0 = exact_positions(wave, np.array([0.0]), 0.0)[0]
    centre = _Centreline(wave)
    finite = np.all(np.isfinite(r), axis=(1, 2))
    n_ok = int(np.argmin(finite)) if not finite.all() else len(t)
    t, r = t[:n_ok], r[:n_ok]
    fam = case.wave.family
    if len(t) == 0:
        return WaveMeasurement(fam, c, None, math.nan, math.nan, math.nan, None, math.nan,
                               math.nan, "travelling wave: no finite saved state")
    if len(t) > max_frames:  # a long run: every k-th state (k as small as the budget allows)
        t, r = t[:: -(-len(t) // max_frames)], r[:: -(-len(t) // max_frames)]
    errors = np.array([np.max(np.linalg.norm(rk - centre(s - c * tk), axis=1)) / lam
                       for tk, rk in zip(t, r, strict=True)])
    final = exact_positions(wave, s, float(t[-1])) - R0
    shape_err = float(np.max(np.linalg.norm(r[-1] - final, axis=1)) / lam)
    measured = None
    dt = np.diff(t)
    if len(t) >= 2 and (c == 0 or np.max(dt) * abs(c) < lam / 8):
        shifts = [0.0]
        for k in range(1, len(t)):
            guess = shifts[-1] + c * dt[k - 1]

            def misfit(d, rk=r[k]):
                return float(np.sum((rk - centre(s - d)) ** 2))

            best = minimize_scalar(misfit, bounds=(guess - lam / 8, guess + lam / 8),
                                   method="bounded", options={"xatol": 1e-12 * lam})
            shifts.append(float(best.x))
        measured = float(np.polyfit(t, np.asarray(shifts), 1)[0])
    if measured is None:
        speed_text = ("speed not measured (saved states farther apart than an eighth of a "
                      "period)")
    elif c != 0:
        speed_text = (f"moving at {measured:.6g} m/s (exact c = {c:.6g} m/s, "
                      f"{100 * (measured - c) / c:+.2g} %)")
    else:
        speed_text = f"moving at {measured:.3g} m/s (exact c = 0)"
    max_err = max(float(np.max(errors)), shape_err)
    span = max(float(t[-1] - t[0]), 1e-300)
    speed_ok = measured is not None and abs(measured - c) < 0.05 * max(abs(c), lam / span)
    kept = max_err < 0.05 and speed_ok
    shape = centre(s)
    height = 0.5 * float(np.ptp(shape[:, 1]))
    message = (f"travelling wave ({fam}, exact): {'keeps its shape, ' if kept else ''}"
               f"{speed_text}; shape error {shape_err:.1e} of the wavelength at "
               f"t = {t[-1]:.4g} s")
    return WaveMeasurement(fam, c, measured, shape_err, max_err, float(t[-1]),
                           "travelling" if kept else None, abs(c) / lam, height, message)
