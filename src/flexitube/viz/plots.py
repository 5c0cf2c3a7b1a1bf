"""Figures of a results Dataset (matplotlib): tip motion, energy, space–time map, snapshots.

Every function takes the Dataset of :func:`flexitube.load` and an optional ``ax`` and returns
the ``Axes`` (:func:`plot_energy_panels`: a figure and its axes); none calls ``show()``.
:func:`figure` builds the complete figure that ``flexitube plot`` saves. Figures are built on
``matplotlib.figure.Figure`` (no pyplot, no GUI backend needed). Lengths are in m, time in s,
energy in J.

Views: the tip plot and the space–time map use the plane spanned by the tube's reference axis
(principal direction of the reference configuration) and the principal direction of its motion;
see :func:`view_basis`. Pictures of the tube itself (snapshots, animations) use the
:class:`DrawingFrame` of :func:`drawing_frame`:

* orientation: when the run has gravity, the page's vertical axis is −g (gravity points down
  the page) and its horizontal axis the main horizontal extent of the tube and its motion, so
  a hanging hose hangs; without gravity, the view plane of :func:`view_basis`;
* translation: the laboratory frame, or the co-moving frame, which removes the material's
  uniform drift (the default for a travelling-wave case, whose material slides through the
  wave);
* scale: the displacement from the reference shape may be exaggerated by a stated factor.

Whatever is not the plain laboratory view is written on the figure.
"""

from __future__ import annotations

import dataclasses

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
    """Energies (J) against time (s) on one axes: kinetic, elastic, gravity, total, and the
    balance E_total − W_inflow − W_loads + E_dissipated, constant when the energy budget
    closes. The largest energy sets the scale, so a small one looks flat: ``flexitube plot
    --what energy`` draws :func:`plot_energy_panels` instead."""
    ax = _axes(ax)
    t = ds["time"].values
    drawn = False
    for name, label in [("energy_kinetic", "kinetic"), ("energy_elastic", "elastic"),
                        ("energy_gravity", "gravity"), ("energy_total", "total")]:
        if name in ds:
            ax.plot(t, ds[name].values, lw=1.5 if name == "energy_total" else 1.0, label=label)
            drawn = True
    balance = energy_balance(ds)
    if balance is not None:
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


#: the energies of :func:`plot_energy_panels`, each on its own axes: variable → title
ENERGY_PANELS = {
    "energy_kinetic": "kinetic energy (wall and fluid)",
    "energy_elastic": "elastic energy of the wall",
    "energy_gravity": "gravitational energy (wall and fluid)",
    "energy_total": "total energy: kinetic + elastic + gravitational",
}


def energy_balance(ds) -> np.ndarray | None:
    """The energy budget B(t) = E_total − W_inflow − W_loads + E_dissipated (J) at every saved
    time, constant when the budget closes; None when the file lacks ``energy_total`` or every
    work and dissipation term."""
    if "energy_total" not in ds or not any(k in ds for k in _BUDGET):
        return None
    balance = ds["energy_total"].values.astype(float)
    for name, sign in _BUDGET.items():
        if name in ds:
            balance = balance + sign * ds[name].values
    return balance


def energy_scale(ds) -> float:
    """The size of the energies involved in a run (J): the largest of max |E_kinetic|,
    max |E_elastic| and the range over time of the gravitational energy, the work terms and the
    dissipated energy (ranges, as their datum is arbitrary). The energy-budget error of
    :func:`plot_energy_panels` is stated relative to it; 0 without energy diagnostics."""
    sizes = [float(np.nanmax(np.abs(ds[k].values))) for k in ("energy_kinetic",
                                                              "energy_elastic") if k in ds]
    sizes += [float(np.nanmax(ds[k].values) - np.nanmin(ds[k].values))
              for k in ("energy_gravity", *_BUDGET) if k in ds]
    sizes = [x for x in sizes if np.isfinite(x)]
    return max(sizes, default=0.0)


def plot_energy_panels(ds, fig=None):
    """Each energy on its own axes against time t (s): kinetic, elastic, gravitational (when
    not identically zero) and total energy (J), and the energy-budget error B(t) − B(0) (J) of
    :func:`energy_balance`, with its largest magnitude stated relative to
    :func:`energy_scale`. A small energy (the elastic energy beside the fluid's kinetic
    energy) keeps its own scale. Returns ``(fig, axes)``; ``fig`` is created when not given."""
    t = ds["time"].values
    names = [k for k in ENERGY_PANELS if k in ds
             and not (k == "energy_gravity" and not np.any(ds[k].values))]
    balance = energy_balance(ds)
    n = max(len(names) + (balance is not None), 1)
    if fig is None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(figsize=(8, 1.2 + 1.6 * n), layout="constrained")
        FigureCanvasAgg(fig)
    axes = list(fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0])
    for ax, name in zip(axes[:len(names)], names, strict=True):
        ax.plot(t, ds[name].values, lw=1.2, color="k" if name == "energy_total" else None)
        ax.set_title(ENERGY_PANELS[name], fontsize="small", loc="left")
    if balance is not None:
        ax = axes[len(names)]
        error = balance - balance[0]
        worst = float(np.nanmax(np.abs(error))) if len(error) else 0.0
        scale = energy_scale(ds)
        ax.plot(t, error, color="C3", lw=1.2)
        rel = f", {worst / scale:.2g} of the energies involved" if scale > 0 else ""
        ax.set_title("energy-budget error B(t) − B(0), B = E_total − W_inflow − W_loads + "
                     f"E_dissipated\nmax |B(t) − B(0)| = {worst:.3g} J{rel}",
                     fontsize="small", loc="left")
    if not names and balance is None:
        axes[0].text(0.5, 0.5, "no energy diagnostics in this file", ha="center",
                     transform=axes[0].transAxes)
    for ax in axes:
        ax.set_ylabel("energy (J)")
        ax.grid(alpha=0.3)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useOffset=False)
    axes[-1].set_xlabel("time t (s)")
    fig.suptitle(f"{_title(ds)}: energies (J)".lstrip(": "), fontsize="medium")
    return fig, axes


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


#: ``frame`` values of :func:`drawing_frame` (``flexitube plot/animate --frame``)
FRAMES = ("auto", "lab", "comoving")


def _case_table(ds) -> dict:
    """The case recorded in the results file (resolved TOML, else as written), as a dict."""
    import tomllib

    for key in ("case_resolved", "case_toml"):
        text = ds.attrs.get(key)
        if text:
            try:
                return tomllib.loads(str(text))
            except tomllib.TOMLDecodeError:
                continue
    return {}


def gravity(ds) -> np.ndarray:
    """Gravitational acceleration g (m/s², laboratory frame) of the run: ``loads.gravity`` of
    the case recorded in the results file; zero when none is recorded."""
    g = _case_table(ds).get("loads", {}).get("gravity")
    try:
        g = np.asarray(g, dtype=float).reshape(3)
    except (TypeError, ValueError):
        return np.zeros(3)
    return g if np.all(np.isfinite(g)) else np.zeros(3)


def is_travelling_wave(ds) -> bool:
    """Whether the run is a travelling-wave case: its results record a wave speed
    (``wave_speed_m_s``, from the analysis of an exact wave) or its case starts from a wave
    (``initial.shape = "wave"``)."""
    c = ds.attrs.get("wave_speed_m_s")
    if c is not None and np.isfinite(float(c)):
        return True
    return _case_table(ds).get("initial", {}).get("shape") == "wave"


def drift_velocity(ds) -> np.ndarray:
    """The material's uniform drift (m/s, laboratory frame): the least-squares slope over time
    of the mean position of the centre line's nodes (saved states with finite positions).

    For an exact travelling wave r(s, t) = R(s − ct) this is −c D/Λ (D the wave's period
    vector, Λ its reference length), exactly: the wave speed c is relative to the material and
    measured in reference arc length, so it equals the drift's speed only when the tube's
    spatial period equals its reference length; the mean position measures the drift itself.
    Zero with fewer than two saved states."""
    t = ds["time"].values.astype(float)
    centre = np.nanmean(ds["position"].values, axis=1)
    ok = np.all(np.isfinite(centre), axis=1)
    if ok.sum() < 2 or np.ptp(t[ok]) <= 0:
        return np.zeros(3)
    tc = t[ok] - t[ok].mean()
    return (tc @ (centre[ok] - centre[ok].mean(axis=0))) / (tc @ tc)


@dataclasses.dataclass(frozen=True)
class DrawingFrame:
    """How :func:`plot_snapshots` and :func:`flexitube.viz.animate.animate` draw the tube.

    * ``basis`` -- orthonormal rows (page horizontal, page vertical, out of the page) in the
      laboratory frame (dimensionless); ``labels`` names them;
    * ``drift`` -- velocity (m/s, laboratory frame) subtracted as ``drift (t − t0)``, ``t0``
      (s) the first saved time; zero in the laboratory frame;
    * ``exaggerate`` -- factor applied to the displacement from the reference shape;
    * ``notes`` -- what the figure states about the frame (gravity, co-moving, exaggeration).
    """

    basis: np.ndarray
    labels: tuple[str, str, str]
    drift: np.ndarray
    t0: float
    exaggerate: float
    notes: tuple[str, ...]

    @property
    def note(self) -> str:
        """The notes as one line ('' in the plain laboratory view)."""
        return "; ".join(self.notes)

    def positions(self, ds) -> np.ndarray:
        """Drawn positions (time, node, 3), m, in page coordinates: the saved positions less
        the drift, their displacement from the reference shape times ``exaggerate``, in
        ``basis``."""
        t = ds["time"].values.astype(float)
        p = ds["position"].values - (t - self.t0)[:, None, None] * self.drift
        if self.exaggerate != 1.0:
            ref = _reference(ds)
            p = ref + self.exaggerate * (p - ref)
        return p @ self.basis.T

    def reference(self, ds) -> np.ndarray:
        """The reference shape (node, 3), m, in page coordinates (the origin of the
        exaggerated displacement)."""
        return _reference(ds) @ self.basis.T


def _gravity_basis(ds, up: np.ndarray, drift: np.ndarray) -> np.ndarray:
    """Rows (horizontal, up = −ĝ, horizontal across): the horizontal row is the principal
    direction of the horizontal parts of the (drift-corrected) positions, so the page holds
    the tube's horizontal extent and its motion; the tube's chord points to the right."""
    pos = ds["position"].values
    t = ds["time"].values.astype(float)
    every = np.unique(np.linspace(0, len(t) - 1, min(len(t), 400)).round().astype(int))
    p = (pos[every] - (t[every] - t[0])[:, None, None] * drift).reshape(-1, 3)
    p = p[np.all(np.isfinite(p), axis=1)]
    h = p - (p @ up)[:, None] * up
    e_h = None
    if len(h) > 1:
        h = h - h.mean(axis=0)
        _, sv, vt = np.linalg.svd(h, full_matrices=False)
        size = float(np.max(np.abs(p - p.mean(axis=0)))) if len(p) else 0.0
        if sv[0] > 1e-9 * max(size, 1e-300) * np.sqrt(len(h)):
            e_h = vt[0]
    if e_h is None:  # a vertical tube at rest: the view plane's horizontal, else any
        for v in (*view_basis(ds), [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]):
            w = np.asarray(v, float) - (np.asarray(v, float) @ up) * up
            if np.linalg.norm(w) > 1e-6:
                e_h = w
                break
    e_h = e_h - (e_h @ up) * up
    e_h /= np.linalg.norm(e_h)
    ref = _reference(ds)
    chord = ref[-1] - ref[0]
    L = float(ds.attrs.get("tube_length", 1.0))
    side = chord @ e_h if abs(chord @ e_h) > 1e-6 * L else e_h @ np.array([1.0, 0.5, 0.1])
    if side < 0:
        e_h = -e_h
    return np.stack([e_h, up, np.cross(e_h, up)])


def check_frame(frame: str, exaggerate: float) -> None:
    """Raise a :class:`~flexitube.errors.ParameterError` naming ``--frame`` or
    ``--exaggerate`` unless ``frame`` is one of :data:`FRAMES` and ``exaggerate`` a finite
    positive factor (dimensionless)."""
    from flexitube.errors import ParameterError

    if frame not in FRAMES:
        raise ParameterError("--frame", f"must be one of {', '.join(FRAMES)}", frame)
    if not (np.isfinite(exaggerate) and exaggerate > 0):
        raise ParameterError("--exaggerate", "must be a finite number > 0", exaggerate)


def drawing_frame(ds, frame: str = "auto", exaggerate: float = 1.0) -> DrawingFrame:
    """The :class:`DrawingFrame` of the pictures of a run.

    Orientation: with gravity (:func:`gravity` non-zero) the page's vertical axis is −g, so
    gravity points down the page, and the horizontal axis the main horizontal extent of the
    tube and its motion; without gravity the plane of :func:`view_basis` (tube axis, main
    direction of motion). ``frame``: "lab" (the laboratory frame), "comoving" (the material's
    uniform drift of :func:`drift_velocity`, m/s, removed) or "auto" (co-moving for a
    travelling-wave case, :func:`is_travelling_wave`, whose material drifts by more than
    0.1 % of the tube's length over the run; else the laboratory frame). ``exaggerate``
    (dimensionless, > 0) multiplies the displacement from the reference shape."""
    check_frame(frame, exaggerate)
    t = ds["time"].values.astype(float)
    notes = []
    drift = np.zeros(3)
    if frame != "lab":
        v = drift_velocity(ds)
        L = float(ds.attrs.get("tube_length", 1.0))
        span = float(np.ptp(t)) if len(t) else 0.0
        if frame == "comoving" or (is_travelling_wave(ds)
                                   and np.linalg.norm(v) * span > 1e-3 * L):
            drift = v
            c = ds.attrs.get("wave_speed_m_s")
            wave = (f", wave speed c = {float(c):.3g} m/s relative to the material"
                    if c is not None and np.isfinite(float(c)) else "")
            notes.append(f"co-moving frame: the material's mean drift, "
                         f"{np.linalg.norm(v):.3g} m/s, removed{wave}")
    g = gravity(ds)
    if np.linalg.norm(g) > 0:
        basis = _gravity_basis(ds, -g / np.linalg.norm(g), drift)
        labels = ("horizontal (m)", "vertical, up (m)", "horizontal, across (m)")
        notes.append(f"gravity ({np.linalg.norm(g):.3g} m/s²) points down the page")
    else:
        basis = view_basis(ds)
        labels = ("tube axis (m)", "direction of motion (m)", "out of plane (m)")
    if exaggerate != 1.0:
        notes.append(f"displacement from the reference shape ×{exaggerate:g}")
    return DrawingFrame(basis, labels, drift, float(t[0]) if len(t) else 0.0,
                        float(exaggerate), tuple(notes))


def time_labels(times) -> list[str]:
    """Labels "t = … s" for the times (s), with as many decimals as tell them apart."""
    times = np.asarray(times, dtype=float)
    gaps = np.diff(np.unique(times))
    gaps = gaps[gaps > 0]
    d = int(np.clip(np.ceil(-np.log10(gaps.min())), 0, 9)) if len(gaps) else 0
    while d < 12 and len({f"{x:.{d}f}" for x in times}) < len(np.unique(times)):
        d += 1
    return [f"t = {x:.{d}f} s" for x in times]


def plot_snapshots(ds, ax=None, count: int = 8, plane: tuple[int, int] = (0, 1), *,
                   frame: str | DrawingFrame = "auto", exaggerate: float = 1.0,
                   legend: bool = True):
    """The centre line at ``count`` times (:func:`snapshot_times`: the last period of an
    oscillation, else the whole run), coloured from early (light) to late (dark), each curve
    labelled with its time (s) in the legend, in the :class:`DrawingFrame` of
    :func:`drawing_frame` (``frame``, ``exaggerate``; or a ``DrawingFrame``), whose notes
    are stated under the title; ``plane`` picks two of its three page axes. Lengths in m,
    equal aspect."""
    ax = _axes(ax)
    from matplotlib import colormaps

    fr = frame if isinstance(frame, DrawingFrame) else drawing_frame(ds, frame, exaggerate)
    p = fr.positions(ds)
    idx = snapshot_times(ds, count)
    t = ds["time"].values
    cmap = colormaps["Oranges"]
    closed = ds.attrs.get("topology") == "ring"

    def xy(q):
        x, y = q[:, plane[0]], q[:, plane[1]]
        return (np.append(x, x[0]), np.append(y, y[0])) if closed else (x, y)

    labels = time_labels(t[np.concatenate([[0], idx]) if idx[0] != 0 else idx])
    if fr.exaggerate != 1.0:
        ax.plot(*xy(fr.reference(ds)), color="0.75", lw=1, ls=":", label="reference shape")
    if idx[0] != 0:  # the snapshots cover the last period: show where the run started
        ax.plot(*xy(p[0]), color="0.6", lw=1, ls="--", label=labels.pop(0) + " (start)")
    for k, i in enumerate(idx):
        ax.plot(*xy(p[i]), color=cmap(0.3 + 0.7 * k / max(len(idx) - 1, 1)), lw=1.5,
                label=labels[k])
    ax.set_xlabel(fr.labels[plane[0]])
    ax.set_ylabel(fr.labels[plane[1]])
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.02, 1.0),
                  borderaxespad=0.0)
    title = _title(ds)
    ax.set_title(f"{title}\n{fr.note}" if fr.note else title, fontsize="small")
    return ax


def figure(ds, what: str = "tip", *, frame: str = "auto", exaggerate: float = 1.0):
    """The complete figure for ``flexitube plot --what`` (one of :data:`KINDS`); ``frame``
    and ``exaggerate`` (see :func:`drawing_frame`) apply to the snapshots."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from flexitube.errors import ParameterError

    if what not in KINDS:
        raise ParameterError("--what", f"must be one of {', '.join(KINDS)}", what)
    if ds.sizes.get("time", 0) == 0:
        raise ParameterError("RESULTS", "the results file holds no saved states yet")
    fr = drawing_frame(ds, frame, exaggerate)  # checks the options for every kind
    if what == "energy":
        return plot_energy_panels(ds)[0]
    fig = Figure(figsize=(8, 4.5), layout="constrained")
    FigureCanvasAgg(fig)
    if what == "snapshots":
        p = fr.positions(ds)
        out_of_plane = np.nanmax(np.abs(p[..., 2] - p[0, :, 2]))
        in_plane = np.nanmax(np.abs(p[..., 1] - p[0, :, 1])) or 1.0
        if out_of_plane > 0.05 * in_plane:  # 3D motion: add the end view
            a1, a2 = fig.subplots(1, 2, width_ratios=[2, 1])
            plot_snapshots(ds, a1, frame=fr, legend=False)
            plot_snapshots(ds, a2, plane=(2, 1), frame=fr)
            a2.set_title("end view", fontsize="small")
            return fig
        plot_snapshots(ds, fig.add_subplot(), frame=fr)
        return fig
    {"tip": plot_tip, "spacetime": plot_spacetime}[what](ds, fig.add_subplot())
    return fig


def save_figure(ds, path, what: str = "tip", dpi: int = 120, *, frame: str = "auto",
                exaggerate: float = 1.0):
    """Write :func:`figure` to ``path`` (PNG, PDF or SVG by suffix; ``dpi`` dots per inch);
    returns the path."""
    from pathlib import Path

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure(ds, what, frame=frame, exaggerate=exaggerate).savefig(path, dpi=dpi)
    return path
