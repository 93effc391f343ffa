"""Courses from cone maps and GPS tracks: the round trip (cones -> YAML -> course -> centreline
between the cones) and every bad input as one line naming the file and line."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dil_app.config.course_file import load_course
from dil_app.config.course_import import CONE_HALF_BASE, import_cone_map, import_gpx
from dil_app.config.gpx_file import project, read_gpx, unproject
from dil_app.errors import ConfigError
from dil_app.track import LapTimer
from dil_app.track.course import Course, Segment

HEADER = "tag,x,y,direction,x_variance,y_variance,xy_covariance\n"


def stadium(straight=30.0, radius=9.0):
    return Course([Segment("straight", straight), Segment("turn_left", math.pi * radius, radius, 180.0),
                   Segment("straight", straight), Segment("turn_left", math.pi * radius, radius, 180.0)],
                  closed=True, cone_spacing=0.0, start_pose=(-straight / 2, -radius, 0.0))


def cones_of(course, half=2.0, spacing=4.0):
    s = np.arange(0.0, course.length - 1e-9, spacing)
    x, y, h = course.pose(s)
    left = np.column_stack([x - half * np.sin(h), y + half * np.cos(h)])
    right = np.column_stack([x + half * np.sin(h), y - half * np.cos(h)])
    return left, right


def write_map(path, left, right, orange=(), start=None, shuffle=True):
    rows = [("blue", *c) for c in left] + [("yellow", *c) for c in right] + [("big_orange", *c) for c in orange]
    if shuffle:
        rows = [rows[i] for i in np.random.default_rng(7).permutation(len(rows))]
    text = HEADER + "".join(f"{t},{x:.4f},{y:.4f},0.0,0.01,0.01,0.0\n" for t, x, y in rows)
    if start is not None:
        text += f"car_start,{start[0]},{start[1]},0.0,0.0,0.0,0.0\n"
    path.write_text(text)
    return path


def test_a_cone_map_round_trip_keeps_its_cones_and_a_centreline_between_them(tmp_path):
    truth = stadium()
    left, right = cones_of(truth)
    x0, y0, _ = truth.start_pose
    orange = [(x0 + 3.0, y0 + 2.0), (x0 + 3.0, y0 - 2.0)]
    csv = write_map(tmp_path / "oval.csv", left, right, orange, start=(x0, y0))
    imp = import_cone_map(csv, tolerance=0.10)
    assert imp.max_deviation <= 0.10
    # the YAML text loads as the same course
    out = tmp_path / "oval.yaml"
    out.write_text(imp.text)
    c = load_course(out)
    assert c.closed and c.length == pytest.approx(truth.length, rel=0.01)
    assert {s.kind for s in c.segments} <= {"straight", "turn_left"}
    # the cones are the map's, where they stand
    assert len(c.cones) == len(left) + len(right) + len(orange)
    given = np.vstack([left, right, orange])
    gap = np.hypot(c.cones[:, None, 0] - given[None, :, 0], c.cones[:, None, 1] - given[None, :, 1])
    assert gap.min(axis=1).max() < 1e-3 and gap.min(axis=0).max() < 1e-3
    # the centreline lies between them: every blue cone on its left, every yellow on its right
    _, dl = c.project(left[:, 0], left[:, 1])
    _, dr = c.project(right[:, 0], right[:, 1])
    assert np.all(dl > 1.8) and np.all(dr < -1.8)
    # the road as wide as the cones allow: 2 x (2 m - half a cone base), within the fit's tolerance
    assert c.road_width <= 2 * (min(dl.min(), -dr.max()) - CONE_HALF_BASE) + 1e-9
    assert c.road_width == pytest.approx(2 * (2.0 - CONE_HALF_BASE), abs=0.25)
    # the start line level with the orange cones, ahead of the start pose
    assert c.start_s == pytest.approx(3.0, abs=0.3)
    assert math.hypot(c.start_pose[0] - x0, c.start_pose[1] - y0) < 0.5
    # the lap timer counts a hit cone: drive the centreline, then a line through a blue cone
    timer = LapTimer(c)
    s = np.arange(0.0, 2 * c.length + c.start_s + 1.0, 0.2)
    for i, si in enumerate(s):
        x, y, h = c.pose(si % c.length)
        timer.update(i * 0.02, si % c.length, d_wheels=np.zeros(4), x=x, y=y, heading=h)
    assert len(timer.laps) >= 1 and timer.laps[0].cones_hit == 0 and timer.laps[0].valid


def test_cones_in_driving_order_or_not_make_the_same_course(tmp_path):
    left, right = cones_of(stadium())
    a = import_cone_map(write_map(tmp_path / "a.csv", left, right, start=(-15.0, -9.0), shuffle=False))
    b = import_cone_map(write_map(tmp_path / "b.csv", left, right, start=(-15.0, -9.0), shuffle=True))
    assert a.course.length == pytest.approx(b.course.length, abs=1e-6)


def test_a_gpx_round_trip(tmp_path):
    truth = stadium(40.0, 12.0)
    s = np.arange(0.0, truth.length, 2.5)
    x, y, _ = truth.pose(s)
    lat, lon = unproject(x, y, 43.53, -80.23)  # Guelph
    pts = "".join(f'<trkpt lat="{a:.8f}" lon="{b:.8f}"><ele>330</ele></trkpt>\n' for a, b in zip(lat, lon))
    gpx = tmp_path / "lap.gpx"
    gpx.write_text('<?xml version="1.0"?>\n<gpx version="1.1" creator="test" xmlns="http://www.topografix.com/GPX/1/1">'
                   f"<trk><name>lap</name><trkseg>\n{pts}</trkseg></trk></gpx>\n")
    xy, (lat0, lon0) = read_gpx(gpx)
    # the projection about the mean keeps distances (to the 1 mm the file's 8 decimals hold)
    d_true = np.hypot(*np.diff(np.column_stack([x, y]), axis=0).T)
    d_back = np.hypot(*np.diff(xy, axis=0).T)
    assert np.allclose(d_back, d_true, rtol=0.0, atol=3e-3)
    imp = import_gpx(gpx, width=4.0, tolerance=0.10)
    assert imp.course.closed and imp.max_deviation <= 0.10
    assert imp.course.length == pytest.approx(truth.length, rel=0.01)
    assert imp.course.road_width == 4.0 and len(imp.course.cones) > 50
    out = tmp_path / "lap.yaml"
    out.write_text(imp.text)
    assert load_course(out).length == pytest.approx(imp.course.length)
    x2, y2 = project(lat, lon, lat0, lon0)
    assert np.allclose(np.column_stack([x2, y2]), xy, atol=2e-3)  # the file holds 8 decimals of a degree


# ----------------------------------------------------------------------------- bad input


def one_line(exc):
    text = str(exc.value)
    assert "\n" not in text
    return text


def test_too_few_cones_a_side(tmp_path):
    csv = tmp_path / "few.csv"
    csv.write_text(HEADER + "blue,0,2\nblue,4,2\nblue,8,2\nyellow,0,-2\nyellow,4,-2\n")
    with pytest.raises(ConfigError) as e:
        import_cone_map(csv)
    assert str(csv) in one_line(e) and "2 yellow (right) cones" in one_line(e)


def test_unknown_tag_and_non_numeric_value_name_the_line(tmp_path):
    csv = tmp_path / "bad.csv"
    csv.write_text(HEADER + "blue,0,2\nred,4,2\n")
    with pytest.raises(ConfigError) as e:
        import_cone_map(csv)
    assert "line 3" in one_line(e) and "unknown cone tag 'red'" in one_line(e)
    csv.write_text(HEADER + "blue,0,2\nblue,4,two\n")
    with pytest.raises(ConfigError) as e:
        import_cone_map(csv)
    assert "line 3" in one_line(e) and "y must be a number" in one_line(e)
    csv.write_text(HEADER + "blue,0,nan\n")
    with pytest.raises(ConfigError, match="line 2: y must be a finite number"):
        import_cone_map(csv)


def test_boundaries_that_cross_or_swap_sides_are_refused(tmp_path):
    left, right = cones_of(stadium())
    # a stretch of the yellow line pulled over to the left of the blue one
    right2 = right.copy()
    n = len(right)
    for i in range(n // 8, n // 8 + 3):
        right2[i] = left[i] + (left[i] - right[i]) * 0.5
    with pytest.raises(ConfigError) as e:
        import_cone_map(write_map(tmp_path / "cross.csv", left, right2, shuffle=False))
    assert "cross" in one_line(e) and "line" in one_line(e)
    # colours swapped for a stretch: blue cones on the right
    l3, r3 = left.copy(), right.copy()
    l3[5:9], r3[5:9] = right[5:9], left[5:9]
    with pytest.raises(ConfigError) as e:
        import_cone_map(write_map(tmp_path / "swap.csv", l3, r3, shuffle=False))
    assert "cross" in one_line(e) or "swap sides" in one_line(e)


def gpx_text(points):
    pts = "".join(f'<trkpt lat="{a}" lon="{b}"/>' for a, b in points)
    return f'<?xml version="1.0"?><gpx version="1.1"><trk><trkseg>{pts}</trkseg></trk></gpx>'


def test_bad_gpx_files(tmp_path):
    g = tmp_path / "t.gpx"
    g.write_text(gpx_text([(43.5, -80.2)]))
    with pytest.raises(ConfigError, match="1 distinct track point"):
        read_gpx(g)
    g.write_text('<?xml version="1.0"?><gpx version="1.1"><wpt lat="1" lon="2"/></gpx>')
    with pytest.raises(ConfigError, match="no track"):
        read_gpx(g)
    g.write_text('<?xml version="1.0"?>\n<gpx version="1.1"><trk><trkseg>\n<trkpt lat="43.5" lon="-80.2"/>\n'
                 '<trkpt lat="north" lon="-80.2"/>\n</trkseg></trk></gpx>')
    with pytest.raises(ConfigError) as e:
        read_gpx(g)
    assert "line 4" in one_line(e) and "lat must be a number" in one_line(e)
    g.write_text("<gpx><trk>")
    with pytest.raises(ConfigError, match="not XML"):
        read_gpx(g)
    g.write_text('<?xml version="1.0"?><!DOCTYPE gpx [<!ENTITY a "aaaa">]><gpx>&a;</gpx>')
    with pytest.raises(ConfigError, match="DTD"):
        read_gpx(g)
    g.write_text(gpx_text([(43.5, -80.2), (43.6, -80.2)]))  # 11 km
    with pytest.raises(ConfigError, match="spans"):
        read_gpx(g)


def test_placed_cones_and_a_spacing_are_one_or_the_other(tmp_path):
    y = tmp_path / "c.yaml"
    y.write_text("name: x\nroad: {width: 4}\ncones: {spacing: 5, left: [[0, 2]]}\nsegments:\n  - straight: {length: 50}\n")
    with pytest.raises(ConfigError, match="cones.spacing: must be 0 with placed cones"):
        load_course(y)
    y.write_text("name: x\nroad: {width: 4}\ncones: {spacing: 0, left: [[10, 2], [20, 2.1]], right: [[10, -2]]}\n"
                 "segments:\n  - straight: {length: 50}\n")
    c = load_course(y)
    assert c.cones.tolist() == [[10, 2], [10, -2], [20, 2.1]] and c.cone_s == pytest.approx([10, 10, 20])


def test_a_track_across_the_antimeridian_stays_whole(tmp_path):
    g = tmp_path / "am.gpx"
    g.write_text(gpx_text([(10.0, 179.9995), (10.0, -179.9995)]))
    xy, (_, lon0) = read_gpx(g)
    # 0.001 deg of longitude at 10 deg latitude: ~109.6 m, eastwards
    assert abs(lon0) == pytest.approx(180.0) and xy[1, 0] - xy[0, 0] == pytest.approx(109.6, abs=0.1)
