"""Animations of a run: GIF (Pillow) or MP4 (ffmpeg from imageio-ffmpeg).

The animation shows the centre line in the :class:`~flexitube.viz.plots.DrawingFrame` of
:func:`flexitube.viz.plots.drawing_frame` (gravity down the page when the run has gravity, else
the plane of the tube axis and its main direction of motion; optionally co-moving and with an
exaggerated displacement, both stated in the figure), drawn with its thickness to scale when
the tube is thick enough to see, with the time and the run summary in the title.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from flexitube.errors import ParameterError
from flexitube.io.netcdf import drawable
from flexitube.viz.plots import TUBE_COLOUR, drawing_frame


def _ffmpeg() -> str:
    try:
        import imageio_ffmpeg
    except ImportError:
        raise ParameterError(
            "--out", "MP4 needs ffmpeg: pip install imageio-ffmpeg (or flexitube[viz]), "
            "or write a .gif"
        ) from None
    return imageio_ffmpeg.get_ffmpeg_exe()


def frame_indices(n_saved: int, max_frames: int) -> np.ndarray:
    """At most ``max_frames`` indices evenly spread over ``n_saved`` states (ends included)."""
    return np.unique(np.linspace(0, n_saved - 1, min(max_frames, n_saved)).round().astype(int))


def playback_indices(t, fps: int, max_frames: int) -> tuple[np.ndarray, float]:
    """Saved-state indices for an animation at ``fps`` frames per second: real time
    (one frame every 1/fps simulated seconds) when that needs at most ``max_frames`` frames,
    else sped up to fit. Returns (indices, speed-up factor ≥ 1, or < 1 when the states are
    saved less often than 1/fps and each is shown once)."""
    t = np.asarray(t, dtype=float)
    span = t[-1] - t[0]
    if len(t) < 2 or span <= 0:
        return np.arange(len(t)), 1.0
    n_real = int(np.floor(span * fps)) + 1
    n = min(n_real, max_frames, len(t))
    targets = t[0] + np.linspace(0.0, span, n)
    idx = np.unique(np.abs(t[None, :] - targets[:, None]).argmin(axis=1))
    return idx, span / max((len(idx) - 1) / fps, 1e-300)


def animate(ds, out, *, fps: int = 20, max_frames: int = 300, dpi: int = 80,
            start: float | None = None, end: float | None = None, frame: str = "auto",
            exaggerate: float = 1.0) -> Path:
    """Write an animation of the results Dataset ``ds`` to ``out`` (.gif or .mp4); returns it.

    ``fps`` frames per second of the file. The run plays in real time when at most
    ``max_frames`` frames suffice, else faster (the title shows the speed-up; see
    :func:`playback_indices`). ``start``/``end`` (s) restrict it to part of the run (e.g. the
    last seconds of a limit cycle); the axes still fit the whole motion. ``frame`` ("auto",
    "lab", "comoving") and ``exaggerate`` (factor on the displacement from the reference
    shape) choose the drawing frame (:func:`~flexitube.viz.plots.drawing_frame`); what is not
    the plain laboratory view is written under the title. Frames are rendered
    by blitting the moving tube onto a pre-rendered background (a few ms per frame) and
    encoded with Pillow (GIF, fixed adaptive palette) or ffmpeg (MP4, H.264, yuv420p).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ParameterError("--out", "must end in .gif or .mp4", str(out))
    if ds.sizes.get("time", 0) == 0:
        raise ParameterError("RESULTS", "the results file holds no saved states yet")
    drawable(ds)
    ffmpeg = _ffmpeg() if suffix == ".mp4" else None
    fr = drawing_frame(ds, frame, exaggerate)
    p = fr.positions(ds)
    t = ds["time"].values
    window = np.ones(len(t), bool)
    if start is not None:
        window &= t >= start
    if end is not None:
        window &= t <= end
    if not window.any():
        raise ParameterError("--start", f"no saved state in [{start}, {end}] s; the run spans "
                             f"[{t[0]:g}, {t[-1]:g}] s")
    offset = int(np.argmax(window))
    sub, speed = playback_indices(t[window], fps, max_frames)
    idx = sub + offset
    finite = np.isfinite(p[idx]).all(axis=(1, 2))
    idx = idx[finite] if finite.any() else idx[:1]
    closed = ds.attrs.get("topology") == "ring"
    x, y = p[idx, :, 0], p[idx, :, 1]
    every = np.isfinite(p).all(axis=(1, 2))
    xa, ya = p[every, :, 0], p[every, :, 1]
    pad = 0.05 * max(np.ptp(xa), np.ptp(ya), 1e-9)
    # 512 × 320 px at 80 dpi: multiples of 16, as H.264 wants; a fixed layout (fast)
    fig = Figure(figsize=(6.4, 4.0), dpi=dpi)
    note = fr.note
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.13, top=0.81 if note else 0.86)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_xlim(xa.min() - pad, xa.max() + pad)
    ax.set_ylim(ya.min() - pad, ya.max() + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(fr.labels[0])
    ax.set_ylabel(fr.labels[1])
    ax.grid(alpha=0.3)
    x0, y0 = p[0, :, 0], p[0, :, 1]
    if closed:
        x0, y0 = np.append(x0, x0[0]), np.append(y0, y0[0])
    ax.plot(x0, y0, color="0.7", lw=1, ls="--")  # the initial shape
    if note:
        fig.text(0.5, 0.875, note, ha="center", va="top", fontsize="x-small", color="0.3")
    title = str(ds.attrs.get("title") or ds.attrs.get("case_name") or "")
    summary = str(ds.attrs.get("summary", ""))
    canvas.draw()
    # tube drawn with its real thickness when that is at least ~2 px, else as a line
    radius = float(ds.attrs.get("display_radius", 0.0))
    bbox = ax.get_window_extent()
    px_per_m = bbox.width / np.diff(ax.get_xlim())[0]
    width = max(1.5, 2 * radius * px_per_m * 72 / dpi)
    (line,) = ax.plot([], [], color=TUBE_COLOUR, lw=width, solid_capstyle="round")
    label = fig.text(0.5, 0.97, "", ha="center", va="top", fontsize="small")
    background = canvas.copy_from_bbox(fig.bbox)
    rate = "" if abs(speed - 1) < 0.05 else f"   (×{speed:.3g} speed)"
    frames = []
    for k in range(len(idx)):
        xs, ys = x[k], y[k]
        if closed:
            xs, ys = np.append(xs, xs[0]), np.append(ys, ys[0])
        canvas.restore_region(background)
        line.set_data(xs, ys)
        label.set_text(f"{title}   t = {t[idx[k]]:.3f} s{rate}\n{summary}".strip())
        ax.draw_artist(line)
        fig.draw_artist(label)
        frames.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    out.parent.mkdir(parents=True, exist_ok=True)
    if ffmpeg is None:
        _write_gif(frames, out, fps)
    else:
        _write_mp4(frames, out, fps)
    return out


def _write_gif(frames, out: Path, fps: int) -> None:
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    palette = images[-1].quantize(colors=96, dither=Image.Dither.NONE)
    pal = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    pal[0].save(out, save_all=True, append_images=pal[1:], duration=int(1000 / fps), loop=0)


def _write_mp4(frames, out: Path, fps: int) -> None:
    import imageio_ffmpeg

    h, w = frames[0].shape[:2]
    writer = imageio_ffmpeg.write_frames(str(out), (w, h), fps=fps, codec="libx264",
                                         pix_fmt_out="yuv420p", macro_block_size=16)
    writer.send(None)
    for f in frames:
        writer.send(np.ascontiguousarray(f).tobytes())
    writer.close()
