"""Torsion of tubes without a clamped end in the linearisation: free–free twist.

The twist of an open tube whose ends are pinned, sliding or free turns every section about the
tangent with no end held against it, so its continuum spectrum is that of a free–free rod: the
rigid rotation (λ = 0, removed) and f_n = (n / 2L) √(G J_p / (ρ J_p)) = (n / 2L) √(G / ρ),
n = 1, 2, … (J_p the polar moment of the hollow circular wall, G = E / (2(1 + ν)) as
flexitube.sections computes it). The discrete twist is a chain of N element inertias ρ J_p Δs
joined by N − 1 springs G J_p / Δs, whose frequencies are f_n (2N / nπ) sin(nπ / 2N): relative
error −(nπ Δs / L)² / 24 + O(Δs⁴), so the tolerance below is twice that, and the error falls
by 4 when N doubles. The fluid has no rotary inertia and does not see the sections' rotation
about the tangent, so the flow leaves the torsion as it is.

The null rotation is removed by a constraint of mass-orthogonality to it (a row of G), which
leaves every other eigenvalue as it is: the bending, axial and shear blocks agree to round-off
with the earlier gauge that fixed the twist of element 0 (and made the torsion that of a rod
fixed in twist at one end, ratios 1 : 3 : 5). Clamped tubes never had either.
"""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest

pytest.importorskip("flexitube.dynamics")

from flexitube.case import Case  # noqa: E402
from flexitube.case.build import steady, system  # noqa: E402
from flexitube.dynamics import equilibrium, initial_state, linearise  # noqa: E402
from flexitube.dynamics.linearise import ATOL, RTOL, components, spectrum  # noqa: E402

lz = importlib.import_module("flexitube.dynamics.linearise")  # the module, not the function

L, E, NU, RHO = 1.0, 5.0e6, 0.5, 1200.0  # m, Pa, -, kg/m³ (the pinned pipe example)
C_T = math.sqrt(E / (2 * (1 + NU)) / RHO)  # √(G/ρ), m/s


def case(n, speed=0.0, start="pinned", end="pinned-sliding", **extra) -> Case:
    return Case.from_dict({
        "tube": {"length": L, "inner_radius": 0.008, "outer_radius": 0.011,
                 "youngs_modulus": E, "wall_density": RHO, "poisson_ratio": NU},
        "fluid": {"density": 1000.0, "speed": speed},
        "boundary": {"start": start, "end": end},
        "discretisation": {"elements": n},
        **extra,
    })


def linear(c: Case, *, at_rest: bool = False):
    sys = system(steady(c))
    state = initial_state(sys) if at_rest else equilibrium(sys, steps=3)
    return sys, linearise(sys, state)


def split(sys, lin):
    """(torsion eigenvalues, the other eigenvalues) of ``lin``, by block: the torsion block
    is the one whose coordinates are all twists (θ about the tangent) of a straight tube."""
    nn = sys.n_nodes
    twist = set(3 * nn + 3 * np.arange(sys.n_elements))
    lam, block, _ = spectrum(lin)
    tors = [b for b, (idx, _) in enumerate(components(lin)) if set(lin.free[idx]) <= twist]
    assert len(tors) == 1
    on = block == tors[0]
    return lam[on], lam[~on]


def frequencies(lam):
    return np.sort(lam.imag[lam.imag > 0]) / (2 * math.pi)


@pytest.fixture(scope="module")
def pinned8():
    return {u: linear(case(8, u)) for u in (0.0, 1.0)}


def test_pinned_torsion_is_free_free_with_and_without_flow(pinned8):
    n = np.arange(1, 4)
    exact = n / (2 * L) * C_T
    tors0 = None
    for u, (sys, lin) in pinned8.items():
        tors, _ = split(sys, lin)
        N = sys.n_elements
        # N elements, one null rotation removed: N - 1 oscillating twists, none at 0 Hz
        assert len(tors) == 2 * (N - 1)
        assert np.all(np.abs(tors.imag) > 0.5 * exact[0] * 2 * math.pi)
        assert np.all(tors.real <= ATOL + RTOL * np.abs(tors))  # no spurious growth
        f = frequencies(tors)[:3]
        err = f / exact - 1
        assert np.all(np.abs(err) <= 2 * (n * math.pi / N) ** 2 / 24), (u, f, exact)
        if tors0 is None:
            tors0 = np.sort_complex(tors)
        else:  # the flow does not act on the torsion
            np.testing.assert_allclose(np.sort_complex(tors), tors0, rtol=1e-12, atol=0)


def test_torsion_converges_at_second_order(pinned8):
    n = np.arange(1, 3)
    exact = n / (2 * L) * C_T
    err8 = frequencies(split(*pinned8[0.0])[0])[:2] / exact - 1
    err16 = frequencies(split(*linear(case(16)))[0])[:2] / exact - 1
    np.testing.assert_allclose(err8 / err16, 4.0, rtol=0.03)


@pytest.mark.parametrize("ends", [("pinned", "pinned-sliding"), ("free", "free")])
def test_other_blocks_unchanged_from_the_twist_gauge(monkeypatch, ends):
    # free–free: the rigid translations and the other two rotations stay (as before); only the
    # twist changes
    c = case(8, 1.0 if ends[0] == "pinned" else 0.0, *ends)
    at_rest = ends[0] == "free"
    sys, lin = linear(c, at_rest=at_rest)
    tors, other = split(sys, lin)
    coordinates = lz._coordinates
    monkeypatch.setattr(lz, "_coordinates", lambda s: coordinates(s, twist_gauge=True))
    monkeypatch.setattr(lz, "_rigid_rotations", lambda *a: [])
    _, old = linear(c, at_rest=at_rest)
    tors_old, other_old = split(sys, old)
    assert old.G.shape[0] == lin.G.shape[0] - 1
    scale = np.abs(other).max()
    np.testing.assert_allclose(np.sort_complex(other), np.sort_complex(other_old), rtol=0,
                               atol=1e-12 * scale)
    f, f_old = frequencies(tors)[:3], frequencies(tors_old)[:2]
    chain = np.sin(np.arange(1, 4) * math.pi / 16)  # free–free chain of 8 elements
    np.testing.assert_allclose(f / f[0], chain / chain[0], rtol=1e-9)
    np.testing.assert_allclose(f_old / f_old[0], [1, 3], rtol=0.03)  # fixed–free, the old gauge


def test_roll_of_a_tube_bent_by_gravity_is_removed():
    # sagged under gravity in the x–z plane: turning every section about its own tangent (nodes
    # at rest) still costs nothing (round section), turning the tube about its chord does not
    # (it lifts the sag: a pendulum). Only the first is constrained, and nothing grows.
    c = case(8, 0.5, loads={"gravity": [0.0, 0.0, -9.81]})
    sys = system(steady(c))
    eq = equilibrium(sys, steps=3)
    lin = linearise(sys, eq)
    assert np.abs(np.asarray(eq.state.config.r)[:, 2]).max() > 0.1
    assert lin.G.shape[0] == sys.n_elements + 1
    lam, _, _ = spectrum(lin)
    assert np.all(lam.real <= ATOL + RTOL * np.abs(lam))
    assert np.abs(lam).min() > 1.0  # no null mode left: the swing about the chord is ~1 Hz


def test_clamped_tube_has_no_extra_constraint():
    sys, lin = linear(case(8, 1.0, "clamped", "free"))
    assert lin.G.shape[0] == sys.n_elements  # the fluid's rows only
    tors, _ = split(sys, lin)
    n = np.arange(1, 3)
    exact = (2 * n - 1) / (4 * L) * C_T  # clamped–free twist
    f = frequencies(tors)[:2]
    assert np.all(np.abs(f / exact - 1) <= 2 * ((2 * n - 1) * math.pi / (2 * 8)) ** 2 / 24)
