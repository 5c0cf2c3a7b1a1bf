"""Initial states for the nonlinear simulator sampled from an exact travelling wave.

The wave ansatz (docs/theory/waves.md §1) gives, at t = 0 and material label s = ξ,
positions r = R(s), frames Λ(s), wall velocity r_t = −c R'(s) = −c Λ Γ, body angular
velocity ω = −c Ω, and relative fluid speed u = c + m0/Q, i.e. a fluid volume flux through a
material section Φ = Q u = m0 + c Q (m³/s). :func:`sample_wave` samples these at the nodes
(positions, velocities, fluxes) and element centres (frames, angular velocities, strains) of
a grid of N elements, as plain NumPy arrays — the layout of ``flexitube.dynamics``
(docs/dev/results-contract.md): nodes i = 0..n_nodes−1 at s_i = i Δs, elements between nodes.
:func:`exact_positions` and :func:`shape_error` give the reference for the comparison after
time t: r(s, t) = R(s − ct).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from flexitube.errors import ParameterError
from flexitube.waves.planar import PlanarWave, matrix_to_quat
from flexitube.waves.reduced import WaveConstants
from flexitube.waves.uniform import UniformWave


@dataclasses.dataclass(frozen=True)
class SampledState:
    """A wave sampled on a grid (SI; NumPy arrays).

    | field | shape | meaning |
    |---|---|---|
    | ``s_node`` | (n_nodes,) | reference arc length of the nodes, m |
    | ``s_element`` | (N,) | element centres, m |
    | ``position`` | (n_nodes, 3) | R(s_i), m |
    | ``velocity`` | (n_nodes, 3) | −c R'(s_i), m/s |
    | ``quaternion`` | (N, 4) | Λ(s_e) as (w, x, y, z), body → spatial |
    | ``angular_velocity`` | (N, 3) | body ω = −c Ω(s_e), 1/s |
    | ``Omega``, ``Gamma`` | (N, 3) | continuous strains at s_e |
    | ``flux`` | (n_nodes,) | fluid volume flux through the node section Q u, m³/s |
    | ``pressure`` | (N,) | p(s_e), Pa |
    | ``flow_speed`` | () | mean flux / A0, m/s (the simulator's cyclic ``flow_speed``) |
    | ``period_vector`` | (3,) | R(L) − R(0) for a cyclic grid, m |
    | ``length`` | () | reference length of the grid L, m |
    """

    s_node: np.ndarray
    s_element: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    quaternion: np.ndarray
    angular_velocity: np.ndarray
    Omega: np.ndarray
    Gamma: np.ndarray
    flux: np.ndarray
    pressure: np.ndarray
    flow_speed: float
    period_vector: np.ndarray
    length: float


def _fields_at(wave, s):
    """R (n,3), Λ (n,3,3), Ω (n,3), Γ (n,3) of a planar or uniform wave at ξ = s (m)."""
    s = np.asarray(s, float)
    if isinstance(wave, UniformWave):
        R, Lam = wave.frames(s)
        n = s.size
        return R, Lam, np.tile(wave.Omega, (n, 1)), np.tile(wave.Gamma, (n, 1))
    if isinstance(wave, PlanarWave):
        ev = wave.evaluate(s)
        n = s.size
        th = ev["theta"]
        c_, s_ = np.cos(th), np.sin(th)
        Lam = np.zeros((n, 3, 3))
        Lam[:, 0, 0], Lam[:, 0, 1], Lam[:, 1, 0], Lam[:, 1, 1], Lam[:, 2, 2] = c_, -s_, s_, c_, 1
        R = np.stack([ev["x"], ev["y"], np.zeros(n)], axis=1)
        Om = np.zeros((n, 3))
        Om[:, 2] = ev["kappa"]
        Ga = np.zeros((n, 3))
        Ga[:, :2] = ev["Gamma"]
        return R, Lam, Om, Ga
    raise ParameterError("wave", "must be a PlanarWave or UniformWave", type(wave).__name__)


def sample_wave(
    wave, n_elements: int, *, n_waves: int = 1, topology: str = "periodic"
) -> SampledState:
    """Sample ``wave`` on N = ``n_elements`` elements covering ``n_waves`` periods (§5).

    ``topology``: "periodic" or "ring" (n_nodes = N, node N ≡ node 0 shifted by the period
    vector) or "open" (n_nodes = N + 1). Frames and angular velocities are taken at element
    centres (second-order consistent with the chord strains Γ_e = Λ_eᵀ(r_{i+1} − r_i)/Δs).
    Returns a :class:`SampledState`; all arrays are NumPy, SI.
    """
    from flexitube.waves.reduced import pointwise_fields

    if topology not in ("periodic", "ring", "open"):
        raise ParameterError("topology", "one of 'periodic', 'ring', 'open'", topology)
    N = int(n_elements)
    if N < 2:
        raise ParameterError("n_elements", "must be an integer >= 2", n_elements)
    nw = int(n_waves)
    if nw < 1:
        raise ParameterError("n_waves", "must be an integer >= 1", n_waves)
    L = nw * float(wave.wavelength)
    if not math.isfinite(L):
        raise ParameterError("wave", "must be periodic (finite wavelength)", wave.wavelength)
    ds = L / N
    n_nodes = N if topology != "open" else N + 1
    s_node = np.arange(n_nodes) * ds
    s_el = (np.arange(N) + 0.5) * ds
    Rn, Lamn, Omn, Gan = _fields_at(wave, s_node)
    Re, Lame, Ome, Gae = _fields_at(wave, s_el)
    k: WaveConstants = wave.constants
    tube = wave.tube
    c = float(k.c)
    velocity = -c * np.einsum("nij,nj->ni", Lamn, Gan)
    fn = pointwise_fields(tube, k, Omn, Gan)
    fe = pointwise_fields(tube, k, Ome, Gae)
    flux = np.asarray(fn["Q"]) * np.asarray(fn["u"])
    R_end = _fields_at(wave, np.array([L]))[0][0]
    A0 = float(tube.area_law.A0)
    return SampledState(
        s_node=s_node,
        s_element=s_el,
        position=Rn,
        velocity=velocity,
        quaternion=matrix_to_quat(Lame),
        angular_velocity=-c * Ome,
        Omega=Ome,
        Gamma=Gae,
        flux=flux,
        pressure=np.asarray(fe["pressure"]),
        flow_speed=float(np.mean(flux) / A0) if A0 > 0 else 0.0,
        period_vector=R_end - Rn[0],
        length=L,
    )


def exact_positions(wave, s, t: float) -> np.ndarray:
    """Exact positions r(s, t) = R(s − c t) (m) of the material points s (m) at time t (s)."""
    s = np.asarray(s, float)
    xi = s - float(wave.constants.c) * float(t)
    if isinstance(wave, PlanarWave):
        ev = wave.evaluate(xi)
        return np.stack([ev["x"], ev["y"], np.zeros(s.size)], axis=1)
    if isinstance(wave, UniformWave):
        # uniform waves are periodic in ξ with the wavelength; frames() accepts any ξ
        return wave.frames(xi)[0]
    raise ParameterError("wave", "must be a PlanarWave or UniformWave", type(wave).__name__)


def shape_error(wave, s, position, t: float) -> float:
    """max_i |r_i − R(s_i − ct)| / Λ: the relative shape error of simulated positions (n,3)."""
    ref = exact_positions(wave, s, t)
    return float(np.max(np.linalg.norm(np.asarray(position) - ref, axis=1)) / wave.wavelength)
