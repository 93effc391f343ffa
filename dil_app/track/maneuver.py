"""Scripted open-loop maneuvers (thesis 4.3, tables 4.6-4.8) as data: the typed maneuver.

The file format below is read by :func:`dil_app.config.maneuver_file.load_maneuver`.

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

from dataclasses import dataclass

from dil_app.errors import ConfigError
from dil_app.schema import quantity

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
    """Hold this speed [km/h] (the driver works throttle, brake and gears)."""

    hold: float = quantity("km/h", ge=0.0, le=200.0)


@dataclass(frozen=True)
class Accelerate:
    """The driver accelerating at its cap, the maneuver driver's ``accel_max`` (best gear, or the fixed one)."""


@dataclass(frozen=True)
class Coast:
    """No pedals."""


@dataclass(frozen=True)
class Throttle:
    """A direct throttle pedal position [0..1] instead of the speed controller."""

    value: float = quantity("-", ge=0.0, le=1.0)


Steer = SteerRamp | SteerSine
Longitudinal = SpeedHold | Accelerate | Coast | Throttle


# --- triggers ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class At:
    """Trigger at absolute time ``t`` [s]."""

    t: float = quantity("s", ge=0.0, le=3600.0)


@dataclass(frozen=True)
class After:
    """Trigger ``dt`` [s] after the previous event fired."""

    dt: float = quantity("s", ge=0.0, le=3600.0)


@dataclass(frozen=True)
class When:
    """Trigger once the speed rises above ``speed_above`` or falls below ``speed_below`` [km/h]."""

    speed_above: float | None = quantity("km/h", ge=0.0, le=300.0, default=None)
    speed_below: float | None = quantity("km/h", ge=0.0, le=300.0, default=None)

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` unless exactly one of ``speed_above``, ``speed_below`` is set.

        Args:
            file: Maneuver file named in the error.
            path: Dotted path of this trigger in the file.
        """
        if (self.speed_above is None) == (self.speed_below is None):
            raise ConfigError(file, path, "needs exactly one of speed_above, speed_below")


Trigger = At | After | When


@dataclass(frozen=True)
class Event:
    """One event: its trigger, an optional label, and the actions it sets (steer, speed, gear, end)."""

    trigger: Trigger
    label: str = ""
    steer: Steer | None = None
    longitudinal: Longitudinal | None = None
    gear: int | None = None  # fixed gear; 0 = the driver chooses again
    end: bool = False


# --- the file ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Start:
    """Start condition: speed [km/h] and gear (0 = the driver's best gear for that speed)."""

    speed: float = quantity("km/h", ge=0.0, le=200.0, default=0.0)
    gear: int = quantity("-", ge=0, le=8, default=0, doc="0 = the driver's best gear")


@dataclass(frozen=True)
class Window:
    """An analysis window from the event labelled ``start`` to the one labelled ``end``."""

    start: str
    end: str


@dataclass(frozen=True)
class Analysis:
    """The windows the figures are taken over: step ``response`` and lateral ``deviation``."""

    response: Window | None = None
    deviation: Window | None = None


@dataclass(frozen=True)
class Maneuver:
    """A maneuver file (thesis 4.3, tables 4.6-4.8): start, road, test area, events and analysis."""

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
        """Return the index in :attr:`events` of the event labelled ``label``.

        Raises:
            KeyError: No event has that label.
        """
        for i, e in enumerate(self.events):
            if e.label == label:
                return i
        raise KeyError(label)
