"""ECU hardware in the loop in one process: the car's end and the ECU's end of a split link
(dil_app/ecu/hil.py) over python-can's virtual bus, the ECU served in a thread.

The two-process runs over a pseudo-terminal are in tests/commands/test_hil_processes.py (slow).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import cantools
import numpy as np
import pytest

from dil_app.config.can_file import DBC_PATH, load_can_codecs, load_can_target
from dil_app.config.ecu_calibration import (
    load_controller_calibration,
    load_ecu,
    load_ecu_calibration,
    load_sensor_params,
)
from dil_app.config.maneuver_file import load_maneuver
from dil_app.driver.maneuver_driver import ManeuverResult, run_maneuver
from dil_app.ecu.can_link import CanConfig
from dil_app.ecu.ecu import SIGNALS, EcuConfig
from dil_app.ecu.hil import (
    COMMAND_LOST,
    HIL_MESSAGES,
    EcuNode,
    ExternalEcu,
    HilTiming,
    LatencyHistogram,
    frame_bits,
    open_port,
    serve,
)
from dil_app.errors import ConfigError

_CMD = SIGNALS.index("cmd_shaped")
_FAULTS = SIGNALS.index("faults")
_channels = iter(range(10**6))


def _external(car_port, *, timeout=10.0, connect=10.0):
    sh = load_controller_calibration().shaping
    return ExternalEcu(load_sensor_params(), car_port, HilTiming(True, timeout, connect, 0.0),
                       delay=sh.delay, initial=sh.min_stiffness)


class _Served:
    """An EcuNode answering on its own end of a virtual channel, in a thread (stop() ends it)."""

    def __init__(self, car, channel, controller="ytdc"):
        cfg = CanConfig(interface="virtual", channel=channel)
        self.port = open_port(cfg, load_can_codecs(), "test")
        cal = load_ecu_calibration(EcuConfig(controller=controller, estimator="net"))
        self.node = EcuNode(car.P, cal, controller, "net")
        self._stop = threading.Event()
        self.thread = threading.Thread(target=serve, args=(self.port, self.node, self._stop.is_set, 0.02))
        self.thread.start()

    def stop(self):
        self._stop.set()
        self.thread.join(10)
        self.port.close()


def _car_port(channel):
    return open_port(CanConfig(interface="virtual", channel=channel), load_can_codecs(), "test")


@dataclass
class _Both:
    """One maneuver driven twice: ``ref`` with the in-process ECU, ``res`` across the bus."""

    ref: ManeuverResult  # the in-process ECU (network estimator)
    res: ManeuverResult  # the car's ExternalEcu against an EcuNode served on a virtual channel, lock-step
    ext: ExternalEcu  # the car's side (closed), for its counts and stats
    node: EcuNode  # the ECU's side (stopped), for its counts
    diff: np.ndarray  # [MBengt] |command across the bus - in-process command| at each tick


def _in_process_and_across_the_bus(car, maneuver: str, controller: str) -> _Both:
    """Drive ``maneuver`` with the in-process ECU and with the external one running ``controller``.

    Asserts what every such comparison needs: the bus ECU answered every tick in time (no
    watchdog trip) and both runs have the same ticks.
    """
    m = load_maneuver(maneuver)
    ref = run_maneuver(car, m, load_ecu(car, EcuConfig(controller=controller, estimator="net")))
    ch = f"hil_{controller}_{next(_channels)}"
    served = _Served(car, ch, controller=controller)
    ext = _external(_car_port(ch))
    try:
        res = run_maneuver(car, m, ext)
    finally:
        ext.close()
        served.stop()
    assert ext.watchdog_trips == 0 and len(res.ecu) == len(ref.ecu)
    return _Both(ref, res, ext, served.node, np.abs(res.ecu[:, _CMD] - ref.ecu[:, _CMD]))


def test_frame_bits_is_the_worst_case_stuffed_2a_frame():
    # 47 + 8n bits, plus floor((34 + 8n - 1) / 4) stuff bits: 55 bits empty, 135 bits with 8 bytes
    assert frame_bits(0) == 55
    assert frame_bits(8) == 135
    assert [frame_bits(n + 1) - frame_bits(n) for n in range(8)] == [10, 10, 10, 10, 10, 10, 10, 10]


def test_latency_histogram_bins_and_percentiles():
    h = LatencyHistogram()
    for ms in (0.1, 0.3, 0.3, 4.0, 60.0):
        h.add(ms)
    d = h.as_dict()
    assert d["bins"]["<=0.25"] == 1 and d["bins"]["<=0.5"] == 2 and d["bins"]["<=5"] == 1 and d["bins"][">50"] == 1
    assert d["count"] == 5 and d["max"] == 60.0 and d["p50"] == pytest.approx(0.3)
    assert sum(d["bins"].values()) == 5


def test_shipped_dbc_has_the_hil_messages_and_they_round_trip_with_cantools():
    db = cantools.database.load_file(str(DBC_PATH))
    codecs = load_can_codecs()
    rng = np.random.default_rng(3)
    for name in HIL_MESSAGES:
        msg, c = db.get_message_by_name(name), codecs[name]
        vals = {s.name: (int(rng.integers(int(s.minimum), int(s.maximum) + 1)) if s.scale == 1
                         else float(rng.uniform(s.minimum, s.maximum))) for s in msg.signals}
        data = c.encode(*(vals[n] for n in c.names))
        assert data == msg.encode(vals)
        back = msg.decode(data, decode_choices=False)
        for n in c.names:
            assert back[n] == pytest.approx(vals[n], abs=msg.get_signal_by_name(n).scale / 2 + 1e-9)


def test_split_link_equals_the_in_process_ecu_within_the_command_frame_quantum(car):
    """The same maneuver with the ECU in process and across the bus (lock-step).

    What the bus changes: the wheel speeds (0.01 rad/s a bit), the engine speed (0.05 rad/s)
    and the command (LSC_StiffnessCmd, 0.1 MBengt a bit, rounded to nearest): the command the
    coupling gets differs by at most half a bit, 0.05 MBengt, when the ECU computed the same
    command from the quantised readings, which it must for YTDC (its inputs are the IMU frames,
    GPS and ADC, carried exactly). 0.05 in ~2000 MBengt moves the coupling torque by ~2.5e-5
    relative, so the figures agree to 1e-4 relative. Bit for bit is not asked: the frame rounds.
    """
    both = _in_process_and_across_the_bus(car, "step_steer_left", "ytdc")
    ref, res, ext, node = both.ref, both.res, both.ext, both.node
    assert ext.commands_received == len(res.ecu)
    assert ref.ecu[:, _CMD].max() > 1000.0  # the controller acts: the comparison is not of zeros
    assert both.diff.max() <= 0.05 + 1e-6
    for k in ("peak_beta", "peak_beta_rate", "yaw_rate_settled", "peak_ay", "settled_ay", "final_speed"):
        a, b = getattr(ref.figures, k), getattr(res.figures, k)
        assert b == pytest.approx(a, rel=1e-4), k
    st = ext.stats()
    assert st["latency"]["count"] == ext.commands_received - 1  # the first answer waits for the ECU: not timed
    # a set: 2 IMU frames, wheel speeds, engine speed, ADC, coupling feedback, sync; GPS every 20th
    assert st["frames_out"] == node.ticks * 7 + node.ticks // 20
    assert st["frames_in"] == st["commands_received"] == node.commands
    # with the command, 8 frames of 8 bytes every 10 ms (135 bits each) and GPS at 5 Hz: 10.9 % of 1 Mbit/s
    assert st["bus_load_percent_1mbit"] == pytest.approx(100 * (8 * 135 * 100 + 5 * 135) / 1e6, rel=0.01)


def test_watchdog_holds_the_coupling_safe_when_the_ecu_stops_answering(car):
    """The ECU answers, then its thread stops (6 s in): from the next tick every command is the safe one
    (open, 0 MBengt), each tick is counted, and the run completes."""
    m = load_maneuver("step_steer_left")
    ch = f"hil_wd_{next(_channels)}"
    served = _Served(car, ch)
    # a timeout of 1 s, not 50 ms: a loaded machine may hold the ECU's thread that long while it
    # is alive; once tripped, the car waits one ECU period a tick, so the rest of the run is quick
    ext = _external(_car_port(ch), timeout=1.0)
    original = ext.command
    calls = {"n": 0}

    def command(t, outputs):
        calls["n"] += 1
        if calls["n"] == 601:  # 6 s into the run (after the step) the ECU goes away
            served.stop()
        return original(t, outputs)

    ext.command = command
    try:
        res = run_maneuver(car, m, ext)
    finally:
        ext.close()
    lost = (res.ecu[:, _FAULTS].astype(int) & COMMAND_LOST) != 0
    first = int(np.argmax(lost))
    assert lost.any() and not lost[:first].any() and lost[first:].all()
    assert first >= 595  # answered until it went (a slow machine may miss a few before)
    assert (res.ecu[first:, _CMD] == 0.0).all()
    assert res.ecu[:first, _CMD].max() > 1000.0
    assert ext.watchdog_trips == len(res.ecu) - first and ext.watchdog_events == 1
    assert res.figures.final_speed > 0  # the session went on


def test_no_ecu_at_all_drives_on_in_the_safe_state(car):
    ext = _external(_car_port(f"hil_none_{next(_channels)}"), timeout=0.01, connect=0.8)
    said = []
    ext.notice = said.append
    try:
        res = run_maneuver(car, load_maneuver("step_steer_left"), ext)
    finally:
        ext.close()
    assert (res.ecu[:, _CMD] == 0.0).all() and ext.watchdog_trips == len(res.ecu)
    assert any("waiting for the external ECU" in s for s in said)
    assert any("no answer from the external ECU" in s for s in said)


def test_the_node_answers_a_repeated_set_once_and_powers_up_on_a_new_run(car):
    cal = load_ecu_calibration(EcuConfig(controller="locked", estimator="net"))
    node = EcuNode(car.P, cal, "locked", "net")
    a = node.tick(0, 7)
    assert node.tick(0, 7) == a and node.ticks == 1  # the car resending its first set
    node.tick(1, 7)
    node.tick(0, 8)  # a new run
    assert node.resets == 1 and node.ticks == 3
    with pytest.raises(ValueError, match="oracle"):
        EcuNode(car.P, cal, "ytdc", "oracle")


def test_a_second_run_across_the_bus_is_answered_as_the_first(car):
    """The car starts a new run (a lap of an autopilot session, ``ExternalEcu.reset``): the node
    powers up afresh on the new run's first set and must still read that set's frames. Same
    maneuver, same sensor seed, lock-step: the two runs' commands are the same, bit for bit. (The node
    once powered up after it had taken the new run's first set, and threw that set away: the
    first tick of every later run decoded no frame at all, 0 V on every ADC line, and on this
    maneuver the commands of the next 89 ticks differed from the first run's.)"""
    m = load_maneuver("step_steer_left")
    ch = f"hil_rerun_{next(_channels)}"
    served = _Served(car, ch)
    ext = _external(_car_port(ch))
    try:
        first = run_maneuver(car, m, ext)
        ext.reset()
        second = run_maneuver(car, m, ext)
    finally:
        ext.close()
        served.stop()
    assert served.node.resets == 1 and ext.watchdog_trips == 0
    assert first.ecu[:, _CMD].max() > 1000.0
    assert np.array_equal(second.ecu[:, _CMD], first.ecu[:, _CMD])


def test_can_target_reads_a_spec_or_a_file(tmp_path):
    cfg = load_can_target("serial:/dev/pts/9")
    assert (cfg.interface, cfg.channel, cfg.watchdog_timeout) == ("serial", "/dev/pts/9", 0.05)
    f = tmp_path / "can.yaml"
    f.write_text("interface: virtual\nchannel: x\nwatchdog_timeout: 0.2\n")
    assert load_can_target(str(f)).watchdog_timeout == 0.2
    with pytest.raises(ConfigError, match="INTERFACE:CHANNEL"):
        load_can_target("serial:")


@pytest.mark.parametrize("argv, expect", [
    (["--controller", "ytdc"], "--controller: with --ecu external the external ECU runs its own controller"),
    ([], "--ecu external needs a bus the external ECU can reach"),  # the shipped can.yaml: in-process virtual
    (["--can", "nosuch:0"], "unknown CAN interface 'nosuch'"),
])
def test_external_ecu_options_refused_in_one_line(capsys, argv, expect):
    from dil_app.cli import main

    status = main(["maneuver", "step_steer_left", "--ecu", "external", "--no-record", *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and expect in err[0], err


def test_split_link_with_svc_follows_the_in_process_ecu_within_the_speed_frames_resolution(car):
    """SVC (network) in the lane change, in process and across the bus. The network reads the
    wheel and engine speeds, which the bus carries at 0.01 and 0.05 rad/s a bit: its estimate, and
    so the command, moves by more than the command's half bit (measured 0.39 MBengt at most, in a
    mean of 28 MBengt); the figures stay within 1.3e-4 relative (peak slip-angle velocity). Bound
    here: 1 MBengt and 1e-3 relative, a factor ~2.5-8 above what was measured."""
    both = _in_process_and_across_the_bus(car, "lane_change_left", "svc")
    ref, res = both.ref, both.res
    assert ref.ecu[:, _CMD].max() > 10.0 and 0.05 < both.diff.max() <= 1.0  # more than the command's rounding
    for k in ("peak_beta", "peak_beta_rate", "peak_ay", "final_speed"):
        assert getattr(res.figures, k) == pytest.approx(getattr(ref.figures, k), rel=1e-3), k


def test_warm_up_leaves_the_node_as_powered_up(car):
    """``dil ecu`` ticks once on an empty set before it says it is ready (the slip network's kernel
    compiles then, not on the car's first set); the node afterwards answers a run exactly as a
    node that never warmed up."""
    from dil_app.ecu import hil

    cal = load_ecu_calibration(EcuConfig(controller="svc", estimator="net"))
    cold = EcuNode(car.P, cal, "svc", "net")
    warm = EcuNode(car.P, cal, "svc", "net")
    warm.warm_up()
    assert warm.ticks == 0 and warm.run is None and warm.resets == 0
    frames = {hil.HIL_WHEELS: (10.0, 10.0, 10.0, 10.0), hil.HIL_ENGINE: (600.0,)}
    for tick in range(3):
        for node in (cold, warm):
            for name, values in frames.items():
                node.take(name, values)
        assert warm.tick(tick, 1) == cold.tick(tick, 1)
