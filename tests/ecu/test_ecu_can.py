"""The ECU's CAN link (DBC, compiled codecs, python-can bus, logs) and its fault monitor."""

from __future__ import annotations

import math

import can
import cantools
import numpy as np
import pytest

from dil_app.config.can_file import CAN_YAML, DBC_PATH, load_can_codecs, load_can_config
from dil_app.config.ecu_calibration import load_fault_params
from dil_app.ecu.can_link import (
    IMU_AX,
    IMU_RATE,
    LSC_COMMAND,
    LSC_FEEDBACK,
    CanConfig,
    CanLink,
    G,
    compile_codec,
)
from dil_app.ecu.contract import ECU_PERIOD
from dil_app.ecu.faults import (
    ANALOG_RANGE,
    COUPLING_FAULT,
    COUPLING_SILENT,
    IMU_RANGE,
    IMU_STUCK,
    IMU_TIMEOUT,
    FaultMonitor,
    FaultParams,
    fault_names,
    safe_command,
)
from dil_app.errors import ConfigError

DB = cantools.database.load_file(str(DBC_PATH))
CODECS = load_can_codecs()
NORMAL_CMD = 1000.0  # [MBengt] what the (absent) controller asks for in the fault scenarios


def _random_values(msg, rng):
    vals = {}
    for s in msg.signals:
        if s.scale == 1 and s.offset == 0:
            vals[s.name] = int(rng.integers(int(s.minimum), int(s.maximum) + 1))
        else:
            vals[s.name] = float(rng.uniform(s.minimum, s.maximum))
    return vals


# ------------------------------------------------------------------------------------- DBC


def test_dbc_defines_the_link_and_hil_messages_with_units():
    names = {m.name: m for m in DB.messages}
    hil = {"HIL_WheelSpeeds", "HIL_EngineSpeed", "HIL_GpsSpeed", "HIL_Adc", "HIL_Sync"}
    assert set(names) == {IMU_RATE, IMU_AX, LSC_COMMAND, LSC_FEEDBACK} | hil
    assert {m.frame_id for m in DB.messages} == {0x174, 0x178, 0x2A0, 0x2A8, 0x1A0, 0x1A4, 0x1A8, 0x1B0, 0x1F0}
    for m in DB.messages:
        # [ms] thesis 3.2.5 / ECU period; the GPS frame at its 5 Hz fixes (3.6.1)
        assert m.cycle_time == (200 if m.name == "HIL_GpsSpeed" else 10)
        assert not m.is_extended_frame
    sig = {s.name: s for m in DB.messages for s in m.signals}
    assert sig["IMU_YawRate"].unit == "deg/s" and sig["IMU_YawRate"].scale == 0.005
    assert sig["IMU_Ay"].unit == "g" and sig["IMU_Ax"].unit == "g"
    assert sig["IMU_Ay"].scale * G < 0.01  # [m/s^2] resolution
    assert sig["LSC_StiffnessCmd"].unit == "MBengt" and sig["LSC_StiffnessCmd"].scale <= 1
    assert sig["LSC_StiffnessCmd"].maximum == 5000 and sig["LSC_StiffnessAct"].maximum == 5000


@pytest.mark.parametrize("name", [IMU_RATE, IMU_AX, LSC_COMMAND, LSC_FEEDBACK])
def test_dbc_round_trip_and_fast_codec_equals_cantools(name):
    msg = DB.get_message_by_name(name)
    codec = load_can_codecs()[name]
    assert codec.names == tuple(s.name for s in msg.signals)
    rng = np.random.default_rng(7)
    for _ in range(500):
        vals = _random_values(msg, rng)
        data = msg.encode(vals)
        back = msg.decode(data, decode_choices=False)
        for s in msg.signals:
            assert abs(back[s.name] - vals[s.name]) <= s.scale / 2 + 1e-9, s.name
        fast = codec.encode(*(vals[n] for n in codec.names))
        assert fast == data
        assert codec.decode(data) == tuple(back[n] for n in codec.names)
    # both ends of every signal's range
    for pick in (min, max):
        vals = {s.name: pick(s.minimum, s.maximum) for s in msg.signals}
        assert codec.encode(*(vals[n] for n in codec.names)) == msg.encode(vals)


def test_fast_codec_handles_motorola_signed_and_mixed_layouts():
    dbc = """VERSION ""
BU_: A B
BO_ 100 Mixed: 8 A
 SG_ BigSigned : 7|12@0- (0.5,-3) [-1027|1020.5] "x" B
 SG_ BigU : 27|9@0+ (1,0) [0|511] "" B
 SG_ LittleSigned : 40|10@1- (0.01,0) [-5.12|5.11] "y" B
 SG_ LittleU : 52|12@1+ (2,100) [100|8290] "z" B
"""
    db = cantools.database.load_string(dbc, database_format="dbc")
    msg = db.get_message_by_name("Mixed")
    codec = compile_codec(msg)
    rng = np.random.default_rng(3)
    for _ in range(500):
        vals = _random_values(msg, rng)
        data = msg.encode(vals)
        assert codec.encode(*(vals[n] for n in codec.names)) == data
        back = msg.decode(data, decode_choices=False)
        assert codec.decode(data) == tuple(back[n] for n in codec.names)


def test_fast_codec_saturates_instead_of_failing():
    codec = load_can_codecs()[LSC_COMMAND]
    assert codec.decode(codec.encode(9999.0, 1, 3))[0] == 5000.0
    assert codec.decode(codec.encode(-5.0, 1, 3))[0] == 0.0
    assert codec.decode(codec.encode(math.nan, 1, 3))[0] == 0.0


# ------------------------------------------------------------------------------------- transport


def _one_exchange(link, t):
    link.send_imu(t, 2.0, -4.5, 0.3)
    link.send_feedback(t, 1234.5, 0b0100)
    link.send_command(t, 876.5)
    return link.receive_ecu(t), link.receive_coupling(t)


def test_virtual_bus_carries_frames_between_two_bus_objects_with_simulated_time():
    with CanLink(CanConfig(interface="virtual", channel="test_carry", fast=False), CODECS) as link:
        assert link.uses_bus
        spy = can.Bus(interface="virtual", channel="test_carry", preserve_timestamps=True)
        try:
            m, cc = _one_exchange(link, 0.25)
            seen = [spy.recv(0.0) for _ in range(4)]
        finally:
            spy.shutdown()
    assert [s.arbitration_id for s in seen] == [0x174, 0x178, 0x2A8, 0x2A0]
    assert all(s.timestamp == 0.25 for s in seen)  # simulated, not the wall clock
    assert m["imu_time"] == 0.25 and m["imu_age"] == 0.0 and m["coupling_time"] == 0.25
    assert m["ax"] == pytest.approx(2.0, abs=0.002)
    assert m["ay"] == pytest.approx(-4.5, abs=0.002)
    assert m["yaw_rate"] == pytest.approx(0.3, abs=1e-4)
    assert m["coupling_feedback"] == pytest.approx(1234.5, abs=0.05) and m["coupling_status"] == 0b0100
    assert cc == pytest.approx(876.5, abs=0.05)


def test_fast_path_and_virtual_bus_give_the_same_mailboxes():
    fast, bus = CanLink(CanConfig(), CODECS), CanLink(CanConfig(fast=False), CODECS)
    assert not fast.uses_bus and bus.uses_bus
    rng = np.random.default_rng(1)
    for k in range(200):
        t = k * ECU_PERIOD
        ax, ay, r, s = rng.normal(0, 5), rng.normal(0, 10), rng.normal(0, 1), rng.uniform(0, 5000)
        for link in (fast, bus):
            link.send_imu(t, ax, ay, r)
            link.send_feedback(t, s, 0)
            link.send_command(t, s)
        assert fast.receive_ecu(t) == bus.receive_ecu(t)
        assert fast.receive_coupling(t) == bus.receive_coupling(t)
    fast.close()
    bus.close()


@pytest.mark.parametrize("suffix", [".blf", ".asc"])
def test_log_file_reads_back_with_the_same_frames(tmp_path, suffix):
    path = tmp_path / f"bus{suffix}"
    link = CanLink(CanConfig(channel="test_log" + suffix, log_file=str(path)), CODECS)
    assert link.uses_bus
    spy = can.Bus(interface="virtual", channel="test_log" + suffix, preserve_timestamps=True)
    for k in range(50):
        _one_exchange(link, k * ECU_PERIOD)
    link.close()
    sent = []
    while (msg := spy.recv(0.0)) is not None:
        sent.append(msg)
    spy.shutdown()
    reader = can.BLFReader(str(path)) if suffix == ".blf" else can.ASCReader(str(path))
    logged = list(reader)
    assert len(sent) == len(logged) == 200
    for a, b in zip(sent, logged):
        assert (a.arbitration_id, bytes(a.data), a.dlc) == (b.arbitration_id, bytes(b.data), b.dlc)
        assert b.timestamp - logged[0].timestamp == pytest.approx(a.timestamp, abs=2e-6)


def test_bad_interface_and_log_file_give_one_line_config_errors(tmp_path):
    with pytest.raises(ConfigError, match="interface.*'virtul'.*did you mean 'virtual'"):
        CanLink(CanConfig(interface="virtul"), CODECS)
    with pytest.raises(ConfigError, match="socketcan") as e:
        CanLink(CanConfig(interface="socketcan", channel="nosuchcan9"), CODECS)
    assert "\n" not in str(e.value) and e.value.field == "interface"
    with pytest.raises(ConfigError, match="log_file"):
        CanLink(CanConfig(log_file=str(tmp_path / "x.mp3")), CODECS)
    with pytest.raises(ConfigError, match="log_file"):
        CanLink(CanConfig(log_file=str(tmp_path / "missing_dir" / "x.blf")), CODECS)


def test_can_yaml_loads_and_code_overrides(tmp_path):
    cfg = load_can_config()
    assert cfg == CanConfig() and cfg.bitrate == 500_000 and not cfg.uses_bus
    cfg = load_can_config(CAN_YAML, interface="socketcan", channel="vcan0")
    assert (cfg.interface, cfg.channel, cfg.uses_bus) == ("socketcan", "vcan0", True)
    bad = tmp_path / "can.yaml"
    bad.write_text("interface: virtual\nbitrat: 500000\n")
    with pytest.raises(ConfigError, match="bitrat.*did you mean 'bitrate'"):
        load_can_config(bad)


# ------------------------------------------------------------------------------------- faults


def _run(link, monitor, t_end, stiffness_status=0):
    """Sensors -> coupling -> ECU each tick; returns rows (t, faults, command, imu_age)."""
    rows = []
    stiffness = 0.0
    for k in range(round(t_end / ECU_PERIOD) + 1):
        t = k * ECU_PERIOD
        link.send_imu(t, 1.5, 3.0 + 0.01 * math.sin(k), 0.2)
        cc = link.receive_coupling(t)
        if cc is not None:
            stiffness = cc
        link.send_feedback(t, stiffness, stiffness_status)
        m = link.receive_ecu(t)
        faults = monitor.update_link(t, m, {"steering": 2.5}, speed=15.0)
        cmd = monitor.command(NORMAL_CMD)
        link.send_command(t, cmd)
        rows.append((t, faults, cmd, m["imu_age"]))
    return rows


def _check_window(rows, bit, safe, start, end, bound, recovery):
    last_good = round(start / ECU_PERIOD - 1) * ECU_PERIOD  # last frame before the window
    flagged = [t for t, f, _, _ in rows if f & bit]
    assert flagged, "fault never detected"
    t_detect, t_last = flagged[0], flagged[-1]
    assert t_detect - last_good <= bound + 1e-9
    assert t_detect > start  # not before the frames actually stopped
    for t, f, cmd, _ in rows:
        if f & bit:
            assert cmd == safe
        elif t < start or t > t_last:
            assert f == 0 and cmd == NORMAL_CMD
    # clears after recover_ticks good ticks once the frames are back at `end`
    assert end <= t_last + ECU_PERIOD <= end + recovery + 1e-9
    assert rows[-1][1] == 0 and rows[-1][2] == NORMAL_CMD


@pytest.mark.parametrize("fast", [False, True], ids=["virtual_bus", "fast_path"])
def test_imu_frames_dropped_are_detected_safe_command_and_recovery(fast):
    params = load_fault_params()
    link, mon = CanLink(CanConfig(fast=fast), CODECS), FaultMonitor(params)
    link.drop("imu", 1.00, 1.50)
    rows = _run(link, mon, 2.0)
    link.close()
    b = params.detection_bounds()
    _check_window(rows, IMU_TIMEOUT, params.passive_command, 1.00, 1.50, b["imu_timeout"], b["recovery"])
    assert mon.first_seen["imu_timeout"] <= 0.99 + b["imu_timeout"] + 1e-9
    assert all(f & IMU_TIMEOUT == 0 for t, f, _, _ in rows if t < 1.0)


@pytest.mark.parametrize("fast", [False, True], ids=["virtual_bus", "fast_path"])
def test_coupling_silent_is_detected_opened_and_recovered(fast):
    params = load_fault_params()
    link, mon = CanLink(CanConfig(fast=fast), CODECS), FaultMonitor(params)
    link.drop("coupling", 1.00, 1.50)
    rows = _run(link, mon, 2.0)
    link.close()
    b = params.detection_bounds()
    _check_window(rows, COUPLING_SILENT, params.coupling_safe_command, 1.00, 1.50, b["coupling_silent"],
                  b["recovery"])


def test_frozen_imu_repeating_its_frame_counts_as_timeout():
    params = load_fault_params()
    link, mon = CanLink(CanConfig(), CODECS), FaultMonitor(params)
    link.freeze("imu", 1.00, 1.50)
    rows = _run(link, mon, 2.0)
    b = params.detection_bounds()
    _check_window(rows, IMU_TIMEOUT, params.passive_command, 1.00, 1.50, b["imu_timeout"], b["recovery"])


def test_coupling_reporting_a_fault_opens_it():
    params = load_fault_params()
    link, mon = CanLink(CanConfig(), CODECS), FaultMonitor(params)
    rows = _run(link, mon, 0.2, stiffness_status=0b0001)
    assert all(f == COUPLING_FAULT and cmd == 0.0 for _, f, cmd, _ in rows)
    assert fault_names(rows[0][1]) == ("coupling_fault",)


def test_severed_analog_channel_is_detected_and_recovers():
    import dataclasses

    # the synthetic IMU values below are constant: keep the stuck-IMU test out of this one
    params = dataclasses.replace(load_fault_params(), stuck_time=0.0)
    mon = FaultMonitor(params)
    ok = {"steering": 2.5, "throttle": 1.0, "brake_front": 0.0, "brake_rear": 0.0, "gear": 1.36}
    flags = []
    for k in range(100):
        t = k * ECU_PERIOD
        volts = dict(ok, steering=0.0) if 30 <= k < 60 else ok  # line severed: reads the ground bias
        flags.append(mon.update(t, 0.0, 0.0, volts, 1.0, 1.0, 0.1, speed=10.0))
        if k == 40:
            assert mon.analog_bad == ("steering",) and mon.command(NORMAL_CMD) == params.passive_command
    assert all(f == 0 for f in flags[:30])  # 0 V brake pressure is a real reading, not a fault
    first = flags.index(ANALOG_RANGE)
    assert (first - 30) * ECU_PERIOD <= params.detection_bounds()["analog_range"] + 1e-9
    last = max(i for i, f in enumerate(flags) if f)
    assert last + 1 - 60 == params.recover_ticks - 1  # clear on the recover_ticks-th good tick
    assert flags[-1] == 0 and mon.analog_bad == ()
    mon.reset()
    assert mon.update(0.0, 0.0, 0.0, dict(ok, brake_rear=5.0)) == 0  # debounced: one tick
    assert mon.update(0.01, 0.0, 0.0, dict(ok, brake_rear=5.0)) == ANALOG_RANGE
    mon.reset()  # a channel the sensor layer flags (Readings.adc_fault) counts too
    flags = [mon.update(k * ECU_PERIOD, 0.0, 0.0, ok, adc_fault=("gear",)) for k in range(3)]
    assert flags == [0, ANALOG_RANGE, ANALOG_RANGE] and mon.analog_bad == ("gear",)


def test_imu_out_of_range_status_and_optional_stuck():
    params = load_fault_params()
    mon = FaultMonitor(params)
    assert mon.update(0.0, 0.0, 0.0, None, 0.0, 40.0, 0.0) == IMU_RANGE  # 4 g lateral: saturated
    mon.reset()
    assert mon.update(0.0, 0.0, 0.0, None, imu_status=0b1000) == IMU_RANGE
    mon.reset()
    assert mon.update(0.0, math.nan, 0.0) == IMU_TIMEOUT  # NaN is never "fine"
    stuck = FaultMonitor(FaultParams(stuck_time=0.5))
    flags = [stuck.update(k * ECU_PERIOD, 0.0, 0.0, None, 1.0, 2.0, 0.1, speed=12.0) for k in range(60)]
    first = flags.index(IMU_STUCK)
    assert first * ECU_PERIOD <= 0.5 + ECU_PERIOD + 1e-9 and first * ECU_PERIOD >= 0.5
    parked = FaultMonitor(FaultParams(stuck_time=0.5))
    assert not any(parked.update(k * ECU_PERIOD, 0.0, 0.0, None, speed=0.0) for k in range(100))


def test_safe_command_table():
    p = load_fault_params()
    assert safe_command(0, 1234.0, p) == 1234.0
    assert safe_command(IMU_TIMEOUT, 1234.0, p) == p.passive_command
    assert safe_command(ANALOG_RANGE, 1234.0, p) == p.passive_command
    assert safe_command(COUPLING_SILENT, 1234.0, p) == 0.0
    assert safe_command(COUPLING_SILENT | IMU_TIMEOUT, 1234.0, p) == 0.0  # the lowest safe command wins
    assert safe_command(IMU_RANGE, 5.0, p) == p.passive_command  # fixed, even above a low normal command


def test_faults_yaml_errors_name_the_field(tmp_path):
    bad = tmp_path / "faults.yaml"
    bad.write_text("imu_timeout: -1\n")
    with pytest.raises(ConfigError, match="imu_timeout: must be > 0"):
        load_fault_params(bad)
    bad.write_text("analog:\n  - name: steer_angle\n    low: 4.0\n    high: 1.0\n")
    with pytest.raises(ConfigError, match=r"analog\[0\]"):
        load_fault_params(bad)
