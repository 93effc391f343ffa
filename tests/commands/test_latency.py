"""``dil latency``: the pacer with no work, counted as dil drive counts (the machine's own floor)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from dil_app.commands.latency import measure
from dil_app.runtime.pacer import FakeClock, Pacer

ROOT = Path(__file__).resolve().parents[2]


class StallingClock(FakeClock):
    """A machine that wakes the loop ``stall`` late once, at ``at`` [s]."""

    def __init__(self, at: float, stall: float):
        super().__init__()
        self.at, self.stall, self.done = at, stall, False

    def sleep_until(self, t: float) -> None:
        super().sleep_until(t)
        if not self.done and self.t >= self.at:
            self.t += self.stall
            self.done = True


def test_a_machine_that_wakes_on_time_counts_nothing_late():
    r = measure(Pacer(0.001, clock=FakeClock()), 2.0, 2)
    assert r["steps"] == 2000 and r["late_steps"] == 0 and r["stalls"] == 0 and r["worst_late_ms"] == 0.0
    assert r["block_ms"] == pytest.approx(2.0)
    assert r["scheduling"] == "normal"  # a fake clock never asks for real-time scheduling


def test_one_late_wake_up_is_counted_exactly():
    # woken 4.5 ms late at 0.5 s: the block of steps 500-501 finishes at 0.5045 s, 3.5 and 2.5 ms after
    # they were due; the next block (502-503) runs at once, 1.5 and 0.5 ms after; then caught up
    r = measure(Pacer(0.001, clock=StallingClock(0.5, 0.0045)), 1.0, 2)
    assert r["late_steps"] == 3
    assert r["stalls"] == 1
    assert r["worst_late_ms"] == pytest.approx(3.5)
    assert r["late_histogram"] == {"tolerance-2 ms": 1, "2-5 ms": 2}  # 1.5 ms; 3.5 and 2.5 ms


def _dil(*args):
    return subprocess.run([sys.executable, "-m", "dil_app.cli", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)


@pytest.mark.realtime
def test_dil_latency_measures_this_machine_and_writes_json(tmp_path):
    out = tmp_path / "lat.json"
    r = _dil("latency", "--duration", "1", "--json", str(out))
    assert r.returncode == 0, r.stderr
    assert "steps late" in r.stdout and "worst lateness" in r.stdout
    figs = json.loads(out.read_text())
    assert figs["steps"] == 1000 and 0 <= figs["late_steps"] <= 1000
    assert figs["worst_late_ms"] >= 0.0 and figs["cpu_percent"] > 0.0


@pytest.mark.parametrize("args,field", [(("--duration", "0"), "--duration"), (("--block-ms", "2.5"), "--block-ms")])
def test_dil_latency_bad_input_is_one_line(args, field):
    r = _dil("latency", *args)
    assert r.returncode == 2
    assert field in r.stderr and len(r.stderr.strip().splitlines()) == 1
