"""`dil drive`: who drives (autopilot, person, keys), an unplugged wheel, the command, Ctrl-C, bad input."""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from dil_app.driver.autopilot import Autopilot, AutopilotParams
from dil_app.driver.controls import HumanControls
from dil_app.driver.human import HumanDriver
from dil_app.driver.live import LiveDriver
from dil_app.runtime.app import LiveApp
from dil_app.runtime.controllers_menu import ControllerMenu
from dil_app.runtime.live import KeyDrive, SelectController, SetGain
from dil_app.runtime.loop import Loop
from dil_app.vehicle import layout as L

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "SDL_VIDEODRIVER": "dummy", "SDL_AUDIODRIVER": "dummy", "PYTHONUNBUFFERED": "1"}


class FakeWheel:
    """A WheelInput stand-in: the test sets what the wheel reads (``hc``) between blocks."""

    def __init__(self, hc: HumanControls):
        self.hc = hc
        self.polls = 0

    def poll(self, t=None):
        self.polls += 1
        hc = self.hc
        if hc.actions:  # edge-triggered, as the real one: an action is reported once
            self.hc = replace(hc, actions=())
        return hc

    def close(self):
        pass


PLUGGED = HumanControls(connected=True, active=True, steer=0.0, throttle=0.6, brake=0.0, clutch=0.0,
                        has_clutch=False, actions=(), device="Fake wheel (preset test)")


def _live(car, course, wheel=None, idle_s=8.0):
    pilot = Autopilot(car, course, AutopilotParams())
    driver = LiveDriver(car, course, pilot, wheel=wheel, human=HumanDriver(car), idle_s=idle_s)
    loop = Loop(car, course, driver, ControllerMenu(car).make("open"), block=2, coupling_name="open (RWD-like)",
                stop_spun=False)
    loop.begin_lap(1)
    return loop, driver


def _run(loop, seconds, wheel=None, script=None):
    rows = []
    end = loop.k + int(round(seconds / loop.dt))
    while loop.k < end:
        if script is not None:
            script(loop)
        loop.tick()
        rows.append(loop.out.copy())
    return np.array(rows)


def test_an_unplugged_wheel_stops_the_car_under_control_and_the_session_resumes_on_replug(car, accel):
    wheel = FakeWheel(PLUGGED)
    loop, driver = _live(car, accel, wheel)
    a = _run(loop, 3.0)  # the person drives off
    assert driver.mode == "wheel" and driver.name.startswith("wheel: Fake wheel")
    v0 = a[-1, L.O_SPEED]
    assert v0 > 10.0
    wheel.hc = replace(PLUGGED, connected=False, active=False, throttle=0.0, device="")
    b = _run(loop, 6.0)
    # a controlled stop: no throttle, brakes on, the car slows steadily to a standstill, straight
    assert driver.mode == "wheel"  # nobody else takes the car: it waits for its driver
    assert driver.message == "wheel unplugged: stopping"
    assert np.all(b[:, L.O_THROTTLE] == 0.0)
    assert b[-1, L.O_SPEED] < 0.3
    assert np.abs(b[:, L.O_AX]).max() < 9.0  # no lock-up or crash (0.5 g stop, some transient)
    assert np.abs(b[:, L.O_BETA]).max() < 0.05
    assert np.all(np.diff(b[:, L.O_SPEED]) < 0.05)  # it only slows down
    t_stop = b[int(np.argmax(b[:, L.O_SPEED] < 0.3)), L.O_TIME] - a[-1, L.O_TIME]
    assert 1.5 < t_stop < 6.0  # ~ v / 4.9 m/s^2 plus the brake ramp
    # re-plugged: the person has the car again and drives off
    wheel.hc = PLUGGED
    c = _run(loop, 3.0)
    assert driver.message == "" and driver.mode == "wheel"
    assert c[-1, L.O_SPEED] > 8.0
    assert loop.in_lap  # the same session, the same lap


def test_nobody_at_the_controls_means_the_autopilot_drives_and_a_person_takes_over(car, accel):
    idle = replace(PLUGGED, active=False, throttle=0.0)
    wheel = FakeWheel(idle)
    loop, driver = _live(car, accel, wheel, idle_s=1.0)
    a = _run(loop, 2.0)
    assert driver.mode == "autopilot" and a[-1, L.O_SPEED] > 5.0  # a fresh machine shows the car driving
    wheel.hc = replace(PLUGGED, throttle=0.0, brake=0.5)  # someone grabs the wheel and brakes
    b = _run(loop, 1.0)
    assert driver.mode == "wheel" and b[-1, L.O_SPEED] < a[-1, L.O_SPEED]
    assert b[-1, L.O_GEAR] >= 1  # taken over in gear, not dropped to neutral
    wheel.hc = idle  # let go: after idle_s the autopilot has it again
    _run(loop, 1.5)
    assert driver.mode == "autopilot"


def test_the_autopilot_learns_from_its_own_excursions_in_dil_drive_not_a_persons(car, accel):
    wheel = FakeWheel(replace(PLUGGED, active=False, throttle=0.0))
    loop, driver = _live(car, accel, wheel, idle_s=1.0)
    _run(loop, 1.0)
    pilot = driver.autopilot
    assert driver.mode == "autopilot" and not pilot.obs.off_road.any()
    loop.driver.note_off_road()  # what the loop calls when a wheel leaves the road or a cone is hit
    b = min(int(pilot.s / pilot.params.bin_length), pilot.nbins - 1)
    assert pilot.obs.off_road[b] and pilot.obs.off_road.sum() == 1
    wheel.hc = replace(PLUGGED, throttle=0.3)  # a person drives: their excursions are theirs
    _run(loop, 0.5)
    assert driver.mode == "wheel"
    pilot.obs.off_road[:] = False
    loop.driver.note_off_road()
    assert not pilot.obs.off_road.any()


def test_keyboard_driving_and_live_commands_through_the_app(car, accel):
    loop, driver = _live(car, accel)  # no wheel: keys or autopilot
    menu = ControllerMenu(car)
    queue = []
    app = LiveApp(loop, menu=menu, controller="open (RWD-like)", command_sources=[lambda: [queue.pop(0)] if queue
                                                                                   else []])
    queue.extend([KeyDrive(steer=0.0, throttle=1.0, brake=0.0), SelectController("locked")])
    app.run(duration=2.0)
    assert driver.mode == "keyboard" and driver.name == "keyboard"
    assert loop.coupling_name == "locked" and loop.out[L.O_CPL_COMMAND] == pytest.approx(5000.0)
    assert loop.out[L.O_THROTTLE] > 0.9
    queue.append(SetGain("locked.stiffness", 2000.0))
    app.run(duration=3.0)
    assert loop.out[L.O_CPL_COMMAND] == pytest.approx(2000.0)
    assert app.frame().gains == {"locked.stiffness": 2000.0}


class _BrokenViewer:
    def __init__(self):
        self.frames = 0

    def publish(self, frame):
        self.frames += 1
        if self.frames == 5:
            raise ConnectionResetError("browser went away")

    def commands(self):
        return []

    def set_ghost(self, *a):
        pass

    def close(self):
        pass


def test_an_adapter_failing_never_ends_the_session(car, accel):
    loop, _ = _live(car, accel)
    viewer = _BrokenViewer()
    msgs = []
    app = LiveApp(loop, viewer=viewer, on_message=msgs.append)
    why = app.run(duration=3.0)
    assert why == "duration" and loop.k == 3000
    assert viewer.frames == 5 and app.viewer is None
    assert any("viewer off" in m for m in msgs)


# ----------------------------------------------------------------------------- the command
def _dil(*args, **kw):
    return subprocess.run([sys.executable, "-m", "dil_app.cli", *args], cwd=ROOT, env=ENV, capture_output=True,
                          text=True, timeout=300, **kw)


@pytest.mark.slow
def test_dil_drive_unpaced_completes_a_lap_and_writes_stats(tmp_path):
    r = _dil("drive", "--unpaced", "--laps", "1", "--no-viewer", "--no-sound", "--no-wheel", "--record", str(tmp_path))
    assert r.returncode == 0, r.stderr
    (folder,) = tmp_path.iterdir()
    stats = json.loads((folder / "stats.json").read_text())
    assert stats["laps_completed"] == 1 and stats["ended"] == "laps"
    assert stats["late_steps"] == 0 and stats["paced"] is False
    lap = stats["best_lap"]
    assert lap["finished"] and lap["valid"] and 60.0 < lap["time"] < 90.0  # the 2007 autocross
    rows = list(csv.DictReader(open(folder / "laps.csv")))
    assert len(rows) == 1 and rows[0]["finished"] == "True" and rows[0]["driver"] == "autopilot"
    assert (folder / "lap_01.mf4").exists()
    assert "steps late 0" in r.stdout


@pytest.mark.parametrize("sig, name, extra", [
    (signal.SIGINT, "Ctrl-C", ["--no-wheel"]),
    # with the wheel adapter up: SDL would turn SIGTERM into a quit event nobody reads
    (signal.SIGTERM, "SIGTERM", []),
    (signal.SIGHUP, "SIGHUP", ["--no-wheel"]),  # the terminal gone
])
@pytest.mark.slow
def test_ctrl_c_or_sigterm_ends_cleanly_and_keeps_the_completed_laps(tmp_path, sig, name, extra):
    p = subprocess.Popen([sys.executable, "-m", "dil_app.cli", "drive", "--unpaced", "--track", "acceleration",
                          "--no-viewer", "--no-sound", *extra, "--record", str(tmp_path)],
                         cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 240
        laps_csv = None
        while time.monotonic() < deadline:
            found = list(tmp_path.glob("*/laps.csv"))
            if found and len(found[0].read_text().splitlines()) >= 3:  # header + 2 laps
                laps_csv = found[0]
                break
            assert p.poll() is None, p.communicate()
            time.sleep(0.2)
        assert laps_csv is not None, "no laps in time"
        p.send_signal(sig)
        out, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, err
    assert "Traceback" not in err
    folder = laps_csv.parent
    stats = json.loads((folder / "stats.json").read_text())
    assert stats["ended"] == f"interrupted ({name})"
    done = stats["laps_completed"]
    assert done >= 2
    rows = list(csv.DictReader(open(laps_csv)))
    assert sum(r["finished"] == "True" for r in rows) == done
    assert rows[-1]["reason"] in ("interrupted", "finished")
    for n in range(1, done + 1):  # every completed lap's recording closed and kept
        assert (folder / f"lap_{n:02d}.mf4").exists()
    assert "session ended: interrupted" in out


@pytest.mark.parametrize("args, words", [
    (("--preset", "nosuch", "--no-viewer", "--no-sound"), "preset"),
    (("--track", "no_such_course", "--no-viewer", "--no-sound", "--no-wheel"), "no_such_course"),
    (("--vehicle", "no_such_car", "--no-viewer", "--no-sound", "--no-wheel"), "no_such_car"),
    (("--controller", "bogus", "--no-viewer", "--no-sound", "--no-wheel"), "bogus"),
    (("--blind", "ytdc", "--no-viewer", "--no-sound", "--no-wheel"), "--blind"),
])
def test_bad_input_is_one_line_and_exit_2(args, words, tmp_path):
    r = _dil("drive", *args, "--record", str(tmp_path))
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and "Traceback" not in r.stderr
    assert not list(tmp_path.iterdir())  # nothing started, nothing written


def test_a_port_in_use_is_one_line_and_exit_2(tmp_path):
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.bind(("127.0.0.1", 0))
    s.listen(1)
    port = s.getsockname()[1]
    try:
        r = _dil("drive", "--port", str(port), "--no-sound", "--no-wheel", "--record", str(tmp_path))
    finally:
        s.close()
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and str(port) in lines[0]


def test_wheel_buttons_pause_resume_reset_and_switch_controller(car, accel):
    wheel = FakeWheel(replace(PLUGGED, actions=("controller_next",)))
    loop, driver = _live(car, accel, wheel)
    menu = ControllerMenu(car)
    app = LiveApp(loop, menu=menu, controller="open (RWD-like)")
    app.run(duration=0.5)
    assert app.controller == menu.names[1] and loop.coupling_name == menu.names[1]  # the next entry
    wheel.hc = replace(PLUGGED, actions=("pause",))
    polls = []
    app.run(stop=lambda: polls.append(loop.k) or len(polls) > 20)  # paused: no physics, commands still read
    assert loop.paused and len(set(polls[-10:])) == 1  # (the press reaches the loop within 10 ms)
    wheel.hc = replace(PLUGGED, actions=("pause",))  # the same button resumes
    k0 = loop.k
    app.run(duration=(loop.k + 500) * loop.dt)
    assert not loop.paused and loop.k > k0
    x_before = loop.out[L.O_X]
    wheel.hc = replace(PLUGGED, actions=("reset",))
    lap = loop.lap_number
    app.run(duration=(loop.k + 40) * loop.dt)  # (duration counts from the session start)
    assert loop.lap_number == lap + 1 and loop.laps[-1].reason == "reset"  # back on the start line
    assert loop.out[L.O_X] < x_before
