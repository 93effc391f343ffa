"""Scripted open-loop maneuvers (thesis 4.3, tables 4.6-4.8) as data: file format and loader.

A maneuver file is a start condition, the road, a test area and a list of timed
events. Events fire in order: an event is armed once the one before it has
fired, and fires on its trigger. Each event sets one or more actions, which then
hold until a later event changes them::

    name: corner_exit_left
    description: thesis table 4.6
    direction: left              # left | right: right mirrors every steering angle
    base: other.yaml             # optional: inherit everything else from another maneuver file
    start: {speed: 40.0, gear: 0}   # [km/h], gear (0 = the driver's best gear for that speed)
    road_mu: 0.8                 # [-] road friction under all four tires (thesis 4.3.0.5)
    area_half_size: 600.0        # [m] the test area is a square of this half-size around
                                 #     the start; leaving it = lost control, the run stops
    max_time: 60.0               # [s] the run stops here if no `end` event fired (default 120)
    events:
      - at: 0.0                  # trigger: `at: t` [s] absolute, `after: dt` [s] after the
                                 # previous event fired, or `when: {speed_above: km/h}`
                                 # (or `speed_below`)
        label: turn_in           # optional name, referred to by `analysis`
        steer: {to: 60.0, over: 0.2}    # [deg steering wheel, + left] ramp to an angle over [s]
        speed: {hold: 40.0}      # [km/h] the driver holds this speed (throttle, brake, gears)
      - after: 4.0
        speed: accelerate        # the driver accelerates at its cap (thesis "accelerate using IPG driver")
        steer: {to: 0.0, over: 3.0}
      - after: 0.5
        steer: {sine: 45.0, period: 2.0, cycles: 1}   # [deg] amplitude, [s]: a sine about the
                                                      # current angle, which it then holds
        throttle: 0.5            # [0..1] direct pedal instead of the speed controller
        gear: 2                  # hold this gear (0 = the driver's choice again)
      - at: 18.0
        end: true                # end of the run
    analysis:                    # which windows the figures are taken over (event labels)
      response: {start: turn_in, end: exit}    # yaw-rate rise time / overshoot, settled ay
      deviation: {start: sine, end: end}       # lateral deviation from the heading at start

``speed`` also takes ``coast`` (no pedals; the default until a speed or throttle
action). Every number is range-checked; an unknown key, event or action is
refused with one :class:`~dil_app.errors.ConfigError` naming the file and field
(``events[2].steer.over``).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dil_app.config.schema import build, deep_merge, quantity
from dil_app.config.vehicle_file import read_yaml
from dil_app.errors import ConfigError

MANEUVERS_DIR = Path(__file__).resolve().parents[2] / "tracks" / "maneuvers"

KMH = 1.0 / 3.6  # [m/s per km/h]


# --- actions -----------------------------------------------------------------------------------

@dataclass(frozen=True)
class SteerRamp:
    """Ramp the steering wheel linearly from its current angle to ``to`` over ``over``."""

    to: float = quantity("deg", ge=-360.0, le=360.0, doc="steering-wheel angle, + left")
    over: float = quantity("s", ge=0.0, le=60.0, default=0.0, doc="0 = a step")


@dataclass(frozen=True)
class SteerSine:
    """A sine of amplitude ``sine`` about the current angle, ``cycles`` periods long."""

    sine: float = quantity("deg", ge=-360.0, le=360.0, doc="amplitude, + = left first")
    period: float = quantity("s", gt=0.0, le=60.0)
    cycles: float = quantity("-", gt=0.0, le=100.0, default=1.0)


@dataclass(frozen=True)
class SpeedHold:
    hold: float = quantity("km/h", ge=0.0, le=200.0)


@dataclass(frozen=True)
class Accelerate:
    """The driver accelerating at its cap, the maneuver driver's ``accel_max`` (best gear, or the fixed one)."""


@dataclass(frozen=True)
class Coast:
    """No pedals."""


@dataclass(frozen=True)
class Throttle:
    value: float = quantity("-", ge=0.0, le=1.0)


Steer = SteerRamp | SteerSine
Longitudinal = SpeedHold | Accelerate | Coast | Throttle


# --- triggers ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class At:
    t: float = quantity("s", ge=0.0, le=3600.0)


@dataclass(frozen=True)
class After:
    dt: float = quantity("s", ge=0.0, le=3600.0)


@dataclass(frozen=True)
class When:
    speed_above: float | None = quantity("km/h", ge=0.0, le=300.0, default=None)
    speed_below: float | None = quantity("km/h", ge=0.0, le=300.0, default=None)

    def validate(self, file: str, path: str) -> None:
        if (self.speed_above is None) == (self.speed_below is None):
            raise ConfigError(file, path, "needs exactly one of speed_above, speed_below")


Trigger = At | After | When


@dataclass(frozen=True)
class Event:
    trigger: Trigger
    label: str = ""
    steer: Steer | None = None
    longitudinal: Longitudinal | None = None
    gear: int | None = None  # fixed gear; 0 = the driver chooses again
    end: bool = False


# --- the file ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Start:
    speed: float = quantity("km/h", ge=0.0, le=200.0, default=0.0)
    gear: int = quantity("-", ge=0, le=8, default=0, doc="0 = the driver's best gear")


@dataclass(frozen=True)
class Window:
    start: str
    end: str


@dataclass(frozen=True)
class Analysis:
    response: Window | None = None
    deviation: Window | None = None


@dataclass(frozen=True)
class Header:
    """The scalar part of a maneuver file (events are parsed separately)."""

    name: str = ""
    description: str = ""
    direction: str = "left"
    start: Start = field(default_factory=Start)
    road_mu: float = quantity("-", gt=0.0, le=2.0, default=0.8)
    area_half_size: float = quantity("m", gt=0.0, le=1e5, default=200.0)
    max_time: float = quantity("s", gt=0.0, le=3600.0, default=120.0)
    analysis: Analysis = field(default_factory=Analysis)

    def validate(self, file: str, path: str) -> None:
        if self.direction not in ("left", "right"):
            raise ConfigError(file, "direction", f"must be left or right, got {self.direction!r}")


@dataclass(frozen=True)
class Maneuver:
    name: str
    description: str
    direction: str  # "left" | "right"
    start: Start
    road_mu: float
    area_half_size: float  # [m]
    max_time: float  # [s]
    events: tuple[Event, ...]
    analysis: Analysis
    path: str = ""

    @property
    def steer_sign(self) -> float:
        """+1 for left, -1 for right: every steering angle of the file is multiplied by it."""
        return 1.0 if self.direction == "left" else -1.0

    def label_index(self, label: str) -> int:
        for i, e in enumerate(self.events):
            if e.label == label:
                return i
        raise KeyError(label)


EVENT_KEYS = ("at", "after", "when", "label", "steer", "speed", "throttle", "gear", "end")
TOP_KEYS = ("name", "description", "direction", "base", "start", "road_mu", "area_half_size",
            "max_time", "events", "analysis")


def _unknown(key: Any, known: tuple[str, ...], file: str, path: str, what: str) -> ConfigError:
    close = difflib.get_close_matches(str(key), list(known), n=1)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    return ConfigError(file, path, f"unknown {what}{hint}; known: {', '.join(known)}")


def _parse_event(data: Any, file: str, path: str) -> Event:
    if not isinstance(data, Mapping):
        raise ConfigError(file, path, f"must be a mapping of a trigger and actions, got {data!r}")
    for key in data:
        if key not in EVENT_KEYS:
            raise _unknown(key, EVENT_KEYS, file, f"{path}.{key}", "event key")
    triggers = [k for k in ("at", "after", "when") if k in data]
    if len(triggers) != 1:
        raise ConfigError(file, path, "needs exactly one trigger: at, after or when"
                          + (f" (has {', '.join(triggers)})" if triggers else ""))
    tk = triggers[0]
    if tk == "at":
        trigger: Trigger = _scalar(At, "t", data["at"], file, f"{path}.at")
    elif tk == "after":
        trigger = _scalar(After, "dt", data["after"], file, f"{path}.after")
    else:
        trigger = build(When, data["when"], file, f"{path}.when")

    steer = None
    if "steer" in data:
        s = data["steer"]
        p = f"{path}.steer"
        if isinstance(s, Mapping) and "sine" in s:
            steer = build(SteerSine, s, file, p)
        elif isinstance(s, Mapping):
            steer = build(SteerRamp, s, file, p)
        else:
            raise ConfigError(file, p, f"must be {{to: deg, over: s}} or {{sine: deg, period: s}}, got {s!r}")

    lon = None
    if "speed" in data and "throttle" in data:
        raise ConfigError(file, path, "speed and throttle both set the pedals: use one")
    if "speed" in data:
        s = data["speed"]
        p = f"{path}.speed"
        if s == "accelerate":
            lon = Accelerate()
        elif s == "coast":
            lon = Coast()
        elif isinstance(s, Mapping):
            lon = build(SpeedHold, s, file, p)
        else:
            raise ConfigError(file, p, f"must be accelerate, coast or {{hold: km/h}}, got {s!r}")
    if "throttle" in data:
        lon = _scalar(Throttle, "value", data["throttle"], file, f"{path}.throttle")

    gear = None
    if "gear" in data:
        g = data["gear"]
        if isinstance(g, bool) or not isinstance(g, int) or not 0 <= g <= 8:
            raise ConfigError(file, f"{path}.gear", f"must be a gear 0..8 (0 = the driver's choice), got {g!r}")
        gear = g
    end = data.get("end", False)
    if end is not True and end is not False:
        raise ConfigError(file, f"{path}.end", f"must be true or false, got {end!r}")
    label = data.get("label", "")
    if not isinstance(label, str):
        raise ConfigError(file, f"{path}.label", f"must be text, got {label!r}")
    return Event(trigger=trigger, label=label, steer=steer, longitudinal=lon, gear=gear, end=end)


def _scalar(cls: type, name: str, value: Any, file: str, path: str) -> Any:
    """Build a one-field dataclass from a bare value, naming ``path`` (not ``path.name``) on error."""
    try:
        return build(cls, {name: value}, file, "")
    except ConfigError as e:
        raise ConfigError(file, path, e.message) from None


def _load_chain(path: Path, seen: tuple[Path, ...]) -> dict[str, Any]:
    path = path.resolve()
    if path in seen:
        raise ConfigError(str(path), "base", "inheritance loop: " + " -> ".join(p.name for p in (*seen, path)))
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(str(path), None, "must be a mapping (start, events, ...)")
    base = data.pop("base", None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise ConfigError(str(path), "base", "must be the path of another maneuver file")
    return deep_merge(_load_chain(path.parent / base, (*seen, path)), data)


def parse_maneuver(data: Any, file: str, name: str = "") -> Maneuver:
    """A :class:`Maneuver` from a mapping (``base`` already resolved)."""
    if not isinstance(data, Mapping):
        raise ConfigError(file, None, "must be a mapping (start, events, ...)")
    for key in data:
        if key not in TOP_KEYS:
            raise _unknown(key, TOP_KEYS, file, str(key), "field")
    events_raw = data.get("events")
    if not isinstance(events_raw, list) or not events_raw:
        raise ConfigError(file, "events", "must be a non-empty list of events")
    header = build(Header, {k: v for k, v in data.items() if k not in ("events", "base")}, file)
    events = tuple(_parse_event(e, file, f"events[{i}]") for i, e in enumerate(events_raw))
    if not any(e.end for e in events):
        raise ConfigError(file, "events", "needs an event with `end: true`")
    if not events[-1].end:
        i = next(i for i, e in enumerate(events) if e.end)
        raise ConfigError(file, f"events[{i}].end", "the end event must be the last event")
    labels = [e.label for e in events if e.label]
    dup = next((lb for lb in labels if labels.count(lb) > 1), None)
    if dup:
        raise ConfigError(file, "events", f"label {dup!r} is used twice")
    for wname in ("response", "deviation"):
        w = getattr(header.analysis, wname)
        if w is None:
            continue
        for side in ("start", "end"):
            lb = getattr(w, side)
            if lb not in labels:
                raise ConfigError(file, f"analysis.{wname}.{side}",
                                  f"no event labelled {lb!r}; labels: {', '.join(labels) or '(none)'}")
        if labels.index(w.end) <= labels.index(w.start):
            raise ConfigError(file, f"analysis.{wname}.end", "must be an event after the start event")
    # absolute times must not go backwards (an earlier `at` would fire at once, silently)
    last_at = -math.inf
    for i, e in enumerate(events):
        if isinstance(e.trigger, At):
            if e.trigger.t < last_at:
                raise ConfigError(file, f"events[{i}].at", f"{e.trigger.t} s is before an earlier event ({last_at} s)")
            last_at = e.trigger.t
    return Maneuver(name=header.name or name, description=header.description, direction=header.direction,
                    start=header.start, road_mu=header.road_mu, area_half_size=header.area_half_size,
                    max_time=header.max_time, events=events, analysis=header.analysis, path=file)


def load_maneuver(path: str | Path) -> Maneuver:
    """Load a maneuver file; a bare name (``corner_exit_left``) is looked up in ``tracks/maneuvers``."""
    p = Path(path)
    if not p.suffix and not p.exists():
        p = MANEUVERS_DIR / f"{p.name}.yaml"
    data = _load_chain(p, ())
    return parse_maneuver(data, str(p), p.stem)


def maneuver_files() -> list[Path]:
    """The maneuver files shipped in ``tracks/maneuvers`` (sorted)."""
    return sorted(MANEUVERS_DIR.glob("*.yaml"))
