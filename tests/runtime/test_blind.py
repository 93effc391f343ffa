"""Blind comparison: seeded order under neutral names, ratings after each stint, the reveal and its files."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from dil_app.config.course_file import load_course
from dil_app.config.vehicle_file import load_vehicle
from dil_app.driver.autopilot import Autopilot, AutopilotParams
from dil_app.driver.live import LiveDriver
from dil_app.errors import DilError
from dil_app.runtime.app import LiveApp
from dil_app.runtime.blind import BlindComparison, parse_rating
from dil_app.runtime.controllers_menu import ControllerMenu
from dil_app.runtime.live import Rate, SelectController
from dil_app.runtime.loop import Loop
from dil_app.vehicle import layout as L
from dil_app.vehicle.pack import Car


def test_the_order_is_seeded_and_the_names_neutral():
    ctrls = ["open (RWD-like)", "locked", "ytdc"]
    a = [s.controller for s in BlindComparison(ctrls, 2, seed=7).stints]
    assert a == [s.controller for s in BlindComparison(ctrls, 2, seed=7).stints]  # same seed, same order
    assert sorted(a) == sorted(ctrls)  # each once
    orders = {tuple(s.controller for s in BlindComparison(ctrls, 2, seed=k).stints) for k in range(30)}
    assert len(orders) >= 4  # the seed does shuffle (6 orders possible)
    assert BlindComparison(ctrls, 2, seed=7).labels == ["A", "B", "C"]  # labels in driving order, not by name


def test_bad_blind_input():
    with pytest.raises(DilError, match="at least two"):
        BlindComparison(["ytdc"], 2)
    with pytest.raises(DilError, match="twice"):
        BlindComparison(["ytdc", "ytdc"], 2)
    with pytest.raises(DilError, match="stint-laps"):
        BlindComparison(["ytdc", "open (RWD-like)"], 0)
    assert parse_rating("4 3, 5 2") == Rate(4, 3, 5, 2)
    for bad in ("4 3 5", "4 3 5 6", "a b c d"):
        with pytest.raises(DilError, match="rating"):
            parse_rating(bad)


class _Recorder:
    """Counts, per lap, the largest coupling command the car got (what each stint really drove)."""

    def __init__(self):
        self.peak = {}

    def begin_lap(self, n, **kw):
        self.n = n
        self.peak[n] = 0.0

    def add(self, outputs, inputs):
        self.peak[self.n] = max(self.peak[self.n], float(outputs[:, L.O_CPL_COMMAND].max()))

    def add_ecu(self, row):
        pass

    def end_lap(self, summary):
        pass


class _Viewer:
    def __init__(self):
        self.asked, self.menus, self.frames = [], [], []

    def publish(self, frame):
        self.frames.append(frame)

    def commands(self):
        return []

    def set_ghost(self, *a):
        pass

    def ask_rating(self, label):
        self.asked.append(label)

    def set_controllers(self, names, current):
        self.menus.append((list(names), current))

    def close(self):
        pass


def test_a_blind_session_runs_the_stints_asks_reveals_and_writes(tmp_path):
    car = Car.from_vehicle(load_vehicle("fs_racecar"))
    course = load_course("acceleration")
    menu = ControllerMenu(car)
    blind = BlindComparison(["open (RWD-like)", "locked"], stint_laps=2, seed=3)
    order = [s.controller for s in blind.stints]
    first = menu.make(order[0])
    pilot = Autopilot(car, course, AutopilotParams())
    rec = _Recorder()
    loop = Loop(car, course, LiveDriver(car, course, pilot), first, block=2, recorder=rec, coupling_name=first.name)
    viewer = _Viewer()
    ratings = [Rate(4, 3, 4, 4), Rate(2, 5, 3, 3)]
    seen_k = []

    def rater():
        # the driver takes a few polls to answer; meanwhile the car must wait (paused)
        if blind.awaiting:
            seen_k.append(loop.k)
            if len(seen_k) % 5 == 0:
                return [SelectController("locked"), ratings.pop(0)]  # a menu pick is ignored in blind mode
        return []

    app = LiveApp(loop, menu=menu, viewer=viewer, blind=blind, command_sources=[rater])
    why = app.run()
    assert why == "blind comparison complete"
    assert viewer.asked == ["A", "B"]
    assert len(set(seen_k[:5])) == 1  # no physics while the rating was asked for
    assert all(names == ["A", "B"] for names, _ in viewer.menus)  # the menu shows neutral names only
    assert {f.controller for f in viewer.frames} <= {"A", "B"} and all(not f.gains for f in viewer.frames)
    # each stint drove its controller: the locked one commanded 5000 MBengt, open 0
    stint_laps = [lap for lap in loop.laps if lap.finished]
    assert [lap.controller for lap in stint_laps] == [order[0]] * 2 + [order[1]] * 2
    for lap in stint_laps:
        assert rec.peak[lap.number] == pytest.approx(5000.0 if lap.controller == "locked" else 0.0)
    text = blind.reveal()
    assert f"A = {order[0]}" in text and f"B = {order[1]}" in text
    blind.write(tmp_path)
    rows = list(csv.DictReader(open(tmp_path / "blind.csv")))
    assert [(r["stint"], r["controller"]) for r in rows] == [("A", order[0])] * 2 + [("B", order[1])] * 2
    assert [r["overall"] for r in rows] == ["4", "4", "3", "3"]  # ratings beside each stint's laps
    assert [float(r["time_s"]) for r in rows] == pytest.approx([lap.time for lap in stint_laps], abs=5e-4)
    doc = json.loads((tmp_path / "blind.json").read_text())
    assert doc["order"] == order and doc["seed"] == 3
    assert doc["stints"][1]["rating"] == {"stability": 2, "turn_in": 5, "predictability": 3, "overall": 3}
    assert doc["stints"][0]["mean_total_s"] == pytest.approx(np.mean([lap.total for lap in stint_laps[:2]]))


def test_wheel_rating_steps_through_the_criteria_within_1_to_5():
    from dil_app.runtime.blind import WheelRating

    w = WheelRating("B")
    assert "[stability 3]" in w.prompt() and "next" in w.prompt()
    for a in ["shift_up", "shift_up", "shift_up", "controller_next"]:  # 3 -> 5 (clipped at 5)
        assert w.press(a) is None
    for a in ["shift_down"] * 4 + ["controller_next", "controller_next"]:  # 3 -> 1 (clipped), then 3 kept
        assert w.press(a) is None
    assert "[overall 3]" in w.prompt() and "done" in w.prompt()
    assert w.press("shift_down") is None
    assert w.press("reset") is None  # other buttons do nothing here
    assert w.press("controller_next") == Rate(5, 1, 3, 2)


def test_a_driver_rates_each_stint_with_the_wheel_s_buttons(tmp_path):
    """A real WheelInput (pygame, posted button events; only the joystick faked) in a blind session:
    the paddles and the controller button give the ratings, the dashboard shows the prompt."""
    import os

    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    from fake_devices import FakeJoystick

    from dil_app.adapters import wheel as W
    from dil_app.driver.human import HumanDriver

    pg = W.init_pygame()
    pg.event.clear()

    pg.event.post(pg.event.Event(pg.JOYDEVICEADDED, device_index=0))
    car = Car.from_vehicle(load_vehicle("fs_racecar"))
    course = load_course("acceleration")
    wheel = W.WheelInput(joystick_factory=lambda i: FakeJoystick(iid=7), car=car)
    assert wheel.connected
    b = wheel.preset.buttons
    press = {"up": b.shift_up.button, "down": b.shift_down.button, "next": b.controller_next.button}
    menu = ControllerMenu(car)
    blind = BlindComparison(["open (RWD-like)", "locked"], stint_laps=1, seed=3)
    first = menu.make(blind.stints[0].controller)
    pilot = Autopilot(car, course, AutopilotParams())
    loop = Loop(car, course, LiveDriver(car, course, pilot, wheel=wheel, human=HumanDriver(car)), first, block=2,
                coupling_name=first.name)
    viewer = _Viewer()
    scripts = [["up", "next", "down", "down", "next", "next", "up", "up", "up", "next"], ["next"] * 4]
    prompts = []

    def buttons():  # the driver's thumbs, one button a poll while a rating is asked for
        if app.wheel_rating is not None and scripts and scripts[0]:
            prompts.append(loop.message)
            pg.event.post(pg.event.Event(pg.JOYBUTTONDOWN, instance_id=7, button=press[scripts[0].pop(0)]))
            if not scripts[0]:
                scripts.pop(0)
        return []

    app = LiveApp(loop, menu=menu, viewer=viewer, blind=blind, command_sources=[buttons])
    try:
        assert app.run() == "blind comparison complete"
    finally:
        wheel.close()
        pg.event.clear()
    assert [s.rating for s in blind.stints] == [Rate(4, 1, 3, 5), Rate(3, 3, 3, 3)]
    assert prompts[0].startswith("rate stint A on the wheel: [stability 3]")
    assert any("[turn-in 2]" in p for p in prompts) and any("rate stint B" in p for p in prompts)
    assert any("rate stint A on the wheel" in f.message for f in viewer.frames)  # on the dashboard
    assert all(not lap.controller.startswith("svc") for lap in loop.laps)  # no menu pick while rating


def test_a_terminal_rating_is_taken_only_for_the_stint_still_waiting_for_it(monkeypatch, capsys):
    import io
    import time

    from dil_app.commands.drive import _TerminalRater

    blind = BlindComparison(["open (RWD-like)", "locked"], stint_laps=1, seed=3)
    rater = _TerminalRater(blind)

    def typed(label, text):  # the driver answers the terminal's prompt for ``label``
        monkeypatch.setattr("sys.stdin", io.StringIO(text))
        rater.ask(label)
        deadline = time.monotonic() + 5.0
        while rater.q.empty() and time.monotonic() < deadline:
            time.sleep(0.01)

    lap = {"number": 1, "time": 5.0, "total": 5.0, "valid": True, "finished": True}
    blind.lap_done(lap)  # stint A done: waits for its rating
    typed("A", "4 3 4 4\n")
    (got,) = rater.drain()
    assert got == Rate(4, 3, 4, 4)
    blind.rate(got)  # stint B is driven now
    blind.lap_done(lap)  # and done: waits
    typed("B", "5 5 5 5\n")  # the terminal's answer is queued...
    blind.rate(Rate(2, 2, 2, 2))  # ...but the browser's rating came first
    assert rater.drain() == []  # the late one is dropped, not kept for anything else
    assert "rating typed for stint B came after it was rated: ignored" in capsys.readouterr().out
    assert [s.rating for s in blind.stints] == [Rate(4, 3, 4, 4), Rate(2, 2, 2, 2)]
