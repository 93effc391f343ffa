"""ECU hardware in the loop with two processes: ``dil ecu`` on one end of a pseudo-terminal pair
(python-can's serial interface), a ``dil maneuver --ecu external`` on the other; the test
process holds the pair (dil_app/adapters/pty_bridge.py). Nothing leaves the machine.

Marked slow: each test starts two or three dil processes.
"""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import can
import cantools
import numpy as np
import pytest

from dil_app.adapters.pty_bridge import PtyBridge
from dil_app.config.can_file import DBC_PATH
from dil_app.ecu.hil import COMMAND_LOST, HIL_MESSAGES

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
DIL = [sys.executable, "-m", "dil_app.cli"]
RUN_BOUND = 400.0  # [s] a hang fails here, not at pytest-timeout: a liveness bound, not a timing figure


def _can_yaml(path: Path, channel: str, watchdog: float) -> Path:
    path.write_text(f"interface: serial\nchannel: {channel}\nwatchdog_timeout: {watchdog}\nconnect_timeout: 120\n")
    return path


class _Ecu:
    """``dil ecu`` as a child of the test (it ends with the test: --with-parent)."""

    def __init__(self, can_file: Path, controller: str = "ytdc"):
        self.p = subprocess.Popen([*DIL, "ecu", "--can", str(can_file), "--controller", controller, "--with-parent"],
                                  cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines: list[str] = []

    def wait_for(self, text: str) -> None:
        while True:
            line = self.p.stdout.readline()
            assert line, f"dil ecu ended before {text!r}: {''.join(self.lines)}"
            self.lines.append(line)
            if text in line:
                return

    def end(self, sig=signal.SIGTERM) -> tuple[int, str]:
        if self.p.poll() is None:
            self.p.send_signal(sig)
        out, _ = self.p.communicate(timeout=60)
        return self.p.returncode, "".join(self.lines) + out


def _figures(text: str) -> dict[str, tuple[float, float]]:
    """The printed figures: (value, one unit of its last printed digit)."""
    keys = ("peak body slip angle", "peak slip-angle velocity", "yaw rate settled", "peak lateral accel.",
            "settled lateral accel.", "final speed")
    out = {}
    for line in text.splitlines():
        for k in keys:
            if line.startswith(k):
                word = line[len(k):].split()[0]
                out[k] = (float(word), 10.0 ** -len(word.partition(".")[2]))
    assert set(out) == set(keys), text
    return out


def _csv(path: Path) -> dict[str, np.ndarray]:
    with open(path) as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    head = [h.split(" [")[0].split("[")[0].strip() for h in rows[0]]
    data = np.array([[float(x) if x not in ("", "nan") else np.nan for x in r] for r in rows[1:] if
                     r[0].replace(".", "", 1).replace("-", "", 1).replace("e", "", 1).isdigit()])
    return {h: data[:, i] for i, h in enumerate(head)}


def test_two_processes_over_a_pty_equal_the_in_process_ecu_and_the_log_decodes(tmp_path):
    """The maneuver's figures with ``dil ecu`` across the bus equal the in-process ECU's as printed
    (2-3 decimals, within one unit of the last): the bus rounds the command to its 0.1 MBengt bit (half a bit at most,
    measured in tests/ecu/test_hil.py) and the wheel and engine speeds to theirs, which moves the
    figures by ~1e-6 relative, far below the printed digits. The watchdog is 5 s here, not 50 ms:
    this machine is shared, and a late answer would put the coupling in its safe state and change
    the run; what is compared is the bus's quantisation, not the scheduler's."""
    with PtyBridge() as bridge:
        car_side, ecu_side = bridge.paths
        ecu = _Ecu(_can_yaml(tmp_path / "ecu.yaml", ecu_side, 5.0))
        ecu.wait_for("waiting for sensor sets")
        blf = tmp_path / "car.blf"
        ext = subprocess.run([*DIL, "maneuver", "step_steer_left", "--ecu", "external", "--can",
                              str(_can_yaml(tmp_path / "car.yaml", car_side, 5.0)), "--can-log", str(blf),
                              "--no-record", "--out", str(tmp_path / "ext.csv")],
                             cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=RUN_BOUND)
        status, ecu_out = ecu.end()
    assert ext.returncode == 0, ext.stderr
    assert status == 0, ecu_out
    ref = subprocess.run([*DIL, "maneuver", "step_steer_left", "--controller", "ytdc", "--estimator", "net",
                          "--no-record", "--out", str(tmp_path / "ref.csv")],
                         cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=RUN_BOUND)
    assert ref.returncode == 0, ref.stderr
    # equal as printed, give or take the last digit's rounding (a 1e-6 change can cross its boundary)
    fa, fb = _figures(ext.stdout), _figures(ref.stdout)
    for k, (a, unit) in fa.items():
        assert abs(a - fb[k][0]) <= unit + 1e-12, (k, a, fb[k][0])
    assert "watchdog trips 0" in ext.stdout and "external ECU (lock-step): 999 answers" in ext.stdout
    assert "bus load 10.9 % at 1 Mbit/s" in ext.stdout
    # the ECU's summary line: 1000 sets of 7 frames and 50 GPS fixes in, one command each; the car
    # resends its first set (8 frames) every 0.5 s until the first answer, each resend answered
    summary = next(x for x in ecu_out.splitlines() if "frames in" in x)
    resent = int(summary.split("commands sent ")[1].split(",")[0]) - 1000
    assert f"frames in {7050 + 8 * resent}, out {1000 + resent}; sets answered 1000" in summary, summary
    a, b = _csv(tmp_path / "ext.csv"), _csv(tmp_path / "ref.csv")
    assert len(a["cmd_shaped"]) == len(b["cmd_shaped"])
    assert np.nanmax(np.abs(a["cmd_shaped"] - b["cmd_shaped"])) <= 0.05 + 1e-3  # half a bit (CSV digits)
    assert np.nanmax(b["cmd_shaped"]) > 1000
    # the car's log decodes with the DBC: every message of the sensor set and the answers
    db = cantools.database.load_file(str(DBC_PATH))
    names: dict[str, int] = {}
    with can.BLFReader(str(blf)) as reader:
        for msg in reader:
            m = db.get_message_by_frame_id(msg.arbitration_id)
            m.decode(msg.data)
            names[m.name] = names.get(m.name, 0) + 1
    assert set(names) == set(HIL_MESSAGES)
    n = {"LSC_Command": 1000 + resent, "HIL_Sync": 1000 + resent, "HIL_GpsSpeed": 50 + resent, "IMU_Ax": 1000 + resent}
    assert {k: names[k] for k in n} == n


def test_killing_the_ecu_mid_run_trips_the_watchdog_and_the_run_completes(tmp_path):
    """kill -9 of ``dil ecu`` while the car waits on it: from the first tick without an answer the
    coupling gets its safe command (open) for the rest of the run, the trips are counted in the
    output line, and the maneuver completes (exit 0). In simulated time the coupling holds the safe
    command 10 ms (the next tick) + 25 ms (its transport delay) after the last answer: within the
    50 ms timeout."""
    with PtyBridge() as bridge:
        car_side, ecu_side = bridge.paths
        ecu = _Ecu(_can_yaml(tmp_path / "ecu.yaml", ecu_side, 0.05))
        ecu.wait_for("waiting for sensor sets")
        car = subprocess.Popen([*DIL, "maneuver", "corner_exit_left", "--ecu", "external", "--can",
                                str(_can_yaml(tmp_path / "car.yaml", car_side, 0.05)), "--no-record",
                                "--out", str(tmp_path / "ext.csv")],
                               cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        ecu.wait_for("first sensor set answered")
        # the car held while the ECU is killed, so the kill falls inside the run whatever the
        # machine's speed (a 2 s sleep here was too long on an idle machine: the 1800 sets of the
        # 18 s maneuver were all answered in under 2 s and the kill came after the run)
        car.send_signal(signal.SIGSTOP)
        try:
            ecu.p.send_signal(signal.SIGKILL)
            ecu.p.wait(timeout=60)
        finally:
            car.send_signal(signal.SIGCONT)
        out, err = car.communicate(timeout=RUN_BOUND)
        ecu.end()
    assert car.returncode == 0, err
    line = next(x for x in out.splitlines() if x.startswith("external ECU"))
    trips = int(line.split("watchdog trips ")[1].split()[0])
    d = _csv(tmp_path / "ext.csv")
    ok = np.isfinite(d["faults"])
    t, faults = d["ecu_time"][ok], d["faults"][ok].astype(int)
    cmd, delayed = d["cmd_shaped"][ok], d["cmd_delayed"][ok]
    lost = (faults & COMMAND_LOST) != 0
    # the last stretch is lost to the end: where it starts, the ECU was gone
    k = len(lost) - int(np.argmin(lost[::-1])) if not lost.all() else 0
    assert 0 < k < len(lost) - 10, "the kill fell inside the run"
    assert lost[k:].all() and not lost[k - 1]
    assert (cmd[k:] == 0.0).all()
    assert trips >= len(lost) - k  # counted (and any tick late before the kill)
    # the coupling's command, 25 ms after the tick that found no answer, is the safe one
    later = t >= t[k] + 0.025 + 1e-9
    assert (delayed[later] == 0.0).all()
    assert t[k] - t[k - 1] <= 0.0100001 and t[k] + 0.025 - t[k - 1] < 0.050


def test_dil_ecu_ends_with_the_process_that_started_it(tmp_path):
    """--with-parent: a launcher killed with -9 takes its ``dil ecu`` child with it (dil_app/proc.py)."""
    with PtyBridge() as bridge:
        yaml = _can_yaml(tmp_path / "ecu.yaml", bridge.paths[1], 0.05)
        code = ("import subprocess, sys, time\n"
                f"p = subprocess.Popen({[*DIL, 'ecu', '--can', str(yaml), '--with-parent']!r}, "
                "stdout=subprocess.PIPE, text=True)\n"
                "print(p.pid, flush=True)\n"
                "print(p.stdout.readline(), end='', flush=True)\n"
                "time.sleep(600)\n")
        launcher = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                                    text=True)
        child = int(launcher.stdout.readline())
        assert "waiting for sensor sets" in launcher.stdout.readline()
        launcher.kill()
        launcher.wait(60)
        for _ in range(600):  # the parent watch looks every 0.5 s; the kernel's death signal is at once
            try:
                os.kill(child, 0)
                st = Path(f"/proc/{child}/stat").read_text().rsplit(")", 1)[1].split()[0]
                if st in ("Z", "X"):
                    break
            except (ProcessLookupError, FileNotFoundError):
                break
            time.sleep(0.1)
        else:
            pytest.fail(f"dil ecu (pid {child}) outlived its parent")


@pytest.mark.parametrize("case", ["no_interface", "in_use", "no_command_message", "no_device"])
def test_bad_input_is_one_line_and_exit_2(tmp_path, case):
    with PtyBridge() as bridge:
        held = None
        args = ["ecu"]
        if case == "no_interface":
            args += ["--can", "nosuchbus:0"]
        elif case == "no_device":
            args += ["--can", "serial:/dev/nonexistent_tty"]
        elif case == "in_use":
            from dil_app.ecu.can_link import CanConfig, open_bus

            held = open_bus(CanConfig(interface="serial", channel=bridge.paths[1]))
            args += ["--can", f"serial:{bridge.paths[1]}"]
        else:
            dbc = tmp_path / "no_command.dbc"
            text = DBC_PATH.read_text(encoding="cp1252")
            start = text.index("BO_ 672 LSC_Command")
            end = text.index("BO_ 680")
            text = text[:start] + text[end:]
            text = "\n".join(x for x in text.splitlines() if " 672 " not in x) + "\n"
            dbc.write_text(text, encoding="cp1252")
            y = tmp_path / "can.yaml"
            y.write_text(f"interface: serial\nchannel: {bridge.paths[1]}\ndbc: {dbc.name}\n")
            args += ["--can", str(y)]
        try:
            r = subprocess.run([*DIL, *args], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=RUN_BOUND)
        finally:
            if held is not None:
                from dil_app.ecu.can_link import close_bus

                close_bus(held)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dil: error: "), r.stderr
    expect = {"no_interface": "unknown CAN interface 'nosuchbus'", "in_use": "is in use by another process",
              "no_command_message": "missing message(s) LSC_Command",
              "no_device": "cannot open CAN interface 'serial' channel '/dev/nonexistent_tty'"}[case]
    assert expect in lines[0]
    assert "Traceback" not in r.stderr


def test_dil_drive_with_an_external_ecu_writes_the_hil_section_of_stats_json(tmp_path):
    """``dil drive --ecu external`` in real time (the car never waits; unpaced here): the session
    completes (exit 0), and stats.json has the sync, the counts, the latency histogram and the bus
    load. The first tick usually trips the watchdog (in real time an answer comes at the next tick),
    but not always: a car process preempted between sending the first set and looking for an answer
    finds it there (CI saw 0 trips on a loaded machine), so the counts are checked for consistency."""
    import json

    with PtyBridge() as bridge:
        car_side, ecu_side = bridge.paths
        ecu = _Ecu(_can_yaml(tmp_path / "ecu.yaml", ecu_side, 0.05))
        ecu.wait_for("waiting for sensor sets")
        r = subprocess.run([*DIL, "drive", "--ecu", "external", "--can", f"serial:{car_side}", "--unpaced",
                            "--duration", "3", "--no-viewer", "--no-sound", "--no-wheel", "--record", str(tmp_path)],
                           cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=RUN_BOUND)
        ecu.end()
    assert r.returncode == 0, r.stderr
    assert "external ECU on serial" in r.stdout and "external ECU (real time)" in r.stdout
    st = json.loads(next(tmp_path.glob("drive_*/stats.json")).read_text())["hil"]
    assert st["sync"] == "real time" and st["watchdog_timeout_ms"] == 50.0
    assert st["sets_sent"] == 300 and st["frames_out"] == 7 * 300 + 300 // 20
    h = st["latency"]
    assert sum(h["bins"].values()) == h["count"] == st["commands_received"] + st["late_answers"]
    assert 0 <= st["watchdog_events"] <= st["watchdog_trips"] <= st["sets_sent"]
    assert (st["watchdog_events"] == 0) == (st["watchdog_trips"] == 0)  # a trip starts an event
    assert st["commands_received"] > 0
    assert st["bus_load_percent_1mbit"] > 0
