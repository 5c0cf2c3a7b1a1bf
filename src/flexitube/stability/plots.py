"""Figures of the classical stability analysis (matplotlib, PNG; no pyplot, no GUI backend).

Every function returns a :class:`matplotlib.figure.Figure` and, given ``path``, saves it (PNG at
``dpi``).  Dimensionless Païdoussis groups throughout (validation.md): u flow speed, ω
frequency with η ∝ e^{iωτ} (stable ⇔ Im ω > 0), β mass ratio, ξ = x/L.

* :func:`argand` -- loci of the lowest eigenfrequencies in the complex ω plane as u grows
  (Païdoussis 1998, Fig. 3.8 style);
* :func:`omega_curves` -- Re ω(u) and Im ω(u) of the same modes;
* :func:`neutral_plot` -- the u_cr(β) curve: every traced branch, folds, the physical lower
  envelope and the restabilisation windows (Fig. 3.10 style);
* :func:`mode_shapes` -- modal shapes φ(ξ) at a flow speed (real and imaginary parts and the
  envelope |φ|).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from flexitube.stability import chebyshev
from flexitube.stability.classical import ClassicalModel, ClassicalPipe

__all__ = ["argand", "mode_shapes", "neutral_plot", "omega_curves", "track_modes"]


def _save(fig: Figure, path, dpi: int) -> Figure:
    if path is not None:
        fig.savefig(path, dpi=dpi, format="png")
    return fig


def _spectrum_of(pipe, u_values, n):
    """The ω(u) callable of a ClassicalPipe, or ``pipe`` itself if it is already one."""
    if callable(pipe) and not isinstance(pipe, ClassicalPipe):
        return pipe
    return ClassicalModel(pipe, n, u_max=float(np.max(u_values)) if u_values.size else 1.0).omega


def _title(pipe) -> str:
    if isinstance(pipe, ClassicalPipe):
        return f"{pipe.bc}, β = {pipe.beta:g}"
    return getattr(pipe, "title", "")


def track_modes(pipe, u_values, count: int = 4, n: int | None = None):
    """ω_j(u) of the ``count`` lowest modes (Re ω ≥ 0), followed by nearest-neighbour matching.

    ``pipe`` is a :class:`ClassicalPipe` or any ``spectrum(u) -> ω`` callable of the
    :mod:`.critical` contract (e.g. the geometric model's
    :func:`flexitube.stability.geometric.dimensionless_spectrum_function`); the same holds for
    :func:`argand` and :func:`omega_curves`.

    Returns a complex array (len(u_values), count).  Dimensionless.  Branches are matched from
    one u to the next by the smallest |Δω| (the u step should be small against the spacing of
    the modes).
    """
    u_values = np.asarray(u_values, dtype=float)
    spectrum = _spectrum_of(pipe, u_values, n)
    out = np.full((u_values.size, count), np.nan + 0j)
    prev = None
    for i, u in enumerate(u_values):
        w = np.asarray(spectrum(u))
        w = w[w.real >= -1e-9 * np.maximum(1.0, np.abs(w))]
        w = w[np.argsort(np.abs(w))]
        if prev is None:
            cur = w[:count]
        else:
            pool = list(w[: 3 * count])
            cur = np.full(count, np.nan + 0j)
            for j in np.argsort(np.abs(prev)):
                if not pool or np.isnan(prev[j]):
                    continue
                k = int(np.argmin(np.abs(np.array(pool) - prev[j])))
                cur[j] = pool.pop(k)
        out[i, : len(cur)] = cur
        prev = out[i]
    return out


def argand(pipe, u_values, *, count: int = 4, n: int | None = None,
           path=None, dpi: int = 120) -> Figure:
    """Argand diagram: Im ω against Re ω of the lowest ``count`` modes for u in ``u_values``.

    Points are coloured by u; the loci cross Im ω = 0 (dashed) where the pipe loses or regains
    stability.  Returns the Figure (saved to ``path`` if given).
    """
    u_values = np.asarray(u_values, dtype=float)
    w = track_modes(pipe, u_values, count, n)
    fig = Figure(figsize=(6.4, 4.8))
    ax = fig.add_subplot()
    for j in range(w.shape[1]):
        ax.plot(w[:, j].real, w[:, j].imag, lw=1.0, color="0.6", zorder=1)
        sc = ax.scatter(w[:, j].real, w[:, j].imag, c=u_values, s=8, cmap="viridis", zorder=2)
    fig.colorbar(sc, ax=ax, label="u")
    ax.axhline(0.0, color="k", ls="--", lw=0.8)
    ax.set_xlabel("Re ω")
    ax.set_ylabel("Im ω   (stable > 0)")
    ax.set_title(_title(pipe))
    return _save(fig, path, dpi)


def omega_curves(pipe, u_values, *, count: int = 4, n: int | None = None,
                 path=None, dpi: int = 120) -> Figure:
    """Re ω(u) (top) and Im ω(u) (bottom) of the lowest ``count`` modes."""
    u_values = np.asarray(u_values, dtype=float)
    w = track_modes(pipe, u_values, count, n)
    fig = Figure(figsize=(6.4, 6.0))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for j in range(w.shape[1]):
        ax1.plot(u_values, w[:, j].real, lw=1.2, label=f"mode {j + 1}")
        ax2.plot(u_values, w[:, j].imag, lw=1.2)
    ax2.axhline(0.0, color="k", ls="--", lw=0.8)
    ax1.set_ylabel("Re ω")
    ax2.set_ylabel("Im ω   (stable > 0)")
    ax2.set_xlabel("u")
    ax1.legend(fontsize=8)
    ax1.set_title(_title(pipe))
    return _save(fig, path, dpi)


def neutral_plot(curve, *, path=None, dpi: int = 120) -> Figure:
    """u_cr(β): traced branches (thin), folds (dots), lower envelope (thick), windows (bars).

    ``curve`` is a :class:`flexitube.stability.neutral.NeutralCurve`.  The β = 0 value is
    drawn as a separate marker: the branches tend to u ≈ 4.19 as β → 0⁺ while u_cr(0) = 4.48
    (destabilisation paradox).
    """
    fig = Figure(figsize=(6.4, 4.8))
    ax = fig.add_subplot()
    for k, b in enumerate(curve.branches):
        ax.plot(b.beta, b.u, color="tab:blue", lw=0.9, alpha=0.8,
                label="neutral curves (all branches)" if k == 0 else None)
    for ud in curve.divergence:
        ax.axhline(ud, color="tab:purple", lw=0.9, ls=":", label="divergence")
    folds = curve.folds
    if folds:
        fb, fu = zip(*folds, strict=True)
        ax.plot(fb, fu, "o", ms=4, color="tab:red", label="folds")
    beta = np.asarray(curve.beta)
    ucr = np.asarray(curve.u_cr, dtype=float)
    pos = beta > 0
    env_b, env_u = beta[pos], ucr[pos].copy()
    # the envelope jumps at the upper fold of each S-segment: do not draw a vertical chord
    if env_u.size > 2:
        jump = np.abs(np.diff(env_u))
        big = np.nonzero(jump > 5 * np.median(jump) + 0.2)[0]
        env_b = np.insert(env_b, big + 1, np.nan)
        env_u = np.insert(env_u, big + 1, np.nan)
    ax.plot(env_b, env_u, color="k", lw=2.0, label="first loss u_cr (envelope)")
    if np.any(~pos) and np.isfinite(ucr[~pos][0]):
        ax.plot(beta[~pos], ucr[~pos], "s", color="k", ms=6, clip_on=False,
                label="β = 0 (Beck's column)")
    first = True
    for b, wins in zip(beta, curve.windows, strict=True):
        for w in wins:
            top = curve.u_max if w[1] is None else w[1]
            ax.plot([b, b], [w[0], top], color="tab:green", lw=1.5, alpha=0.7,
                    label="restabilisation windows" if first else None)
            first = False
    ax.set_xlabel("β")
    ax.set_ylabel("u")
    ax.set_ylim(0, curve.u_max)
    span = beta.max() - beta.min()
    ax.set_xlim(beta.min() - 0.01 * span, beta.max() + 0.01 * span)
    ax.set_title(f"neutral curve, {curve.pipe.bc}")
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles, strict=True))
    ax.legend(uniq.values(), uniq.keys(), fontsize=8, loc="upper left")
    return _save(fig, path, dpi)


def mode_shapes(pipe: ClassicalPipe, u: float, *, count: int = 3, n: int | None = None,
                points: int = 201, path=None, dpi: int = 120) -> Figure:
    """Shapes φ_j(ξ) of the ``count`` lowest modes at flow speed u (one panel per mode).

    Each panel shows Re φ, Im φ and ±|φ| (the envelope of the travelling/standing motion
    Re[φ e^{iωτ}]), normalised to max|φ| = 1, interpolated to ``points`` points.
    """
    model = ClassicalModel(pipe, n, u_max=max(float(u), 1.0))
    omega, shapes = model.modes(u)
    order = np.argsort(np.abs(omega))[:count]
    xi = np.linspace(0.0, 1.0, points)
    fig = Figure(figsize=(6.4, 2.2 * len(order) + 0.6))
    axes = np.atleast_1d(fig.subplots(len(order), 1, sharex=True))
    for ax, j in zip(axes, order, strict=True):
        phi = chebyshev.interpolate(shapes[:, j], xi)
        ax.plot(xi, phi.real, label="Re φ")
        ax.plot(xi, phi.imag, label="Im φ")
        ax.fill_between(xi, -np.abs(phi), np.abs(phi), color="0.85", label="±|φ|")
        ax.set_ylabel("φ")
        w = omega[j]
        ax.set_title(f"ω = {w.real:.4g} {'+' if w.imag >= 0 else '−'} {abs(w.imag):.3g} i",
                     fontsize=9)
    axes[0].legend(fontsize=8, loc="upper left")
    axes[-1].set_xlabel("ξ = x/L")
    fig.suptitle(f"{pipe.bc}, β = {pipe.beta:g}, u = {u:g}")
    fig.tight_layout()
    return _save(fig, path, dpi)
