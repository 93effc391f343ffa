"""Steering wheels, pedals and gamepads through pygame (SDL 2), mapped by YAML presets.

The device boundary is opening a joystick (``pygame.joystick.Joystick(i)``): a
``joystick_factory`` replaces it in tests. Everything else is real pygame, run without a
window (``SDL_VIDEODRIVER=dummy``) and with ``SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS=1``
because the browser, not pygame, has the focus. Inputs come from the event queue
(JOYAXISMOTION, JOYBUTTONDOWN/UP, JOYHATMOTION, JOYDEVICEADDED/REMOVED), not from polling
``get_axis``, so hot-plug works and tests can post events.

:class:`WheelInput` owns pygame's event queue: it drains every event in order (pygame's
typed ``get`` returns events grouped by type, which would reorder a plug and its first axis
motion). Nothing else in the app reads pygame events; the mixer needs none.

The mapping (raw axis value -> pedal 0..1 or ISO steering angle) is pure functions of the
preset, :func:`pedal_value` and :func:`steer_angle`; presets are data in
``dil_app/adapters/presets/`` (README there), loaded by :func:`load_preset`.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dil_app.driver.controls import HumanControls
from dil_app.errors import ConfigError, DilError
from dil_app.schema import build, quantity

PRESETS_DIR = Path(__file__).resolve().parent / "presets"
FALLBACK_PRESET = "gamepad"  # for a joystick no preset's ``match`` names
ACTIONS = ("shift_up", "shift_down", "controller_next", "reset", "pause")
_HAT_DIRECTIONS = {"up": (1, 1), "down": (1, -1), "left": (0, -1), "right": (0, 1)}  # (component, sign)
DEFAULT_STEER_MAX = math.radians(100.0)  # [rad] +-100 deg steering-wheel travel, thesis 3.2.1


# ------------------------------------------------------------------ preset schema
@dataclass(frozen=True)
class AxisMap:
    """One analogue control on one device axis (see presets/README.md for the conventions)."""

    axis: int = quantity("-", ge=0, le=255, doc="SDL axis index (a device reports a few dozen at most)")
    raw_min: float = quantity("-", ge=-1.0, le=1.0, default=-1.0, doc="raw value of the released / right end")
    raw_max: float = quantity("-", ge=-1.0, le=1.0, default=1.0, doc="raw value of the pressed / left end")
    invert: bool = False
    dead_zone: float = quantity("-", ge=0.0, lt=0.5, default=0.0)
    gamma: float = quantity("-", gt=0.1, le=5.0, default=1.0)

    def validate(self, file: str, path: str) -> None:
        """Raise ConfigError if the raw range is empty (``raw_min`` >= ``raw_max``)."""
        if not self.raw_min < self.raw_max:
            raise ConfigError(file, f"{path}.raw_max", f"must be > raw_min ({self.raw_min}), got {self.raw_max}")


STEERING_MODES = ("one_to_one", "scaled")


@dataclass(frozen=True)
class SteeringMap(AxisMap):
    """The wheel axis and how its rotation maps onto the car's steering-wheel travel."""

    mode: str = "one_to_one"
    rotation_deg: float = quantity("deg", gt=0.0, le=3600.0, default=900.0, doc="lock-to-lock rotation")

    def validate(self, file: str, path: str) -> None:
        """Raise ConfigError if the raw range is empty or ``mode`` is unknown."""
        super().validate(file, path)
        if self.mode not in STEERING_MODES:
            raise ConfigError(file, f"{path}.mode", f"must be one of {', '.join(STEERING_MODES)}, got {self.mode!r}")


@dataclass(frozen=True)
class ButtonMap:
    """A button (``{button: N}``) or one direction of a hat (``{hat: H, direction: up}``)."""

    button: int | None = quantity("-", ge=0, le=1023, default=None)  # SDL indices: a wheel has ~30 buttons
    hat: int | None = quantity("-", ge=0, le=255, default=None)
    direction: str = ""

    def validate(self, file: str, path: str) -> None:
        """Raise ConfigError unless exactly one of ``button`` and ``hat`` (with a known direction) is set."""
        if (self.button is None) == (self.hat is None):
            raise ConfigError(file, path, "give either button: N or hat: H with direction")
        if self.hat is not None and self.direction not in _HAT_DIRECTIONS:
            raise ConfigError(file, f"{path}.direction",
                              f"must be one of {', '.join(_HAT_DIRECTIONS)}, got {self.direction!r}")


@dataclass(frozen=True)
class Buttons:
    """The button bindings of a preset (None: that action is unbound)."""

    shift_up: ButtonMap | None = None
    shift_down: ButtonMap | None = None
    controller_next: ButtonMap | None = None
    reset: ButtonMap | None = None
    pause: ButtonMap | None = None


@dataclass(frozen=True)
class FfbSpec:
    """Force-feedback settings of a preset: the device's peak torque [N m], the gain from the car's
    steering-wheel torque to the wheel's, the sign, and the firmware damper's scale."""

    # belt/gear wheels 2-3.5 N m (Logitech ~2.2-2.5), direct drives 5-25
    max_torque: float = quantity("N m", gt=0.0, le=50.0, default=2.5, doc="device peak torque")
    # an FSAE car's steering-wheel torque is several times a desk wheel's peak: < 1 so it is not clipped
    gain: float = quantity("-", gt=0.0, le=10.0, default=1.0, doc="wheel torque per car steering-wheel torque")
    invert: bool = False
    # 0 = the steering's damping in the constant force; Logitech firmware dampers ~3-20 rad/s (estimated)
    damper_speed: float = quantity("rad/s", ge=0.0, le=100.0, default=0.0,
                                   doc="wheel speed at which the device's full damper coefficient gives its peak")


@dataclass(frozen=True)
class DevicePreset:
    """A device preset (``presets/*.yaml``): the axis, button and force-feedback bindings of one device."""

    name: str
    steering: SteeringMap
    throttle: AxisMap
    brake: AxisMap
    match: tuple[str, ...] = ()
    clutch: AxisMap | None = None
    buttons: Buttons = dataclasses.field(default_factory=Buttons)
    ffb: FfbSpec = dataclasses.field(default_factory=FfbSpec)
    file: str = dataclasses.field(default="", metadata={"doc": "set by load_preset"})

    def axes(self) -> dict[str, AxisMap]:
        """The analogue bindings by field name (steering, throttle, brake[, clutch])."""
        out: dict[str, AxisMap] = {"steering": self.steering, "throttle": self.throttle, "brake": self.brake}
        if self.clutch is not None:
            out["clutch"] = self.clutch
        return out

    def button_maps(self) -> dict[str, ButtonMap]:
        """Return the bound buttons by action name."""
        return {a: getattr(self.buttons, a) for a in ACTIONS if getattr(self.buttons, a) is not None}


def preset_names() -> list[str]:
    """Return the names of the shipped device presets, sorted."""
    return sorted(p.stem for p in PRESETS_DIR.glob("*.yaml"))


def resolve_preset_path(name: str | Path) -> Path:
    """A preset by file path or by shipped name (``g25``); DilError naming an unknown one."""
    p = Path(name)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.exists():
            raise ConfigError(str(p), None, "device preset file not found")
        return p
    shipped = PRESETS_DIR / f"{name}.yaml"
    if not shipped.exists():
        raise DilError(f"device preset '{name}': unknown; shipped presets: {', '.join(preset_names())} "
                       "(or give a .yaml file, e.g. one written by dil calibrate)")
    return shipped


def load_preset(name: str | Path) -> DevicePreset:
    """Load and validate a device preset (name of a shipped one, or a path)."""
    from dil_app.config.yaml_file import read_yaml

    path = resolve_preset_path(name)
    data = read_yaml(path)
    if isinstance(data, dict) and "file" in data:
        raise ConfigError(str(path), "file", "unknown field")
    preset = build(DevicePreset, data, str(path))
    return dataclasses.replace(preset, file=str(path))


def match_preset(device_name: str) -> DevicePreset | None:
    """The shipped preset whose ``match`` patterns name this device (Logitech first), or None."""
    low = device_name.lower()
    for stem in preset_names():
        preset = load_preset(stem)
        if stem != FALLBACK_PRESET and any(m.lower() in low for m in preset.match):
            return preset
    fallback = load_preset(FALLBACK_PRESET)
    if any(m.lower() in low for m in fallback.match):
        return fallback
    return None


def preset_to_yaml(preset: DevicePreset, header: str = "") -> str:
    """YAML text of a preset, loadable by :func:`load_preset` (what dil calibrate writes)."""
    import yaml

    data = dataclasses.asdict(preset)
    data.pop("file", None)
    data["match"] = list(preset.match)
    if data.get("clutch") is None:
        data.pop("clutch", None)
    data["buttons"] = {k: {kk: vv for kk, vv in v.items() if vv not in (None, "")}
                       for k, v in data["buttons"].items() if v is not None}
    text = yaml.safe_dump(data, sort_keys=False, default_flow_style=None)
    lines = [f"# {ln}" if ln else "#" for ln in header.splitlines()]
    return ("\n".join(lines) + "\n" if lines else "") + text


# ------------------------------------------------------------------ pure mapping
def _unit(m: AxisMap, raw: float) -> float:
    """Raw value -> 0..1 along the binding's range (0 = released / full right), inverted if asked."""
    r = min(max(raw, m.raw_min), m.raw_max)
    u = (r - m.raw_min) / (m.raw_max - m.raw_min)
    return 1.0 - u if m.invert else u


def pedal_value(m: AxisMap, raw: float) -> float:
    """Pedal / trigger position 0..1: range, inversion, dead zone at rest, then the curve."""
    u = _unit(m, raw)
    if u <= m.dead_zone:
        return 0.0
    return ((u - m.dead_zone) / (1.0 - m.dead_zone)) ** m.gamma


def steer_fraction(m: AxisMap, raw: float) -> float:
    """Steering -1 (full right) .. +1 (full left): range, inversion, centred dead zone, curve."""
    s = 2.0 * _unit(m, raw) - 1.0
    a = abs(s)
    if a <= m.dead_zone:
        return 0.0
    return math.copysign(((a - m.dead_zone) / (1.0 - m.dead_zone)) ** m.gamma, s)


def steer_angle(m: SteeringMap, raw: float, steer_max: float) -> float:
    """Car steering-wheel angle [rad], ISO (left +), from the raw wheel axis.

    one_to_one: the wheel's angle, fraction * rotation / 2, is the car's, clipped at the car's
    lock ``steer_max``; scaled: the wheel's full rotation spans the car's +-``steer_max``.
    """
    f = steer_fraction(m, raw)
    if m.mode == "scaled":
        return f * steer_max
    angle = f * math.radians(m.rotation_deg) / 2.0
    return min(max(angle, -steer_max), steer_max)


# ------------------------------------------------------------------ the live controls
# HumanControls, the snapshot a poll gives, is defined by the driver that reads it
# (dil_app.driver.controls, read by dil_app.driver.human); NO_DEVICE is the snapshot without a device.
NO_DEVICE = HumanControls(False, False, 0.0, 0.0, 0.0, 0.0, False, (), "")


def init_pygame() -> Any:
    """Initialise pygame's display (dummy, no window) and joystick subsystems; return pygame."""
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    os.environ["SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS"] = "1"
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    # SDL turns SIGINT and SIGTERM into a quit event by default, which nothing here reads: a
    # `kill` or a supervisor's stop would be swallowed. The application handles its signals.
    os.environ.setdefault("SDL_NO_SIGNAL_HANDLERS", "1")
    import pygame

    if not pygame.display.get_init():
        pygame.display.init()  # the event queue lives in the video subsystem (dummy: no window)
    if not pygame.joystick.get_init():
        pygame.joystick.init()
    return pygame


def _num(js: Any, name: str) -> int | None:
    f = getattr(js, name, None)
    return int(f()) if f is not None else None


def check_fits(preset: DevicePreset, js: Any) -> None:
    """ConfigError naming the preset file, field and device if the preset uses what it lacks."""
    name = js.get_name()
    n_axes = js.get_numaxes()
    for field, m in preset.axes().items():
        if m.axis >= n_axes:
            raise ConfigError(preset.file, f"{field}.axis",
                              f"axis {m.axis} does not exist on '{name}' (it has {n_axes} axes, 0..{n_axes - 1})")
    n_buttons = js.get_numbuttons()
    n_hats = _num(js, "get_numhats")
    for action, b in preset.button_maps().items():
        if b.button is not None and b.button >= n_buttons:
            raise ConfigError(preset.file, f"buttons.{action}.button",
                              f"button {b.button} does not exist on '{name}' (it has {n_buttons} buttons)")
        if b.hat is not None and n_hats is not None and b.hat >= n_hats:
            raise ConfigError(preset.file, f"buttons.{action}.hat",
                              f"hat {b.hat} does not exist on '{name}' (it has {n_hats} hats)")


class WheelInput:
    """The driver's wheel, pedals or gamepad, read from pygame's event queue at each :meth:`poll`."""

    def __init__(self, preset: str | Path | None = None, *, joystick_factory: Callable[[int], Any] | None = None,
                 car: Any = None, steer_max: float | None = None, device: int | None = None,
                 active_s: float = 3.0, poll_period: float = 0.002) -> None:
        """``preset``: name or file (None = pick by the device's name); ``car`` or ``steer_max``
        [rad]: the car's steering-wheel lock (default +-100 deg, thesis 3.2.1); ``device``: use
        only this joystick index; ``active_s`` [s]: how long a touch counts as someone at the
        controls, counted in polls of ``poll_period`` [s] unless :meth:`poll` is given ``t``.
        """
        self._fixed = load_preset(preset) if preset is not None else None  # unknown preset: DilError now
        if steer_max is None and car is not None:
            from dil_app.vehicle import layout as L

            steer_max = float(car.P[L.P_STEER_MAX])
        self.steer_max = float(steer_max) if steer_max is not None else DEFAULT_STEER_MAX
        self._pg = init_pygame()
        self._factory = joystick_factory or self._pg.joystick.Joystick
        self._only = device
        self.active_s = active_s
        self.poll_period = poll_period
        pg = self._pg
        self._handlers: dict[int, Callable[[Any, bool], bool]] = {  # event type -> handler (changed?)
            pg.JOYAXISMOTION: self._on_axis, pg.JOYBUTTONDOWN: self._on_button, pg.JOYHATMOTION: self._on_hat,
            pg.JOYDEVICEADDED: self._on_added, pg.JOYDEVICEREMOVED: self._on_removed,
        }
        self._js: Any = None
        self._index = -1  # the open joystick's device index
        self._preset: DevicePreset | None = None
        self._iid: int | None = None
        self._raw: dict[int, float] = {}
        self._hats: dict[int, tuple[int, int]] = {}
        self._actions: list[str] = []
        self._t = 0.0  # [s] counted (polls x poll_period) or the caller's time
        self._last_touch = -math.inf
        self._ref: tuple[float, ...] = ()
        self.message = ""
        self._device = ""
        self._controls = NO_DEVICE
        # devices present at start: SDL queues JOYDEVICEADDED for each; a preset that does not
        # fit one of them is bad input and raises here (later hot-plugs only set a message)
        self._drain(strict=True)
        if self._js is None and joystick_factory is None:
            for i in range(self._pg.joystick.get_count()):
                if self._open(i, strict=True):
                    break
        self._controls = self._compute()

    # ------------------------------------------------------------ public
    @property
    def connected(self) -> bool:
        """Whether a device is open."""
        return self._js is not None

    @property
    def joystick_id(self) -> Any:
        """The open joystick's name, GUID and device index (a ``haptic_sdl.JoystickId``), or None."""
        js = self._js
        if js is None:
            return None
        from dil_app.adapters.haptic_sdl import JoystickId

        guid = ""
        try:
            guid = str(js.get_guid()) if hasattr(js, "get_guid") else ""
        except Exception:  # noqa: BLE001 - a device that cannot tell: matched by name
            guid = ""
        return JoystickId(str(js.get_name()), guid, self._index)

    @property
    def preset(self) -> DevicePreset | None:
        """The preset of the open device (None without one)."""
        return self._preset

    def poll(self, t: float | None = None) -> HumanControls:
        """Drain the joystick events (non-blocking) and return the mapped controls."""
        self._t = self._t + self.poll_period if t is None else float(t)
        changed = self._drain(strict=False)
        if changed or self._actions or self._controls.active:
            self._controls = self._compute()
        return self._controls

    def close(self) -> None:
        """Release the device; the controls read as no device from then on."""
        self._release()
        self._controls = NO_DEVICE

    # ------------------------------------------------------------ events
    def _drain(self, strict: bool) -> bool:
        changed = False
        handlers = self._handlers
        for ev in self._pg.event.get():  # in the order they happened (see the module docstring)
            h = handlers.get(ev.type)
            if h is not None:
                changed |= h(ev, strict)
        return changed

    def _on_axis(self, ev: Any, strict: bool) -> bool:
        if ev.instance_id != self._iid:
            return False  # another device, or an event of an unplugged one
        self._raw[ev.axis] = float(ev.value)
        return True

    def _on_button(self, ev: Any, strict: bool) -> bool:
        if ev.instance_id != self._iid:
            return False
        self._button(ev.button)
        return True

    def _on_hat(self, ev: Any, strict: bool) -> bool:
        if ev.instance_id != self._iid:
            return False
        self._hat(ev.hat, tuple(ev.value))
        return True

    def _on_added(self, ev: Any, strict: bool) -> bool:
        if self._js is not None:
            return False  # one device at a time: the first that fits
        self._open(ev.device_index, strict)
        return True  # connected, or a message why not

    def _on_removed(self, ev: Any, strict: bool) -> bool:
        if ev.instance_id != self._iid:
            return False
        self._release()
        self.message = f"{self._device or 'device'} unplugged"
        return True

    def _button(self, button: int) -> None:
        self._last_touch = self._t
        for action, b in self._preset.button_maps().items():
            if b.button == button:
                self._actions.append(action)

    def _hat(self, hat: int, value: tuple[int, int]) -> None:
        before = self._hats.get(hat, (0, 0))
        self._hats[hat] = value
        if value != (0, 0):
            self._last_touch = self._t
        for action, b in self._preset.button_maps().items():
            if b.hat == hat:
                comp, sign = _HAT_DIRECTIONS[b.direction]
                if value[comp] == sign and before[comp] != sign:  # edge: the direction became pressed
                    self._actions.append(action)

    def _open(self, index: int, strict: bool) -> bool:
        if self._only is not None and index != self._only:
            return False
        try:
            js = self._factory(index)
            if hasattr(js, "init"):
                js.init()
            name = str(js.get_name())
        except Exception as e:  # the device vanished between the event and the open
            self.message = f"joystick {index}: cannot open ({e})"
            return False
        preset = self._fixed or match_preset(name)
        note = ""
        if preset is None:  # an unknown joystick: try the generic gamepad layout
            preset = load_preset(FALLBACK_PRESET)
            note = f"no device preset matches '{name}': using {FALLBACK_PRESET}; dil calibrate writes one"
        try:
            check_fits(preset, js)
        except ConfigError as e:
            if note:  # an unknown device the generic layout does not fit either: not fatal
                self.message = (f"no device preset matches '{name}' and the {FALLBACK_PRESET} layout does not "
                                f"fit it ({e.message}): run dil calibrate and pass the file")
                return False
            if strict:
                raise
            self.message = str(e)
            return False
        self._js = js
        self._index = index
        self._preset = preset
        self._iid = int(js.get_instance_id())
        # before the first motion event each control is at rest: pedals released, wheel centred
        self._raw = {}
        for field, m in preset.axes().items():
            rest = 0.5 * (m.raw_min + m.raw_max) if field == "steering" else (m.raw_max if m.invert else m.raw_min)
            self._raw.setdefault(m.axis, rest)
        self._hats = {}
        self._ref = ()
        self._device = f"{name} (preset {Path(preset.file).stem})"
        self.message = note
        return True

    def _release(self) -> None:
        js = self._js
        self._js = None
        self._iid = None
        self._actions.clear()
        if js is not None and hasattr(js, "quit"):
            try:
                js.quit()
            except Exception:  # noqa: BLE001 - already gone
                pass

    # ------------------------------------------------------------ mapping
    def _compute(self) -> HumanControls:
        actions = tuple(self._actions)
        self._actions.clear()
        p = self._preset
        if self._js is None or p is None:
            return dataclasses.replace(NO_DEVICE, message=self.message)
        raw = self._raw
        steer = steer_angle(p.steering, raw.get(p.steering.axis, 0.0), self.steer_max)
        thr = pedal_value(p.throttle, raw.get(p.throttle.axis, 0.0))
        brk = pedal_value(p.brake, raw.get(p.brake.axis, 0.0))
        clu = pedal_value(p.clutch, raw.get(p.clutch.axis, 0.0)) if p.clutch is not None else 0.0
        # someone is at the controls: something moved by more than sensor jitter since the last
        # touch (2 % of a pedal's travel, 2 % of the car's steering travel), or a pedal is held
        now = (steer / self.steer_max, thr, brk, clu)
        if not self._ref or max(abs(a - b) for a, b in zip(now, self._ref)) > 0.02:
            if self._ref:
                self._last_touch = self._t
            self._ref = now
        held = thr > 0.05 or brk > 0.05 or clu > 0.05
        active = held or (self._t - self._last_touch) < self.active_s
        return HumanControls(True, active, steer, thr, brk, clu, p.clutch is not None, actions, self._device,
                             self.message)


def _bench() -> None:  # pragma: no cover - python -m dil_app.adapters.wheel
    """Cost of :meth:`WheelInput.poll`: idle, someone at the controls, and with events queued."""
    import time

    class _Bench:  # a G25-shaped device; the rest is real pygame
        def get_name(self):
            return "Logitech G25 Racing Wheel"

        def get_numaxes(self):
            return 4

        def get_numbuttons(self):
            return 20

        def get_instance_id(self):
            return 1

        def get_guid(self):
            return ""

    pg = init_pygame()
    print(f"pygame {pg.version.ver}, SDL {'.'.join(map(str, pg.get_sdl_version()))}, "
          f"video driver {os.environ.get('SDL_VIDEODRIVER')}")
    wi = WheelInput(joystick_factory=lambda i: _Bench())
    n = 20000

    def per_call(prepare=None, k=n):
        best = math.inf
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(k):
                if prepare:
                    prepare()
                wi.poll()
            best = min(best, (time.perf_counter() - t0) / k)
        return best * 1e6

    print(f"no device, no events:           {per_call():6.2f} us per poll")
    pg.event.post(pg.event.Event(pg.JOYDEVICEADDED, device_index=0))
    wi.poll()
    wi.poll(t=1e9)  # long after any touch: idle
    wi._t = 1e9
    print(f"device idle, no events:         {per_call():6.2f} us per poll")
    pg.event.post(pg.event.Event(pg.JOYAXISMOTION, instance_id=1, axis=1, value=0.0))  # throttle held
    wi.poll()
    print(f"pedal held (active), no events: {per_call():6.2f} us per poll")

    def four_events():
        for a in range(4):
            pg.event.post(pg.event.Event(pg.JOYAXISMOTION, instance_id=1, axis=a, value=0.01 * a))

    print(f"4 axis events pending:          {per_call(four_events, 5000):6.2f} us per poll (incl. posting them)")
    wi.close()


if __name__ == "__main__":  # pragma: no cover
    _bench()
