"""Critical flow speed, its kind and frequency, and every stability window up to u_max.

Model-independent: everything works on a callable

    spectrum(u: float) -> numpy.ndarray[complex]

returning the *physical* eigenfrequencies ω of the linearised system at flow speed u (spurious
and unresolved eigenvalues already removed), with the convention η ∝ e^{iωτ}: a mode is stable
when Im ω > 0 and the system is stable when every mode is.  Any model can be plugged in — the
classical Gregory–Païdoussis model (:meth:`flexitube.stability.classical.ClassicalModel.spectrum`)
or the geometric model — as long as it honours that contract.  Units are those of the model
(dimensionless u and ω for the classical model; ω in rad per time unit of the model).

Algorithm (docs/theory/classical.md §4):

1. the stability margin g(u) = min_j [Im ω_j(u) + tol_j], tol_j = atol + rtol |ω_j|, is sampled
   on a uniform grid of step ``du`` over [u_min, u_max] (the tolerance makes an exactly neutral
   mode — Beck's column, a gyroscopic supported pipe below divergence — count as stable rather
   than flip sign at round-off);
2. each sign change of g is a crossing; narrow windows that fall between two samples are caught
   by refining every strict local extremum of the samples (a local maximum of g among unstable
   samples may hide a stable window, a local minimum among stable samples an unstable one) with
   a bounded scalar optimisation of g and splitting the interval at the extremum;
3. every crossing is root-refined with Brent's method (``brentq``) to ``xtol``: on
   min_j Im ω_j itself when the crossing is transversal (so the tolerance does not bias it), on
   g when the instability starts from exactly neutral modes (coalescence, divergence);
4. each crossing is classified as *divergence* when the critical mode has Re ω = 0 (an
   eigenvalue through ω = 0) and *flutter* otherwise; the frequency is |Re ω| of the mode with the
   smallest Im ω at the crossing.

The result lists the first loss of stability (u_cr, ω_cr, kind) and the windows
[u_regain, u_lose] of restored stability after it (u_lose = None when still stable at u_max).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from flexitube.errors import ParameterError
from flexitube.stability.quadeig import single_threaded_blas

__all__ = [
    "Crossing",
    "StabilityMap",
    "margin",
    "stability_map",
]

Spectrum = Callable[[float], np.ndarray]

#: Default tolerances on Im ω that count a mode as neutral (not unstable): round-off of the
#: collocation eigenvalues is ≲ 2e-11 absolute, 5e-12 relative (tests/test_classical_supported).
ATOL = 1e-9
RTOL = 1e-10


@dataclasses.dataclass(frozen=True)
class Crossing:
    """A change of stability at flow speed ``u``.

    ``loses`` is True when stability is lost with increasing u, False when it is regained;
    ``omega`` the critical eigenfrequency (Re ω ≥ 0 representative); ``kind`` "flutter" or
    "divergence".
    """

    u: float
    omega: complex
    loses: bool
    kind: str


@dataclasses.dataclass(frozen=True)
class StabilityMap:
    """Stability of a system over u ∈ [u_min, u_max] (see module doc).

    * ``u_cr`` -- first flow speed at which the system is unstable (u_min when already unstable
      there, None when stable throughout);
    * ``omega_cr`` -- critical frequency Re ω ≥ 0 of the mode that goes unstable (0 for
      divergence), None when stable;
    * ``kind`` -- "flutter", "divergence" or None;
    * ``windows`` -- [u_regain, u_lose] pairs of restored stability after u_cr (u_lose None
      when still stable at u_max);
    * ``crossings`` -- every :class:`Crossing`, ordered in u.
    """

    u_cr: float | None
    omega_cr: float | None
    kind: str | None
    windows: list[list[float | None]]
    crossings: list[Crossing]
    u_min: float
    u_max: float

    def to_dict(self) -> dict:
        """JSON-ready dict with keys u_cr, omega_cr, kind, windows (and u_max, crossings)."""
        return {
            "u_cr": self.u_cr,
            "omega_cr": self.omega_cr,
            "kind": self.kind,
            "windows": [list(w) for w in self.windows],
            "u_max": self.u_max,
            "crossings": [
                {
                    "u": c.u,
                    "omega": [c.omega.real, c.omega.imag],
                    "loses": c.loses,
                    "kind": c.kind,
                }
                for c in self.crossings
            ],
        }

    def is_stable(self, u: float) -> bool:
        """Stability at u according to the crossings (u in [u_min, u_max])."""
        stable = not (self.u_cr is not None and self.u_cr == self.u_min and not any(
            c.u == self.u_min for c in self.crossings))
        for c in self.crossings:
            if c.u <= u:
                stable = not c.loses
        return stable


def margin(omega: np.ndarray, atol: float = ATOL, rtol: float = RTOL) -> float:
    """Stability margin min_j [Im ω_j + atol + rtol |ω_j|] (≥ 0: stable; +inf if no modes)."""
    omega = np.asarray(omega)
    if omega.size == 0:
        return math.inf
    return float(np.min(omega.imag + atol + rtol * np.abs(omega)))


def _critical_mode(omega: np.ndarray, atol: float, rtol: float) -> complex:
    """The eigenvalue with the smallest Im ω (+tol), Re ω ≥ 0 representative.

    At a coalescence (flutter of an undamped system, e.g. Beck's column) the critical ω is a
    double eigenvalue whose computed members split by O(ε^{1/2}); the mean of the cluster is
    O(ε) accurate (Kato), so the real part is averaged over eigenvalues within 1e-3 |ω|.
    """
    omega = np.asarray(omega)
    if omega.size == 0:  # no resolved mode at this flow speed: nothing to report
        return complex(math.nan, math.nan)
    m = omega.imag + atol + rtol * np.abs(omega)
    j = int(np.argmin(m))
    w = complex(omega[j])
    w = complex(abs(w.real), w.imag)
    right = omega[omega.real >= 0]
    cluster = right[np.abs(right - w) <= 1e-3 * max(1.0, abs(w))]
    if cluster.size > 1:
        w = complex(float(np.mean(cluster.real)), w.imag)
    return w


def _static_mode_among_unstable(omega: np.ndarray, atol: float, rtol: float,
                                div_tol: float = 1e-6) -> bool:
    """True if a non-oscillatory mode grows at least half as fast as the fastest one.

    Needed where many modes cross together (a change of type of the operator, e.g. the axial
    divergence of the geometric model, docs/theory/geometric.md §4): the most unstable of
    them need not be the static one.
    """
    omega = np.asarray(omega)
    growth = -(omega.imag + atol + rtol * np.abs(omega))
    unstable = growth > 0
    if not np.any(unstable):
        return False
    static = unstable & (np.abs(omega.real) <= div_tol * np.maximum(1.0, np.abs(omega)))
    return bool(np.any(static)) and float(np.max(growth[static])) >= 0.5 * float(
        np.max(growth[unstable]))


def _kind(omega: complex, div_tol: float = 1e-6) -> str:
    return "divergence" if abs(omega.real) <= div_tol * max(1.0, abs(omega)) else "flutter"


def stability_map(
    spectrum: Spectrum,
    u_max: float,
    *,
    u_min: float = 0.0,
    du: float = 0.1,
    atol: float = ATOL,
    rtol: float = RTOL,
    xtol: float = 1e-12,
    refine_extrema: bool = True,
    first_only: bool = False,
) -> StabilityMap:
    """First loss of stability and every later window on [u_min, u_max] (module doc algorithm).

    ``spectrum(u)`` returns the physical ω at flow speed u (units of the model; classical:
    dimensionless).  ``du`` is the scan step (smaller than the width over which the Im ω of a
    single mode changes shape; windows narrower than ``du`` are found by the extremum
    refinement), ``xtol`` the absolute accuracy of each crossing in u.  Returns a
    :class:`StabilityMap`.  ``first_only`` stops the scan at the first unstable sample (u_cr,
    ω_cr and kind only; the windows are then not searched).
    """
    with single_threaded_blas():
        return _stability_map(spectrum, u_max, u_min=u_min, du=du, atol=atol, rtol=rtol,
                              xtol=xtol, refine_extrema=refine_extrema, first_only=first_only)


def _stability_map(spectrum, u_max, *, u_min, du, atol, rtol, xtol, refine_extrema,
                   first_only) -> StabilityMap:
    if not (math.isfinite(u_max) and u_max > u_min):
        raise ParameterError("u_max", f"must be > {u_min}", u_max)
    if not du > 0:
        raise ParameterError("du", "must be > 0", du)
    cache: dict[float, np.ndarray] = {}

    def spec(u: float) -> np.ndarray:
        u = float(u)
        if u not in cache:
            cache[u] = np.asarray(spectrum(u))
        return cache[u]

    def g(u: float) -> float:
        return margin(spec(u), atol, rtol)

    def g0(u: float) -> float:  # the untolerated margin min Im ω
        return margin(spec(u), 0.0, 0.0)

    m = max(2, int(math.ceil((u_max - u_min) / du)) + 1)
    us = list(np.linspace(u_min, u_max, m))
    if first_only:
        gs = []
        for u in us:
            gs.append(g(u))
            if gs[-1] < 0:
                break
        us = us[: len(gs)]
        m = len(us)
    else:
        gs = [g(u) for u in us]

    if refine_extrema:
        extra = []
        for k in range(1, m - 1):
            a, b, c = gs[k - 1], gs[k], gs[k + 1]
            if not all(map(math.isfinite, (a, b, c))):
                continue
            scale = atol + 1e-9 * max(abs(a), abs(b), abs(c))
            if b < 0 and b > a + scale and b > c + scale:  # unstable local max: hidden window?
                sign = -1.0
            elif b >= 0 and b < a - scale and b < c - scale:  # stable local min: hidden loss?
                sign = 1.0
            else:
                continue
            res = minimize_scalar(
                lambda x, s=sign: s * g(x), bounds=(us[k - 1], us[k + 1]),
                method="bounded", options={"xatol": 1e-10 * max(1.0, abs(us[k]))},
            )
            if (g(res.x) >= 0) != (b >= 0):
                extra.append(float(res.x))
        if extra:
            us = sorted(set(us) | set(extra))
            gs = [g(u) for u in us]

    tracked: dict[float, complex] = {}

    def follow(u: float, near: float) -> float:
        """Im ω of the eigenvalue at u nearest to the one followed at ``near``."""
        om = spec(u)
        target = tracked[near]
        k = int(np.argmin(np.abs(om - target)))
        tracked[float(u)] = complex(om[k])
        return float(om[k].imag)

    def tracked_root(a: float, b: float, loses: bool):
        """The crossing in [a, b] located on the critical mode alone: the least stable
        eigenvalue at the unstable end, followed by continuity (its Im ω is smooth, where the
        minimum over all modes has a kink wherever an exactly neutral mode is tied with
        it). ``None`` if it does not change sign in [a, b]."""
        unstable = b if loses else a
        om = spec(unstable)
        if om.size == 0:
            return None
        tracked.clear()
        tracked[float(unstable)] = complex(om[int(np.argmin(om.imag))])

        def f(u):
            near = min(tracked, key=lambda v: abs(v - u))
            return follow(u, near)

        fa, fb = f(a), f(b)
        if not (np.sign(fa) * np.sign(fb) < 0):
            return None
        return brentq(f, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps)

    crossings: list[Crossing] = []
    for k in range(len(us) - 1):
        a, b = us[k], us[k + 1]
        ga, gb = gs[k], gs[k + 1]
        if (ga >= 0) == (gb >= 0):
            continue
        loses = ga >= 0
        stable_side, other = (a, b) if loses else (b, a)
        root = None
        if g0(stable_side) <= 0:
            # exactly neutral modes on the stable side: follow the critical mode itself, and
            # keep its root if the tolerated margin confirms the change of stability there
            root = tracked_root(a, b, loses)
            if root is not None:
                d = 4 * xtol + 4 * np.finfo(float).eps * abs(root)
                lo_s, hi_s = (root - d, root + d) if loses else (root + d, root - d)
                if not (a <= min(lo_s, hi_s) and max(lo_s, hi_s) <= b
                        and g(lo_s) >= 0 > g(hi_s)):
                    root = None
        if root is None:
            # A mode that crosses Im ω = 0 transversally is located at Im ω = 0 exactly (g0);
            # the tolerance only decides stability, and locates the onset from an exactly
            # neutral state (coalescence, divergence from neutral modes), where g0 has no
            # sign change on the stable side.
            f = g0 if g0(stable_side) > 0 and g0(other) < 0 else g
            fa, fb = f(a), f(b)
            if fa == 0 or fb == 0:
                root = a if fa == 0 else b
            else:
                root = brentq(f, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps)
        # the crossing mode: the least stable one just on the unstable side of the root
        side = b if loses else a
        probe = root + (1 if loses else -1) * min(
            max(1e-7 * max(1.0, abs(root)), 2 * xtol), 0.5 * abs(side - root))
        w_probe = _critical_mode(spec(probe), atol, rtol)
        if g(probe) < 0:
            w = _critical_mode(spec(probe), 0.0, 0.0)
        else:
            w = _critical_mode(spec(root), atol, rtol)
        kind = "divergence" if _kind(w) == "divergence" or _kind(w_probe) == "divergence" \
            or _static_mode_among_unstable(spec(probe), atol, rtol) else "flutter"
        if kind == "divergence":
            w = complex(0.0, w.imag)
        crossings.append(Crossing(u=float(root), omega=w, loses=loses, kind=kind))

    stable0 = gs[0] >= 0
    if stable0:
        first = next((c for c in crossings if c.loses), None)
    else:
        first = None
    if not stable0:
        w0 = _critical_mode(spec(u_min), atol, rtol)
        u_cr, kind = float(u_min), _kind(w0)
        omega_cr = 0.0 if kind == "divergence" else w0.real
        after = crossings
    elif first is None:
        return StabilityMap(None, None, None, [], crossings, float(u_min), float(u_max))
    else:
        u_cr, kind = first.u, first.kind
        omega_cr = 0.0 if kind == "divergence" else first.omega.real
        after = [c for c in crossings if c.u > first.u]
    windows: list[list[float | None]] = []
    if first_only:
        return StabilityMap(u_cr, float(omega_cr), kind, windows, crossings[:1],
                            float(u_min), float(us[-1]))
    for c in after:
        if not c.loses:
            windows.append([c.u, None])
        elif windows and windows[-1][1] is None:
            windows[-1][1] = c.u
    return StabilityMap(u_cr, float(omega_cr), kind, windows, crossings, float(u_min),
                        float(u_max))
