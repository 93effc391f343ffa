"""Course geometry (tracks/*.yaml) and lap timing."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dil_app.config.course_file import load_course
from dil_app.errors import ConfigError
from dil_app.track import LapTimer
from dil_app.track.course import Course, Segment

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def ax():
    return load_course("autocross_2007")


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


# ----------------------------------------------------------------------------- geometry


def test_shipped_courses_load():
    names = {"autocross_2007": 1145.8, "skidpad": 15 + 4 * 2 * math.pi * 9.125 + 15,
             "acceleration": 175.3, "test_area": 400.0}
    for n, length in names.items():
        c = load_course(n)
        assert c.length == pytest.approx(length, abs=0.1), n
    assert load_course(ROOT / "tracks" / "skidpad.yaml").name == "FSAE skid pad"


def test_the_shipped_course_names_are_the_courses_only(capsys):
    from dil_app.config.course_file import TRACKS_DIR, shipped_courses

    names = shipped_courses()
    assert {"autocross_2007", "skidpad", "acceleration", "test_area"} <= set(names)
    assert "claims" not in names and "sensitivity" not in names  # in tracks/, but not courses
    # every other YAML beside them is one of those two (a course file that lost its segments would
    # vanish from the list rather than fail: this keeps the two lists honest)
    assert sorted(p.stem for p in TRACKS_DIR.glob("*.yaml")) == sorted(names + ["claims", "sensitivity"])
    from dil_app.cli import main

    assert main(["laptime", "--track", "no_such_course"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "autocross_2007" in err and "claims" not in err


def test_autocross_uses_every_listed_segment(ax):
    kinds = [s.kind for s in ax.segments]
    assert len(ax.segments) == 44
    assert kinds.count("straight") == 16 and kinds.count("turn_left") == 16 and kinds.count("turn_right") == 12
    straight_total = sum(s.length for s in ax.segments if s.kind == "straight")
    assert straight_total == pytest.approx(412.8)
    pairs = sorted((s.radius, s.angle) for s in ax.segments if s.kind != "straight")
    assert pairs.count((31.2, 41.2)) == 2 and pairs.count((17.0, 56.1)) == 2 and (7.5, 150.0) in pairs
    assert 1100 <= ax.length <= 1200
    assert ax.length == pytest.approx(1145.83, abs=0.01)
    assert not ax.closed and ax.road_width == 4.0 and ax.margin_width == 6.0
    assert (ax.mu_road, ax.mu_margin) == (0.8, 0.7)


def test_heading_and_position_continuity(ax):
    starts = ax.segment_starts()
    for s0 in starts[1:]:
        xa, ya, ha = ax.pose(s0 - 1e-7)
        xb, yb, hb = ax.pose(s0 + 1e-7)
        assert math.hypot(xb - xa, yb - ya) < 1e-5
        assert abs(wrap(hb - ha)) < 1e-6
    # densely: finite-difference heading equals the stated heading, everywhere
    smp = ax.sample(0.25)
    dx, dy = np.diff(smp["x"]), np.diff(smp["y"])
    mid_heading = np.arctan2(dy, dx)
    h = smp["heading"]
    assert np.abs(wrap(mid_heading - (h[:-1] + h[1:]) / 2)).max() < 1e-3
    step = np.hypot(dx, dy)
    assert step.max() <= 0.25 + 1e-9


def test_each_segment_length_and_turn(ax):
    starts = ax.segment_starts()
    for s0, seg in zip(starts, ax.segments):
        x0, y0, h0 = ax.pose(s0)
        x1, y1, h1 = ax.pose(s0 + seg.length)
        chord = math.hypot(x1 - x0, y1 - y0)
        if seg.kind == "straight":
            assert chord == pytest.approx(seg.length, rel=1e-12)
            assert wrap(h1 - h0) == pytest.approx(0.0, abs=1e-12)
            assert ax.curvature(s0 + seg.length / 2) == 0.0
        else:
            a = math.radians(seg.angle)
            assert seg.length == pytest.approx(seg.radius * a)
            assert chord == pytest.approx(2 * seg.radius * math.sin(a / 2), rel=1e-9)
            sign = 1 if seg.kind == "turn_left" else -1
            assert wrap(h1 - h0 - sign * a) == pytest.approx(0.0, abs=1e-9)
            assert ax.curvature(s0 + seg.length / 2) == pytest.approx(sign / seg.radius)
    assert ax.pose(ax.length)[2] == pytest.approx(math.radians(64.1), abs=1e-3)


def test_no_self_crossing_and_clearance(ax):
    smp = ax.sample(1.0)
    p = np.column_stack([smp["x"], smp["y"]])
    s = smp["s"]
    dist = np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])
    far = np.abs(s[:, None] - s[None, :]) > 40.0
    # distinct parts of the course stay > 2 x (road/2 + margin) apart: margins never overlap
    assert dist[far].min() > 2 * (ax.road_width / 2 + ax.margin_width)


def test_project_round_trip(ax):
    rng = np.random.default_rng(0)
    s = rng.uniform(0, ax.length, 2000)
    d = rng.uniform(-7.0, 7.0, 2000)  # the tightest turn has a 7.5 m radius
    x, y, h = ax.pose(s)
    px, py = x - d * np.sin(h), y + d * np.cos(h)
    sg, dg = ax.project(px, py)  # global
    assert np.abs(sg - s).max() < 1e-6 and np.abs(dg - d).max() < 1e-6
    for i in range(200):  # local, from a stale hint
        sl, dl = ax.project(px[i], py[i], s_hint=s[i] - 3.0)
        assert sl == pytest.approx(s[i], abs=1e-6) and dl == pytest.approx(d[i], abs=1e-6)
    # a hint far off still converges by re-centring (no other part of the course in between)
    assert ax.project(px[0], py[0], s_hint=max(0.0, s[0] - 40.0))[0] == pytest.approx(s[0], abs=1e-6)
    # njit kernels on the flat arrays give the same answer
    assert ax.project_kernel(ax.arrays, px[1], py[1], s[1]) == pytest.approx(ax.project(px[1], py[1], s[1]))
    assert ax.pose_kernel(ax.arrays, 100.0) == pytest.approx(ax.pose(100.0))
    # beyond the ends of the open course: s < 0, s > length, straight along the end headings
    s_before, d_before = ax.project(-5.0, 1.0)
    assert (s_before, d_before) == pytest.approx((-5.0, 1.0))


def test_surface_lookup_at_known_points(ax):
    # first straight: east along y = 0 from the origin, road |y| <= 2, margins to 8 m
    assert ax.surface(10.0, 1.9) == "road"
    assert ax.surface(10.0, -1.9) == "road"
    assert ax.surface(10.0, 2.5) == "margin" and ax.surface(10.0, -7.9) == "margin"
    assert ax.surface(10.0, 8.5) == "outside"
    assert ax.surface_mu(10.0, 0.0) == 0.8
    assert ax.surface_mu(10.0, 5.0, s_hint=10.0) == 0.7
    assert ax.surface_mu(10.0, -20.0) == 0.5
    # the 7.5 m hairpin (segment 4): centre of the turn on its left; its apex is road
    s0 = ax.segment_starts()[3]
    x0, y0, h0 = ax.pose(s0)
    cx, cy = x0 - 7.5 * math.sin(h0), y0 + 7.5 * math.cos(h0)
    assert ax.surface(cx, cy, s_hint=s0 + 5) == "margin"  # 7.5 m from the centreline
    xm, ym, hm = ax.pose(s0 + 10.0)
    assert ax.surface(xm + 1.5 * math.sin(hm), ym - 1.5 * math.cos(hm), s_hint=s0 + 10) == "road"
    # far from everything
    assert ax.surface(-100.0, 300.0) == "outside"
    pad = load_course("test_area")
    assert pad.surface(0.0, 0.0) == "road" and pad.surface(150.0, -190.0) == "road"
    assert pad.surface(0.0, 210.0) == "outside" and pad.surface(210.0, 0.0) == "outside"
    assert pad.surface_mu(0.0, 0.0) == 1.0


def test_cones_line_the_road_edges(ax):
    assert len(ax.cones) > 300
    s, d = ax.project(ax.cones[:, 0], ax.cones[:, 1])
    assert np.allclose(np.abs(d), ax.road_width / 2, atol=1e-6)
    assert np.all(np.diff(ax.cone_s) >= 0)


def test_skidpad_geometry():
    sk = load_course("skidpad")
    r = 15.25 / 2 + 1.5
    starts = sk.segment_starts()
    # the crossing point is the origin at the start of each lap, heading east
    for k in range(1, 5):
        x, y, h = sk.pose(starts[k])
        assert (x, y) == pytest.approx((0.0, 0.0), abs=1e-9) and wrap(h) == pytest.approx(0.0, abs=1e-9)
    # right circle centred at (0, -r): its inner edge has the 15.25 m diameter
    x, y, _ = sk.pose(starts[1] + math.pi * r)
    assert (x, y) == pytest.approx((0.0, -2 * r))
    assert sk.surface(0.0, -r + 15.25 / 2 + 0.05) == "road"
    # laps overlap: the hint picks the lap
    s, d = sk.project(0.0, -2 * r, s_hint=starts[2] + math.pi * r)
    assert s == pytest.approx(starts[2] + math.pi * r) and d == pytest.approx(0.0, abs=1e-9)
    assert sk.finish_s - sk.start_s == pytest.approx(3 * 2 * math.pi * r, abs=0.01)
    # no cone stands on either lane (the outer edges cross the other circle's lane)
    for cx, cy in sk.cones:
        for cy0 in (-r, r):
            assert abs(math.hypot(cx, cy - cy0) - r) >= 1.5 - 1e-6
    assert len(sk.cones) > 20


def test_acceleration_course():
    acc = load_course("acceleration")
    assert acc.finish_s - acc.start_s == pytest.approx(75.0)
    assert acc.surface(50.0, 2.4) == "road" and acc.surface(50.0, 2.6) == "margin"


# ----------------------------------------------------------------------------- timing


def drive(timer, course, v=15.0, dt=0.01, d=0.0, until=None, wheel_d=None, hook=None):
    """Drive the reference point along the centreline at offset d, constant speed."""
    events = []
    t, s = 0.0, 0.0
    until = course.finish_s + 5.0 if until is None else until
    while s <= until:
        wd = np.full(4, d) if wheel_d is None else wheel_d(s)
        x, y, h = course.pose(s)
        px, py = x - d * math.sin(h), y + d * math.cos(h)
        if hook:
            px, py = hook(s, px, py)
        events += timer.update(t, s, wd, px, py, h)
        t += dt
        s += v * dt
    return events


def test_lap_timing_crossings_and_sectors(ax):
    timer = LapTimer(ax)
    events = drive(timer, ax)
    kinds = [e.kind for e in events]
    assert kinds == ["lap_started", "sector", "sector", "lap_finished"]
    v = 15.0
    assert events[0].t == pytest.approx(ax.start_s / v, abs=1e-9)
    assert events[1].value == pytest.approx((ax.sectors[0] - ax.start_s) / v, abs=1e-9)
    assert events[3].t == pytest.approx(ax.finish_s / v, abs=1e-9)
    lap = timer.last_lap
    assert lap.time == pytest.approx((ax.finish_s - ax.start_s) / v, abs=1e-9)
    assert sum(lap.sectors) == pytest.approx(lap.time)
    assert len(lap.sectors) == 3 and lap.valid and lap.cones_hit == 0 and lap.penalty == 0.0
    assert timer.best_lap == lap and timer.current_lap_time is None and timer.finished
    assert ax.mu_at_offset(1.9) == 0.8 and ax.mu_at_offset(-3.0) == 0.7 and ax.mu_at_offset(8.1) == 0.5


def test_current_lap_time_runs():
    acc = load_course("acceleration")
    timer = LapTimer(acc)
    timer.update(0.0, 0.0)
    timer.update(1.0, 1.3)  # crosses 0.3 m at t = 0.3/1.3 s
    assert timer.running
    assert timer.current_lap_time == pytest.approx(1.0 - 0.3 / 1.3)
    timer.update(2.0, 10.0)
    assert timer.current_lap_time == pytest.approx(2.0 - 0.3 / 1.3)
    ev = timer.update(3.0, 80.0)
    assert ev[-1].kind == "lap_finished"
    assert timer.last_lap.time == pytest.approx(2.0 + (75.3 - 10.0) / 70.0 - 0.3 / 1.3)


def test_cone_hit_adds_two_seconds(ax):
    clean = LapTimer(ax)
    drive(clean, ax)
    cone = 40  # drive the car over one cone once
    cx, cy = ax.cones[cone]
    cs = ax.cone_s[cone]

    def over_cone(s, px, py):
        return (cx, cy) if abs(s - cs) < 0.2 else (px, py)

    timer = LapTimer(ax)
    events = drive(timer, ax, hook=over_cone)
    hits = [e for e in events if e.kind == "cone_hit"]
    assert len(hits) == 1 and hits[0].index == cone  # counted once although touched several steps
    lap = timer.last_lap
    assert lap.cones_hit == 1 and lap.penalty == 2.0
    assert lap.time == pytest.approx(clean.last_lap.time)
    assert lap.time_with_penalty == pytest.approx(clean.last_lap.time + 2.0)
    assert lap.valid  # cones cost time, not validity


def test_footprint_touching_a_cone():
    acc = load_course("acceleration")
    cone_y = acc.cones[acc.cone_s > 30][0]
    timer = LapTimer(acc, track=1.2, tire_width=0.2, length=2.7, cone_radius=0.15)
    timer.update(0.0, 0.0)
    timer.update(0.1, 1.0)  # running
    x = cone_y[0]
    # car edge at y + 0.7; cone radius 0.15: touching when the centre is within 0.85 m laterally
    assert timer.update(0.2, x, None, x, cone_y[1] - 0.86, 0.0) == []
    ev = timer.update(0.3, x, None, x, cone_y[1] - 0.84, 0.0)
    assert [e.kind for e in ev] == ["cone_hit"]


def test_all_four_wheels_off_invalidates_lap(ax):
    s_off = 500.0

    def wheels(s):  # the two left wheels leave the road first, then all four briefly
        if s_off < s < s_off + 3:
            return np.array([2.5, 2.1, 2.4, 2.05])
        if s_off - 5 < s < s_off + 8:
            return np.array([2.5, 1.0, 2.4, 1.0])
        return np.array([0.7, -0.7, 0.7, -0.7])

    timer = LapTimer(ax)
    events = drive(timer, ax, wheel_d=wheels)
    assert [e.kind for e in events].count("off_course") == 1
    assert not timer.last_lap.valid and timer.best_lap is None
    # two wheels off only: still valid
    timer = LapTimer(ax)
    drive(timer, ax, wheel_d=lambda s: np.array([2.5, 1.0, 2.4, 1.0]) if 400 < s < 420 else np.zeros(4))
    assert timer.last_lap.valid
    # wheel positions instead of offsets
    timer = LapTimer(ax)
    timer.update(0.0, 0.0)
    timer.update(0.1, 1.0)
    out = np.array([[12.0, 9.0], [12.0, 8.0], [10.0, 9.0], [10.0, 8.0]])
    ev = timer.update(0.2, 11.0, out)
    assert [e.kind for e in ev] == ["off_course"] and not timer.current_valid


def test_closed_course_laps():
    loop = Course([Segment("straight", 100.0), Segment("turn_left", 10 * math.pi, 10.0, 180.0),
                   Segment("straight", 100.0), Segment("turn_left", 10 * math.pi, 10.0, 180.0)],
                  name="oval", closed=True, start_s=50.0, sectors=(150.0,), cone_spacing=0.0)
    assert loop.length == pytest.approx(200 + 20 * math.pi)
    assert loop.project(50.0, 0.5, s_hint=loop.length - 1.0)[0] == pytest.approx(50.0)
    timer = LapTimer(loop)
    t, s = 0.0, 0.0
    events = []
    while t < 3 * loop.length / 20.0:
        events += timer.update(t, s % loop.length, np.zeros(4))
        t += 0.01
        s += 0.2
    assert len(timer.laps) == 2
    assert timer.laps[0].time == pytest.approx(loop.length / 20.0, abs=1e-6)
    assert timer.laps[0].sectors[0] == pytest.approx(5.0, abs=1e-6)
    assert timer.running and timer.lap_number == 3
    with pytest.raises(ConfigError, match="does not close"):
        Course([Segment("straight", 100.0)], name="bad", closed=True)


# ----------------------------------------------------------------------------- bad input

GOOD = """name: t
road: {width: 4.0}
segments:
  - straight: {length: 20}
%s
  - straight: {length: 20}
"""


@pytest.mark.parametrize("seg, field, text", [
    ("  - turn_lft: {radius: 10, angle: 90}", "segments[1]", "unknown segment type 'turn_lft' (did you mean 'turn_left'?)"),
    ("  - turn_left: {radius: -10, angle: 90}", "segments[1].turn_left.radius", "must be > 0.0 m"),
    ("  - straight: {length: 0}", "segments[1].straight.length", "must be > 0.0 m"),
    ("  - turn_right: {radius: 10, angle: 0}", "segments[1].turn_right.angle", "must be > 0.0 deg"),
    ("  - turn_right: {radius: 10}", "segments[1].turn_right.angle", "missing required field"),
])
def test_bad_segments_refused_with_one_line(tmp_path, seg, field, text):
    p = tmp_path / "bad.yaml"
    p.write_text(GOOD % seg)
    with pytest.raises(ConfigError) as e:
        load_course(p)
    msg = str(e.value)
    assert "\n" not in msg and str(p) in msg and e.value.field == field and text in msg


def test_self_crossing_layout_refused(tmp_path):
    p = tmp_path / "loop.yaml"
    p.write_text("""name: crossing
road: {width: 4.0}
segments:
  - straight: {length: 50}
  - turn_left: {radius: 10, angle: 270}
  - straight: {length: 40}
""")
    with pytest.raises(ConfigError) as e:
        load_course(p)
    msg = str(e.value)
    assert "\n" not in msg and str(p) in msg and "crosses itself" in msg
    assert e.value.field == "segments[2]" and "segment 0" in msg


def test_unknown_course_name_and_bad_yaml(tmp_path):
    with pytest.raises(ConfigError, match="shipped courses: .*autocross_2007"):
        load_course("nurburgring")
    p = tmp_path / "x.yaml"
    p.write_text("name: [unclosed\n")
    with pytest.raises(ConfigError, match="YAML syntax error"):
        load_course(p)
    p.write_text("name: t\nroad: {width: 4}\nsegments: []\n")
    with pytest.raises(ConfigError, match="at least one segment"):
        load_course(p)
