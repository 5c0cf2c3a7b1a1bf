"""The adapter from a :class:`~flexitube.case.Case` to the nonlinear simulator.

* :func:`system` -- the :class:`flexitube.dynamics.system.TubeSystem` (tube, grid, supports,
  inflow, outlet pressure, gravity, damping, point loads);
* :func:`initial_state` -- the initial :class:`~flexitube.dynamics.state.State` (reference
  shape, equilibrium or travelling wave, plus the perturbation);
* :func:`integrator` -- the time integrator and its time step;
* :func:`engine` -- all of it as a :class:`~flexitube.case.runner.Engine` for
  :func:`~flexitube.case.runner.run_case`;
* :func:`linear_modes`, :func:`critical_value` -- the case linearised about its equilibrium.

Frames. The simulator works in its own frame: the tube straight along +x from the origin
(a ring in the x–y plane, leaving the origin along +x and curving towards +y). A case places
the tube with ``initial.origin``, ``initial.direction`` and ``initial.normal``; with
R = [d, n, d × n] (columns, orthonormalised) a point is r_lab = origin + R r_sim. Vectors
given in the laboratory frame (gravity, point loads) are rotated into the simulator's frame
(Rᵀ v); saved positions, velocities, frames (quaternions q_R ⊗ q) and momenta are rotated
back, so results files are in the laboratory frame. Body-frame quantities (strains, ω) are
unchanged.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from flexitube.case.case import Case
from flexitube.case.runner import Engine
from flexitube.errors import ParameterError

# ---------------------------------------------------------------------------------------------
# placement: simulator frame → laboratory frame


@dataclasses.dataclass(frozen=True)
class Placement:
    """Rigid map r_lab = origin + R r_sim (origin in m, R orthonormal, det +1)."""

    origin: np.ndarray
    R: np.ndarray

    @classmethod
    def of(cls, case: Case) -> Placement:
        d = np.asarray(case.initial.direction, dtype=float)
        d /= np.linalg.norm(d)
        n = np.asarray(case.initial.normal, dtype=float)
        n = n - (n @ d) * d
        n /= np.linalg.norm(n)
        return cls(np.asarray(case.initial.origin, dtype=float),
                   np.stack([d, n, np.cross(d, n)], axis=1))

    @property
    def quaternion(self) -> np.ndarray:
        """Unit quaternion (w, x, y, z), w ≥ 0, of R (Shepperd's method)."""
        M = self.R
        tr = np.trace(M)
        i = int(np.argmax([tr, M[0, 0], M[1, 1], M[2, 2]]))
        if i == 0:
            w = 0.5 * math.sqrt(1 + tr)
            q = [w, (M[2, 1] - M[1, 2]) / (4 * w), (M[0, 2] - M[2, 0]) / (4 * w),
                 (M[1, 0] - M[0, 1]) / (4 * w)]
        else:
            j, k = (i % 3), (i + 1) % 3  # the other two axes, cyclic
            a = i - 1
            x = 0.5 * math.sqrt(1 + 2 * M[a, a] - tr)
            q = [0.0] * 4
            q[0] = (M[k, j] - M[j, k]) / (4 * x)
            q[1 + a] = x
            q[1 + j] = (M[j, a] + M[a, j]) / (4 * x)
            q[1 + k] = (M[k, a] + M[a, k]) / (4 * x)
        q = np.asarray(q)
        return q if q[0] >= 0 else -q

    def to_sim(self, v) -> np.ndarray:
        """A laboratory-frame vector in the simulator's frame (Rᵀ v)."""
        return self.R.T @ np.asarray(v, dtype=float)

    def frame_to_lab(self, frames: dict) -> dict:
        """Saved fields (leading time axis) from the simulator's frame to the laboratory's."""
        out = dict(frames)
        R = self.R
        if "position" in out:
            out["position"] = self.origin + np.asarray(out["position"]) @ R.T
        for name in ("velocity", "momentum_linear"):
            if name in out:
                out[name] = np.asarray(out[name]) @ R.T
        if "momentum_angular" in out:
            # L_lab about the lab origin = R L_sim + origin × (R p_sim)
            L = np.asarray(out["momentum_angular"]) @ R.T
            if "momentum_linear" in out:
                L = L + np.cross(self.origin, out["momentum_linear"])
            out["momentum_angular"] = L
        if "quaternion" in out:
            out["quaternion"] = _qmul(self.quaternion, np.asarray(out["quaternion"]))
        return out


def _qmul(p, q):
    """Hamilton product p ⊗ q of quaternions (w, x, y, z), broadcasting over q's leading axes."""
    pw, px, py, pz = p
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack([pw * qw - px * qx - py * qy - pz * qz,
                     pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw], axis=-1)


def _rotation_between(a, b):
    """Unit quaternions of the smallest rotations taking unit vectors a → b (rows)."""
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    c = 1.0 + np.sum(a * b, axis=-1)
    q = np.concatenate([c[..., None], np.cross(a, b)], axis=-1)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


# ---------------------------------------------------------------------------------------------
# the system


def _inflow(case: Case):
    """The case's :class:`~flexitube.dynamics.system.Inflow`: constant, ramp, or a table
    (times and values as data, so cases differing only in numbers share compiled code)."""
    from flexitube.dynamics.system import Inflow

    f = case.fluid
    quantity = "flux" if f.flux is not None else "speed"
    value = f.flux if f.flux is not None else (0.0 if f.speed is None else f.speed)
    ramp = f.ramp_time
    if isinstance(value, float):
        if ramp == 0:
            return (Inflow.constant_flux(value) if quantity == "flux"
                    else Inflow.constant_speed(value))
        if quantity == "speed":
            return Inflow.ramp(value, ramp)
        return Inflow.table([0.0], [value], quantity=quantity, ramp_time=ramp)
    return Inflow.table([row[0] for row in value], [row[1] for row in value],
                        quantity=quantity, ramp_time=ramp)


def _point_loads(case: Case, place: Placement, n_elements: int):
    """Point forces and moments in the simulator's frame; their time windows are data."""
    from flexitube.dynamics.system import point_force, point_moment

    L = case.tube.length
    loads = []
    for p in case.loads.point:
        s = L if p.s is None else p.s
        node = int(round(s / L * n_elements))
        element = min(int(s / L * n_elements), n_elements - 1)
        if case.boundary.topology != "open":
            node %= n_elements
        window = {"start": p.start, "stop": p.stop, "ramp_time": p.ramp_time}
        # both entries even when zero: systems that differ only in a load's value then share
        # their compiled code (critical-value searches vary it)
        loads.append(point_force(node, tuple(place.to_sim(p.force).tolist()), **window))
        loads.append(point_moment(element, tuple(place.to_sim(p.moment).tolist()), **window))
    return tuple(loads)


def system(case: Case, *, elements: int | None = None, wave=None):
    """The simulator's :class:`~flexitube.dynamics.system.TubeSystem` for ``case`` (SI).

    ``elements`` overrides ``discretisation.elements``. Gravity and point loads are rotated
    into the simulator's frame (module docstring). ``wave``: the case's exact travelling wave
    (:func:`flexitube.case.travelling.exact_wave`), whose period the periodic tube must have.
    """
    from flexitube.dynamics import tube_system

    extra = {}
    if wave is not None:
        from flexitube.case.travelling import periodic_system_kwargs

        extra = periodic_system_kwargs(case, wave)

    place = Placement.of(case)
    N = elements or case.discretisation.elements
    b = case.boundary
    has_fluid = case.fluid.density > 0 and case.tube.area0() > 0
    inflow = _inflow(case) if (has_fluid and b.topology == "open" and b.flow == "through") \
        else None
    return tube_system(
        case.tube_model(),
        case.tube.length,
        N,
        left=b.start,
        right=b.end,
        topology=b.topology,
        inflow=inflow,
        outlet_pressure=case.fluid.outlet_pressure,
        gravity=place.to_sim(case.loads.gravity),
        kelvin_voigt=case.loads.kelvin_voigt,
        drag=case.loads.external_damping,
        loads=_point_loads(case, place, N),
        # the explicit integrator needs a diagonal (lumped) mass matrix
        lumped_mass=case.integrator.method == "explicit",
        **extra,
    )


# ---------------------------------------------------------------------------------------------
# the initial state


def _shape(case: Case, s: np.ndarray) -> np.ndarray:
    """Perturbation shape (max |·| = 1) along the arc length s (m), by the supports."""
    L = case.tube.length
    x = s / L
    b = case.boundary
    n = case.initial.wavenumber
    if b.topology != "open":
        return np.sin(2 * np.pi * n * x)
    start_free, end_free = b.start == "free", b.end == "free"
    if end_free and not start_free:
        return x**2
    if start_free and not end_free:
        return (1 - x) ** 2
    return np.sin(np.pi * x)


def _lateral(case: Case, sys, r: np.ndarray) -> np.ndarray:
    """Unit lateral directions at the nodes: +y (simulator frame) for a straight tube, the
    outward normal for a ring."""
    if case.boundary.topology == "ring":
        centre = r.mean(axis=0)
        d = r - centre
        return d / np.linalg.norm(d, axis=1, keepdims=True)
    return np.tile([0.0, 1.0, 0.0], (len(r), 1))


def wave_speed(case: Case) -> float:
    """Phase speed c (m/s) of a transverse wave of ``initial.wavenumber`` wavelengths on the
    tube (wavenumber k = 2πn/L), from the Euler–Bernoulli dispersion relation of a pipe with
    flow speed U: (m+M) ω² − 2 M U k ω + (M U² − EI k²) k² = 0, forward root (validation.md
    §6 in SI units); ``wave.speed`` if given."""
    if case.wave.speed is not None:
        return case.wave.speed
    g = case.dimensionless()
    EI, M, m = g["EI"], g["M"], g["m"]
    U = case.fluid.inflow_value()
    k = 2 * np.pi * case.initial.wavenumber / case.tube.length
    disc = (M * U * k) ** 2 - (m + M) * (M * U**2 - EI * k**2) * k**2
    if disc < 0:
        raise ParameterError("initial.wavenumber", "this wave is unstable at fluid.speed "
                             "(no real phase speed); choose a shorter wave or a slower flow",
                             case.initial.wavenumber)
    return float((M * U * k + math.sqrt(disc)) / (m + M) / k)


def has_exact_wave(case: Case) -> bool:
    """True when the case starts from an exact travelling wave (``[wave]``, not "linear")."""
    return case.initial.shape == "wave" and case.wave.family != "linear"


def initial_state(case: Case, sys=None, *, wave=None):
    """The initial :class:`~flexitube.dynamics.state.State` of ``case`` (simulator frame).

    Reference shape, or the static equilibrium (``initial.shape = "equilibrium"``), plus a
    lateral displacement ``perturbation`` (m) and velocity ``perturbation_velocity`` (m/s)
    shaped by :func:`_shape`; ``shape = "wave"`` with ``wave.family = "linear"``: a wave of
    amplitude ``perturbation`` moving at :func:`wave_speed`. Element frames are turned with
    the chords, so the initial shear strain stays zero. An exact wave (``wave``, default
    :func:`flexitube.case.travelling.exact_wave`) is sampled by
    :func:`flexitube.case.travelling.wave_state`; ``shape = "mode"`` is :func:`mode_state`.
    """
    from flexitube.dynamics.state import initial_state as make_state
    from flexitube.dynamics.state import reference_config

    if has_exact_wave(case):
        from flexitube.case.travelling import exact_wave, wave_state

        wave = exact_wave(case) if wave is None else wave
        return wave_state(case, system(case, wave=wave) if sys is None else sys, wave)
    sys = system(case) if sys is None else sys
    ini = case.initial
    if ini.shape == "mode":
        return mode_state(case, sys).state
    if ini.shape == "equilibrium":
        from flexitube.dynamics.equilibrium import equilibrium

        base = equilibrium(sys, steps=4).state.config
    else:
        base = reference_config(sys)
    r0 = np.asarray(base.r, dtype=float)
    q0 = np.asarray(base.q, dtype=float)
    s = np.asarray(sys.s_node())
    lateral = _lateral(case, sys, r0)
    shape = _shape(case, s)
    direction = shape[:, None] * lateral
    if sys.topology == "ring":
        # inextensional ring mode: u_r = a sin(nφ), u_θ = (a/n) cos(nφ), so ∂u_θ/∂φ = −u_r
        # and the centre line keeps its length (a radial-only bump would stretch it and
        # excite the stiff axial vibrations)
        n = ini.wavenumber
        phi = 2 * np.pi * s / case.tube.length
        tangent = np.cross([0.0, 0.0, 1.0], lateral)  # e_θ, the direction of increasing s
        direction = direction + (np.cos(n * phi) / n)[:, None] * tangent
    r = r0 + ini.perturbation * direction
    v = ini.perturbation_velocity * direction
    if ini.shape == "wave":
        k = 2 * np.pi * ini.wavenumber / case.tube.length
        c = wave_speed(case)
        # y = a sin(k(s − ct)) → ẏ = −a k c cos(ks)
        v = v - ini.perturbation * k * c * np.cos(k * s)[:, None] * lateral
    chord = lambda x: (np.roll(x, -1, axis=0) - x) if sys.cyclic else np.diff(x, axis=0)  # noqa: E731
    c_old, c_new = chord(r0), chord(r)
    if sys.topology == "periodic":  # the last chord wraps around the period
        c_old[-1] += np.asarray(sys.period_vector)
        c_new[-1] += np.asarray(sys.period_vector)
    q = _qmul_rows(_rotation_between(c_old, c_new), q0)
    kwargs = {}
    if sys.cyclic and sys.has_fluid:
        kwargs["flow_speed"] = case.fluid.inflow_value()
    moving = ini.perturbation_velocity > 0 or ini.shape == "wave"
    return make_state(sys, position=r, quaternion=q, velocity=v if moving else None, **kwargs)


def _qmul_rows(p, q):
    return np.stack([_qmul(pi, qi) for pi, qi in zip(p, q, strict=True)])


# ---------------------------------------------------------------------------------------------
# time integration


def integrator(case: Case, sys=None):
    """The integrator of ``integrator.method`` with its time step Δt (s).

    implicit: :class:`~flexitube.dynamics.implicit.ImplicitMidpoint`, Δt = time_step or
    output.every / 10. explicit: :class:`~flexitube.dynamics.explicit.ExplicitVerlet`
    (tubes without fluid), Δt = time_step or ``safety`` × its stable step.
    """
    cfg = case.integrator
    every = case.save_every
    if cfg.method == "implicit":
        from flexitube.dynamics.implicit import ImplicitMidpoint

        dt = cfg.time_step if cfg.time_step is not None else every / 10
        return ImplicitMidpoint(dt=float(dt), tol=cfg.tolerance, max_iter=cfg.max_iterations)
    from flexitube.dynamics import ExplicitVerlet

    sys = system(case) if sys is None else sys
    try:
        ExplicitVerlet.check(sys)
    except ParameterError as exc:
        raise ParameterError("integrator.method", f'"explicit" not possible here: {exc}; '
                             'use "implicit"', "explicit") from None
    dt = cfg.time_step
    if dt is None:
        from flexitube.dynamics import initial_state as rest

        dt = cfg.safety * float(ExplicitVerlet.stable_time_step(sys, rest(sys)))
    return ExplicitVerlet(dt=float(dt))


def _save_every(case: Case, dt: float) -> int:
    return max(1, int(round(case.save_every / dt)))


@dataclasses.dataclass
class _Parts:
    """What a run of a case is made of: its system, integrator, initial state and save
    interval (steps), the placement, the results file's static fields and attributes, the
    exact wave (or None), and ``emit(frames)``, the saved fields of a chunk of the time loop
    in the laboratory frame (None when no frame of it is at or before the case's end)."""

    sys: object
    integ: object
    state0: object
    save_every: int
    place: Placement
    static: dict
    attrs: dict
    wave: object
    emit: object


def _parts(case: Case, *, state: bool = True) -> _Parts:
    from flexitube.dynamics.state import reference_config
    from flexitube.io.schema import VARIABLES

    place = Placement.of(case)
    wave = None
    if has_exact_wave(case):
        from flexitube.case.travelling import exact_wave

        wave = exact_wave(case)
    sys = system(case, wave=wave)
    integ = integrator(case, sys)
    state0 = initial_state(case, sys, wave=wave) if state else None
    dt = float(integ.dt)
    save_every = _save_every(case, dt)
    ref = place.origin + np.asarray(reference_config(sys).r) @ place.R.T
    s_node = np.asarray(sys.s_node())
    static = {"s_node": s_node, "s_element": np.asarray(sys.s_element()),
              # joints: every node of a ring or periodic tube, the interior nodes otherwise
              "s_joint": s_node if sys.cyclic else s_node[1:-1],
              "reference_position": ref}
    t_end = case.run.duration

    def emit(frames):
        keep = np.asarray(frames["time"]) <= t_end + 0.5 * dt
        if not keep.any():
            return None
        kept = {k: np.asarray(v)[keep] for k, v in frames.items()
                if k == "time" or k in VARIABLES}
        return place.frame_to_lab(kept)

    attrs = {"integrator": type(integ).__name__, "time_step_s": dt,
             "save_every_steps": save_every, "elements": sys.n_elements}
    if wave is not None:
        from flexitube.case.travelling import describe

        attrs["wave"] = describe(case, wave)
    return _Parts(sys, integ, state0, save_every, place, static, attrs, wave, emit)


def _analyse(case: Case, parts: _Parts):
    if parts.wave is None:
        return None
    from flexitube.case.travelling import measure

    place, wave = parts.place, parts.wave

    def analyse(ds):
        # back to the simulator's frame, where the exact profile lives
        pos = (ds["position"].values - place.origin) @ place.R
        return measure(case, wave, ds["time"].values, pos, ds["s_node"].values)

    return analyse


def engine(case: Case) -> Engine:
    """Everything :func:`~flexitube.case.runner.run_case` needs to simulate ``case``, with
    the checkpoint of its time loop after each chunk and the restart from one
    (:attr:`Engine.checkpoint`, :attr:`Engine.restore`)."""
    import jax

    from flexitube._jax import jnp
    from flexitube.dynamics.simulate import Simulation

    parts = _parts(case)
    # The chunk size is static (one compile per structure): every run, whatever its length,
    # uses output.chunk; the frames of the last chunk past the run's end are never computed.
    sim = Simulation(parts.sys, parts.integ, parts.state0, t1=case.run.duration,
                     save_every=parts.save_every, chunk_frames=case.output.chunk)

    def compile_loop():
        return sim.compile(), sim.from_cache

    start = {}

    def checkpoint():
        # the loop state the next chunk starts from, as arrays (None: no chunk follows)
        point = sim.resume_point
        if point is None:
            return None
        carry, done, stats = point
        return {"leaves": [np.asarray(x) for x in jax.tree_util.tree_leaves(carry)],
                "done": int(done), "stats": dict(stats)}

    def restore(point):
        ref, treedef = jax.tree_util.tree_flatten(sim.carry0)
        leaves = point["leaves"]
        same = len(leaves) == len(ref) and all(
            np.shape(a) == np.shape(b) and np.asarray(a).dtype == np.asarray(b).dtype
            for a, b in zip(leaves, ref, strict=False))
        if not same:
            raise ParameterError("--resume", "the checkpoint does not fit this case's time "
                                 "loop (another flexitube version?); run the case again "
                                 "without --resume")
        carry = treedef.unflatten([jnp.asarray(a, dtype=np.asarray(b).dtype)
                                   for a, b in zip(leaves, ref, strict=True)])
        start["point"] = (carry, int(point["done"]), dict(point["stats"]))

    def run(callback):
        chunks = sim.run(start=start.get("point"))
        while True:
            try:
                frames = next(chunks)
            except StopIteration as stop:
                status = stop.value[1].get("status", "ok")
                return None if status == "ok" else str(status)
            kept = parts.emit(frames)
            if kept is not None:
                callback(kept)

    return Engine(static=parts.static, t_end=case.run.duration, run=run, attrs=parts.attrs,
                  analyse=_analyse(case, parts), compile=compile_loop,
                  checkpoint=checkpoint, restore=restore)


# ---------------------------------------------------------------------------------------------
# ensembles: cases of one structure in one vmapped time loop


def ensemble_key(case: Case):
    """What cases must share to run as one ensemble
    (:func:`flexitube.dynamics.simulate_ensemble`), as a hashable value, or None for a case
    that runs on its own: one with a custom cross-section law (its code is not run to
    group it), or whose flow area depends on the curvature (its run needs the
    well-posedness watch, which ensembles do not run). The key is the tube structure (the
    pytree structure of the system and the shapes of its arrays: grid, topology, ends,
    which terms exist), the integrator's settings, the save interval, the duration and the
    chunk size."""
    import jax

    from flexitube.dynamics.simulate import _watch

    if case.custom_code() is not None:
        return None
    parts = _parts(case, state=False)
    if _watch(parts.sys):
        return None
    leaves = tuple((np.shape(x), str(np.asarray(x).dtype)) for x in jax.tree.leaves(parts.sys))
    return (str(jax.tree.structure(parts.sys)), leaves, repr(parts.integ), parts.save_every,
            float(case.run.duration), int(case.output.chunk))


def ensemble_engines(cases: list[Case]) -> tuple[list[Engine], float]:
    """Run ``cases`` (one :func:`ensemble_key`) as one ensemble and return an
    :class:`~flexitube.case.runner.Engine` per case, for
    :func:`~flexitube.case.runner.run_case`, that hands on that member's frames in the
    chunks and with the stops (:func:`flexitube.dynamics.simulate.stop_event`) of a run of
    its own, and the seconds the ensemble took. The members' results differ from their own
    runs at the Newton tolerance (their Jacobian refreshes are shared); the results files
    say ``ensemble_member = true`` and ``ensemble_size``. Raises ParameterError if the
    cases do not share one structure."""
    import time

    from flexitube.dynamics.ensemble import simulate_ensemble
    from flexitube.dynamics.simulate import _watch, stop_event

    start = time.perf_counter()
    parts = [_parts(c) for c in cases]
    keys = {ensemble_key(c) for c in cases}
    if len(keys) != 1 or None in keys:
        raise ParameterError("cases", "must share one ensemble key (structure, integrator, "
                             "save interval, duration, chunk)", f"{len(keys)} keys")
    for p in parts:
        if hasattr(p.integ, "check"):
            p.integ.check(p.sys)
    if len({float(np.asarray(p.state0.t)) for p in parts}) != 1:
        raise ParameterError("initial", "the members of an ensemble must start at one time")
    first, case0 = parts[0], cases[0]
    chunk = int(case0.output.chunk)
    sol = simulate_ensemble([p.sys for p in parts], first.integ, [p.state0 for p in parts],
                            t1=case0.run.duration, save_every=first.save_every,
                            chunk_frames=chunk)
    seconds = time.perf_counter() - start
    n_frames = sol.frames["time"].shape[1]

    def member(k: int) -> Engine:
        case, p = cases[k], parts[k]
        check_flow = bool(p.sys.has_fluid)
        watch = _watch(p.sys)

        def run(callback):
            for i in range(0, n_frames, chunk):
                frames = {n: v[k, i:i + chunk] for n, v in sol.frames.items()}
                event = stop_event(p.sys, p.integ, frames, p.save_every, watch=watch,
                                   check_flow=check_flow)
                if event is not None:
                    frames = {n: v[: event[0] + 1] for n, v in frames.items()}
                kept = p.emit(frames)
                if kept is not None:
                    callback(kept)
                if event is not None:
                    return event[1]
                if not np.isfinite(frames["position"]).all():
                    return "diverged (non-finite state)"
            return None

        attrs = {**p.attrs, "ensemble_member": True, "ensemble_size": len(cases)}
        return Engine(static=p.static, t_end=case.run.duration, run=run, attrs=attrs,
                      analyse=_analyse(case, p))

    return [member(k) for k in range(len(cases))], seconds


# ---------------------------------------------------------------------------------------------
# linear analysis


@dataclasses.dataclass(frozen=True)
class ModesResult:
    """Eigenvalues of the case linearised about its equilibrium, grouped (:func:`linear_modes`).

    ``modes``: list of rows, one per distinct eigenvalue of one kind, each a dict with
    ``eigenvalue`` [Re, Im] (1/s, Im λ ≥ 0: a complex-conjugate pair is one row),
    ``frequency_hz`` (|Im λ|/2π), ``growth_rate`` (Re λ, 1/s, > 0 unstable),
    ``damping_ratio`` (−Re λ/|λ|), ``static`` (real λ), ``kind`` (one of :data:`MODE_KINDS`,
    :func:`_kind`), ``plane`` (bending and shear: the laboratory axis "x", "y" or "z" the
    tube moves along, "d2"/"d3" a section axis of the equilibrium, "mixed"; a degenerate
    pair lists both, "y, z"; None for torsion and axial), ``multiplicity`` (how many
    eigenvalues share it to round-off, :func:`_merge_tolerance`), ``numbers`` (the place of
    each in the list that ``initial.mode`` counts, 1 = the least stable), ``resolved``;
    ordered by kind (:data:`MODE_KINDS`), growing modes first, then by frequency. ``stable``;
    ``verdict`` (one line). ``shapes`` (not in :meth:`to_dict`): per row the mode shape that
    :func:`flexitube.viz.modes.mode_figure` draws (:func:`_shape_of`).
    """

    case: str
    modes: list
    stable: bool
    verdict: str
    shapes: list = dataclasses.field(default_factory=list, repr=False, compare=False)

    def to_dict(self) -> dict:
        """JSON-friendly dict (without the shapes)."""
        return {"case": self.case, "modes": self.modes, "stable": self.stable,
                "verdict": self.verdict}


def steady(case: Case) -> Case:
    """The case as the linear analysis sees it: the inflow at its final value, constant (no
    ramp, no time table), point loads on from t = 0 with no ramp and no stop (the time
    windows of the loads belong to time simulations), straight initial shape."""
    data = case.to_dict()
    fluid = data.get("fluid", {})
    fluid["ramp_time"] = 0.0
    for key in ("speed", "flux"):
        if isinstance(fluid.get(key), list):
            fluid[key] = float(fluid[key][-1][1])
    for load in data.get("loads", {}).get("point", []):
        load.update(start=0.0, ramp_time=0.0, stop=math.inf)
    initial = data.setdefault("initial", {})
    initial["shape"] = "straight"  # the equilibrium is found from the reference shape
    initial.pop("mode", None)
    data.pop("wave", None)
    return Case.from_dict(data, path=case.path)


def _equilibrium(sys):
    from flexitube.dynamics.equilibrium import equilibrium

    try:
        return equilibrium(sys, steps=4)
    except RuntimeError as exc:
        raise ParameterError("case", f"no static equilibrium found ({exc})") from None


def _analysis_state(case: Case, sys):
    """The state the linear analysis is about: the static equilibrium of ``sys`` (wall at
    rest, steady through-flow), and on a ring or periodic tube the circulating flow
    ``fluid.speed`` (uniform flux A0 U through the equilibrium shape; the equilibrium solver
    itself knows only through-flow). Exact for a straight periodic tube; on a ring the
    centrifugal load of the flow, ρ A0 U² κ, is not balanced (a relative stretch
    ρ A0 U²/EA, e.g. 2e-4 for water at 1 m/s in the rubber hose)."""
    eq = _equilibrium(sys)
    state = eq.state
    U = case.fluid.inflow_value()
    if sys.cyclic and sys.has_fluid and U != 0:
        from flexitube.dynamics.state import initial_state as make_state

        moving = make_state(sys, position=state.config.r, quaternion=state.config.q,
                            flow_speed=U)
        state = dataclasses.replace(moving, mu=state.mu)
    return state


def _least_stable_first(lam: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """Order of the eigenvalues ``lam`` (1/s): those in the resolved band (``inside``, bool)
    first, then largest growth rate first (|Re λ| below 1e-8 |λ| counted as 0: round-off of
    conservative systems), then by frequency."""
    growth = np.where(np.abs(lam.real) > 1e-8 * np.maximum(1.0, np.abs(lam)), lam.real, 0.0)
    return np.lexsort((np.abs(lam.imag), -growth, ~np.asarray(inside)))


def _spectrum(case: Case, sys):
    """(equilibrium state, LinearSystem, eigenvalues and eigenvectors (free coordinates x,
    :class:`~flexitube.dynamics.linearise.LinearSystem`) least stable first)."""
    from flexitube.dynamics.linearise import linearise, modes, resolved

    state = _analysis_state(case, sys)
    lin = linearise(sys, state)
    md = modes(lin)
    lam = np.asarray(md.lam)
    order = _least_stable_first(lam, resolved(lin, lam))
    return state, lin, lam[order], np.asarray(md.vectors)[:, order]


def _unflatten(sys, lin, x):
    """Node displacements (n_nodes, 3) and element rotations (N, 3) of the vector x of free
    coordinates."""
    nn, N = sys.n_nodes, sys.n_elements
    full = np.zeros(3 * nn + 3 * N + nn, dtype=complex)
    full[lin.free] = x
    return full[: 3 * nn].reshape(nn, 3), full[3 * nn: 3 * nn + 3 * N].reshape(N, 3)


def _node_tangents(sys, state) -> np.ndarray:
    """Unit tangents (n_nodes, 3) of the equilibrium's centre line at the nodes (simulator
    frame): centred differences inside, one-sided at the ends of an open tube."""
    r = np.asarray(state.config.r, dtype=float)
    nxt = np.roll(r, -1, axis=0) if sys.cyclic else np.vstack([r[1:], 2 * r[-1] - r[-2]])
    if sys.topology == "periodic":
        nxt[-1] += np.asarray(sys.period_vector)
    t = nxt - r
    if not sys.cyclic:  # centred differences inside, one-sided at the ends
        t[1:-1] = 0.5 * (r[2:] - r[:-2])
        t[-1] = r[-1] - r[-2]
    return t / np.linalg.norm(t, axis=1, keepdims=True)


def _motion(sys, state, dr, dtheta, tangents=None) -> str:
    """What a mode moves: "torsion" (the nodes stay put, |Δr| < 1e-6 L |Δθ|), "axial" (90 %
    of Σ|Δr|² along the local tangent of the equilibrium) or "lateral". ``tangents``:
    :func:`_node_tangents`, if already computed."""
    L = float(sys.length)
    if np.abs(dr).max() <= 1e-6 * L * np.abs(dtheta).max():
        return "torsion"
    t = _node_tangents(sys, state) if tangents is None else tangents
    along = np.sum(np.abs(np.einsum("ij,ij->i", dr, t)) ** 2)
    return "axial" if along > 0.9 * np.sum(np.abs(dr) ** 2) else "lateral"


#: The kinds of mode :func:`linear_modes` tells apart, in the order it lists them.
MODE_KINDS = ("bending", "torsion", "axial", "shear")


@dataclasses.dataclass(frozen=True)
class _Geometry:
    """What the classification of modes needs of the equilibrium, computed once (simulator
    frame): ``t_node`` (n_nodes, 3) node tangents, ``frames`` (N, 3, 3) element frames Λ
    (columns d1, d2, d3), ``t_element`` (N, 3) element tangents, ``ds`` (N, 1) element
    lengths (m), ``d2``, ``d3`` (n_nodes, 3) section axes at the nodes (the mean of the
    adjacent elements' axes, made orthogonal to the node tangent)."""

    sys: object
    t_node: np.ndarray
    frames: np.ndarray
    t_element: np.ndarray
    ds: np.ndarray
    d2: np.ndarray
    d3: np.ndarray

    @classmethod
    def of(cls, sys, state) -> _Geometry:
        from flexitube.model.rotations import quat_to_matrix

        r = np.asarray(state.config.r, dtype=float)
        frames = np.asarray(quat_to_matrix(np.asarray(state.config.q, dtype=float)),
                            dtype=float)
        dx = cls.differences(sys, r)
        if sys.topology == "periodic":
            dx[-1] += np.asarray(sys.period_vector)
        ds = np.linalg.norm(dx, axis=1, keepdims=True)
        t = _node_tangents(sys, state)
        N, nn = sys.n_elements, sys.n_nodes
        axes = []
        for col in (1, 2):
            d = frames[:, :, col]
            acc = np.zeros((nn, 3))
            acc[:N] += d
            if sys.cyclic:
                acc += np.roll(d, 1, axis=0)[:nn]
            else:
                acc[1:] += d
            acc -= np.einsum("ij,ij->i", acc, t)[:, None] * t
            axes.append(acc / np.linalg.norm(acc, axis=1, keepdims=True))
        return cls(sys, t, frames, dx / ds, ds, axes[0], axes[1])

    @staticmethod
    def differences(sys, x) -> np.ndarray:
        """x[i+1] − x[i] over the elements of node values x (n_nodes, 3), the last element
        of a ring or periodic tube closing on node 0."""
        x = np.asarray(x)
        return (np.roll(x, -1, axis=0) - x)[: sys.n_elements]


def _kind(geo: _Geometry, state, dr, dtheta) -> str:
    """The kind of a mode (node displacements ``dr`` (n_nodes, 3), element rotations
    ``dtheta`` (N, 3, body frame: Λ = Λ_eq exp(θ̂)), complex; ``geo`` of the equilibrium
    ``state``):

    * "torsion": the nodes stay put (:func:`_motion`) and the sections turn about their
      tangent (most of Σ|θ|² in the twist θ₁);
    * "axial": the nodes move along the tangent (stretch, with the fluid column);
    * "bending" or "shear", the nodes move sideways: the linearised strain of an element,
      Λ δΓ = δr_s − φ × r_s (model.md: Γ = Λᵀ r_s; φ = Λ θ the rotation in the frame of
      r), has a lateral part, the shear strain, and the lateral part of δr_s is the change
      of slope. In bending the sections follow the slope (Euler–Bernoulli limit: the shear
      strain is a small fraction of the slope); a shear mode (Timoshenko's second
      spectrum, above the cut-off √(κGA/ρI)) turns the sections against the slope.
      "shear" when Σ|shear strain|² > Σ|slope change|² over the elements, else "bending".
      The nodes may even stay put: at the cut-off the sections turn about d2 or d3 alone,
      which is also "shear".
    """
    motion = _motion(geo.sys, state, dr, dtheta, geo.t_node)
    if motion == "torsion":
        twist = np.sum(np.abs(dtheta[:, 0]) ** 2)
        return "torsion" if twist >= 0.5 * np.sum(np.abs(dtheta) ** 2) else "shear"
    if motion != "lateral":
        return motion
    t = geo.t_element
    slope = geo.differences(geo.sys, dr) / geo.ds  # δ(r_s)
    phi = np.einsum("eab,eb->ea", geo.frames, dtheta)
    strain = slope - np.cross(phi, t)  # Λ δΓ
    lateral = lambda v: v - np.einsum("ei,ei->e", v, t)[:, None] * t  # noqa: E731
    shear = np.sum(np.abs(lateral(strain)) ** 2)
    return "shear" if shear > np.sum(np.abs(lateral(slope)) ** 2) else "bending"


def _plane(geo: _Geometry, place: Placement, kind: str, dr, dtheta) -> str:
    """The direction a bending or shear mode moves the tube in: the laboratory axis "x",
    "y" or "z" that carries 90 % of it, else the section axis "d2" or "d3" of the
    equilibrium (a curved tube) that does, else "mixed". Bending: the lateral node
    displacement; shear: the direction t × φ the sections tilt to (φ = Λ θ their rotation;
    at the cut-off the nodes do not move at all)."""
    if kind == "shear":
        phi = np.einsum("eab,eb->ea", geo.frames, dtheta)
        lat = np.cross(geo.t_element, phi)
        d2, d3 = geo.frames[:, :, 1], geo.frames[:, :, 2]
    else:
        t = geo.t_node
        lat = dr - np.einsum("ij,ij->i", dr, t)[:, None] * t
        d2, d3 = geo.d2, geo.d3
    total = np.sum(np.abs(lat) ** 2)
    lab = np.sum(np.abs(lat @ place.R.T) ** 2, axis=0)
    if lab.max() >= 0.9 * total:
        return "xyz"[int(np.argmax(lab))]
    local = [np.sum(np.abs(np.einsum("ij,ij->i", lat, d)) ** 2) for d in (d2, d3)]
    if max(local) >= 0.9 * total:
        return ("d2", "d3")[int(np.argmax(local))]
    return "mixed"


def _merge_tolerance(lam: complex, scale: float) -> float:
    """How close (1/s) another eigenvalue must be to ``lam`` (1/s) to be the same one to
    round-off (a degenerate pair, one row of multiplicity 2): 1e-7 |λ| + 1e-10 ``scale``
    (``scale``: the largest |λ| of the spectrum).

    Why these numbers: the two bending planes of an isotropic straight tube are mirror
    blocks of one problem; solved separately their eigenvalues agree to the round-off of a
    dense eigensolver, ε·cond ≈ 1e-12 relative, and a degenerate pair inside one block (a
    ring's cos/sin pair) splits by at most √ε ≈ 1.5e-8 relative if it is defective. 1e-7
    covers both, and is far below the discretisation error of any usable grid (≈ (π/N)²,
    1e-3 on 100 elements), so no physically distinct pair is merged. The floor, 1e-10 of the
    largest |λ|, is the round-off of eigenvalues near zero (rigid-body motions), which is set
    by the size of the matrices, not by the eigenvalue itself."""
    return 1e-7 * abs(lam) + 1e-10 * scale


def _shape_of(geo: _Geometry, place: Placement, kind: str, dr, dtheta, amplitude: float,
              outer_radius: float) -> dict:
    """The shape of a mode as drawn: ``s`` (m, node arc length; element mid-points for
    torsion), ``value`` (the mode at the phase of its largest excursion) and ``envelope``
    (its modulus along s; the two differ where a complex mode travels), ``quantity``,
    ``unit``. Bending and shear: the displacement (m) along the section axis d2 or d3 of
    the equilibrium that carries most of it (named by its laboratory axis where it keeps
    one, as on a straight tube); axial: the displacement along the tangent (m); torsion:
    the twist angle (rad); shear: the rotation (rad) of the sections about d2 or d3 (what
    tells a shear mode apart: at the cut-off the nodes do not move). Scaled to the largest
    wall displacement ``amplitude`` (m): the largest node displacement, or for a rotation
    the outer radius ``outer_radius`` (m) times the largest angle."""
    sys = geo.sys
    s = np.asarray(sys.s_node(), dtype=float)
    if kind == "torsion":
        w = dtheta[:, 0]
        s = 0.5 * (s[: sys.n_elements] + np.append(s[1:], float(sys.length))[: sys.n_elements])
        quantity, unit, scale = "twist angle", "rad", amplitude / outer_radius
    elif kind == "axial":
        w = np.einsum("ij,ij->i", dr, geo.t_node)
        quantity, unit, scale = "axial displacement", "m", amplitude
    elif kind == "shear":
        big = np.sum(np.abs(dtheta[:, 1]) ** 2) >= np.sum(np.abs(dtheta[:, 2]) ** 2)
        col = 1 if big else 2
        w = dtheta[:, col]
        s = 0.5 * (s[: sys.n_elements] + np.append(s[1:], float(sys.length))[: sys.n_elements])
        lab = np.abs(geo.frames[:, :, col] @ place.R.T)
        c = int(np.argmax(lab[int(np.argmax(np.abs(w)))]))
        name = "xyz"[c] if np.all(lab[:, c] > 0.99) else ("d2", "d3")[col - 1]
        quantity, unit, scale = f"section rotation about {name}", "rad", amplitude / outer_radius
    else:
        w2, w3 = (np.einsum("ij,ij->i", dr, d) for d in (geo.d2, geo.d3))
        big = np.sum(np.abs(w2) ** 2) >= np.sum(np.abs(w3) ** 2)
        w, axis, local = (w2, geo.d2, "d2") if big else (w3, geo.d3, "d3")
        lab = np.abs(axis @ place.R.T)  # the section axis in the laboratory frame
        c = int(np.argmax(lab[int(np.argmax(np.abs(w)))]))
        name = "xyz"[c] if np.all(lab[:, c] > 0.99) else local
        quantity, unit, scale = f"lateral displacement along {name}", "m", amplitude
    phases = np.exp(1j * np.linspace(0.0, np.pi, 180, endpoint=False))
    best = phases[int(np.argmax([np.max(np.abs((p * w).real)) for p in phases]))]
    value = (best * w).real
    peak = np.max(np.abs(value)) if sys.n_nodes else 0.0
    k = scale / peak if peak > 0 else 0.0
    if np.abs(value).max() > 0 and value[int(np.argmax(np.abs(value)))] < 0:
        k = -k  # a stable sign: the largest excursion positive
    return {"s": s, "value": k * value, "envelope": abs(k) * np.abs(w), "quantity": quantity,
            "unit": unit}


def significant_growth(lam: complex) -> float:
    """The growth rate Re λ (1/s) of the eigenvalue ``lam`` (1/s), with |Re λ| below
    1e-8 |λ| (floor 1e-8 1/s) counted as 0: the round-off of a conservative system's
    imaginary eigenvalues (as in :func:`_least_stable_first`). What ``flexitube modes``
    shows and orders by; the JSON keeps Re λ as computed."""
    return float(lam.real) if abs(lam.real) > 1e-8 * max(1.0, abs(lam)) else 0.0


def _select(rows: list, count: int) -> list:
    """The ``count`` rows to report (each a distinct eigenvalue of one kind), in display
    order. Chosen: the least stable row (the first of ``rows``, which are least stable
    first) and every growing row the grid resolves, then the lowest rows of each kind in
    turn (the lowest bending, torsion, axial and shear mode, then the second of each, …),
    until ``count``; "lowest" by |λ|, the natural angular frequency of a damped mode (a
    static mode ranks by its rate). Shown: by kind (:data:`MODE_KINDS`), growing ones first
    (fastest growth first), then by frequency."""
    chosen = [0] if rows else []
    chosen += [i for i, r in enumerate(rows)
               if i and r["resolved"] and significant_growth(complex(*r["eigenvalue"])) > 0]
    chosen = chosen[:count]
    queues = {}
    for i in sorted(range(len(rows)), key=lambda i: (abs(complex(*rows[i]["eigenvalue"])),
                                                     -rows[i]["growth_rate"])):
        queues.setdefault(rows[i]["kind"], []).append(i)
    taken = set(chosen)
    while len(chosen) < count and any(queues.values()):
        for kind in MODE_KINDS:
            q = queues.get(kind, [])
            while q and q[0] in taken:
                q.pop(0)
            if q and len(chosen) < count:
                chosen.append(q.pop(0))
                taken.add(chosen[-1])

    def key(i):
        r = rows[i]
        g = significant_growth(complex(*r["eigenvalue"]))
        return (MODE_KINDS.index(r["kind"]), -g if g > 0 else 0.0, r["frequency_hz"],
                -r["growth_rate"])

    return sorted(chosen, key=key)


def linear_modes(case: Case, *, count: int | None = None,
                 kind: str | None = None) -> ModesResult:
    """The modes of ``case`` about its static equilibrium (discrete linearisation,
    flexitube.dynamics.linearise), with the inflow and loads at their final, steady values
    (:func:`steady`); a ring or periodic tube with its circulating flow
    (:func:`_analysis_state`).

    Each eigenvalue λ (1/s) with Im λ ≥ 0 (the conjugate is the same real motion) is given
    its kind (:func:`_kind`: bending, torsion, axial, shear); eigenvalues of one kind equal
    to round-off (:func:`_merge_tolerance`: the two bending planes of an isotropic straight
    tube) are one row with their ``multiplicity``. ``count`` (default ``modes.count``) rows
    are reported, chosen by :func:`_select`: the least stable and every growing mode, then
    the lowest of each kind in turn; ``kind`` (one of :data:`MODE_KINDS`) keeps only that
    kind. Modes above the band the grid resolves (``resolved`` false) do not decide the
    verdict, which is made on the whole spectrum, whatever ``count`` and ``kind``; one that
    grows is mentioned in it (docs/theory/discretisation.md §9)."""
    from flexitube.dynamics.linearise import growing_outside_band, resolved

    if kind is not None and kind not in MODE_KINDS:
        raise ParameterError("kind", "must be one of " + ", ".join(MODE_KINDS), kind)
    sys = system(steady(case))
    place = Placement.of(case)
    state, lin, lam, shapes = _spectrum(case, sys)
    scale = float(np.max(np.abs(lam))) if len(lam) else 1.0
    groups = []  # rows with their members' indices, in the order of lam (least stable first)
    geo = _Geometry.of(sys, state)
    known = {k: ([], np.zeros(len(lam), complex)) for k in MODE_KINDS}  # groups by kind
    for j, value in enumerate(lam):
        dr, dtheta = _unflatten(sys, lin, shapes[:, j])
        k = _kind(geo, state, dr, dtheta)
        plane = _plane(geo, place, k, dr, dtheta) if k in ("bending", "shear") else None
        index, values = known[k]
        tol = _merge_tolerance(value, scale)
        near = np.flatnonzero(np.abs(values[: len(index)] - value) <= tol)
        if not len(near) and abs(value.imag) <= tol:  # the conjugate of a real eigenvalue
            near = np.flatnonzero(np.abs(values[: len(index)] - np.conj(value)) <= tol)
        if len(near):
            g = groups[index[near[0]]]
            g["members"].append(j)
            if plane is not None and plane not in g["planes"]:
                g["planes"].append(plane)
        else:
            values[len(index)] = value
            index.append(len(groups))
            groups.append({"kind": k, "lam": value, "members": [j],
                           "planes": [] if plane is None else [plane]})
    rows = []
    for g in groups:
        value = g["lam"]
        value = complex(value.real, abs(value.imag))
        mag = abs(value)
        rows.append({
            "eigenvalue": [float(value.real), float(value.imag)],
            "frequency_hz": float(value.imag / (2 * np.pi)),
            "growth_rate": float(value.real) + 0.0,  # + 0.0: no "-0" printed
            "damping_ratio": float(-value.real / mag) + 0.0 if mag > 0 else 0.0,
            "static": bool(abs(value.imag) <= 1e-8 * max(1.0, mag)),
            "kind": g["kind"],
            "plane": ", ".join(sorted(g["planes"])) if g["planes"] else None,
            "multiplicity": len(g["members"]),
            "numbers": [j + 1 for j in g["members"]],
            "resolved": bool(resolved(lin, value)),
        })
    pick = [i for i in range(len(rows)) if kind is None or rows[i]["kind"] == kind]
    chosen = [pick[i] for i in _select([rows[i] for i in pick], count or case.modes.count)]
    amplitude = case.initial.perturbation if case.initial.perturbation > 0 else (
        0.01 * float(case.tube.length))
    shape_rows = []
    for i in chosen:
        j = groups[i]["members"][0]
        dr, dtheta = _unflatten(sys, lin, shapes[:, j])
        shape_rows.append(_shape_of(geo, place, rows[i]["kind"], dr, dtheta, amplitude,
                                    float(case.tube.outer_radius)))
    rows = [rows[i] for i in chosen]
    # the verdict: the modes in the band the grid resolves (docs/theory/discretisation.md §9)
    res = resolved(lin, lam)
    inside = lam[res]
    k = int(np.argmax(inside.real))
    worst = inside[k]
    tol = 1e-9 * max(1.0, float(np.max(np.abs(lam))))
    stable = bool(worst.real <= tol)
    if stable:
        verdict = (f"stable: no mode grows (largest growth rate {worst.real:.2g} 1/s, at "
                   f"{abs(worst.imag) / 2 / np.pi:.4g} Hz)")
    elif abs(worst.imag) <= 1e-8 * max(1.0, abs(worst)):
        verdict = f"unstable by divergence: a static mode grows at {worst.real:.4g} 1/s"
    else:
        verdict = (f"unstable by flutter at {abs(worst.imag) / 2 / np.pi:.4g} Hz, growth rate "
                   f"{worst.real:.4g} 1/s")
    w = growing_outside_band(lin, lam)
    if w is not None:
        verdict += (f"; a mode above the resolved band ({abs(w.imag) / 2 / np.pi:.4g} Hz > "
                    f"{lin.omega_resolved / 2 / np.pi:.4g} Hz) grows at {w.real:.3g} 1/s "
                    "(its damping is a discretisation error: refine to resolve it)")
    return ModesResult(case.name, rows, stable, verdict, shape_rows)


@dataclasses.dataclass(frozen=True)
class ModeState:
    """The initial state of ``initial.shape = "mode"`` (simulator frame, SI).

    ``number``: the mode's place in the list of :func:`linear_modes` (1 = least stable);
    ``eigenvalue`` λ (1/s); ``displacement`` (n_nodes, 3), complex: the mode's node
    displacement, phased and scaled so that the initial displacement Re(displacement) from
    the equilibrium has its largest node norm equal to ``initial.perturbation`` (m) and the
    initial velocity is Re(λ · displacement); ``equilibrium`` and ``state`` (the perturbed
    :class:`~flexitube.dynamics.state.State`).
    """

    number: int
    eigenvalue: complex
    displacement: np.ndarray
    equilibrium: object
    state: object


def mode_state(case: Case, sys=None) -> ModeState:
    """The equilibrium of ``case`` plus its eigenmode number ``initial.mode`` (the order of
    :func:`linear_modes`) with amplitude ``initial.perturbation`` (m, the largest node
    displacement), moving with the mode's velocity: x = Re(a v), ẋ = Re(a λ v)
    (:func:`flexitube.dynamics.linearise.perturbed_state`). Of the phases of a complex mode
    the one with the largest node displacement is taken. The case's inflow and loads are
    steady (the schema requires it), so ``system(case)`` is the system of the linear
    analysis."""
    from flexitube.dynamics.linearise import perturbed_state

    sys = system(case) if sys is None else sys
    eq_state, lin, lam, shapes = _spectrum(case, sys)
    k = case.initial.mode
    if k > len(lam):
        raise ParameterError("initial.mode", f"must be <= {len(lam)} (the number of modes "
                             "of this discretisation)", k)
    v = lin.Z.T @ shapes[:, k - 1]  # reduced coordinates, as perturbed_state takes them
    v = v / np.abs(v).max()  # as perturbed_state normalises it
    dr, dtheta = _unflatten(sys, lin, lin.Z @ v)
    if _motion(sys, eq_state, dr, dtheta) == "torsion":
        moving = [j + 1 for j in range(shapes.shape[1])
                  if _motion(sys, eq_state, *_unflatten(sys, lin, shapes[:, j])) != "torsion"]
        hint = f"; the first that does is mode {moving[0]}" if moving else ""
        raise ParameterError("initial.mode", "this mode does not move the nodes (a torsion "
                             f"mode: the sections only rotate){hint}; flexitube modes lists "
                             "them", k)
    phases = np.exp(1j * np.linspace(0.0, np.pi, 180, endpoint=False))
    peaks = np.array([np.max(np.linalg.norm((p * dr).real, axis=1)) for p in phases])
    best = int(np.argmax(peaks))
    a = case.initial.perturbation / peaks[best]
    v = phases[best] * v
    state = perturbed_state(sys, eq_state, lin, v, lam[k - 1], a)
    if sys.cyclic and sys.has_fluid:
        # perturbed_state starts the fluid of a ring or periodic tube at rest: restore the
        # circulating flux (the wall velocities are kept)
        from flexitube.dynamics.state import initial_state as make_state
        from flexitube.dynamics.state import project_velocity

        vel, _ = project_velocity(sys, state.config, state.momentum, state.t)
        state = make_state(sys, position=state.config.r, quaternion=state.config.q,
                           velocity=vel.r, angular_velocity=vel.w,
                           flow_speed=case.fluid.inflow_value())
    return ModeState(k, complex(lam[k - 1]), a * phases[best] * dr, eq_state, state)


@dataclasses.dataclass(frozen=True)
class CriticalResult:
    """Critical value of a case parameter.

    ``param`` (dotted key), ``value`` (its unit; None if stable over the interval),
    ``unit``, ``kind`` ("flutter" | "divergence" | None), ``frequency_hz`` of the critical
    mode, ``interval`` searched, ``dimensionless`` (Païdoussis' u and β at the critical flow
    speed, when ``param`` is fluid.speed), ``message`` (one line), ``warnings`` (one line
    each: e.g. a mode above the band the grid resolves that grows before the critical value,
    docs/theory/discretisation.md §9).
    """

    param: str
    value: float | None
    unit: str
    kind: str | None
    frequency_hz: float | None
    interval: list
    dimensionless: dict
    message: str
    warnings: list = dataclasses.field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-friendly dict."""
        return dataclasses.asdict(self)


def _unit_of(case: Case, key: str) -> str:
    from flexitube.case.case import _unit

    parts = tuple(p.split("[")[0] for p in key.split("."))
    return _unit(parts)


def critical_value(case: Case, key: str | None = None, *, low: float | None = None,
                   high: float | None = None, n_scan: int = 9) -> CriticalResult:
    """First value of the numeric case key ``key`` (default ``critical.param``), going from
    ``low`` to ``high`` (either order), at which the equilibrium loses stability: the
    spectrum of the case linearised about its equilibrium (flexitube.dynamics.linearise) is
    scanned at ``n_scan`` points and the crossing of the least stable eigenvalue located by
    Brent's method to ``critical.tolerance`` (relative;
    :func:`flexitube.dynamics.linearise.critical_parameter`, equilibria warm-started from
    the nearest value solved). Flutter if the critical mode oscillates, divergence if it is
    static.

    ``low`` defaults to ``critical.low`` or 0; ``high`` to ``critical.high`` or, when not
    given, the interval is doubled from max(2 × the case value, 1) until stability is lost
    (at most 6 doublings).
    """
    from flexitube.dynamics import bloch
    from flexitube.dynamics.bloch import ELEMENTS_PER_WAVELENGTH
    from flexitube.dynamics.linearise import SteadyStates, bands_at_rest, critical_parameter

    key = key or case.critical.param
    base = case.numeric(key)
    lo = low if low is not None else (case.critical.low if case.critical.low is not None else 0.0)
    hi = high if high is not None else case.critical.high
    if hi is not None and hi == lo:
        raise ParameterError("--high", f"must differ from the lower end ({lo:g})", hi)
    fixed = steady(case)

    def make(x):
        return system(fixed.with_value(key, float(x)))

    states = SteadyStates(make, steps=4)
    tol = case.critical.tolerance
    if hi is None:
        top = max(2 * abs(base), 1.0, abs(lo) + 1.0)
        tops = [lo + top * 2**k for k in range(7)]
    else:
        tops = [hi]
    unit = _unit_of(case, key)
    u = f" {unit}" if unit else ""
    found, start = None, lo
    try:
        for b in tops:
            found = critical_parameter(make, start, b, n_scan=n_scan,
                                       xtol=tol * max(abs(start), abs(b), 1e-300),
                                       states=states)
            if found is not None:
                break
            start = b
    except RuntimeError as exc:  # an equilibrium that Newton cannot find
        raise ParameterError("case", f"no static equilibrium found ({exc})") from None
    if found is None:
        return CriticalResult(key, None, unit, None, None, [lo, tops[-1]], {},
                              f"{key}: stable over [{lo:g}, {tops[-1]:g}]{u}")
    xc, kind = found.value, found.kind
    tail = " (already unstable at the lower end)" if xc == lo else ""
    freq = found.frequency / (2 * np.pi) if kind == "flutter" else 0.0
    groups = {}
    if key == "fluid.speed":
        g = fixed.with_value(key, xc).dimensionless()
        groups = {"u": g["u"], "beta": g["beta"]}
    what = f"flutter at {freq:.4g} Hz" if kind == "flutter" else "divergence"
    extra = f" (u = {groups['u']:.4g}, β = {groups['beta']:.3g})" if groups else ""
    warnings = []
    s_c, e_c = states.eq(xc)
    w8, w_top = bands_at_rest(s_c, e_c.state)
    if kind == "flutter" and found.frequency > w8:
        warnings.append(
            f"the critical mode ({freq:.4g} Hz) has fewer than {ELEMENTS_PER_WAVELENGTH} "
            f"elements per wavelength (this grid resolves up to {w8 / (2 * np.pi):.4g} Hz): "
            "its critical value is a coarse estimate; refine discretisation.elements")
    if found.unresolved is not None:
        x_u, g_u, w_u = found.unresolved
        if w_u > bloch.SECOND_SPECTRUM_FRACTION * bloch.shear_cutoff(s_c.tube):
            nature = ("in the second (shear) spectrum, which no grid judges: its damping "
                      "rate at the open end is tiny and of either sign on every grid")
        else:
            nature = (f"with fewer than {ELEMENTS_PER_WAVELENGTH} elements per wavelength: "
                      "refine discretisation.elements to resolve it")
        warnings.append(
            f"a mode above the band in which this grid judges stability "
            f"({w_u / (2 * np.pi):.4g} Hz, band {w_top / (2 * np.pi):.4g} Hz) grows at "
            f"{g_u:.3g} 1/s from {key} = {x_u:.4g}{u}; it is {nature} "
            "(docs/theory/discretisation.md §9)")
    return CriticalResult(key, float(xc), unit, kind, float(freq), [lo, float(b)], groups,
                          f"critical {key} = {xc:.6g}{u}: {what}{extra}{tail}", warnings)
