"""Scripted maneuvers (thesis 4.3, tables 4.6-4.8): file format, metrics and runner."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dil_app.config.maneuver_file import MANEUVERS_DIR, load_maneuver, maneuver_files
from dil_app.config.vehicle_file import load_vehicle
from dil_app.driver import maneuver_metrics as MM
from dil_app.driver.maneuver_driver import format_result, run_maneuver
from dil_app.errors import ConfigError
from dil_app.track.maneuver import SteerRamp, SteerSine
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import FixedCoupling
from dil_app.vehicle.pack import Car

NAMES = [f"{m}_{d}" for m in ("corner_exit", "step_steer", "lane_change") for d in ("left", "right")]
T = np.arange(0.0, 10.0, 0.01)  # 100 Hz, like the recorded rows


# --- metrics on synthetic signals ------------------------------------------------------------

@pytest.mark.parametrize("gain", [0.8, -0.8])
def test_first_order_step_rise_time_is_2_2_tau_without_overshoot(gain):
    tau, t0 = 0.15, 2.0
    y = np.where(T >= t0, gain * (1 - np.exp(-(T - t0) / tau)), 0.0)
    r = MM.step_response(T, y, t0, 8.0)
    assert r.rise_time == pytest.approx(math.log(9) * tau, rel=0.02)  # ln 9 tau = 2.197 tau
    assert r.overshoot == pytest.approx(0.0, abs=1e-6)
    assert r.settled == pytest.approx(gain, rel=1e-6)


def test_second_order_step_overshoot_and_rise_time():
    zeta, wn, t0 = 0.4, 8.0, 1.0
    wd = wn * math.sqrt(1 - zeta**2)
    s = np.clip(T - t0, 0.0, None)
    y = np.where(T >= t0, 1 - np.exp(-zeta * wn * s) * (np.cos(wd * s) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * s)), 0.0)
    r = MM.step_response(T, 0.5 + 2.0 * y, t0, 6.0)  # offset and scale must not matter
    assert r.overshoot == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=0.01)
    assert r.t_peak == pytest.approx(t0 + math.pi / wd, abs=0.011)
    # reference: the exact 10-90 % crossings of the analytic response, found finely
    tf = np.arange(0.0, 2.0, 1e-5)
    yf = 1 - np.exp(-zeta * wn * tf) * (np.cos(wd * tf) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * tf))
    ref = tf[np.argmax(yf >= 0.9)] - tf[np.argmax(yf >= 0.1)]
    assert r.rise_time == pytest.approx(ref, abs=2e-3)


def test_peak_abs_and_mean_abs():
    y = np.sin(2 * np.pi * 0.5 * T) * np.where(T > 5, 2.0, 1.0)
    p, tp = MM.peak_abs(T, y)
    assert p == pytest.approx(2.0, abs=1e-3) and tp > 5
    assert MM.peak_abs(T, y, 0.0, 4.9)[0] == pytest.approx(1.0, abs=1e-3)
    assert MM.mean_abs(T, np.full_like(T, -3.0), 1.0, 2.0) == 3.0
    assert math.isnan(MM.peak_abs(T, y, 20.0, 30.0)[0])


def test_lateral_deviation_perpendicular_to_heading():
    h = math.radians(30.0)
    s = 20.0 * T  # along the heading
    off = 3.5 * np.sin(np.pi * np.clip(T - 2.0, 0, 2) / 2.0)  # a 3.5 m bump to the left
    x = 100 + s * math.cos(h) - off * math.sin(h)
    y = -50 + s * math.sin(h) + off * math.cos(h)
    assert MM.lateral_deviation(T, x, y, h, 1.0, 8.0) == pytest.approx(3.5, abs=1e-3)
    assert MM.lateral_deviation(T, x, y, h, 0.0, 1.5) == pytest.approx(0.0, abs=1e-9)


def test_lost_control_detects_spin_heading_and_area_but_not_a_spike():
    z = np.zeros_like(T)
    spike = np.where((T > 3) & (T < 3.1), 0.5, 0.0)  # 0.1 s over the threshold: not a spin
    assert not MM.lost_control(T, spike, z, z, z, z, (0, 0), 200).lost
    slide = np.where(T > 4, 0.6, 0.0)
    lc = MM.lost_control(T, slide, z, z, z, z, (0, 0), 200)
    assert lc.lost and "spin" in lc.reason and lc.time == pytest.approx(4.01, abs=0.011)
    yaw = np.clip(2.0 * (T - 6.0), 0.0, 4.0)  # yawing round to 4 rad off the expected heading
    lc = MM.lost_control(T, z, yaw, z, z, z, (0, 0), 200)
    assert lc.lost and "heading" in lc.reason
    lc = MM.lost_control(T, z, z, z, 30.0 * T, z, (0, 0), 200)
    assert lc.lost and "test area" in lc.reason and lc.time == pytest.approx(200 / 30, abs=0.011)


def test_expected_yaw_neutral_steer_and_friction_cap():
    v = np.full_like(T, 10.0)
    d = np.full_like(T, 0.016)  # v d / L = 0.1 rad/s at L = 1.6 m
    assert MM.expected_yaw(T, v, d, 1.6, 0.8 * 9.81)[-1] == pytest.approx(0.1 * T[-1], rel=1e-6)
    d = np.full_like(T, -0.5)  # far past the limit: grip / v
    assert MM.expected_yaw(T, v, d, 1.6, 0.8 * 9.81)[-1] == pytest.approx(-0.8 * 9.81 / 10 * T[-1], rel=1e-6)


def test_a_long_limit_corner_is_not_lost_control(awd, tmp_path):
    """The heading test's cap is the tires' grip, not mu_road g: 12 s on a circle at ~1.35 g on
    the 0.8 road (the corner exit's steady state, held) is a car in control."""
    p = _write(tmp_path, """
name: long_corner
start: {speed: 40.0, gear: 0}
road_mu: 0.8
area_half_size: 800.0
events:
  - at: 0.0
    steer: {to: 60.0, over: 0.5}
    speed: {hold: 40.0}
  - at: 12.0
    label: end
    end: true
""")
    r = run_maneuver(awd, load_maneuver(p), FixedCoupling(0.0))
    assert np.abs(r.rows[:, L.O_AY]).max() > 12.0  # at the limit, well past 0.8 g
    assert r.status == "completed" and not r.figures.lost.lost, r.message


# --- the files ----------------------------------------------------------------------------------

def test_every_maneuver_exists_left_and_right_and_loads():
    assert sorted(p.stem for p in maneuver_files()) == sorted(NAMES)
    for name in NAMES:
        m = load_maneuver(MANEUVERS_DIR / f"{name}.yaml")
        assert m.name == name and m.direction == name.rsplit("_", 1)[1]
        assert m.events[-1].end and m.road_mu == 0.8


@pytest.mark.parametrize("base", ["corner_exit", "step_steer", "lane_change"])
def test_right_is_the_left_definition_mirrored(base):
    left, right = load_maneuver(f"{base}_left"), load_maneuver(f"{base}_right")
    assert left.events == right.events and left.start == right.start
    assert (left.steer_sign, right.steer_sign) == (1.0, -1.0)
    assert any(isinstance(e.steer, (SteerRamp, SteerSine)) for e in left.events)


def _write(tmp_path, text: str):
    p = tmp_path / "m.yaml"
    p.write_text(text)
    return p


GOOD = """
start: {speed: 40.0}
events:
  - at: 0.0
    steer: {to: 60.0, over: 0.5}
    speed: {hold: 40.0}
  - after: 1.0
    end: true
"""


@pytest.mark.parametrize("bad, field, words", [
    (GOOD.replace("steer: {to", "stear: {to"), "events[0].stear", "did you mean 'steer'"),
    (GOOD.replace("over: 0.5", "over: -1"), "events[0].steer.over", ">= 0.0"),
    (GOOD.replace("to: 60.0", "to: 1000.0"), "events[0].steer.to", "<= 360.0"),
    (GOOD.replace("hold: 40.0", "hold: -5"), "events[0].speed.hold", ">= 0.0"),
    (GOOD.replace("speed: {hold: 40.0}", "speed: faster"), "events[0].speed", "accelerate"),
    (GOOD.replace("after: 1.0", "after: 1.0\n    gear: 12"), "events[1].gear", "0..8"),
    (GOOD.replace("after: 1.0", "after: 1.0\n    at: 2.0"), "events[1]", "exactly one trigger"),
    (GOOD.replace("after: 1.0", "when: {speed_above: 50, speed_below: 10}"), "events[1].when", "exactly one"),
    (GOOD.replace("start:", "road_mu: 5\nstart:"), "road_mu", "<= 2.0"),
    (GOOD.replace("start:", "direction: up\nstart:"), "direction", "left or right"),
    (GOOD.replace("start:", "lenght: 3\nstart:"), "lenght", "unknown field"),
    (GOOD.replace("    end: true\n", "    end: maybe\n"), "events[1].end", "true or false"),
    (GOOD.replace("    end: true\n", "    label: x\n"), "events", "end: true"),
    (GOOD + "analysis:\n  response: {start: a, end: b}\n", "analysis.response.start", "no event labelled"),
])
def test_bad_maneuver_file_is_one_line_naming_file_and_field(tmp_path, bad, field, words):
    p = _write(tmp_path, bad)
    with pytest.raises(ConfigError) as e:
        load_maneuver(p)
    msg = str(e.value)
    assert "\n" not in msg and str(p) in msg and e.value.field == field and words in msg, msg


def test_good_file_loads(tmp_path):
    m = load_maneuver(_write(tmp_path, GOOD))
    assert m.name == "m" and len(m.events) == 2 and m.area_half_size == 200.0


# --- running them -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def awd() -> Car:
    return Car.from_vehicle(load_vehicle(None))


@pytest.fixture(scope="module")
def runs(awd):
    return {n: run_maneuver(awd, load_maneuver(n), FixedCoupling(5000.0)) for n in NAMES}


@pytest.mark.parametrize("name", NAMES)
def test_each_maneuver_runs_to_its_end_time_with_finite_figures(runs, name):
    m = load_maneuver(name)
    r = runs[name]
    end_at = m.events[-1].trigger.t
    assert r.completed and r.status in ("completed", "lost control")
    assert r.end_time == pytest.approx(end_at, abs=0.011)
    assert len(r.rows) == pytest.approx(end_at / 0.01, abs=1)
    assert np.isfinite(r.rows).all()
    f = r.figures
    for x in (f.peak_beta, f.peak_beta_rate, f.peak_ay, f.final_speed):
        assert math.isfinite(x)
    # windowed figures: finite when the car got through the window in control
    if m.analysis.response is not None and not (f.lost.lost and f.lost.time < r.response_window[1]):
        for x in (f.yaw_rate_rise_time, f.yaw_rate_overshoot, f.yaw_rate_settled, f.settled_ay):
            assert math.isfinite(x)
    text = format_result(r)
    assert name in text and "peak body slip angle" in text and "nan" not in text


def test_step_steer_with_the_coupling_locked_completes_in_control(runs):
    for d in ("left", "right"):
        r = runs[f"step_steer_{d}"]
        assert r.status == "completed", r.message
        f = r.figures
        assert 0.0 < f.peak_beta < 0.35 and 5.0 < f.settled_ay < 16.0
        assert 0.0 < f.yaw_rate_rise_time < 1.0


def test_left_and_right_step_steer_are_nearly_mirror_images(runs):
    a, b = runs["step_steer_left"], runs["step_steer_right"]
    # the CG is 13 mm right of centre: close, not identical
    assert a.figures.settled_ay == pytest.approx(b.figures.settled_ay, rel=0.05)
    assert a.figures.yaw_rate_settled == pytest.approx(b.figures.yaw_rate_settled, rel=0.05)
    assert a.figures.peak_beta == pytest.approx(b.figures.peak_beta, rel=0.2)
    ya, yb = a.rows[:, L.O_YAW_RATE], b.rows[:, L.O_YAW_RATE]
    assert ya.max() > 0.3 and yb.min() < -0.3  # left turns left, right turns right


def test_a_car_that_cannot_do_it_is_a_result_not_a_crash():
    rwd = Car.from_vehicle(load_vehicle("fs_racecar_rwd"))
    r = run_maneuver(rwd, load_maneuver("lane_change_left"), FixedCoupling(0.0))  # thesis 5.1.2: RWD cannot
    assert r.status == "lost control" and r.lost_control and r.figures.lost.reason
    assert "lost control" in format_result(r)


def test_leaving_the_test_area_stops_the_run(awd, tmp_path):
    p = _write(tmp_path, GOOD.replace("start:", "area_half_size: 5.0\nstart:").replace("after: 1.0", "after: 3.0"))
    r = run_maneuver(awd, load_maneuver(p), FixedCoupling(0.0))
    assert r.status == "lost control" and "test area" in r.message and r.end_time < 1.0


SPEED_TRIGGER = """
name: speed_trigger
start: {speed: 20.0}
events:
  - at: 0.0
    label: go
    speed: accelerate
  - when: {speed_above: 40.0}
    label: second_gear
    gear: 2
    speed: accelerate
  - after: 0.5
    label: sine
    steer: {sine: 45.0, period: 2.0, cycles: 1}
  - after: 2.0
    label: sine_done
  - at: 6.0
    label: end
    end: true
"""


def test_speed_trigger_and_fixed_gear(awd, tmp_path):
    r = run_maneuver(awd, load_maneuver(_write(tmp_path, SPEED_TRIGGER)), FixedCoupling(5000.0))
    t2 = r.event_times["second_gear"]
    R = r.rows
    i = int(np.argmax(R[:, L.O_TIME] >= t2 - 1e-9))  # the row the driver saw when it fired
    assert R[i, L.O_SPEED] * 3.6 > 40.0 >= R[i - 1, L.O_SPEED] * 3.6
    assert r.event_times["sine"] == pytest.approx(t2 + 0.5, abs=1e-6)
    after = R[(R[:, L.O_TIME] > t2 + 0.3) & (R[:, L.O_TIME] < r.event_times["sine_done"]), L.O_GEAR]
    assert set(np.unique(after)) <= {2.0}


@pytest.mark.parametrize("gear, accel", [(1, 3.0), (2, 4.0), (3, 2.0)])
def test_accelerate_makes_the_acceleration_it_asks_for(awd, tmp_path, gear, accel):
    """"accelerate" at ``accel_max`` moves the car's mass *and* its rotating drivetrain (~200 kg
    more in 1st gear): asked for a, the car makes a (within 10 %) in a straight line; with the
    bare mass in the feed-forward it made 58 % of it in 1st gear and 71 % in 2nd."""
    p = _write(tmp_path, f"""
name: straight_accel
start: {{speed: 30.0, gear: {gear}}}
road_mu: 0.8
area_half_size: 800.0
events:
  - at: 0.0
    gear: {gear}
    speed: accelerate
  - at: 2.0
    label: end
    end: true
""")
    r = run_maneuver(awd, load_maneuver(p), FixedCoupling(0.0), driver={"accel_max": accel})
    t, v = r.rows[:, L.O_TIME], r.rows[:, L.O_SPEED]
    sel = (t > 0.5) & (t < 1.9)
    a = np.polyfit(t[sel], v[sel], 1)[0]  # [m/s^2] mean acceleration
    assert a == pytest.approx(accel, rel=0.10)
