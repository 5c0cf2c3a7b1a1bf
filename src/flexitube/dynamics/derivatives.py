"""The semi-discrete equations of motion and their banded Jacobian: one compiled function per
tube structure, shared by the equilibrium solver and the linearisation.

About a configuration q (and a steady node flux Φ₀), in the exponential chart
q ⊕ y (nodes and labels translated, frames Λ exp(θ̂)) with the body angular velocity
ω = T(θ) θ̇ (:func:`~flexitube.model.rotations.dexp_so3`), the augmented Lagrangian

    ℒ(y, μ, ẏ) = L(q ⊕ y, v₀ + (ẏ_r, T(θ)ẏ_θ, ẏ_χ)) + Σ_e μ_e g_e(q ⊕ y),   v₀ = (0, 0, Φ₀),

and the non-conservative forces Q(y, ẏ) (rotational entries T(θ)ᵀτ) give the map

    Φ(y, μ, ẏ) = ( ∂ℒ/∂y + Q ,  ∂ℒ/∂μ = g ,  ∂ℒ/∂ẏ ),

whose value at y = ẏ = 0 is the static residual (equilibrium: ∂L/∂y + Q + Gᵀμ = 0, g = 0;
docs/theory/discretisation.md §7) and whose Jacobian holds every matrix of the linearised
equations M ÿ + C ẏ + K y − Gᵀδμ = 0 (second derivatives only):

    K = −∂(∂ℒ/∂y + Q)/∂y,   G = ∂g/∂y,   M = ∂(∂ℒ/∂ẏ)/∂ẏ,
    C = ∂(∂ℒ/∂ẏ)/∂y − ∂(∂ℒ/∂y + Q)/∂ẏ.

Unknowns are laid out in the cells of :mod:`flexitube.dynamics.layout`, each cell doubled:
(y, μ) slots first, then the ẏ slots, so the Jacobian is block-tridiagonal and comes from one
linearisation of Φ applied to 3 × (super-block size) colour seeds
(:func:`flexitube.dynamics.banded.jacobian_blocks`). Every slot is a variable here (supports,
the inlet label and gauges are chosen by the analyses, in NumPy): the function depends only
on the structure of the system, so every analysis of a tube structure shares one compile.
"""

from __future__ import annotations

import functools

import jax
import numpy as np

from flexitube._jax import jnp
from flexitube.dynamics import banded
from flexitube.dynamics import discrete as dd
from flexitube.dynamics.discrete import Config, Tangent
from flexitube.dynamics.layout import from_cells, make_layout, to_cells
from flexitube.dynamics.system import TubeSystem
from flexitube.model.rotations import dexp_so3, quat_exp, quat_mul


def _chart(sys: TubeSystem, lay, cfg: Config, flux, Z):
    """(configuration q ⊕ y, velocity, multipliers, θ) of the doubled cell array ``Z``."""
    c = lay.cell
    dr, th, dchi, mu = from_cells(lay, sys, Z[:, :c])
    vr, vth, vchi, _ = from_cells(lay, sys, Z[:, c:])
    cfg_y = Config(cfg.r + dr, quat_mul(cfg.q, quat_exp(th)), cfg.chi + dchi, cfg.vref)
    w = jnp.einsum("eij,ej->ei", dexp_so3(th), vth)
    vel = Tangent(vr, w, vchi + flux)
    return cfg_y, vel, mu, th


def equations(sys: TubeSystem, cfg: Config, flux, t, Z):
    """Φ(Z) (module docstring) on the doubled cells ``Z`` of shape (n_cells, 2·cell):
    rows of the (y, μ) slots ∂ℒ/∂y + Q and g, rows of the ẏ slots ∂ℒ/∂ẏ. ``flux`` (m³/s)
    is the steady node flux Φ₀ of the base state, ``t`` (s) the time of the loads."""
    lay = make_layout(sys)
    c = lay.cell

    def lagr(Zv):
        cfg_y, vel, mu, _ = _chart(sys, lay, cfg, flux, Zv)
        L = dd.lagrangian(sys, cfg_y, vel)
        if sys.has_fluid:
            L = L + jnp.sum(mu * dd.constraint(sys, cfg_y))
        return L

    out = jax.grad(lagr)(Z)
    if sys.nonconservative:
        cfg_y, vel, _, th = _chart(sys, lay, cfg, flux, Z)
        rates = dd.strain_rates(sys, cfg_y, vel) if sys.has_kv else None
        f = dd.nonconservative_force(sys, cfg_y, vel, t, rates)
        fw = jnp.einsum("eji,ej->ei", dexp_so3(th), f.w)  # T(θ)ᵀ τ
        zmu = jnp.zeros(sys.n_elements)
        out = out.at[:, :c].add(to_cells(lay, sys, f.r, fw, f.chi, zmu))
    return out


@jax.jit
def residual_and_jacobian(sys: TubeSystem, cfg: Config, mu, flux, t=0.0):
    """Φ and its Jacobian blocks at y = ẏ = 0 with multipliers ``mu`` (Pa, (N,)).

    Returns (Φ of shape (n_cells, 2·cell), (lower, diag, upper) of shape
    (n_blocks, B, B) with B = 2·b·cell) — see :func:`assemble` for the global matrix."""
    lay = make_layout(sys)
    c = lay.cell
    Z0 = jnp.zeros((lay.n_cells, 2 * c))
    if sys.has_fluid:
        Z0 = Z0.at[:, :c].set(to_cells(lay, sys, jnp.zeros((sys.n_nodes, 3)),
                                       jnp.zeros((sys.n_elements, 3)), jnp.zeros(sys.n_nodes),
                                       mu))
    nb, bc = lay.n_blocks, lay.b * 2 * c

    def fb(Zb):
        return equations(sys, cfg, flux, t, Zb.reshape(lay.n_cells, 2 * c)).reshape(nb, bc)

    (lo, d, up), val, _ = banded.jacobian_blocks(lambda Zb: (fb(Zb), None),
                                                 Z0.reshape(nb, bc), sys.cyclic, has_aux=True)
    return val.reshape(lay.n_cells, 2 * c), (lo, d, up)


# --------------------------------------------------------------------------- NumPy side


@functools.lru_cache(maxsize=64)
def _pattern(n_blocks: int, B: int, cyclic: bool):
    """(rows, cols) of every entry of the stacked (lower, diag, upper) blocks."""
    k = np.arange(n_blocks)
    i, j = np.meshgrid(np.arange(B), np.arange(B), indexing="ij")
    rows, cols = [], []
    for off in (-1, 0, 1):
        kc = k + off
        if cyclic:
            kc = kc % n_blocks
        rows.append((k[:, None, None] * B + i[None]).ravel())
        cols.append((kc[:, None, None] * B + j[None]).ravel())
    return np.concatenate(rows), np.concatenate(cols), n_blocks * B


def assemble(blocks, cyclic: bool):
    """The global sparse Jacobian (scipy CSR) of :func:`residual_and_jacobian`'s blocks; row
    and column index = cell·(2·cell) + part·cell + slot (part 0: y/μ, 1: ẏ), the flattened
    (n_cells, 2·cell) array. Exact zeros are dropped."""
    import scipy.sparse as sp

    lo, d, up = (np.asarray(a) for a in blocks)
    n_blocks, B, _ = d.shape
    rows, cols, n = _pattern(n_blocks, B, bool(cyclic))
    vals = np.concatenate([lo.ravel(), d.ravel(), up.ravel()])
    if not cyclic:
        keep = (cols >= 0) & (cols < n)
        rows, cols, vals = rows[keep], cols[keep], vals[keep]
    nz = vals != 0.0
    A = sp.coo_matrix((vals[nz], (rows[nz], cols[nz])), shape=(n, n)).tocsr()
    A.sum_duplicates()  # a cyclic system of 2 blocks meets its neighbour twice
    return A


def slot_index(sys: TubeSystem, part: int = 0) -> np.ndarray:
    """Global index (see :func:`assemble`) of every slot of the cell layout, (n_cells, cell),
    in part ``part`` (0: y and μ, 1: ẏ)."""
    lay = make_layout(sys)
    c = lay.cell
    return (np.arange(lay.n_cells)[:, None] * 2 * c + part * c + np.arange(c)[None, :])


def variable_slots(sys: TubeSystem) -> np.ndarray:
    """(n_cells, cell) bool: the slots that hold a variable of the discrete model (not
    padding, not the element slots of the last node of an open tube, not the missing
    multiplier of cell 0), before supports, inlet and gauges are applied."""
    lay = make_layout(sys)
    nn, N = sys.n_nodes, sys.n_elements
    var = np.ones((lay.n_cells, lay.cell), bool)
    var[nn:] = False
    var[N:, 3:6] = False
    if lay.cell == 8 and not sys.cyclic:
        var[0, 7] = False
    return var


def flat_index(sys: TubeSystem) -> np.ndarray:
    """(n_cells, 7) index of each (r, θ, χ) slot in the flat vector (r (n_nodes × 3),
    θ (N × 3), χ (n_nodes)) of :class:`~flexitube.dynamics.linearise.LinearSystem`
    (−1 where the slot is not a variable)."""
    lay = make_layout(sys)
    nn, N = sys.n_nodes, sys.n_elements
    out = -np.ones((lay.n_cells, 7), int)
    i = np.arange(nn)
    out[:nn, 0:3] = 3 * i[:, None] + np.arange(3)
    e = np.arange(N)
    out[:N, 3:6] = 3 * nn + 3 * e[:, None] + np.arange(3)
    if lay.cell == 8:
        out[:nn, 6] = 3 * nn + 3 * N + i
    return out
