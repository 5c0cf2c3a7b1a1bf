"""Figures of the geometric model's linear stability (matplotlib, PNG; no pyplot).

* :func:`dispersion_plot` -- growth rate Im ω(k) and phase speed Re ω/k of an infinite tube,
  optionally beside the classical Euler–Bernoulli relation (validation.md §6);
* :func:`threshold_plot` -- a critical flow speed as a function of one model parameter
  (how shear, rotary inertia or the cross-section law move the thresholds).

Every function returns a :class:`matplotlib.figure.Figure` and saves it when given ``path``.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from flexitube.stability.dispersion import Dispersion

__all__ = ["dispersion_plot", "mode_shapes_plot", "threshold_plot"]


def _save(fig: Figure, path, dpi: int) -> Figure:
    if path is not None:
        fig.savefig(path, dpi=dpi, format="png")
    return fig


def dispersion_plot(disp: Dispersion, classical: np.ndarray | None = None, *, title="",
                    k_label="wavenumber k", path=None, dpi: int = 120) -> Figure:
    """Growth rate and phase speed of every branch of ``disp`` against k (log axis).

    ``classical`` -- optional (nk, 2) array of classical ω at the same k
    (:func:`flexitube.stability.dispersion.classical_dispersion`), drawn dashed.
    Units are those of ``disp`` (SI, or dimensionless for a dimensionless tube).
    """
    fig = Figure(figsize=(9, 3.8))
    ax1, ax2 = fig.subplots(1, 2)
    k = disp.k
    for j in range(disp.omega.shape[1]):
        ax1.plot(k, np.maximum(disp.omega[:, j].imag, 0.0), "C0", lw=1.5,
                 label="geometric" if j == 0 else None)
        ax2.plot(k, disp.omega[:, j].real / k, "C0.", ms=2,
                 label="geometric" if j == 0 else None)
    if classical is not None:
        for j in range(classical.shape[1]):
            ax1.plot(k, np.maximum(classical[:, j].imag, 0.0), "C3--", lw=1.2,
                     label="classical (Euler–Bernoulli)" if j == 0 else None)
            ax2.plot(k, classical[:, j].real / k, "C3--", lw=1.0,
                     label="classical (Euler–Bernoulli)" if j == 0 else None)
    ax1.set_xscale("log")
    ax2.set_xscale("log")
    ax2.set_yscale("symlog", linthresh=1.0)
    ax1.set_xlabel(k_label)
    ax2.set_xlabel(k_label)
    ax1.set_ylabel("growth rate Im ω")
    ax2.set_ylabel("phase speed Re ω / k")
    ax1.legend(fontsize=8)
    ax2.legend(fontsize=8)
    ax1.grid(alpha=0.3)
    ax2.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path, dpi)


def threshold_plot(x, curves: dict[str, np.ndarray], *, xlabel: str, ylabel="u_cr",
                   reference: float | None = None, reference_label="classical",
                   logx=False, title="", path=None, dpi: int = 120) -> Figure:
    """Critical flow speeds (one line per entry of ``curves``) against a parameter ``x``.

    ``reference`` draws a horizontal line (e.g. the classical value).
    """
    fig = Figure(figsize=(5.5, 3.8))
    ax = fig.subplots()
    for n, (label, y) in enumerate(curves.items()):
        ax.plot(x, y, f"C{n}-", marker="o", ms=3, label=label)
    if reference is not None:
        ax.axhline(reference, color="k", ls=":", lw=1, label=reference_label)
    if logx:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path, dpi)


def mode_shapes_plot(spectrum, *, count: int = 3, field: int = 0, path=None,
                     dpi: int = 120) -> Figure:
    """Mode shapes of a :class:`flexitube.stability.geometric.FiniteSpectrum` (computed with
    ``modes=True``): |φ| and Re φ of field ``field`` (0: displacement, 1: rotation for a
    transverse block) for the ``count`` lowest modes with Re ω ≥ 0, against s (m).
    """
    from flexitube.stability import chebyshev

    if spectrum.modes is None:
        raise ValueError("spectrum: compute it with modes=True")
    keep = [j for j in range(len(spectrum.omega)) if spectrum.omega[j].real >= 0][:count]
    s_fine = np.linspace(0.0, spectrum.s[-1], 200)
    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.subplots()
    for n, j in enumerate(keep):
        phi = spectrum.modes[field, :, j]
        phi = phi / phi[np.argmax(np.abs(phi))]
        fine = chebyshev.interpolate(phi, s_fine / spectrum.s[-1])
        w = spectrum.omega[j]
        ax.plot(s_fine, fine.real, f"C{n}-", label=f"ω = {w.real:.4g} {w.imag:+.3g}i")
        ax.plot(s_fine, np.abs(fine), f"C{n}:", lw=0.8)
    ax.set_xlabel("s")
    ax.set_ylabel(f"{spectrum.fields[field]}  (Re, and |·| dotted)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path, dpi)
