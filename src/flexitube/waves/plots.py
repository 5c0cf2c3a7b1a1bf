"""Matplotlib figures of travelling waves and existence maps (PNG; never calls ``show``).

Functions take result objects and an optional ``ax``/``fig`` and return the figure, so the
CLI, the documentation script and users share them.
"""

from __future__ import annotations

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


#: A profile varying by at most this fraction of its size is drawn as constant
#: (:func:`is_uniform`). Profiles are computed in double precision (ε ≈ 2.2e-16) by ODE
#: integration at a relative tolerance of 1e-12 and root finding at 1e-15: a uniform field
#: comes out with a spread of ε to ~1e-11 of its size (a 1 kPa pressure varying by 7e-12 Pa),
#: which an auto-scaled axis would draw as a full-height wave. 1e-9 is a hundred times above
#: the integration tolerance and far below any variation a figure can show (a line width is
#: ~1e-3 of an axis) or the model resolves.
UNIFORM_RELATIVE = 1e-9


def is_uniform(values, scale: float = 0.0, rel: float = UNIFORM_RELATIVE) -> bool:
    """Whether ``values`` vary by round-off only: max − min ≤ ``rel`` × max(max |values|,
    ``scale``), ``scale`` in the units of ``values`` (e.g. the Bernoulli constant, Pa, for a
    pressure that is zero on average). An exactly constant profile is uniform; one with a
    non-finite value is not."""
    v = np.asarray(values, dtype=float)
    if v.size == 0 or not np.all(np.isfinite(v)):
        return False
    return float(np.ptp(v)) <= rel * max(float(np.max(np.abs(v))), abs(float(scale)))


def _profile_line(ax, xi, values, *, name: str, symbol: str, unit: str, factor: float = 1.0,
                  scale: float = 0.0, style: str = "-", colour: str = "C0", label=None,
                  where=(0.5, 0.5)):
    """Draw ``values`` (SI) against ξ (m) in ``unit`` (SI value × ``factor``); a profile
    that :func:`is_uniform` calls uniform is drawn as its mean, flat, with a note saying so."""
    v = np.asarray(values, dtype=float)
    if not is_uniform(v, scale):
        ax.plot(xi, v * factor, style, color=colour, label=label)
        return False
    mean = float(np.mean(v))
    ax.plot(xi, np.full_like(xi, mean * factor), style, color=colour, label=label)
    half = 0.05 * abs(mean * factor) or 1.0
    ax.set_ylim(mean * factor - half, mean * factor + half)
    ax.ticklabel_format(axis="y", useOffset=False)
    si = {"kPa": "Pa"}.get(unit, unit)
    spread = float(np.ptp(v))
    why = f" (its {spread:.2g} {si} variation is round-off)" if spread > 0 else ""
    ax.text(*where, f"{name} uniform, {symbol} = {mean:.6g} {si}{why}",
            transform=ax.transAxes, ha="center", va="center", fontsize="small", color=colour,
            bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none"})
    return True


def plot_profile(profile, path=None, *, title: str | None = None):
    """Three panels: centre line (m), curvature κ(ξ) (1/m), pressure p(ξ) (kPa) with |uΓ|
    (m/s), against ξ (m).

    ``profile`` is a :class:`~flexitube.waves.profile.WaveProfile`; writes PNG to ``path``
    when given. Planar waves show y(x); 3D waves the x–y and x–z projections. A curvature,
    pressure or flow speed that varies by round-off only (:func:`is_uniform`: relative to its
    size, the pressure also to the Bernoulli constant) is drawn flat at its mean and labelled
    "uniform" with its value, instead of an auto-scaled axis of noise.
    """
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 8.0), constrained_layout=True)
    P = profile.position
    ax = axes[0]
    if profile.angle is not None:
        ax.plot(P[:, 0], P[:, 1], "k-", lw=2)
        ax.set_ylabel("y (m)")
    else:
        ax.plot(P[:, 0], P[:, 1], "k-", lw=1.5, label="y")
        ax.plot(P[:, 0], P[:, 2], "C3-", lw=1.5, label="z")
        ax.legend(loc="best")
        ax.set_ylabel("y, z (m)")
    ax.set_xlabel("x (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(
        title
        or f"family {profile.family}: c = {profile.speed:g} m/s, "
        f"wavelength {profile.wavelength:.4g} m"
    )
    ax = axes[1]
    _profile_line(ax, profile.xi, profile.curvature, name="curvature", symbol="κ", unit="1/m")
    ax.set_xlabel("ξ (m)")
    ax.set_ylabel("curvature (1/m)")
    ax.grid(alpha=0.3)
    ax = axes[2]
    bernoulli = float(profile.bernoulli) if np.isfinite(profile.bernoulli) else 0.0
    _profile_line(ax, profile.xi, profile.pressure, name="pressure", symbol="p", unit="kPa",
                  factor=1e-3, scale=bernoulli, colour="C1", label="pressure p",
                  where=(0.5, 0.62))
    ax.set_xlabel("ξ (m)")
    ax.set_ylabel("p (kPa)")
    ax.grid(alpha=0.3)
    ax2 = ax.twinx()
    _profile_line(ax2, profile.xi, profile.flow_speed, name="flow speed", symbol="|uΓ|", unit="m/s",
                  style="--", colour="C2", label="|uΓ|", where=(0.5, 0.38))
    ax2.set_ylabel("flow speed |uΓ| (m/s)")
    ax.legend(loc="upper left")
    ax2.legend(loc="upper right")
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def plot_shapes(profiles, path=None, *, labels=None, title: str = "", offset: float | None = None):
    """Centre lines of several planar profiles, stacked vertically by ``offset`` (m)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8.0, 1.0 + 0.9 * len(profiles)), constrained_layout=True)
    if offset is None:
        offset = 1.2 * max(float(np.ptp(p.position[:, 1])) for p in profiles)
    for i, p in enumerate(profiles):
        y0 = -i * offset - np.mean(p.position[:, 1])
        ax.plot(
            p.position[:, 0],
            p.position[:, 1] + y0,
            lw=2,
            label=None if labels is None else labels[i],
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_yticks([])
    if labels is not None:
        ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=8)
    ax.set_title(title)
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def plot_map(
    emap,
    path=None,
    *,
    ax=None,
    title: str = "",
    value_label: str | None = None,
    curves: dict | None = None,
    symmetric: bool = False,
):
    """Existence map: colour = the map's value where a wave exists, grey hatching elsewhere.

    ``curves`` (label → (x, y)) adds bounding curves; ``symmetric`` centres the colour
    scale on zero (signed loads).
    """
    plt = _plt()
    fig = None
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.4, 4.6), constrained_layout=True)
    X, Y = np.meshgrid(emap.x_values, emap.y_values)
    V = np.where(emap.status == 1, emap.value, np.nan)
    kw = {}
    if symmetric:
        vmax = np.nanmax(np.abs(V)) if np.any(np.isfinite(V)) else 1.0
        kw = dict(cmap="RdBu_r", vmin=-vmax, vmax=vmax)
    pc = ax.pcolormesh(X, Y, V, shading="nearest", **kw)
    none = np.where(emap.status == 0, 1.0, np.nan)
    ax.pcolormesh(X, Y, none, shading="nearest", cmap="Greys", vmin=0, vmax=3, alpha=0.6)
    cb = (fig or ax.figure).colorbar(pc, ax=ax)
    cb.set_label(value_label or f"{emap.value_name} ({emap.value_unit})")
    for label, (cx, cy) in (curves or emap.curves).items():
        ax.plot(cx, cy, lw=1.5, label=label)
    if curves or emap.curves:
        ax.legend(loc="best", fontsize=8)
    ax.set_xlabel(f"{emap.x_name} ({emap.x_unit})")
    ax.set_ylabel(f"{emap.y_name} ({emap.y_unit})")
    ax.set_xlim(emap.x_values.min(), emap.x_values.max())
    ax.set_ylim(emap.y_values.min(), emap.y_values.max())
    ax.set_title(title)
    if path is not None:
        (fig or ax.figure).savefig(path, dpi=120)
    return fig or ax.figure
