"""Recorded laps replayed in the view: the clock, the scrub, the ghost aligned by distance (issue 17)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dil_app.analysis.compare import LapTrace
from dil_app.analysis.replay_view import NO_GHOST, ReplayClock, ReplayPlayer
from dil_app.config.course_file import load_course
from dil_app.errors import DilError
from dil_app.vehicle import layout as L


def _lap(name: str, s_of_t, t_end: float, course=None, dt: float = 0.01, lap_time: float | None = None,
         offset: float = 0.0) -> LapTrace:
    """A lap along the course's centre line (or the x axis) at distance ``s_of_t(t)`` [m]."""
    t = np.arange(1, int(round(t_end / dt)) + 1) * dt  # as recorded: the first sample after 0
    s = s_of_t(t - t[0])
    if course is not None:
        x, y, yaw = course.pose(s)
        x, y = x - offset * np.sin(yaw), y + offset * np.cos(yaw)
    else:
        x, y, yaw = s, np.full_like(s, offset), np.zeros_like(s)
    ch = {name: np.zeros_like(t) for name, _u in L.output_columns()}
    ch.update(time=t, x=x, y=y, yaw=yaw, speed=np.gradient(s, t))
    meta = {"label": name, "lap": {"number": 1, "time": lap_time if lap_time is not None else t_end, "valid": True},
            "coupling": {"type": "ecu", "controller": "ytdc"}}
    return LapTrace(path=Path(f"{name}.mf4"), meta=meta, t=t, channels=ch, ecu_t=t[::10].copy(),
                    ecu={"yaw_ref": np.arange(len(t[::10]), dtype=float)})


def test_the_clock_is_a_function_of_wall_time_speed_pause_and_seek():
    c = ReplayClock(0.0, 10.0)
    assert c.at(100.0) == 0.0 and not c.playing  # starts paused at the start
    c.play(100.0)
    assert c.at(102.5) == pytest.approx(2.5)
    c.set_speed(102.5, 4.0)
    assert c.at(103.0) == pytest.approx(4.5)  # 2.5 s + 0.5 s wall x 4
    c.pause(103.0)
    assert c.at(200.0) == pytest.approx(4.5)  # paused: the wall clock runs on, the replay does not
    c.seek(200.0, 8.0)
    assert c.at(300.0) == 8.0 and not c.playing  # a scrub keeps it paused
    c.set_speed(300.0, 0.25)
    c.play(300.0)
    assert c.at(304.0) == pytest.approx(9.0)
    assert c.at(1000.0) == 10.0 and c.ended(1000.0)  # clamped at the end
    c.play(1000.0)  # at the end, play starts over
    assert c.at(1000.0) == 0.0 and c.at(1004.0) == pytest.approx(1.0)
    c.seek(1004.0, -5.0)
    assert c.at(1004.0) == 0.0  # clamped at the start
    for bad in (0.0, 0.1, 8.0, math.nan):
        with pytest.raises(DilError, match="speed"):
            c.set_speed(0.0, bad)


def test_frames_follow_the_recorded_samples_and_the_scrub_moves_the_car():
    lap = _lap("a", lambda t: 10.0 * t, 5.0)  # 10 m/s along x for 5 s
    p = ReplayPlayer([lap])
    f = p.frame(0.0)
    assert f.paused and f.t == 0.0 and f.out[L.O_X] == pytest.approx(lap.channels["x"][0])
    p.clock.play(0.0)
    f = p.frame(1.234)
    i = 123  # the sample at or before 1.234 s into the lap
    assert f.t == pytest.approx(1.23) and f.out[L.O_X] == pytest.approx(lap.channels["x"][i])
    assert f.lap.current_s == pytest.approx(1.23) and f.lap.distance_m == pytest.approx(12.3)
    assert f.ecu["yaw_ref"] == 12.0  # the ECU row at or before (10 ms model, 100 ms ECU here)
    assert not f.paused and f.ghost is None and math.isnan(f.lap.delta_s)
    p.seek_time(2.0, 4.0)  # scrub by time ...
    assert p.frame(2.0).out[L.O_X] == pytest.approx(lap.channels["x"][400])
    p.seek_distance(3.0, 25.0)  # ... and by distance: 25 m is 2.5 s into the lap
    f = p.frame(3.0)
    assert f.t == pytest.approx(2.5, abs=0.011) and f.lap.distance_m == pytest.approx(25.0, abs=0.11)
    f = p.frame(100.0)  # played to the end: stopped there
    assert f.paused and f.t == pytest.approx(lap.t[-1] - lap.t[0])


def test_the_ghost_is_where_its_lap_was_at_the_lead_distance_and_the_delta_is_its_time_minus_the_leads():
    course = load_course("autocross_2007")
    lead = _lap("lead", lambda t: 12.0 * t, 20.0, course)  # 12 m/s
    ghost = _lap("ghost", lambda t: 10.0 * t, 24.0, course, offset=1.0)  # 10 m/s, 1 m left of the line
    p = ReplayPlayer([lead, ghost], course)
    assert p.ghost_names == ["ghost", NO_GHOST]
    p.seek_time(0.0, 10.0)  # the lead at 120 m; the ghost passed 120 m at 12 s
    f = p.frame(0.0)
    assert f.lap.distance_m == pytest.approx(120.0, abs=0.2)
    x, y, yaw = course.pose(float(p.lead.s[p.lead.index(10.0)]))
    gx, gy, gyaw = f.ghost
    assert math.hypot(gx - (x - np.sin(yaw)), gy - (y + np.cos(yaw))) < 0.05  # at the same s, 1 m to the left
    assert f.lap.delta_s == pytest.approx(2.0, abs=0.02)  # 12 s - 10 s: the ghost is 2 s behind
    assert f.lap.delta_label == "ghost - lead" and f.lap.best_s == 24.0 and f.lap.last_s == 20.0
    p.select_ghost(NO_GHOST)
    f = p.frame(0.0)
    assert f.ghost is None and math.isnan(f.lap.delta_s)
    p.select_ghost("ghost")
    assert p.frame(0.0).ghost is not None
    with pytest.raises(DilError, match="no lap 'nope'"):
        p.select_ghost("nope")


def test_a_ghost_shorter_than_the_lead_is_hidden_beyond_its_end_and_labels_stay_distinct():
    lead = _lap("x", lambda t: 10.0 * t, 5.0)
    short = _lap("x", lambda t: 10.0 * t, 2.0, offset=2.0)  # the same label, 20 m long
    p = ReplayPlayer([lead, short])
    assert p.ghost_names == ["x #2", NO_GHOST]
    p.seek_time(0.0, 1.0)
    g = p.frame(0.0).ghost
    assert g is not None and g[1] == 2.0 and g[0] == pytest.approx(p.frame(0.0).out[L.O_X], abs=1e-6)
    p.seek_time(0.0, 3.0)  # 30 m: the ghost never got there
    f = p.frame(0.0)
    assert f.ghost is None and math.isnan(f.lap.delta_s)
