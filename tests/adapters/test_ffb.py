"""Force feedback: the steering torque of the front tires about the steering axes, and the effect
values written through a fake evdev device (the ``evdev_module`` boundary)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from evdev import ecodes, ff

from dil_app.adapters.ffb import ForceFeedback, steering_torque
from dil_app.vehicle import layout as L

RACK_RATIO = 92.6  # [rad/m] vehicles/fs_racecar.yaml steering.rack_ratio (thesis 4.2.7)
RACK_TO_WHEEL = 19.07  # [rad/m] steering.rack_to_wheel
# the shipped car's steering axis: 5 deg caster, 6 deg KPI -> n = sqrt(1 + tan^2 5 + tan^2 6) (estimated values)
N_AXIS = 1.009307
TRAIL = 0.015  # [m] its mechanical trail (estimated)
I_N = N_AXIS * RACK_RATIO / RACK_TO_WHEEL  # [-] axis factor times steering ratio: 4.90099


def row(mz_fl=0.0, mz_fr=0.0, fy_fl=0.0, fy_fr=0.0, mz_rear=0.0):
    out = np.zeros(L.O_SIZE)
    out[L.O_MZ + 0], out[L.O_MZ + 1] = mz_fl, mz_fr
    out[L.O_MZ + 2] = out[L.O_MZ + 3] = mz_rear
    out[L.O_FY + 0], out[L.O_FY + 1] = fy_fl, fy_fr
    return out


class FakeDevice:
    def __init__(self, path, name, ff_codes, fail_upload=False):
        self.path, self.name = path, name
        self._caps = {ecodes.EV_KEY: [288], ecodes.EV_FF: list(ff_codes)} if ff_codes is not None else {
            ecodes.EV_KEY: [30]}
        self.writes = []
        self.uploads = []  # (id, type, direction, level) as the kernel would receive them
        self.erased = []
        self.closed = False
        self.fail_upload = fail_upload

    def capabilities(self):
        return self._caps

    def write(self, etype, code, value):
        self.writes.append((etype, code, value))

    def upload_effect(self, effect):
        if self.fail_upload and self.uploads:
            raise OSError(19, "No such device")
        raw = ff.Effect.from_buffer_copy(memoryview(effect).tobytes())  # what the ioctl gets
        eid = raw.id if raw.id >= 0 else 0
        self.uploads.append((raw.id, raw.type, raw.direction, raw.u.ff_constant_effect.level))
        return eid

    def erase_effect(self, eid):
        self.erased.append(eid)

    def close(self):
        self.closed = True


class FakeEvdev:
    """Stands in for the evdev module: real ecodes and ff structures, fake devices."""

    ecodes = ecodes
    ff = ff

    def __init__(self, *devices, denied=()):
        self.devices = {d.path: d for d in devices}
        self.denied = set(denied)

    def list_devices(self):
        return sorted([*self.devices, *self.denied])

    def InputDevice(self, path):  # noqa: N802 - evdev's name
        if path in self.denied:
            raise PermissionError(13, "Permission denied", path)
        return self.devices[path]


WHEEL_FF = (ecodes.FF_CONSTANT, ecodes.FF_AUTOCENTER, ecodes.FF_GAIN, ecodes.FF_SPRING)


def test_torque_is_the_front_moments_about_the_axes_through_the_steering_ratio(car):
    # hand calculation: T_sw = (Mz_FL + Mz_FR - t (Fy_FL + Fy_FR)) / (n rack_ratio / rack_to_wheel)
    expected = (-12.0 + -18.0 - TRAIL * (900.0 + 1100.0)) / I_N
    assert steering_torque(row(-12.0, -18.0, fy_fl=900.0, fy_fr=1100.0, mz_rear=-40.0), car) == pytest.approx(
        expected, abs=1e-5)
    assert expected == pytest.approx(-12.2424, abs=1e-4)
    assert steering_torque(row(), car, sw_rate=2.0) == pytest.approx(-0.5 * math.tanh(20.0) - 0.05 * 2.0)


def test_self_aligning_in_a_steady_left_turn(car):
    S = car.initial_state(speed=12.0, gear=2)
    U = car.inputs(2000)
    U[:, L.U_STEER] = math.radians(30.0)  # left
    U[:, L.U_GEAR] = 2
    U[:, L.U_THROTTLE] = 0.25
    out = car.run(S, U, every=2000)[-1]
    assert out[L.O_YAW_RATE] > 0.3  # turning left
    assert steering_torque(out, car) < -1.0  # the wheel pulls back to the right: to centre
    Sm = car.initial_state(speed=12.0, gear=2)
    U[:, L.U_STEER] *= -1
    out_r = car.run(Sm, U, every=2000)[-1]
    assert steering_torque(out_r, car) == pytest.approx(-steering_torque(out, car), rel=0.1)  # mirror


def test_effect_values_written_for_a_known_aligning_moment(car):
    wheel = FakeDevice("/dev/input/event5", "Logitech G25 Racing Wheel", WHEEL_FF)
    kbd = FakeDevice("/dev/input/event2", "AT keyboard", None)
    fb = ForceFeedback(car, "G25", gain=0.8, evdev_module=FakeEvdev(kbd, wheel), max_torque=2.5)
    assert fb.available and "G25" in fb.message
    assert (ecodes.EV_FF, ecodes.FF_AUTOCENTER, 0) in wheel.writes  # the wheel's own spring off
    _, etype, direction, level = wheel.uploads[0]
    assert etype == ecodes.FF_CONSTANT and direction == 0x4000 and level == 0
    assert (ecodes.EV_FF, 0, 1) in wheel.writes  # played
    # Mz FL -3, FR -2 N m: T_sw = -5 / 4.90099 = -1.0202 N m; level = 32767 * 0.8 * T / 2.5
    fb.update(row(-3.0, -2.0))
    t_sw = -5.0 / I_N
    expected = round(32767 * 0.8 * t_sw / 2.5)
    assert expected == -10697
    assert wheel.uploads[-1] == (0, ecodes.FF_CONSTANT, 0x4000, expected)  # same effect id: an update
    assert fb.torque == pytest.approx(t_sw)
    n = len(wheel.uploads)
    fb.update(row(-3.0, -2.0))
    assert len(wheel.uploads) == n  # unchanged level: no ioctl
    fb.update(row(60.0, 60.0))  # 24.7 N m: clipped at the device's peak
    assert wheel.uploads[-1][3] == 32767
    fb.close()
    assert wheel.erased == [0] and wheel.closed and not fb.available


def test_invert_flips_the_level(car):
    wheel = FakeDevice("/dev/input/event5", "Logitech G29 Driving Force Racing Wheel", WHEEL_FF)
    fb = ForceFeedback(car, evdev_module=FakeEvdev(wheel), gain=1.0, max_torque=2.1, invert=True)
    fb.update(row(-3.0, -2.0))
    assert wheel.uploads[-1][3] == -round(32767 * (-5.0 / I_N) / 2.1)


def test_off_with_a_message_where_not_available(car):
    pad = FakeDevice("/dev/input/event3", "Xbox 360 Controller", (ecodes.FF_RUMBLE,))
    fb = ForceFeedback(car, evdev_module=FakeEvdev(pad))
    assert not fb.available and "FF_CONSTANT" in fb.message
    fb.update(row(-3.0, -2.0))  # harmless while off
    assert fb.torque < 0 and pad.uploads == []
    fb = ForceFeedback(car, "G27", evdev_module=FakeEvdev(denied=["/dev/input/event7"]))
    assert not fb.available and "permission" in fb.message and "/dev/input/event7" in fb.message
    fb = ForceFeedback(car, evdev_module=FakeEvdev())
    assert not fb.available and "no input devices" in fb.message
    wheel = FakeDevice("/dev/input/event5", "Logitech G25 Racing Wheel", WHEEL_FF)
    fb = ForceFeedback(car, "G29", evdev_module=FakeEvdev(wheel))  # asked for another wheel
    assert not fb.available and "'G29'" in fb.message


def test_a_vanishing_wheel_turns_it_off_without_raising(car):
    wheel = FakeDevice("/dev/input/event5", "Logitech G25 Racing Wheel", WHEEL_FF, fail_upload=True)
    fb = ForceFeedback(car, evdev_module=FakeEvdev(wheel))
    assert fb.available
    fb.update(row(-3.0, -2.0))
    assert not fb.available and "went away" in fb.message
    fb.update(row(-4.0, -2.0))
    fb.close()


def test_this_machine_without_a_wheel(car):
    fb = ForceFeedback(car)  # real evdev: no /dev/input here (or no FF wheel)
    if fb.available:
        fb.close()
        pytest.skip("a force-feedback wheel is connected")
    assert fb.message.startswith("force feedback off:") and "\n" not in fb.message


def test_for_preset_finds_the_wheel_by_the_preset_names_and_uses_its_peak(car):
    from dil_app.adapters.wheel import load_preset

    other = FakeDevice("/dev/input/event4", "Some FF Joystick", WHEEL_FF)
    wheel = FakeDevice("/dev/input/event9", "Logitech G29 Driving Force Racing Wheel", WHEEL_FF)
    fb = ForceFeedback.for_preset(car, load_preset("g29"), gain=0.5, evdev_module=FakeEvdev(other, wheel))
    assert fb.available and "event9" in fb.message and fb.max_torque == 2.2
    assert fb.gain == pytest.approx(0.5 * 0.17)  # the caller's gain times the g29 preset's
    fb.update(row(-3.0, -2.0))
    assert wheel.uploads[-1][3] == round(32767 * 0.5 * 0.17 * (-5.0 / I_N) / 2.2)
    assert other.uploads == []


def test_force_feedback_follows_the_wheel_s_hot_plug(car):
    """A real WheelInput (pygame, posted hot-plug events; only the joystick is faked) and the
    evdev boundary faked: no wheel at start, plugged in, unplugged, plugged in again."""
    import os

    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    from dil_app.adapters import wheel as W
    from dil_app.adapters.ffb import WheelForceFeedback
    from fake_devices import FakeJoystick

    pg = W.init_pygame()
    pg.event.clear()

    sticks = [FakeJoystick(iid=7), FakeJoystick(iid=8)]
    evdev = FakeEvdev()
    wheel = W.WheelInput(joystick_factory=lambda i: sticks[i])
    fb = WheelForceFeedback(car, wheel, evdev_module=evdev, backends=("evdev",))
    assert not wheel.connected and not fb.available and "waiting" in fb.message
    fb.update(row(-3.0, -2.0))
    assert fb.torque < 0.0 and fb.poll_message() is None  # nothing plugged in: nothing opened

    dev = FakeDevice("/dev/input/event5", "Logitech G25 Racing Wheel", WHEEL_FF)
    evdev.devices[dev.path] = dev
    pg.event.post(pg.event.Event(pg.JOYDEVICEADDED, device_index=0))
    wheel.poll()
    assert wheel.connected
    fb.update(row(-3.0, -2.0))  # notices the wheel: opens it in the background
    fb.wait()
    assert fb.available and "G25" in fb.poll_message()
    fb.update(row(-3.0, -2.0))
    peak, gain = wheel.preset.ffb.max_torque, wheel.preset.ffb.gain  # the g25 preset's device peak and gain
    assert dev.uploads[-1][3] == round(32767 * gain * (-5.0 / I_N) / peak)

    dev.fail_upload = True  # unplugged: the node is gone
    del evdev.devices[dev.path]
    pg.event.post(pg.event.Event(pg.JOYDEVICEREMOVED, instance_id=7))
    wheel.poll()
    fb.update(row(-4.0, -2.0))
    fb.wait()
    assert not fb.available
    assert "unplugged" in fb.poll_message()
    fb.update(row(-4.0, -2.0))  # harmless while off

    dev2 = FakeDevice("/dev/input/event6", "Logitech G25 Racing Wheel", WHEEL_FF)
    evdev.devices[dev2.path] = dev2
    pg.event.post(pg.event.Event(pg.JOYDEVICEADDED, device_index=1))
    wheel.poll()
    fb.update(row(-3.0, -2.0))
    fb.wait()
    assert fb.available and "event6" in fb.poll_message()
    fb.update(row(-6.0, -2.0))
    assert dev2.uploads[-1][3] == round(32767 * gain * (-8.0 / I_N) / peak)
    fb.close()
    assert dev2.closed and dev2.erased == [0]
    wheel.close()
    pg.event.clear()


def test_a_wheel_whose_node_is_not_readable_yet_is_retried(car):
    from dil_app.adapters.ffb import WheelForceFeedback

    class Plugged:  # the wheel adapter's two attributes that matter here
        connected = True
        preset = None

    evdev = FakeEvdev(denied=["/dev/input/event5"])  # udev has not set the permissions yet
    fb = WheelForceFeedback(car, Plugged(), evdev_module=evdev, backends=("evdev",), retry_calls=3, retries=2)
    assert not fb.available and "permission" in fb.message
    dev = FakeDevice("/dev/input/event5", "Logitech G25 Racing Wheel", WHEEL_FF)
    evdev.denied.clear()
    evdev.devices[dev.path] = dev
    for _ in range(2):
        fb.update(row())
    assert not dev.uploads  # not yet: every retry_calls updates
    fb.update(row())
    fb.wait()
    assert fb.available
    fb.close()


def test_a_car_without_steering_geometry_feels_the_aligning_moments_with_a_notice(car):
    import dataclasses

    from dil_app.adapters.ffb import TorqueModel
    from dil_app.vehicle.pack import Car
    from dil_app.vehicle.steering_feel import NO_GEOMETRY

    v = car.vehicle
    bare = dataclasses.replace(v.params.steering, caster_angle=0.0, kingpin_inclination=0.0, mechanical_trail=0.0,
                               scrub_radius=0.0, friction_torque=0.0, damping=0.0)
    old = Car.from_vehicle(dataclasses.replace(v, params=dataclasses.replace(v.params, steering=bare)))
    assert TorqueModel(car).note == "" and TorqueModel(old).note == NO_GEOMETRY
    model = TorqueModel(old)
    model(row(-3.0, -2.0, fy_fl=900.0, fy_fr=1100.0))
    out = row(-3.0, -2.0, fy_fl=900.0, fy_fr=1100.0)
    out[L.O_TIME], out[L.O_STEER_WHEEL] = 0.01, 0.05  # turning at 5 rad/s: no friction or damping to feel
    assert model(out) == pytest.approx(-5.0 / (RACK_RATIO / RACK_TO_WHEEL))
    assert model.rate.rate == pytest.approx(5.0)
