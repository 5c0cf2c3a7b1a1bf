"""What a sweep varies: ``--vary KEY=SPEC`` parsed, and the list of cases it makes.

A SPEC is one of

* a range ``LOW:HIGH:N``: N equally spaced values from LOW to HIGH, both included
  (``2:8:25``); integers stay integers when every value is one (``4:8:5``);
* a TOML list ``[2, 4, 8]`` (numbers, strings or booleans: ``["free", "pinned"]``);
* a distribution, sampled ``--samples N`` times: ``uniform(LOW, HIGH)``,
  ``normal(MEAN, STD)`` and ``lognormal(MEDIAN, SIGMA)`` (ln X normal with mean ln MEDIAN
  and standard deviation SIGMA, dimensionless), in the key's unit.

How they combine: ranges and lists form a Cartesian grid (one dimension per key); the
distributions are sampled jointly by a Latin hypercube (``scipy.stats.qmc.LatinHypercube``
with ``--seed``, each column mapped through its distribution's inverse CDF), so each of the
N equal-probability strata of every distribution holds exactly one sample. The same N
samples are used at every grid point (differences across the grid are then not sampling
noise); the sweep has grid size × N cases.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from typing import Any

import numpy as np

from flexitube.errors import ParameterError, one_line

#: distributions a SPEC may name: name → its two parameters
DISTRIBUTIONS = {"uniform": ("LOW", "HIGH"), "normal": ("MEAN", "STD"),
                 "lognormal": ("MEDIAN", "SIGMA")}

ALLOWED = ("must be KEY=SPEC with a dotted case key and SPEC a range LOW:HIGH:N "
           "(e.g. fluid.speed=2:8:25), a TOML list (e.g. [2, 4, 8]) or a distribution "
           "uniform(LOW, HIGH), normal(MEAN, STD) or lognormal(MEDIAN, SIGMA) sampled "
           "--samples times")

_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\[\d+\])?(\.[A-Za-z_][A-Za-z0-9_]*(\[\d+\])?)*$")
_NUMBER = r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*"
_RANGE = re.compile(rf"^{_NUMBER}:{_NUMBER}:\s*(\d+)\s*$")
_DIST = re.compile(rf"^\s*([a-z]+)\s*\({_NUMBER},{_NUMBER}\)\s*$")

#: most cases a grid may have (a typo like 2:8:25000 is refused, not run)
MAX_CASES = 100_000


@dataclasses.dataclass(frozen=True)
class Vary:
    """One ``--vary KEY=SPEC``: the dotted case ``key``, the ``spec`` as written, and either
    the grid ``values`` (ranges and lists; in the key's unit) or a ``distribution``
    (name, (p1, p2)) sampled by the sweep."""

    key: str
    spec: str
    values: tuple | None = None
    distribution: tuple[str, tuple[float, float]] | None = None

    @property
    def sampled(self) -> bool:
        """Whether this key is drawn from a distribution (else it is a grid axis)."""
        return self.distribution is not None

    def ppf(self, q: np.ndarray) -> np.ndarray:
        """The distribution's inverse CDF at probabilities ``q`` in (0, 1) (key's unit)."""
        from scipy import stats

        name, (a, b) = self.distribution
        if name == "uniform":
            return stats.uniform(loc=a, scale=b - a).ppf(q)
        if name == "normal":
            return stats.norm(loc=a, scale=b).ppf(q)
        return stats.lognorm(s=b, scale=a).ppf(q)


def _error(text: str, why: str | None = None) -> ParameterError:
    allowed = ALLOWED if why is None else f"{why} ({ALLOWED})"
    return ParameterError("--vary", allowed, text)


def _integral(x: float) -> bool:
    return math.isfinite(x) and float(x).is_integer()


def parse_vary(text: str) -> Vary:
    """``"fluid.speed=2:8:25"`` → a :class:`Vary`; one-line ParameterError (``--vary``,
    what is allowed) for anything else."""
    key, sep, spec = str(text).partition("=")
    key, spec = key.strip(), spec.strip()
    if not sep or not _KEY.match(key) or not spec:
        raise _error(text)
    m = _RANGE.match(spec)
    if m:
        lo_text, hi_text, n_text = m.groups()
        lo, hi, n = float(lo_text), float(hi_text), int(n_text)
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise _error(text, "the range's ends must be finite numbers")
        if n < 1 or n > MAX_CASES:
            raise _error(text, f"the range's N must be in [1, {MAX_CASES}]")
        if n == 1 and lo != hi:
            raise _error(text, "a range of one point must have LOW = HIGH")
        values = np.linspace(lo, hi, n)
        as_int = (all(re.fullmatch(r"\s*[-+]?\d+\s*", t) for t in (lo_text, hi_text))
                  and all(_integral(v) for v in values))
        return Vary(key, spec, tuple(int(v) if as_int else float(v) for v in values))
    m = _DIST.match(spec)
    if m:
        name, a, b = m.group(1), float(m.group(2)), float(m.group(3))
        if name not in DISTRIBUTIONS:
            raise _error(text, f"unknown distribution {name!r}")
        if not (math.isfinite(a) and math.isfinite(b)):
            raise _error(text, "the distribution's parameters must be finite numbers")
        if name == "uniform" and not a < b:
            raise _error(text, "uniform(LOW, HIGH) needs LOW < HIGH")
        if name == "normal" and not b > 0:
            raise _error(text, "normal(MEAN, STD) needs STD > 0")
        if name == "lognormal" and not (a > 0 and b > 0):
            raise _error(text, "lognormal(MEDIAN, SIGMA) needs MEDIAN > 0 and SIGMA > 0")
        return Vary(key, spec, distribution=(name, (a, b)))
    if spec.startswith("["):
        try:
            values = tomllib.loads(f"v = {spec}")["v"]
        except tomllib.TOMLDecodeError:
            raise _error(text, "not a TOML list") from None
        if not isinstance(values, list) or not values:
            raise _error(text, "the list must not be empty")
        if any(isinstance(v, list | dict) for v in values):
            raise _error(text, "list entries must be numbers, strings or booleans (vary one "
                         "component of a vector key, e.g. loads.gravity[2])")
        if any(isinstance(v, float) and not math.isfinite(v) for v in values):
            raise _error(text, "list entries must be finite")
        kinds = {("str" if isinstance(v, str) else "bool" if isinstance(v, bool) else "num")
                 for v in values}
        if len(kinds) > 1:
            raise _error(text, "list entries must all be numbers, all strings or all booleans")
        if len(set(values)) != len(values):
            raise _error(text, "list entries must be distinct")
        return Vary(key, spec, tuple(values))
    raise _error(text)


def parse_varies(texts) -> list[Vary]:
    """Every ``--vary`` option parsed (:func:`parse_vary`); at least one, no key twice."""
    texts = list(texts or [])
    if not texts:
        raise ParameterError("--vary", "at least one KEY=SPEC is required, e.g. "
                             "--vary fluid.speed=2:8:25")
    varies = [parse_vary(t) for t in texts]
    seen = set()
    for v in varies:
        if v.key in seen:
            raise ParameterError("--vary", "each key may be varied once", v.key)
        seen.add(v.key)
    return varies


@dataclasses.dataclass(frozen=True)
class Design:
    """The cases of a sweep: the grid axes (``grid``, :class:`Vary` with values), the
    sampled keys (``sampled``) with their ``samples`` (n_samples, n_sampled keys; keys'
    units), and the shape of the results (grid lengths, then n_samples if any).

    Cases are numbered 0, 1, … in C order over :attr:`shape` (the last axis fastest)."""

    grid: tuple[Vary, ...]
    sampled: tuple[Vary, ...]
    samples: np.ndarray | None

    @property
    def shape(self) -> tuple[int, ...]:
        """Lengths of the result dimensions: each grid key, then ``sample`` when sampled."""
        s = tuple(len(v.values) for v in self.grid)
        return s + ((len(self.samples),) if self.sampled else ())

    @property
    def dims(self) -> tuple[str, ...]:
        """Names of the result dimensions: each grid key, then ``sample`` when sampled."""
        return tuple(v.key for v in self.grid) + (("sample",) if self.sampled else ())

    @property
    def size(self) -> int:
        """Number of cases."""
        return math.prod(self.shape)

    def values(self, index: int) -> dict[str, Any]:
        """{key: value} of case number ``index`` (keys' units)."""
        where = np.unravel_index(index, self.shape)
        out = {v.key: v.values[i] for v, i in zip(self.grid, where, strict=False)}
        if self.sampled:
            row = self.samples[where[-1]]
            out |= {v.key: float(x) for v, x in zip(self.sampled, row, strict=True)}
        return out

    def overrides(self, index: int) -> list[str]:
        """``KEY=VALUE`` overrides of case number ``index`` (for
        :meth:`flexitube.case.Case.with_overrides`)."""
        from flexitube.case.case import _toml_value

        return [f"{k}={_toml_value(v)}" for k, v in self.values(index).items()]


def design(varies: list[Vary], samples: int | None = None, seed: int = 0) -> Design:
    """The :class:`Design` of ``varies``: grid keys in the order given, distributions
    sampled jointly ``samples`` times by a Latin hypercube seeded with ``seed``.

    ``--samples`` is required with a distribution and refused without one (one-line
    ParameterError)."""
    grid = tuple(v for v in varies if not v.sampled)
    sampled = tuple(v for v in varies if v.sampled)
    if sampled and samples is None:
        raise ParameterError("--samples", "is required with a distribution in --vary "
                             f"({sampled[0].key}={one_line(sampled[0].spec)})")
    if not sampled and samples is not None:
        raise ParameterError("--samples", "applies only with a distribution in --vary "
                             "(uniform, normal, lognormal)", samples)
    table = None
    if sampled:
        if samples < 1:
            raise ParameterError("--samples", "must be >= 1", samples)
        table = latin_hypercube(sampled, samples, seed)
    d = Design(grid, sampled, table)
    if d.size > MAX_CASES:
        raise ParameterError("--vary", f"at most {MAX_CASES} cases in all", d.size)
    return d


def latin_hypercube(varies, n: int, seed: int) -> np.ndarray:
    """(n, len(varies)) samples: a Latin hypercube in [0, 1)^d (scipy.stats.qmc,
    ``seed``), each column mapped through the inverse CDF of its key's distribution."""
    from scipy.stats import qmc

    u = qmc.LatinHypercube(d=len(varies), rng=np.random.default_rng(seed)).random(n)
    u = np.clip(u, 1e-12, 1.0 - 1e-12)  # the ppf of a normal is infinite at 0 and 1
    return np.column_stack([v.ppf(u[:, j]) for j, v in enumerate(varies)])
