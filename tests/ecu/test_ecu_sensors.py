"""ECU sensor models and estimators (thesis 3.2, 3.3, 3.6) against hand numbers and a real run.

Expected values come from the thesis's sensor facts (10 ms IMU, 5 Hz GPS, 10-bit ADC on 5 V,
0-1000 psi as 0-5 V, 32 / 8 teeth, eq. 3.3 with its 48 ms lag) and the calibration file's
numbers, computed here by hand rather than through the code under test.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dil_app.config.ecu_calibration import DEFAULT_SENSORS, load_estimator_calibration, load_sensor_params
from dil_app.config.network_file import default_net_path, load_slip_net
from dil_app.config.yaml_file import read_yaml
from dil_app.ecu.contract import ECU_PERIOD, Readings
from dil_app.ecu.estimators import SLIP_ESTIMATORS, Estimator, NetSlip, make_slip_estimator
from dil_app.ecu.sensors import GearSensor, Sensors
from dil_app.errors import ConfigError
from dil_app.vehicle import layout as L

RAW = read_yaml(DEFAULT_SENSORS)
LSB = 5.0 / 1024.0  # [V] 10-bit ADC on the 5 V reference (3.2)
PSI = 6894.757293168e-6  # [MPa] per psi
DT = ECU_PERIOD
MODEL_DT = 0.001


@pytest.fixture(scope="module")
def params():
    return load_sensor_params()


@pytest.fixture(scope="module")
def quiet(params):
    """The calibration with every noise source off (biases stay 0)."""
    r = dataclasses.replace
    return r(params,
             imu=r(params.imu, noise_ax=0.0, noise_ay=0.0, noise_yaw_rate=0.0),
             gps=r(params.gps, noise=0.0),
             steering=r(params.steering, noise=0.0), brake_front=r(params.brake_front, noise=0.0),
             brake_rear=r(params.brake_rear, noise=0.0), throttle=r(params.throttle, noise=0.0),
             gear=r(params.gear, noise=0.0))


def rows(t0: float, n: int = 10, **cols) -> np.ndarray:
    """``n`` model rows at 1 ms after ``t0``; keyword columns by O_ name (arrays or scalars)."""
    O = np.zeros((n, L.O_SIZE))
    O[:, L.O_TIME] = t0 + MODEL_DT * np.arange(1, n + 1)
    for name, v in cols.items():
        if name == "omega":
            O[:, L.O_OMEGA:L.O_OMEGA + 4] = np.asarray(v, float).reshape(-1, 4) if np.ndim(v) > 1 else v
        else:
            O[:, getattr(L, f"O_{name.upper()}")] = v
    return O


def ticks(sensors: Sensors, n: int, t0: float = 0.0, **cols) -> list[Readings]:
    """Run ``n`` ECU ticks of steady rows through ``sensors``."""
    out = []
    for k in range(n):
        blk = rows(t0 + k * DT, **cols)
        out.append(sensors.read(blk[-1, L.O_TIME], blk))
    return out


TRUTH = np.zeros(L.O_SIZE)  # a simulator row for the oracle slip estimator


def readings(t: float, **kw) -> Readings:
    base = dict(t=t, ax=0.0, ay=0.0, yaw_rate=0.0, imu_age=0.0, wheel_speed=np.zeros(4), engine_speed=0.0,
                gps_speed=0.0, gps_new=False, steer_angle=0.0, brake_pressure_front=0.0,
                brake_pressure_rear=0.0, throttle=0.0, gear=0, coupling_feedback=0.0, coupling_age=0.0)
    base.update(kw)
    return Readings(**base)


# ----------------------------------------------------------------------------- calibration file

def test_calibration_file_matches_thesis(params):
    assert params.imu.period == 0.010  # 3.2.5
    assert params.gps.period == 0.200  # 3.6.1, 5 Hz
    assert (params.adc.bits, params.adc.reference) == (10, 5.0)  # 3.2
    assert params.wheel_speed.teeth == 32 and params.engine_speed.teeth == 8  # 3.3.1, 3.3.2
    assert params.brake_front.to_volts(1000.0) == pytest.approx(5.0)  # MSP300: 1000 psi = 5 V
    assert params.brake_front.to_volts(0.0) == pytest.approx(0.0)
    assert params.steering.value_hi - params.steering.value_lo == pytest.approx(200.0)  # 3.2.1
    assert load_estimator_calibration().yaw_delay == 0.048  # 3.6.5


def test_bad_calibration_names_file_and_field(tmp_path):
    bad = dict(RAW)
    bad["gps"] = {**RAW["gps"], "period": -0.2}
    p = tmp_path / "sensors.yaml"
    import yaml
    p.write_text(yaml.safe_dump(bad))
    with pytest.raises(ConfigError, match=r"sensors\.yaml: gps\.period: must be > 0"):
        load_sensor_params(p)
    bad["gps"] = RAW["gps"]
    bad["steering"] = {**RAW["steering"], "cut_bias": "floating"}
    p.write_text(yaml.safe_dump(bad))
    with pytest.raises(ConfigError, match=r"steering\.cut_bias"):
        load_sensor_params(p)


# ----------------------------------------------------------------------------- IMU

def test_imu_every_10ms_quantised(quiet):
    s = Sensors(quiet)
    ax, ay, r = 1.23456, -7.8912, 0.43219
    out = ticks(s, 20, ax=ax, ay=ay, yaw_rate=r)
    assert all(rd.imu_age == 0.0 for rd in out)  # a fresh frame at every 10 ms tick
    qa, qr = quiet.imu.accel_resolution, quiet.imu.yaw_rate_resolution
    assert qa == pytest.approx(0.0001274 * 9.80665, rel=1e-4)  # the DBC's 0.0001274 g per bit
    assert qr == pytest.approx(math.radians(0.005), rel=1e-4)  # and 0.005 deg/s per bit
    for got, true, q in ((out[-1].ax, ax, qa), (out[-1].ay, ay, qa), (out[-1].yaw_rate, r, qr)):
        assert got / q == pytest.approx(round(got / q), abs=1e-6)  # on the resolution grid
        assert abs(got - true) <= q / 2 + 1e-12
    # standalone sample for the CAN encoder, with bias and saturation at the range
    s2 = Sensors(dataclasses.replace(quiet, imu=dataclasses.replace(quiet.imu, bias_ax=0.5)))
    row = rows(0.0, 1, ax=1.0, ay=60.0, yaw_rate=-3.0)[0]
    a_lim, r_lim = quiet.imu.accel_range, quiet.imu.yaw_rate_range
    assert s2.imu(row) == pytest.approx((1.5, round(a_lim / qa) * qa, -round(r_lim / qr) * qr), abs=1e-3)
    assert s2.imu(row)[0] == pytest.approx(round(1.5 / qa) * qa, abs=1e-12)


def test_imu_slower_frame_rate_ages(quiet):
    s = Sensors(dataclasses.replace(quiet, imu=dataclasses.replace(quiet.imu, period=0.020)))
    ages = [rd.imu_age for rd in ticks(s, 6, ax=1.0)]
    assert ages == pytest.approx([0.0, 0.01, 0.0, 0.01, 0.0, 0.01])


def test_imu_noise_seeded(params):
    a = [rd.ax for rd in ticks(Sensors(params, seed=7), 200, ax=2.0)]
    b = [rd.ax for rd in ticks(Sensors(params, seed=7), 200, ax=2.0)]
    c = [rd.ax for rd in ticks(Sensors(params, seed=8), 200, ax=2.0)]
    assert a == b and a != c
    assert np.std(a) == pytest.approx(params.imu.noise_ax, rel=0.25)
    q = params.imu.accel_resolution
    assert np.allclose(np.round(np.array(a) / q), np.array(a) / q)


# ----------------------------------------------------------------------------- GPS

def test_gps_5hz(params):
    s = Sensors(params, seed=3)
    v = np.linspace(10.0, 12.0, 100)
    out = []
    for k in range(100):
        blk = rows(k * DT, speed=v[k])
        out.append(s.read(blk[-1, L.O_TIME], blk))
    new = [k for k, rd in enumerate(out) if rd.gps_new]
    assert new[:2] == [0, 19]  # the first tick (t = 0.01 s), then on the 0.2 s grid of the receiver
    assert np.diff(new[1:]).tolist() == [20] * (len(new) - 2)  # every 0.2 s
    for a, b in zip(new, new[1:]):  # held between fixes
        assert len({rd.gps_speed for rd in out[a:b]}) == 1
        assert out[a].gps_speed == pytest.approx(v[a], abs=5 * params.gps.noise)


# ----------------------------------------------------------------------------- analog channels

def test_adc_steps_in_units(quiet):
    s = Sensors(quiet)
    deg_step = LSB * 200.0 / 4.0  # 0.5-4.5 V over +-100 deg
    psi_step = LSB * 1000.0 / 5.0
    sw = np.radians(np.linspace(-90.0, 90.0, 211))
    p = np.linspace(0.0, 5.0, 211)  # [MPa]
    st, pf = [], []
    for k in range(len(sw)):
        blk = rows(k * DT, steer_wheel=sw[k], p_brake_f=p[k], p_brake_r=p[k])
        rd = s.read(blk[-1, L.O_TIME], blk)
        st.append(math.degrees(rd.steer_angle))
        pf.append(rd.brake_pressure_front / PSI)
        assert rd.adc_volts["steering"] / LSB == pytest.approx(round(rd.adc_volts["steering"] / LSB))
        assert abs(math.degrees(rd.steer_angle) - math.degrees(sw[k])) <= deg_step / 2 + 1e-9
        assert abs(rd.brake_pressure_front - p[k]) <= psi_step / 2 * PSI + 1e-12
    for vals, step in ((st, deg_step), (pf, psi_step)):
        d = np.diff(vals) / step
        assert np.allclose(d, np.round(d), atol=1e-6)  # only whole ADC steps
    assert deg_step == pytest.approx(0.244140625)
    # 711 psi design maximum (3.2.2) reads within half a step
    blk = rows(10.0, p_brake_f=711 * PSI, throttle=0.5)
    rd = s.read(blk[-1, L.O_TIME], blk)
    assert rd.brake_pressure_front / PSI == pytest.approx(711.0, abs=psi_step / 2)
    assert rd.throttle == pytest.approx(0.5, abs=LSB / 4.0 / 2)


@pytest.mark.parametrize("channel, rail, field", [
    ("steering", 0.0, "steer_angle"), ("brake_front", 0.0, "brake_pressure_front"),
    ("brake_rear", 0.0, "brake_pressure_rear"), ("throttle", 0.0, "throttle"), ("gear", 5.0, None)])
def test_severed_line_reads_bias_rail(params, channel, rail, field):
    s = Sensors(params, seed=1)
    live = dict(steer_wheel=0.5, p_brake_f=2.0, p_brake_r=1.5, throttle=0.6, gear=3)
    before = ticks(s, 10, **live)[-1]
    assert channel not in before.adc_fault
    s.cut(channel)
    cut = ticks(s, 10, t0=0.1, **live)
    expect = min(rail, 1023 * LSB)  # full scale is code 1023
    assert all(rd.adc_volts[channel] == pytest.approx(expect) for rd in cut)
    if channel in ("steering", "throttle", "gear"):  # outside the working range: flagged
        assert all(channel in rd.adc_fault for rd in cut)
    if field == "steer_angle":
        assert cut[-1].steer_angle == pytest.approx(math.radians(-100.0))  # saturated
    elif field is not None:
        assert getattr(cut[-1], field) == 0.0  # 0 psi / closed throttle
    else:
        assert all(rd.gear == 3 for rd in cut)  # no valid band: the last gear is held
    s.restore(channel)
    after = ticks(s, 10, t0=0.2, **live)[-1]
    assert channel not in after.adc_fault
    assert after.adc_volts[channel] == pytest.approx(before.adc_volts[channel], abs=0.25)
    with pytest.raises(ValueError):
        s.cut("horn")


# ----------------------------------------------------------------------------- gear position

def test_gear_debounce_rejects_one_tick_glitch(quiet):
    g = quiet.gear
    volts = [LSB * round(v / LSB) for v in g.volts]
    for gear, v in enumerate(volts):
        for glitch in [0.0, 1023 * LSB] + volts:
            gs = GearSensor(g, quiet.adc)
            seq = [v] * 5 + [glitch] + [v] * 15
            out = [gs.update(k * DT, x) for k, x in enumerate(seq)]
            assert set(out) == {gear}, (gear, glitch, out)


def test_gear_debounce_accepts_real_shift_within_60ms(quiet):
    g = quiet.gear
    volts = [LSB * round(v / LSB) for v in g.volts]
    limit = 6  # ticks: filter settling + debounce_ticks, documented in sensors.yaml
    assert g.debounce_ticks == 4
    for a in range(len(volts)):
        for b in (a - 1, a + 1):
            if not 0 <= b < len(volts):
                continue
            gs = GearSensor(g, quiet.adc)
            seq = [volts[a]] * 5 + [volts[b]] * 10
            out = [gs.update(k * DT, x) for k, x in enumerate(seq)]
            k_acc = out.index(b)
            assert set(out[:k_acc]) == {a}
            assert 5 + g.debounce_ticks - 1 <= k_acc <= 5 + limit - 1  # after >= 4 ticks, within 60 ms


def test_gear_sensor_through_a_model_shift(params):
    """2nd -> 3rd as the model does it (80 ms in neutral): never reads N, 3rd within 60 ms."""
    s = Sensors(params, seed=11)
    gear = np.r_[np.full(300, 2), np.zeros(80), np.full(300, 3)]
    out = []
    for k in range(len(gear) // 10):
        blk = rows(k * DT, gear=gear[10 * k:10 * k + 10])
        out.append(s.read(blk[-1, L.O_TIME], blk).gear)
    assert 0 not in out
    k3 = out.index(3)
    assert out[:k3] == [2] * k3
    assert (k3 + 1) * DT - 0.380 <= 0.060 + 1e-9  # 3rd engaged at t = 0.380 s
    assert set(out[k3:]) == {3}  # noise never flips it back


# ----------------------------------------------------------------------------- wheel / engine speed

@pytest.mark.parametrize("w", [5.0, 20.0, 60.0, 150.0])
def test_wheel_speed_exact_at_steady_speed(params, w):
    s = Sensors(params, seed=2)
    pitch = 2 * math.pi / 32
    out = ticks(s, 30, omega=w, engine_rpm=6000.0)
    # valid from the first tick after two edges have passed
    first = math.ceil((2 * pitch / w + MODEL_DT) / DT)
    for rd in out[first:]:
        period = pitch / w
        tol = params.wheel_speed.timer_resolution / period * w * 1.01
        assert rd.wheel_speed == pytest.approx(np.full(4, w), abs=tol)
        assert rd.engine_speed == pytest.approx(6000.0 / 60 * 2 * math.pi, rel=1e-4)


def test_wheel_speed_updates_only_on_edges_and_lags_at_low_speed(quiet):
    s = Sensors(quiet, seed=4)
    pitch = 2 * math.pi / 32  # 0.196 rad
    w0, w1 = 4.0, 8.0  # [rad/s] one edge per 49 ms, then per 25 ms
    out = ticks(s, 40, omega=w0)
    assert out[-1].wheel_speed[0] == pytest.approx(w0, rel=1e-4)
    fl = s.wheels[0]
    angle0 = fl.angle  # [teeth]
    after = ticks(s, 20, t0=0.4, omega=w1)
    fl_read = [rd.wheel_speed[0] for rd in after]
    # until the next edge the old period is all the TPU has
    t_next = (math.floor(angle0) + 1 - angle0) * pitch / w1
    k_next = int(t_next // DT)
    assert all(v == pytest.approx(w0, rel=1e-4) for v in fl_read[:k_next])
    # the first new edge closes a mixed period: between the two speeds; the second is exact
    t_second = t_next + pitch / w1
    assert fl_read[int(math.ceil(t_second / DT))] == pytest.approx(w1, rel=1e-4)
    assert any(w0 < v < w1 for v in fl_read) or t_next < 1e-3


def test_wheel_speed_zero_below_minimum_and_after_timeout(quiet):
    w_min = 2 * math.pi / 32 / 0.100  # [rad/s] one tooth per 100 ms
    s = Sensors(quiet, seed=5)
    slow = ticks(s, 100, omega=0.9 * w_min)
    assert all(np.all(rd.wheel_speed == 0.0) for rd in slow)  # never a valid period
    s = Sensors(quiet, seed=5)
    ticks(s, 50, omega=20.0)
    stopped = ticks(s, 15, t0=0.5, omega=0.0)
    held = [rd.wheel_speed[0] for rd in stopped]
    assert held[0] == pytest.approx(20.0, rel=1e-4)  # holds the last period ...
    assert held[-1] == 0.0  # ... until no edge for 100 ms
    k0 = held.index(0.0)
    assert 9 <= k0 <= 11


# ----------------------------------------------------------------------------- velocity estimate

def _acceleration_run(car, params, seed=0, seconds=3.0):
    """Full throttle from 3 m/s in 1st, 2nd near the limiter; 10-step chunks through sensors and estimator."""
    sen = Sensors(params, seed=seed)
    est = Estimator(car.P, load_estimator_calibration())
    S = car.initial_state(3.0, 1)
    U = car.inputs(10)
    U[:, L.U_GEAR] = 1
    U[:, L.U_THROTTLE] = 1.0
    U[:, L.U_CC_CMD] = 1000.0
    log = []
    for _ in range(int(round(seconds / DT))):
        out = car.run(S, U)
        rd = sen.read(out[-1, L.O_TIME], out)
        es = est.update(rd, out[-1])
        if out[-1, L.O_ENGINE_RPM] > 12500.0:
            U[:, L.U_GEAR] = 2
        log.append((out[-1, L.O_TIME], out[-1, L.O_SPEED], es.speed, rd.gps_new, rd.gear, out[-1, L.O_GEAR]))
    return np.array(log)


def test_velocity_estimate_tracks_acceleration_run(car, params):
    log = _acceleration_run(car, params, seed=0)
    v, v_est = log[:, 1], log[:, 2]
    assert v[-1] - v[0] > 15.0 and 2 in log[:, 4]  # it really accelerated, through a shift to 2nd
    err = v_est - v
    assert np.abs(err).max() < 0.25  # [m/s] with the calibrated IMU and GPS noise
    assert np.sqrt(np.mean(err ** 2)) < 0.10


def test_velocity_error_resets_at_each_gps_fix(car, quiet, params):
    noisy_imu = dataclasses.replace(quiet, imu=dataclasses.replace(params.imu, bias_ax=0.3))
    log = _acceleration_run(car, noisy_imu, seed=1)
    v, v_est, new = log[:, 1], log[:, 2], log[:, 3].astype(bool)
    err = v_est - v
    fixes = np.flatnonzero(new)
    assert len(fixes) == 16  # t = 0.01 (first tick), 0.2, 0.4, ... 3.0
    assert np.all(np.abs(err[fixes]) <= quiet.gps.resolution / 2 + 1e-9)  # back to the GPS value
    # in between, the 0.3 m/s^2 bias ramps the error up; worst just before each fix ~ 0.3 * 0.19 s
    for a, b in zip(fixes, fixes[1:]):
        drift = err[b - 1] - err[a]
        assert drift == pytest.approx(0.3 * 0.19, abs=0.03)


# ----------------------------------------------------------------------------- yaw reference

def test_yaw_reference_is_delta_v_over_l_48ms_earlier(car):
    P = car.P
    est = Estimator(P)
    ratio, wb = P[L.P_STEER_RATIO], P[L.P_WHEELBASE]
    v = 12.0
    k_ramp = 0.8  # [rad/s] steering-wheel ramp from t = 0
    checked = 0
    for k in range(60):
        t = (k + 1) * DT
        rd = readings(t, gps_speed=v, gps_new=(k == 0), steer_angle=k_ramp * t)
        r_ref = est.update(rd, TRUTH).yaw_ref
        if t - 0.048 >= DT:  # once the line reaches back 48 ms (before: its oldest value)
            assert r_ref == pytest.approx(k_ramp * (t - 0.048) / ratio * v / wb, abs=1e-12)
            checked += 1
        else:
            assert r_ref == pytest.approx(k_ramp * DT / ratio * v / wb, abs=1e-12)
    assert checked == 55
    # speed ramp at constant steering: ax integrated exactly by the trapezoid
    est = Estimator(P)
    sw, a = 0.5, 2.0
    for k in range(60):
        t = (k + 1) * DT
        rd = readings(t, ax=a, gps_speed=5.0 + a * t, gps_new=(k == 0), steer_angle=sw)
        r_ref = est.update(rd, TRUTH).yaw_ref
        if t - 0.048 >= DT:
            assert r_ref == pytest.approx(sw / ratio * (5.0 + a * (t - 0.048)) / wb, abs=1e-12)


def test_yaw_error_sign_follows_ay_mirror_symmetric(car):
    rng = np.random.default_rng(0)
    n = 200
    t = (np.arange(n) + 1) * DT
    sw = 1.2 * np.sin(2 * math.pi * 0.7 * t)
    r = 0.8 * np.sin(2 * math.pi * 0.7 * (t - 0.06)) + 0.02 * rng.standard_normal(n)
    ay = 9.0 * np.sin(2 * math.pi * 0.7 * (t - 0.05))
    e = {}
    for side in (1.0, -1.0):
        est = Estimator(car.P)
        e[side] = np.array([est.update(readings(t[k], gps_speed=15.0, gps_new=(k == 0), steer_angle=side * sw[k],
                                                ay=side * ay[k], yaw_rate=side * r[k]), TRUTH).yaw_error for k in range(n)])
    assert np.array_equal(e[1.0], e[-1.0])  # left and right turns: the same error
    assert np.abs(e[1.0]).max() > 0.1
    # the sign convention: falling behind the reference (|r| < |r_ref|) is positive either way
    for side in (1.0, -1.0):
        est = Estimator(car.P)
        for k in range(10):
            es = est.update(readings((k + 1) * DT, gps_speed=15.0, gps_new=(k == 0), steer_angle=side * 1.0,
                                     ay=side * 6.0, yaw_rate=side * 0.3), TRUTH)
        r_ref = 1.0 / car.P[L.P_STEER_RATIO] * 15.0 / car.P[L.P_WHEELBASE]
        assert es.yaw_ref == pytest.approx(side * r_ref)
        assert es.yaw_error == pytest.approx(r_ref - 0.3)
    # inside the dead band before any turn: no sign yet, no error
    est = Estimator(car.P)
    es = est.update(readings(DT, gps_speed=15.0, gps_new=True, steer_angle=1.0, ay=0.1, yaw_rate=0.0), TRUTH)
    assert es.yaw_error == 0.0


def test_yaw_acceleration_from_imu(car):
    est = Estimator(car.P, dataclasses.replace(load_estimator_calibration(), yaw_acc_tau=0.0))
    out = [est.update(readings((k + 1) * DT, yaw_rate=0.005 * k), TRUTH).yaw_acc for k in range(10)]
    assert out[1:] == pytest.approx([0.5] * 9)  # 0.005 rad/s per 10 ms tick
    est = Estimator(car.P)  # filtered: converges to the slope with ~tau lag
    out = [est.update(readings((k + 1) * DT, yaw_rate=0.02 * k), TRUTH).yaw_acc for k in range(40)]
    assert out[-1] == pytest.approx(2.0, rel=1e-3) and out[2] < 2.0


# ----------------------------------------------------------------------------- torque estimates

def test_torque_estimates_from_readings(car):
    P = car.P
    est = Estimator(P)
    w = np.array([40.0, 40.0, 41.0, 41.0])  # rear faster: dw = 3.76 rad/s across the coupling
    rd = readings(DT, engine_speed=8500 / 60 * 2 * math.pi, throttle=1.0, gear=2, wheel_speed=w,
                  brake_pressure_front=2.0, brake_pressure_rear=1.0, coupling_feedback=1000.0)
    es = est.update(rd, TRUTH)
    assert es.engine_torque == pytest.approx(55.0)  # full-throttle map peak, fs_racecar.yaml
    assert es.brake_torque_front == pytest.approx(2 * 120.0 * 2.0)
    assert es.brake_torque_rear == pytest.approx(2 * 120.0 * 1.0)
    assert es.coupling_dw == pytest.approx(3.76)
    tau = min(P[L.P_HX_K] * 1000.0 * 3.76 ** 2, 300.0)
    assert es.coupling_torque == pytest.approx(tau)
    assert es.axle_torque_front == pytest.approx(3.76 * tau - 480.0)
    assert es.axle_torque_rear == pytest.approx(3.76 * (55.0 * 3.852 - tau) - 240.0)
    es = est.update(readings(2 * DT, wheel_speed=w * [1, 1, 1.2, 1.2], coupling_feedback=5000.0), TRUTH)
    assert es.coupling_torque == 300.0  # relief cap (3.4)


def test_slip_estimators(car):
    assert set(SLIP_ESTIMATORS) == {"oracle", "net"}
    truth = np.zeros(L.O_SIZE)
    truth[L.O_BETA_RATE] = 0.123
    assert Estimator(car.P, slip="oracle").update(readings(DT), truth).slip_rate == 0.123
    with pytest.raises(ConfigError, match=r"nope_slip_net\.npz: no trained slip-velocity network; run dil train"):
        load_slip_net(default_net_path("nope"))
    with pytest.raises(ConfigError, match="slip_estimator: the net estimator needs a slip-velocity network"):
        make_slip_estimator("net")
    with pytest.raises(ConfigError, match="unknown slip estimator"):
        make_slip_estimator("kalman")


def test_net_slip_estimator_loads_weights(tmp_path):
    rng = np.random.default_rng(0)
    W1, W2, V = rng.normal(size=(20, 8)), rng.normal(size=(20, 21)), rng.normal(size=21)
    p = tmp_path / "x_slip_net.npz"
    np.savez(p, W1=W1, W2=W2, V=V)
    net = NetSlip(load_slip_net(p))
    x = rng.normal(size=7)
    h1 = np.tanh(W1 @ np.r_[1.0, x])
    h2 = np.tanh(W2 @ np.r_[1.0, h1])
    assert net.estimate(x, None) == pytest.approx(V @ np.r_[1.0, h2])
    np.savez(p, W1=W1[:, :5], W2=W2, V=V)
    with pytest.raises(ConfigError, match="weight shapes"):
        load_slip_net(p)
