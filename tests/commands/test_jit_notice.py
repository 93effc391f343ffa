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
    listener = jit_notice.install(out).listener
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
    listener = jit_notice.install(out).listener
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


def test_each_kernel_line_counts_k_of_n_names_its_part_and_the_total_closes(tmp_path):
    lines: list[str] = []
    expected = ["vehicle.model.run", "ecu.kernel.ecu_tick"]
    notice = jit_notice.Notice(lines.append, expected, tmp_path)
    assert notice.header().startswith("compiling the car and the ECU for this machine, once (2 kernels, about a minute")
    for kernel in ("vehicle.model.run", "track.kernels.pose_many", "ecu.kernel.ecu_tick"):
        notice.start()
        notice.end(kernel)
    assert lines[0] == notice.header() or lines[0].startswith("compiling the car and the ECU")
    assert [line.split()[:3] for line in lines[1:]] == [["1", "of", "2"], ["2", "of", "3"], ["3", "of", "3"]]
    assert "the car: vehicle.model.run" in lines[1] and "the course: track.kernels.pose_many" in lines[2]
    notice.total()
    assert lines[-1].startswith("compiled 3 kernels in ")
    # the times measured here are kept beside the cache: the next notice's estimate is this machine's
    times = jit_notice.read_times(tmp_path)
    assert set(times) == {"vehicle.model.run", "track.kernels.pose_many", "ecu.kernel.ecu_tick"}
    again = jit_notice.Notice(lines.append, expected, tmp_path)
    assert "on this machine last time" in again.header()


def test_a_kernel_counts_as_cached_when_numba_has_its_index(tmp_path):
    assert not jit_notice.is_cached("vehicle.model.run", tmp_path)
    (tmp_path / "vehicle_ab12").mkdir()
    (tmp_path / "vehicle_ab12" / "model.run-1190.py311.nbi").write_bytes(b"")
    assert jit_notice.is_cached("vehicle.model.run", tmp_path)
    assert not jit_notice.is_cached("vehicle.model.engine_torque", tmp_path)
    assert not jit_notice.is_cached("ecu.model.run", tmp_path)  # another package's folder


def test_every_listed_kernel_is_a_cached_numba_function_of_the_package():
    import importlib

    for name in jit_notice.all_kernels():
        module, func = name.rsplit(".", 1)
        dispatcher = getattr(importlib.import_module(f"dil_app.{module}"), func)
        assert dispatcher._cache.__class__.__name__ == "FunctionCache", name  # njit(cache=True)
        assert jit_notice.part(name) != "helpers", name
