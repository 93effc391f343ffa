"""The coupling sources' and drivers' base classes: a source or driver writes one method, the base the rest."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from dil_app.driver.autopilot import Autopilot, AutopilotParams
from dil_app.driver.base import Driver
from dil_app.record.recorder import run_metadata
from dil_app.runtime.loop import Loop
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import CouplingSource, FixedCoupling, coupling_inputs

ROOT = Path(__file__).resolve().parents[2]


class Constant(CouplingSource):
    """The least a coupling source can be: only ``command``."""

    def __init__(self, value: float):
        self.value = value

    def command(self, t, outputs):
        return self.value


class Straight(Driver):
    """The least a driver can be: only ``control`` (it keeps ``s`` and ``d``, as the loop needs)."""

    def __init__(self, course):
        self.course = course

    def control(self, out, dt):
        self.s, self.d = (float(v) for v in self.course.project(out[L.O_X], out[L.O_Y], self.s))
        return 0.0, 0.3, 0.0, 0.0, 1


def _lap(car, course, coupling, driver=None):
    pilot = driver or Autopilot(car, course, AutopilotParams())
    loop = Loop(car, course, pilot, coupling, block=10, coupling_name="test")
    return loop.run_lap(30.0, 1)


def test_a_source_with_only_command_runs_a_lap_in_the_loop(car, accel):
    lap = _lap(car, accel, Constant(1500.0))
    assert lap.finished and lap.valid
    assert lap.ecu is None  # the base's signal_row: nothing to record
    assert np.all(lap.outputs[10:, L.O_CPL_COMMAND] == 1500.0)  # the base's profile: the command at every step
    # the same lap as the shipped fixed source, bit for bit
    ref = _lap(car, accel, FixedCoupling(1500.0))
    assert np.array_equal(lap.outputs, ref.outputs)


def test_a_driver_with_only_control_drives_in_the_loop(car, accel):
    loop = Loop(car, accel, Straight(accel), Constant(0.0), block=2)
    loop.begin_lap(1)
    for _ in range(1000):
        assert loop.tick()
    loop.reset_to_track(nearest=True)  # no racing line of its own: back on the centre line
    assert loop.S[L.S_Y] == pytest.approx(float(accel.pose(loop.s)[1]), abs=1e-9)
    lap = loop.end_lap()
    assert lap.driver == "" and not lap.valid


def test_the_base_gives_the_defaults():
    src = Constant(700.0)
    t = np.arange(5) * 0.001
    assert np.array_equal(src.command_profile(t), np.zeros(5))  # before the first tick: 0
    col = coupling_inputs(src, 0.0, np.zeros(L.O_SIZE), t)  # one row is taken as a block of one
    assert col.dtype == float and np.array_equal(col, np.full(5, 700.0)) and src.last_command == 700.0
    assert src.transport_delay == 0.0 and src.signal_row() is None and src.live_signals() == {}
    src.reset()
    src.close()
    assert src.describe() == {"type": f"{__name__}:Constant"}
    with pytest.raises(TypeError):
        CouplingSource()  # command() is abstract
    with pytest.raises(TypeError):
        Driver()  # control() is abstract


def test_a_frozen_dataclass_source_keeps_the_base_s_state():
    @dataclass(frozen=True)
    class Frozen(CouplingSource):
        value: float = 3.0

        def command(self, t, outputs):
            return self.value

    src = Frozen()
    assert np.array_equal(coupling_inputs(src, 0.0, np.zeros((2, L.O_SIZE)), np.zeros(3)), np.full(3, 3.0))
    assert src == Frozen() and FixedCoupling(5.0).describe() == {"type": "fixed", "command": 5.0}


def test_the_recorder_takes_the_source_s_description(car, accel):
    class Described(Constant):
        def describe(self):
            return {"type": "mine", "seed": 11, "gain": 2.5,
                    "estimator_weights": {"path": "w.npz", "sha256": "ab"}}

    meta = run_metadata(car=car, course=accel, coupling=Described(0.0), driver="x", kind="session")
    assert meta["coupling"] == {"type": "mine", "seed": 11, "gain": 2.5}
    assert meta["estimator_weights"] == {"path": "w.npz", "sha256": "ab"}
    assert meta["seed"] == 11 and meta["can_log"] is None
    meta = run_metadata(car=car, course=accel, coupling=Described(0.0), driver="x", kind="session", seed=3)
    assert meta["seed"] == 3


def test_a_live_switch_closes_the_old_source_and_powers_up_the_new(car, accel):
    calls = []

    class Counted(Constant):
        def reset(self):
            calls.append(("reset", self.value))

        def close(self):
            calls.append(("close", self.value))

    a, b = Counted(0.0), Counted(5000.0)
    loop = Loop(car, accel, Autopilot(car, accel, AutopilotParams()), a, block=2)
    loop.begin_lap(1)
    for _ in range(100):
        loop.tick()
    loop.switch_coupling(b, "b")
    for _ in range(10):
        loop.tick()
    # no transport delay: the old source is closed at the switch, the new one powered up then
    assert calls == [("reset", 0.0), ("reset", 5000.0), ("close", 0.0)]
    assert loop.coupling is b and loop.out[L.O_CPL_COMMAND] == 5000.0


def test_the_loop_does_not_import_the_audio():
    code = ("import sys, dil_app.runtime.loop; "
            "print(sorted(m for m in sys.modules if m.startswith('dil_app.audio')))")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120,
                       check=False)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"
