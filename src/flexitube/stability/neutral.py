"""Neutral curve u_cr(β) of the classical model by pseudo-arclength continuation.

A neutral (Hopf) point is a solution (φ, ω, u, s) of the augmented system (docs/theory/
classical.md §5)

    T(ω; u, s) φ = (−ω² M + iω C(u, s) + K(u)) φ = 0,     cᴴ φ = 1,     ω real,

s = β^{1/2}, with the matrices of :class:`~flexitube.stability.classical.ClassicalModel`
(boundary rows included).  These are 2(n+1) + 2 real equations in 2(n+1) + 3 real unknowns: the
solutions form curves in the (β, u) plane, traced here by a predictor (tangent) – corrector
(Newton in the hyperplane normal to the tangent in the (s, u) plane) method with step control.
Because the curve is followed by its arclength, not by β, the S-shaped segments of the
cantilever (β ≈ 0.30, 0.69, 0.92) come out as folds (dβ/dσ = 0) with all three branches.

:func:`neutral_curve` then

1. seeds the continuation with every crossing found by :func:`~.critical.stability_map` on a few
   lines β = const, and traces each branch not yet traced in both directions until it leaves
   the box [β_min, β_max] × [0, u_max];
2. adds the divergence lines u = u_d (K(u_d) singular: independent of β);
3. for each β of the output grid intersects the vertical line with all branches, refines every
   intersection by Newton at fixed β, gets the direction of each crossing from
   dω/du = −[T_ω φ …]⁻¹ T_u φ (implicit function theorem on the complex eigen-system), and
   counts unstable modes upward from u = 0 (where the spectrum does not depend on β): the lower
   envelope (first loss u_cr, its kind and frequency) and every window of restored stability.

β = 0 with α = σ = 0 (Beck's column) is a degenerate line of the augmented system (every real ω
is neutral) and is done by a direct scan, as is any β where the count is inconsistent.  The
branch that ends at β → 0⁺ does so at u ≈ 4.19 while u_cr(0) = 4.4778: the destabilisation
paradox (classical.md §6).  Dimensionless throughout.
"""

from __future__ import annotations

import dataclasses
import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from flexitube.errors import ParameterError, check_range
from flexitube.stability.classical import ClassicalModel, ClassicalPipe
from flexitube.stability.critical import ATOL, RTOL, margin, stability_map
from flexitube.stability.quadeig import single_threaded_blas

__all__ = ["Branch", "NeutralCurve", "neutral_curve", "trace_branch"]


# -- the augmented (Hopf) system --------------------------------------------------------------
class _Hopf:
    """Residual and Jacobian of the augmented system for one :class:`ClassicalModel`."""

    def __init__(self, model: ClassicalModel):
        self.model = model
        self.m = model.n + 1
        self.M, self.C0, self.C1 = model.M, model.C0, model.C1
        self.K0, self.K2 = model.K0, model.K2

    def T(self, w, u, s):
        return -w * w * self.M + 1j * w * (self.C0 + (s * u) * self.C1) + self.K0 \
            + (u * u) * self.K2

    def split(self, x):
        m = self.m
        return x[:m] + 1j * x[m:2 * m], x[2 * m], x[2 * m + 1], x[2 * m + 2]

    def pack(self, phi, w, u, s):
        return np.concatenate([phi.real, phi.imag, [w, u, s]])

    def system(self, x, c):
        """F(x) (2m+2 real) and its Jacobian (2m+2, 2m+3), normalisation cᴴφ = 1."""
        m = self.m
        phi, w, u, s = self.split(x)
        T = self.T(w, u, s)
        r = T @ phi
        nrm = np.vdot(c, phi) - 1.0
        F = np.concatenate([r.real, r.imag, [nrm.real, nrm.imag]])
        C = self.C0 + (s * u) * self.C1
        dw = (-2 * w * self.M + 1j * C) @ phi
        du = (1j * w * s * self.C1 + 2 * u * self.K2) @ phi
        ds = (1j * w * u * self.C1) @ phi
        J = np.zeros((2 * m + 2, 2 * m + 3))
        J[:m, :m], J[:m, m:2 * m] = T.real, -T.imag
        J[m:2 * m, :m], J[m:2 * m, m:2 * m] = T.imag, T.real
        for col, v in ((2 * m, dw), (2 * m + 1, du), (2 * m + 2, ds)):
            J[:m, col], J[m:2 * m, col] = v.real, v.imag
        ch = np.conj(c)
        J[2 * m, :m], J[2 * m, m:2 * m] = ch.real, -ch.imag
        J[2 * m + 1, :m], J[2 * m + 1, m:2 * m] = ch.imag, ch.real
        return F, J

    def solve(self, x, c, row, rhs, maxit=10):
        """Newton on [F; row·x − rhs] = 0; returns (x, converged, iterations).

        The collocation rows carry D⁴ entries ~ n⁸, so the residual has a round-off floor
        (~1e-8 relative in u, ω); Newton is declared converged when the step in (ω, u, s) is
        below 1e-9 relative, or below 1e-6 and no longer decreasing (the floor is reached).
        """
        m = self.m
        prev = math.inf
        for it in range(1, maxit + 1):
            F, J = self.system(x, c)
            A = np.vstack([J, row])
            b = -np.concatenate([F, [row @ x - rhs]])
            scale = np.max(np.abs(A), axis=1)  # row equilibration
            scale[scale == 0] = 1.0
            try:
                dx = np.linalg.solve(A / scale[:, None], b / scale)
            except np.linalg.LinAlgError:
                return x, False, it
            x = x + dx
            if not np.all(np.isfinite(x)):
                return x, False, it
            size = max(1.0, float(np.max(np.abs(x[2 * m:]))))
            step = float(np.max(np.abs(dx[2 * m:]))) / size
            if step <= 1e-9 or (it >= 2 and step <= 1e-6 and step >= 0.25 * prev):
                return x, True, it
            prev = step
        return x, False, maxit

    def tangent(self, x, c, t_prev):
        """Unit tangent (in the (s, u) projection) of the solution curve, oriented like t_prev."""
        _, J = self.system(x, c)
        A = np.vstack([J, t_prev])
        b = np.zeros(A.shape[0])
        b[-1] = 1.0
        scale = np.max(np.abs(A), axis=1)
        scale[scale == 0] = 1.0
        t = np.linalg.solve(A / scale[:, None], b / scale)
        nrm = math.hypot(t[-1], t[-2])
        if nrm == 0:
            raise np.linalg.LinAlgError("tangent has no (s, u) component")
        t = t / nrm
        return t if t @ t_prev >= 0 else -t

    def domega_du(self, x):
        """dω/du (complex) at fixed s along the eigenvalue through the neutral point x."""
        m = self.m
        phi, w, u, s = self.split(x)
        T = self.T(w, u, s)
        C = self.C0 + (s * u) * self.C1
        A = np.zeros((m + 1, m + 1), dtype=complex)
        A[:m, :m] = T
        A[:m, m] = (-2 * w * self.M + 1j * C) @ phi
        A[m, :m] = np.conj(phi)
        rhs = np.zeros(m + 1, dtype=complex)
        rhs[:m] = -(1j * w * s * self.C1 + 2 * u * self.K2) @ phi
        scale = np.max(np.abs(A), axis=1)
        sol = np.linalg.solve(A / scale[:, None], rhs / scale)
        return sol[m]


def _unit(x, m, k):
    e = np.zeros(2 * m + 3)
    e[2 * m + k] = 1.0
    return e


def _normalise(h: _Hopf, x):
    phi, w, u, s = h.split(x)
    phi = phi / phi[np.argmax(np.abs(phi))]
    return h.pack(phi, w, u, s), phi / np.vdot(phi, phi).real


# -- branches ---------------------------------------------------------------------------------
@dataclasses.dataclass
class Branch:
    """A traced neutral curve: arrays ``beta``, ``u``, ``omega`` (real ω > 0) along arclength,
    the fold points ``folds`` [(β, u)] where dβ/dσ changes sign, and the raw unknowns ``x``
    (for refinement)."""

    beta: np.ndarray
    u: np.ndarray
    omega: np.ndarray
    folds: list[tuple[float, float]]
    x: np.ndarray
    t: np.ndarray
    closed: bool = False


def trace_branch(model: ClassicalModel, u0: float, omega0: float, beta0: float, *,
                 beta_range=(0.0, 1.0), u_max: float = 22.0, h0: float = 0.02,
                 h_max: float = 0.25, max_angle: float = 0.15, max_steps: int = 4000) -> Branch:
    """Trace the neutral curve through the Hopf point (β0, u0, ω0) in both directions.

    ``model`` supplies the matrices (its pipe's β is ignored), the curve is followed in
    s = β^{1/2} and u with steps h ∈ [1e-5, h_max] measured in the (s, u) plane and the angle
    between successive tangents below ``max_angle`` (rad) so folds are resolved.  Stops at the
    box [β_range] × [0, u_max] (the exit point is put on the boundary), when ω reaches 0, or
    when the curve closes.  Returns a :class:`Branch`; raises ``RuntimeError`` if the seed does
    not converge.
    """
    h = _Hopf(model)
    m = h.m
    s_lo, s_hi = math.sqrt(max(beta_range[0], 0.0)), math.sqrt(beta_range[1])
    s0 = math.sqrt(beta0)
    lam, vec = model.eigenpairs(u0, s0, vectors=True)
    j = int(np.argmin(np.abs(-1j * lam - omega0)))
    x, c = _normalise(h, h.pack(vec[:, j].astype(complex), float(omega0), u0, s0))
    x, ok, _ = h.solve(x, c, _unit(x, m, 2), s0)
    if not ok:
        raise RuntimeError(f"neutral point near beta={beta0}, u={u0} did not converge")
    x, c = _normalise(h, x)
    halves = []
    closed = False
    for direction in (1.0, -1.0):
        t = h.tangent(x, c, direction * _unit(x, m, 2))
        xs, ts = [x], [t]
        xc, cc, tc, step = x, c, t, h0
        for _ in range(max_steps):
            xp = xc + step * tc
            row = np.zeros(2 * m + 3)
            row[2 * m + 1:] = tc[2 * m + 1:]
            xn, ok, its = h.solve(xp, cc, row, row @ xp)
            tn = None
            if ok:
                xn, cn = _normalise(h, xn)
                try:
                    tn = h.tangent(xn, cn, tc)
                except np.linalg.LinAlgError:
                    ok = False
            if not ok or tn[2 * m + 1:] @ tc[2 * m + 1:] < math.cos(max_angle):
                step *= 0.5
                if step < 1e-5:
                    break
                continue
            _, wn, un, sn = h.split(xn)
            exit_row = None
            if sn > s_hi:
                exit_row, val = _unit(xn, m, 2), s_hi
            elif sn < s_lo:
                exit_row, val = _unit(xn, m, 2), s_lo
            elif un > u_max:
                exit_row, val = _unit(xn, m, 1), u_max
            elif un < 0:
                exit_row, val = _unit(xn, m, 1), 0.0
            if exit_row is not None or wn.real <= 0:
                if exit_row is not None:
                    frac = (val - exit_row @ xc) / (exit_row @ (xn - xc))
                    xb = xc + frac * (xn - xc)
                    xb, okb, _ = h.solve(xb, cc, exit_row, val)
                    if okb and h.split(xb)[1] > 0:
                        xb = xb.copy()
                        xb[np.argmax(exit_row)] = val  # on the boundary to round-off: exactly
                        xs.append(_normalise(h, xb)[0])
                        ts.append(tn)
                break
            xs.append(xn)
            ts.append(tn)
            xc, cc, tc = xn, cn, tn
            if its <= 3:
                step = min(step * 1.4, h_max)
            if len(xs) > 8:
                d = math.hypot(xn[2 * m + 2] - x[2 * m + 2], xn[2 * m + 1] - x[2 * m + 1])
                if d < 0.5 * step and abs(xn[2 * m] - x[2 * m]) < 1e-3 * abs(x[2 * m]):
                    closed = True
                    xs.append(x)
                    ts.append(t)
                    break
        halves.append((xs, ts))
        if closed:
            break
    if closed:
        xs, ts = halves[0]
    else:
        (xa, ta), (xb, tb) = halves
        xs = xb[::-1][:-1] + xa
        ts = [-t for t in tb[::-1][:-1]] + ta
    keep = [0] + [k for k in range(1, len(xs))
                  if np.max(np.abs(xs[k][2 * m:] - xs[k - 1][2 * m:])) > 1e-7]
    X = np.array([xs[k] for k in keep])
    ts = [ts[k] for k in keep]
    s = X[:, 2 * m + 2]
    ds = np.array([t[2 * m + 2] for t in ts])
    folds = []
    rows, tans = list(X), list(ts)
    for k in reversed(range(len(ds) - 1)):
        if ds[k] * ds[k + 1] < 0:
            xf = _refine_fold(h, X, k)
            if xf is None:
                continue
            folds.append((float(xf[2 * m + 2] ** 2), float(xf[2 * m + 1])))
            # the fold tip joins the polyline, so lines β = const near it meet both branches
            try:
                tf = h.tangent(xf, _normalise(h, xf)[1], ts[k])
            except np.linalg.LinAlgError:
                tf = ts[k]
            rows.insert(k + 1, xf)
            tans.insert(k + 1, tf)
    folds.reverse()
    X, ts = np.array(rows), tans
    s = X[:, 2 * m + 2]
    return Branch(beta=s * s, u=X[:, 2 * m + 1].copy(), omega=X[:, 2 * m].copy(), folds=folds,
                  x=X, t=np.array(ts), closed=closed)


def _refine_fold(h: _Hopf, X: np.ndarray, k: int):
    """Fold point (full unknowns) between branch points k and k+1, or None.

    Near a fold in β the curve is a smooth graph s(u) with an extremum; each evaluation solves
    the augmented system at fixed u (Newton), and a bounded Brent search finds the extremum.
    """
    from scipy.optimize import minimize_scalar

    m = h.m
    lo = max(k - 1, 0)
    hi = min(k + 2, len(X) - 1)
    us = X[lo:hi + 1, 2 * m + 1]
    ss = X[lo:hi + 1, 2 * m + 2]
    is_max = ss[np.argmax(ss)] > max(ss[0], ss[-1])
    sign = -1.0 if is_max else 1.0
    row = _unit(None, m, 1)
    found = {}

    def f(u):
        j = int(np.argmin(np.abs(us - u)))
        xg, c = _normalise(h, X[lo + j])
        xr, ok, _ = h.solve(xg, c, row, u)
        if not ok:
            return sign * (ss.min() if is_max else ss.max())
        found[u] = xr
        return sign * xr[2 * m + 2]

    res = minimize_scalar(f, bounds=(float(us.min()), float(us.max())), method="bounded",
                          options={"xatol": 1e-9})
    if res.x not in found:
        return None
    return _normalise(h, found[res.x])[0]


# -- the neutral curve ------------------------------------------------------------------------
@dataclasses.dataclass
class NeutralCurve:
    """Result of :func:`neutral_curve` (dimensionless Païdoussis groups).

    * ``branches`` -- every traced neutral curve (:class:`Branch`, all S-segment branches);
    * ``divergence`` -- divergence speeds u_d (lines u = u_d for every β);
    * ``beta`` -- the output grid; ``u_cr`` first loss of stability (NaN if stable up to
      ``u_max``), ``omega_cr`` its frequency, ``kind`` "flutter"/"divergence"/None;
    * ``windows`` -- per β, the list of [u_regain, u_lose] windows (u_lose None if stable at
      u_max); ``crossings`` -- per β, all (u, loses) transitions;
    * ``folds`` -- all fold points (β, u); ``direct`` -- indices of β done by direct scan.
    """

    pipe: ClassicalPipe
    u_max: float
    branches: list[Branch]
    divergence: np.ndarray
    beta: np.ndarray
    u_cr: np.ndarray
    omega_cr: np.ndarray
    kind: list[str | None]
    windows: list[list[list[float | None]]]
    crossings: list[list[tuple[float, bool]]]
    direct: list[int]

    @property
    def folds(self) -> list[tuple[float, float]]:
        """Fold points (β, u) of all branches (turning points in β of the neutral curve)."""
        return [f for b in self.branches for f in b.folds]

    def to_dict(self) -> dict:
        """JSON-ready dict: grid results, branches (β, u, ω lists) and folds."""
        def num(v):
            return None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)

        return {
            "bc": self.pipe.bc,
            "u_max": self.u_max,
            "beta": [float(b) for b in self.beta],
            "u_cr": [num(v) for v in self.u_cr],
            "omega_cr": [num(v) for v in self.omega_cr],
            "kind": list(self.kind),
            "windows": self.windows,
            "folds": [[b, u] for b, u in self.folds],
            "divergence": [float(v) for v in self.divergence],
            "branches": [
                {"beta": b.beta.tolist(), "u": b.u.tolist(), "omega": b.omega.tolist()}
                for b in self.branches
            ],
        }


def _count_unstable(omega, atol=ATOL, rtol=RTOL) -> int:
    """Number of unstable modes, one per (ω, −ω̄) pair (Re ω ≥ 0 representatives)."""
    omega = np.asarray(omega)
    right = omega[omega.real >= -1e-9 * np.maximum(1.0, np.abs(omega))]
    bad = right.imag + atol + rtol * np.abs(right) < 0
    return int(np.count_nonzero(bad))


def _divergence_data(model: ClassicalModel, u_d: float):
    """(a, b, k_u) with yᵀC x = a + s b and yᵀ K_u x = k_u at the null vectors of K(u_d)."""
    K = model.K0 + u_d * u_d * model.K2
    U, S, Vh = np.linalg.svd(K)
    x = Vh[-1].conj()
    y = U[:, -1]
    a = y.conj() @ model.C0 @ x
    b = u_d * (y.conj() @ model.C1 @ x)
    k_u = y.conj() @ (2 * u_d * model.K2) @ x
    return complex(a), complex(b), complex(k_u)


def _direct(model: ClassicalModel, beta: float, u_max: float, du: float):
    s = math.sqrt(beta)
    return stability_map(lambda u: model.omega(u, s), u_max, du=du)


def neutral_curve(
    pipe: ClassicalPipe,
    beta_min: float = 0.0,
    beta_max: float = 0.95,
    points: int = 191,
    *,
    u_max: float = 22.0,
    n: int | None = None,
    seeds=None,
    verify: bool = False,
) -> NeutralCurve:
    """Neutral curve u_cr(β) over [beta_min, beta_max] (module doc algorithm).

    ``pipe`` gives the other parameters (its β is ignored); ``points`` β values (uniform grid)
    for the envelope; ``u_max`` the top of the u range; ``n`` the Chebyshev degree (default
    :func:`~.classical.auto_resolution` for u_max); ``seeds`` the β lines scanned for seed
    points (default 4 lines spread over the range); ``verify`` re-checks every interval of
    every β with a direct eigenvalue count (slow; for tests).  Dimensionless groups.
    """
    with single_threaded_blas():
        return _neutral_curve(pipe, beta_min, beta_max, points, u_max=u_max, n=n, seeds=seeds,
                              verify=verify)


def _neutral_curve(pipe, beta_min, beta_max, points, *, u_max, n, seeds, verify):
    beta_min = check_range("beta_min", beta_min, 0.0, 1.0)
    beta_max = check_range("beta_max", beta_max, 0.0, 1.0)
    if beta_max <= beta_min:
        raise ParameterError("beta_max", f"must be > beta_min = {beta_min}", beta_max)
    u_max = check_range("u_max", u_max, 0.0, None, lo_open=True)
    if int(points) != points or points < 2:
        raise ParameterError("points", "an integer >= 2", points)
    model = ClassicalModel(pipe, n, u_max=u_max)
    undamped = not np.any(model.C0 != 0)
    h = _Hopf(model)

    # 1. seeds and branches
    if seeds is None:
        lo = beta_min if not (undamped and beta_min == 0) else min(0.02, 0.5 * beta_max)
        seeds = np.linspace(lo, beta_max, 4)
    branches: list[Branch] = []
    pending = []

    def scan(bs):
        # coarse: a seed only has to land on each branch once; Newton refines it
        s_b = math.sqrt(float(bs))
        return bs, stability_map(lambda u: model.omega(u, s_b), u_max, du=0.4, xtol=1e-6,
                                 refine_extrema=False)

    # LAPACK releases the GIL: the seed scans run two at a time on two cores
    with ThreadPoolExecutor(max_workers=2) as pool:
        scans = list(pool.map(scan, seeds))
    for bs, res in scans:
        for cr in res.crossings:
            if cr.kind == "flutter":
                pending.append((float(bs), cr.u, abs(cr.omega.real)))
    for bs, us, ws in pending:
        if any(_on_branch(b, bs, us, ws) for b in branches):
            continue
        try:
            br = trace_branch(model, us, ws, bs, beta_range=(beta_min, beta_max), u_max=u_max)
        except (RuntimeError, np.linalg.LinAlgError):
            continue
        branches.append(br)

    # 2. divergence lines (β-independent position, β-dependent direction)
    divergence = model.divergence_speeds(u_max)
    div_data = [_divergence_data(model, float(ud)) for ud in divergence]

    # 3. envelope on the grid
    betas = np.linspace(beta_min, beta_max, int(points))
    n0 = _count_unstable(model.omega(0.0))
    out_u, out_w, out_kind, out_win, out_cross, direct = [], [], [], [], [], []
    for jb, beta in enumerate(betas):
        s = math.sqrt(beta)
        res = None
        if not (undamped and s == 0):
            cands = _intersections(h, branches, s)
            for ud, (a, b, k_u) in zip(divergence, div_data, strict=True):
                den = a + s * b
                if abs(den) <= 1e-9 * max(1.0, abs(k_u)):
                    cands = None  # gyroscopic divergence: direction undefined, scan instead
                    break
                cands.append((float(ud), -(k_u / den).real > 0, 0.0))
            if cands is not None:
                res = _envelope(cands, n0, u_max)
                if res is not None and verify and not _verified(model, s, res, u_max):
                    res = None
        if res is None:
            res = _direct(model, beta, u_max, du=0.1)
            direct.append(jb)
        u_cr, w_cr, kind, windows, crossings = _unpack(res)
        out_u.append(np.nan if u_cr is None else u_cr)
        out_w.append(np.nan if w_cr is None else w_cr)
        out_kind.append(kind)
        out_win.append(windows)
        out_cross.append(crossings)
    return NeutralCurve(pipe, float(u_max), branches, divergence, betas, np.array(out_u),
                        np.array(out_w), out_kind, out_win, out_cross, direct)


def _on_branch(b: Branch, beta: float, u: float, w: float) -> bool:
    """Does branch b cross the line β = beta near (u, ω = w)?"""
    s = math.sqrt(beta)
    sb = np.sqrt(b.beta)
    for k in range(len(sb) - 1):
        if (sb[k] - s) * (sb[k + 1] - s) <= 0 and sb[k] != sb[k + 1]:
            th = (s - sb[k]) / (sb[k + 1] - sb[k])
            ub = b.u[k] + th * (b.u[k + 1] - b.u[k])
            wb = b.omega[k] + th * (b.omega[k + 1] - b.omega[k])
            if abs(ub - u) < 2e-2 * max(1.0, u) and abs(wb - w) < 2e-2 * max(1.0, w):
                return True
    return False


def _intersections(h: _Hopf, branches: list[Branch], s: float):
    """[(u, loses, ω)] where the branches cross the line s = const (Newton-refined)."""
    m = h.m
    out = []
    row = _unit(None, m, 2)
    for b in branches:
        X = b.x
        ss = X[:, 2 * m + 2]
        for k in range(len(ss) - 1):
            lo, hi = ss[k] - s, ss[k + 1] - s
            lo = 0.0 if abs(lo) < 1e-13 else lo
            hi = 0.0 if abs(hi) < 1e-13 else hi
            # an intersection at a polyline vertex belongs to the segment that starts there
            # (or, at the last vertex, to the last segment)
            if lo * hi > 0 or lo == hi or (hi == 0 and k + 1 < len(ss) - 1):
                continue
            th = 0.0 if ss[k + 1] == ss[k] else (s - ss[k]) / (ss[k + 1] - ss[k])
            xg = X[k] + th * (X[k + 1] - X[k])
            xg, c = _normalise(h, xg)
            xr, ok, _ = h.solve(xg, c, row, s)
            u_lo, u_hi = sorted((X[k, 2 * m + 1], X[k + 1, 2 * m + 1]))
            pad = 1e-7 * (1.0 + u_hi)
            if not ok or not (u_lo - pad <= xr[2 * m + 1] <= u_hi + pad):
                # near a fold Newton at fixed β may jump to the neighbouring branch: locate the
                # root along the segment instead (arclength-parametrised corrections)
                xr = _segment_root(h, b, k, s)
            dw = h.domega_du(xr)
            out.append((float(xr[2 * m + 1]), bool(dw.imag < 0), float(xr[2 * m])))
    return out


def _segment_root(h: _Hopf, b: Branch, k: int, s_target: float):
    """Point of branch segment k where s = s_target, by Brent's method on the arclength σ.

    x(σ) is the curve point on the hyperplane t_k·(x − x_k) = σ ((s, u) projection), each a
    Newton correction; s(σ) − s_target changes sign over the segment.  Falls back to linear
    interpolation if a correction fails.
    """
    from scipy.optimize import brentq

    m = h.m
    xk, dx = b.x[k], b.x[k + 1] - b.x[k]
    row = np.zeros(2 * m + 3)
    row[2 * m + 1:] = b.t[k][2 * m + 1:]
    end = float(row @ dx)
    _, c = _normalise(h, xk)
    found = {}

    def F(sig):
        xg = xk + (sig / end) * dx
        xr, ok, _ = h.solve(xg, c, row, row @ xk + sig)
        if not ok:
            raise RuntimeError
        found[sig] = xr
        return xr[2 * m + 2] - s_target

    try:
        sig = brentq(F, 0.0, end, xtol=1e-12 * max(1.0, abs(end)))
        return found[sig] if sig in found else found[min(found, key=lambda v: abs(v - sig))]
    except (RuntimeError, ValueError):
        th = (s_target - xk[2 * m + 2]) / dx[2 * m + 2]
        return xk + th * dx


def _envelope(cands, n0: int, u_max: float):
    """Count unstable modes along u; None if the count becomes inconsistent."""
    cands = sorted(c for c in cands if 0.0 <= c[0] <= u_max)
    merged = []
    for c in cands:
        if merged and abs(c[0] - merged[-1][0]) < 1e-9 * max(1.0, c[0]) and c[1] == merged[-1][1] \
                and abs(c[2] - merged[-1][2]) < 1e-6 * max(1.0, c[2]):
            continue  # the same point reached from two polyline segments
        merged.append(c)
    count = n0
    crossings = []
    u_cr = None if n0 == 0 else 0.0
    w_cr, kind = (None, None) if n0 == 0 else (0.0, "divergence")
    windows: list[list[float | None]] = []
    for u, loses, w in merged:
        before = count
        count += 1 if loses else -1
        if count < 0:
            return None
        crossings.append((u, loses))
        if before == 0 and count > 0:
            if u_cr is None:
                u_cr, w_cr = u, w
                kind = "divergence" if w == 0 else "flutter"
            elif windows and windows[-1][1] is None:
                windows[-1][1] = u
        elif before > 0 and count == 0 and u_cr is not None:
            windows.append([u, None])
    return {"u_cr": u_cr, "omega_cr": w_cr, "kind": kind, "windows": windows,
            "crossings": crossings, "final": count}


def _verified(model: ClassicalModel, s: float, res: dict, u_max: float) -> bool:
    """Direct eigenvalue check of the stability of every interval between crossings."""
    pts = [0.0] + [c[0] for c in res["crossings"]] + [u_max]
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        if b - a < 1e-9:
            continue
        mid = 0.5 * (a + b)
        if (margin(model.omega(mid, s)) >= 0) != _stable_at(res, mid):
            return False
    return True


def _stable_at(res: dict, u: float) -> bool:
    if res["u_cr"] is None or u < res["u_cr"]:
        return True
    return any(w[0] <= u and (w[1] is None or u < w[1]) for w in res["windows"])


def _unpack(res):
    if isinstance(res, dict):
        return res["u_cr"], res["omega_cr"], res["kind"], res["windows"], res["crossings"]
    return (res.u_cr, res.omega_cr, res.kind, [list(w) for w in res.windows],
            [(c.u, c.loses) for c in res.crossings])
