"""Force feedback: what the driver feels of the simulated front tires, on the wheel.

The torque is :mod:`dil_app.vehicle.steering_feel` (pure physics of the output row and the
vehicle's steering params): the front tires' aligning moments, their side forces times the
mechanical trail and their drive/brake forces times the scrub radius, all about the steering
axis and through the steering ratio, with the steering system's Coulomb friction and viscous
damping on the steering-wheel speed (:class:`TorqueModel` takes the speed from successive rows).
A vehicle file without the geometry (an old one) gives only the aligning moments (``NO_GEOMETRY``
notice). In a left turn Fy > 0 and Mz < 0 on the front tires, so the torque is negative,
towards the right: self-aligning.

Two device backends, tried in the order of ``BACKENDS`` by :class:`WheelForceFeedback`, which
follows the wheel's hot-plug:

* ``sdl`` (:mod:`dil_app.adapters.haptic_sdl`, PySDL2): the default on every platform; Windows
  (DirectInput), Linux and macOS; constant force, the wheel's damper where it has one;
* ``evdev`` (:class:`ForceFeedback`, python-evdev, Linux only): kept for one thing SDL cannot
  do: say why. SDL's Linux backend skips an event node it may not open for writing and reports
  the wheel as having no force feedback; evdev names the node and the permission (add a udev
  rule or the input group). It also drives the wheel when PySDL2 or its SDL library is missing.

Both are :class:`~dil_app.adapters.ffb_base.ForceFeedbackBase`: the level, sending it only when it
changes, turning off with a one-line message and closing are the base's; each backend has only its
device calls.

evdev's effect: it finds the wheel's ``/dev/input/event*`` with EV_FF and FF_CONSTANT, turns the
wheel's own spring (FF_AUTOCENTER) off, uploads one FF_CONSTANT effect of infinite length and,
at each :meth:`ForceFeedback.update`, re-uploads it with the new level: level = round(32767
clip(gain T_sw / max_torque, -1, 1)), direction 0x4000 (Linux's ff.rst: "left", the direction
SDL's SDL_HAPTIC_STEERING_AXIS gives on Linux too), so a positive level pushes the rim to the
left, the sign of T_sw; ``invert`` flips it for a driver that does the opposite (not checked on
hardware here: no wheel on this machine). Missing library, no such device, no write permission
or a wheel that vanishes: ``available`` False with a one-line ``message``, never an exception
into the loop.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from typing import Any

import numpy as np

from dil_app.adapters.ffb_base import DEFAULT_MAX_TORQUE, ForceFeedbackBase
from dil_app.adapters.haptic_sdl import SdlHaptic
from dil_app.vehicle import layout as L
from dil_app.vehicle.steering_feel import NO_GEOMETRY, SteeringFeel, SteeringRate, has_geometry, steering_feel

DIRECTION_LEFT = 0x4000  # linux ff.rst: 0x4000 = 90 deg = left


def _steering(car: Any) -> Any:
    return car.vehicle.params.steering


def steering_torque(out_row: np.ndarray, car: Any, sw_rate: float = 0.0) -> float:
    """[N m] at the steering wheel, + = towards the left (ISO 8855), from one output row.

    ``sw_rate`` [rad/s]: the steering-wheel speed the friction and damping oppose.
    """
    return steering_feel(out_row, _steering(car), sw_rate, ratio=float(car.P[L.P_STEER_RATIO])).total


class TorqueModel:
    """The steering-wheel torque of successive output rows: :func:`steering_feel` with the
    steering-wheel speed from the rows' angle and time; ``feel`` is the last one by source."""

    def __init__(self, car: Any) -> None:
        self.steering = _steering(car)
        self.ratio = float(car.P[L.P_STEER_RATIO])
        self.rate = SteeringRate()
        self.feel = SteeringFeel(0.0, 0.0, 0.0, 0.0, 0.0)
        self.note = "" if has_geometry(self.steering) else NO_GEOMETRY

    def __call__(self, out_row: np.ndarray, damping_in_device: bool = False) -> float:
        """[N m] of this row; without the damping term where the wheel's firmware damps."""
        self.feel = f = steering_feel(out_row, self.steering, self.rate.update(out_row), ratio=self.ratio)
        return f.total - f.damping if damping_in_device else f.total


class ForceFeedback(ForceFeedbackBase):
    """A constant-force effect on the wheel that follows :func:`steering_torque`, through evdev."""

    backend = "evdev"

    def __init__(self, car: Any, device: str | None = None, *, gain: float = 1.0, evdev_module: Any = None,
                 max_torque: float = DEFAULT_MAX_TORQUE, invert: bool = False,
                 torque_model: TorqueModel | None = None) -> None:
        """``device``: a substring of the wheel's evdev name ("G25") or a /dev/input/event path;
        None = the first device with FF_CONSTANT. ``max_torque`` [N m]: the device's peak
        (a preset's ``ffb.max_torque``), ``invert``: a preset's ``ffb.invert``."""
        super().__init__(torque_model or TorqueModel(car), gain=gain, max_torque=max_torque, invert=invert)
        self.car = car
        self._dev: Any = None
        self._effect: Any = None
        self._ev: Any = None
        self._start(device, evdev_module)

    @classmethod
    def for_preset(cls, car: Any, preset: Any, *, gain: float = 1.0, evdev_module: Any = None,
                   torque_model: TorqueModel | None = None) -> ForceFeedback:
        """The wheel a device preset describes: found by its ``match`` names, its ``ffb`` peak, gain
        (times ``gain``) and sign."""
        fb = None
        for pattern in (*preset.match, None):  # by name first; else any constant-force device
            fb = cls(car, pattern, gain=gain * preset.ffb.gain, evdev_module=evdev_module,
                     max_torque=preset.ffb.max_torque, invert=preset.ffb.invert, torque_model=torque_model)
            if fb.available or "permission" in fb.message or "not installed" in fb.message:
                return fb
        return fb

    # ------------------------------------------------------------------ device
    def _open(self, device: str | None, evdev_module: Any) -> None:
        if evdev_module is None:
            try:
                import evdev as evdev_module  # noqa: PLC0415 - optional, Linux only
            except ImportError:
                self.message = f"{self.off}python-evdev is not installed (Linux only)"
                return
        ev = self._ev = evdev_module
        ec = ev.ecodes
        paths = list(ev.list_devices())
        if not paths:
            self.message = f"{self.off}no input devices (/dev/input/event*) readable"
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
                self.message = (f"{self.off}no write permission on {path} ({name}): add a udev rule "
                                "or the input group")
                return
            self._dev = dev
            self.available = True
            self.message = f"force feedback on: {name} ({path}), peak {self.max_torque:.1f} N m, gain {self.gain:g}"
            return
        if denied:
            self.message = f"{self.off}no permission to open {', '.join(denied)}"
        else:
            want = f" named '{device}'" if device else ""
            self.message = f"{self.off}no device{want} with a constant-force effect (EV_FF FF_CONSTANT)"

    def _make_effect(self, level: int) -> Any:
        ff = self._ev.ff
        ec = self._ev.ecodes
        return ff.Effect(
            ec.FF_CONSTANT, -1, DIRECTION_LEFT,
            ff.Trigger(0, 0),
            ff.Replay(0, 0),  # length 0: infinite (ff-memless), no delay
            ff.EffectType(ff_constant_effect=ff.Constant(level, ff.Envelope(0, 0, 0, 0))),
        )

    def _send_level(self, level: int) -> str | None:
        try:
            eff = self._make_effect(level)
            eff.id = self._effect.id
            self._dev.upload_effect(eff)  # same id: the kernel updates the playing effect
        except OSError as e:
            return str(e.strerror or e)
        self._effect = eff
        return None

    def _stop_effects(self) -> None:
        dev = self._dev
        if dev is not None and self._effect is not None:
            try:
                dev.write(self._ev.ecodes.EV_FF, self._effect.id, 0)
                dev.erase_effect(self._effect.id)
            except Exception:  # noqa: BLE001 - unplugged meanwhile
                pass

    def _release(self) -> None:
        dev, self._dev = self._dev, None
        if dev is not None:
            try:
                dev.close()
            except Exception:  # noqa: BLE001 - already gone
                pass


class WheelForceFeedback:
    """Force feedback that follows the wheel adapter's hot-plug: the effect is opened when a wheel
    is plugged in (at start or later), dropped when it goes, and opened again on re-plug.

    ``wheel`` is the :class:`~dil_app.adapters.wheel.WheelInput` (read: ``connected``,
    ``preset``, ``joystick_id``). The ``backends`` (default every one of ``BACKENDS``, SDL first)
    are tried in order and the first that opens the wheel drives it; if none does, ``message``
    gives each one's reason on one line. Opening a device starts SDL's subsystems or lists and
    opens /dev/input nodes, and uploads an effect (a few ms): at start it is done at once, later
    in a short thread of its own so the paced loop never waits for it; :meth:`update` (the loop,
    100 Hz) only compares three attributes and forwards to the open :class:`SdlHaptic` or
    :class:`ForceFeedback`, which share one :class:`TorqueModel`. A wheel whose event node cannot
    be opened yet (udev still setting its permissions) is retried every ``retry_calls`` updates
    (2 s at 100 Hz), up to ``retries`` times per plug-in. Messages (on, off, why) are queued for
    :meth:`poll_message`.
    """

    def __init__(self, car: Any, wheel: Any, *, gain: float = 1.0, evdev_module: Any = None, sdl_module: Any = None,
                 backends: tuple[str, ...] | None = None, retry_calls: int = 200, retries: int = 5) -> None:
        self.car = car
        self.wheel = wheel
        self.gain = float(gain)
        self._evdev = evdev_module
        self._sdl = sdl_module
        self.backends = tuple(BACKENDS) if backends is None else tuple(backends)
        unknown = [b for b in self.backends if b not in BACKENDS]
        if unknown:
            raise ValueError(f"force feedback backend {unknown[0]!r}: unknown; known: {', '.join(BACKENDS)}")
        self.retry_calls = int(retry_calls)
        self.retries = int(retries)
        self.torque = 0.0
        self.torque_model = TorqueModel(car)
        self._fb: Any = None  # the open SdlHaptic or ForceFeedback
        self._key: tuple = (False, None, None)  # (connected, preset, joystick) the current effect was opened for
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
        """The last constant-force level written (0 without an open effect)."""
        fb = self._fb
        return fb.level if fb is not None else 0

    @property
    def backend(self) -> str:
        """Which backend drives the wheel ('SDL', 'evdev'), '' without an open effect."""
        return self._fb.backend if self.available else ""

    def _wheel_key(self) -> tuple:
        return bool(self.wheel.connected), self.wheel.preset, getattr(self.wheel, "joystick_id", None)

    def _say(self, msg: str) -> None:
        self.message = msg
        self._messages.append(msg)

    def _open_for(self, key: tuple) -> Any:
        """The first backend that opens the wheel; else the last one tried, its message naming every reason."""
        reasons, fb = [], None
        for name in self.backends:
            fb = BACKENDS[name](self, key)
            if fb.available:
                return fb
            why = fb.message.removeprefix(fb.off)
            reasons.append(f"{fb.backend}: {why}")
            fb.close()
        if fb is not None:
            fb.message = "force feedback off: " + "; ".join(reasons)
            fb.available = False
        return fb

    def _open_sdl(self, key: tuple) -> SdlHaptic:
        preset, joystick = key[1], key[2]
        ffb = getattr(preset, "ffb", None)
        damping = float(self.torque_model.steering.damping)
        kw = {"gain": self.gain, "sdl_module": self._sdl, "damping": damping}
        if ffb is not None:
            kw.update(gain=self.gain * ffb.gain, max_torque=ffb.max_torque, invert=ffb.invert,
                      damper_speed=ffb.damper_speed)
        return SdlHaptic(self.torque_model, joystick, **kw)

    def _open_evdev(self, key: tuple) -> ForceFeedback:
        preset = key[1]
        kw = {"gain": self.gain, "evdev_module": self._evdev, "torque_model": self.torque_model}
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
            self.torque = self.torque_model(out_row)  # nothing to write to (yet)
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


# backend name -> opener(WheelForceFeedback, key): tried in this order, the first that opens wins
BACKENDS: dict[str, Callable[[WheelForceFeedback, tuple], Any]] = {
    "sdl": WheelForceFeedback._open_sdl,
    "evdev": WheelForceFeedback._open_evdev,
}


def _check_sign() -> None:  # pragma: no cover - documentation aid: python -m dil_app.adapters.ffb
    """Print the torque of steady left turns by source: negative (towards the right) = self-aligning;
    it rises with the steering angle, then falls as the front tires pass their peak (lightening);
    then what one update of the torque model costs."""
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.vehicle.pack import Car

    car = Car.from_vehicle(load_vehicle())
    st = _steering(car)
    print("steady left turns at 12 m/s, 3 s, 2nd gear, 25 % throttle: steering-wheel torque [N m] by source")
    print(" sw deg  yaw rad/s  alpha_FL deg  aligning  trail  kickback  total")
    for deg in (5.0, 10.0, 15.0, 20.0, 30.0, 40.0, 60.0, 80.0, 100.0):
        S = car.initial_state(speed=12.0, gear=2)
        U = car.inputs(3000)
        U[:, L.U_STEER] = math.radians(deg)
        U[:, L.U_GEAR] = 2
        U[:, L.U_THROTTLE] = 0.25
        out = car.run(S, U, every=3000)[-1]
        f = steering_feel(out, st, ratio=float(car.P[L.P_STEER_RATIO]))
        print(f"{deg:7.0f} {out[L.O_YAW_RATE]:+10.3f} {math.degrees(out[L.O_ALPHA]):+13.2f} {f.aligning:+9.2f} "
              f"{f.trail:+6.2f} {f.kickback:+9.2f} {f.total:+6.2f}")
    if not has_geometry(st):
        print(NO_GEOMETRY)
    import os
    import timeit

    model = TorqueModel(car)

    def tick() -> None:
        out[L.O_TIME] += 0.01
        model(out)

    n = 20000
    best = min(timeit.repeat(tick, number=n, repeat=5)) / n
    load = f"{os.getloadavg()[0]:.2f}" if hasattr(os, "getloadavg") else "not known here"
    print(f"the torque model per force-feedback update: {best * 1e6:.1f} us (best of 5 x {n}; "
          f"load {load}), {best * 100 * 100:.3f} % of a core at 100 Hz")


if __name__ == "__main__":  # pragma: no cover
    _check_sign()
