"""Figures of docs/theory/classical.md (classical model), written to docs/figures/classical/.

    .venv/bin/python docs/figures/make_classical_figures.py
"""

from pathlib import Path

import numpy as np

from flexitube.stability.classical import ClassicalPipe
from flexitube.stability.neutral import neutral_curve
from flexitube.stability.plots import argand, mode_shapes, neutral_plot, omega_curves

OUT = Path(__file__).resolve().parent / "classical"


def main():
    OUT.mkdir(exist_ok=True)
    neutral_plot(neutral_curve(ClassicalPipe(), 0.0, 0.95, 191), path=OUT / "neutral_curve.png")
    u = np.linspace(0.0, 7.0, 141)
    argand(ClassicalPipe(beta=0.2), u, count=3, path=OUT / "argand_beta02.png")
    omega_curves(ClassicalPipe(beta=0.2), u, count=3, path=OUT / "omega_beta02.png")
    mode_shapes(ClassicalPipe(beta=0.2), 5.5914, count=3, path=OUT / "modes_beta02_ucr.png")
    print(f"figures written to {OUT}")


if __name__ == "__main__":
    main()
