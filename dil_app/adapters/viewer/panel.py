"""The browser's controls -> :mod:`dil_app.runtime.live` UiCommands, queued thread-safely.

viser runs GUI callbacks on its own threads; they only ever append to a :class:`CommandQueue`
(or press/release a :class:`HeldControls`), and the loop drains the queue between two physics
blocks through ``Viewer.commands()``.

Keyboard and mouse driving. viser 1.1 gives two ways in:

- hold buttons (``GuiButtonHandle.on_hold``): the browser repeats a hold message at a fixed
  rate while the pointer is down and sends a click on release, so a press and its release are
  both seen;
- hotkeys (``gui.add_command(hotkey=...)``): the command palette's key bindings fire on key-down
  and on the operating system's auto-repeat, but there is no key-up event. A key counts as
  held for :attr:`HeldControls.key_first_hold` after the first press (longer than the usual
  auto-repeat delay, 0.5-0.66 s), then for :attr:`HeldControls.key_repeat_hold` after each
  repeat; a tap therefore lasts ``key_first_hold``. Auto-repeat only repeats the last key
  pressed, so with two keys held the first one lapses: use the buttons (or a wheel) to hold
  throttle and steer at once.

After everything is let go the controls stay active (car coasting, wheel centred) for
:attr:`HeldControls.idle_release`, then one ``KeyDrive(active=False)`` hands the car back.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

from dil_app.errors import DilError
from dil_app.runtime.live import KeyDrive, UiCommand

CONTROLS = ("left", "right", "throttle", "brake")


class CommandQueue:
    """UiCommands from any thread, drained by one consumer."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._items: list[UiCommand] = []

    def put(self, cmd: UiCommand) -> None:
        """Queue ``cmd``."""
        with self._lock:
            self._items.append(cmd)

    def drain(self) -> list[UiCommand]:
        """Return the queued commands in order and empty the queue."""
        with self._lock:
            items, self._items = self._items, []
        return items

    def __len__(self) -> int:
        with self._lock:
            return len(self._items)


@dataclass
class _Hold:
    until: float = -math.inf  # held until this time [s] (wall clock of the viewer)
    repeating: bool = False  # a key seen auto-repeating


class HeldControls:
    """Held state of the four browser driving controls, turned into KeyDrive commands.

    ``press``/``release`` are called from viser's threads, ``update`` from the loop's; all take
    the time ``now`` [s] from the caller (the viewer's clock), so this class reads no clock.
    """

    button_hold = 0.25  # [s] a hold button repeats at 20 Hz: 5 missed repeats = released
    key_first_hold = 0.70  # [s] > the usual 0.5-0.66 s auto-repeat delay
    key_repeat_hold = 0.15  # [s] auto-repeat runs at 25-33 Hz
    idle_release = 1.5  # [s] all let go for this long -> KeyDrive(active=False)
    steer_rate = 4.0  # [1/s] the key steering ramps to full lock in 0.25 s (feel; estimated)
    emit_interval = 0.02  # [s] at most 50 KeyDrive commands per second while steering ramps

    def __init__(self, steer_amount: float = 0.6) -> None:
        self._lock = threading.Lock()
        self._holds = {c: _Hold() for c in CONTROLS}
        self.steer_amount = float(steer_amount)  # fraction of full lock a steering key gives
        self._steer = 0.0
        self._t = None  # time of the last update
        self._last_emit = -math.inf
        self._last_sent: KeyDrive | None = None
        self._last_active_t = -math.inf
        self._active = False

    def press(self, control: str, now: float, source: str = "button") -> None:
        """Hold ``control`` from time ``now`` [s]: a button press, or a key press (``source="key"``)."""
        if control not in self._holds:
            raise DilError(f"viewer: unknown driving control '{control}' (one of {', '.join(CONTROLS)})")
        with self._lock:
            h = self._holds[control]
            if source == "key":
                if h.until >= now:  # still held: an auto-repeat
                    h.repeating = True
                    h.until = max(h.until, now + self.key_repeat_hold)
                else:
                    h.repeating = False
                    h.until = now + self.key_first_hold
            else:
                h.until = now + self.button_hold
                h.repeating = False
            if control == "left":
                self._holds["right"].until = -math.inf
            elif control == "right":
                self._holds["left"].until = -math.inf

    def release(self, control: str) -> None:
        """Let go of ``control``."""
        with self._lock:
            self._holds[control].until = -math.inf
            self._holds[control].repeating = False

    def held(self, control: str, now: float) -> bool:
        """Return whether ``control`` is held at time ``now`` [s]."""
        with self._lock:
            return self._holds[control].until >= now

    def update(self, now: float) -> KeyDrive | None:
        """The KeyDrive to send now, or None if nothing changed (cheap; called every block)."""
        with self._lock:
            held = {c: h.until >= now for c, h in self._holds.items()}
        dt = 0.0 if self._t is None else max(0.0, now - self._t)
        self._t = now
        target = self.steer_amount * (float(held["left"]) - float(held["right"]))
        step = self.steer_rate * dt
        self._steer = min(self._steer + step, target) if self._steer < target else max(self._steer - step, target)
        throttle = 1.0 if held["throttle"] else 0.0
        brake = 1.0 if held["brake"] else 0.0
        anything = any(held.values()) or abs(self._steer) > 1e-9
        if anything:
            self._last_active_t = now
            self._active = True
        elif self._active and now - self._last_active_t >= self.idle_release:
            self._active = False
            self._last_sent = KeyDrive(0.0, 0.0, 0.0, active=False)
            self._last_emit = now
            return self._last_sent
        if not self._active:
            return None
        cmd = KeyDrive(steer=round(self._steer, 4), throttle=throttle, brake=brake, active=True)
        last = self._last_sent
        if last is not None and cmd == last:
            return None
        ramping = last is not None and (last.throttle, last.brake, last.active) == (throttle, brake, True)
        if ramping and now - self._last_emit < self.emit_interval and cmd.steer != round(target, 4):
            return None  # steering still ramping: rate-limit the commands
        self._last_sent = cmd
        self._last_emit = now
        return cmd


# --------------------------------------------------------------------------- gains


@dataclass(frozen=True)
class GainSpec:
    """One live-tunable gain: its calibration value and the slider range."""

    name: str
    value: float
    lo: float
    hi: float

    @property
    def step(self) -> float:
        """The slider step: a power of ten of about 1/200 of the range."""
        span = self.hi - self.lo
        return float(10.0 ** math.floor(math.log10(span / 200.0))) if span > 0 else 0.01


def gain_spec(name: str, value) -> GainSpec:
    """A gain from the ``gains`` dict of the Viewer.

    A plain number ``v`` gets the range 0 .. 3 v (-3 v .. 0 for a negative one; -1 .. 1 for 0):
    from switched off to three times the calibration. A range is given as ``(value, min, max)``
    or ``{"value": v, "min": lo, "max": hi}``.
    """
    if isinstance(value, dict):
        try:
            v, lo, hi = float(value["value"]), float(value["min"]), float(value["max"])
        except (KeyError, TypeError, ValueError):
            raise DilError(f"viewer: gain '{name}' must be a number, (value, min, max) or "
                           f"{{value, min, max}}; got {value!r}") from None
    elif isinstance(value, (tuple, list)):
        if len(value) != 3:
            raise DilError(f"viewer: gain '{name}' must be (value, min, max); got {value!r}")
        v, lo, hi = (float(x) for x in value)
    else:
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise DilError(f"viewer: gain '{name}' must be a number; got {value!r}") from None
        lo, hi = (0.0, 3.0 * v) if v > 0 else (3.0 * v, 0.0) if v < 0 else (-1.0, 1.0)
    if not (math.isfinite(v) and math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
        raise DilError(f"viewer: gain '{name}': range {lo}..{hi} is empty or not finite")
    return GainSpec(name, min(max(v, lo), hi), lo, hi)


def blind_names(n: int) -> list[str]:
    """Neutral stint names for a blind comparison: A, B, C, ..."""
    return [chr(ord("A") + i) if i < 26 else f"#{i + 1}" for i in range(n)]


__all__ = ["CommandQueue", "HeldControls", "GainSpec", "gain_spec", "blind_names", "CONTROLS"]
