"""Flying laps on a closed course (issue 18's closed-course launch): one standing start, then laps
that go on from the state the last one crossed the line in, timed line to line; the compiled block
loop against ``Loop.tick`` for such a session; the recording of a flying lap and its replay.

The course is a small closed oval (174 m, road 3 m, as tests/runtime/test_fastloop.py's).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from dil_app.config.ecu_calibration import load_ecu
from dil_app.driver.autopilot import Autopilot, AutopilotParams
from dil_app.ecu.ecu import EcuConfig
from dil_app.record.recorder import Recorder, run_metadata
from dil_app.record.recording import read_lap
from dil_app.runtime.loop import Loop
from dil_app.runtime.replay import compare_outputs, replay, time_lap
from dil_app.runtime.session import lap_timeout, launch_mode, learning_session
from dil_app.track.course import Course, Segment
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import FixedCoupling


def _oval() -> Course:
    return Course([Segment("straight", 40.0), Segment("turn_left", 15 * math.pi, 15.0, 180.0),
                   Segment("straight", 40.0), Segment("turn_left", 15 * math.pi, 15.0, 180.0)],
                  name="oval", closed=True, start_s=0.3, sectors=(60.0, 120.0), road_width=3.0)


@pytest.fixture(scope="module")
def oval():
    return _oval()


def _crossing(course: Course, rows: np.ndarray, s_hint: float | None = None) -> float:
    """[s] When the rows (10 ms apart) cross the start line going forward, interpolated linearly
    between the two rows either side (as the lap timer does), from the positions alone."""
    prev = None
    for row in rows:
        s, _ = course.project(float(row[L.O_X]), float(row[L.O_Y]), s_hint)
        s_hint = s
        s = float(s) % course.length
        if prev is not None:
            (t0, s0), t1 = prev, float(row[L.O_TIME])
            s1 = s if s >= s0 - course.length / 2 else s + course.length
            line = course.start_s if course.start_s > s0 else course.start_s + course.length
            if s0 < line <= s1:
                return t0 + (line - s0) / (s1 - s0) * (t1 - t0)
        prev = (float(row[L.O_TIME]), s)
    return math.nan


def test_flying_laps_go_on_at_speed_and_are_timed_line_to_line(car, oval):
    laps, _ = learning_session(car, oval, 3)
    assert [x.launch for x in laps] == ["standing", "flying", "flying"]
    assert all(x.finished and x.reason == "finished" for x in laps)
    first, second, third = laps
    assert first.outputs[0, L.O_SPEED] < 0.1  # lap 1: from rest
    for before, lap in ((first, second), (second, third)):
        # the lap goes on from the row the last one ended with: the car's time continues by one
        # 10 ms block, at the speed the car crossed the line with
        assert lap.outputs[0, L.O_TIME] == pytest.approx(before.outputs[-1, L.O_TIME] + 0.01, abs=1e-9)
        assert before.outputs[-1, L.O_SPEED] > 8.0
        assert abs(lap.outputs[0, L.O_SPEED] - before.outputs[-1, L.O_SPEED]) < 0.5
    # line to line: each flying lap's time is the interval between the two crossings of the start
    # line, found here from the car's positions alone
    rows = np.vstack([x.outputs for x in laps])
    t = rows[:, L.O_TIME]
    starts = [_crossing(oval, rows[(t > a - 0.05) & (t < b + 0.05)]) for a, b in
              ((first.outputs[-1, L.O_TIME] - 1.0, first.outputs[-1, L.O_TIME] + 0.02),
               (second.outputs[-1, L.O_TIME] - 1.0, second.outputs[-1, L.O_TIME] + 0.02),
               (third.outputs[-1, L.O_TIME] - 1.0, third.outputs[-1, L.O_TIME] + 0.02))]
    assert second.time == pytest.approx(starts[1] - starts[0], abs=1e-6)
    assert third.time == pytest.approx(starts[2] - starts[1], abs=1e-6)
    assert sum(second.sectors) == pytest.approx(second.time, abs=1e-9) and len(second.sectors) == 3


def test_flying_laps_beat_the_standing_lap_on_an_unchanged_driver(car, oval):
    """With the learning switched off (learn rate 0) the driver is the same every lap: the standing
    laps are the same lap to the bit, and a flying lap is faster than them by the launch."""
    params = AutopilotParams(learn_rate=0.0)
    flying, pilot = learning_session(car, oval, 3, params=params)
    standing, _ = learning_session(car, oval, 3, params=params, standing=True)
    assert np.all(pilot.grip == params.grip_start)  # nothing learned
    assert [x.launch for x in standing] == ["standing"] * 3
    assert standing[0].time == standing[1].time == standing[2].time  # the same run from rest
    assert flying[0].time == standing[0].time  # lap 1 is the same standing start
    assert flying[1].time < flying[0].time - 0.3 and flying[2].time < flying[0].time - 0.3
    assert flying[1].time == pytest.approx(flying[2].time, abs=0.05)  # a steady state, at speed


@pytest.mark.parametrize("name", ["eufs_small_track", "fsds_training"])
def test_the_line_heading_is_whole_across_a_closed_courses_seam(car, name):
    """The heading the autopilot steers to, smoothed over +-2 m, stays the line's own at s = 0, the
    seam a flying lap crosses at speed (it was 120 and 30 deg off on the two grid points either side)."""
    from dil_app.config.course_file import load_course

    course = load_course(name)
    assert course.closed
    for line in ("band", "min-curvature"):
        p = Autopilot(car, course, AutopilotParams(line=line))
        raw = np.arctan2(np.gradient(p.line_y), np.gradient(p.line_x))
        err = np.degrees(np.abs((p.line_heading - raw + math.pi) % (2 * math.pi) - math.pi))
        assert err[:4].max() < 2.0 and err[-4:].max() < 2.0, (line, err[:4], err[-4:])


def test_flying_laps_cross_the_seam_on_their_line(car, oval):
    """At speed across s = 0 (0.3 m before the line) the car stays on its line: no cone, no wheel off."""
    laps, _ = learning_session(car, oval, 3, params=AutopilotParams(learn_rate=0.0))
    assert [(x.launch, x.cones, x.off_road_s) for x in laps[1:]] == [("flying", 0, 0.0)] * 2


def test_a_lap_that_does_not_reach_the_line_is_followed_by_a_standing_start(car, oval):
    """Believing far more grip than the tires have, the autopilot spins or times out; the lap
    after such a lap starts from rest on the line, the lap after a finished one is flying."""
    params = AutopilotParams(grip_start=2.4, grip_max=2.5, learn_rate=0.3)
    laps, _ = learning_session(car, oval, 8, params=params)
    assert laps[0].launch == "standing"
    for before, lap in zip(laps, laps[1:]):
        assert lap.launch == ("flying" if before.finished else "standing"), (before.reason, lap.launch)
        if lap.launch == "standing":
            assert lap.outputs[0, L.O_SPEED] < 0.1 and lap.outputs[0, L.O_TIME] < 0.05
    assert any(not x.finished for x in laps[:-1])  # a lap that did not finish, and the next one
    assert any(x.launch == "flying" for x in laps)


def test_open_courses_stay_standing_and_a_flying_lap_needs_a_closed_course(car, accel):
    a, _ = learning_session(car, accel, 2, FixedCoupling(1000.0))
    b, _ = learning_session(car, accel, 2, FixedCoupling(1000.0), standing=True)
    assert [x.launch for x in a] == ["standing", "standing"]
    for x, y in zip(a, b):
        assert np.array_equal(x.outputs, y.outputs) and x.time == y.time
    assert launch_mode(accel) == launch_mode(accel, standing=True) == "standing laps"
    assert launch_mode(_oval()) == "flying laps" and launch_mode(_oval(), standing=True) == "standing laps"
    loop = Loop(car, accel, Autopilot(car, accel), FixedCoupling(0.0))
    lap = loop.run_lap(lap_timeout(accel), 1)
    assert lap.finished and not loop.can_fly()
    with pytest.raises(ValueError, match="closed course"):
        loop.continue_lap(2)


def test_a_coupling_switch_between_laps_is_made_in_the_flying_lap(car, oval):
    """Asked for between a lap and the flying one after it, the switch is made at the flying lap's
    first ECU tick (the new source powered up there), as within a lap."""
    loop = Loop(car, oval, Autopilot(car, oval), FixedCoupling(0.0), coupling_name="fixed 0")
    first = loop.run_lap(lap_timeout(oval), 1)
    assert first.finished and first.outputs[:, L.O_CPL_COMMAND].max() == 0.0
    loop.switch_coupling(FixedCoupling(3000.0), "fixed 3000")
    lap = loop.run_lap(lap_timeout(oval), 2, flying=True)
    assert lap.launch == "flying" and lap.controller == "fixed 3000"
    assert np.all(lap.outputs[:, L.O_CPL_COMMAND] == 3000.0)


# ----------------------------------------------------------------------------- both paths
def _session(car, course, laps, compiled, controller=None, recorder=None):
    """A flying session on one loop, every lap's result and what the driver learned after it."""
    pilot = Autopilot(car, course, AutopilotParams())
    coupling = load_ecu(car, EcuConfig(controller=controller, seed=3)) if controller else FixedCoupling(0.0)
    loop = Loop(car, course, pilot, coupling, block=10, ecu_steps=10, recorder=recorder)
    loop.allow_compiled = compiled
    out = []
    try:
        for n in range(1, laps + 1):
            lap = loop.run_lap(lap_timeout(course), n, flying=loop.can_fly())
            pilot.learn(finished=lap.finished)
            out.append((lap, pilot.grip.copy(), loop.k, float(loop.S[L.S_TIME])))
    finally:
        coupling.close()
    return out


@pytest.mark.parametrize("controller", [None, "ytdc"])
def test_a_flying_session_is_bit_for_bit_on_both_paths(car, oval, controller, monkeypatch):
    """The compiled block loop (with the ECU's compiled tick inside) and Loop.tick give the same
    flying laps: outputs, ECU rows, times, what was learned. With YTDC the ECU's clock runs on
    through the crossings (it raises on a tick earlier than its last)."""
    from dil_app.runtime import fastloop

    calls = []
    orig = fastloop.run
    monkeypatch.setattr(fastloop, "run", lambda loop, n: calls.append(loop.launch) or orig(loop, n))
    ref = _session(car, oval, 3, compiled=False, controller=controller)
    assert calls == []
    got = _session(car, oval, 3, compiled=True, controller=controller)
    assert "flying" in calls  # the flying laps did run in the kernel
    for (a, ga, ka, ta), (b, gb, kb, tb) in zip(ref, got):
        assert (a.launch, a.time, a.sectors, a.cones, a.valid, a.reason, a.off_road_s, a.max_beta) == \
               (b.launch, b.time, b.sectors, b.cones, b.valid, b.reason, b.off_road_s, b.max_beta)
        assert np.array_equal(a.outputs, b.outputs)
        assert (a.ecu is None) == (b.ecu is None) and (a.ecu is None or np.array_equal(a.ecu, b.ecu))
        assert np.array_equal(ga, gb) and (ka, ta) == (kb, tb)
    assert [x[0].launch for x in got] == ["standing", "flying", "flying"]
    if controller:
        lap2 = got[1][0]
        ecu_t = lap2.ecu[:, 0]
        assert np.all(np.diff(ecu_t) > 0) and ecu_t[0] > 10.0  # the ECU's time went on, never back
        assert lap2.outputs[:, L.O_CPL_COMMAND].max() > 0.0


# ----------------------------------------------------------------------------- recording and replay
@pytest.fixture(scope="module")
def recorded(tmp_path_factory, car):
    """Two laps of the oval recorded, the coupling under YTDC (seed 4): lap 2 is flying."""
    course = _oval()
    ecu = load_ecu(car, EcuConfig(controller="ytdc", seed=4))
    folder = tmp_path_factory.mktemp("flying")
    rec = Recorder(folder, run_metadata(car=car, course=course, coupling=ecu, driver="autopilot", kind="session",
                                        extra={"laps": launch_mode(course)}))
    try:
        laps, _ = learning_session(car, course, 2, ecu, recorder=rec)
    finally:
        rec.close()
        ecu.close()
    assert [x.launch for x in laps] == ["standing", "flying"]
    return course, laps, [read_lap(p) for p in sorted(folder.glob("lap_*.mf4"))]


def test_a_recorded_flying_lap_keeps_the_state_it_started_from(recorded):
    _course, laps, (one, two) = recorded
    assert (one.meta["launch"], two.meta["launch"]) == ("standing", "flying")
    assert two.meta["laps"] == "flying laps" and two.meta["tick_first_rows"] == 0
    S0 = np.array(two.summary["initial_state"])
    assert S0[L.S_U] > 8.0 and S0[L.S_TIME] > 10.0  # at speed, the car's time going on
    assert two.t[0] == pytest.approx(S0[L.S_TIME] + 0.001, abs=1e-9)
    assert two.meta["timer_start_t"] < two.t[0]  # the line was crossed in the block before
    assert two.meta["time"] == laps[1].time


def test_replaying_a_flying_lap_starts_from_its_state_and_reproduces_it(recorded, car):
    course, laps, (_one, two) = recorded
    r = replay(two, car)  # open loop: the recorded inputs from the recorded initial state
    assert r.complete
    assert two.reproduced_by(r.outputs, r.inputs)  # bit for bit
    timed = time_lap(course, car, r.outputs, start=two.meta["timer_start_t"])
    assert timed.finished and timed.time == pytest.approx(laps[1].time, abs=1e-9)
    # from rest on the start pose instead, the same inputs make another lap entirely
    wrong = replace(two, meta={**two.meta, "lap": {k: v for k, v in two.summary.items()
                                                   if k not in ("initial_state", "start")}})
    other = replay(wrong, car)
    assert not compare_outputs(two.outputs(), two.as_recorded(other.outputs))["identical"]


def test_a_flying_lap_timed_without_its_start_is_not_a_lap(recorded, car):
    """Its rows begin past the line: a timer that waits for the line sees only its end."""
    course, _laps, (_one, two) = recorded
    assert not time_lap(course, car, two.outputs()).finished


def test_dil_replay_of_a_flying_lap_is_bit_for_bit(recorded, capsys):
    from dil_app.cli import main

    _course, laps, (_one, two) = recorded
    assert main(["replay", str(two.path)]) == 0
    out = capsys.readouterr().out
    assert "bit for bit" in out and "flying" in out
    assert main(["replay", str(two.path), "--closed-loop"]) == 0  # the rebuilt ECU powers up: says so
    out = capsys.readouterr().out
    assert "flying lap" in out and "powers up" in out


# ----------------------------------------------------------------------------- the commands
def test_standing_laps_is_an_option_of_autopilot_and_evaluate_driver():
    import argparse

    from dil_app.commands import autopilot, evaluate_driver

    for mod in (autopilot, evaluate_driver):
        p = argparse.ArgumentParser()
        mod.add_arguments(p)
        assert p.parse_args([]).standing_laps is False
        assert p.parse_args(["--standing-laps"]).standing_laps is True


@pytest.mark.slow  # two sessions of two laps of the 150 m EUFS course, recorded
def test_dil_autopilot_on_a_closed_course_says_flying_or_standing(tmp_path, capsys):
    from dil_app.cli import main

    for extra, mode in (([], "flying laps"), (["--standing-laps"], "standing laps")):
        rec = tmp_path / mode.split()[0]
        assert main(["autopilot", "--track", "eufs_small_track", "--laps", "2", "--record", str(rec), *extra]) == 0
        out = capsys.readouterr().out.splitlines()
        assert f", {mode}, " in out[0], out[0]
        laps = [read_lap(p) for p in sorted(rec.glob("*/lap_*.mf4"))]
        assert [x.meta["laps"] for x in laps] == [mode, mode]
        launches = [x.meta["launch"] for x in laps]
        assert launches == (["standing", "flying"] if mode == "flying laps" else ["standing", "standing"])
        v0 = laps[1].summary["start"]["speed"]
        assert (v0 > 5.0) if mode == "flying laps" else (v0 == 0.0)
        assert ("from rest" in out[1]) == (mode == "flying laps") and "from rest" not in out[2]
