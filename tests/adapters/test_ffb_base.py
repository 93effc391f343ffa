"""The force-feedback backends' shared base (``dil_app.adapters.ffb_base``): the same torques give
the same levels on evdev and on SDL, sent only when they change, and a wheel that goes away turns
either off the same way. Both backends run on the fakes of their device boundaries
(``tests/adapters/test_ffb.py``'s evdev, ``tests/adapters/test_haptic_sdl.py``'s SDL)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dil_app.adapters.ffb import ForceFeedback, TorqueModel
from dil_app.adapters.ffb_base import ForceFeedbackBase, torque_level
from dil_app.adapters.haptic_sdl import JoystickId, SdlHaptic, load_sdl
from dil_app.vehicle import layout as L

sdl2, _why = load_sdl()
needs_sdl = pytest.mark.skipif(sdl2 is None, reason=f"PySDL2 not usable here: {_why}")
G25 = "Logitech G25 Racing Wheel"
GUID = "030000006d04000099c2000011010000"  # tests/fake_devices.py FakeJoystick.get_guid()


def rows() -> list[np.ndarray]:
    """A left-front aligning moment swept -40 -> +40 -> -40 N m over 2 s at 100 Hz, the steering wheel
    turning back and forth, with every row repeated once (a repeat at the same time: no speed, and
    the level mostly unchanged). 40 N m is 8 N m at the steering wheel: clipped at both ends."""
    out = []
    for k in range(200):
        mz = -40.0 * math.cos(2.0 * math.pi * k / 200)
        r = np.zeros(L.O_SIZE)
        r[L.O_MZ + 0] = mz
        r[L.O_TIME] = 0.01 * k
        r[L.O_STEER_WHEEL] = 0.3 * math.sin(2.0 * math.pi * k / 200)
        out += [r, r.copy()]
    return out


def evdev_backend(car, **kw):
    from test_ffb import WHEEL_FF, FakeDevice, FakeEvdev

    dev = FakeDevice("/dev/input/event5", G25, WHEEL_FF)
    fb = ForceFeedback(car, "G25", evdev_module=FakeEvdev(dev), **kw)
    assert fb.available, fb.message
    return fb, dev, lambda: [u[3] for u in dev.uploads[1:]]  # uploads[0]: the effect at level 0 when opened


def sdl_backend(car, **kw):
    from test_haptic_sdl import WHEEL_CAPS, FakeHaptic, FakeSdl

    h = FakeHaptic(WHEEL_CAPS)  # no damper: the damping stays in the constant force, as on evdev
    sdl = FakeSdl((G25, GUID, h))
    fb = SdlHaptic(TorqueModel(car), JoystickId(G25, GUID, 0), sdl_module=sdl, **kw)
    assert fb.available, fb.message
    return fb, (h, sdl), lambda: [u[1]["level"] for u in h.updates]


def test_the_level_by_hand():
    assert torque_level(-1.0202, 0.8, 2.5) == round(32767 * 0.8 * -1.0202 / 2.5) == -10697
    assert torque_level(-1.0202, 0.8, 2.5, invert=True) == 10697
    assert torque_level(2.5, 1.0, 2.5) == 32767 and torque_level(100.0, 1.0, 2.5) == 32767  # clipped at the peak
    assert torque_level(-100.0, 1.0, 2.5) == -32767  # symmetric: never the int16's -32768
    assert torque_level(3.0, 0.0, 2.5) == 0


@needs_sdl
@pytest.mark.parametrize("kw", [{}, {"gain": 0.6, "max_torque": 2.1, "invert": True}])
def test_both_backends_send_the_same_levels_for_the_same_torques(car, kw):
    ev, _, ev_sent = evdev_backend(car, **kw)
    sd, _, sdl_sent = sdl_backend(car, **kw)
    assert isinstance(ev, ForceFeedbackBase) and isinstance(sd, ForceFeedbackBase)
    torques, expected, last = [], [], 0
    for r in rows():
        ev.update(r)
        sd.update(r)
        assert sd.torque == ev.torque  # the same torque model on the same rows
        torques.append(ev.torque)
        x = min(max(kw.get("gain", 1.0) * ev.torque / kw.get("max_torque", 2.5), -1.0), 1.0)
        level = -round(32767 * x) if kw.get("invert") else round(32767 * x)
        if level != last:  # sent only when it changes
            expected.append(level)
            last = level
        assert ev.level == sd.level == last
    assert ev_sent() == sdl_sent() == expected
    assert min(torques) < -2.5 and max(torques) > 2.5  # the sweep went past the peak both ways...
    assert {32767, -32767} <= set(expected)  # ...so both ends were clipped
    assert len(expected) < len(torques) - 10  # and the repeats and the clipped stretches sent nothing
    ev.close()
    sd.close()


@needs_sdl
def test_a_wheel_that_goes_away_turns_either_backend_off_the_same_way(car):
    ev, dev, ev_sent = evdev_backend(car)
    sd, (h, sdl), sdl_sent = sdl_backend(car)
    rs = rows()
    for r in rs[:80]:  # to 39 % of the sweep: clipped at -32767 by then
        ev.update(r)
        sd.update(r)
    n_ev, n_sdl = len(ev_sent()), len(sdl_sent())
    assert n_ev == n_sdl > 0
    dev.fail_upload = True  # the event node is gone
    h.gone = True  # SDL's update fails
    level = ev.level
    for fb in (ev, sd):
        fb.update(rs[100])  # half-way: another level to send, and the device refuses it
        assert torque_level(fb.torque, fb.gain, fb.max_torque) != level
        assert not fb.available and fb.level == level  # the last level sent is kept, the new one was not
        assert fb.message.startswith(f"{fb.off}the wheel went away (") and "\n" not in fb.message
    assert "No such device" in ev.message and "No such device" in sd.message
    assert dev.closed and h.closed and sdl.quits == sdl.inits == 1  # each device given back at once
    for r in rs[101:120]:  # off: the torque is still followed, nothing is sent
        ev.update(r)
        sd.update(r)
        assert ev.torque == sd.torque != 0.0
    assert len(ev_sent()) == n_ev and len(sdl_sent()) == n_sdl
    message = sd.message
    sd.close()
    ev.close()
    assert sd.message == message and "went away" in ev.message  # closing keeps why it went off
    assert sdl.quits == 1  # released once


@needs_sdl
def test_closing_a_working_backend(car):
    ev, dev, _ = evdev_backend(car)
    sd, (h, sdl), _ = sdl_backend(car)
    for fb in (ev, sd):
        fb.update(rows()[0])
        fb.close()
        assert not fb.available and fb.message == "force feedback closed"
        fb.close()  # twice: harmless
        assert fb.message == "force feedback closed"
    assert dev.erased == [0] and dev.closed
    assert h.stopped == [0] and h.destroyed == [0] and h.closed and sdl.quits == sdl.inits == 1
