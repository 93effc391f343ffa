"""The ECU in the loop: recorded signals, the 25 ms delay seen by the car, faults on the bus, CLI."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dil_app.config.ecu_calibration import load_ecu
from dil_app.config.maneuver_file import load_maneuver
from dil_app.driver.maneuver_driver import run_maneuver
from dil_app.ecu.can_link import CanConfig
from dil_app.ecu.ecu import SIGNALS, EcuConfig
from dil_app.ecu.faults import IMU_TIMEOUT
from dil_app.record.csv_writer import read_csv
from dil_app.vehicle import layout as L

ROOT = Path(__file__).resolve().parents[2]
col = SIGNALS.index


def test_ecu_signals_are_recorded_and_the_car_sees_the_command_25_ms_later(car):
    ecu = load_ecu(car, EcuConfig(controller="ytdc"))
    r = run_maneuver(car, load_maneuver("step_steer_left"), ecu)
    e, O = r.ecu, r.rows
    assert e.shape == (len(O), len(SIGNALS)) and np.isfinite(e).all()
    cmd = e[:, col("cmd_shaped")]
    assert cmd.min() >= 0.0 and cmd.max() <= 5000.0 and cmd.max() > 100.0  # the controller acted
    # the command the model applied at the end of each tick (time T) is the one the ECU sent at
    # T - 30 ms: sent at a tick, valid 25 ms later until 25 ms after the next tick (figure C.2)
    sent = dict(zip(np.round(e[:, col("ecu_time")], 6), cmd))
    k = [i for i, T in enumerate(O[:, L.O_TIME]) if round(T - 0.03, 6) in sent]
    assert len(k) > 100
    applied = O[k, L.O_CPL_COMMAND]
    expected = np.array([sent[round(O[i, L.O_TIME] - 0.03, 6)] for i in k])
    assert np.array_equal(applied, expected)
    # the yaw reference lags steering: a left step gives a positive reference
    assert e[:, col("yaw_ref")].max() > 0.3


def test_imu_frames_lost_on_the_virtual_bus_fall_back_and_recover(car):
    # "locked" asks for 5000 throughout, so the safe command is plain to see
    ecu = load_ecu(car, EcuConfig(controller="locked", can=CanConfig(interface="virtual", fast=False)))
    ecu.link.drop("imu", 4.0, 4.5)
    r = run_maneuver(car, load_maneuver("step_steer_left"), ecu)
    ecu.close()
    e = r.ecu
    t = e[:, col("ecu_time")]
    f = e[:, col("faults")].astype(int)
    lost = (f & IMU_TIMEOUT) != 0
    assert not lost[t < 3.99].any()
    first = t[lost].min()
    assert 4.0 < first <= 4.05  # detected within the stated bound (30 ms timeout + a tick)
    assert lost[(t > 4.06) & (t < 4.5)].all()
    assert not lost[t > 4.62].any()  # recovered after the frames returned
    # while the IMU was lost the safe (passive) command was sent, not the controller's
    raw = e[:, col("cmd_raw")]
    shaped = e[:, col("cmd_shaped")]
    during = (t > 4.1) & (t < 4.5)
    assert np.all(shaped[during] <= 30.0) and raw[during].min() == 5000.0
    assert shaped[t > 4.8].min() > 4900.0  # back to the controller's command
    assert r.status in ("completed", "lost control")  # a result either way; nothing crashed


def test_cli_maneuver_with_the_ecu_writes_its_signals(tmp_path):
    out = tmp_path / "m.csv"
    r = subprocess.run([sys.executable, "-m", "dil_app.cli", "maneuver", "lane_change_left", "--controller",
                        "svc", "--estimator", "oracle", "--out", str(out)], capture_output=True, text=True,
                       cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "coupling command peak" in r.stdout
    names, data = read_csv(out)
    for name in ("cmd_raw", "cmd_shaped", "cmd_delayed", "yaw_ref", "yaw_error", "slip_rate_est", "faults"):
        assert name in names
    assert np.isfinite(data).all()


def test_cli_plugin_controller(tmp_path):
    out = tmp_path / "m.csv"
    r = subprocess.run([sys.executable, "-m", "dil_app.cli", "maneuver", "step_steer_left", "--controller",
                        "tests.plugin_controller:Constant", "--out", str(out)], capture_output=True, text=True,
                       cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
    names, data = read_csv(out)
    cmd = data[:, names.index("cmd_shaped")]
    assert cmd[-1] == pytest.approx(1234.0, abs=1.0)


@pytest.mark.parametrize("args, text", [
    (["--controller", "ytcc"], "ytcc"),
    (["--controller", "svc", "--estimator", "net", "--net", "/nonexistent/net.npz"], "no trained slip-velocity network"),
    (["--controller", "svc", "--can", "/nonexistent/can.yaml"], "can.yaml"),
])
def test_cli_ecu_bad_input_is_one_line(args, text):
    r = subprocess.run([sys.executable, "-m", "dil_app.cli", "maneuver", "step_steer_left", *args],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr and text in r.stderr


def test_a_stuck_imu_is_detected_and_recovered(car):
    """The IMU keeps sending frames, but its values freeze from 4.0 to 4.5 s (a stuck unit)."""
    from dil_app.ecu.faults import IMU_STUCK

    ecu = load_ecu(car, EcuConfig(controller="locked"))
    live = ecu.sensors.imu
    held = {}

    def stuck(row):
        if 4.0 <= row[L.O_TIME] < 4.5:
            return held.setdefault("v", live(row))
        return live(row)

    ecu.sensors.imu = stuck
    r = run_maneuver(car, load_maneuver("step_steer_left"), ecu)
    e = r.ecu
    t = e[:, col("ecu_time")]
    f = e[:, col("faults")].astype(int)
    flagged = (f & IMU_STUCK) != 0
    assert not flagged[t < 4.0].any()  # noise keeps a live unit from ever looking stuck
    assert 4.25 < t[flagged].min() <= 4.35  # 0.3 s stuck_time plus a tick
    assert flagged[(t > 4.36) & (t < 4.5)].all()
    assert not flagged[t > 4.65].any()
    assert np.all(e[(t > 4.36) & (t < 4.5), col("cmd_shaped")] <= 30.0)  # the safe command


def test_the_ecu_uses_the_fault_calibration_file(car):
    from dil_app.config.ecu_calibration import load_fault_params

    assert load_ecu(car).faults.params == load_fault_params()
