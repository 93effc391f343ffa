"""Scripted driver inputs for headless runs (``dil sim --inputs FILE``).

A YAML file of time-stamped keyframes, linearly interpolated between frames
and held after the last one; gears are events held until the next::

    duration: 12.0                 # [s]
    start: {speed: 0.0, gear: 1}   # [m/s], gear (0 = neutral)
    road_mu: 0.8                   # [-] road friction (thesis 4.3.0.5)
    output_rate: 100               # [Hz] rows written per simulated second
    steering_wheel: [[0, 0], [4, 0], [4.5, 60]]   # [s, deg] steering-wheel angle, + = left
    throttle: [[0, 0], [0.2, 1]]                  # [s, 0..1]
    brake: [[0, 0]]                               # [s, 0..1] pedal travel
    clutch: [[0, 1], [0.5, 0]]                    # [s, 0..1] 1 = pedal down (disengaged)
    gear: [[0, 1], [2.5, 2]]                      # [s, gear]
    coupling_command: [[0, 0]]                    # [s, MBengt] Haldex stiffness command
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dil_app.config.yaml_file import read_yaml
from dil_app.errors import ConfigError
from dil_app.schema import build, quantity
from dil_app.vehicle import layout as L

Keys = tuple[tuple[float, float], ...]

MAX_DURATION = 3600.0  # [s] longest script: an hour of driving

# channel -> (input column, lower bound, upper bound, scale to model units)
CHANNELS = {
    "steering_wheel": (L.U_STEER, -720.0, 720.0, math.pi / 180.0),
    "throttle": (L.U_THROTTLE, 0.0, 1.0, 1.0),
    "brake": (L.U_BRAKE, 0.0, 1.0, 1.0),
    "clutch": (L.U_CLUTCH, 0.0, 1.0, 1.0),
    "coupling_command": (L.U_CC_CMD, 0.0, 1e5, 1.0),
}


@dataclass(frozen=True)
class Start:
    """Start condition: speed [m/s] and gear (0 = neutral)."""

    speed: float = quantity("m/s", ge=0.0, le=100.0, default=0.0, doc="FSAE tops out ~40 m/s; 100 m/s is 360 km/h")
    gear: int = quantity("-", ge=0, le=8, default=0)


@dataclass(frozen=True)
class InputScript:
    """A scripted-inputs file: duration [s], start, road friction, output rate [Hz], keyframes."""

    # the model's inputs are one row a step: 3600 s at 1 kHz is 3.6 million rows (~300 MB);
    # 1e9 s could not be allocated
    duration: float = quantity("s", gt=0.0, le=MAX_DURATION)
    start: Start = field(default_factory=Start)
    road_mu: float = quantity("-", gt=0.0, le=2.0, default=0.8)
    # must divide the model rate (1 kHz); below 0.1 Hz a row is more than 10 s apart
    output_rate: float = quantity("Hz", gt=0.0, ge=0.1, le=1000.0, default=100.0)
    steering_wheel: Keys = quantity("s, deg", default=((0.0, 0.0),))
    throttle: Keys = quantity("s, -", default=((0.0, 0.0),))
    brake: Keys = quantity("s, -", default=((0.0, 0.0),))
    clutch: Keys = quantity("s, -", default=((0.0, 0.0),))
    gear: Keys = quantity("s, -", default=((0.0, 0.0),))
    coupling_command: Keys = quantity("s, MBengt", default=((0.0, 0.0),))
    description: str = ""

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` on a channel without frames, a bad time or an out-of-range value.

        Values must lie within each channel's bounds (:data:`CHANNELS`; gears 0 to 8, whole numbers).

        Args:
            file: Inputs file named in the error.
            path: Dotted path of this section (unused: errors name top-level fields).
        """
        for name in (*CHANNELS, "gear"):
            keys = getattr(self, name)
            if not keys:
                raise ConfigError(file, name, "needs at least one [time, value] frame")
            times = [k[0] for k in keys]
            if any(b < a for a, b in zip(times, times[1:])):
                raise ConfigError(file, name, "times must not decrease")
            lo, hi = (CHANNELS[name][1:3] if name in CHANNELS else (0.0, 8.0))
            for i, (t, val) in enumerate(keys):
                if not 0 <= t <= MAX_DURATION:
                    raise ConfigError(file, f"{name}[{i}]", f"time must be within 0..{MAX_DURATION:g} s, got {t:g}")
                if not lo <= val <= hi:
                    raise ConfigError(file, f"{name}[{i}]", f"value must be within {lo}..{hi}, got {val}")
                if name == "gear" and val != int(val):
                    raise ConfigError(file, f"{name}[{i}]", f"gear must be a whole number, got {val}")

    def to_inputs(self, dt: float, n_gears: int, file: str = "") -> np.ndarray:
        """Input rows (one per model step of ``dt``) for the whole duration."""
        n = int(round(self.duration / dt))
        t = (np.arange(n) + 1) * dt  # inputs applied over the step ending at t
        U = np.zeros((n, L.U_SIZE))
        for name, (col, _lo, _hi, scale) in CHANNELS.items():
            keys = np.asarray(getattr(self, name), float)
            U[:, col] = np.interp(t, keys[:, 0], keys[:, 1]) * scale
        gears = np.asarray(self.gear, float)
        if gears[:, 1].max() > n_gears:
            raise ConfigError(file, "gear", f"this vehicle has {n_gears} gears, the script asks for {int(gears[:, 1].max())}")
        idx = np.searchsorted(gears[:, 0], t, side="right") - 1
        U[:, L.U_GEAR] = np.where(idx >= 0, gears[np.clip(idx, 0, None), 1], self.start.gear)
        U[:, L.U_MU:L.U_MU + 4] = self.road_mu
        return U


def load_inputs(path: str | Path) -> InputScript:
    """Read and check a scripted-inputs file.

    Args:
        path: The YAML file.

    Returns:
        The checked script.

    Raises:
        ConfigError: The file cannot be read or a field is missing or invalid.
    """
    path = Path(path)
    data = read_yaml(path)
    return build(InputScript, data, str(path))
