"""FSAE sanity events (acceleration, skidpad) driven by the closed-loop virtual drivers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dil_app.config.vehicle_file import load_vehicle
from dil_app.runtime import events as E
from dil_app.vehicle import layout as L
from dil_app.vehicle.pack import Car


@pytest.fixture(scope="module")
def awd() -> Car:
    return Car.from_vehicle(load_vehicle(None))


@pytest.fixture(scope="module")
def rwd() -> Car:
    return Car.from_vehicle(load_vehicle("fs_racecar_rwd"))


@pytest.fixture(scope="module")
def accel_awd(awd):
    trace: list = []
    return E.acceleration(awd, _trace=trace), np.array(trace)


@pytest.fixture(scope="module")
def skid_awd(awd):
    return E.skidpad(awd)


# --- acceleration -------------------------------------------------------------------

def test_acceleration_default_car_time_and_trap_speed(accel_awd):
    r, _ = accel_awd
    assert r.finished, r.reason
    assert 3.7 <= r.time_s <= 4.8
    v_trap = r.trap_speed_kmh / 3.6
    v_mean = 75.0 / r.time_s
    # accelerating all the way: the trap speed beats the mean speed, and cannot exceed
    # what constant acceleration from rest would give (2x the mean) by much
    assert v_mean < v_trap < 2.2 * v_mean
    assert 90.0 < r.trap_speed_kmh < 115.0
    assert abs(r.launch_rpm - E.LAUNCH_RPM) < 200.0


def test_acceleration_reaches_the_gate_and_stays_straight(accel_awd):
    r, tr = accel_awd
    last = tr[-1]
    assert last[L.O_X] >= 75.0 - 0.5  # the last 10 ms block crossed the gate
    assert np.max(np.abs(tr[:, L.O_Y])) < 0.2  # steering held it on the line
    assert np.max(np.abs(tr[:, L.O_YAW])) < math.radians(2.0)


def test_acceleration_shifts_at_the_rev_limiter(awd, accel_awd):
    r, tr = accel_awd
    limit = awd.vehicle.params.engine.rev_limit
    assert len(r.shifts) >= 1
    assert r.shifts == sorted(r.shifts) and all(0.0 < s < r.time_s for s in r.shifts)
    t_rel = tr[:, L.O_TIME] - (tr[0, L.O_TIME] - E.CHUNK * awd.dt)  # time since release start
    for s in r.shifts:
        k = int(np.argmin(np.abs(t_rel - s)))
        assert tr[k, L.O_ENGINE_RPM] >= limit - E.SHIFT_MARGIN_RPM - 1.0  # decided at the limiter
    # engine never far above the limiter (fuel cut) and gears actually engaged in order
    assert np.max(tr[:, L.O_ENGINE_RPM]) < limit + 300.0
    gears = tr[:, L.O_GEAR]
    engaged = [int(g) for g in gears if g > 0]
    assert engaged == sorted(engaged) and engaged[-1] == 1 + len(r.shifts)


def test_acceleration_rwd_is_not_faster_than_locked_awd(rwd, accel_awd):
    r_awd, _ = accel_awd
    r_rwd = E.acceleration(rwd)
    assert r_rwd.finished, r_rwd.reason
    assert r_rwd.time_s >= r_awd.time_s
    assert r_rwd.peak_slip_rear > r_awd.peak_slip_rear  # half the driven tires: more wheelspin


def test_acceleration_shorter_distance_is_quicker_and_deterministic(awd, accel_awd):
    r, _ = accel_awd
    again = E.acceleration(awd)
    assert again == r  # same car, same result, bit for bit
    short = E.acceleration(awd, distance=20.0)
    assert short.finished and short.time_s < r.time_s and short.trap_speed_kmh < r.trap_speed_kmh


# --- skidpad ------------------------------------------------------------------------

def test_skidpad_default_car_lateral_acceleration(skid_awd):
    r = skid_awd
    assert r.finished, r.reason
    assert 1.2 <= r.lateral_g <= 1.6
    assert abs(r.measured_ay_g - r.lateral_g) < 0.1  # the accelerometer agrees with v^2/R
    assert r.lap_time_s == pytest.approx(2.0 * math.pi * 9.125 / r.speed)
    assert 0.0 < r.steer_wheel_deg < 100.0  # left circle: steering left, inside the travel
    assert abs(r.beta_deg) < 10.0
    assert r.sim_time_s <= 120.0


def test_skidpad_right_mirrors_left(awd, skid_awd):
    right = E.skidpad(awd, direction="right")
    assert right.finished, right.reason
    assert right.lateral_g == pytest.approx(skid_awd.lateral_g, rel=0.03)
    assert right.steer_wheel_deg == pytest.approx(skid_awd.steer_wheel_deg, rel=0.05)
    with pytest.raises(ValueError):
        E.skidpad(awd, direction="up")


def test_skidpad_less_grip_less_lateral_g_and_deterministic(awd, skid_awd):
    assert E.skidpad(awd) == skid_awd
    slippery = E.skidpad(awd, mu=0.6)
    assert slippery.finished, slippery.reason
    assert slippery.lateral_g < skid_awd.lateral_g - 0.15
