"""`Case`: a validated case file, with the model objects it describes.

A case is read from TOML (:meth:`Case.from_toml`), from a string or from a dict, validated
against :mod:`flexitube.case.schema` and turned into model objects (:meth:`Case.tube_model`).
Every validation failure becomes one :class:`flexitube.errors.ParameterError` whose message
names the key, e.g.::

    tube.inner_radius: must be < tube.outer_radius (0.011 m), got 0.012
    tube.inner_radus: unknown key; did you mean 'inner_radius'?
    fluid.speed: must be a finite number or a list of finite [time (s), value] pairs …, got 'fast'

so the command line can print it on one line with exit code 2.
"""

from __future__ import annotations

import difflib
import math
import re
import tomllib
from pathlib import Path
from typing import Any

import pydantic
from pydantic import PrivateAttr

from flexitube.case.schema import SECTIONS, CaseModel, ConsistencyError, Section
from flexitube.errors import ParameterError
from flexitube.sections import hollow_circle

# ---------------------------------------------------------------------------------------------
# Turning pydantic errors into one-line messages


def _key(loc: tuple) -> str:
    """('loads', 'point', 0, 'force') → 'loads.point[0].force'."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _section_class(annotation):
    """The Section model behind an annotation (a section, or list[section]), else None."""
    if isinstance(annotation, type) and issubclass(annotation, Section):
        return annotation
    inner = getattr(annotation, "__args__", ())
    if inner and isinstance(inner[0], type) and issubclass(inner[0], Section):
        return inner[0]
    return None


def _section_at(loc: tuple):
    """The section model whose keys live at ``loc`` (``()`` → the whole case), else None."""
    model: Any = CaseModel
    for part in loc:
        if isinstance(part, int):
            continue
        if model is None or part not in model.model_fields:
            return None
        model = _section_class(model.model_fields[part].annotation)
    return model


def _unit(loc: tuple) -> str:
    model = _section_at(loc[:-1])
    name = loc[-1] if loc else None
    if model is None or name not in model.model_fields:
        return ""
    extra = model.model_fields[name].json_schema_extra or {}
    unit = extra.get("unit", "")
    return "" if unit in ("", "1") else unit


def _suggest(loc: tuple) -> str:
    """'did you mean …' for an unknown key at ``loc``."""
    key = str(loc[-1])
    model = _section_at(loc[:-1])
    valid = list(model.model_fields) if model is not None else []
    close = difflib.get_close_matches(key, valid, n=1, cutoff=0.6)
    if close:
        return f"unknown key; did you mean {close[0]!r}?"
    here = loc[0] if len(loc) > 1 else None
    for sec, cls in SECTIONS.items():  # a key written in the wrong table
        if key in cls.model_fields and sec != here:
            return f"unknown key here; did you mean {sec}.{key}?"
    return "unknown key; valid keys: " + ", ".join(valid)


def _allowed(err: dict, loc: tuple) -> str:
    t = err["type"]
    ctx = err.get("ctx") or {}
    unit = _unit(loc)
    u = f" {unit}" if unit else ""
    if t == "extra_forbidden":
        return _suggest(loc)
    if t == "missing":
        return "required"
    if t in ("float_type", "float_parsing", "finite_number"):
        return f"must be a number{' in ' + unit if unit else ''}"
    if t in ("int_type", "int_from_float", "int_parsing"):
        return "must be an integer"
    if t == "bool_type":
        return "must be true or false"
    if t == "string_type":
        return "must be a string"
    if t in ("list_type", "tuple_type"):
        return "must be a list"
    if t in ("model_type", "dict_type", "model_attributes_type"):
        return f"must be a table ([{_key(loc)}])"
    if t == "literal_error":
        expected = ctx.get("expected", "")
        options = re.findall(r"'([^']*)'", expected)
        close = difflib.get_close_matches(str(err.get("input")), options, n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        listed = ", ".join(repr(o) for o in options)
        return f"must be one of {listed}, got {err.get('input')!r}{hint}"
    bounds = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
              "less_than_equal": "<="}
    if t in bounds:
        (value,) = [v for k, v in ctx.items() if k in ("gt", "ge", "lt", "le")]
        return f"must be {bounds[t]} {value:g}{u}"
    if t == "flexitube":
        return err["msg"] + (f" (unit: {unit})" if unit else "")
    if t in ("too_short", "too_long"):
        return "has the wrong number of entries"
    return err["msg"]


def parameter_error(exc: pydantic.ValidationError) -> ParameterError:
    """The first error of a pydantic ``ValidationError`` as a one-line :class:`ParameterError`.

    The name is the dotted case-file key; the message says what is allowed and what was given.
    When there are several errors, " (and N more)" is appended.
    """
    errors = exc.errors(include_url=False)
    err = errors[0]
    loc = tuple(err["loc"])
    more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
    cause = (err.get("ctx") or {}).get("error")
    if isinstance(cause, ConsistencyError):
        name = cause.key if not loc else f"{_key(loc)}.{cause.key}"
        name = re.sub(r"\.\[", "[", name)
        out = ParameterError(name, cause.allowed, cause.got)
    else:
        no_got = ("extra_forbidden", "missing", "literal_error")
        got = err.get("input") if err["type"] not in no_got else None
        if isinstance(got, dict):
            got = None
        out = ParameterError(_key(loc) or "case", _allowed(err, loc), got)
    if more:
        out.args = (str(out) + more,)
    return out


# ---------------------------------------------------------------------------------------------
# TOML writing (the resolved case); the structure is known: tables of scalars and lists


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        if "\n" in v:
            return '"""\n' + v.replace("\\", "\\\\").replace('"""', '\\"""') + '"""'
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def to_toml(data: dict) -> str:
    """Serialise a case dict (tables of scalars, lists and arrays of tables) as TOML text."""
    lines: list[str] = []

    def table(prefix: str, d: dict):
        scalars = {k: v for k, v in d.items() if not isinstance(v, dict) and not (
            isinstance(v, list) and v and isinstance(v[0], dict))}
        if prefix and (scalars or not d):
            lines.append(f"\n[{prefix}]")
        for k, v in scalars.items():
            lines.append(f"{k} = {_toml_value(v)}")
        for k, v in d.items():
            name = f"{prefix}.{k}" if prefix else k
            if isinstance(v, dict):
                table(name, v)
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                for item in v:
                    lines.append(f"\n[[{name}]]")
                    for kk, vv in item.items():
                        lines.append(f"{kk} = {_toml_value(vv)}")

    table("", data)
    return "\n".join(lines).lstrip("\n") + "\n"


def _plain(obj):
    """Tuples → lists, recursively (TOML/JSON-friendly)."""
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    return obj


_INDEXED = re.compile(r"^(.*)\[(\d+)\]$")
_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\[\d+\])?(\.[A-Za-z_][A-Za-z0-9_]*(\[\d+\])?)*$")


def parse_override(text: str) -> tuple[str, Any]:
    """``"fluid.speed=7"`` → ``("fluid.speed", 7)``: a dotted case key and a TOML value (a
    bare word that is not TOML is a string); ParameterError ``--set`` on anything else."""
    key, sep, raw = str(text).partition("=")
    key, raw = key.strip(), raw.strip()
    if not sep or not _KEY.match(key) or not raw:
        raise ParameterError("--set", "must be KEY=VALUE with a dotted case key, e.g. "
                             "fluid.speed=7 or loads.gravity=[0, 0, -9.81]", text)
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.:/\-]*", raw):
            raise ParameterError(key, "--set value is not a TOML value (quote strings: "
                                 "key=\"text\")", raw) from None
        value = raw
    return key, value


# ---------------------------------------------------------------------------------------------


class Case(CaseModel):
    """A validated case: the whole case file, every key filled in (schema: `flexitube.case.schema`).

    Build it with :meth:`from_toml`, :meth:`from_string` or :meth:`from_dict`; sections are
    attributes (``case.tube.length`` in m, ``case.fluid.speed`` in m/s, …). The original text
    and location are kept (:attr:`text`, :attr:`path`) so results files can embed them.

    Example::

        case = Case.from_toml("examples/garden_hose_flutter.toml")
        faster = case.with_value("fluid.speed", 8.0)
        tube = faster.tube_model()   # flexitube.Tube
    """

    _text: str | None = PrivateAttr(None)
    _path: Path | None = PrivateAttr(None)
    _allow_code_outside: bool = PrivateAttr(False)
    _overrides: tuple[str, ...] = PrivateAttr(())

    # -- construction ---------------------------------------------------------------------------

    @classmethod
    def from_dict(cls, data: dict, *, text: str | None = None, path=None,
                  allow_code_outside: bool = False) -> Case:
        """Validate a dict of case tables (as parsed from TOML); raises ParameterError.

        ``allow_code_outside``: a custom law (``cross_section.function``) may be code from
        outside the case's folder (see :meth:`custom_code`)."""
        if not isinstance(data, dict):
            raise ParameterError("case", "must be a table of tables", type(data).__name__)
        try:
            case = cls.model_validate(data)
        except pydantic.ValidationError as exc:
            raise parameter_error(exc) from None
        case._text = text
        case._path = None if path is None else Path(path)
        case._allow_code_outside = bool(allow_code_outside)
        return case

    @classmethod
    def from_string(cls, text: str, *, path=None, allow_code_outside: bool = False) -> Case:
        """Parse and validate TOML text; ``path`` (optional) locates relative file names."""
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            name = str(path) if path is not None else "case"
            raise ParameterError(name, f"invalid TOML: {exc}") from None
        except RecursionError:  # Python's TOML parser recurses into nested arrays and tables
            name = str(path) if path is not None else "case"
            raise ParameterError(name, "invalid TOML: arrays or tables nested too deeply "
                                 "to read") from None
        return cls.from_dict(data, text=text, path=path, allow_code_outside=allow_code_outside)

    @classmethod
    def from_toml(cls, path, *, allow_code_outside: bool = False) -> Case:
        """Read and validate a TOML case file (SI units; keys in docs/reference/case-file.md).

        ``allow_code_outside``: see :meth:`from_dict`."""
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ParameterError("CASE", "file not found", str(path)) from None
        except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
            raise ParameterError("CASE", f"cannot read the case file ({exc})", str(path)) from None
        return cls.from_string(text, path=p, allow_code_outside=allow_code_outside)

    # -- what it came from ----------------------------------------------------------------------

    @property
    def path(self) -> Path | None:
        """Case file path (None when built from a dict or a string)."""
        return self._path

    @property
    def base_dir(self) -> Path:
        """Directory that relative paths in the case are resolved against."""
        return self._path.parent if self._path is not None else Path.cwd()

    @property
    def name(self) -> str:
        """Short name: the case file's stem, or a slug of the title, or "case"."""
        if self._path is not None:
            return self._path.stem
        slug = re.sub(r"[^a-z0-9]+", "_", self.title.lower()).strip("_")
        return slug or "case"

    @property
    def text(self) -> str:
        """The case as written by the user (or the resolved TOML when built in Python)."""
        return self._text if self._text is not None else self.to_toml()

    def to_dict(self) -> dict:
        """All keys with resolved values (defaults filled in, unset optional keys left out)."""
        exclude: dict[str, set] = {}
        if self.tube.section == "properties":  # the hollow-circular keys do not apply
            exclude["tube"] = {"inner_radius", "youngs_modulus", "shear_modulus",
                               "poisson_ratio", "shear_coefficient", "wall_density"}
            if not self.tube.given("outer_radius"):
                exclude["tube"].add("outer_radius")
        if self.boundary.topology != "open":  # no ends
            exclude["boundary"] = {"start", "end"}
        return _plain(self.model_dump(exclude_none=True, exclude=exclude))

    def to_toml(self) -> str:
        """The resolved case (every key, defaults filled in) as TOML text."""
        return to_toml(self.to_dict())

    # -- parameter access (for sweeps and the critical-value search) ---------------------------

    def get(self, key: str):
        """Value of a dotted key, e.g. ``"fluid.speed"`` or ``"loads.gravity[2]"``."""
        obj: Any = self
        for part in key.split("."):
            m = _INDEXED.match(part)
            name, index = (m.group(1), int(m.group(2))) if m else (part, None)
            fields = type(obj).model_fields if isinstance(obj, Section) else {}
            if name not in fields:
                valid = list(fields)
                close = difflib.get_close_matches(name, valid, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise ParameterError(key, f"unknown case key{hint}")
            obj = getattr(obj, name)
            if index is not None:
                try:
                    obj = obj[index]
                except (IndexError, TypeError):
                    raise ParameterError(key, "index out of range") from None
        return obj

    def with_value(self, key: str, value) -> Case:
        """A new, re-validated case with one dotted key changed (``loads.gravity[2]`` works)."""
        self.get(key)  # raises for unknown keys
        data = self.to_dict()
        parts = key.split(".")
        d: Any = data
        for part in parts[:-1]:
            m = _INDEXED.match(part)
            d = d.setdefault(m.group(1), [])[int(m.group(2))] if m else d.setdefault(part, {})
        last = parts[-1]
        m = _INDEXED.match(last)
        if m:
            seq = list(d[m.group(1)])
            seq[int(m.group(2))] = value
            d[m.group(1)] = seq
        else:
            d[last] = value
        new = type(self).from_dict(data, path=self._path,
                                   allow_code_outside=self._allow_code_outside)
        return new

    def with_overrides(self, overrides) -> Case:
        """The case with ``KEY=VALUE`` overrides applied in order (``--set`` of the command
        line), each validated exactly as the file is (one-line ParameterError naming the key,
        with the closest key for a misspelt one).

        VALUE is read as a TOML value (``7``, ``1e-3``, ``"free"``, ``[0, 0, -9.81]``,
        ``true``); a bare word that is not TOML is taken as a string (``boundary.end=free``).
        The new case keeps the file's text (:attr:`text`) and records the overrides in
        :attr:`overrides` (the results file and ``resolved.toml`` carry them)."""
        case = self
        applied = list(self._overrides)
        for item in overrides:
            key, value = parse_override(item)
            case = case.with_value(key, value)
            applied.append(f"{key}={_toml_value(value)}")
        if case is self:
            return self
        case._text = self._text
        case._overrides = tuple(applied)
        return case

    @property
    def overrides(self) -> tuple[str, ...]:
        """The ``KEY=VALUE`` overrides applied to the file by :meth:`with_overrides`."""
        return self._overrides

    def numeric(self, key: str) -> float:
        """Value of a numeric key (ParameterError if it is not a single number)."""
        v = self.get(key)
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ParameterError(key, "must name a single numeric case parameter", v)
        return float(v)

    # -- model objects ------------------------------------------------------------------------

    def area_law(self):
        """The cross-section law object (flexitube.model.cross_section) with A0 in m²."""
        from flexitube.model import ConstantArea, CustomArea, ExponentialArea, StrainArea

        cs = self.cross_section
        A0 = self.tube.area0()
        if cs.law == "constant":
            return ConstantArea(A0)
        if cs.law == "strain":
            return StrainArea(A0, cs.a_stretch, cs.a_curvature)
        if cs.law == "exponential":
            return ExponentialArea(A0, cs.a_stretch, cs.a_curvature)
        return CustomArea(A0, self._custom_function())

    def custom_code(self) -> str | None:
        """Where the Python code this case runs comes from, or None (no custom law).

        A custom cross-section law is code: ``cross_section.function = "file.py:name"`` runs
        that file (resolved relative to the case file) when a run, ``modes`` or ``critical``
        builds the tube; ``flexitube check`` never runs it. So that a case file from
        elsewhere cannot run arbitrary code, the file must lie in the case's folder or below
        it, and the ``"module:name"`` form (an installed module) is refused, unless the case
        was read with ``allow_code_outside`` (``--allow-code-outside``). Raises
        :class:`ParameterError` (cross_section.function) when the code is not allowed or its
        file does not exist; executes nothing."""
        if self.cross_section.law != "custom":
            return None
        file, module, attr = self._custom_source()
        if file is None:
            return f"function {attr!r} of the installed module {module!r}"
        return f"function {attr!r} of {file}"

    def _custom_source(self) -> tuple[Path | None, str, str]:
        """(resolved file or None, module name, function name) of the custom law, after the
        rules of :meth:`custom_code`; executes nothing."""
        spec_text = self.cross_section.function
        target, _, attr = spec_text.rpartition(":")
        if not target.endswith(".py"):
            if not self._allow_code_outside:
                raise ParameterError(
                    "cross_section.function", "imports an installed module, code from outside "
                    "the case's folder: allowed only with --allow-code-outside "
                    "(allow_code_outside=True)", spec_text)
            return None, target, attr
        file = (self.base_dir / target).resolve()
        folder = self.base_dir.resolve()
        if not self._allow_code_outside and not file.is_relative_to(folder):
            raise ParameterError(
                "cross_section.function", f"is a file outside the case's folder ({folder}): "
                "allowed only with --allow-code-outside (allow_code_outside=True)", spec_text)
        if not file.is_file():
            raise ParameterError("cross_section.function", f"no such file {file}", spec_text)
        return file, f"flexitube_case_{file.stem}", attr

    def _custom_function(self):
        import importlib
        import importlib.util

        file, module_name, attr = self._custom_source()  # allowed, and its file exists
        spec_text = self.cross_section.function
        try:
            if file is not None:
                spec = importlib.util.spec_from_file_location(module_name, file)
                if spec is None or spec.loader is None:
                    raise FileNotFoundError(str(file))
                module = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(module)
            else:
                module = importlib.import_module(module_name)
            fn = getattr(module, attr)
        except Exception as exc:  # noqa: BLE001  (any failure to import is a bad key value)
            raise ParameterError(
                "cross_section.function", f"cannot load it ({type(exc).__name__}: {exc})",
                spec_text,
            ) from None
        if not callable(fn):
            raise ParameterError("cross_section.function", "must name a callable", spec_text)
        return fn

    def tube_model(self):
        """The :class:`flexitube.Tube` (SI stiffnesses, inertias, area law) this case describes."""
        from flexitube.model import Tube
        from flexitube.model.cross_section import check_area_law

        t = self.tube
        try:
            if t.section == "hollow_circular":
                tube = Tube.hollow_circular(
                    inner_radius=t.inner_radius,
                    outer_radius=t.outer_radius,
                    youngs_modulus=t.youngs_modulus,
                    wall_density=t.wall_density,
                    shear_modulus=t.shear_modulus,
                    poisson_ratio=t.poisson_ratio,
                    shear_coefficient=t.shear_coefficient,
                    fluid_density=self.fluid.density,
                    natural_curvature=list(t.natural_curvature),
                )
                tube = tube.replace(area_law=self.area_law())
            else:
                tube = Tube.create(
                    bending_stiffness=list(t.bending_stiffness),
                    shear_stiffness=list(t.shear_stiffness),
                    mass_per_length=t.mass_per_length,
                    rotary_inertia=list(t.rotary_inertia),
                    fluid_density=self.fluid.density,
                    area_law=self.area_law(),
                    natural_curvature=list(t.natural_curvature),
                )
            if self.fluid.density > 0:
                try:
                    check_area_law(tube.area_law)
                except ValueError:
                    raise
                except Exception as exc:  # noqa: BLE001  (user code that is no area law)
                    raise ParameterError(
                        "cross_section.function", "cannot be evaluated as an area law "
                        f"f(dOmega, Gamma, A0) ({type(exc).__name__}: {exc})",
                        self.cross_section.function) from None
        except ParameterError:
            raise
        except ValueError as exc:  # the model's own checks: "name: allowed, got value"
            msg = str(exc)
            name, _, rest = msg.partition(": ")
            section = "cross_section" if name == "area_law" else "tube"
            raise ParameterError(f"{section}.{name}", rest or msg) from None
        return tube

    def dimensionless(self) -> dict[str, float]:
        """Païdoussis' groups of the case (validation.md): β, u, γ and the time scale.

        * ``beta`` = M/(M+m) (–), ``u`` = U L √(M/EI) (–) with U the inflow speed,
        * ``gamma`` = (M+m) |g| L³/EI (–), ``time_scale`` = L² √((M+m)/EI) (s),
        * ``EI`` (N m², the smaller bending stiffness), ``M``, ``m`` (kg/m).
        """
        t = self.tube
        if t.section == "hollow_circular":
            try:
                sec = hollow_circle(inner_radius=t.inner_radius, outer_radius=t.outer_radius,
                                    youngs_modulus=t.youngs_modulus,
                                    wall_density=t.wall_density, shear_modulus=t.shear_modulus,
                                    poisson_ratio=t.poisson_ratio,
                                    shear_coefficient=t.shear_coefficient)
            except ValueError as exc:
                name, _, rest = str(exc).partition(": ")
                raise ParameterError(f"tube.{name}", rest or str(exc)) from None
            EI, m = sec.EI, sec.mass_per_length
        else:
            EI, m = float(min(t.bending_stiffness[1:])), float(t.mass_per_length)
        M = self.fluid.density * t.area0()
        L = t.length
        U = self.fluid.inflow_value()
        if self.fluid.flux is not None:
            A0 = self.tube.area0()
            U = U / A0 if A0 > 0 else 0.0
        g = math.sqrt(sum(x * x for x in self.loads.gravity))
        return {
            "beta": M / (M + m),
            "u": U * L * math.sqrt(M / EI),
            "gamma": (M + m) * g * L**3 / EI,
            "time_scale": L**2 * math.sqrt((M + m) / EI),
            "EI": EI,
            "M": M,
            "m": m,
        }

    def classical_critical(self) -> dict | None:
        """The first loss of stability of this case's tube in Païdoussis' classical model
        (Euler–Bernoulli pipe, plug flow, docs/theory/classical.md) at the case's β and γ:
        ``{"bc", "u_cr", "U_cr" (m/s), "kind", "u"}``, or ``None`` where that model does
        not describe the case (not an open tube with through-flow, ends other than
        clamped–free, pinned–pinned, clamped–clamped or clamped–pinned, gravity across the
        tube, damping, point loads). Stable up to ``u_max`` = max(2u, 12): ``u_cr`` is
        ``None``."""
        from flexitube.stability.classical import (
            BOUNDARY_CONDITIONS,
            ClassicalModel,
            ClassicalPipe,
        )
        from flexitube.stability.critical import stability_map

        b = self.boundary
        if b.topology != "open" or b.flow != "through" or self.fluid.density == 0:
            return None
        bc = f"{b.start}-{b.end}"
        if bc not in BOUNDARY_CONDITIONS:
            return None
        if self.loads.point or self.loads.kelvin_voigt or self.loads.external_damping:
            return None
        g = self.dimensionless()
        d, grav = self.initial.direction, self.loads.gravity
        nd, ng = math.hypot(*d), math.hypot(*grav)
        cos = sum(a * c for a, c in zip(d, grav, strict=True)) / (nd * ng) if ng else 0.0
        if ng and abs(abs(cos) - 1.0) > 1e-9:
            return None
        gamma = g["gamma"] * (1.0 if cos >= 0 else -1.0)  # > 0 hanging, < 0 standing
        u_max = max(2.0 * g["u"], 12.0)
        model = ClassicalModel(ClassicalPipe(bc=bc, beta=g["beta"], gamma=gamma), u_max=u_max)
        res = stability_map(model.spectrum, u_max, du=0.25, xtol=1e-8, first_only=True)
        scale = self.tube.length * math.sqrt(g["M"] / g["EI"])  # u = U · scale
        u_cr = None if res.u_cr is None else float(res.u_cr)
        return {"bc": bc, "u_cr": u_cr, "U_cr": None if u_cr is None else u_cr / scale,
                "kind": res.kind, "u": g["u"], "u_max": u_max}

    def stays_straight_above_critical(self, ref: dict | None = None) -> str | None:
        """A warning (one line) when the flow is above the classical critical speed
        (:meth:`classical_critical`, or ``ref`` if already computed) but the tube starts
        straight and unperturbed: a straight tube is an equilibrium at every flow speed, so
        it stays straight; ``None`` otherwise."""
        ini = self.initial
        if ini.shape != "straight" or ini.perturbation > 0 or ini.perturbation_velocity > 0:
            return None
        ref = self.classical_critical() if ref is None else ref
        if ref is None or ref["u_cr"] is None or ref["u"] <= ref["u_cr"]:
            return None
        return (f"the flow (u = {ref['u']:.4g}) is above the classical critical speed "
                f"u_cr = {ref['u_cr']:.4g} ({ref['kind']}, U = {ref['U_cr']:.3g} m/s) of this "
                "tube, but the tube starts straight and unperturbed, and a straight tube is an "
                "equilibrium at any flow speed: set initial.perturbation (e.g. 0.001 m) to see "
                "the instability")

    def results_dir(self, out=None) -> Path:
        """Where results go: ``out`` if given, else output.directory, else results/<name>."""
        if out is not None:
            return Path(out)
        if self.output.directory:
            return self.base_dir / self.output.directory
        return Path("results") / self.name
