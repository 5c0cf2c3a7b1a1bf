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
        msg = f"{one_line(name, 160)}: {one_line(allowed, 400)}" + (
            "" if got is None else f", got {one_line(repr(got))}")
        super().__init__(msg)


def one_line(text, limit: int = 120) -> str:
    """``text`` fit for a one-line message: control characters (a newline in a key) shown as
    escapes, and at most ``limit`` characters (a 10 MB key is not echoed whole)."""
    text = str(text)
    if not text.isprintable():
        text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    if len(text) <= limit:
        return text
    half = (limit - 1) // 2  # both ends: a long path keeps its file name
    return text[:half] + "…" + text[len(text) - half:]


def check_range(name: str, value: float, lo=None, hi=None, *, lo_open=False, hi_open=False):
    """Raise :class:`ParameterError` unless lo ≤ value ≤ hi (open ends if requested) and
    value is finite (NaN and ±inf are never a physical number, even without bounds)."""
    import math

    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, "must be a number", value) from None
    bad = not math.isfinite(v)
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


class Terminated(KeyboardInterrupt):
    """The process was asked to stop by a signal (SIGTERM): handled like Ctrl-C, so that a
    run's results file is closed as ``interrupted``, but with its own exit code (143)."""
