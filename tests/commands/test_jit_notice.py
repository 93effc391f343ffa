"""The first run's compile is announced, kernel by kernel, on stderr (issue 14's cold start)."""

from __future__ import annotations

import io

from numba import njit

from dil_app.cli import COMMANDS
from dil_app.commands import jit_notice


def test_a_compile_is_announced_once_with_each_kernel_and_its_time(monkeypatch):
    out = io.StringIO()
    monkeypatch.setattr(jit_notice, "_installed", False)
    jit_notice.install(out)

    @njit
    def inner(x):
        return x * 2.0

    @njit
    def outer(x):
        return inner(x) + 1.0

    assert outer(1.0) == 3.0  # compiles outer (and inner inside it)
    first = out.getvalue().splitlines()
    assert first[0].startswith("compiling the simulator's kernels for this machine, once")
    assert any("outer" in line and line.rstrip().endswith(" s") for line in first[1:])
    assert outer(2.0) == 5.0  # compiled already: nothing more to say
    assert out.getvalue().splitlines() == first
    outer(3)  # a new signature compiles again: one more line, no second header
    again = out.getvalue().splitlines()
    assert len(again) > len(first) and sum(line.startswith("compiling") for line in again) == 1


def test_the_commands_that_run_the_simulation_announce_compiles():
    runs = {c.name for c in COMMANDS if c.compiles}
    assert {"sim", "autopilot", "maneuver", "drive", "study", "validate", "sweep", "replay"} <= runs
    assert {"info", "export", "check"}.isdisjoint(runs)
