"""Ensembles: many systems of one structure simulated in one compiled, vmapped call.

The systems differ only in their values (stiffnesses, densities, flow speeds, loads,
damping, …; :class:`~flexitube.dynamics.system.TubeSystem` keeps them as data), so their
time loops are one program: :func:`simulate_ensemble` stacks them along a leading axis and
runs the chunk loop of :mod:`flexitube.dynamics.simulate` under ``jax.vmap``. The Newton
iterations of the members run side by side (a member that has converged waits for the
others); the implicit integrator refreshes the members' Jacobians together, when any of them
needs it (``ImplicitMidpoint.ensemble_axis``), which keeps the refresh a branch.
"""

from __future__ import annotations

import dataclasses
from functools import partial

import jax
import numpy as np

from flexitube._jax import jnp
from flexitube.dynamics.simulate import WORK_KINDS, Solution, _run_chunk
from flexitube.dynamics.state import State
from flexitube.dynamics.system import TubeSystem
from flexitube.errors import ParameterError

AXIS = "ensemble"


def stack(trees: list):
    """Stack pytrees of one structure along a new leading axis (ParameterError if their
    structures, e.g. the tube structures of systems, differ)."""
    treedefs = {jax.tree.structure(t) for t in trees}
    if len(treedefs) != 1:
        raise ParameterError("systems", "must all have one structure (grid, topology, ends, "
                             "which terms exist) and differ only in values",
                             f"{len(treedefs)} structures")
    return jax.tree.map(lambda *xs: jnp.stack([jnp.asarray(x) for x in xs]), *trees)


@partial(jax.jit, static_argnums=(7, 8))
def _run_chunk_ensemble(systems, integ, carries, n_valid, save_every, last_steps, t_start,
                        n_frames: int, watch: bool):
    def one(sys, carry):
        return _run_chunk(sys, integ, carry, n_valid, save_every, last_steps, t_start,
                          n_frames, watch)

    return jax.vmap(one, axis_name=AXIS)(systems, carries)


def simulate_ensemble(systems: list[TubeSystem], integrator, states0: list[State], *,
                      t1: float, save_every: int = 1, chunk_frames: int = 64) -> Solution:
    """Integrate every system of ``systems`` (one structure, different values) from its
    state in ``states0`` to ``t1`` (s) in one compiled call per chunk, saving every
    ``save_every`` steps (as :func:`~flexitube.dynamics.simulate.simulate`; the
    well-posedness watch is not run).

    Returns a :class:`~flexitube.dynamics.simulate.Solution` whose frames have a leading
    member axis (member, frame, …), ``final`` the stacked final states and ``stats`` with
    per-member ``newton_failures`` and ``finite`` (bool) arrays."""
    if len(systems) != len(states0) or not systems:
        raise ParameterError("states0", "must give one state per system", len(states0))
    sys_b = stack(list(systems))
    if hasattr(integrator, "ensemble_axis"):
        integrator = dataclasses.replace(integrator, ensemble_axis=AXIS)
    if hasattr(integrator, "prepare"):
        states0 = [integrator.prepare(s, st) for s, st in zip(systems, states0, strict=True)]
    st_b = stack(list(states0))
    dt = float(integrator.dt)
    t0 = float(np.asarray(st_b.t)[0])
    n_steps = int(round((float(t1) - t0) / dt))
    if n_steps < 1:
        raise ParameterError("t1", f"must exceed t0 + dt = {t0 + dt} s", t1)
    n_frames = n_steps // save_every + 1
    work = {k: jnp.zeros(len(systems), dtype=jnp.float64) for k in WORK_KINDS}
    carry = (st_b, work)
    chunks, done = [], 0
    final = st_b
    has_fluid = systems[0].has_fluid
    while done < n_frames:
        nf = min(chunk_frames, n_frames - done)
        last_steps = int(has_fluid) if done + nf == n_frames else save_every
        carry, last, frames = _run_chunk_ensemble(sys_b, integrator, carry, nf, save_every,
                                                  last_steps, t0, chunk_frames, False)
        chunks.append({k: np.asarray(v)[:, :nf] for k, v in frames.items()})
        final = last[0]
        done += nf
    frames = {k: np.concatenate([c[k] for c in chunks], axis=1) for k in chunks[0]}
    finite = np.isfinite(frames["position"]).reshape(len(systems), -1).all(axis=1)
    stats = {"steps": (n_frames - 1) * save_every,
             "newton_failures": frames["newton_failures"].sum(axis=1), "finite": finite}
    s0 = systems[0]
    return Solution(frames, final, stats, {"s_node": s0.s_node(), "s_element": s0.s_element()})
