"""``simulate``: the whole time loop, jitted and chunked so results can be written as it goes.

Each chunk is one compiled call running ``chunk_frames`` saved frames of ``save_every`` steps
in a nested ``lax.scan`` (no Python work per step). After each chunk the frames (NumPy, the
names of docs/dev/results-contract.md) are handed to ``callback`` or yielded by
:func:`iter_simulate`, so a run that dies keeps what was already written.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator

import jax
import numpy as np

from flexitube._jax import jnp
from flexitube.dynamics.diagnostics import frame
from flexitube.dynamics.discrete import inflow_flux
from flexitube.dynamics.state import State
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


def _one_step(sys, integ, carry):
    state, work = carry
    new, info = integ.step(sys, state)
    w = dict(work)
    if "work" in info:
        for k, v in info["work"].items():
            key = "inflow" if k == "inlet" else k
            w[key] = w[key] + v
    if sys.has_fluid and sys.open_flow:
        # work of the inlet reaction R_k (generalised force on the prescribed label at t_k,
        # = Φ-weighted Bernoulli head ½ρU² + p at the inlet) at the prescribed rate Φ₀(t_k)
        phi0 = inflow_flux(sys, state.t)
        w["inflow"] = w["inflow"] + info["inlet_reaction"] * phi0 * integ.dt
    stats = (info["iterations"], info["converged"])
    half = jnp.zeros(())
    if sys.has_fluid and sys.open_flow:
        half = 0.5 * info["inlet_reaction"] * inflow_flux(sys, state.t) * integ.dt
    return (new, w), (info["mu"], half), stats


def _run_chunk(sys, integ, carry, n_valid, save_every, t_start, n_frames: int):
    """``n_frames`` (static) frames, of which the first ``n_valid`` are computed; each frame
    advances ``save_every`` (traced) steps. Static chunk sizes → one compile per system
    structure, whatever the run length or saving interval."""

    def frame_body(c, k):
        def active(c):
            c1, (mu, half), (it, ok) = _one_step(sys, integ, c)

            def inner(_, acc):
                cc, it_max, fails = acc
                cc2, _, (it2, ok2) = _one_step(sys, integ, cc)
                return cc2, jnp.maximum(it_max, it2), fails + (~ok2)

            c2, it, fails = jax.lax.fori_loop(1, save_every, inner,
                                              (c1, it, (~ok).astype(int)))
            return c2, mu, half, it, fails

        def idle(c):
            return c, c[0].mu, jnp.zeros(()), jnp.zeros((), int), jnp.zeros((), int)

        c2, mu, half, it, fails = jax.lax.cond(k < n_valid, active, idle, c)
        st, w = c
        f = frame(sys, st, mu)
        # the inlet reaction at t_k is an impulse over [t_k − Δt/2, t_k + Δt/2]: its first
        # half belongs to the energy budget up to t_k
        half = jnp.where(st.t > t_start + 0.5 * integ.dt, half, 0.0)  # nothing before t0
        f["energy_inflow_work"] = w["inflow"] + half + w["outlet"]
        f["energy_dissipated"] = -w["dissipation"]
        f["energy_load_work"] = w["loads"]
        f["newton_iterations"] = it
        f["newton_failures"] = fails
        # frames keep the plain state (an integrator's solver cache stays in the carry only)
        st_plain = st.without_cache() if hasattr(st, "without_cache") else st
        return c2, (f, (st_plain, w))

    carry_end, (frames, carries) = jax.lax.scan(frame_body, carry, jnp.arange(n_frames))
    last = jax.tree.map(lambda x: x[n_valid - 1], carries)
    return carry_end, last, frames


_run_chunk_jit = jax.jit(_run_chunk, static_argnums=(6,))


def iter_simulate(system: TubeSystem, integrator, state0: State, *, t1: float,
                  save_every: int = 1, chunk_frames: int = 64) -> Iterator[dict]:
    """Generator of frame chunks (dict of NumPy arrays, leading axis = frame) from
    ``state0.t`` to ``t1`` (s), one frame every ``save_every`` steps (the first frame is the
    initial state). The generator's return value (``StopIteration.value``) is the final
    :class:`State` at t1 and the run statistics."""
    if hasattr(integrator, "check"):
        integrator.check(system)
    dt = float(integrator.dt)
    t0 = float(state0.t)
    n_steps = int(round((float(t1) - t0) / dt))
    if n_steps < 1:
        raise ParameterError("t1", f"must exceed t0 + dt = {t0 + dt} s", t1)
    if save_every < 1:
        raise ParameterError("save_every", "must be an integer >= 1", save_every)
    n_frames_total = n_steps // save_every + 1
    work = {k: jnp.zeros((), dtype=jnp.float64) for k in WORK_KINDS}
    if hasattr(integrator, "prepare"):  # e.g. room for the implicit solver's Jacobian cache
        state0 = integrator.prepare(system, state0)
    carry = (state0, work)
    done = 0
    stats = {"steps": 0, "max_newton_iterations": 0, "newton_failures": 0, "status": "ok"}
    final = state0
    while done < n_frames_total:
        nf = min(chunk_frames, n_frames_total - done)
        carry_end, last, frames = _run_chunk_jit(system, integrator, carry, nf, save_every,
                                                 t0, chunk_frames)
        frames = {k: np.asarray(v)[:nf] for k, v in frames.items()}
        done += nf
        # the chunk ran save_every steps past its last frame; keep going from there unless
        # this was the final frame (t1), in which case the state at t1 is `last`
        final = last[0]
        carry = carry_end
        stats["steps"] = (done - 1) * save_every
        stats["max_newton_iterations"] = max(stats["max_newton_iterations"],
                                             int(frames["newton_iterations"].max()))
        stats["newton_failures"] += int(frames["newton_failures"].sum())
        ok = np.isfinite(frames["position"]).all()
        yield frames
        if not ok:
            stats["status"] = "diverged (non-finite state)"
            break
    return final, stats


def simulate(system: TubeSystem, integrator, state0: State, *, t1: float,
             save_every: int = 1, callback: Callable[[dict], None] | None = None,
             chunk_frames: int = 64, throw: bool = True) -> Solution:
    """Integrate ``system`` from ``state0`` to ``t1`` (s) with ``integrator``
    (:class:`~flexitube.dynamics.implicit.ImplicitMidpoint` or
    :class:`~flexitube.dynamics.explicit.ExplicitVerlet`), saving every ``save_every``
    steps. ``callback(frames)`` receives each chunk (NumPy dict) as soon as it is computed.
    Raises ``RuntimeError`` on a non-finite state if ``throw``."""
    gen = iter_simulate(system, integrator, state0, t1=t1, save_every=save_every,
                        chunk_frames=chunk_frames)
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
