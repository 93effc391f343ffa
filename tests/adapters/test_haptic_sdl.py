"""Force feedback through SDL's haptic API: the effects written through a fake of the few SDL
functions called (the ``sdl_module`` boundary; PySDL2's real structures and constants), with the
torques and levels computed by hand."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from dil_app.adapters.haptic_sdl import JoystickId, SdlHaptic, damper_coefficient, load_sdl

sdl2, _why = load_sdl()
pytestmark = pytest.mark.skipif(sdl2 is None, reason=f"PySDL2 not usable here: {_why}")

from dil_app.adapters.ffb import TorqueModel, WheelForceFeedback  # noqa: E402
from dil_app.vehicle import layout as L  # noqa: E402

RATIO = 92.6 / 19.07  # [-] vehicles/fs_racecar.yaml steering.rack_ratio / rack_to_wheel (thesis 4.2.7)
# the shipped car's steering axis: 5 deg caster, 6 deg KPI -> n = sqrt(1 + tan^2 5 + tan^2 6)
N_AXIS = 1.009307
TRAIL, SCRUB, FRICTION, DAMPING = 0.015, 0.020, 0.5, 0.05  # [m] [m] [N m] [N m s/rad] its steering section
G25 = "Logitech G25 Racing Wheel"
GUID = "030000006d04000099c2000011010000"  # tests/fake_devices.py FakeJoystick.get_guid()


def row(mz=(0.0, 0.0), fy=(0.0, 0.0), fx=(0.0, 0.0), t=0.0, sw=0.0):
    out = np.zeros(L.O_SIZE)
    out[L.O_MZ + 0], out[L.O_MZ + 1] = mz
    out[L.O_FY + 0], out[L.O_FY + 1] = fy
    out[L.O_FX + 0], out[L.O_FX + 1] = fx
    out[L.O_TIME], out[L.O_STEER_WHEEL] = t, sw
    return out


class FakeHaptic:
    def __init__(self, caps):
        self.caps = caps
        self.gain = self.autocenter = None
        self.effects = {}  # id -> dict of what SDL received
        self.running, self.stopped, self.destroyed, self.updates = [], [], [], []
        self.closed = False
        self.gone = False


class FakeJoy:
    def __init__(self, index, haptic):
        self.index, self.haptic, self.closed = index, haptic, False


class FakeSdl:
    """The SDL functions SdlHaptic calls; PySDL2's structures and constants, fake devices.
    ``devices``: (name, guid, haptic or None) in SDL's device-index order."""

    def __init__(self, *devices, init_fails=False):
        self.devices = list(devices)
        self.init_fails = init_fails
        self.hints, self.inits, self.quits, self.event_state = {}, 0, 0, None
        self.opened = []
        self.error = b""

    def __getattr__(self, name):  # SDL_HAPTIC_*, SDL_INIT_*, SDL_HapticEffect, ...: PySDL2's own
        if name.startswith("SDL_") and (name == "SDL_HapticEffect" or not callable(getattr(sdl2, name))):
            return getattr(sdl2, name)
        raise AttributeError(name)

    def SDL_SetHint(self, name, value):  # noqa: N802 - SDL's names
        self.hints[name] = value
        return 1

    def SDL_InitSubSystem(self, flags):  # noqa: N802
        if self.init_fails:
            self.error = b"haptic subsystem not available"
            return -1
        self.inits += 1
        return 0

    def SDL_QuitSubSystem(self, flags):  # noqa: N802
        self.quits += 1

    def SDL_JoystickEventState(self, state):  # noqa: N802
        self.event_state = state

    def SDL_NumJoysticks(self):  # noqa: N802
        return len(self.devices)

    def SDL_JoystickNameForIndex(self, j):  # noqa: N802
        return self.devices[j][0].encode()

    def SDL_JoystickGetDeviceGUID(self, j):  # noqa: N802
        return self.devices[j][1]

    def SDL_JoystickGetGUIDString(self, guid, buf, size):  # noqa: N802
        buf.value = guid.encode()[:size - 1]

    def SDL_JoystickOpen(self, j):  # noqa: N802
        js = FakeJoy(j, self.devices[j][2])
        self.opened.append(js)
        return js

    def SDL_JoystickIsHaptic(self, js):  # noqa: N802
        return 1 if js.haptic is not None else 0

    def SDL_HapticOpenFromJoystick(self, js):  # noqa: N802
        return js.haptic

    def SDL_HapticQuery(self, h):  # noqa: N802
        return h.caps

    def SDL_HapticSetGain(self, h, gain):  # noqa: N802
        h.gain = gain

    def SDL_HapticSetAutocenter(self, h, value):  # noqa: N802
        h.autocenter = value

    @staticmethod
    def _read(ref):
        e = ref._obj  # what the C function would read through the pointer
        if e.type == sdl2.SDL_HAPTIC_CONSTANT:
            c = e.constant
            return {"type": c.type, "direction": c.direction.type, "length": c.length, "level": c.level}
        c = e.condition
        return {"type": c.type, "direction": c.direction.type, "length": c.length,
                "coeff": (c.right_coeff[0], c.left_coeff[0]), "sat": (c.right_sat[0], c.left_sat[0])}

    def SDL_HapticNewEffect(self, h, ref):  # noqa: N802
        eid = len(h.effects)
        h.effects[eid] = self._read(ref)
        return eid

    def SDL_HapticRunEffect(self, h, eid, iterations):  # noqa: N802
        h.running.append((eid, iterations))
        return 0

    def SDL_HapticUpdateEffect(self, h, eid, ref):  # noqa: N802
        if h.gone:
            self.error = b"Haptic: Error updating the effect: No such device"
            return -1
        h.updates.append((eid, self._read(ref)))
        return 0

    def SDL_HapticStopEffect(self, h, eid):  # noqa: N802
        h.stopped.append(eid)

    def SDL_HapticDestroyEffect(self, h, eid):  # noqa: N802
        h.destroyed.append(eid)

    def SDL_HapticClose(self, h):  # noqa: N802
        h.closed = True

    def SDL_JoystickClose(self, js):  # noqa: N802
        js.closed = True

    def SDL_GetError(self):  # noqa: N802
        return self.error


WHEEL_CAPS = sdl2.SDL_HAPTIC_CONSTANT | sdl2.SDL_HAPTIC_GAIN | sdl2.SDL_HAPTIC_AUTOCENTER
FULL_CAPS = WHEEL_CAPS | sdl2.SDL_HAPTIC_DAMPER | sdl2.SDL_HAPTIC_SPRING


def test_the_effect_for_a_known_load_by_hand(car):
    h = FakeHaptic(FULL_CAPS)
    sdl = FakeSdl(("Some Joystick", "0300aaaa", None), (G25, GUID, h))
    fb = SdlHaptic(TorqueModel(car), JoystickId(G25, GUID, 1), gain=0.2, max_torque=2.5, damping=DAMPING,
                   damper_speed=6.3, sdl_module=sdl)
    assert fb.available and "SDL" in fb.message and G25 in fb.message, fb.message
    assert sdl.hints[sdl2.SDL_HINT_NO_SIGNAL_HANDLERS] == b"1" and sdl.event_state == sdl2.SDL_IGNORE
    assert sdl.hints[sdl2.SDL_HINT_JOYSTICK_HIDAPI] == sdl.hints[sdl2.SDL_HINT_JOYSTICK_RAWINPUT] == b"0"
    assert h.gain == 100 and h.autocenter == 0  # the device's own gain and spring out of the way
    assert set(fb.features) == {"constant", "damper", "spring", "gain", "autocenter"}
    const = h.effects[0]
    assert const == {"type": sdl2.SDL_HAPTIC_CONSTANT, "direction": sdl2.SDL_HAPTIC_STEERING_AXIS,
                     "length": sdl2.SDL_HAPTIC_INFINITY, "level": 0}
    # the firmware damper: 32767 * gain 0.2 * 0.05 N m s/rad * 6.3 rad/s / 2.5 N m = 825.68 -> 826
    assert damper_coefficient(DAMPING, 0.2, 2.5, 6.3) == 826 == fb.damper_coeff
    assert h.effects[1]["type"] == sdl2.SDL_HAPTIC_DAMPER and h.effects[1]["coeff"] == (826, 826)
    assert h.effects[1]["sat"] == (0xFFFF, 0xFFFF)
    assert (0, sdl2.SDL_HAPTIC_INFINITY) in h.running and (1, sdl2.SDL_HAPTIC_INFINITY) in h.running

    # a left turn, the left front braking harder: Mz -12/-18 N m, Fy 900/1100 N, Fx -800/-500 N
    # about the axes: Mz - t Fy -/+ s Fx = (-30) - 0.015*2000 + 0.020*300 = -54 N m; / (n i) = -11.0182 N m
    t_sw = (-30.0 - TRAIL * 2000.0 + SCRUB * 300.0) / (N_AXIS * RATIO)
    assert t_sw == pytest.approx(-11.0182, abs=1e-4)
    fb.update(row(mz=(-12.0, -18.0), fy=(900.0, 1100.0), fx=(-800.0, -500.0), t=1.0, sw=0.4))
    assert fb.torque == pytest.approx(t_sw, abs=1e-5)  # first row: no speed, so no friction or damping
    # level = 32767 * 0.2 * -11.0182 / 2.5 = -28882.6 -> -28883 (negative: towards the right)
    assert h.updates[-1] == (0, {**const, "level": -28883})
    n = len(h.updates)
    fb.update(row(mz=(-12.0, -18.0), fy=(900.0, 1100.0), fx=(-800.0, -500.0), t=1.01, sw=0.4))
    assert len(h.updates) == n  # same level: no call into the driver
    # turning left at 2 rad/s: friction -0.5 tanh(2 / 0.1) = -0.5; the damping is in the firmware's damper
    fb.update(row(mz=(-12.0, -18.0), fy=(900.0, 1100.0), fx=(-800.0, -500.0), t=1.02, sw=0.42))
    assert fb.torque == pytest.approx(t_sw - FRICTION * math.tanh(20.0), abs=1e-5)
    assert h.updates[-1][1]["level"] == round(32767 * 0.2 * (t_sw - 0.5 * math.tanh(20.0)) / 2.5) == -30193
    fb.update(row(mz=(60.0, 60.0), t=1.03, sw=0.42))  # 24.5 N m to the left: clipped at the peak
    assert h.updates[-1][1]["level"] == 32767
    fb.close()
    assert h.stopped == [0, 1] and h.destroyed == [0, 1] and h.closed and sdl.opened[0].closed
    assert sdl.inits == sdl.quits == 1 and not fb.available


def test_without_a_damper_the_damping_is_in_the_constant_force(car):
    h = FakeHaptic(WHEEL_CAPS)
    sdl = FakeSdl((G25, GUID, h))
    fb = SdlHaptic(TorqueModel(car), JoystickId(G25, GUID, 0), gain=1.0, max_torque=2.5, damping=DAMPING,
                   damper_speed=6.3, invert=True, sdl_module=sdl)
    assert fb.available and fb.damper_coeff == 0 and len(h.effects) == 1
    fb.update(row(t=0.0, sw=0.0))
    fb.update(row(mz=(-3.0, -2.0), t=0.01, sw=-0.03))  # turning right at 3 rad/s
    expected = -5.0 / (N_AXIS * RATIO) + FRICTION * math.tanh(30.0) + DAMPING * 3.0  # = -0.3702 N m
    assert fb.torque == pytest.approx(expected, abs=1e-5) and expected == pytest.approx(-0.3702, abs=1e-4)
    assert h.updates[-1][1]["level"] == -round(32767 * expected / 2.5) == 4852  # inverted
    fb.close()


def test_matched_to_pygame_s_joystick_by_name_guid_and_index(car):
    a, b, c = FakeHaptic(WHEEL_CAPS), FakeHaptic(WHEEL_CAPS), FakeHaptic(WHEEL_CAPS)
    sdl = FakeSdl((G25, "0300bbbb", a), (G25, GUID, b), (G25, GUID, c))
    fb = SdlHaptic(TorqueModel(car), JoystickId(G25, GUID, 2), sdl_module=sdl)
    assert fb.available and sdl.opened[-1].index == 2  # two identical wheels: pygame's index decides
    fb.close()
    fb = SdlHaptic(TorqueModel(car), JoystickId(G25, GUID, 0), sdl_module=sdl)
    assert fb.available and sdl.opened[-1].index == 1  # index 0 is another G25 (another GUID)
    fb.close()
    fb = SdlHaptic(TorqueModel(car), JoystickId(G25.upper(), "ffff", 5), sdl_module=sdl)
    assert fb.available and sdl.opened[-1].index == 0  # GUID spelled otherwise: by name alone
    fb.close()


@pytest.mark.parametrize(("sdl", "joystick", "words"), [
    (lambda: FakeSdl(("Logitech G29 Driving Force Racing Wheel", GUID, FakeHaptic(WHEEL_CAPS))),
     JoystickId(G25, GUID, 0), "no joystick named 'Logitech G25 Racing Wheel'"),
    (lambda: FakeSdl((G25, GUID, None)), JoystickId(G25, GUID, 0), "no force feedback SDL can drive"),
    (lambda: FakeSdl((G25, GUID, FakeHaptic(sdl2.SDL_HAPTIC_SINE | sdl2.SDL_HAPTIC_LEFTRIGHT))),
     JoystickId(G25, GUID, 0), "no constant-force effect (offers: nothing)"),
    (lambda: FakeSdl((G25, GUID, FakeHaptic(WHEEL_CAPS)), init_fails=True), JoystickId(G25, GUID, 0),
     "would not start (haptic subsystem not available)"),
    (lambda: FakeSdl(), None, "does not name its joystick"),
])
def test_off_with_one_line_where_it_cannot(car, sdl, joystick, words):
    fake = sdl()
    fb = SdlHaptic(TorqueModel(car), joystick, sdl_module=fake)
    assert not fb.available and words in fb.message and "\n" not in fb.message
    assert fb.message.startswith("force feedback (SDL) off: ")
    assert fake.inits == fake.quits  # subsystems released again
    assert all(js.closed for js in fake.opened)
    fb.update(row(mz=(-3.0, -2.0)))  # harmless while off
    assert fb.torque < 0.0
    fb.close()


def test_a_wheel_that_vanishes_is_closed_without_raising(car):
    h = FakeHaptic(WHEEL_CAPS)
    sdl = FakeSdl((G25, GUID, h))
    fb = SdlHaptic(TorqueModel(car), JoystickId(G25, GUID, 0), sdl_module=sdl)
    fb.update(row(mz=(-3.0, -2.0)))
    assert fb.available and h.updates
    h.gone = True
    fb.update(row(mz=(-4.0, -2.0)))
    assert not fb.available and "went away" in fb.message and "No such device" in fb.message
    assert h.closed and sdl.opened[0].closed and sdl.quits == 1
    fb.update(row(mz=(-5.0, -2.0)))
    fb.close()
    assert sdl.quits == 1  # once


def test_no_pysdl2_is_a_message(monkeypatch, car):
    monkeypatch.setitem(sys.modules, "sdl2", None)  # import sdl2 -> ImportError
    fb = SdlHaptic(TorqueModel(car), JoystickId(G25, GUID, 0))
    assert not fb.available and "PySDL2 is not installed" in fb.message


def test_this_machine_s_sdl_without_a_wheel(car):
    fb = SdlHaptic(TorqueModel(car), JoystickId(G25, GUID, 0))  # the real PySDL2 and SDL library
    if fb.available:
        fb.close()
        pytest.skip("a G25 with force feedback is connected")
    assert fb.message.startswith("force feedback (SDL) off:") and "\n" not in fb.message
    fb.close()


def test_sdl_first_then_evdev_and_the_hot_plug(car):
    """A real WheelInput (pygame, posted hot-plug events; only the joystick is faked); SDL's and
    evdev's boundaries faked: SDL drives the wheel it matches; a wheel SDL cannot drive falls back
    to evdev with both reasons in one line; unplugged, everything is closed."""
    import os

    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    from dil_app.adapters import wheel as W
    from fake_devices import FakeJoystick
    from test_ffb import WHEEL_FF, FakeDevice, FakeEvdev

    pg = W.init_pygame()
    pg.event.clear()
    sticks = [FakeJoystick(iid=7), FakeJoystick(iid=8)]
    h = FakeHaptic(WHEEL_CAPS)
    sdl = FakeSdl((G25, GUID, h))
    evdev = FakeEvdev(FakeDevice("/dev/input/event5", G25, WHEEL_FF))
    wheel = W.WheelInput(joystick_factory=lambda i: sticks[i])
    fb = WheelForceFeedback(car, wheel, sdl_module=sdl, evdev_module=evdev)
    assert fb.backends == ("sdl", "evdev") and not fb.available

    pg.event.post(pg.event.Event(pg.JOYDEVICEADDED, device_index=0))
    wheel.poll()
    assert wheel.joystick_id == JoystickId(G25, GUID, 0)
    fb.update(row())
    fb.wait()
    assert fb.available and fb.backend == "SDL" and "SDL" in fb.poll_message()
    ffb = wheel.preset.ffb  # g25: gain 0.2, peak 2.5 N m
    fb.update(row(mz=(-3.0, -2.0), t=0.01))
    assert h.updates[-1][1]["level"] == round(32767 * ffb.gain * (-5.0 / (N_AXIS * RATIO)) / ffb.max_torque)
    assert evdev.devices["/dev/input/event5"].uploads == []  # evdev untouched while SDL drives

    pg.event.post(pg.event.Event(pg.JOYDEVICEREMOVED, instance_id=7))
    wheel.poll()
    fb.update(row(t=0.02))
    fb.wait()
    assert not fb.available and "unplugged" in fb.poll_message() and h.closed and sdl.inits == sdl.quits

    sdl.devices = [(G25, GUID, None)]  # plugged in again, but SDL sees no force feedback on it
    pg.event.post(pg.event.Event(pg.JOYDEVICEADDED, device_index=1))
    wheel.poll()
    fb.update(row(t=0.03))
    fb.wait()
    assert fb.available and fb.backend == "evdev" and "event5" in fb.poll_message()
    fb.close()
    fb2 = WheelForceFeedback(car, wheel, sdl_module=FakeSdl(), evdev_module=FakeEvdev())
    assert not fb2.available
    assert fb2.message.startswith("force feedback off: SDL: SDL lists no joystick named")
    assert "; evdev: no input devices" in fb2.message and "\n" not in fb2.message
    fb2.close()
    wheel.close()
    pg.event.clear()
