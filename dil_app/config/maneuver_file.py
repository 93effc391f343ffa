"""Read a maneuver file (``tracks/maneuvers/*.yaml``) into a :class:`~dil_app.track.maneuver.Maneuver`.

The format (triggers, actions, analysis windows and their units) is described in
:mod:`dil_app.track.maneuver`. A file may inherit from another with ``base:``. Every
field is checked by the schema builder (:func:`dil_app.schema.build`); an unknown key,
event or action, a value out of range or an inconsistent event list is one
:class:`~dil_app.errors.ConfigError` naming the file and the field (``events[2].steer.over``).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dil_app import shipped
from dil_app.config.text_file import exists
from dil_app.config.yaml_file import read_yaml
from dil_app.errors import ConfigError
from dil_app.schema import build, deep_merge, quantity, shown
from dil_app.track.maneuver import (
    Accelerate,
    After,
    Analysis,
    At,
    Coast,
    Event,
    Maneuver,
    SpeedHold,
    Start,
    SteerRamp,
    SteerSine,
    Throttle,
    Trigger,
    When,
)

MANEUVERS_DIR = shipped.folder("tracks/maneuvers")


@dataclass(frozen=True)
class Header:
    """The scalar part of a maneuver file (events are parsed separately)."""

    name: str = ""
    description: str = ""
    direction: str = "left"
    start: Start = field(default_factory=Start)
    road_mu: float = quantity("-", gt=0.0, le=2.0, default=0.8, doc="0.8 thesis 4.3.0.5; dry asphalt ~1, a slick on a rig <2")
    area_half_size: float = quantity("m", gt=0.0, le=1e5, default=200.0, doc="the shipped test areas are 200-600 m")
    # a run is one row a step: an hour at 1 kHz is 3.6 million rows; 1e300 s could not be allocated
    max_time: float = quantity("s", gt=0.0, le=3600.0, default=120.0)
    analysis: Analysis = field(default_factory=Analysis)

    def validate(self, file: str, path: str) -> None:
        if self.direction not in ("left", "right"):
            raise ConfigError(file, "direction", f"must be left or right, got {shown(self.direction)}")


EVENT_KEYS = ("at", "after", "when", "label", "steer", "speed", "throttle", "gear", "end")
TOP_KEYS = ("name", "description", "direction", "base", "start", "road_mu", "area_half_size",
            "max_time", "events", "analysis")


def _unknown(key: Any, known: tuple[str, ...], file: str, path: str, what: str) -> ConfigError:
    close = difflib.get_close_matches(str(key), list(known), n=1)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    return ConfigError(file, path, f"unknown {what}{hint}; known: {', '.join(known)}")


def _parse_event(data: Any, file: str, path: str) -> Event:
    if not isinstance(data, Mapping):
        raise ConfigError(file, path, f"must be a mapping of a trigger and actions, got {shown(data)}")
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
            raise ConfigError(file, p, f"must be {{to: deg, over: s}} or {{sine: deg, period: s}}, got {shown(s)}")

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
            raise ConfigError(file, p, f"must be accelerate, coast or {{hold: km/h}}, got {shown(s)}")
    if "throttle" in data:
        lon = _scalar(Throttle, "value", data["throttle"], file, f"{path}.throttle")

    gear = None
    if "gear" in data:
        g = data["gear"]
        if isinstance(g, bool) or not isinstance(g, int) or not 0 <= g <= 8:
            raise ConfigError(file, f"{path}.gear", f"must be a gear 0..8 (0 = the driver's choice), got {shown(g)}")
        gear = g
    end = data.get("end", False)
    if end is not True and end is not False:
        raise ConfigError(file, f"{path}.end", f"must be true or false, got {shown(end)}")
    label = data.get("label", "")
    if not isinstance(label, str):
        raise ConfigError(file, f"{path}.label", f"must be text, got {shown(label)}")
    return Event(trigger=trigger, label=label, steer=steer, longitudinal=lon, gear=gear, end=end)


def _scalar(cls: type, name: str, value: Any, file: str, path: str) -> Any:
    """Build a one-field dataclass from a bare value, naming ``path`` (not ``path.name``) on error."""
    try:
        return build(cls, {name: value}, file, "")
    except ConfigError as e:
        raise ConfigError(file, path, e.message) from None


def _load_chain(path: Path, seen: tuple[Path, ...]) -> dict[str, Any]:
    try:
        path = path.resolve()
    except (OSError, RuntimeError):
        pass  # a name the system refuses (too long, a symlink loop): the read names the reason
    if path in seen:
        raise ConfigError(str(path), "base", "inheritance loop: " + " -> ".join(p.name for p in (*seen, path)))
    try:
        data = read_yaml(path)
    except ConfigError as e:
        if not seen:
            raise
        raise ConfigError(str(seen[-1]), "base", str(e)) from None  # name the file whose base: it is
    if not isinstance(data, dict):
        raise ConfigError(str(path), None, "must be a mapping (start, events, ...)")
    base = data.pop("base", None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise ConfigError(str(path), "base", "must be the path of another maneuver file")
    return deep_merge(_load_chain(path.parent / base, (*seen, path)), data)


def parse_maneuver(data: Any, file: str, name: str = "") -> Maneuver:
    """A :class:`Maneuver` from a mapping (``base`` already resolved).

    Args:
        data: The file's mapping.
        file: The file's name, for error messages.
        name: The maneuver's name when the file gives none (the file's stem).

    Returns:
        The maneuver.

    Raises:
        ConfigError: A bad field, naming the file and the field.
    """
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
        raise ConfigError(file, "events", f"label {shown(dup)} is used twice")
    for wname in ("response", "deviation"):
        w = getattr(header.analysis, wname)
        if w is None:
            continue
        for side in ("start", "end"):
            lb = getattr(w, side)
            if lb not in labels:
                raise ConfigError(file, f"analysis.{wname}.{side}",
                                  f"no event labelled {shown(lb)}; labels: {', '.join(labels) or '(none)'}")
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
    """Load a maneuver file; a bare name (``corner_exit_left``) is looked up in ``tracks/maneuvers``.

    Args:
        path: A maneuver file, or the name of a shipped one.

    Returns:
        The maneuver, its ``base`` files merged in.

    Raises:
        ConfigError: A missing file or a bad field, naming the file and the field.
    """
    p = Path(path)
    if not p.suffix and not exists(p):
        p = MANEUVERS_DIR / f"{p.name}.yaml"
    data = _load_chain(p, ())
    return parse_maneuver(data, str(p), p.stem)


def maneuver_files() -> list[Path]:
    """The maneuver files shipped in ``tracks/maneuvers`` (sorted)."""
    return sorted(MANEUVERS_DIR.glob("*.yaml"))


__all__ = ["MANEUVERS_DIR", "load_maneuver", "maneuver_files", "parse_maneuver"]
