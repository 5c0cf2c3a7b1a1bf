"""A self-contained interactive HTML viewer of a run (``flexitube view``).

One HTML file with everything inline (data as base64 Float32 arrays, a small hand-written
canvas renderer, CSS): it opens from disk with no network. It shows the tube in 3D as a
shaded tube (depth-sorted segments with perspective), a time slider, play/pause and speed,
the run summary, a floor grid of stated spacing (:func:`grid_step`), and the camera turns
with the mouse (drag), zooms (wheel) and resets (double click). Keyboard: space = play/pause,
←/→ = step.
"""

from __future__ import annotations

import base64
import html
import json
import math
import re
from pathlib import Path

import numpy as np

from flexitube.io.vtk import drawing_radius, element_to_node
from flexitube.viz._viewer_template import TEMPLATE as _TEMPLATE

#: body colour of the tube (also what the headless-browser test looks for)
TUBE_RGB = (217, 72, 15)


def _b64(arr) -> str:
    return base64.b64encode(np.ascontiguousarray(arr, dtype="<f4").tobytes()).decode("ascii")


def time_decimals(t) -> int:
    """Decimals that show the saved times ``t`` (s) as the save interval's multiples, without
    floating-point noise (2.7999999999999 s): those of the interval's significant digits,
    at most three of them (0.02 s → 2, 0.025 s → 3, 0.5 s → 1, 2 s → 0, 1/3 s → 3)."""
    steps = np.diff(np.asarray(t, dtype=float))
    steps = steps[steps > 0]
    if len(steps) == 0:
        return 3
    dt = float(np.median(steps))
    # the decimal of the interval's leading digit (0.09999999 s counts as 0.1 s)
    lead = max(0, -math.floor(math.log10(dt) + 1e-6))
    for d in range(lead, lead + 3):
        if abs(round(dt, d) - dt) <= 1e-6 * dt:
            return d
    return lead + 2


def grid_step(size: float, lines: int = 8) -> float:
    """Spacing (m) of the viewer's floor grid for a scene ``size`` m across: the number
    1, 2 or 5 × 10^k nearest to ``size / lines`` (geometrically), so the grid has about
    ``lines`` lines each way and its spacing reads as a round number ("grid 0.1 m")."""
    target = max(float(size), 1e-9) / lines
    decade = 10.0 ** np.floor(np.log10(target))
    steps = np.array([1.0, 2.0, 5.0, 10.0]) * decade
    return float(steps[np.argmin(np.abs(np.log(steps / target)))])


def viewer_data(ds, max_frames: int = 300) -> dict:
    """The JSON-able payload of the viewer: frames (positions, m), times (s, rounded to
    ``time_decimals`` decimals, as the page shows them), radii (m), and the floor grid's
    spacing (m, :func:`grid_step` of the scene's size) with its label."""
    from flexitube.viz.animate import frame_indices

    pos = ds["position"].values
    t = ds["time"].values
    idx = frame_indices(len(t), max_frames)
    finite = np.isfinite(pos[idx]).all(axis=(1, 2))
    idx = idx[finite] if finite.any() else idx[:1]
    n_nodes = pos.shape[1]
    L = float(ds.attrs.get("tube_length", np.ptp(ds["s_node"].values) or 1.0))
    r0 = float(ds.attrs.get("display_radius", 0.01 * L))
    a0 = float(ds.attrs.get("flow_area0", 0.0))
    if "area" in ds and a0 > 0:
        radius = np.stack([drawing_radius(element_to_node(ds["area"].values[i], n_nodes), r0, a0)
                           for i in idx])
    else:
        radius = np.full((len(idx), n_nodes), r0)
    # a thin tube would vanish on screen: draw it at least 0.6 % of its length thick
    radius = np.maximum(radius, 0.006 * L)
    decimals = time_decimals(t)
    shown = pos[idx][np.isfinite(pos[idx]).all(axis=-1)]
    size = float(np.max(np.ptp(shown, axis=0))) if len(shown) else 0.0
    step = grid_step(size)
    return {
        "title": str(ds.attrs.get("title") or ds.attrs.get("case_name") or "flexitube"),
        "summary": str(ds.attrs.get("summary", "")),
        "status": str(ds.attrs.get("status", "")),
        "closed": ds.attrs.get("topology") == "ring",
        "clamped": ds.attrs.get("boundary_start") == "clamped" and ds.attrs.get("topology",
                                                                                 "open") == "open",
        "n_frames": int(len(idx)),
        "n_nodes": int(n_nodes),
        "times": np.round(t[idx], decimals).tolist(),
        "time_decimals": decimals,
        "positions": _b64(pos[idx]),
        "radius": _b64(radius),
        "colour": "rgb({},{},{})".format(*TUBE_RGB),
        "grid_step": step,
        "grid_label": f"grid {step:g} m",
    }


def _script_json(data: dict) -> str:
    """``data`` as JSON that is safe inside an HTML ``<script>``: ``<``, ``>`` and ``&`` as
    JSON escapes, so no text of the payload (a title with ``</script>`` or ``<!--``) can end
    or comment out the script; the line separators U+2028/U+2029 escaped for old parsers."""
    text = json.dumps(data)
    for ch, esc in (("<", "\\u003c"), (">", "\\u003e"), ("&", "\\u0026"),
                    ("\u2028", "\\u2028"), ("\u2029", "\\u2029")):
        text = text.replace(ch, esc)
    return text


def render_page(data: dict) -> str:
    """The viewer page for :func:`viewer_data`'s ``data``: the template's placeholders
    substituted in one pass, so text substituted for one (a title containing ``__DATA__``)
    is never substituted again."""
    values = {"__TITLE__": html.escape(data["title"]), "__DATA__": _script_json(data)}
    return re.sub("__TITLE__|__DATA__", lambda m: values[m.group(0)], _TEMPLATE)


def write_viewer(ds, out, *, max_frames: int = 300) -> Path:
    """Write the viewer HTML for the results Dataset ``ds`` to ``out``; returns the path."""
    from flexitube.errors import ParameterError

    if ds.sizes.get("time", 0) == 0:
        raise ParameterError("RESULTS", "the results file holds no saved states yet")
    data = viewer_data(ds, max_frames)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(render_page(data), encoding="utf-8")
    return out
