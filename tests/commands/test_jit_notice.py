"""The first run's compile is announced, kernel by kernel, on stderr (issue 14's cold start)."""

from __future__ import annotations

import io

from numba import njit
from numba.core import event

from dil_app.cli import COMMANDS
from dil_app.commands import jit_notice


def test_a_compile_is_announced_once_with_each_kernel_and_its_time(monkeypatch):
    out = io.StringIO()
    monkeypatch.setattr(jit_notice, "_installed", False)
    listener = jit_notice.install(out)
    try:
        _compile_twice(out)
    finally:
        event.unregister("numba:compile", listener)


def _compile_twice(out: io.StringIO) -> None:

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


def test_a_closed_stream_silences_the_notice_and_never_breaks_a_compile(monkeypatch):
    out = io.StringIO()
    monkeypatch.setattr(jit_notice, "_installed", False)
    listener = jit_notice.install(out)
    out.close()  # as a test's captured stderr is, after the test that installed the notice
    try:
        @njit
        def f(x):
            return x + 1.0

        assert f(1.0) == 2.0
    finally:
        event.unregister("numba:compile", listener)


def test_the_commands_that_run_the_simulation_announce_compiles():
    runs = {c.name for c in COMMANDS if c.compiles}
    assert {"sim", "autopilot", "maneuver", "drive", "study", "validate", "sweep", "replay"} <= runs
    assert {"info", "export", "check"}.isdisjoint(runs)


def test_without_a_terminal_the_notice_stays_out_of_a_pipe(monkeypatch):
    monkeypatch.setattr(jit_notice, "_installed", False)
    monkeypatch.delenv("DIL_COMPILE_NOTICE", raising=False)
    monkeypatch.setattr("sys.stderr", io.StringIO())  # not a terminal
    assert jit_notice.install() is None and not jit_notice._installed
