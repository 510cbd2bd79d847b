"""The progress display: drawn on a terminal only, with counts, rate and time left."""

from __future__ import annotations

import io

import pytest

from pushpull.cli.main import main
from pushpull.outputs import progress as progress_mod
from pushpull.outputs.progress import Progress, format_seconds


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_it_shows_counts_percent_and_time_left_on_a_terminal():
    out, clock = Terminal(), Clock()
    p = Progress(200, label="running", detail="1 trial", stream=out, delay=0, clock=clock)
    clock.now += 5
    p.update(50)
    line = out.getvalue().split("\r")[-1]
    assert "running" in line and "50/200 steps" in line and "1 trial" in line
    assert "25%" in line and "5s elapsed" in line
    assert "15s left" in line  # 150 more at 10 steps a second
    p.close()
    assert out.getvalue().endswith("\r")  # the line is wiped, the terminal left clean


def test_it_stays_silent_when_not_a_terminal_or_quiet():
    pipe = io.StringIO()
    p = Progress(10, stream=pipe, delay=0)
    p.update(10)
    p.close()
    assert pipe.getvalue() == ""
    term = Terminal()
    p = Progress(10, stream=term, delay=0, quiet=True)
    p.update(10)
    p.close()
    assert term.getvalue() == ""


def test_it_waits_before_drawing_and_redraws_at_most_every_interval():
    out, clock = Terminal(), Clock()
    p = Progress(1000, stream=out, delay=1.0, interval=0.5, clock=clock)
    clock.now += 0.5
    p.update()
    assert out.getvalue() == ""  # short commands print nothing extra
    clock.now += 1.0
    p.update()
    p.update()  # same instant: no redraw
    assert out.getvalue().count("\r") == 1
    clock.now += 0.6
    p.update()
    assert out.getvalue().count("\r") == 2
    assert p.done == 4


def test_eta_needs_progress_first():
    clock = Clock()
    p = Progress(10, stream=io.StringIO(), clock=clock)
    assert p.eta() is None
    clock.now += 2
    p.update(4)
    assert p.eta() == pytest.approx(3.0)


def test_format_seconds():
    assert format_seconds(0.4) == "0s"
    assert format_seconds(42) == "42s"
    assert format_seconds(185) == "3m05s"
    assert format_seconds(3725) == "1h02m"


def test_mission_run_shows_progress_on_a_terminal_only(root, monkeypatch, capsys):
    monkeypatch.setattr(progress_mod, "DELAY", 0.0)
    monkeypatch.setattr(progress_mod, "INTERVAL", 0.0)
    mission = str(root / "missions/mark.yaml")
    term = Terminal()
    monkeypatch.setattr("sys.stderr", term)
    assert main(["mission", "run", mission, "--steps", "25"]) == 0
    shown = term.getvalue()
    assert "running" in shown and "/25 steps" in shown and "1 trial" in shown
    assert "25/25 steps" in shown
    quiet = Terminal()
    monkeypatch.setattr("sys.stderr", quiet)
    assert main(["mission", "run", mission, "--steps", "25", "--quiet"]) == 0
    assert quiet.getvalue() == ""
    pipe = io.StringIO()
    monkeypatch.setattr("sys.stderr", pipe)
    assert main(["mission", "run", mission, "--steps", "25"]) == 0
    assert pipe.getvalue() == ""
    assert "marks in goal" in capsys.readouterr().out
