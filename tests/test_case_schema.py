"""Case files: validation messages (one line naming the key), defaults, model objects, TOML."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from flexitube import Tube
from flexitube.case import Case
from flexitube.case.schema import SECTIONS
from flexitube.errors import ParameterError
from flexitube.model import ConstantArea, CustomArea, ExponentialArea, StrainArea

ROOT = Path(__file__).resolve().parents[1]


def error(data) -> str:
    with pytest.raises(ParameterError) as info:
        Case.from_dict(data)
    msg = str(info.value)
    assert "\n" not in msg
    return msg


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        ({"tube": {"inner_radius": 0.012}},
         "tube.inner_radius: must be < tube.outer_radius (0.011 m), got 0.012"),
        ({"tube": {"inner_radus": 0.012}},
         "tube.inner_radus: unknown key; did you mean 'inner_radius'?"),
        ({"tubes": {}}, "tubes: unknown key; did you mean 'tube'?"),
        ({"discretization": {"elements": 10}},
         "discretization: unknown key; did you mean 'discretisation'?"),
        ({"tube": {"gravity": [0, 0, -9.81]}},
         "tube.gravity: unknown key here; did you mean loads.gravity?"),
        ({"tube": {"length": "2"}}, "tube.length: must be a number in m, got '2'"),
        ({"tube": {"length": True}}, "tube.length: must be a number in m, got True"),
        ({"tube": {"length": -1.0}}, "tube.length: must be > 0 m, got -1.0"),
        ({"tube": {"youngs_modulus": 0}}, "tube.youngs_modulus: must be > 0 Pa, got 0"),
        ({"discretisation": {"elements": 1}}, "discretisation.elements: must be >= 2, got 1"),
        ({"discretisation": {"elements": 10.5}},
         "discretisation.elements: must be an integer, got 10.5"),
        ({"boundary": {"start": "clampd"}},
         "boundary.start: must be one of 'clamped', 'pinned', 'free', 'clamped-sliding', "
         "'pinned-sliding', got 'clampd' (did you mean 'clamped'?)"),
        ({"loads": {"gravity": [0, -9.81]}},
         "loads.gravity: must be a list of 3 finite numbers [x, y, z] (unit: m/s^2), got "
         "[0, -9.81]"),
        # NaN and ±inf are not physical numbers: every float key, vector and table refuses them
        ({"loads": {"gravity": [0.0, float("inf"), 0.0]}},
         "loads.gravity: must be a list of 3 finite numbers [x, y, z] (unit: m/s^2), got "
         "[0.0, inf, 0.0]"),
        ({"initial": {"origin": [float("nan"), 0.0, 0.0]}},
         "initial.origin: must be a list of 3 finite numbers [x, y, z] (unit: m), got "
         "[nan, 0.0, 0.0]"),
        ({"fluid": {"speed": float("nan")}},
         "fluid.speed: must be a finite number or a list of finite [time (s), value] pairs "
         "with increasing times (unit: m/s), got nan"),
        ({"fluid": {"flux": [[0.0, 0.0], [1.0, float("-inf")]]}},
         "fluid.flux: must be a finite number or a list of finite [time (s), value] pairs "
         "with increasing times (unit: m^3/s), got [[0.0, 0.0], [1.0, -inf]]"),
        ({"tube": {"natural_curvature": [0.0, 0.0, float("inf")]}},
         "tube.natural_curvature: must be a list of 3 finite numbers [x, y, z] (unit: 1/m), "
         "got [0.0, 0.0, inf]"),
        ({"tube": {"length": float("inf")}}, "tube.length: must be a finite number (unit: m), "
         "got inf"),
        ({"loads": {"point": [{"forse": [1, 0, 0]}]}},
         "loads.point[0].forse: unknown key; did you mean 'force'?"),
        ({"loads": {"point": [{"s": 2.0}]}},
         "loads.point[0].s: must be in [0, tube.length] = [0, 1] m, got 2.0"),
        ({"loads": {"point": [{"start": 1.0, "stop": 0.5}]}},
         "loads.point[0].stop: must be > start (1 s), got 0.5"),
        ({"fluid": {"speed": 3.0, "flux": 1e-3}},
         "fluid.flux: give either fluid.speed or fluid.flux, not both"),
        ({"fluid": {"speed": [[0.0, 1.0], [0.0, 2.0]]}},
         "fluid.speed: must be a finite number or a list of finite [time (s), value] pairs "
         "with increasing times (unit: m/s), got [[0.0, 1.0], [0.0, 2.0]]"),
        ({"fluid": {"speed": 2.0}, "boundary": {"flow": "closed"}},
         'fluid.speed: must be 0 with boundary.flow = "closed", got 2.0'),
        ({"tube": {"inner_radius": 0.0}},
         "tube.inner_radius: must be > 0 when fluid.density > 0 (set fluid.density = 0 for an "
         "empty or solid tube), got 0.0"),
        ({"tube": {"shear_modulus": 1e6, "youngs_modulus": 5e6}},
         "tube.shear_modulus: must be in [E/3, ∞) = [1.66667e+06, ∞) Pa (Poisson's ratio in "
         "(-1, 0.5]); it implies ν = 1.5, got 1000000.0"),
        ({"tube": {"shear_modulus": 2e6, "poisson_ratio": 0.3}},
         "tube.poisson_ratio: give either tube.shear_modulus or tube.poisson_ratio, not both"),
        ({"tube": {"bending_stiffness": 1.0}},
         'tube.bending_stiffness: only used with tube.section = "properties"'),
        ({"tube": {"section": "properties", "bending_stiffness": [1.0, -2.0, 1.0],
                   "shear_stiffness": 1e3, "mass_per_length": 0.2, "rotary_inertia": 0.0,
                   "flow_area": 1e-4}},
         "tube.bending_stiffness: every component must be > 0, got [1.0, -2.0, 1.0]"),
        ({"tube": {"section": "properties", "bending_stiffness": 1.0}},
         'tube.shear_stiffness: required with tube.section = "properties"'),
        ({"cross_section": {"a_stretch": -1.0}},
         'cross_section.a_stretch: only used with cross_section.law = "strain" or '
         '"exponential", got -1.0'),
        ({"cross_section": {"law": "custom"}},
         'cross_section.function: required with law = "custom": "module:function" or '
         '"file.py:function"'),
        ({"boundary": {"topology": "ring", "end": "pinned"}},
         'boundary.end: not used with boundary.topology = "ring"'),
        ({"initial": {"normal": [2.0, 0.0, 0.0]}},
         "initial.normal: must not be parallel to initial.direction, got [2.0, 0.0, 0.0]"),
        ({"initial": {"shape": "wave"}},
         'initial.shape: "wave" needs boundary.topology = "periodic" or "ring", got \'wave\''),
        # [wave]: exact travelling waves
        ({"wave": {"family": "general"}},
         'wave.family: only used with initial.shape = "wave", got \'general\''),
        ({"initial": {"shape": "wave"}, "boundary": {"topology": "periodic"},
          "wave": {"family": "elastic"}},
         "wave.family: must be one of 'linear', 'elastica', 'quadrature', 'general', 'ring', "
         "got 'elastic' (did you mean 'elastica'?)"),
        ({"initial": {"shape": "wave"}, "boundary": {"topology": "periodic"},
          "wave": {"famly": "general"}}, "wave.famly: unknown key; did you mean 'family'?"),
        ({"initial": {"shape": "wave"}, "boundary": {"topology": "periodic"},
          "wave": {"family": "ring"}},
         'wave.family: "ring" needs boundary.topology = "ring", got \'ring\''),
        ({"initial": {"shape": "wave"}, "boundary": {"topology": "ring"},
          "wave": {"family": "general", "speed": 8.0}},
         'wave.family: "general" needs boundary.topology = "periodic" (on a ring: "ring" or '
         '"linear"), got \'general\''),
        ({"initial": {"shape": "wave"}, "boundary": {"topology": "periodic"},
          "wave": {"family": "general"}},
         'wave.speed: required with wave.family = "general" (m/s)'),
        ({"initial": {"shape": "wave"}, "boundary": {"topology": "periodic"},
          "wave": {"family": "elastica", "speed": 1.0}},
         'wave.amplitude: required with wave.family = "elastica" (rad)'),
        ({"initial": {"shape": "wave"}, "boundary": {"topology": "periodic"},
          "wave": {"family": "quadrature", "speed": 1.0, "amplitude": 3.5}},
         "wave.amplitude: must be < 3.14159 rad, got 3.5"),
        ({"initial": {"shape": "wave", "perturbation": 0.01},
          "boundary": {"topology": "periodic"}, "wave": {"family": "general", "speed": 8.0}},
         'initial.perturbation: not used with wave.family = "general" (the exact wave sets '
         "the whole initial state; its amplitude is wave.amplitude, rad)"),
        ({"initial": {"shape": "wave"}, "boundary": {"topology": "periodic"},
          "wave": {"amplitude": 0.3}},
         "wave.amplitude: only used with the exact families (elastica, quadrature, general, "
         "ring); the linear wave's amplitude is initial.perturbation (m)"),
        ({"initial": {"shape": "wave", "wavenumber": 3}, "boundary": {"topology": "ring"},
          "wave": {"family": "ring"}},
         'initial.wavenumber: not used with wave.family = "ring" (a uniform wave: a circle)'),
        # initial.shape = "mode"
        ({"initial": {"mode": 2}}, 'initial.mode: only used with initial.shape = "mode", got 2'),
        ({"initial": {"shape": "mode"}},
         'initial.perturbation: must be > 0 with initial.shape = "mode" (the largest node '
         "displacement of the mode, m), got 0.0"),
        ({"initial": {"shape": "mode", "perturbation": 0.01, "perturbation_velocity": 0.1}},
         'initial.perturbation_velocity: not used with initial.shape = "mode" (the mode\'s '
         "own velocity is used), got 0.1"),
        ({"initial": {"shape": "mode", "perturbation": 0.01},
          "fluid": {"speed": 3.0, "ramp_time": 0.5}},
         'fluid.ramp_time: must be 0 with initial.shape = "mode" (the mode is one of the '
         "steady flow), got 0.5"),
        ({"initial": {"shape": "mode", "perturbation": 0.01},
          "loads": {"point": [{"force": [0, 1.0, 0], "stop": 0.1}]}},
         'loads.point[0].stop: not used with initial.shape = "mode" (the mode is one of the '
         "equilibrium under steady loads)"),
        ({"output": {"fields": ["presure"]}},
         "output.fields: unknown result variable 'presure' (did you mean 'pressure'?)"),
        ({"output": {"every": 2.0}}, "output.every: must be <= run.duration (1 s), got 2.0"),
        ({"integrator": {"time_step": 0.01}, "output": {"every": 0.001}},
         "output.every: must be >= integrator.time_step (0.01 s), got 0.001"),
        ({"tube": 3}, "tube: must be a table ([tube]), got 3"),
        # a case file writes only inside its own folder
        ({"output": {"directory": "../elsewhere"}},
         "output.directory: must be a folder inside the case's folder (a relative path "
         "without ..); write elsewhere with --out, got '../elsewhere'"),
        ({"output": {"directory": "/etc/x"}},
         "output.directory: must be a folder inside the case's folder (a relative path "
         "without ..); write elsewhere with --out, got '/etc/x'"),
        # finite but beyond what the model represents (derived quantities overflow float64)
        ({"tube": {"length": 1e308}}, "tube.length: must be <= 100000 m, got 1e+308"),
        ({"tube": {"youngs_modulus": 1e308}},
         "tube.youngs_modulus: must be <= 1e+13 Pa, got 1e+308"),
        ({"fluid": {"density": 1e200}}, "fluid.density: must be <= 100000 kg/m^3, got 1e+200"),
        ({"run": {"duration": 1e300}}, "run.duration: must be <= 1e+09 s, got 1e+300"),
        ({"integrator": {"time_step": 1e-300}},
         "integrator.time_step: must be >= run.duration / 1e+10 = 1e-10 s (at most 1e+10 "
         "steps), got 1e-300"),
    ],
)
def test_one_line_error_names_the_key(data, expected):
    assert error(data) == expected


def test_several_errors_are_counted():
    msg = error({"tube": {"length": -1.0, "outer_radius": -1.0}})
    assert msg.startswith("tube.length: must be > 0 m, got -1.0") and "(and 1 more)" in msg


def test_invalid_toml_is_one_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[tube]\nlength = = 1\n")
    with pytest.raises(ParameterError, match=r"bad.toml: invalid TOML: .*line 2"):
        Case.from_toml(p)
    with pytest.raises(ParameterError, match="CASE: file not found"):
        Case.from_toml(tmp_path / "missing.toml")


def test_hostile_keys_and_nesting_stay_one_short_line(tmp_path):
    # a newline in a key is shown escaped, a 10 MB key is cut, deep nesting is an error
    assert error({"run": {"bad\nkey": 1}}).startswith("run.bad\\nkey: unknown key")
    msg = error({"run": {"x" * 10_000_000: 1}})
    assert msg.startswith("run.xxx") and len(msg) < 600
    p = tmp_path / "deep.toml"
    p.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(ParameterError, match="deep.toml: invalid TOML: arrays or tables "
                                             "nested too deeply"):
        Case.from_toml(p)


def test_every_key_documents_unit_and_description():
    for section, model in SECTIONS.items():
        for name, info in model.model_fields.items():
            assert info.description, f"{section}.{name} lacks a description"
            assert "unit" in (info.json_schema_extra or {}), f"{section}.{name} lacks a unit"


def test_defaults_build_the_hollow_circular_tube():
    case = Case.from_dict({})
    tube = case.tube_model()
    ro, ri, E = 0.011, 0.008, 5e6
    EI = E * math.pi * (ro**4 - ri**4) / 4
    assert np.allclose(tube.bending_stiffness, [EI / 1.5, EI, EI])  # G = E/3 (ν = 0.5)
    assert tube.mass_per_length == pytest.approx(1200 * math.pi * (ro**2 - ri**2))
    assert isinstance(tube.area_law, ConstantArea)
    assert tube.area_law.A0 == pytest.approx(math.pi * ri**2)
    ref = Tube.hollow_circular(inner_radius=ri, outer_radius=ro, youngs_modulus=E,
                               wall_density=1200.0, fluid_density=1000.0)
    assert np.allclose(tube.shear_stiffness, ref.shear_stiffness)


def test_properties_section_and_area_laws(tmp_path):
    base = {"tube": {"section": "properties", "bending_stiffness": [1.0, 2.0, 3.0],
                     "shear_stiffness": 1e4, "mass_per_length": 0.3, "rotary_inertia": 1e-5,
                     "flow_area": 1e-4}}
    tube = Case.from_dict(base).tube_model()
    assert np.allclose(tube.bending_stiffness, [1, 2, 3])
    assert np.allclose(tube.shear_stiffness, 1e4)
    strain = Case.from_dict({**base, "cross_section": {"law": "strain", "a_stretch": -1.0,
                                                        "a_curvature": -0.5}})
    law = strain.tube_model().area_law
    assert isinstance(law, StrainArea) and law.a_curvature == -0.5
    expo = Case.from_dict({"cross_section": {"law": "exponential", "a_curvature": -0.2}})
    assert isinstance(expo.tube_model().area_law, ExponentialArea)
    (tmp_path / "law.py").write_text(
        "import jax.numpy as jnp\n"
        "def area(dOmega, Gamma, A0):\n"
        "    return A0 * jnp.exp(-0.3 * (dOmega[..., 1]**2 + dOmega[..., 2]**2))\n"
    )
    case_file = tmp_path / "c.toml"
    case_file.write_text('[cross_section]\nlaw = "custom"\nfunction = "law.py:area"\n')
    custom = Case.from_toml(case_file).tube_model().area_law
    assert isinstance(custom, CustomArea)
    assert float(custom(np.zeros(3), np.array([1.0, 0, 0]))) == pytest.approx(custom.A0)
    case_file.write_text('[cross_section]\nlaw = "custom"\nfunction = "nope.py:area"\n')
    with pytest.raises(ParameterError, match=r"^cross_section.function: no such file"):
        Case.from_toml(case_file).tube_model()


def test_custom_law_code_must_come_from_the_case_folder(tmp_path):
    # a case file from elsewhere must not run code from anywhere: a file outside its folder
    # or an installed module is refused before anything is executed, unless allowed
    marker = tmp_path / "EXECUTED"
    (tmp_path / "law.py").write_text(
        f"open({str(marker)!r}, 'w').write('x')\n"
        "import jax.numpy as jnp\n"
        "def area(dOmega, Gamma, A0):\n"
        "    return A0 + 0.0 * Gamma[..., 0]\n")
    (tmp_path / "cases").mkdir()
    outside = tmp_path / "cases" / "outside.toml"
    outside.write_text('[cross_section]\nlaw = "custom"\nfunction = "../law.py:area"\n')
    module = tmp_path / "cases" / "module.toml"
    module.write_text('[cross_section]\nlaw = "custom"\nfunction = "os:system"\n')
    for path, needle in ((outside, "is a file outside the case's folder"),
                         (module, "imports an installed module")):
        case = Case.from_toml(path)  # reading it runs nothing
        for action in (case.custom_code, case.tube_model):
            with pytest.raises(ParameterError, match=f"^cross_section.function: {needle}"):
                action()
    assert not marker.exists()
    # allowed: the file is run; the module is loaded and found not to be an area law
    allowed = Case.from_toml(outside, allow_code_outside=True)
    assert "law.py" in allowed.custom_code() and not marker.exists()
    assert isinstance(allowed.tube_model().area_law, CustomArea) and marker.exists()
    assert allowed.with_value("fluid.speed", 3.0).custom_code() == allowed.custom_code()
    with pytest.raises(ParameterError, match="^cross_section.function: cannot be evaluated as "
                                             "an area law"):
        Case.from_toml(module, allow_code_outside=True).tube_model()


def test_resolved_toml_round_trip_and_dotted_keys():
    case = Case.from_dict({"title": "x", "loads": {"gravity": [0, 0, -9.81],
                                                  "point": [{"force": [0, 1, 0],
                                                             "stop": 0.1}]},
                           "fluid": {"speed": [[0.0, 0.0], [1.0, 5.0]]}})
    text = case.to_toml()
    again = Case.from_dict(tomllib.loads(text))
    assert again == case
    assert case.get("loads.gravity[2]") == -9.81
    assert case.get("loads.point[0].stop") == 0.1
    changed = case.with_value("loads.gravity[2]", -1.0).with_value("tube.length", 2.0)
    assert changed.loads.gravity == (0.0, 0.0, -1.0) and changed.tube.length == 2.0
    assert case.loads.gravity[2] == -9.81  # the original is unchanged (immutable)
    with pytest.raises(ParameterError, match=r"^fluid.sped: unknown case key; did you mean"):
        case.get("fluid.sped")
    with pytest.raises(ParameterError, match=r"^tube.length: must be > 0 m"):
        case.with_value("tube.length", -3.0)
    with pytest.raises(ParameterError, match="single numeric"):
        case.numeric("boundary.start")


def test_dimensionless_groups_of_the_default_hose():
    g = Case.from_dict({"fluid": {"speed": 4.0}}).dimensionless()
    ri, ro, E = 0.008, 0.011, 5e6
    EI = E * math.pi * (ro**4 - ri**4) / 4
    M, m = 1000 * math.pi * ri**2, 1200 * math.pi * (ro**2 - ri**2)
    assert g["beta"] == pytest.approx(M / (M + m))
    assert g["u"] == pytest.approx(4.0 * math.sqrt(M / EI))


@pytest.mark.parametrize("data", [
    {"boundary": {"topology": "ring"}, "fluid": {"speed": 1.0}},
    {"boundary": {"topology": "periodic"}, "initial": {"shape": "wave", "wavenumber": 2},
     "wave": {"family": "general", "speed": 8.0}},
    {"boundary": {"topology": "ring"}, "initial": {"shape": "wave"}, "wave": {"family": "ring"}},
    {"boundary": {"topology": "periodic"}, "initial": {"shape": "wave", "perturbation": 0.01},
     "wave": {"speed": 2.0}},
    {"initial": {"shape": "mode", "mode": 2, "perturbation": 0.01}, "fluid": {"speed": 3.0}},
    {"tube": {"section": "properties", "bending_stiffness": 1.0, "shear_stiffness": 1e3,
              "mass_per_length": 0.2, "rotary_inertia": 0.0, "flow_area": 1e-4}},
])
def test_resolved_case_is_a_valid_case(data):
    case = Case.from_dict(data)
    again = Case.from_dict(tomllib.loads(case.to_toml()))
    assert again == case
    assert again.with_value("run.duration", 2.0).run.duration == 2.0


def test_overrides_are_validated_like_the_file_and_recorded():
    from flexitube.case.case import parse_override

    case = Case.from_toml(ROOT / "examples" / "garden_hose_flutter.toml")
    new = case.with_overrides(["fluid.speed=7", "boundary.end=free", "run.duration=3",
                               "loads.gravity=[0, 0, -9.81]"])
    assert (new.fluid.speed, new.run.duration, new.loads.gravity) == (7.0, 3.0, (0, 0, -9.81))
    assert new.overrides == ("fluid.speed=7", 'boundary.end="free"', "run.duration=3",
                             "loads.gravity=[0, 0, -9.81]")
    assert new.text == case.text and new.path == case.path  # the file as written, kept
    # the same checks and messages as a case file
    for item, message in (
            ("fluid.sped=3", "fluid.sped: unknown case key; did you mean 'speed'?"),
            ("tube.inner_radius=0.02", "tube.inner_radius: must be < tube.outer_radius"),
            ("fluidspeed", "--set: must be KEY=VALUE"),
            ("fluid.speed=", "--set: must be KEY=VALUE"),
            ("fluid.speed=1 2", "fluid.speed: --set value is not a TOML value")):
        with pytest.raises(ParameterError) as err:
            case.with_overrides([item])
        assert str(err.value).startswith(message), str(err.value)
    assert parse_override(" tube.length = 2.5 ") == ("tube.length", 2.5)
