"""Exceptions raised for bad user input.

:class:`ParameterError` is a ``ValueError`` whose message is one line that names the parameter
and what is allowed; the CLI turns it into exit code 2 without a traceback.
"""


class ParameterError(ValueError):
    """Invalid value of a named parameter ("name: allowed range, got value")."""

    def __init__(self, name: str, allowed: str, got=None):
        self.name = name
        self.allowed = allowed
        self.got = got
        msg = f"{name}: {allowed}" + ("" if got is None else f", got {got!r}")
        super().__init__(msg)


def check_range(name: str, value: float, lo=None, hi=None, *, lo_open=False, hi_open=False):
    """Raise :class:`ParameterError` unless lo ≤ value ≤ hi (open ends if requested)."""
    import math

    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, "must be a number", value) from None
    bad = math.isnan(v)
    if lo is not None:
        bad |= v <= lo if lo_open else v < lo
    if hi is not None:
        bad |= v >= hi if hi_open else v > hi
    if bad:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        rng = f"{left}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{right}"
        raise ParameterError(name, f"must be in {rng}", value)
    return v
