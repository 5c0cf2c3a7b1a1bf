"""Progress of a sweep over its cases: a live rich bar with the ETA on a terminal, plain
lines elsewhere (a log file, CI, a pipe), as :class:`flexitube.progress.RunProgress` does
for one run."""

from __future__ import annotations

import time

from flexitube.progress import LineSchedule, _duration


class SweepProgress:
    """Cases finished out of those to run, with the elapsed time and an estimate of the
    time left (s).

    ``console``: a rich Console (default: standard error); ``live`` forces the live bar
    (True) or the plain lines (False), by default the bar where the console is a terminal.
    Plain lines are written every ``fraction`` of the cases and at least every
    ``interval`` s of wall time (when a case finishes). ``header`` (rich markup) is printed
    by :meth:`start`, once the sweep directory is accepted."""

    def __init__(self, name: str, *, console=None, live: bool | None = None,
                 fraction: float = 0.1, interval: float = 30.0, clock=time.perf_counter,
                 header: str | None = None):
        if console is None:
            from rich.console import Console

            console = Console(stderr=True, highlight=False)
        self.console = console
        self.name = name
        self.header = header
        self.live = (console.is_terminal or console.is_jupyter) if live is None else live
        self.fraction, self.interval, self._clock = fraction, interval, clock
        self.total = self.done = self.failed = 0
        self._bar = self._task = None
        self._start = None
        self._lines = None

    def message(self, text: str) -> None:
        """One line of text."""
        self.console.print(text)

    def start(self, total: int, skipped: int) -> None:
        """``total`` cases to run now; ``skipped`` finished in an earlier run."""
        self.total = total
        self._start = self._clock()
        self._lines = LineSchedule(self.fraction, self.interval, self._start)
        if self.header:
            self.message(self.header)
        if skipped:
            self.message(f"  {skipped} cases finished earlier are kept; {total} to run")
        if self.live and total:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._bar = Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                                 MofNCompleteColumn(), TextColumn("cases"),
                                 TextColumn("{task.fields[failed]} failed"),
                                 TextColumn("elapsed"), TimeElapsedColumn(),
                                 TextColumn("ETA"), TimeRemainingColumn(),
                                 console=self.console, transient=False)
            self._task = self._bar.add_task(self.name, total=total, failed=0)
            self._bar.start()

    def advance(self, summary: dict) -> None:
        """One more case finished (its summary: ``status``)."""
        self.done += 1
        self.failed += summary.get("status") == "failed"
        now = self._clock()
        if self._bar is not None:
            self._bar.update(self._task, completed=self.done, failed=self.failed)
            return
        if self.live:
            return
        done = self.done / self.total if self.total else 1.0
        if not self._lines.due(done, now):
            return
        elapsed = now - self._start
        line = (f"  {self.done} / {self.total} cases ({100.0 * done:.0f} %), "
                f"{self.failed} failed, {_duration(elapsed)} elapsed")
        if self.done < self.total:
            line += f", about {_duration(elapsed / self.done * (self.total - self.done))} left"
        self.message(line)

    def close(self) -> None:
        """Stop the live bar (if any); idempotent."""
        if self._bar is not None:
            self._bar.stop()
            self._bar = None
