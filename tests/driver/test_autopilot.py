"""The learning autopilot on the 2007 autocross, the sessions and their commands."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dil_app.config.vehicle_file import load_vehicle
from dil_app.driver.autopilot import racing_line
from dil_app.driver.longitudinal import gear_table
from dil_app.runtime.session import best_lap, learning_session
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import FixedCoupling
from dil_app.vehicle.pack import Car

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["fs_racecar", "fs_racecar_passive", "fs_racecar_rwd"])
def test_autopilot_completes_the_autocross_on_the_road_and_learns(autocross, name):
    car = Car.from_vehicle(load_vehicle(name))
    laps, pilot = learning_session(car, autocross, 4, FixedCoupling(2500.0))
    for lap in laps:
        assert lap.finished, (lap.number, lap.reason)
        assert lap.valid and lap.off_road_s == 0.0 and lap.cones == 0
        # a lap of the 1146 m course at FSAE speeds: thesis table B.2 gives 66-74 s
        assert 60.0 < lap.time < 90.0
        # every wheel stayed on the road: |lateral offset| of the CG + half the car < half the road
        O = lap.outputs
        s, d = autocross.project(O[:, L.O_X], O[:, L.O_Y])
        assert np.abs(d).max() < autocross.road_width / 2 - 0.6
    times = [lap.time for lap in laps]
    assert times[-1] < times[0] - 2.0  # it learned: each lap faster than the first
    assert all(b < a for a, b in zip(times, times[1:]))
    assert best_lap(laps).number == 4


@pytest.mark.slow
def test_learning_is_deterministic(autocross):
    car = Car.from_vehicle(load_vehicle(None))
    a, _ = learning_session(car, autocross, 2, FixedCoupling(0.0))
    b, _ = learning_session(car, autocross, 2, FixedCoupling(0.0))
    for x, y in zip(a, b):
        assert x.time == y.time
        assert np.array_equal(x.outputs, y.outputs)


def test_racing_line_stays_inside_and_cuts_the_corner():
    # a 90 deg bend of radius 10 m between straights: the line cuts the corner (smaller
    # curvature than the centreline) and never leaves the allowed band
    s = np.arange(0, 60.0, 0.5)
    x, y, h = [], [], []
    for si in s:
        if si < 20:
            x.append(si)
            y.append(0.0)
            h.append(0.0)
        elif si < 20 + math.pi * 5:
            a = (si - 20) / 10
            x.append(20 + 10 * math.sin(a))
            y.append(10 - 10 * math.cos(a))
            h.append(a)
        else:
            x.append(30.0)
            y.append(10 + si - 20 - math.pi * 5)
            h.append(math.pi / 2)
    x, y, h = map(np.array, (x, y, h))
    n = racing_line(x, y, h, 1.5, closed=False)
    assert np.abs(n).max() <= 1.5 + 1e-12
    assert n[0] == 0.0 and n[-1] == 0.0
    k = int(np.argmin(np.abs(s - (20 + math.pi * 2.5))))  # apex
    assert n[k] > 1.0  # apex on the inside (left)
    # shorter than the centreline (the elastic band's aim), by cutting the corner
    lx, ly = x - n * np.sin(h), y + n * np.cos(h)
    assert np.hypot(np.diff(lx), np.diff(ly)).sum() < np.hypot(np.diff(x), np.diff(y)).sum() - 1.0


def test_gear_table_shifts_where_the_next_gear_pulls_harder():
    from dil_app.vehicle import model

    car = Car.from_vehicle(load_vehicle(None))
    t = gear_table(car)
    up = t.upshift[1:6]
    assert np.all(np.diff(up) > 0)
    re = t.rolling_radius
    lim = car.P[L.P_REV_LIMIT]

    def force(g: int, v: float) -> float:  # full-throttle wheel force from the engine map
        w = v / re * t.total_ratio[g]
        return model.engine_torque(car.P, w, 1.0) * t.total_ratio[g] / re if w <= lim else -1.0

    for g in range(1, 6):
        v = up[g - 1]
        assert v <= lim / t.total_ratio[g] * re  # never past the limiter
        assert force(g + 1, v + 0.05) >= force(g, v + 0.05)  # the next gear pulls harder here
        assert force(g + 1, v - 0.3) < force(g, v - 0.3)  # and not before


@pytest.mark.slow
def test_cli_autopilot_prints_laps_and_writes_them(tmp_path):
    r = subprocess.run([sys.executable, "-m", "dil_app.cli", "autopilot", "--laps", "2", "--record", str(tmp_path)],
                       capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert any(line.startswith("lap  1 ") for line in lines) and any(line.startswith("lap  2 ") for line in lines)
    assert "best lap" in r.stdout
    files = sorted(tmp_path.rglob("lap_*.mf4"))
    assert len(files) == 2
    from dil_app.record.recording import read_lap

    lap = read_lap(files[0], course="autocross_2007")
    assert lap.meta["driver"] == "autopilot" and lap.meta["number"] == 1
    assert len(lap.t) > 60_000  # a 75 s lap at the 1 kHz model rate
    np.testing.assert_allclose(np.diff(lap.t), 0.001, atol=1e-9)
    assert lap.meta["time"] == pytest.approx(float(re_lap_time(r.stdout, 1)), abs=1e-3)


def test_cli_autopilot_bad_track_is_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nstart_pose: {x: 0, y: 0, heading: 0}\nsegments:\n  - spiral: {length: 5}\n")
    r = subprocess.run([sys.executable, "-m", "dil_app.cli", "autopilot", "--track", str(bad)],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert str(bad) in r.stderr and "segments[0]" in r.stderr


def re_lap_time(stdout: str, n: int) -> str:
    import re

    m = re.search(rf"^lap +{n} +([0-9.]+) s", stdout, re.M)
    assert m, stdout
    return m.group(1)
