"""Force feedback: the steering torque of the simulated front tires, as a constant force on the wheel.

:func:`steering_torque` is pure physics of the output row. The torque about each front
kingpin is the tire's aligning moment plus its lateral force times the mechanical trail
(caster trail), M_k = Mz - t_m Fy (ISO 8855, z up: a positive moment turns the road wheel
left). The vehicle file has no caster or mechanical trail (thesis 4.2.7 models the steering
as a pure ratio), so ``t_m`` is 0 there and only Mz, the pneumatic trail of the MF 5.2 tire,
is felt; a ``steering.mechanical_trail`` [m] field, if the vehicle params ever carry one, is
used. Through the rack (``rack_to_wheel`` 19.07 rad/m) and the pinion (``rack_ratio``
92.6 rad/m) virtual work gives the steering-wheel torque: T_sw d(theta_sw) = M_k d(delta)
with delta = theta_sw / (92.6 / 19.07), so T_sw = (M_k,FL + M_k,FR) / 4.856, the model's
``P_STEER_RATIO`` (how ``model.py`` turns the steering-wheel angle into the road-wheel
angle). In a left turn Fy > 0 and Mz < 0 on the front tires, so the torque is negative,
towards the right: self-aligning.

:class:`ForceFeedback` is the device adapter (python-evdev, Linux): it finds the wheel's
``/dev/input/event*`` with EV_FF and FF_CONSTANT, turns the wheel's own spring
(FF_AUTOCENTER) off, uploads one FF_CONSTANT effect of infinite length and, at each
:meth:`update`, re-uploads it with the new level: level = round(32767 clip(gain T_sw /
max_torque, -1, 1)), direction 0x4000. Linux's ff.rst gives the direction of 0x4000 as
"left", so a positive level pushes the rim to the left, the sign of T_sw; ``invert`` flips it
for a driver that does the opposite (not checked on hardware here: no wheel on this machine).
Missing evdev, no such device, no write permission or a wheel that vanishes: ``available``
False with a one-line ``message``, never an exception into the loop.
"""

from __future__ import annotations

import math
import threading
from typing import Any

import numpy as np

from dil_app.vehicle import layout as L

LEVEL_MAX = 32767  # int16 level of an FF_CONSTANT effect (linux/input.h struct ff_constant_effect)
DIRECTION_LEFT = 0x4000  # linux ff.rst: 0x4000 = 90 deg = left
DEFAULT_MAX_TORQUE = 2.5  # [N m] peak torque of a Logitech G25/G27 (presets/g25.yaml)
NO_TRAIL = ("the vehicle params have no mechanical (caster) trail: force feedback uses the tires' "
            "aligning moments only")


def mechanical_trail(car: Any) -> float:
    """[m] caster trail of the front wheels from the vehicle params, 0 if they have none."""
    steering = getattr(getattr(getattr(car, "vehicle", None), "params", None), "steering", None)
    trail = getattr(steering, "mechanical_trail", None)
    return float(trail) if trail is not None else 0.0


def steering_torque(out_row: np.ndarray, car: Any) -> float:
    """[N m] at the steering wheel, + = towards the left (ISO 8855), from one output row."""
    t_m = mechanical_trail(car)
    m_k = 0.0
    for i in (0, 1):  # FL, FR
        m_k += float(out_row[L.O_MZ + i]) - t_m * float(out_row[L.O_FY + i])
    return m_k / float(car.P[L.P_STEER_RATIO])


def torque_level(torque: float, gain: float, max_torque: float, invert: bool = False) -> int:
    """FF_CONSTANT level for a steering-wheel torque [N m]: gain, clipped at the device's peak."""
    x = min(max(gain * torque / max_torque, -1.0), 1.0)
    level = round(LEVEL_MAX * x)
    return -level if invert else level


class ForceFeedback:
    """A constant-force effect on the wheel that follows :func:`steering_torque`."""

    def __init__(self, car: Any, device: str | None = None, *, gain: float = 1.0, evdev_module: Any = None,
                 max_torque: float = DEFAULT_MAX_TORQUE, invert: bool = False) -> None:
        """``device``: a substring of the wheel's evdev name ("G25") or a /dev/input/event path;
        None = the first device with FF_CONSTANT. ``max_torque`` [N m]: the device's peak
        (a preset's ``ffb.max_torque``), ``invert``: a preset's ``ffb.invert``."""
        self.car = car
        self.gain = float(gain)
        self.max_torque = float(max_torque)
        self.invert = bool(invert)
        self.available = False
        self.message = ""
        self.torque = 0.0  # [N m] last steering-wheel torque
        self.level = 0  # last level written
        self.trail_note = "" if mechanical_trail(car) else NO_TRAIL
        self._dev: Any = None
        self._effect: Any = None
        self._ev: Any = None
        try:
            self._open(device, evdev_module)
        except Exception as e:  # noqa: BLE001 - any device trouble: off with a message
            self._fail(f"force feedback off: {e}")

    @classmethod
    def for_preset(cls, car: Any, preset: Any, *, gain: float = 1.0, evdev_module: Any = None) -> ForceFeedback:
        """The wheel a device preset describes: found by its ``match`` names, its ``ffb`` peak and sign."""
        fb = None
        for pattern in (*preset.match, None):  # by name first; else any constant-force device
            fb = cls(car, pattern, gain=gain, evdev_module=evdev_module, max_torque=preset.ffb.max_torque,
                     invert=preset.ffb.invert)
            if fb.available or "permission" in fb.message or "not installed" in fb.message:
                return fb
        return fb

    # ------------------------------------------------------------------ device
    def _open(self, device: str | None, evdev_module: Any) -> None:
        if evdev_module is None:
            try:
                import evdev as evdev_module  # noqa: PLC0415 - optional, Linux only
            except ImportError:
                self.message = "force feedback off: python-evdev is not installed (Linux only)"
                return
        ev = self._ev = evdev_module
        ec = ev.ecodes
        paths = list(ev.list_devices())
        if not paths:
            self.message = "force feedback off: no input devices (/dev/input/event*) readable"
            return
        denied = []
        for path in paths:
            if device is not None and device.startswith("/dev/") and path != device:
                continue
            try:
                dev = ev.InputDevice(path)
            except PermissionError:
                denied.append(path)
                continue
            except OSError:
                continue
            name = str(getattr(dev, "name", ""))
            if device is not None and not device.startswith("/dev/") and device.lower() not in name.lower():
                dev.close()
                continue
            ff = dev.capabilities().get(ec.EV_FF, [])
            if ec.FF_CONSTANT not in ff:
                dev.close()
                continue
            try:
                if ec.FF_AUTOCENTER in ff:
                    dev.write(ec.EV_FF, ec.FF_AUTOCENTER, 0)  # the car, not the wheel's spring, centres it
                if ec.FF_GAIN in ff:
                    dev.write(ec.EV_FF, ec.FF_GAIN, 0xFFFF)
                self._effect = self._make_effect(0)
                self._effect.id = -1
                eid = dev.upload_effect(self._effect)
                self._effect.id = eid
                dev.write(ec.EV_FF, eid, 1)  # play (length 0 = until stopped)
            except PermissionError:
                dev.close()
                self.message = (f"force feedback off: no write permission on {path} ({name}): add a udev rule "
                                "or the input group")
                return
            self._dev = dev
            self.available = True
            self.message = f"force feedback on: {name} ({path}), peak {self.max_torque:.1f} N m, gain {self.gain:g}"
            return
        if denied:
            self.message = f"force feedback off: no permission to open {', '.join(denied)}"
        else:
            want = f" named '{device}'" if device else ""
            self.message = f"force feedback off: no device{want} with a constant-force effect (EV_FF FF_CONSTANT)"

    def _make_effect(self, level: int) -> Any:
        ff = self._ev.ff
        ec = self._ev.ecodes
        return ff.Effect(
            ec.FF_CONSTANT, -1, DIRECTION_LEFT,
            ff.Trigger(0, 0),
            ff.Replay(0, 0),  # length 0: infinite (ff-memless), no delay
            ff.EffectType(ff_constant_effect=ff.Constant(level, ff.Envelope(0, 0, 0, 0))),
        )

    def _fail(self, message: str) -> None:
        self.available = False
        self.message = message
        dev = self._dev
        self._dev = None
        if dev is not None:
            try:
                dev.close()
            except Exception:  # noqa: BLE001 - already gone
                pass

    # ------------------------------------------------------------------ public
    def update(self, out_row: np.ndarray) -> None:
        """Set the effect to the torque of this output row (call at <= 100 Hz); never raises."""
        self.torque = steering_torque(out_row, self.car)
        if not self.available:
            return
        level = torque_level(self.torque, self.gain, self.max_torque, self.invert)
        if level == self.level:
            return  # unchanged: no ioctl
        try:
            eff = self._make_effect(level)
            eff.id = self._effect.id
            self._dev.upload_effect(eff)  # same id: the kernel updates the playing effect
            self._effect = eff
            self.level = level
        except OSError as e:
            self._fail(f"force feedback off: the wheel went away ({e.strerror or e})")

    def close(self) -> None:
        """Stop and remove the effect and release the device."""
        dev = self._dev
        if dev is not None and self._effect is not None:
            try:
                dev.write(self._ev.ecodes.EV_FF, self._effect.id, 0)
                dev.erase_effect(self._effect.id)
            except Exception:  # noqa: BLE001 - unplugged meanwhile
                pass
        self._fail(self.message if not self.available else "force feedback closed")


class WheelForceFeedback:
    """Force feedback that follows the wheel adapter's hot-plug: the effect is opened when a wheel
    is plugged in (at start or later), dropped when it goes, and opened again on re-plug.

    ``wheel`` is the :class:`~dil_app.adapters.wheel.WheelInput` (read: ``connected``,
    ``preset``). Opening a device lists and opens /dev/input nodes and uploads an effect (file
    I/O and ioctls, a few ms): at start it is done at once, later in a short thread of its own
    so the paced loop never waits for it; :meth:`update` (the loop, 100 Hz) only compares two
    attributes and forwards to the open :class:`ForceFeedback`. A wheel whose event node cannot
    be opened yet (udev still setting its permissions) is retried every ``retry_calls`` updates
    (2 s at 100 Hz), up to ``retries`` times per plug-in. Messages (on, off, why) are queued for
    :meth:`poll_message`.
    """

    def __init__(self, car: Any, wheel: Any, *, gain: float = 1.0, evdev_module: Any = None,
                 retry_calls: int = 200, retries: int = 5) -> None:
        self.car = car
        self.wheel = wheel
        self.gain = float(gain)
        self._evdev = evdev_module
        self.retry_calls = int(retry_calls)
        self.retries = int(retries)
        self.torque = 0.0
        self._fb: ForceFeedback | None = None
        self._key: tuple = (False, None)  # (connected, preset) the current effect was opened for
        self._thread: threading.Thread | None = None
        self._calls = 0
        self._tries = 0
        self._messages: list[str] = []
        self.message = "force feedback: waiting for a wheel"
        key = self._wheel_key()
        if key[0]:
            self._reopen(key)  # at start, before the loop is paced: at once
            self._messages.clear()  # the caller reads ``message`` now
        self._key = key

    # ------------------------------------------------------------------ state
    @property
    def available(self) -> bool:
        """Whether a force-feedback effect is open on the wheel."""
        fb = self._fb
        return fb is not None and fb.available

    @property
    def level(self) -> int:
        """The last FF_CONSTANT level written (0 without an open effect)."""
        fb = self._fb
        return fb.level if fb is not None else 0

    def _wheel_key(self) -> tuple:
        return bool(self.wheel.connected), self.wheel.preset

    def _say(self, msg: str) -> None:
        self.message = msg
        self._messages.append(msg)

    def _open_for(self, key: tuple) -> ForceFeedback:
        preset = key[1]
        kw = {"gain": self.gain, "evdev_module": self._evdev}
        if preset is not None and getattr(preset, "ffb", None) is not None:
            return ForceFeedback.for_preset(self.car, preset, **kw)
        return ForceFeedback(self.car, None, **kw)

    def _reopen(self, key: tuple) -> None:
        old, self._fb = self._fb, None
        if old is not None:
            old.close()
        if not key[0]:
            self._say("force feedback off: the wheel was unplugged")
            return
        fb = self._open_for(key)
        self._fb = fb
        self._say(fb.message)

    def _start(self, key: tuple) -> None:
        self._thread = threading.Thread(target=self._reopen, args=(key,), name="dil-ffb-open", daemon=True)
        self._thread.start()

    def wait(self, timeout: float | None = 5.0) -> None:
        """Until a device being opened in the background is open (tests; the loop never waits)."""
        t = self._thread
        if t is not None:
            t.join(timeout)

    # ------------------------------------------------------------------ the loop's calls
    def update(self, out_row: np.ndarray) -> None:
        """Send the steering torque of model output row ``out_row`` to the wheel (100 Hz, from the loop).

        Without an open effect only :attr:`torque` [N m] is updated; (re)opening happens off the loop.
        """
        fb = None if self._opening() else self._fb
        if fb is None:
            self.torque = steering_torque(out_row, self.car)  # nothing to write to (yet)
            return
        was = fb.available
        fb.update(out_row)
        self.torque = fb.torque
        if was and not fb.available:
            self._say(fb.message)

    def _opening(self) -> bool:
        """Start (re)opening the device when the wheel changed, or to retry; True while that runs."""
        if self._thread is not None:
            if self._thread.is_alive():
                return True
            self._thread = None
        key = self._wheel_key()
        self._calls += 1
        if key != self._key:  # plugged in, unplugged, another preset
            self._key, self._tries = key, 0
        elif not (key[0] and not self.available and self._tries < self.retries and self._calls >= self.retry_calls):
            return False
        else:
            self._tries += 1  # plugged in, but its effect could not be opened (yet): try again
        self._calls = 0
        self._start(key)
        return True

    def poll_message(self) -> str | None:
        """The oldest message not yet taken (on, off and why), or None."""
        return self._messages.pop(0) if self._messages else None

    def close(self) -> None:
        """Wait for a pending open, then close the effect."""
        self.wait()
        fb, self._fb = self._fb, None
        if fb is not None:
            fb.close()


def _check_sign() -> None:  # pragma: no cover - documentation aid: python -m dil_app.adapters.ffb
    """Print the torque of a steady left turn: negative (towards the right) = self-aligning."""
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.vehicle.pack import Car

    car = Car.from_vehicle(load_vehicle())
    S = car.initial_state(speed=12.0, gear=2)
    U = car.inputs(2000)
    U[:, L.U_STEER] = math.radians(30.0)
    U[:, L.U_GEAR] = 2
    U[:, L.U_THROTTLE] = 0.25
    out = car.run(S, U, every=2000)[-1]
    print(f"left turn, yaw rate {out[L.O_YAW_RATE]:+.3f} rad/s: Mz FL {out[L.O_MZ]:+.1f} FR {out[L.O_MZ + 1]:+.1f} N m, "
          f"steering-wheel torque {steering_torque(out, car):+.2f} N m; {NO_TRAIL if not mechanical_trail(car) else ''}")


if __name__ == "__main__":  # pragma: no cover
    _check_sign()
