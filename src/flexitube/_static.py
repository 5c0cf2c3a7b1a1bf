"""User functions as static metadata of JAX pytrees, keyed by what they compute.

A callable in a pytree's metadata (an inflow law f(t), a time-dependent load, a custom
cross-section law) is part of the compiled code's cache key. Keyed by object identity, every
rebuilt closure — every case file read again — would compile anew; :class:`StaticFunction`
compares by code, defaults, closure values and the globals the code names instead.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial

import numpy as np


class StaticFunction:
    """A user function f(t) or f(dΩ, Γ, A0) (jax.numpy) used as static metadata of a JAX
    pytree, compared and hashed by what it computes — its code, defaults, closure values and
    the globals it names — not by object identity: loading the same case file twice, or
    rebuilding the same lambda, gives equal keys and so reuses the compiled code. Calling it
    calls the function."""

    __slots__ = ("function", "_key")

    def __init__(self, function: Callable):
        if isinstance(function, StaticFunction):
            function = function.function
        self.function = function
        self._key = _code_key(function)

    def __call__(self, *args):
        return self.function(*args)

    def __eq__(self, other):
        return isinstance(other, StaticFunction) and self._key == other._key

    def __hash__(self):
        return hash(self._key)

    def __repr__(self):
        return f"StaticFunction({getattr(self.function, '__qualname__', self.function)!r})"


def _freeze(v, depth=0):
    """A hashable, comparable stand-in for a constant a function refers to."""
    if depth > 4:
        return ("id", id(v))
    if isinstance(v, int | float | complex | str | bytes | bool | type(None)):
        return v
    if isinstance(v, tuple | list):
        return (type(v).__name__,) + tuple(_freeze(x, depth + 1) for x in v)
    if isinstance(v, np.ndarray) or hasattr(v, "__array__") and hasattr(v, "shape"):
        try:
            a = np.asarray(v)
            return ("array", a.dtype.str, a.shape, a.tobytes())
        except Exception:  # noqa: BLE001  (a tracer: compare by identity)
            return ("id", id(v))
    if callable(v) and hasattr(v, "__code__"):
        return _code_key(v, depth + 1)
    if isinstance(v, type(math)):  # a module (jnp, np, math)
        return ("module", v.__name__)
    try:
        hash(v)
        return v
    except TypeError:
        return ("id", id(v))


def _code_key(f, depth=0):
    """Key of a function by its code, defaults, closure and named globals (recursive)."""
    code = getattr(f, "__code__", None)
    if code is None:  # a callable object, a builtin or a functools.partial
        if isinstance(f, partial):
            return ("partial", _code_key(f.func, depth + 1), _freeze(f.args, depth + 1),
                    _freeze(tuple(sorted(f.keywords.items())), depth + 1))
        return ("obj", _freeze(f, depth + 1))
    closure = tuple(_freeze(c.cell_contents, depth + 1) for c in (f.__closure__ or ()))
    glob = getattr(f, "__globals__", {})
    named = tuple((n, _freeze(glob[n], depth + 1)) for n in code.co_names if n in glob)
    consts = tuple(_freeze(c, depth + 1) if not hasattr(c, "co_code") else c
                   for c in code.co_consts)
    return ("code", code.co_code, consts, code.co_names, closure,
            _freeze(f.__defaults__, depth + 1), named)
