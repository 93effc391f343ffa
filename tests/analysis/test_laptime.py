"""The QSS lap-time simulation: hand results on simple courses, and the shipped car's envelope."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dil_app.analysis.laptime import GGV, apex_speed, envelope, lap, speed_profile
from dil_app.track.course import Course, Segment
from dil_app.track.racing_line import centre_line


def test_a_circle_with_a_constant_lateral_limit_gives_sqrt_ay_r_and_its_lap_exactly():
    R, ay = 25.0, 12.0  # [m], [m/s^2]
    n = 720
    ggv = GGV.constant(ay=ay, ax=5.0, brake=10.0)
    p = speed_profile(np.full(n, 1.0 / R), 2.0 * math.pi * R / n, ggv, closed=True)
    v = math.sqrt(ay * R)
    assert np.allclose(p.v, v, rtol=1e-9)
    assert p.time == pytest.approx(2.0 * math.pi * R / v, rel=1e-6)
    # turning right: the same with the right-hand limit
    p = speed_profile(np.full(n, -1.0 / R), 2.0 * math.pi * R / n, ggv, closed=True)
    assert p.time == pytest.approx(2.0 * math.pi * R / v, rel=1e-6)


@pytest.mark.parametrize("a, b", [(4.0, 4.0), (3.0, 12.0)])
def test_a_straight_from_rest_to_a_stop_takes_the_triangular_profiles_time(a, b):
    L = 100.0  # [m]; the peak, at L b / (a + b), falls on a node of the 0.5 m grid
    n = 201
    ggv = GGV.constant(ay=10.0, ax=a, brake=b)
    p = speed_profile(np.zeros(n), L / (n - 1), ggv, v_start=0.0, v_end=0.0)
    assert p.time == pytest.approx(math.sqrt(2.0 * L * (a + b) / (a * b)), rel=1e-9)
    assert p.v[0] == 0.0 and p.v[-1] == 0.0
    assert float(np.max(p.v)) == pytest.approx(math.sqrt(2.0 * a * L * b / (a + b)), rel=1e-12)
    assert np.all(p.ax <= a + 1e-9) and np.all(p.ax >= -b - 1e-9)


def test_off_node_peaks_converge_to_the_triangular_time():
    a, b, L = 4.0, 9.0, 100.0  # peak at 69.23 m: between nodes
    exact = math.sqrt(2.0 * L * (a + b) / (a * b))
    errs = []
    for n in (101, 1001):
        p = speed_profile(np.zeros(n), L / (n - 1), GGV.constant(10.0, a, b), v_start=0.0, v_end=0.0)
        errs.append(p.time - exact)
    assert 0.0 < errs[1] < errs[0] < 0.01 * exact  # discrete peaks miss a little, less on a finer grid


def test_the_apex_speed_solves_the_lateral_limit_exactly_where_it_varies_with_speed():
    # ay_max rising linearly with speed (as with downforce): v^2 k = c0 + c1 v
    v = np.array([0.0, 10.0, 40.0])
    ay = np.array([10.0, 12.0, 18.0])
    ggv = GGV(speeds=v, ay_left=ay, ay_right=ay * 0.9, ax_drive=np.full(3, 5.0), ax_brake=np.full(3, 10.0),
              v_max=40.0)
    k = np.array([1 / 5.0, 1 / 30.0, -1 / 30.0, 1 / 1e4, 0.0])
    va = apex_speed(k, ggv)
    assert np.allclose(va[:3] ** 2 * np.abs(k[:3]),
                       ggv.ay_max(va[:3], np.sign(k[:3])), rtol=1e-12)
    assert va[2] < va[1]  # the weaker right-hand limit
    assert va[3] == 40.0 and va[4] == 40.0  # nearly straight: top speed


def test_the_profile_never_exceeds_the_apex_speed_nor_the_envelope():
    rng = np.random.default_rng(0)
    k = np.convolve(rng.normal(0.0, 0.08, 800), np.ones(25) / 25, mode="same")
    v = np.array([0.0, 15.0, 30.0])
    ggv = GGV(speeds=v, ay_left=np.array([12.0, 13.0, 13.5]), ay_right=np.array([11.5, 12.5, 13.0]),
              ax_drive=np.array([8.0, 6.0, 3.0]), ax_brake=np.full(3, 12.0), v_max=30.0)
    for closed in (False, True):
        p = speed_profile(k, 1.0, ggv, closed=closed, v_start=None if closed else 0.0)
        assert np.all(p.v <= p.v_apex + 1e-12)
        assert np.all(np.abs(p.ay) <= ggv.ay_max(p.v, np.sign(k)) * (1 + 1e-9))
        # each step's acceleration within what the envelope allows at its start (forward) or end (brakes)
        vi, vj = p.v[:-1], p.v[1:]
        acc = (vj ** 2 - vi ** 2) / 2.0
        assert np.all(acc <= ggv.drive(vi, vi ** 2 * k[:-1], np.sign(k[:-1])) + 1e-9)
        assert np.all(-acc <= ggv.brake(vj, vj ** 2 * k[1:], np.sign(k[1:])) + 1e-9)


def test_a_lap_of_a_course_sums_its_sectors():
    course = Course([Segment("straight", 50.0), Segment("turn_left", math.pi * 10.0, 10.0, 180.0),
                     Segment("straight", 50.0)], sectors=(60.0, 80.0), cone_spacing=0.0)
    res = lap(course, GGV.constant(12.0, 6.0, 12.0), centre_line(course, 0.5))
    assert len(res.sectors) == 3
    assert sum(res.sectors) == pytest.approx(res.lap_time, rel=1e-12)
    assert res.profile.v[0] == 0.0  # a standing start
    # the hairpin at its apex speed sqrt(ay R)
    mid = np.argmin(np.abs(res.line.s - (50.0 + 5.0 * math.pi)))
    assert res.profile.v[mid] == pytest.approx(math.sqrt(120.0), rel=1e-3)


@pytest.fixture(scope="module")
def shipped(car):
    return envelope(car, coupling=0.0, mu=0.8)


def test_the_shipped_cars_envelope_has_plausible_figures(shipped):
    g = shipped.g
    v, al, ar, ad, ab = shipped.figures((15.0,))[0]
    assert 1.2 < al / g < 1.8 and 1.2 < ar / g < 1.8, (al / g, ar / g)  # skidpad: 1.36 g (dil events)
    assert 0.3 < ad / g < 1.3, ad / g
    assert 1.2 < ab / g < 2.0, ab / g
    # the engine: less drive at speed; a top speed in the last gear
    assert np.interp(30.0, shipped.speeds, shipped.ax_drive) < np.interp(12.0, shipped.speeds, shipped.ax_drive)
    assert 30.0 < shipped.v_max < 60.0
    assert shipped.ax_drive[-1] == 0.0


def test_the_envelope_is_cached_per_car_coupling_and_friction(car, shipped):
    assert envelope(car, coupling=0.0, mu=0.8) is shipped
