"""Golden files (tests/data): a seeded recording and its CAN log, read as a user's tools would.

``golden_step.mf4`` and ``golden_step.blf`` were made by ``dil maneuver tests/data/golden_step.yaml
--controller svc --estimator net --can vehicles/ecu/can.yaml --can-log`` (tests/data/README.md
says how to remake them). They pin three things at once: the recording format can still be read,
the model and ECU still produce the recorded lap bit for bit (a change that moves a single bit
of any output shows here first), and the CAN log still decodes with the shipped DBC to the
values the ECU recorded.
"""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

import can
import cantools
import numpy as np
import pytest

from dil_app.config.vehicle_file import load_vehicle
from dil_app.record.recording import read_lap
from dil_app.runtime.replay import recorded_coupling, replay
from dil_app.vehicle.pack import Car

DATA = Path(__file__).resolve().parents[1] / "data"
DBC = Path(__file__).resolve().parents[2] / "vehicles" / "can" / "dil_awd.dbc"
ECU_PERIOD = 0.01  # [s] thesis 3.1: the ECU's 100 Hz


@pytest.fixture(scope="module")
def golden():
    return read_lap(DATA / "golden_step.mf4")


def test_golden_recording_holds_what_made_it(golden):
    meta = golden.meta
    assert meta["kind"] == "maneuver" and meta["maneuver"] == "golden_step"
    c = meta["coupling"]
    assert (c["type"], c["controller"], c["estimator"], c["seed"]) == ("ecu", "svc", "net", 0)
    assert golden.outputs().shape == (1500, golden.outputs().shape[1])  # 1.5 s at 1 kHz
    assert golden.ecu_rows().shape[0] == 150  # 1.5 s at the ECU's 100 Hz
    assert golden.ecu["cmd_shaped"].max() > 100.0  # the step made SVC command the coupling


def test_golden_lap_replays_bit_for_bit(golden):
    car = Car.from_vehicle(load_vehicle(None))
    closed = replay(golden, car, recorded_coupling(golden, car))  # the recorded ECU rebuilt
    assert closed.complete
    assert np.array_equal(closed.outputs, golden.outputs())
    assert np.array_equal(closed.ecu, golden.ecu_rows())
    opened = replay(golden, car)  # the recorded Haldex command column
    assert np.array_equal(opened.outputs, golden.outputs())


def test_golden_is_the_first_format_and_still_reads_in_full(golden):
    """golden_step.mf4 is a dil-lap/1 file (every channel float64 at 1 kHz): kept to pin that old laps read."""
    assert golden.meta["format"] == "dil-lap/1" and not golden.stored
    out = golden.outputs()
    assert np.array_equal(golden.as_recorded(out), out)  # stored in full: nothing to round
    assert golden.reproduced_by(out, golden.inputs(), golden.ecu_rows())
    assert not golden.reproduced_by(out + np.eye(*out.shape) * 1e-9, golden.inputs())


def test_golden_can_log_decodes_to_what_the_ecu_recorded(golden):
    db = cantools.database.load_file(str(DBC))
    frames: dict[str, list[tuple[float, dict]]] = {}
    for m in can.BLFReader(str(DATA / "golden_step.blf")):
        msg = db.get_message_by_frame_id(m.arbitration_id)
        frames.setdefault(msg.name, []).append((m.timestamp, msg.decode(m.data)))
    assert Counter({k: len(v) for k, v in frames.items()}) == Counter(
        {"IMU_YawRate_Ay": 150, "IMU_Ax": 150, "LSC_Feedback": 150, "LSC_Command": 150})
    t = np.array([ts for ts, _ in frames["LSC_Command"]])
    np.testing.assert_allclose(np.diff(t), ECU_PERIOD, atol=1e-9)
    np.testing.assert_allclose(t, golden.ecu["ecu_time"], rtol=0, atol=1e-9)
    cmd = np.array([d["LSC_StiffnessCmd"] for _, d in frames["LSC_Command"]])
    step = db.get_message_by_name("LSC_Command").get_signal_by_name("LSC_StiffnessCmd").scale
    assert np.abs(cmd - golden.ecu["cmd_shaped"]).max() <= step / 2 + 1e-9  # the DBC's resolution
    sig = db.get_message_by_name("IMU_YawRate_Ay").get_signal_by_name("IMU_YawRate")
    assert sig.unit == "deg/s"
    yaw = np.radians([d["IMU_YawRate"] for _, d in frames["IMU_YawRate_Ay"]])
    np.testing.assert_allclose(yaw, golden.ecu["yaw_rate_meas"], rtol=0, atol=1e-12)  # what the ECU read
    alive = [d["LSC_AliveCounter"] for _, d in frames["LSC_Command"]]
    span = db.get_message_by_name("LSC_Command").get_signal_by_name("LSC_AliveCounter").maximum
    assert all((b - a) % (int(span) + 1) == 1 for a, b in zip(alive, alive[1:])) and not math.isnan(span)
