"""The courses imported from public cone maps (tracks/eufs_*.yaml, tracks/fsds_*.yaml) and a GPX
route (tracks/oschersleben_c_course.yaml): they load, say where they come from and under which
licence, keep their cones beside the road, and their lap timer closes a lap."""

from __future__ import annotations

import numpy as np
import pytest

from dil_app.config.course_file import TRACKS_DIR, load_course
from dil_app.track import LapTimer

# course -> the licence its header states
LICENCES = {"eufs_small_track": "MIT licence", "fsds_training": "MIT licence",
            "oschersleben_c_course": "Apache License 2.0"}
IMPORTED = tuple(LICENCES)
FROM_GPX = ("oschersleben_c_course",)


@pytest.mark.parametrize("name", IMPORTED)
def test_an_imported_course_loads_with_its_source_and_cones(name):
    text = (TRACKS_DIR / f"{name}.yaml").read_text()
    assert "Imported by `dil import-course`" in text and LICENCES[name] in text and "github.com/" in text
    c = load_course(name)
    assert c.closed and c.road_width >= 3.0  # the FS rules' minimum track width
    assert len(c.cones) > 50
    _, d = c.project(c.cones[:, 0], c.cones[:, 1])
    if name in FROM_GPX:  # the course's own cones, every 5 m on the road's edges
        assert "cones: {spacing: 5}" in text
        np.testing.assert_allclose(np.abs(d), c.road_width / 2, atol=1e-6)
    else:  # the map's cones: every one off the road (its centre beyond the edge), and none far from it
        assert np.all(np.abs(d) > c.road_width / 2) and np.all(np.abs(d) < c.road_width / 2 + 3.0)


@pytest.mark.parametrize("name", IMPORTED)
def test_the_lap_timer_closes_a_lap_along_the_centreline(name):
    c = load_course(name)
    timer = LapTimer(c)
    ds, v = 0.25, 10.0  # [m], [m/s]
    s = np.arange(0.0, 2 * c.length + c.start_s + 1.0, ds)
    for i, si in enumerate(s):
        x, y, h = c.pose(si % c.length)
        timer.update(i * ds / v, si % c.length, d_wheels=np.zeros(4), x=x, y=y, heading=h)
    lap = timer.laps[0]
    assert lap.valid and lap.cones_hit == 0
    assert lap.time == pytest.approx(c.length / v, rel=1e-3)


def test_the_gpx_course_is_made_from_the_shipped_source_and_follows_it():
    """The GPX the header names (by its sha256) is the one in tracks/sources/, and every one of its
    points lies within the stated deviation of the course's centreline (the course is laid out in
    the projection about the points' mean, so the points project straight onto it)."""
    import hashlib
    import re

    from dil_app.config.course_import import POINT_SPACING
    from dil_app.config.gpx_file import read_gpx
    from dil_app.track.fit import resample

    src = TRACKS_DIR / "sources" / "oschersleben_ccourse-ONTRACK.gpx"
    text = (TRACKS_DIR / "oschersleben_c_course.yaml").read_text()
    assert re.search(r"sha256\s*#?\s*([0-9a-f]{16})", text).group(1) == hashlib.sha256(src.read_bytes()).hexdigest()[:16]
    assert "Apache License 2.0" in (TRACKS_DIR / "sources" / "README.md").read_text()
    stated = float(re.search(r"lie at most ([0-9.]+) m", text.replace("\n# ", " ")).group(1))
    xy, _ = read_gpx(src)
    c = load_course("oschersleben_c_course")
    pts = resample(xy, POINT_SPACING, True)  # the points the fit measured (on the chords, every 1 m)
    _, d = c.project(pts[:, 0], pts[:, 1])
    assert abs(np.abs(d).max() - stated) < 2e-3  # the stated deviation is the course's, as written
    _, d = c.project(xy[:, 0], xy[:, 1])  # the drawn points themselves: within the import's --tolerance
    assert np.abs(d).max() <= 2.5


def test_the_gpx_routes_first_20_points_fit_within_the_tolerance():
    """An open stretch of the route, the case where a piece used to shrink away from its points
    (10 points left on the extension of a 4 m arc, 7.3 m from it: no fit at 2.5 m); each point
    is now also pulled along its piece when beyond its ends."""
    from dil_app.config.course_import import POINT_SPACING
    from dil_app.config.gpx_file import read_gpx
    from dil_app.track.fit import fit_arcs, resample

    xy, _ = read_gpx(TRACKS_DIR / "sources" / "oschersleben_ccourse-ONTRACK.gpx")
    pts = resample(xy[:20], POINT_SPACING, False)
    fit = fit_arcs(pts, closed=False, tolerance=2.5)
    assert fit.max_deviation <= 2.5
    assert 2 <= len(fit.segments) <= 10  # ~400 m of a straight, two corners and a straight
    assert sum(s.length for s in fit.segments) == pytest.approx(
        float(np.hypot(*np.diff(pts, axis=0).T).sum()), rel=0.01)


@pytest.mark.slow  # ~30 s on the shared 2-core machine (python -m dil_app.bench_import times it)
def test_the_gpx_course_reimports_with_the_shipped_segments_within_its_tolerance():
    """`dil import-course` of the shipped GPX as the header says it was made: the shipped
    course's segment kinds in its order, within --tolerance 2.5, as close as the shipped one."""
    from dil_app.config.course_import import import_gpx

    imp = import_gpx(TRACKS_DIR / "sources" / "oschersleben_ccourse-ONTRACK.gpx", width=10.0, tolerance=2.5)
    shipped = load_course("oschersleben_c_course")
    assert [s.kind for s in imp.course.segments] == [s.kind for s in shipped.segments]
    assert imp.max_deviation <= 2.5
    _, d = shipped.project(imp.points[:, 0], imp.points[:, 1])
    assert imp.max_deviation <= np.abs(d).max() + 0.01
    assert imp.course.length == pytest.approx(shipped.length, abs=1.0)
