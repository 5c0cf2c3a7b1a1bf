"""``simulate``: the whole time loop, jitted and chunked so results can be written as it goes.

Each chunk is one compiled call running ``chunk_frames`` saved frames of ``save_every`` steps
in a nested ``lax.scan`` (no Python work per step). After each chunk the frames (NumPy, the
names of docs/dev/results-contract.md) are handed to ``callback`` or yielded by
:func:`iter_simulate`, so a run that dies keeps what was already written. An integrator with
an ``advance(system, state, n)`` method (:class:`~flexitube.dynamics.explicit.ExplicitVerlet`:
half drifts merged across steps) runs a frame's steps in its own loop; the others are stepped
one ``step`` at a time.

Well-posedness watch (issue 3, docs/theory/discretisation.md §8.1): when the flow area depends
on the curvature, every step also evaluates the effective bending stiffness
K_eff = EI − p|Γ|∂²A/∂κ² of every element (:mod:`flexitube.dynamics.wellposed`, inside the
compiled loop); the first time it turns negative is reported with the frames, and the run
stops after that chunk with ``stats["status"]`` = a one-line "ill-posed …" message (frames
after that instant are not returned) instead of blowing up at the grid scale.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator

import jax
import numpy as np

from flexitube._jax import jnp
from flexitube.dynamics.diagnostics import frame
from flexitube.dynamics.discrete import inflow_flux
from flexitube.dynamics.state import State, mass_factor
from flexitube.dynamics.system import TubeSystem
from flexitube.errors import ParameterError

WORK_KINDS = ("inflow", "outlet", "dissipation", "loads")


@dataclasses.dataclass
class Solution:
    """Result of :func:`simulate`: ``frames`` (dict name → array with a leading time axis),
    ``final`` (the :class:`State` at t1), ``stats`` (steps, Newton iterations, failures,
    status) and ``static`` (``s_node``, ``s_element``, m)."""

    frames: dict
    final: State
    stats: dict
    static: dict

    def __getitem__(self, name):
        return self.frames[name]


def _watch(sys):
    """Whether the well-posedness check applies (static): fluid and a curvature-dependent
    flow area."""
    return bool(sys.has_fluid and sys.area_uses_curvature)


def _margin_event(sys, state, mu):
    """(min K_eff (N m²), t, element, p (Pa)) of the state at t_k with its pressure μ_k."""
    from flexitube.dynamics.wellposed import discrete_margin

    m = discrete_margin(sys, state.config, mu)
    e = jnp.argmin(m)
    return m[e], state.t, e, -mu[e]


def _merge_event(ev, new):
    """Keep the first event with K < 0 (``ev`` already negative wins)."""
    take = (ev[0] >= 0) & (new[0] < 0)
    return tuple(jnp.where(take, b, a) for a, b in zip(ev, new, strict=True))


def _add_work(work, parts):
    """The run's work sums (WORK_KINDS) plus an integrator's work by kind (J)."""
    w = dict(work)
    for k, v in parts.items():
        key = "inflow" if k == "inlet" else k
        w[key] = w[key] + v
    return w


def _one_step(sys, integ, carry, watch=False):
    state, work = carry
    new, info = integ.step(sys, state)
    w = _add_work(work, info.get("work", {}))
    half = jnp.zeros(())
    if sys.has_fluid and sys.open_flow:
        # work of the inlet reaction R_k (generalised force on the prescribed label at t_k,
        # = Φ-weighted Bernoulli head ½ρU² + p at the inlet) at the prescribed rate Φ₀(t_k);
        # its first half belongs to the frame at t_k
        inlet_work = info["inlet_reaction"] * inflow_flux(sys, state.t) * integ.dt
        w["inflow"] = w["inflow"] + inlet_work
        half = 0.5 * inlet_work
    stats = (info["iterations"], info["converged"])
    if watch:
        ev = _margin_event(sys, state, info["mu"])
    else:
        ev = _no_event()
    return (new, w), (info["mu"], half, ev), stats


def _run_chunk(sys, integ, carry, n_valid, save_every, last_steps, t_start, n_frames: int,
               watch: bool = False):
    """``n_frames`` (static) frames, of which the first ``n_valid`` are computed; each frame
    advances ``save_every`` (traced) steps, the last one ``last_steps``: ``save_every`` when
    another chunk follows (it starts there); at the end of the run 1 with fluid (the step
    from the final state only supplies that frame's μ and inlet half-work; the state it
    reaches is discarded) and 0 without (no μ, no inflow: that step would be pure cost, one
    implicit step in a 12-step run). Static chunk sizes → one compile per system structure,
    whatever the run length or saving interval."""

    # without fluid the mass matrix is constant: factorise it once for all the chunk's frames
    mfac = None if sys.has_fluid else mass_factor(sys, carry[0].config, carry[0].t)

    def frame_body(c, k):
        def advance(c):
            # an integrator with its own multi-step loop (ExplicitVerlet: merged drifts); no
            # fluid, so no μ, no inlet half-work and no well-posedness events
            trips = jnp.where(k == n_valid - 1, last_steps, save_every)
            st2, dw = integ.advance(sys, c[0], trips)
            return ((st2, _add_work(c[1], dw)), c[0].mu, jnp.zeros(()),
                    (trips > 0).astype(int), jnp.zeros((), int), _no_event())

        def active(c):
            if hasattr(integ, "advance") and not sys.has_fluid and not watch:
                return advance(c)
            # one copy of the step in the compiled graph (compile time, −25–35 %): the
            # frame's μ_k and inlet half-work come from the loop's first iteration
            def inner(i, acc):
                cc, it_max, fails, ev_, mu0, half0 = acc
                cc2, (mu, half, ev2), (it2, ok2) = _one_step(sys, integ, cc, watch)
                first = i == 0
                return (cc2, jnp.maximum(it_max, it2), fails + (~ok2), _merge_event(ev_, ev2),
                        jnp.where(first, mu, mu0), jnp.where(first, half, half0))

            init = (c, jnp.zeros((), int), jnp.zeros((), int), _no_event(), c[0].mu,
                    jnp.zeros(()))
            trips = jnp.where(k == n_valid - 1, last_steps, save_every)
            # a state that is no longer finite is not stepped on: its steps would only spend
            # every Newton iteration on overflowing numbers (the run is reported diverged
            # from the frames; a check per frame, not per step, costs nothing measurable)
            finite = jnp.isfinite(c[0].config.r).all() & jnp.isfinite(c[0].config.q).all()
            trips = jnp.where(finite, trips, 0)
            c2, it, fails, ev, mu, half = jax.lax.fori_loop(0, trips, inner, init)
            return c2, mu, half, it, fails, ev

        def idle(c):
            return (c, c[0].mu, jnp.zeros(()), jnp.zeros((), int), jnp.zeros((), int),
                    _no_event())

        def record(c, mu, half, it, fails, ev):
            st, w = c
            f = frame(sys, st, mu, mfac)
            # the inlet reaction at t_k is an impulse over [t_k − Δt/2, t_k + Δt/2]: its
            # first half belongs to the energy budget up to t_k
            half = jnp.where(st.t > t_start + 0.5 * integ.dt, half, 0.0)  # nothing before t0
            # work done on the system at each open end (J); their sum closes the budget
            f["energy_inlet_work"] = w["inflow"] + half
            f["energy_outlet_work"] = w["outlet"]
            f["energy_inflow_work"] = f["energy_inlet_work"] + f["energy_outlet_work"]
            f["energy_dissipated"] = -w["dissipation"]
            f["energy_load_work"] = w["loads"]
            f["newton_iterations"] = it
            f["newton_failures"] = fails
            # first step of this frame interval with K_eff < 0 (inf/−1 if none)
            f["illposed_margin"], f["illposed_time"], f["illposed_element"], \
                f["illposed_pressure"] = ev
            if watch:
                # explicit pressure-couple frequency of the frame's state (step limit
                # Δt ω_p < 2)
                from flexitube.dynamics.wellposed import pressure_couple_frequency

                f["pressure_couple_omega"] = pressure_couple_frequency(sys, st.config, mu)
            else:
                f["pressure_couple_omega"] = jnp.zeros(())
            return f

        def step_and_record(c):
            c2, mu, half, it, fails, ev = active(c)
            return c2, record(c, mu, half, it, fails, ev)

        def skip(c):
            # frames past the run's end are discarded: no diagnostics computed for them
            # (a short run in a 64-frame chunk costs its own frames only)
            f = jax.eval_shape(lambda c: record(c, *idle(c)[1:]), c)
            return c, jax.tree.map(lambda a: jnp.zeros(a.shape, a.dtype), f)

        c2, f = jax.lax.cond(k < n_valid, step_and_record, skip, c)
        st, w = c
        # frames keep the plain state (an integrator's solver cache stays in the carry only)
        st_plain = st.without_cache() if hasattr(st, "without_cache") else st
        return c2, (f, (st_plain, w))

    carry_end, (frames, carries) = jax.lax.scan(frame_body, carry, jnp.arange(n_frames))
    last = jax.tree.map(lambda x: x[n_valid - 1], carries)
    return carry_end, last, frames


def _no_event():
    """(K_min, t, element, p) of "no K_eff < 0 seen"."""
    return (jnp.asarray(jnp.inf), jnp.asarray(jnp.inf), jnp.asarray(-1),
            jnp.asarray(jnp.nan))


_run_chunk_jit = jax.jit(_run_chunk, static_argnums=(7, 8))

# persistent-cache hits seen while a chunk function is compiled (jax.monitoring events)
_CACHE_HITS = [0]


def _count_cache_hits(event, **kw):
    if event == "/jax/compilation_cache/cache_hits":
        _CACHE_HITS[0] += 1


jax.monitoring.register_event_listener(_count_cache_hits)


class Simulation:
    """A prepared run of :func:`simulate`: the compiled time loop of one tube structure and
    the run's bookkeeping. :meth:`compile` compiles (or loads from JAX's persistent
    compilation cache) the chunk loop and says how long it took, so that a front end can
    show it as its own phase; iterating runs the chunks (:func:`iter_simulate`).

    Arguments as :func:`iter_simulate`."""

    def __init__(self, system: TubeSystem, integrator, state0: State, *, t1: float,
                 save_every: int = 1, chunk_frames: int = 64, check_wellposed: bool = True):
        if hasattr(integrator, "check"):
            integrator.check(system)
        self.system, self.integrator = system, integrator
        self.dt = float(integrator.dt)
        self.t0 = float(state0.t)
        n_steps = int(round((float(t1) - self.t0) / self.dt))
        if n_steps < 1:
            raise ParameterError("t1", f"must exceed t0 + dt = {self.t0 + self.dt} s", t1)
        if save_every < 1:
            raise ParameterError("save_every", "must be an integer >= 1", save_every)
        self.save_every, self.chunk_frames = int(save_every), int(chunk_frames)
        self.n_frames = n_steps // self.save_every + 1
        self.watch = bool(check_wellposed) and _watch(system)
        self.check_flow = bool(check_wellposed) and system.has_fluid
        if hasattr(integrator, "prepare"):  # e.g. room for the implicit solver's Jacobian
            state0 = integrator.prepare(system, state0)
        work = {k: jnp.zeros((), dtype=jnp.float64) for k in WORK_KINDS}
        self.carry0 = (state0, work)
        #: the loop state after the chunk last yielded by :meth:`run`, from which the loop
        #: continues: (carry, frames done, stats); ``None`` when the loop stops after it
        self.resume_point = None
        self._compiled = None
        self.compile_seconds = None
        self.from_cache = False

    def _args(self, carry, nf, last_steps):
        return (self.system, self.integrator, carry, nf, self.save_every, last_steps,
                self.t0, self.chunk_frames, self.watch)

    def compile(self) -> float:
        """Compile the chunk loop (once; seconds, including tracing). ``from_cache`` tells
        whether XLA's executable came from the persistent compilation cache."""
        if self._compiled is None:
            import time

            hits = _CACHE_HITS[0]
            start = time.perf_counter()
            nf = min(self.chunk_frames, self.n_frames)
            lowered = _run_chunk_jit.lower(*self._args(self.carry0, nf, self.save_every))
            self._compiled = lowered.compile()
            self.compile_seconds = time.perf_counter() - start
            self.from_cache = _CACHE_HITS[0] > hits
        return self.compile_seconds

    def _chunk(self, carry, nf, last_steps):
        self.compile()
        args = self._args(carry, nf, last_steps)
        return self._compiled(*(a for i, a in enumerate(args) if i not in (7, 8)))

    def __iter__(self):
        return self.run()

    def run(self, start=None) -> Iterator[dict]:
        """Generator of frame chunks; its return value is (final State, stats).

        ``start``: a :attr:`resume_point` (carry, frames done, stats) of an earlier run of
        the same loop to continue from (default: the initial state). After each chunk it
        yields, :attr:`resume_point` is the loop state the next chunk starts from (``None``
        when no chunk follows), so that the run can be checkpointed and continued exactly
        (the carry includes the integrator's solver data)."""
        system, dt, save_every, watch = self.system, self.dt, self.save_every, self.watch
        if start is None:
            carry, done = self.carry0, 0
            stats = {"steps": 0, "max_newton_iterations": 0, "newton_failures": 0,
                     "status": "ok"}
        else:
            carry, done, stats = start[0], int(start[1]), dict(start[2])
        self.resume_point = None
        final = carry[0]
        while done < self.n_frames:
            nf = min(self.chunk_frames, self.n_frames - done)
            final_chunk = done + nf == self.n_frames
            last_steps = int(system.has_fluid) if final_chunk else save_every
            carry_end, last, frames = self._chunk(carry, nf, last_steps)
            frames = {k: np.asarray(v)[:nf] for k, v in frames.items()}
            done += nf
            # the chunk ran save_every steps past its last frame; keep going from there
            # unless this was the final frame (t1, one step past it), in which case the
            # state at t1 is `last`
            final = last[0]
            carry = carry_end
            stats["steps"] = (done - 1) * save_every
            stats["max_newton_iterations"] = max(stats["max_newton_iterations"],
                                                 int(frames["newton_iterations"].max()))
            stats["newton_failures"] += int(frames["newton_failures"].sum())
            event = stop_event(system, self.integrator, frames, save_every, watch=watch,
                               check_flow=self.check_flow)
            if event is not None:
                # stop at the first ill-posed / step-unstable instant: later frames are not
                # physics
                k, stats["status"] = event
                frames = {n: v[: k + 1] for n, v in frames.items()}
                stats["steps"] = (done - nf + k) * save_every
                self.resume_point = None
                yield frames
                break
            if watch:
                w = frames["pressure_couple_omega"]
                w = w[np.isfinite(w)]
                if w.size:
                    stats["max_dt_omega_p"] = max(stats.get("max_dt_omega_p", 0.0),
                                                  float(w.max()) * dt)
            ok = np.isfinite(frames["position"]).all()
            more = ok and done < self.n_frames
            self.resume_point = (carry, done, dict(stats)) if more else None
            yield frames
            if not ok:
                stats["status"] = "diverged (non-finite state)"
                if watch:
                    # the step limit is checked at saved frames only: a blow-up between
                    # frames
                    stats["status"] += (
                        f"; largest dt*omega_p at the saved frames "
                        f"{stats.get('max_dt_omega_p', 0.0):.3g} (the implicit step needs "
                        f"< 2 between frames too: save more often or reduce dt; "
                        f"docs/theory/discretisation.md §8.2)")
                break
        return final, stats


def iter_simulate(system: TubeSystem, integrator, state0: State, *, t1: float,
                  save_every: int = 1, chunk_frames: int = 64,
                  check_wellposed: bool = True) -> Iterator[dict]:
    """Generator of frame chunks (dict of NumPy arrays, leading axis = frame) from
    ``state0.t`` to ``t1`` (s), one frame every ``save_every`` steps (the first frame is the
    initial state). The generator's return value (``StopIteration.value``) is the final
    :class:`State` at t1 and the run statistics. A Newton solve that does not converge
    stops the run with a "Newton did not converge …" status, keeping the frames computed
    before it; a saved state with no flow area or a collapsed element, with an "outside
    the model's domain …" status. ``check_wellposed`` (default on) stops it with an
    "ill-posed …" status where the flow is faster than the shear or axial waves allow
    (:func:`flexitube.dynamics.wellposed.flow_margins`) and, when the flow area depends on
    the curvature, where K_eff < 0 or with a "time step too large …" status (module
    docstring). The loop of a tube structure is
    compiled once, whatever ``t1``, ``save_every`` or the values of the system
    (:class:`Simulation`)."""
    return Simulation(system, integrator, state0, t1=t1, save_every=save_every,
                      chunk_frames=chunk_frames, check_wellposed=check_wellposed).run()


def run_steps(system: TubeSystem, integrator, state0: State, n_steps: int) -> State:
    """The state after ``n_steps`` (static) steps of ``integrator`` from ``state0``: one
    ``lax.scan``, with no saving, chunking or checks — a pure function of the system's
    values and the initial state that ``jax.jit``, ``jax.vmap`` and (with
    ``ImplicitMidpoint(differentiable=True)``) ``jax.grad`` go through, e.g.
    d(tip deflection at t)/d(Young's modulus) (docs/user/tutorial.md)."""
    st = integrator.prepare(system, state0) if hasattr(integrator, "prepare") else state0

    def body(c, _):
        return integrator.step(system, c)[0], None

    st, _ = jax.lax.scan(body, st, None, length=int(n_steps))
    return st.without_cache() if hasattr(st, "without_cache") else st


def stop_event(system: TubeSystem, integrator, frames: dict, save_every: int, *,
               watch: bool, check_flow: bool):
    """(frame index, status message) of the earliest reason in a chunk of ``frames`` to stop
    a run (on the same frame, the first one listed: ill-posed or step-unstable with
    ``watch``, the flow conditions with ``check_flow``, outside the model's domain, a Newton
    solve that did not converge), or ``None``; what :class:`Simulation` checks after every
    chunk."""
    dt = float(integrator.dt)
    events = [_first_event(system, frames, dt) if watch else None,
              _flow_event(system, frames) if check_flow else None,
              _domain_event(system, frames),
              _newton_event(integrator, frames, save_every)]
    return min((e for e in events if e is not None), key=lambda e: e[0], default=None)


def _finite_frames(frames: dict) -> int:
    """How many leading frames have a finite state (the checks look at those only)."""
    finite = np.isfinite(frames["position"]).all(axis=tuple(range(1, frames["position"].ndim)))
    return int(np.argmin(finite)) if not finite.all() else len(finite)


def _first_violation(checks):
    """(frame, element, label, values) of the earliest violation among ``checks``, a list
    of (label, (frames × elements) bool array of violations, values); ``None`` if there is
    none (on the same frame, the first check listed)."""
    found = []
    for label, bad, values in checks:
        where = np.argwhere(bad)
        if where.size:
            found.append((int(where[0][0]), int(where[0][1]), label, values))
    return min(found, key=lambda f: f[0], default=None)


def _first_event(system: TubeSystem, frames: dict, dt: float):
    """(frame index, status message) of the first frame with K_eff < 0 during its steps or
    with Δt ω_p ≥ 2 at its state; ``None`` if neither (only frames with a finite state)."""
    from flexitube.dynamics.wellposed import time_step_message

    n_ok = _finite_frames(frames)
    bad = np.flatnonzero(frames["illposed_element"][:n_ok] >= 0)
    fast = np.flatnonzero(frames["pressure_couple_omega"][:n_ok] * dt >= 2.0)
    kb = int(bad[0]) if bad.size else None
    kt = int(fast[0]) if fast.size else None
    if kt is not None and (kb is None or kt <= kb):
        t = float(frames["time"][kt])
        msg = time_step_message(system, omega=float(frames["pressure_couple_omega"][kt]),
                                dt=dt, t=t, p_max=float(np.max(frames["pressure"][kt])),
                                flow_speed=_flow_speed(system, t))
        return kt, msg
    if kb is not None:
        return kb, _illposed_status(system, frames, kb)
    return None


def _domain_event(system: TubeSystem, frames: dict):
    """(frame index, status message) of the first saved frame whose state is outside the
    model's domain: an element with no flow area (A ≤ 0: the cross-section law pushed past
    a full collapse) or a collapsed element (|Γ| ≤ 0); ``None`` if none (only frames with a
    finite state)."""
    n_ok = _finite_frames(frames)
    stretch = np.linalg.norm(frames["strain_Gamma"][:n_ok], axis=-1)
    checks = [("the centre line of element {e} collapsed to a point (|Gamma| = {v:.3g})",
               stretch <= 0, stretch)]
    if "area" in frames:
        area = frames["area"][:n_ok]
        checks.insert(0, ("the flow area of element {e} (s = {s:.3g} m) reached {v:.3g} m^2 "
                          "<= 0: the cross-section law left its domain (check "
                          "cross_section.a_stretch / a_curvature)", area <= 0, area))
    first = _first_violation(checks)
    if first is None:
        return None
    k, e, text, values = first
    where = text.format(e=e, s=float(system.s_element()[e]), v=float(values[k, e]))
    return k, f"outside the model's domain at t = {float(frames['time'][k]):.6g} s: {where}"


def _newton_event(integrator, frames: dict, save_every: int):
    """(frame index, status message) of the first frame whose steps include a Newton solve
    that did not converge (the frame's state itself was computed before it, so it is kept;
    the next one is not physics); ``None`` if every solve converged."""
    bad = np.flatnonzero(frames["newton_failures"] > 0)
    if not bad.size:
        return None
    k = int(bad[0])
    n = int(frames["newton_failures"][k])
    tol, it = getattr(integrator, "tol", None), getattr(integrator, "max_iter", None)
    limits = "" if tol is None else f" (tolerance {tol:g}, at most {it} iterations)"
    return k, (f"Newton did not converge in {n} of the {save_every} steps after "
               f"t = {float(frames['time'][k]):.6g} s{limits}: reduce the time step or "
               "allow more iterations")


def _flow_event(system: TubeSystem, frames: dict):
    """(frame index, status message) of the first saved frame at which an element violates
    the shear or axial short-wave condition (:func:`flexitube.dynamics.wellposed.
    flow_margins`, with the frame's flow speed, pressure and area); ``None`` if none (only
    frames with a finite state)."""
    from flexitube.dynamics.wellposed import flow_ill_posed_message, flow_margins

    n_ok = _finite_frames(frames)
    if n_ok == 0:
        return None
    U, p, A = (frames[k][:n_ok] for k in ("flow_speed", "pressure", "area"))
    shear, axial = flow_margins(system.tube, U, p, A)
    first = _first_violation([("shear", shear < 0, shear), ("axial", axial < 0, axial)])
    if first is None:
        return None
    k, e, which, m = first
    return k, flow_ill_posed_message(system.tube, which=which, margin=float(m[k, e]),
                                     s=float(system.s_element()[e]),
                                     t=float(frames["time"][k]), speed=float(U[k, e]),
                                     p=float(p[k, e]))


def _flow_speed(system: TubeSystem, t: float):
    if not system.open_flow:
        return None
    return float(inflow_flux(system, t)) / float(system.tube.area_law.A0)


def _illposed_status(system: TubeSystem, frames: dict, k: int) -> str:
    from flexitube.dynamics.wellposed import ill_posed_message

    t = float(frames["illposed_time"][k])
    e = int(frames["illposed_element"][k])
    speed = _flow_speed(system, t)
    return ill_posed_message(system.tube, K=float(frames["illposed_margin"][k]),
                             s=float(system.s_element()[e]), t=t,
                             p=float(frames["illposed_pressure"][k]), flow_speed=speed)


def simulate(system: TubeSystem, integrator, state0: State, *, t1: float,
             save_every: int = 1, callback: Callable[[dict], None] | None = None,
             chunk_frames: int = 64, throw: bool = True,
             check_wellposed: bool = True) -> Solution:
    """Integrate ``system`` from ``state0`` to ``t1`` (s) with ``integrator``
    (:class:`~flexitube.dynamics.implicit.ImplicitMidpoint` or
    :class:`~flexitube.dynamics.explicit.ExplicitVerlet`), saving every ``save_every``
    steps. ``callback(frames)`` receives each chunk (NumPy dict) as soon as it is computed.
    Raises ``RuntimeError`` on a non-finite state, or an ill-posed / step-unstable one
    (``check_wellposed``, see :func:`iter_simulate`), if ``throw``."""
    gen = iter_simulate(system, integrator, state0, t1=t1, save_every=save_every,
                        chunk_frames=chunk_frames, check_wellposed=check_wellposed)
    chunks = []
    while True:
        try:
            ch = next(gen)
        except StopIteration as stop:
            final, stats = stop.value
            break
        chunks.append(ch)
        if callback is not None:
            callback(ch)
    frames = {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]}
    if throw and stats["status"] != "ok":
        raise RuntimeError(f"simulate: {stats['status']} at t = {frames['time'][-1]} s")
    static = {"s_node": system.s_node(), "s_element": system.s_element()}
    return Solution(frames, final, stats, static)
