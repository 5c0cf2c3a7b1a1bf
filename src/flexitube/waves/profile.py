"""Sampled travelling-wave profiles: :class:`WaveProfile` and its netCDF/xarray form.

A profile is the wave sampled at points ξ of the travelling coordinate ξ = s − ct (reference
arc length, m). All arrays are NumPy, SI units; the body frame has tangent axis E1 and planar
waves bend about E3 (docs/theory/waves.md §1).
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np

from flexitube.errors import ParameterError


class NoWaveError(ParameterError):
    """No travelling wave exists for the requested parameters (a :class:`ParameterError`).

    ``name`` is the parameter to change, ``allowed`` says why (e.g. the wave speed reaches a
    characteristic speed somewhere along the profile) and what range is admissible when known.
    """


#: name → (unit, description) of every array and scalar of a profile
FIELDS: dict[str, tuple[str, str]] = {
    "xi": ("m", "travelling coordinate xi = s - c t (reference arc length)"),
    "position": ("m", "centre line R(xi), spatial frame"),
    "quaternion": ("1", "frame Lambda(xi) as unit quaternion (w, x, y, z), body -> spatial"),
    "angle": ("rad", "planar tangent angle theta (frame = rotation by theta about e_z)"),
    "Omega": ("1/m", "body curvature/twist Omega = (twist, bend_2, bend_3)"),
    "Gamma": ("1", "body stretch/shear strain Gamma = Lambda^T R'"),
    "curvature": ("1/m", "bending curvature (planar: signed Omega_3; 3D: |(Omega_2, Omega_3)|)"),
    "stretch": ("1", "|Gamma|"),
    "area": ("m2", "flow area A(Omega, Gamma)"),
    "volume_density": ("m2", "fluid volume per reference length Q = A |Gamma|"),
    "u": ("m/s", "fluid velocity relative to the wall, reference length per time"),
    "flow_speed": ("m/s", "fluid speed relative to the wall |u Gamma|"),
    "fluid_speed": ("m/s", "absolute fluid speed |v| = |u - c| |Gamma|"),
    "pressure": ("Pa", "gauge pressure p = -mu"),
    "force": ("N", "internal force n, body frame (a reaction when inextensible)"),
    "moment": ("N m", "internal couple m, body frame"),
    "tension": ("N", "tangential internal force <n, Gamma>/|Gamma|"),
    "fi_volume_flux": ("m3/s", "first integral Q (u - c) evaluated from the Lagrangian"),
    "fi_bernoulli": ("Pa", "first integral p + rho |v|^2 / 2 from the Lagrangian"),
    "fi_force": ("N", "first integral N (spatial) from the Lagrangian"),
    "fi_moment": ("N m", "first integral Lambda (m - c^2 I Omega) + R x N from the Lagrangian"),
    "fi_energy": ("W", "first integral (energy flux - c energy density) from the Lagrangian"),
}

SCALARS: dict[str, tuple[str, str]] = {
    "speed": ("m/s", "wave speed c (reference length per time)"),
    "wavelength": ("m", "xi-period (reference arc length of one wave); inf if not periodic"),
    "volume_flux": ("m3/s", "volume flux m0 = Q (u - c) (the mass flux is rho m0)"),
    "bernoulli": ("Pa", "P_B = p + rho |v|^2 / 2"),
    "energy_flux": ("W", "energy first integral H"),
}

VECTORS: dict[str, tuple[str, str]] = {
    "shift": ("m", "R(xi + wavelength) - R(xi): spatial period vector"),
    "load": ("N", "constant force N = n - T Lambda Gamma (spatial)"),
    "moment_integral": ("N m", "moment first integral M at xi = 0 (spatial, about the origin)"),
}


@dataclasses.dataclass(frozen=True)
class WaveProfile:
    """A travelling wave sampled along ξ (all arrays NumPy, SI; see :data:`FIELDS`).

    Arrays have leading length n (the samples): ``xi`` (n,), ``position`` (n,3),
    ``quaternion`` (n,4), ``angle`` (n,) (planar waves; ``None`` for 3D waves), ``Omega``,
    ``Gamma``, ``force``, ``moment`` (n,3) body frame, ``curvature``, ``stretch``, ``area``,
    ``volume_density``, ``u``, ``flow_speed``, ``fluid_speed``, ``pressure``, ``tension`` (n,).
    ``first_integrals`` maps "volume_flux", "bernoulli", "force", "moment", "energy" to their
    values at every sample, computed from the Lagrangian density (waves.md §2); they are
    constant up to the solver's error.

    Scalars: ``speed`` c (m/s), ``wavelength`` Λ (m; ``inf`` when not periodic), ``volume_flux``
    m0 (m³/s), ``bernoulli`` P_B (Pa), ``energy_flux`` (W); vectors ``shift`` R(ξ+Λ) − R(ξ) (m),
    ``load`` N (N), ``moment_integral`` (N m). ``family`` names the family and
    ``parameters`` holds the inputs (JSON-serialisable).
    """

    family: str
    xi: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    angle: np.ndarray | None
    Omega: np.ndarray
    Gamma: np.ndarray
    curvature: np.ndarray
    stretch: np.ndarray
    area: np.ndarray
    volume_density: np.ndarray
    u: np.ndarray
    flow_speed: np.ndarray
    fluid_speed: np.ndarray
    pressure: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    tension: np.ndarray
    first_integrals: dict
    speed: float
    wavelength: float
    volume_flux: float
    bernoulli: float
    energy_flux: float
    shift: np.ndarray
    load: np.ndarray
    moment_integral: np.ndarray
    parameters: dict = dataclasses.field(default_factory=dict)

    @property
    def x(self) -> np.ndarray:
        """x(ξ), m."""
        return self.position[:, 0]

    @property
    def y(self) -> np.ndarray:
        """y(ξ), m."""
        return self.position[:, 1]

    def first_integral_variation(self) -> dict[str, float]:
        """Relative variation of each first integral along the profile (dimensionless).

        max − min over the samples (max over components for vectors), divided by a scale of
        that integral: |value| when it is not small, otherwise the natural scale built from
        the profile (e.g. max |n| for the force, max |m| + |R||N| for the moment).
        """
        out = {}
        nmax = float(np.max(np.abs(self.force))) + float(np.max(np.abs(self.tension)))
        rmax = float(np.max(np.linalg.norm(self.position, axis=1))) + 1e-300
        mmax = float(np.max(np.abs(self.moment)))
        scales = {
            "volume_flux": abs(self.volume_flux) + 1e-300,
            "bernoulli": max(abs(self.bernoulli), float(np.max(np.abs(self.pressure))), 1.0),
            "force": nmax + 1e-300,
            "moment": mmax + rmax * nmax + 1e-300,
            "energy": None,
        }
        for name, arr in self.first_integrals.items():
            a = np.asarray(arr)
            spread = float(np.max(np.ptp(a, axis=0)))
            scale = scales.get(name)
            if scale is None:
                scale = float(np.max(np.abs(a))) + nmax * abs(self.speed) + 1e-300
            out[name] = spread / scale
        return out

    def to_xarray(self):
        """This profile as an :class:`xarray.Dataset` (coordinate ``xi``; units in attrs).

        Write it with ``profile.to_xarray().to_netcdf(path)``. Vector fields have a second
        dimension ``component`` (3) or ``quat`` (4); scalars and the inputs are attributes.
        """
        import xarray as xr

        data = {}
        for name, (unit, desc) in FIELDS.items():
            if name == "xi":
                continue
            if name.startswith("fi_"):
                val = self.first_integrals.get(name[3:])
            else:
                val = getattr(self, name)
            if val is None:
                continue
            val = np.asarray(val, dtype=float)
            dims = (
                ("xi",) if val.ndim == 1 else ("xi", "quat" if val.shape[1] == 4 else "component")
            )
            data[name] = xr.Variable(dims, val, attrs={"units": unit, "long_name": desc})
        attrs = {"family": self.family, "title": f"flexitube travelling wave, family {self.family}"}
        for name, (unit, _desc) in SCALARS.items():
            attrs[name] = float(getattr(self, name))
            attrs[f"{name}_units"] = unit
        for name, (unit, _desc) in VECTORS.items():
            attrs[name] = np.asarray(getattr(self, name), dtype=float)
            attrs[f"{name}_units"] = unit
        attrs["parameters_json"] = json.dumps(_jsonable(self.parameters))
        ds = xr.Dataset(
            data,
            coords={
                "xi": xr.Variable("xi", np.asarray(self.xi, float), attrs={"units": "m"}),
                "component": ("component", np.arange(3)),
            },
            attrs=attrs,
        )
        return ds

    def summary(self) -> dict:
        """JSON-serialisable summary: scalars, vectors, extrema of the main fields, variations."""
        out = {"family": self.family, "parameters": _jsonable(self.parameters)}
        for name in SCALARS:
            out[name] = _num(getattr(self, name))
        for name in VECTORS:
            out[name] = [_num(v) for v in np.asarray(getattr(self, name), float)]
        for name in ("curvature", "pressure", "flow_speed", "tension", "stretch", "area"):
            arr = np.asarray(getattr(self, name))
            out[f"{name}_min"] = _num(arr.min())
            out[f"{name}_max"] = _num(arr.max())
        if self.angle is not None:
            out["angle_max"] = _num(np.max(np.abs(self.angle)))
        out["height"] = _num(np.ptp(self.position[:, 1]))
        out["first_integral_variation"] = {
            k: _num(v) for k, v in self.first_integral_variation().items()
        }
        return out


def _num(v):
    v = float(v)
    return v if math.isfinite(v) else str(v)


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [_jsonable(v) for v in obj.tolist()]
    if isinstance(obj, bool | str) or obj is None:
        return obj
    try:
        return _num(obj)
    except (TypeError, ValueError):
        return str(obj)
