"""What happened in a run: stable, oscillating, fluttering at f Hz, diverged, or failed.

:func:`analyse_motion` classifies the motion of one monitored point (the tip of a cantilever,
in general the node that moves most) from its displacement history; :func:`summarise` applies
it to a results Dataset. It needs NumPy only (no matplotlib).

Method (documented in docs/user/results.md):

1. The displacement d(t) (m) is projected on its principal direction over the last half of the
   run, giving a scalar signal y(t) (a whirling motion has equal amplitude in any direction).
2. Frequency f (Hz): from the extremes of y between the zero crossings of y minus its linear
   trend over the last half: f = (extremes − 1) / (2 × their time span).
3. Amplitude a (m): half the peak-to-peak range of y over the last analysis window (the last
   quarter of the run, at least three periods, at most half; the message names its times).
   Growth rate σ (1/s): least-squares slope of log a_k against time over the same window,
   a_k half the jump between consecutive extremes (free of a slow offset).
4. Classification, with w the window length (the envelope fit's scatter > 0.3 in log a_k:
   ``oscillating`` irregularly, several modes):
   * non-finite values → ``failed``; |d| > 100 L → ``diverged`` (blow-up);
   * oscillatory (≥ 4 crossings in the last half): σ w > 0.2 → ``fluttering`` (growing);
     |σ w| ≤ 0.2 and a > 2 a₀ (grew from the initial amplitude a₀) → ``fluttering`` (limit
     cycle); |σ w| ≤ 0.2 otherwise → ``oscillating`` (neutral); σ w < −0.2 → ``stable``;
   * not oscillatory: a final static deflection larger than 3× the initial one and above the
     noise floor → ``diverged`` (static divergence, e.g. buckling); a signal that still
     crosses its mean but fewer than four times in the last half → ``oscillating`` ("run
     longer"); otherwise ``stable``.
   "Initial" means the first 5 % of the run (at least two periods, at most a quarter). The
   displacement should be measured from the reference (unperturbed) configuration, so that
   the initial perturbation counts as the initial deflection.
"""

from __future__ import annotations

import dataclasses

import numpy as np

#: fewer saved states per period than this and an oscillation is "unresolved": at the
#: frames' Nyquist limit (2 per period) any faster motion aliases to it
UNRESOLVED_FRAMES_PER_PERIOD = 4.0
#: ... unless it is what is left of a motion that has decayed: a late amplitude below this
#: fraction of the early one is "stable", whatever the frames resolve of the remainder
DECAYED = 1e-2


@dataclasses.dataclass(frozen=True)
class MotionSummary:
    """Result of :func:`analyse_motion`.

    Attributes:

    * ``kind`` -- "stable", "oscillating", "fluttering", "diverged", "unresolved" (the
      saved states are too sparse for the motion: fewer than
      :data:`UNRESOLVED_FRAMES_PER_PERIOD` per period) or "failed".
    * ``frequency`` -- oscillation frequency, Hz (None if not oscillatory).
    * ``amplitude`` -- half peak-to-peak lateral motion over the final window, m.
    * ``growth_rate`` -- envelope growth rate σ (1/s; negative = decaying), None if undefined.
    * ``deflection`` -- final static displacement of the monitored point (mean over the final
      window), m.
    * ``node`` -- index of the monitored node (None when analysing a bare signal).
    * ``message`` -- one line for people; an amplitude in it names the times it was measured
      over (``amplitude 0.0115 m over t = 7.5 to 10 s``).
    * ``window`` -- (first, last) saved time of the final window, s, over which ``amplitude``
      and ``deflection`` are measured (None when there is none).
    """

    kind: str
    frequency: float | None
    amplitude: float
    growth_rate: float | None
    deflection: float
    node: int | None
    message: str
    window: tuple[float, float] | None = None

    def to_dict(self) -> dict:
        """JSON-friendly dict (units: Hz, m, 1/s)."""
        return dataclasses.asdict(self)


def _crossings(t, y):
    """Times where y changes sign (linear interpolation)."""
    s = np.signbit(y)
    idx = np.nonzero(s[1:] != s[:-1])[0]
    y0, y1 = y[idx], y[idx + 1]
    frac = np.where(y1 != y0, y0 / (y0 - y1), 0.5)
    return t[idx] + frac * (t[idx + 1] - t[idx])


def _extremes(t, y, osc):
    """Times and raw values of y at the extreme of each complete half-cycle of ``osc``
    (y minus its trend; the first and last, cut by the window, are dropped)."""
    s = np.signbit(osc)
    bounds = np.nonzero(s[1:] != s[:-1])[0] + 1
    te, ve = [], []
    for i0, i1 in zip(bounds[:-1], bounds[1:], strict=True):
        j = i0 + int(np.argmax(np.abs(osc[i0:i1])))
        tj, vj = t[j], y[j]
        if 0 < j < len(y) - 1:  # parabola through three samples: the extreme between them
            y0, y1, y2 = y[j - 1], y[j], y[j + 1]
            den = y0 - 2 * y1 + y2
            if den != 0:
                delta = float(np.clip(0.5 * (y0 - y2) / den, -0.5, 0.5))
                step = t[j + 1] - t[j] if delta > 0 else t[j] - t[j - 1]
                tj, vj = tj + delta * step, y1 - 0.25 * (y0 - y2) * delta
        te.append(tj)
        ve.append(vj)
    return np.array(te), np.array(ve)


def _fmt(x: float) -> str:
    return f"{x:.3g}"


def analyse_motion(time, displacement, *, length: float = 1.0, node: int | None = None
                   ) -> MotionSummary:
    """Classify the motion of one point from its displacement history.

    Arguments: ``time`` (n,) in s (increasing), ``displacement`` (n, 3) or (n,) in m (relative
    to the initial position), ``length`` a length scale L of the structure (m; sets the
    blow-up and noise thresholds: 100 L and 1e-9 L). See the module docstring for the method.
    """
    t = np.asarray(time, dtype=float)
    d = np.asarray(displacement, dtype=float)
    if d.ndim == 1:
        d = d[:, None]
    n = len(t)
    if n < 4:
        return MotionSummary("stable", None, 0.0, None, 0.0, node,
                             "too few saved states to analyse the motion")
    finite = np.all(np.isfinite(d), axis=1)
    if not np.all(finite):
        t_bad = t[np.argmin(finite)]
        return MotionSummary("failed", None, float("nan"), None, float("nan"), node,
                             f"failed: non-finite state at t = {_fmt(t_bad)} s")
    mag = np.linalg.norm(d, axis=1)
    if mag.max() > 100 * length:
        return MotionSummary("diverged", None, float(mag.max()), None, float(mag[-1]), node,
                             f"diverged: displacement {_fmt(mag.max())} m > 100 L")
    noise = 1e-9 * length
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    # principal direction of the late motion (a whirl has no preferred one: any is fine)
    late = d[half] - d[half].mean(axis=0)
    if np.max(np.abs(late)) > 0:
        _, _, vt = np.linalg.svd(late, full_matrices=False)
        e = vt[0]
    else:
        e = d[-1] / (np.linalg.norm(d[-1]) or 1.0)
    y = d @ e
    th, yh = t[half], y[half]
    trend = np.polyval(np.polyfit(th, yh, 1), th) if len(th) > 2 else np.full_like(yh, yh.mean())
    osc = yh - trend
    cross = _crossings(th, osc)
    oscillatory = len(cross) >= 4 and np.ptp(osc) > 2 * noise
    span = t[-1] - t[0]
    freq = None
    if oscillatory:
        # extremes are spaced by half periods even when the oscillation grows or decays
        # (their phase shift atan(σ/ω) is the same for all), unlike trend-biased crossings
        te, ve = _extremes(th, yh, osc)
        if len(te) >= 3:
            freq = (len(te) - 1) / (2 * (te[-1] - te[0]))
        else:
            freq = (len(cross) - 1) / (2 * (cross[-1] - cross[0]))
    if freq is not None:
        per_period = 1.0 / (freq * float(np.median(np.diff(t))))
        if per_period < UNRESOLVED_FRAMES_PER_PERIOD:
            # the frames alias the motion: its frequency (and any growth) cannot be told
            amp = 0.5 * float(np.ptp(yh))
            # the start's motion in any direction (the remainder may move in another)
            early = 0.5 * float(np.max(np.ptp(d[t <= t[0] + 0.25 * span], axis=0)))
            if amp < DECAYED * early:
                # a tube below its critical speed: the start's motion has died away and
                # only a small, fast remainder is left
                w = (float(th[0]), float(t[-1]))
                return MotionSummary(
                    "stable", None, amp, None, float(np.linalg.norm(d[half].mean(axis=0))),
                    node, f"stable: the motion decayed from {_fmt(early)} m to {_fmt(amp)} m "
                    f"over t = {_fmt(w[0])} to {_fmt(w[1])} s (the remainder, near "
                    f"{_fmt(freq)} Hz, is faster than the saved states resolve)", w)
            return MotionSummary(
                "unresolved", freq, amp, None, float(np.linalg.norm(d[half].mean(axis=0))),
                node, f"unresolved: the saved states oscillate at {_fmt(freq)} Hz, only "
                f"{per_period:.2g} per period (the motion may be faster, aliased); save "
                "more often (output.every) to analyse it")
    window = max(0.25 * span, 3.0 / freq) if freq else 0.25 * span
    window = min(window, 0.5 * span)
    last = t >= t[-1] - window
    # the start: long enough for two periods, short enough not to include the growth
    first = t <= t[0] + min(max(0.05 * span, 2.0 / freq if freq else 0.0), 0.25 * span)
    amp = 0.5 * float(np.ptp(y[last]))
    amp0 = 0.5 * float(np.ptp(y[first]))
    deflection = float(np.linalg.norm(d[last].mean(axis=0)))
    w0, w1 = float(t[last][0]), float(t[-1])
    over = f"over t = {_fmt(w0)} to {_fmt(w1)} s"  # where the amplitude is measured
    if oscillatory:
        # half the jump between consecutive extremes: an amplitude free of any slow offset
        a_k = 0.5 * np.abs(np.diff(ve))
        t_k = 0.5 * (te[1:] + te[:-1])
        use = (t_k >= t[-1] - window) & (a_k > noise)
        if use.sum() < 3:
            use = a_k > noise
        scatter = 0.0
        sigma = 0.0
        if use.sum() >= 3:
            coef = np.polyfit(t_k[use], np.log(a_k[use]), 1)
            sigma = float(coef[0])
            scatter = float(np.std(np.log(a_k[use]) - np.polyval(coef, t_k[use])))
        change = sigma * window
        f = _fmt(freq)
        if scatter > 0.3:  # no single envelope: several modes beat (irregular motion)
            return MotionSummary("oscillating", freq, amp, None, deflection, node,
                                 f"oscillating irregularly (several modes; dominant {f} Hz), "
                                 f"amplitude {_fmt(amp)} m {over}", (w0, w1))
        if change > 0.2:
            return MotionSummary("fluttering", freq, amp, sigma, deflection, node,
                                 f"fluttering (growing) at {f} Hz: amplitude {_fmt(amp)} m "
                                 f"{over}, growth rate {_fmt(sigma)} 1/s", (w0, w1))
        if change < -0.2:
            return MotionSummary("stable", freq, amp, sigma, deflection, node,
                                 f"stable: oscillation at {f} Hz decaying at "
                                 f"{_fmt(-sigma)} 1/s, amplitude {_fmt(amp)} m {over}",
                                 (w0, w1))
        if amp > 2 * amp0:
            return MotionSummary("fluttering", freq, amp, sigma, deflection, node,
                                 f"fluttering at {f} Hz, amplitude {_fmt(amp)} m {over} "
                                 "(limit cycle)", (w0, w1))
        return MotionSummary("oscillating", freq, amp, sigma, deflection, node,
                             f"oscillating at {f} Hz, amplitude {_fmt(amp)} m {over}, neither "
                             "growing nor decaying", (w0, w1))
    d0 = float(np.max(mag[first]))
    if deflection > max(3 * d0, 1e3 * noise):
        growing = mag[-1] > 1.05 * float(np.median(mag[last]))
        state = "still growing" if growing else "settled"
        return MotionSummary("diverged", None, amp, None, deflection, node,
                             f"diverged (static divergence): deflection {_fmt(deflection)} m, "
                             f"{state}", (w0, w1))
    # a slow oscillation: it crosses its mean, but too few times to measure growth or decay
    all_cross = _crossings(t, y - y.mean())
    if len(all_cross) >= 2 and np.ptp(y[half]) > max(0.5 * np.ptp(y), 1e3 * noise):
        slow = (len(all_cross) - 1) / (2 * (all_cross[-1] - all_cross[0]))
        return MotionSummary("oscillating", float(slow), 0.5 * float(np.ptp(y[half])), None,
                             deflection, node,
                             f"oscillating slowly (about {_fmt(slow)} Hz): too few periods "
                             "to classify, run longer")
    what = "at rest" if np.max(mag[last]) < max(1e-3 * mag.max(), 1e3 * noise) else "settled"
    return MotionSummary("stable", None, amp, None, deflection, node,
                         f"stable: {what}, deflection {_fmt(deflection)} m", (w0, w1))


def monitored_node(position) -> int:
    """Index of the node whose displacement from its initial position has the largest RMS."""
    p = np.asarray(position, dtype=float)
    disp = p - p[0]
    rms = np.sqrt(np.nanmean(np.sum(disp * disp, axis=-1), axis=0))
    rms = np.where(np.isfinite(rms), rms, np.inf)
    return int(np.argmax(rms))


def displacement(ds):
    """Node displacements (time, node, xyz), m, from ``reference_position`` if the file has
    it (the unperturbed configuration), else from the first saved state."""
    pos = ds["position"].values
    ref = ds["reference_position"].values if "reference_position" in ds else pos[0]
    return pos - ref[None]


def summarise(ds) -> MotionSummary:
    """:func:`analyse_motion` of the node that moves most in a results Dataset.

    A run recorded as ``failed`` in ``ds.attrs["status"]`` is reported as such, with the
    motion analysed up to the failure.
    """
    pos = ds["position"].values
    L = float(ds.attrs.get("tube_length", 1.0))
    node = monitored_node(pos)
    d = displacement(ds)[:, node]
    s = analyse_motion(ds["time"].values, d, length=L, node=node)
    if ds.attrs.get("status") == "failed":
        why = ds.attrs.get("error", "")
        return dataclasses.replace(s, kind="failed", message=f"failed: {why}; before: {s.message}")
    return s
