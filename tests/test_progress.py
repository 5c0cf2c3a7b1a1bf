"""The run reporter: plain progress lines where no live bar can be drawn."""

import io

from rich.console import Console

from flexitube.progress import RunProgress, _duration


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def _reporter(**kw):
    out = io.StringIO()
    clock = Clock()
    console = Console(file=out, force_terminal=False, width=200)
    return RunProgress("hose", console=console, clock=clock, **kw), out, clock


def test_lines_every_tenth_of_the_run_with_the_time_left():
    rep, out, clock = _reporter()
    assert not rep.live  # a StringIO is not a terminal
    for k in range(0, 101):  # 100 updates, 1 s of wall time each, 0.15 s simulated each
        clock.t = float(k)
        rep.update(0.15 * k, 15.0)
    lines = out.getvalue().splitlines()
    # one per tenth: 10 %, …, 100 %
    assert len(lines) == 10, lines
    assert lines[4].strip() == "t = 7.5 / 15 s (50 %), 50.0 s elapsed, about 50.0 s left"
    assert lines[-1].strip() == "t = 15 / 15 s (100 %), 1 min 40 s elapsed"


def test_a_slow_run_still_says_something_every_interval():
    rep, out, clock = _reporter(interval=30.0)
    for k in range(0, 11):  # 10 minutes for 5 % of the run
        clock.t = 60.0 * k
        rep.update(0.0005 * k, 0.1)
    lines = out.getvalue().splitlines()
    assert len(lines) == 10, lines  # one per minute, each ≥ 30 s after the last
    assert "about 3 h 10 min left" in lines[-1], lines[-1]


def test_durations_read_as_people_write_them():
    assert _duration(4.24) == "4.2 s"
    assert _duration(185.0) == "3 min 05 s"
    assert _duration(3720.0) == "1 h 02 min"
