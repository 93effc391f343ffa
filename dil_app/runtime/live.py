"""What the real-time loop shares with its adapters (viewer, audio, devices), and back.

The loop owns the simulation. Once per viewer or audio period it publishes one
:class:`LiveFrame`, an immutable snapshot the adapters may keep and read at leisure; they
never touch the loop's arrays. The other way, adapters queue :class:`UiCommand` values
(controller choice, gains, keyboard driving, reset, pause); the loop applies them between
two physics blocks, so a command can never tear a step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dil_app.driver.controls import KeyDrive, Shift


@dataclass(frozen=True)
class LapClock:
    """The lap timing the dashboard shows."""

    number: int = 0  # lap being driven (1-based; 0 = not started)
    current_s: float = 0.0  # [s] time into the current lap
    last_s: float = math.nan  # [s] last completed lap incl. penalties
    best_s: float = math.nan  # [s] best valid lap incl. penalties
    delta_s: float = math.nan  # [s] current minus best at the same distance (+ = slower)
    distance_m: float = 0.0  # [m] along the course's centre line
    valid: bool = True  # no cone / off-course so far this lap
    sectors: tuple[float, ...] = ()  # [s] this lap's sector times so far
    delta_label: str = "delta to best"  # what delta_s is (a replay: "ghost - lead")


@dataclass(frozen=True)
class LoopStats:
    """The loop's real-time figures the dashboard shows."""

    wall_s: float = 0.0  # [s] since the loop started (paced) or CPU time (unpaced)
    sim_s: float = 0.0  # [s] simulated
    steps: int = 0  # model steps done
    late_steps: int = 0  # steps finished after their deadline + tolerance
    missed_steps: int = 0  # steps skipped to catch up (never silently; 0 unless --drop-late)
    worst_late_ms: float = 0.0  # [ms] worst lateness of any step
    viewer_fps: float = 0.0  # [1/s] frames published to the viewer, last second
    audio_underruns: int = 0  # audio blocks the device ran out of
    cpu_percent: float = 0.0  # [%] process CPU over the last second (of one core)
    paced: bool = True


@dataclass(frozen=True)
class LiveFrame:
    """One snapshot the loop publishes to its adapters (viewer, audio, devices)."""

    t: float  # [s] simulation time
    out: np.ndarray  # one model output row (vehicle.layout O_*), a copy
    driver: str  # "autopilot", "wheel: Logitech G25", "keyboard", "replay", ...
    controller: str  # active coupling source: "open", "ytdc", "svc (net)", ...
    gains: dict[str, float] = field(default_factory=dict)  # live-tunable gains of that controller
    ecu: dict[str, float] = field(default_factory=dict)  # ECU signals (ecu.SIGNALS) if an ECU runs
    lap: LapClock = field(default_factory=LapClock)
    stats: LoopStats = field(default_factory=LoopStats)
    ghost: tuple[float, float, float] | None = None  # (x [m], y [m], yaw [rad]) of the best lap
    paused: bool = False
    message: str = ""  # one line for the driver ("wheel unplugged: stopping", ...)


# --- adapters -> loop -------------------------------------------------------------------

@dataclass(frozen=True)
class SelectController:
    """Switch the coupling source to another controller of the menu."""

    name: str  # a name of the loop's controller menu


@dataclass(frozen=True)
class SetGain:
    """Set a live-tunable gain of the active controller."""

    name: str
    value: float


@dataclass(frozen=True)
class Reset:
    """Put the car back on the course (start line, or the nearest point if ``nearest``)."""

    nearest: bool = False


@dataclass(frozen=True)
class Pause:
    """Pause (``paused`` True) or resume the loop."""

    paused: bool


@dataclass(frozen=True)
class Rate:
    """A blind-comparison rating of the stint just driven (1..5 each)."""

    stability: int
    turn_in: int
    predictability: int
    overall: int


@dataclass(frozen=True)
class SetSpeed:
    """A replay: play at ``factor`` replay seconds per wall second (0.25..4)."""

    factor: float


@dataclass(frozen=True)
class Seek:
    """A replay: jump to ``value`` along the lead lap, by ``time`` [s] into it or ``distance`` [m]."""

    value: float
    by: str = "time"


@dataclass(frozen=True)
class SelectGhost:
    """A replay: show the lap labelled ``name`` as the ghost ("(none)": no ghost)."""

    name: str


# KeyDrive and Shift, the commands the loop hands to its driver, are the driver's (driver/controls.py)
UiCommand = SelectController | SetGain | KeyDrive | Shift | Reset | Pause | Rate | SetSpeed | Seek | SelectGhost
