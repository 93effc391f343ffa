"""``dil calibrate``: walk the user through the wheel's axes and buttons and write a device preset.

The walk-through (:func:`run_calibration`) reads live pygame joystick events from a
:class:`JoystickEvents` source and talks through two injected functions, ``say(text)`` and
``ask(text) -> answer`` (Enter ends a step), so a test can play the user: post the events
the user's hands would make, then answer. Axes are found by what moved most between two
held positions, buttons by the first press after the prompt; the ranges, inversions and
indices recorded become a :class:`~dil_app.adapters.wheel.DevicePreset`, written as YAML and
loaded back before the command reports success.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from dil_app.adapters import wheel as W
from dil_app.commands.outputs import add_force_option, check_output
from dil_app.commands.stopping import SignalInterrupt, signal_name
from dil_app.errors import DilError, Interrupted

MOVED = 0.3  # [-] raw change that counts as "this is the axis you moved" (of the -1..1 range)
BUTTON_STEPS = (
    ("shift_up", "press the SHIFT-UP button (right paddle)"),
    ("shift_down", "press the SHIFT-DOWN button (left paddle)"),
    ("controller_next", "press the button that switches to the NEXT CONTROLLER"),
    ("reset", "press the button that RESETS the car to the track"),
    ("pause", "press the PAUSE button"),
)


class JoystickEvents:
    """One opened joystick and the latest value of each of its axes, fed by pygame's events."""

    def __init__(self, device: int = 0, *, joystick_factory: Callable[[int], Any] | None = None,
                 sleep: Callable[[float], None] = time.sleep, clock: Callable[[], float] = time.monotonic) -> None:
        self.pg = W.init_pygame()
        if joystick_factory is None:
            n = self.pg.joystick.get_count()
            if n == 0:
                raise DilError("calibrate: no joystick or wheel connected (SDL sees none; plug it in and check "
                               "read permission on /dev/input/event*)")
            if device >= n:
                names = ", ".join(f"{i}: {self.pg.joystick.Joystick(i).get_name()}" for i in range(n))
                raise DilError(f"calibrate: --device {device}: only {n} connected ({names})")
            joystick_factory = self.pg.joystick.Joystick
        self.js = joystick_factory(device)
        if hasattr(self.js, "init"):
            self.js.init()
        self.name = str(self.js.get_name())
        self.iid = int(self.js.get_instance_id())
        self.n_axes = int(self.js.get_numaxes())
        self.n_buttons = int(self.js.get_numbuttons())
        self.n_hats = int(self.js.get_numhats()) if hasattr(self.js, "get_numhats") else 0
        get_axis = getattr(self.js, "get_axis", None)
        self.axes = {i: float(get_axis(i)) if get_axis else 0.0 for i in range(self.n_axes)}
        self.sleep = sleep
        self.clock = clock
        self.seen: dict[int, tuple[float, float]] = {}  # axis -> (min, max) since the last mark

    def drain(self) -> list[tuple[str, int, Any]]:
        """Update the axes from the queued events; return the presses: ("button", i, None) / ("hat", h, (x, y))."""
        pg = self.pg
        presses = []
        for ev in pg.event.get():
            if getattr(ev, "instance_id", None) != self.iid:
                continue
            if ev.type == pg.JOYAXISMOTION:
                v = float(ev.value)
                self.axes[ev.axis] = v
                lo, hi = self.seen.get(ev.axis, (v, v))
                self.seen[ev.axis] = (min(lo, v), max(hi, v))
            elif ev.type == pg.JOYBUTTONDOWN:
                presses.append(("button", int(ev.button), None))
            elif ev.type == pg.JOYHATMOTION and tuple(ev.value) != (0, 0):
                presses.append(("hat", int(ev.hat), tuple(ev.value)))
        return presses

    def snapshot(self) -> dict[int, float]:
        """Return the axes' current values after draining the events."""
        self.drain()
        return dict(self.axes)

    def wait_press(self, timeout: float) -> tuple[str, int, Any] | None:
        """The first button or hat press within ``timeout`` [s], or None."""
        end = self.clock() + timeout
        while True:
            presses = self.drain()
            if presses:
                return presses[0]
            if self.clock() >= end:
                return None
            self.sleep(0.01)

    def close(self) -> None:
        """Close the joystick."""
        if hasattr(self.js, "quit"):
            self.js.quit()


def _moved_axis(before: dict[int, float], after: dict[int, float], exclude: set[int]) -> int | None:
    best, span = None, MOVED
    for i, v in after.items():
        if i in exclude:
            continue
        d = abs(v - before.get(i, v))
        if d > span:
            best, span = i, d
    return best


def _pedal_map(axis: int, rest: float, full: float, dead_zone: float) -> W.AxisMap:
    """Released at ``rest``, floored at ``full``: range between them, inverted if full < rest."""
    lo, hi = sorted((round(rest, 3), round(full, 3)))
    return W.AxisMap(axis=axis, raw_min=lo, raw_max=hi, invert=full < rest, dead_zone=dead_zone, gamma=1.0)


def _button_map(press: tuple[str, int, Any]) -> W.ButtonMap:
    kind, index, value = press
    if kind == "button":
        return W.ButtonMap(button=index)
    x, y = value
    direction = "up" if y > 0 else "down" if y < 0 else "right" if x > 0 else "left"
    return W.ButtonMap(hat=index, direction=direction)


def run_calibration(src: JoystickEvents, say: Callable[[str], None], ask: Callable[[str], str],
                    button_timeout: float = 10.0) -> W.DevicePreset:
    """The walk-through; returns the preset (not yet written)."""
    say(f"calibrating '{src.name}': {src.n_axes} axes, {src.n_buttons} buttons, {src.n_hats} hats")
    ask("centre the wheel and release every pedal, then press Enter")
    rest = src.snapshot()
    ask("turn the wheel fully LEFT and hold it there, then press Enter")
    left = src.snapshot()
    ask("turn the wheel fully RIGHT and hold it there, then press Enter")
    right = src.snapshot()
    steer_axis = _moved_axis(left, right, set())
    if steer_axis is None:
        raise DilError(f"calibrate: no axis of '{src.name}' moved by more than {MOVED} between full left "
                       "and full right")
    lo, hi = sorted((round(left[steer_axis], 3), round(right[steer_axis], 3)))
    ask("centre the wheel again, then press Enter")
    rest = src.snapshot()
    used = {steer_axis}
    pedals: dict[str, W.AxisMap | None] = {}
    for pedal, optional in (("throttle", False), ("brake", False), ("clutch", True)):
        extra = " (or just press Enter if there is none)" if optional else ""
        ask(f"press the {pedal.upper()} pedal (or trigger) fully and hold it, then press Enter{extra}")
        held = src.snapshot()
        axis = _moved_axis(rest, held, used)
        if axis is None:
            if not optional:
                raise DilError(f"calibrate: no axis of '{src.name}' moved when the {pedal} was pressed")
            pedals[pedal] = None
            say(f"{pedal}: none")
        else:
            # a pedal shares an axis only with one on the other side of its rest (combined pedals)
            pedals[pedal] = _pedal_map(axis, rest[axis], held[axis], 0.03 if pedal != "clutch" else 0.05)
            used.add(axis)
            say(f"{pedal}: axis {axis}, {rest[axis]:+.2f} released, {held[axis]:+.2f} floored")
        ask(f"release the {pedal}, then press Enter")
        rest = src.snapshot()
    buttons: dict[str, W.ButtonMap | None] = {}
    for action, text in BUTTON_STEPS:
        src.drain()  # forget presses made before the prompt
        say(f"{text} (or wait {button_timeout:g} s to skip)")
        press = src.wait_press(button_timeout)
        buttons[action] = _button_map(press) if press else None
        say(f"{action}: {'skipped' if press is None else f'{press[0]} {press[1]}'}")
    answer = ask("the wheel's rotation lock to lock in degrees (900 on a G25/G27/G29; Enter for a gamepad)").strip()
    if answer:
        try:
            rotation = float(answer)
        except ValueError:
            raise DilError(f"calibrate: rotation '{answer}' is not a number of degrees") from None
        if not 0.0 < rotation <= 3600.0 or not math.isfinite(rotation):
            raise DilError(f"calibrate: rotation {rotation:g} deg is out of range (0, 3600]")
        mode_answer = ask("map it one to one onto the car's +-100 deg (1, default) or scale the whole rotation "
                          "onto it (2)?").strip()
        mode = "scaled" if mode_answer == "2" else "one_to_one"
    else:
        rotation, mode = 200.0, "scaled"
    name = ask(f"a name for this preset [{src.name}]").strip() or src.name
    steering = W.SteeringMap(axis=steer_axis, raw_min=lo, raw_max=hi, invert=left[steer_axis] < right[steer_axis],
                             dead_zone=0.0 if answer else 0.05, gamma=1.0, mode=mode, rotation_deg=rotation)
    return W.DevicePreset(name=name, steering=steering, throttle=pedals["throttle"], brake=pedals["brake"],
                          clutch=pedals["clutch"], match=(src.name,), buttons=W.Buttons(**buttons))


def write_preset(preset: W.DevicePreset, out: Path, device_name: str) -> W.DevicePreset:
    """Write the preset YAML and load it back (what dil drive will read)."""
    header = (f"Device preset for '{device_name}', written by dil calibrate: the raw ranges, indices and "
              "inversions\nrecorded from the device itself. Conventions: dil_app/adapters/presets/README.md.")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(W.preset_to_yaml(preset, header), encoding="utf-8")
    return W.load_preset(out)


def run(args: argparse.Namespace) -> int:
    """Walk the user through the device's axes and buttons and write the preset ``--out``."""
    check_output(args.out, force=args.force)  # before the walk-through, not after it
    src = JoystickEvents(args.device)
    try:
        preset = run_calibration(src, print, input, button_timeout=args.button_timeout)
    except SignalInterrupt as e:  # SIGINT, SIGTERM, SIGHUP (commands/stopping.py): 128 + signum
        raise Interrupted(e.signum, f"interrupted by {signal_name(e.signum)}: calibrate stopped before "
                                    "the end; nothing written") from None
    except (EOFError, KeyboardInterrupt):
        raise DilError("calibrate: stopped before the end; nothing written") from None
    finally:
        src.close()
    loaded = write_preset(preset, Path(args.out), src.name)
    print(f"wrote {args.out}: {loaded.name}; drive with it: dil drive --wheel {args.out}")
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dil calibrate``."""
    parser.description = ("Reads live joystick events (pygame, no window) while you turn the wheel, "
                          "press each pedal and button; writes a device preset YAML.")
    parser.add_argument("--out", default="my_wheel.yaml",
                        help="preset file to write (default my_wheel.yaml; an existing one needs --force)")
    add_force_option(parser)
    parser.add_argument("--device", type=int, default=0, help="joystick index (default 0)")
    parser.add_argument("--button-timeout", type=float, default=10.0,
                        help="[s] wait for each button before skipping")
