"""Figure of mode shapes (matplotlib): what ``flexitube modes CASE --plot FILE`` writes.

One panel per kind of mode in the result (bending, torsion, axial, shear, in that order),
each with the shapes of its listed modes against the arc length s (m) of the reference
configuration: the lateral displacement (m) for bending, the twist angle (rad) for torsion,
the axial displacement (m) for axial modes, the sections' rotation (rad) about their own
lateral axis for shear (:func:`flexitube.case.build._shape_of`). A mode's scale is
arbitrary; each is drawn with the largest wall displacement of ``initial.perturbation``
(1 % of the length when it is 0), the amplitude a run with ``initial.shape = "mode"``
starts from. A complex mode (damped,
gyroscopic, travelling) is drawn at the phase of its largest excursion, with its envelope
±|mode| dotted where the two differ. Built on ``matplotlib.figure.Figure`` (no pyplot).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from flexitube.case.build import MODE_KINDS, significant_growth

#: Mode shapes drawn per panel at most (the first of the kind in the result's order).
MAX_PER_PANEL = 6


def _label(m: dict) -> str:
    numbers = ", ".join(str(n) for n in m["numbers"])
    growth = significant_growth(complex(*m["eigenvalue"])) + 0.0
    text = f"#{numbers}: {m['frequency_hz']:.4g} Hz, growth {growth:+.3g} 1/s"
    if m["multiplicity"] > 1:
        text += f", ×{m['multiplicity']}"
        if m.get("plane"):
            text += f" ({m['plane']})"
    elif m.get("plane"):
        text += f", {m['plane']}"
    return text


def mode_figure(result, title: str = ""):
    """The figure of the mode shapes of a :class:`~flexitube.case.build.ModesResult`
    (module docstring); returns the ``matplotlib.figure.Figure``. Abscissa: arc length s
    (m); ordinates in m (displacements) or rad (twist)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    kinds = [k for k in MODE_KINDS if any(m["kind"] == k for m in result.modes)]
    fig = Figure(figsize=(8, 2.6 * max(1, len(kinds)) + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(max(1, len(kinds)), 1, sharex=True, squeeze=False)[:, 0]
    fig.suptitle(f"{title}: mode shapes" if title else "mode shapes")
    if not kinds:
        axes[0].text(0.5, 0.5, "no modes listed", ha="center", va="center",
                     transform=axes[0].transAxes)
    for ax, kind in zip(axes, kinds, strict=False):
        rows = [(m, sh) for m, sh in zip(result.modes, result.shapes, strict=True)
                if m["kind"] == kind][:MAX_PER_PANEL]
        for j, (m, sh) in enumerate(rows):
            colour = f"C{j % 10}"
            ax.plot(sh["s"], sh["value"], "-", lw=1.5, color=colour, label=_label(m))
            env = np.asarray(sh["envelope"])
            peak = np.max(np.abs(sh["value"])) if len(sh["value"]) else 0.0
            if peak > 0 and np.max(np.abs(env - np.abs(sh["value"]))) > 1e-3 * peak:
                ax.plot(sh["s"], env, ":", lw=0.9, color=colour)
                ax.plot(sh["s"], -env, ":", lw=0.9, color=colour)
        ax.axhline(0.0, color="0.6", lw=0.6)
        quantities = {sh["quantity"] for _, sh in rows}
        quantity = quantities.pop() if len(quantities) == 1 else (
            {"bending": "lateral displacement", "shear": "section rotation"}.get(
                kind, rows[0][1]["quantity"]))
        ax.set_ylabel(f"{quantity} ({rows[0][1]['unit']})")
        ax.set_title(f"{kind} modes", loc="left", fontsize="medium")
        ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  borderaxespad=0.0)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("arc length s (m)")
    return fig


def save_mode_figure(result, path, *, title: str = "", dpi: int = 120) -> Path:
    """Write :func:`mode_figure` to ``path`` (PNG, PDF or SVG by suffix); returns the
    path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mode_figure(result, title).savefig(path, dpi=dpi)
    return path
