"""The steering-wheel torque the driver feels: the geometry's terms computed by hand, the
lightening past the front tires' peak from MF 5.2 itself, and the fields being felt only."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dil_app.config.vehicle_file import DEFAULT_VEHICLE, load_vehicle
from dil_app.vehicle import layout as L
from dil_app.vehicle import tire as T
from dil_app.vehicle.pack import pack
from dil_app.vehicle.params import Steering
from dil_app.vehicle.steering_feel import (OMEGA_FRICTION, SteeringRate, axis_factor, has_geometry,
                                           steering_feel)

RATIO = 92.6 / 19.07  # [-] rack_ratio / rack_to_wheel of vehicles/fs_racecar.yaml (thesis 4.2.7)
GEOMETRY_LINES = ("caster_angle:", "kingpin_inclination:", "mechanical_trail:", "scrub_radius:",
                  "friction_torque:", "damping:")


def steering(**kw) -> Steering:
    return Steering(rack_ratio=92.6, rack_to_wheel=19.07, max_angle=100.0, **kw)


def row(mz=(0.0, 0.0), fy=(0.0, 0.0), fx=(0.0, 0.0), t=0.0, sw=0.0):
    out = np.zeros(L.O_SIZE)
    out[L.O_MZ + 0], out[L.O_MZ + 1] = mz
    out[L.O_FY + 0], out[L.O_FY + 1] = fy
    out[L.O_FX + 0], out[L.O_FX + 1] = fx
    out[L.O_MZ + 2] = out[L.O_FY + 2] = out[L.O_FX + 2] = 777.0  # the rear is not steered: ignored
    out[L.O_TIME], out[L.O_STEER_WHEEL] = t, sw
    return out


def test_each_term_by_hand():
    st = steering(caster_angle=5.0, kingpin_inclination=6.0, mechanical_trail=0.015, scrub_radius=0.020,
                  friction_torque=0.5, damping=0.05)
    # left turn: Fy > 0, Mz < 0 on the fronts; the left front brakes harder (Fx more negative)
    out = row(mz=(-12.0, -18.0), fy=(900.0, 1100.0), fx=(-800.0, -500.0))
    n = math.sqrt(1.0 + math.tan(math.radians(5.0)) ** 2 + math.tan(math.radians(6.0)) ** 2)
    assert n == pytest.approx(1.00931, abs=1e-5)
    assert axis_factor(st) == pytest.approx(n)
    f = steering_feel(out, st, sw_rate=2.0)
    # aligning: (-12 - 18) / (1.00931 * 4.8558) = -6.1212 N m
    assert f.aligning == pytest.approx(-30.0 / (n * RATIO)) and f.aligning == pytest.approx(-6.1212, abs=1e-4)
    # trail: -0.015 * (900 + 1100) / (n * i) = -30 N m about the axes -> -6.1212 N m at the wheel
    assert f.trail == pytest.approx(-0.015 * 2000.0 / (n * RATIO))
    # kickback: 0.020 * (FR - FL) = 0.020 * (-500 + 800) = +6 N m about the axes: pulls left (the left brakes harder)
    assert f.kickback == pytest.approx(0.020 * 300.0 / (n * RATIO)) and f.kickback == pytest.approx(1.2242, abs=1e-4)
    # the steering system turning left at 2 rad/s: friction -0.5 tanh(2 / 0.1), damping -0.05 * 2
    assert f.friction == pytest.approx(-0.5 * math.tanh(2.0 / OMEGA_FRICTION)) and f.friction < -0.4999
    assert f.damping == pytest.approx(-0.1)
    assert f.total == pytest.approx(-6.1212 - 6.1212 + 1.2242 - 0.5 - 0.1, abs=1e-3)
    # equal drive forces cancel; a ratio given overrides the params' own
    assert steering_feel(row(fx=(400.0, 400.0)), st).kickback == 0.0
    assert steering_feel(out, st, ratio=2.0 * RATIO).aligning == pytest.approx(f.aligning / 2.0)


def test_friction_fades_at_rest_and_opposes_the_motion():
    st = steering(friction_torque=0.8)
    assert steering_feel(row(), st, 0.0).friction == 0.0  # held still: nothing to oppose
    slow, fast = steering_feel(row(), st, -0.02).friction, steering_feel(row(), st, -3.0).friction
    assert 0.0 < slow < 0.2 and fast == pytest.approx(0.8, rel=1e-6)  # turning right: pushed left


def test_no_geometry_is_the_aligning_moment_alone():
    st = steering()
    assert not has_geometry(st) and axis_factor(st) == 1.0
    f = steering_feel(row(mz=(-3.0, -2.0), fy=(900.0, 1100.0), fx=(-800.0, 0.0)), st, sw_rate=5.0)
    assert f.total == pytest.approx(-5.0 / RATIO) and f.trail == f.kickback == f.friction == f.damping == 0.0


def test_torque_lightens_past_the_front_tires_peak():
    """MF 5.2 gives it by itself: the aligning moment's pneumatic trail collapses as the front
    tire saturates, so the steering-wheel torque rises with the slip angle, then falls."""
    vehicle = load_vehicle()
    P = np.array(vehicle.tire.array, dtype=float)
    fz = 700.0  # [N] about a front tire's static load
    st = vehicle.params.steering
    alphas = np.radians(np.arange(0.25, 15.01, 0.25))
    aligning, total, fy = [], [], []
    for a in alphas:  # a left turn: negative slip angle, Fy > 0, Mz < 0
        _, Fy, Mz, _, _, _ = T.mf_forces(P, fz, 0.0, -a, 0.0, 15.0, 1.0)
        f = steering_feel(row(mz=(Mz, Mz), fy=(Fy, Fy)), st)
        aligning.append(-f.aligning)
        total.append(-f.total)
        fy.append(Fy)
    aligning, total, fy = np.array(aligning), np.array(total), np.array(fy)
    k_al, k_tot, k_fy = int(np.argmax(aligning)), int(np.argmax(total)), int(np.argmax(fy))
    assert 0 < k_al < k_tot < k_fy < len(alphas) - 1  # the aligning moment peaks first, Fy last
    assert np.all(np.diff(total[:k_tot + 1]) > 0) and np.all(np.diff(total[k_tot:k_fy]) < 0)
    assert aligning[-1] < 0.0  # far past the peak the pneumatic trail reverses
    assert total[k_fy] < 0.8 * total[k_tot]  # light while the side force is still at its peak
    assert math.degrees(alphas[k_tot]) < 5.0 < math.degrees(alphas[k_fy])


def test_steering_rate_from_successive_rows():
    r = SteeringRate(max_gap=0.1)
    assert r.update(row(t=1.00, sw=0.10)) == 0.0  # nothing before it
    assert r.update(row(t=1.01, sw=0.13)) == pytest.approx(3.0)
    assert r.update(row(t=1.02, sw=0.12)) == pytest.approx(-1.0)
    assert r.update(row(t=0.00, sw=0.00)) == 0.0  # a new run: time went back
    assert r.update(row(t=0.50, sw=0.30)) == 0.0  # a pause: too long a gap to tell
    assert r.update(row(t=0.51, sw=0.30)) == 0.0


def test_the_shipped_car_has_the_geometry_and_it_does_not_change_the_motion():
    vehicle = load_vehicle()
    st = vehicle.params.steering
    assert has_geometry(st)
    assert 3.0 <= st.caster_angle <= 7.0 and 4.0 <= st.kingpin_inclination <= 8.0
    assert 0.010 <= st.mechanical_trail <= 0.025 and 0.0 <= st.scrub_radius <= 0.040
    bare = dataclasses.replace(st, caster_angle=0.0, kingpin_inclination=0.0, mechanical_trail=0.0,
                               scrub_radius=0.0, friction_torque=0.0, damping=0.0)
    plain = dataclasses.replace(vehicle, params=dataclasses.replace(vehicle.params, steering=bare))
    assert np.array_equal(pack(vehicle), pack(plain))  # the model never sees them


def test_an_old_vehicle_file_without_the_fields_loads_with_zeros(tmp_path):
    text = DEFAULT_VEHICLE.read_text()
    kept = [ln for ln in text.splitlines() if not ln.strip().startswith(GEOMETRY_LINES)]
    assert len(kept) == len(text.splitlines()) - len(GEOMETRY_LINES)
    old = "\n".join(kept).replace("file: tires/", f"file: {DEFAULT_VEHICLE.parent / 'tires'}/")
    path = tmp_path / "old_car.yaml"
    path.write_text(old + "\n")
    st = load_vehicle(path).params.steering
    assert (st.caster_angle, st.kingpin_inclination, st.mechanical_trail, st.scrub_radius,
            st.friction_torque, st.damping) == (0.0,) * 6
    assert not has_geometry(st)
