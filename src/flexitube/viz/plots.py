"""Figures of a results Dataset (matplotlib): tip motion, energy, space–time map, snapshots.

Every function takes the Dataset of :func:`flexitube.load` and an optional ``ax`` and returns
the ``Axes``; none calls ``show()``. :func:`figure` builds the complete figure that
``flexitube plot`` saves. Figures are built on ``matplotlib.figure.Figure`` (no pyplot, no
GUI backend needed). Lengths are in m, time in s, energy in J.

Views: the tube is drawn in the plane spanned by its reference axis (principal direction of
the reference configuration) and the principal direction of its motion; see :func:`view_basis`.
"""

from __future__ import annotations

import numpy as np

from flexitube.viz.motion import displacement, monitored_node, summarise

KINDS = ("tip", "energy", "spacetime", "snapshots")
TUBE_COLOUR = "#d9480f"


def _reference(ds) -> np.ndarray:
    return ds["reference_position"].values if "reference_position" in ds else (
        ds["position"].values[0])


def view_basis(ds) -> np.ndarray:
    """Orthonormal rows (e_axis, e_motion, e_third): the tube's axis, the main direction of
    motion (orthogonal to it) and their cross product (dimensionless)."""
    ref = _reference(ds)
    centred = ref - ref.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred, full_matrices=False)
    e_axis = vt[0] if sv[0] > 0 else np.array([1.0, 0.0, 0.0])
    d = displacement(ds).reshape(-1, 3)
    d = d[np.all(np.isfinite(d), axis=1)]
    d = d - (d @ e_axis)[:, None] * e_axis
    if len(d) and np.max(np.abs(d)) > 0:
        _, _, vt2 = np.linalg.svd(d - d.mean(axis=0), full_matrices=False)
        e_m = vt2[0]
        if np.max(np.abs(d - d.mean(axis=0))) == 0:
            e_m = d.mean(axis=0)
    elif sv[1] > 1e-12 * sv[0]:  # a ring: its own plane
        e_m = vt[1]
    else:
        e_m = np.cross(e_axis, [0.0, 0.0, 1.0])
        if np.linalg.norm(e_m) < 1e-9:
            e_m = np.cross(e_axis, [0.0, 1.0, 0.0])
    e_m = e_m - (e_m @ e_axis) * e_axis
    e_m /= np.linalg.norm(e_m)
    if e_m @ np.array([0.1, 0.5, 1.0]) < 0:  # a stable sign: up / +y preferred
        e_m = -e_m
    return np.stack([e_axis, e_m, np.cross(e_axis, e_m)])


def _axes(ax, **kw):
    if ax is not None:
        return ax
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4), layout="constrained")
    FigureCanvasAgg(fig)
    return fig.add_subplot(**kw)


def _title(ds) -> str:
    return str(ds.attrs.get("title") or ds.attrs.get("case_name") or "")


def plot_tip(ds, ax=None):
    """Displacement (m) of the monitored node (the tip of a cantilever) against time (s),
    in the view basis: along the main direction of motion, out of plane, and along the axis."""
    ax = _axes(ax)
    node = monitored_node(ds["position"].values)
    d = displacement(ds)[:, node] @ view_basis(ds).T
    t = ds["time"].values
    for j, (label, style) in enumerate([("along the tube axis", ":"), ("in-plane", "-"),
                                        ("out of plane", "--")]):
        if j == 0 or np.nanmax(np.abs(d[:, j])) > 0:
            ax.plot(t, d[:, j], style, lw=1.2, label=label)
    s_node = ds["s_node"].values[node]
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(f"displacement at s = {s_node:.3g} m (m)")
    ax.legend(loc="upper left", fontsize="small")
    ax.grid(alpha=0.3)
    ax.set_title(summarise(ds).message, fontsize="small")
    return ax


_BUDGET = {"energy_inflow_work": -1.0, "energy_load_work": -1.0, "energy_dissipated": 1.0}


def plot_energy(ds, ax=None):
    """Energies (J) against time (s): kinetic, elastic, gravity, total, and the balance
    E_total − W_inflow − W_loads + E_dissipated, constant when the energy budget closes."""
    ax = _axes(ax)
    t = ds["time"].values
    drawn = False
    for name, label in [("energy_kinetic", "kinetic"), ("energy_elastic", "elastic"),
                        ("energy_gravity", "gravity"), ("energy_total", "total")]:
        if name in ds:
            ax.plot(t, ds[name].values, lw=1.5 if name == "energy_total" else 1.0, label=label)
            drawn = True
    if "energy_total" in ds and any(k in ds for k in _BUDGET):
        # E − W_in − W_loads + E_dissipated is constant if the energy budget closes
        balance = ds["energy_total"].values.copy()
        for name, sign in _BUDGET.items():
            if name in ds:
                balance = balance + sign * ds[name].values
        ax.plot(t, balance, "k--", lw=1, label="balance (total − work in + dissipated)")
    if not drawn:
        ax.text(0.5, 0.5, "no energy diagnostics in this file", ha="center",
                transform=ax.transAxes)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("energy (J)")
    ax.grid(alpha=0.3)
    if drawn:
        ax.legend(fontsize="small")
    ax.set_title(_title(ds), fontsize="small")
    return ax


def plot_spacetime(ds, ax=None):
    """Lateral displacement (m, main direction of motion) as a colour map over arc length
    s (m) and time t (s)."""
    ax = _axes(ax)
    e = view_basis(ds)[1]
    y = displacement(ds) @ e
    t = ds["time"].values
    s = ds["s_node"].values
    lim = float(np.nanmax(np.abs(y))) or 1.0
    mesh = ax.pcolormesh(s, t, y, cmap="RdBu_r", vmin=-lim, vmax=lim, shading="nearest",
                         rasterized=True)
    ax.figure.colorbar(mesh, ax=ax, label="lateral displacement (m)")
    ax.set_xlabel("arc length s (m)")
    ax.set_ylabel("time t (s)")
    ax.set_title(_title(ds), fontsize="small")
    return ax


def snapshot_times(ds, count: int) -> np.ndarray:
    """Indices of ``count`` saved states: spread over the last period when the run ends in an
    oscillation (``summary_frequency_hz`` attribute, period < half the run), so that the
    snapshots show the shape of the cycle; otherwise evenly over the run (last included)."""
    t = ds["time"].values
    n = len(t)
    f = ds.attrs.get("summary_frequency_hz")
    kind = ds.attrs.get("summary_kind")
    if f is not None and np.isfinite(f) and f > 0 and kind in ("fluttering", "oscillating",
                                                                 "travelling"):
        period = 1.0 / float(f)
        if period < 0.5 * (t[-1] - t[0]):
            targets = t[-1] - period + period * np.arange(count) / count
            return np.unique(np.searchsorted(t, targets).clip(0, n - 1))
    return np.unique(np.linspace(0, n - 1, min(count, n)).round().astype(int))


def project(ds, basis=None) -> np.ndarray:
    """Positions (time, node, 3) in the view basis (axis, motion, third), m."""
    basis = view_basis(ds) if basis is None else basis
    return ds["position"].values @ basis.T


def plot_snapshots(ds, ax=None, count: int = 8, plane: tuple[int, int] = (0, 1)):
    """The centre line at ``count`` times (:func:`snapshot_times`: the last period of an
    oscillation, else the whole run), coloured from early (light) to late (dark), in the
    plane of the tube axis and its main direction of motion (``plane`` picks two of
    axis/motion/third), m, equal aspect."""
    ax = _axes(ax)
    from matplotlib import colormaps

    p = project(ds)
    idx = snapshot_times(ds, count)
    t = ds["time"].values
    cmap = colormaps["Oranges"]
    closed = ds.attrs.get("topology") == "ring"
    x0, y0 = p[0, :, plane[0]], p[0, :, plane[1]]
    if idx[0] != 0:  # the snapshots cover the last period: show where the run started
        if closed:
            x0, y0 = np.append(x0, x0[0]), np.append(y0, y0[0])
        ax.plot(x0, y0, color="0.6", lw=1, ls="--", label=f"t = {t[0]:.3g} s")
    for k, i in enumerate(idx):
        x, y = p[i, :, plane[0]], p[i, :, plane[1]]
        if closed:
            x, y = np.append(x, x[0]), np.append(y, y[0])
        ax.plot(x, y, color=cmap(0.3 + 0.7 * k / max(len(idx) - 1, 1)), lw=1.5,
                label=f"t = {t[i]:.3g} s" if k in (0, len(idx) - 1) else None)
    names = ("axis", "motion", "out of plane")
    ax.set_xlabel(f"{names[plane[0]]} (m)")
    ax.set_ylabel(f"{names[plane[1]]} (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(_title(ds), fontsize="small")
    return ax


def figure(ds, what: str = "tip"):
    """The complete figure for ``flexitube plot --what`` (one of :data:`KINDS`)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from flexitube.errors import ParameterError

    if what not in KINDS:
        raise ParameterError("--what", f"must be one of {', '.join(KINDS)}", what)
    if ds.sizes.get("time", 0) == 0:
        raise ParameterError("RESULTS", "the results file holds no saved states yet")
    fig = Figure(figsize=(8, 4.5), layout="constrained")
    FigureCanvasAgg(fig)
    if what == "snapshots":
        p = project(ds)
        out_of_plane = np.nanmax(np.abs(p[..., 2] - p[0, :, 2]))
        in_plane = np.nanmax(np.abs(p[..., 1] - p[0, :, 1])) or 1.0
        if out_of_plane > 0.05 * in_plane:  # 3D motion: add the end view
            a1, a2 = fig.subplots(1, 2, width_ratios=[2, 1])
            plot_snapshots(ds, a1)
            plot_snapshots(ds, a2, plane=(2, 1))
            a2.set_title("end view", fontsize="small")
            return fig
    {"tip": plot_tip, "energy": plot_energy, "spacetime": plot_spacetime,
     "snapshots": plot_snapshots}[what](ds, fig.add_subplot())
    return fig


def save_figure(ds, path, what: str = "tip", dpi: int = 120):
    """Write :func:`figure` to ``path`` (PNG, PDF or SVG by suffix); returns the path."""
    from pathlib import Path

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure(ds, what).savefig(path, dpi=dpi)
    return path
