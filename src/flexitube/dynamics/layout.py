"""Cell layout of the Newton unknowns: one cell per node holding (Δr_i, ξ_i, Δχ_i, μ_{i−1}).

Cell i carries the node-i position increment (3), the rotation increment of element i (3),
and, with fluid, the node-i label increment Δχ_i and the pressure multiplier μ_{i−1} of the
element *upstream* of node i (cell 0 of an open tube has no multiplier). Pairing μ_{e} with
χ_{e+1} puts the non-zero ∂g_e/∂χ_{e+1} = −1 (and its transpose) inside the diagonal block,
so every leading block of the saddle-point Jacobian is non-singular and block elimination
needs no pivoting across blocks (with μ_e beside χ_e a prescribed inlet label leaves the
first block singular), while each element's terms still span only cells e and e+1.
Slots without a variable (element N of an open tube, supports, the prescribed inlet label,
padding) are *fixed*: their residual row is ``X − X_prescribed``. ``b`` consecutive cells form
a super-block so that the Jacobian is block-tridiagonal (``b`` = 2 when the flow area depends
on curvature, else 1).
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np

from flexitube._jax import jnp
from flexitube.dynamics.system import TubeSystem


@dataclasses.dataclass(frozen=True)
class Layout:
    n_cells: int  # padded
    cell: int  # 6 (no fluid) or 8
    b: int  # cells per super-block
    fixed: np.ndarray  # (n_cells, cell) bool
    scale: object  # (cell,) variable scales for the convergence test (inf: ignored)
    # pressure floor (Pa) of the multipliers' relative convergence test (None: no fluid);
    # see flexitube.dynamics.newton.MU_RTOL
    mu_floor: object = None  # scalar (traced under jit) or None
    # round-off level (Pa) of the multipliers in a time step's solve (None: not a time
    # step); see flexitube.dynamics.newton.MU_NOISE
    mu_noise: object = None

    @property
    def n_blocks(self):
        return self.n_cells // self.b

    @property
    def block(self):
        return self.b * self.cell


def make_layout(sys: TubeSystem, *, fix_inlet_label: bool = True, gauge: bool = False) -> Layout:
    """Layout of ``sys``; ``gauge=True`` (statics, linearisation) also fixes, for cyclic
    tubes, node 0, the frame of element 0 and the label χ₀, and for open tubes without a
    clamped end the twist of element 0: this removes the rigid motions and the uniform
    relabelling (null directions of the static problem)."""
    cs = 8 if sys.has_fluid else 6
    b = 2 if sys.area_uses_curvature else 1
    nn, N = sys.n_nodes, sys.n_elements
    ncp = -(-nn // b) * b
    fixed = np.zeros((ncp, cs), bool)
    fixed[nn:] = True
    fixed[N:, 3:6] = True
    if cs == 8 and not sys.cyclic:
        fixed[0, 7] = True
    if sys.cyclic and gauge:
        fixed[0, 0:6] = True
        if sys.has_fluid:
            fixed[0, 6] = True
    if gauge and not sys.cyclic and not (sys.left.clamped or sys.right.clamped):
        fixed[0, 3] = True  # rigid twist about the axis (pinned/free ends) is a null mode
    if not sys.cyclic:
        fixed[0, 0:3] = sys.left.position
        fixed[nn - 1, 0:3] = sys.right.position
        if sys.has_fluid:
            if sys.open_flow:
                fixed[0, 6] = fix_inlet_label
            else:  # closed ends: no through-flow
                fixed[0, 6] = True
                fixed[nn - 1, 6] = True
    ds = sys.ds
    A0 = sys.tube.area_law.A0 if sys.has_fluid else 1.0
    EI = sys.tube.bending_stiffness
    # NumPy unless under a trace: the analyses call this per evaluation, outside jit, where
    # a dozen eager JAX operations cost milliseconds
    L = sys.length
    xp = jnp if any(isinstance(x, jax.core.Tracer) for x in (ds, A0, EI, L)) else np
    if xp is np:
        ds, A0, EI, L = (np.asarray(x, dtype=float) for x in (ds, A0, EI, L))
    one = xp.ones(())
    scale = xp.stack([ds * one, ds * one, ds * one, one, one, one, A0 * ds * one,
                      xp.inf * one][:cs])
    # μ (Pa) has no fixed scale (the pressure level is the solution's): it is tested
    # relative to max|μ| + EI_min/(A0 L²), the pressure whose thrust A0 p is the tube's
    # Euler-buckling load scale (never 0, so a fluid at rest still has a floor). Not for
    # cyclic tubes: at the straight periodic state the mean pressure is undetermined (the
    # constraint is degenerate, docs/theory/discretisation.md §8) and would never converge.
    mu_floor = None
    if sys.has_fluid and not sys.cyclic:
        mu_floor = xp.min(xp.asarray(EI)) / (A0 * L**2)
    return Layout(ncp, cs, b, fixed, scale, mu_floor)


def to_cells(lay: Layout, sys: TubeSystem, r, w, chi=None, mu=None):
    """Pack node/element arrays into the (n_cells, cell) array (missing slots are 0)."""
    nn, N = sys.n_nodes, sys.n_elements
    X = jnp.zeros((lay.n_cells, lay.cell))
    X = X.at[:nn, 0:3].set(r).at[:N, 3:6].set(w)
    if lay.cell == 8:
        X = X.at[:nn, 6].set(chi)
        X = X.at[:, 7].set(jnp.roll(mu, 1)) if sys.cyclic else X.at[1:nn, 7].set(mu)
    return X


def from_cells(lay: Layout, sys: TubeSystem, X):
    """Inverse of :func:`to_cells`: (r, w, chi, mu) (chi, mu are zeros without fluid).
    NumPy in, NumPy out."""
    xp = np if isinstance(X, np.ndarray) else jnp
    nn, N = sys.n_nodes, sys.n_elements
    r = X[:nn, 0:3]
    w = X[:N, 3:6]
    if lay.cell == 8:
        mu = xp.roll(X[:nn, 7], -1) if sys.cyclic else X[1:nn, 7]
        return r, w, X[:nn, 6], mu
    return r, w, xp.zeros(nn), xp.zeros(N)


def blocks(lay: Layout, X):
    return X.reshape(lay.n_blocks, lay.block)


def unblocks(lay: Layout, Xb):
    return Xb.reshape(lay.n_cells, lay.cell)


def inlet_slot(sys: TubeSystem):
    """(cell, slot) of the inlet label χ₀."""
    return 0, 6
