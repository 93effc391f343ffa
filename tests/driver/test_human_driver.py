"""The human driver on the real car model: shifts, launch clutch, and the controlled stop when the
wheel is unplugged (posted pygame hot-plug events through WheelInput), resuming on re-plug."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

from fake_devices import FakeJoystick  # noqa: E402

from dil_app.adapters import wheel as W  # noqa: E402
from dil_app.driver.controls import HumanControls  # noqa: E402
from dil_app.driver.human import HumanDriver  # noqa: E402
from dil_app.vehicle import layout as L  # noqa: E402

pg = W.init_pygame()
TICK = 10  # model steps per driver call (10 ms), as the session runs


class Sim:
    """The real model in 10 ms ticks with the driver's inputs held over each tick."""

    def __init__(self, car):
        self.car = car
        self.S = car.initial_state(gear=1)
        self.U = car.inputs(TICK)
        self.out = car.run(self.S, self.U[:1])[-1]
        self.dt = TICK * car.dt

    def tick(self, cmd):
        steer, thr, brk, clu, gear = cmd
        U = self.U
        U[:, L.U_STEER] = steer
        U[:, L.U_THROTTLE] = thr
        U[:, L.U_BRAKE] = brk
        U[:, L.U_CLUTCH] = clu
        U[:, L.U_GEAR] = gear
        self.out = self.car.run(self.S, U)[-1]
        return self.out


def hc(connected=True, steer=0.0, throttle=0.0, brake=0.0, clutch=0.0, has_clutch=False, actions=()):
    return HumanControls(connected, True, steer, throttle, brake, clutch, has_clutch, tuple(actions), "test")


def test_unplugged_wheel_stops_the_car_and_replug_resumes(car):
    pg.event.clear()
    wi = W.WheelInput("g25", joystick_factory=lambda i: FakeJoystick(iid=3), car=car)
    hd = HumanDriver(car)
    sim = Sim(car)
    post = lambda kind, **kw: pg.event.post(pg.event.Event(kind, **kw))  # noqa: E731
    post(pg.JOYDEVICEADDED, device_index=0)
    post(pg.JOYAXISMOTION, instance_id=3, axis=1, value=-0.4)  # throttle 70 %
    post(pg.JOYAXISMOTION, instance_id=3, axis=0, value=-5.0 / 450.0)  # 5 deg left
    for _ in range(300):  # 3 s of driving in first
        controls = wi.poll()
        out = sim.tick(hd.control(controls, sim.out, sim.dt))
    assert controls.connected and math.degrees(controls.steer) == pytest.approx(5.0)
    v0 = float(out[L.O_SPEED])
    assert v0 > 8.0
    post(pg.JOYDEVICEREMOVED, instance_id=3)
    speeds, throttles, steers, brakes = [], [], [], []
    for _ in range(int((v0 / 4.9 + 3.0) / sim.dt)):
        controls = wi.poll()
        cmd = hd.control(controls, sim.out, sim.dt)
        out = sim.tick(cmd)
        speeds.append(float(out[L.O_SPEED]))
        steers.append(cmd[0])
        throttles.append(cmd[1])
        brakes.append(cmd[2])
    assert not controls.connected and "unplugged" in controls.message
    speeds = np.array(speeds)
    assert max(throttles) == 0.0  # throttle off at once
    assert np.all(np.diff(brakes[:10]) > 0.0)  # the brake ramps in, no stab
    stop = int(np.argmax(speeds < 0.3))
    assert speeds[stop] < 0.3 and np.all(speeds[stop:] < 0.3)  # stopped, and held
    # steady deceleration near 0.5 g from 80 % to 20 % of the speed
    i, j = int(np.argmax(speeds < 0.8 * v0)), int(np.argmax(speeds < 0.2 * v0))
    decel = (speeds[i] - speeds[j]) / ((j - i) * sim.dt)
    assert 0.4 * 9.81 < decel < 0.6 * 9.81
    # the steering held its angle and decays to centre (time constant 1 s)
    assert steers[0] == pytest.approx(math.radians(5.0), rel=0.02)
    assert abs(steers[300]) < math.radians(5.0) * math.exp(-2.5)
    assert hd.state == "stopped" and hd.gear == 1
    # re-plug: the driver has the car again
    post(pg.JOYDEVICEADDED, device_index=0)
    post(pg.JOYAXISMOTION, instance_id=3, axis=1, value=-1.0)
    for _ in range(200):
        controls = wi.poll()
        cmd = hd.control(controls, sim.out, sim.dt)
        out = sim.tick(cmd)
    assert controls.connected and hd.state == "driving"
    assert cmd[2] == 0.0 and cmd[1] == pytest.approx(1.0)
    assert out[L.O_SPEED] > 5.0


def test_sequential_shifts_ignore_pulls_mid_shift_and_stop_at_neutral(car):
    hd = HumanDriver(car)
    sim = Sim(car)
    n = int(car.P[L.P_NGEARS])
    gears = []
    for k in range(400 + 12 * n):
        acts = ()
        if k in (10, 11, 12):  # three quick pulls: one shift (the box is in its neutral phase)
            acts = ("shift_up",)
        elif k == 100:
            acts = ("shift_up",) * 2  # two in one poll: one
        elif k in range(200, 200 + 12 * n, 12):  # one every 120 ms: up to the top gear, no further
            acts = ("shift_up",)
        elif k in range(300, 300 + 12 * (n + 2), 12):  # down through every gear to neutral, no lower
            acts = ("shift_down",)
        cmd = hd.control(hc(throttle=0.3, actions=acts), sim.out, sim.dt)
        sim.tick(cmd)
        gears.append(cmd[4])
    assert gears[9] == 1 and gears[12] == 2 and gears[50] == 2
    assert gears[101] == 3
    assert max(gears) == n and gears[299] == n
    assert gears[-1] == 0 and min(gears) == 0


def test_launch_clutch_without_a_clutch_pedal(car):
    hd = HumanDriver(car)
    sim = Sim(car)
    idle = car.P[L.P_IDLE] * 60 / (2 * math.pi)
    rpm, clutch = [], []
    for _ in range(300):
        cmd = hd.control(hc(throttle=1.0), sim.out, sim.dt)
        out = sim.tick(cmd)
        rpm.append(out[L.O_ENGINE_RPM])
        clutch.append(cmd[3])
    assert out[L.O_SPEED] > 10.0
    assert min(rpm[5:]) > 0.95 * idle  # never lugged / stalled
    assert clutch[0] == pytest.approx(1.0) and 0.0 < max(clutch[20:60]) < 1.0  # bites by engine speed
    assert clutch[-1] == 0.0 and hd.launched  # released once the drive line is in sync
    # rolling to a stop with the brake: the clutch goes in again so the engine lives
    for _ in range(400):
        cmd = hd.control(hc(brake=0.6), sim.out, sim.dt)
        out = sim.tick(cmd)
    assert out[L.O_SPEED] < 0.3 and cmd[3] == 1.0
    assert out[L.O_ENGINE_RPM] > 0.95 * idle


def test_clutch_pedal_takes_over_once_used(car):
    hd = HumanDriver(car)
    sim = Sim(car)
    cmd = hd.control(hc(throttle=0.0, clutch=0.2, has_clutch=True), sim.out, sim.dt)
    assert cmd[3] == 1.0  # pedal not used yet: the automatic clutch holds it at rest in gear
    cmd = hd.control(hc(clutch=1.0, has_clutch=True), sim.out, sim.dt)
    assert cmd[3] == 1.0
    cmd = hd.control(hc(clutch=0.3, has_clutch=True), sim.out, sim.dt)
    assert cmd[3] == pytest.approx(0.3)
    hd.reset()
    cmd = hd.control(hc(clutch=0.3, has_clutch=True), sim.out, sim.dt)
    assert cmd[3] == 1.0  # reset: automatic again until the pedal is used
