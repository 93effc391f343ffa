"""Blind comparison: seeded order under neutral names, ratings after each stint, the reveal and its files."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from dil_app.config.vehicle_file import load_vehicle
from dil_app.driver.autopilot import Autopilot, AutopilotParams
from dil_app.errors import DilError
from dil_app.runtime.blind import BlindComparison, parse_rating
from dil_app.runtime.controllers_menu import ControllerMenu
from dil_app.runtime.live import Rate, SelectController
from dil_app.runtime.loop import LiveApp, LiveDriver, Loop
from dil_app.track.course import load_course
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
