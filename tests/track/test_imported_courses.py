"""The courses imported from public cone maps (tracks/eufs_*.yaml, tracks/fsds_*.yaml): they load,
say where they come from, keep their cones beside the road, and their lap timer closes a lap."""

from __future__ import annotations

import numpy as np
import pytest

from dil_app.config.course_file import TRACKS_DIR, load_course
from dil_app.track import LapTimer

IMPORTED = ("eufs_small_track", "fsds_training")


@pytest.mark.parametrize("name", IMPORTED)
def test_an_imported_course_loads_with_its_source_and_cones(name):
    text = (TRACKS_DIR / f"{name}.yaml").read_text()
    assert "Imported by `dil import-course`" in text and "MIT licence" in text and "github.com/" in text
    c = load_course(name)
    assert c.closed and c.road_width >= 3.0  # the FS rules' minimum track width
    assert len(c.cones) > 50
    # every cone off the road (its centre beyond the edge), and none far from it
    _, d = c.project(c.cones[:, 0], c.cones[:, 1])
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
