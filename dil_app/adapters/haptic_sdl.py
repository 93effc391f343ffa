"""Force feedback through SDL 2's haptic API (PySDL2): Windows (DirectInput), Linux (evdev) and macOS.

The device boundary is the ``sdl`` module (PySDL2's ``sdl2``: its functions, structures and
constants); tests pass a fake of the few functions called here. PySDL2 loads its own SDL2
library (``pysdl2-dll``'s, else the system's), a second instance beside the one pygame bundles
for the inputs, so the haptic device is found in that instance as the joystick pygame has open:
same name and GUID (pygame's ``get_guid()``), the same device index breaking a tie between two
identical wheels. Its own events are switched off (``SDL_JoystickEventState(SDL_IGNORE)``:
pygame reads the wheel), it installs no signal handlers (``SDL_HINT_NO_SIGNAL_HANDLERS``:
``dil drive`` has its own) and leaves HIDAPI and RawInput to pygame (no haptic there). Each :class:`SdlHaptic` initialises the joystick and haptic
subsystems when it opens and quits them when it closes, so a wheel plugged in later is
enumerated afresh.

What is sent: ``SDL_HapticQuery`` for SDL_HAPTIC_CONSTANT (required), DAMPER and SPRING; the
device's own gain at 100 % and its autocentre spring off (the car, not the wheel, centres it);
one SDL_HAPTIC_CONSTANT effect of infinite length on SDL_HAPTIC_STEERING_AXIS (SDL maps it to
the wheel's axis on every platform: Linux direction 0x4000, DirectInput the first axis), updated
by ``SDL_HapticUpdateEffect`` when its level changes: level = round(32767 clip(gain T /
max_torque, -1, 1)), + = towards the left, ``invert`` flips it. Where the wheel has a DAMPER
condition and the preset gives ``ffb.damper_speed`` (> 0), the steering system's viscous damping
runs in the wheel's firmware at its own rate (a 100 Hz difference of the wheel's angle lags it by
up to 10 ms) with coefficient round(32767 gain c w_full / max_torque), c the vehicle's
``steering.damping`` [N m s/rad] and w_full the wheel speed at which the firmware's full
coefficient gives the device's peak (estimated in the presets, not checked on hardware); the
constant force then leaves the damping out. SPRING is not used: a spring would centre the wheel
by itself, and the car's centring is the tires' and the trail's, already in the constant force.

No PySDL2 or SDL library, no joystick of that name, no haptic support, no constant effect, or an
update that fails (the wheel went away): ``available`` False with a one-line ``message``, never
an exception into the loop.
"""

from __future__ import annotations

import ctypes
import warnings
from typing import Any, NamedTuple

from dil_app.adapters.ffb_base import DEFAULT_MAX_TORQUE, ForceFeedbackBase

COEFF_MAX = 32767  # SDL_HapticCondition.right_coeff / left_coeff are Sint16
SAT_MAX = 0xFFFF  # SDL_HapticCondition.right_sat / left_sat are Uint16


class JoystickId(NamedTuple):
    """The joystick pygame has open: its name, GUID (32 hex digits, '' if unknown) and device index."""

    name: str
    guid: str = ""
    index: int = -1


def load_sdl() -> tuple[Any, str]:
    """PySDL2's ``sdl2`` module, or None and the one-line reason it cannot be loaded."""
    try:
        with warnings.catch_warnings():  # "Using SDL2 binaries from pysdl2-dll": not the driver's concern
            warnings.simplefilter("ignore")
            import sdl2  # noqa: PLC0415 - optional: only dil drive with a wheel needs it
    except ImportError:
        return None, "PySDL2 is not installed (pip install pysdl2 pysdl2-dll)"
    except Exception as e:  # noqa: BLE001 - PySDL2 raises RuntimeError when it finds no SDL2 library
        return None, f"no SDL2 library for PySDL2 ({str(e).splitlines()[0] if str(e) else type(e).__name__})"
    return sdl2, ""


def damper_coefficient(damping: float, gain: float, max_torque: float, full_speed: float) -> int:
    """The DAMPER condition's coefficient for ``damping`` [N m s/rad] at the steering wheel.

    ``full_speed`` [rad/s]: the wheel speed at which the firmware's full coefficient gives the
    device's peak torque ``max_torque`` [N m]; 0 = no firmware damper.
    """
    if full_speed <= 0.0 or damping <= 0.0:
        return 0
    return round(COEFF_MAX * min(gain * damping * full_speed / max_torque, 1.0))


class SdlHaptic(ForceFeedbackBase):
    """A constant force on the wheel through SDL's haptic API, following a torque model.

    ``torque_model(out_row, damping_in_device) -> N m`` gives the steering-wheel torque of one
    output row (+ = towards the left); ``damping`` [N m s/rad] is the steering system's, for the
    firmware damper. ``joystick``: the :class:`JoystickId` of the wheel pygame has open.
    """

    backend = "SDL"
    off = "force feedback (SDL) off: "

    def __init__(self, torque_model: Any, joystick: JoystickId | None, *, gain: float = 1.0,
                 max_torque: float = DEFAULT_MAX_TORQUE, invert: bool = False, damping: float = 0.0,
                 damper_speed: float = 0.0, sdl_module: Any = None) -> None:
        super().__init__(torque_model, gain=gain, max_torque=max_torque, invert=invert)
        self.joystick = joystick
        self.features: tuple[str, ...] = ()  # what the device offers: constant, damper, spring, gain, autocenter
        self.damper_coeff = 0  # the firmware damper's coefficient (0: damping in the constant force)
        self._damping = float(damping)
        self._damper_speed = float(damper_speed)
        self._sdl: Any = None
        self._flags = 0
        self._js: Any = None
        self._haptic: Any = None
        self._effect: Any = None
        self._eid = -1
        self._damper_id = -1
        self._start(sdl_module)

    @property
    def damping_in_device(self) -> bool:
        """Whether the wheel's DAMPER condition runs the steering's damping (see the module's text)."""
        return bool(self.damper_coeff)

    # ------------------------------------------------------------------ device
    def _error(self) -> str:
        err = self._sdl.SDL_GetError()
        text = err.decode(errors="replace") if isinstance(err, bytes) else str(err or "")
        return text.strip().splitlines()[0] if text.strip() else "no reason given"

    def _open(self, sdl_module: Any) -> None:
        if self.joystick is None:  # a wheel adapter that cannot name its joystick: nothing to match
            self.message = f"{self.off}the wheel adapter does not name its joystick"
            return
        sdl = sdl_module
        if sdl is None:
            sdl, why = load_sdl()
            if sdl is None:
                self.message = f"{self.off}{why}"
                return
        self._sdl = sdl
        sdl.SDL_SetHint(sdl.SDL_HINT_NO_SIGNAL_HANDLERS, b"1")
        # this instance only looks for haptic devices: not through HIDAPI or Windows' RawInput
        # (neither backend has SDL haptic; DirectInput and Linux's evdev have), so it does not
        # take a wheel's HID interface away from pygame's instance
        sdl.SDL_SetHint(sdl.SDL_HINT_JOYSTICK_HIDAPI, b"0")
        sdl.SDL_SetHint(sdl.SDL_HINT_JOYSTICK_RAWINPUT, b"0")
        flags = sdl.SDL_INIT_JOYSTICK | sdl.SDL_INIT_HAPTIC
        if sdl.SDL_InitSubSystem(flags) != 0:
            self.message = f"{self.off}SDL's joystick/haptic subsystem would not start ({self._error()})"
            return
        self._flags = flags
        sdl.SDL_JoystickEventState(sdl.SDL_IGNORE)  # pygame reads the wheel; this instance queues nothing
        want = self.joystick
        index = self._find(want)
        if index is None:
            self._fail(f"{self.off}SDL lists no joystick named '{want.name}'")
            return
        js = sdl.SDL_JoystickOpen(index)
        if not js:
            self._fail(f"{self.off}cannot open joystick {index} '{want.name}' ({self._error()})")
            return
        self._js = js
        if sdl.SDL_JoystickIsHaptic(js) != 1:
            self._fail(f"{self.off}'{want.name}' has no force feedback SDL can drive")
            return
        haptic = sdl.SDL_HapticOpenFromJoystick(js)
        if not haptic:
            self._fail(f"{self.off}cannot open the haptic device of '{want.name}' ({self._error()})")
            return
        self._haptic = haptic
        caps = int(sdl.SDL_HapticQuery(haptic))
        names = (("constant", sdl.SDL_HAPTIC_CONSTANT), ("damper", sdl.SDL_HAPTIC_DAMPER),
                 ("spring", sdl.SDL_HAPTIC_SPRING), ("gain", sdl.SDL_HAPTIC_GAIN),
                 ("autocenter", sdl.SDL_HAPTIC_AUTOCENTER))
        self.features = tuple(n for n, bit in names if caps & bit)
        if "constant" not in self.features:
            self._fail(f"{self.off}'{want.name}' has no constant-force effect "
                       f"(offers: {', '.join(self.features) or 'nothing'})")
            return
        if "gain" in self.features:
            sdl.SDL_HapticSetGain(haptic, 100)  # the device's own scaling off: the preset's gain is ours
        if "autocenter" in self.features:
            sdl.SDL_HapticSetAutocenter(haptic, 0)  # the car, not the wheel's spring, centres it
        self._effect = self._constant(0)
        eid = sdl.SDL_HapticNewEffect(haptic, ctypes.byref(self._effect))
        if eid < 0:
            self._fail(f"{self.off}'{want.name}' refused the constant-force effect ({self._error()})")
            return
        self._eid = eid
        if sdl.SDL_HapticRunEffect(haptic, eid, sdl.SDL_HAPTIC_INFINITY) != 0:
            self._fail(f"{self.off}'{want.name}' would not play the effect ({self._error()})")
            return
        coeff = damper_coefficient(self._damping, self.gain, self.max_torque, self._damper_speed)
        if coeff > 0 and "damper" in self.features:
            damper = self._damper(coeff)
            did = sdl.SDL_HapticNewEffect(haptic, ctypes.byref(damper))
            if did >= 0 and sdl.SDL_HapticRunEffect(haptic, did, sdl.SDL_HAPTIC_INFINITY) == 0:
                self._damper_id, self.damper_coeff = did, coeff
        self.available = True
        damping = (f"damping in the wheel's damper (coefficient {self.damper_coeff})" if self.damper_coeff
                   else "damping in the constant force")
        self.message = (f"force feedback on (SDL): {want.name}, peak {self.max_torque:.1f} N m, gain {self.gain:g}, "
                        f"{damping}; offers {', '.join(self.features)}")

    def _find(self, want: JoystickId) -> int | None:
        """This SDL instance's device index of the wheel: same name and GUID, the same index first."""
        sdl = self._sdl
        named, same = [], []
        for j in range(int(sdl.SDL_NumJoysticks())):
            raw = sdl.SDL_JoystickNameForIndex(j)
            name = raw.decode(errors="replace") if isinstance(raw, bytes) else str(raw or "")
            if name.strip().lower() != want.name.strip().lower():
                continue
            named.append(j)
            buf = ctypes.create_string_buffer(33)
            sdl.SDL_JoystickGetGUIDString(sdl.SDL_JoystickGetDeviceGUID(j), buf, 33)
            if want.guid and buf.value.decode(errors="replace").lower() == want.guid.lower():
                same.append(j)
        pool = same or named  # an older SDL may spell the GUID differently: the name alone then
        if not pool:
            return None
        return want.index if want.index in pool else pool[0]

    def _effect_on_the_axis(self, kind: int, part: str) -> tuple[Any, Any]:
        """An ``SDL_HapticEffect`` of type ``kind`` and its ``part`` (the union's member of that type:
        ``constant``, ``condition``) with what every effect here shares: on the steering axis, infinite
        length, no delay, no trigger button (so no interval); the rest zero (ctypes clears a new struct)."""
        sdl = self._sdl
        eff = sdl.SDL_HapticEffect()
        eff.type = kind
        c = getattr(eff, part)
        c.type = kind
        c.direction.type = sdl.SDL_HAPTIC_STEERING_AXIS
        c.length = sdl.SDL_HAPTIC_INFINITY
        c.delay = c.button = c.interval = 0
        return eff, c

    def _constant(self, level: int) -> Any:
        eff, c = self._effect_on_the_axis(self._sdl.SDL_HAPTIC_CONSTANT, "constant")
        c.level = level
        return eff

    def _damper(self, coeff: int) -> Any:
        eff, c = self._effect_on_the_axis(self._sdl.SDL_HAPTIC_DAMPER, "condition")
        c.right_sat[0] = c.left_sat[0] = SAT_MAX
        c.right_coeff[0] = c.left_coeff[0] = coeff
        return eff

    def _release(self) -> None:
        sdl, haptic, js = self._sdl, self._haptic, self._js
        self._haptic = self._js = None
        for call in ((lambda: sdl.SDL_HapticClose(haptic)) if haptic else None,
                     (lambda: sdl.SDL_JoystickClose(js)) if js else None):
            if call is not None:
                try:
                    call()
                except Exception:  # noqa: BLE001 - already gone
                    pass
        if self._flags:
            flags, self._flags = self._flags, 0
            try:
                sdl.SDL_QuitSubSystem(flags)
            except Exception:  # noqa: BLE001
                pass

    def _send_level(self, level: int) -> str | None:
        eff = self._effect
        eff.constant.level = level
        try:
            ok = self._sdl.SDL_HapticUpdateEffect(self._haptic, self._eid, ctypes.byref(eff)) == 0
        except Exception as e:  # noqa: BLE001
            return str(e)
        return None if ok else self._error()

    def _stop_effects(self) -> None:
        sdl, haptic = self._sdl, self._haptic
        if haptic:
            for eid in (self._eid, self._damper_id):
                if eid >= 0:
                    try:
                        sdl.SDL_HapticStopEffect(haptic, eid)
                        sdl.SDL_HapticDestroyEffect(haptic, eid)
                    except Exception:  # noqa: BLE001 - unplugged meanwhile
                        pass
        self._eid = self._damper_id = -1
