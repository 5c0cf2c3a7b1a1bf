"""Figures of a sweep (``sweep.nc`` of ``flexitube sweep``): the study at a glance.

* one swept key: each quantity against the key, one axes per quantity, points coloured by
  their kind (stable, fluttering, diverged, …): a bifurcation diagram; the samples of a
  Monte-Carlo sweep are a cloud of points;
* two keys of a grid: a map (pcolormesh) of each quantity over the two keys;
* two sampled keys (or a grid key and a sampled one): the cases as points in the plane of
  the keys, coloured by the quantity.

Failed cases are drawn as grey crosses on the key axis. SI units, from the ``units``
attributes. Built on ``matplotlib.figure.Figure`` (no pyplot).
"""

from __future__ import annotations

import numpy as np

from flexitube.errors import ParameterError

#: the quantities drawn by default, per analysis
DEFAULT = {"run": ("amplitude", "frequency"), "modes": ("growth_rate", "bending_frequency"),
           "critical": ("critical_value", "frequency")}

KIND_COLOURS = {"stable": "#2b8a3e", "oscillating": "#1971c2", "fluttering": "#e8590c",
                "flutter": "#e8590c", "diverged": "#862e9c", "divergence": "#862e9c",
                "unresolved": "#868e96", "failed": "#868e96"}


def quantities(ds, what: str | None = None) -> tuple[str, ...]:
    """The quantities to draw: ``what`` (one numeric variable of the sweep) or the
    defaults of its analysis (:data:`DEFAULT`); ParameterError ``--what`` otherwise."""
    numeric = [k for k in ds.data_vars if ds[k].dtype.kind == "f" and k != "wall_time"]
    if what is None:
        return tuple(DEFAULT[ds.attrs["sweep_what"]])
    if what not in numeric + ["wall_time"]:
        raise ParameterError("--what", "for a sweep: one of " + ", ".join(numeric
                                                                          + ["wall_time"]), what)
    return (what,)


def pretty(unit: str) -> str:
    """A UDUNITS unit for an axis label: "m s-2" → "m/s²", "kg m-3" → "kg/m³"."""
    import re

    from flexitube.io.schema import pretty_unit

    if pretty_unit(unit) != unit:
        return pretty_unit(unit)
    sup = str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹")
    top, bottom = [], []
    for term in unit.split():
        m = re.fullmatch(r"([A-Za-z]+)(-?\d+)?", term)
        if m is None:
            return unit
        base, n = m.group(1), int(m.group(2) or 1)
        power = "" if abs(n) == 1 else str(abs(n)).translate(sup)
        (top if n > 0 else bottom).append(base + power)
    if not bottom:
        return " ".join(top)
    return f"{' '.join(top) or '1'}/{' '.join(bottom)}"


def _label(ds, name: str) -> str:
    var = ds[name]
    unit = pretty(var.attrs.get("units", ""))
    text = name if name in _keys(ds) else name.replace("_", " ")
    if name == "critical_value" and ds.attrs.get("critical_param"):
        text = f"critical {ds.attrs['critical_param']}"
    return f"{text} ({unit})" if unit and unit not in ("1", "–") else text


def _keys(ds) -> list[str]:
    return [k for k in ds.attrs.get("sweep_keys", "").split("\n") if k]


def _flat(ds, name: str) -> np.ndarray:
    """``name`` (a variable or a coordinate) broadcast over every case, flattened."""
    import xarray as xr

    return np.asarray(xr.broadcast(ds[name], ds["case"])[0].transpose(*ds["case"].dims)
                      .values).ravel()


def _positions(values: np.ndarray) -> tuple[np.ndarray, list | None]:
    """Numeric positions of key values, and tick labels when the values are not numbers."""
    if values.dtype.kind in "fiu":
        return values.astype(float), None
    labels = list(dict.fromkeys(str(v) for v in values))
    return np.array([labels.index(str(v)) for v in values], dtype=float), labels


def _failed_marks(ax, x, failed):
    if failed.any():
        import matplotlib.transforms as mtransforms

        trans = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
        ax.plot(x[failed], np.zeros(failed.sum()) + 0.02, "x", color="#868e96",
                transform=trans, clip_on=False, label="failed")


def _one_key(fig, ds, key, names, reference=None):
    kinds = _flat(ds, "kind").astype(str)
    status = _flat(ds, "status").astype(str)
    x, labels = _positions(_flat(ds, key))
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    order = np.argsort(x, kind="stable")
    for ax, name in zip(axes, names, strict=True):
        y = _flat(ds, name)
        ok = status == "completed"
        if "sample" not in ds.dims:
            ax.plot(x[order][ok[order]], y[order][ok[order]], color="0.8", lw=1, zorder=1)
        for kind in dict.fromkeys(kinds[ok]):
            sel = ok & (kinds == kind)
            ax.scatter(x[sel], y[sel], s=22, color=KIND_COLOURS.get(kind, None), label=kind,
                       zorder=2)
        _failed_marks(ax, x, status == "failed")
        if not np.isfinite(y[ok]).any():
            ax.text(0.5, 0.5, f"no case has a {name.replace('_', ' ')}", ha="center",
                    va="center", transform=ax.transAxes, color="0.4")
        ax.set_ylabel(_label(ds, name))
        ax.grid(alpha=0.3)
        if ax is axes[0]:
            ax.legend(fontsize="small", loc="best", title="kind", title_fontsize="small")
    axes[-1].set_xlabel(_label(ds, key))
    if labels is not None:
        axes[-1].set_xticks(range(len(labels)), labels)
    if reference is not None and labels is None:
        # the key in units of a reference value (a critical speed: U/U_cr), on top
        for ax in axes:
            ax.axvline(reference, color="0.3", ls="--", lw=1, zorder=0)
        top = axes[0].secondary_xaxis("top", functions=(lambda v: v / reference,
                                                         lambda r: r * reference))
        top.set_xlabel(f"{key} / {reference:g}")
    return axes


def _two_keys(fig, ds, keys, names):
    k1, k2 = keys
    grid = k1 in ds.dims and k2 in ds.dims and "sample" not in ds.dims
    axes = fig.subplots(1, len(names), squeeze=False)[0]
    status = _flat(ds, "status").astype(str)
    for ax, name in zip(axes, names, strict=True):
        if grid:
            x, xl = _positions(np.asarray(ds[k1].values))
            y, yl = _positions(np.asarray(ds[k2].values))
            z = ds[name].transpose(k2, k1).values
            mesh = ax.pcolormesh(x, y, z, shading="nearest", cmap="viridis")
            kinds = np.where(ds["status"].transpose(k2, k1).values == "failed", "failed",
                             ds["kind"].transpose(k2, k1).values.astype(str))
            if kinds.size <= 900:  # the kind of each case as a marker at its cell
                for kind in dict.fromkeys(kinds.ravel()):
                    yy, xx = np.nonzero(kinds == kind)
                    look = ({"marker": "x"} if kind == "failed" else
                            {"marker": "o", "edgecolors": "white", "linewidths": 0.5})
                    ax.scatter(x[xx], y[yy], s=14, color=KIND_COLOURS.get(kind, "k"),
                               label=kind, **look)
                if ax is axes[0]:
                    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(0, -0.14),
                              ncols=4, title="kind", title_fontsize="small", frameon=False)
            if xl is not None:
                ax.set_xticks(range(len(xl)), xl)
            if yl is not None:
                ax.set_yticks(range(len(yl)), yl)
        else:
            x, _ = _positions(_flat(ds, k1))
            y, _ = _positions(_flat(ds, k2))
            z = _flat(ds, name)
            ok = status == "completed"
            mesh = ax.scatter(x[ok], y[ok], c=z[ok], s=24, cmap="viridis")
            if (~ok).any():
                ax.plot(x[~ok], y[~ok], "x", color="#868e96", label="failed")
                if ax is axes[0]:
                    ax.legend(fontsize="small", loc="best")
        fig.colorbar(mesh, ax=ax, label=_label(ds, name))
        ax.set_xlabel(_label(ds, k1))
        ax.set_ylabel(_label(ds, k2))
        ax.set_title(name.replace("_", " "), fontsize="small")
    return axes


def sweep_figure(ds, what: str | None = None, reference: float | None = None):
    """The figure of a sweep Dataset (:func:`flexitube.sweep.dataset.load_sweep`): one
    axes per quantity (:func:`quantities`), against one swept key or over two
    (module docstring). ``reference`` (in the swept key's unit, one numeric key only): a
    dashed line there and a top axis of key / reference (e.g. the flow speed over the
    critical speed). ParameterError (RESULTS) for a sweep of more than two keys, and
    (--reference) for a reference that is not a positive number or a sweep of two keys."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    names = quantities(ds, what)
    keys = _keys(ds)
    if len(keys) > 2:
        raise ParameterError("RESULTS", "plot draws sweeps of one or two keys; select the "
                             "rest with xarray (flexitube.sweep.dataset.load_sweep)",
                             ", ".join(keys))
    done = int((ds["status"].values == "completed").sum())
    failed = int((ds["status"].values == "failed").sum())
    total = int(ds["case"].size)
    if reference is not None and (len(keys) != 1 or not np.isfinite(reference)
                                  or reference <= 0):
        raise ParameterError("--reference", "must be a positive number, for a sweep of one "
                             "numeric key", reference)
    if len(keys) == 1:
        fig = Figure(figsize=(8, 1.4 + 2.6 * len(names)), layout="constrained")
        FigureCanvasAgg(fig)
        _one_key(fig, ds, keys[0], names, reference)
    else:
        fig = Figure(figsize=(5.2 * len(names), 4.6), layout="constrained")
        FigureCanvasAgg(fig)
        _two_keys(fig, ds, keys, names)
    extra = ""
    if ds.attrs.get("sweep_what") == "critical":
        extra = f", critical {ds.attrs.get('critical_param', '')}"
    counts = f"{done} of {total} cases completed" + (f", {failed} failed" if failed else "")
    fig.suptitle(f"{ds.attrs.get('title', 'sweep')}{extra}\n{counts}", fontsize="medium")
    return fig


def save_sweep_figure(ds, path, what: str | None = None, dpi: int = 120,
                      reference: float | None = None):
    """Write :func:`sweep_figure` to ``path`` (PNG, PDF or SVG by suffix; ``dpi`` dots per
    inch; ``reference`` as there); returns the path."""
    from pathlib import Path

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    sweep_figure(ds, what, reference).savefig(path, dpi=dpi)
    return path
