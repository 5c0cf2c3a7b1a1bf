"""What a run tells the person waiting for it: set-up, the compile, then simulated time.

:class:`RunProgress` is the one reporter of ``flexitube run``, ``flexitube demo`` and
:func:`flexitube.simulate`. On a terminal (or in a Jupyter notebook) it draws a live rich
progress bar; anywhere else (a log file, ``nohup``, CI, a pipe) a live bar would print
nothing until the end, so it writes plain lines instead: one each time the simulated time
passes another :attr:`RunProgress.fraction` of the run, and at least one every
:attr:`RunProgress.interval` seconds of wall time, each with the elapsed time and an
estimate of the time left. No JAX here (the light commands import this module).
"""

from __future__ import annotations

import time


def _duration(seconds: float) -> str:
    """A wall-clock duration for people: 4.2 s, 3 min 05 s, 1 h 02 min."""
    if seconds < 60.0:
        return f"{seconds:.1f} s"
    if seconds < 3600.0:
        m, s = divmod(int(round(seconds)), 60)
        return f"{m} min {s:02d} s"
    h, m = divmod(int(round(seconds / 60.0)), 60)
    return f"{h} h {m:02d} min"


class LineSchedule:
    """When a plain progress line is due: each time the finished fraction passes another
    ``fraction``, at the end, and at least ``interval`` s of wall time after the last line
    (``now``: the wall time, s, from which the interval counts)."""

    def __init__(self, fraction: float, interval: float, now: float):
        self.fraction, self.interval = fraction, interval
        self._next, self._last = fraction, now

    def due(self, done: float, now: float) -> bool:
        """Whether a line is due at finished fraction ``done`` and wall time ``now`` (s);
        if so, the next one is scheduled."""
        if not (done >= self._next - 1e-12 or done >= 1.0 or now - self._last >= self.interval):
            return False
        while self._next <= done + 1e-12:
            self._next += self.fraction
        self._last = now
        return True


class RunProgress:
    """Progress of one run (simulated time ``t`` out of ``t_end``, both in s).

    ``console`` is a rich Console (default: standard error); ``live`` forces the live bar
    (True) or the plain lines (False); by default the bar is drawn where the console is a
    terminal or a notebook. Plain lines are written every ``fraction`` of the run's simulated
    time and at least every ``interval`` s of wall time. Use as a context manager, or call
    :meth:`close` at the end.
    """

    def __init__(self, name: str, *, console=None, live: bool | None = None,
                 fraction: float = 0.1, interval: float = 30.0, clock=time.perf_counter):
        if console is None:
            from rich.console import Console

            console = Console(stderr=True, highlight=False)
        self.console = console
        self.name = name
        self.live = (console.is_terminal or console.is_jupyter) if live is None else live
        self.fraction = fraction
        self.interval = interval
        self._clock = clock
        self._bar = None
        self._task = None
        self._start = None  # (wall time, simulated time) of the first update
        self._lines = None  # LineSchedule, from the first update

    def message(self, text: str) -> None:
        """One line of text (set-up phases)."""
        self.console.print(text)

    def compile(self, phase: str, seconds: float | None, cached: bool) -> None:
        """The time loop's compile as its own timed phase (``on_compile`` of
        :func:`flexitube.case.runner.run_case`)."""
        if phase == "start":
            self.message("  compiling the time loop (once per tube structure) …")
        else:
            how = "loaded from the compilation cache" if cached else "compiled"
            self.message(f"  {how} in {seconds:.1f} s; running")

    def update(self, t: float, t_end: float) -> None:
        """Simulated time ``t`` of ``t_end`` (s) reached (``progress`` of
        :func:`~flexitube.case.runner.run_case`)."""
        t = min(t, t_end)
        now = self._clock()
        if self._start is None:
            self._start = (now, t)
            self._lines = LineSchedule(self.fraction, self.interval, now)
        if self.live:
            if self._bar is None:
                self._bar, self._task = self._live_bar(t_end)
                self._bar.start()
            self._bar.update(self._task, completed=t)
            return
        done = t / t_end if t_end > 0 else 1.0
        if not self._lines.due(done, now):
            return
        elapsed = now - self._start[0]
        line = (f"  t = {t:.4g} / {t_end:.4g} s ({100.0 * done:.0f} %), "
                f"{_duration(elapsed)} elapsed")
        rate = (t - self._start[1]) / elapsed if elapsed > 0 else 0.0
        if done < 1.0 and rate > 0:
            line += f", about {_duration((t_end - t) / rate)} left"
        self.message(line)

    def _live_bar(self, t_end: float):
        from rich.progress import (
            BarColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        bar = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            TextColumn("t = {task.completed:.4g} / {task.total:.4g} s"),
            TextColumn("elapsed"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=self.console,
            transient=False,
        )
        return bar, bar.add_task(self.name, total=t_end)

    def close(self) -> None:
        """Stop the live bar (if any); idempotent."""
        if self._bar is not None:
            self._bar.stop()
            self._bar = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
