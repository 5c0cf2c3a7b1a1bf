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
        msg = f"{one_line(name)}: {one_line(allowed, 400)}" + (
            "" if got is None else f", got {one_line(repr(got))}")
        super().__init__(msg)


def one_line(text, limit: int = 80) -> str:
    """``text`` fit for a one-line message: control characters (a newline in a key) shown as
    escapes, and at most ``limit`` characters (a 10 MB key is not echoed whole)."""
    text = str(text)
    if not text.isprintable():
        text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    return text if len(text) <= limit else text[:limit - 1] + "…"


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
