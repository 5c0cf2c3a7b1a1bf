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


def plot_profile(profile, path=None, *, title: str | None = None):
    """Three panels: centre line (m), curvature κ(ξ) (1/m), pressure p(ξ) (kPa) with |uΓ|.

    ``profile`` is a :class:`~flexitube.waves.profile.WaveProfile`; writes PNG to ``path``
    when given. Planar waves show y(x); 3D waves the x–y and x–z projections.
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
    ax.plot(profile.xi, profile.curvature, "C0-")
    ax.set_xlabel("ξ (m)")
    ax.set_ylabel("curvature (1/m)")
    ax.grid(alpha=0.3)
    ax = axes[2]
    ax.plot(profile.xi, profile.pressure / 1e3, "C1-", label="pressure p")
    ax.set_xlabel("ξ (m)")
    ax.set_ylabel("p (kPa)")
    ax.grid(alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(profile.xi, profile.flow_speed, "C2--", label="|uΓ|")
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
