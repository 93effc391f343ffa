"""Live plots of the last ~10 s: body slip angle, slip velocity, yaw rate, coupling command.

:data:`PLOTS` is the registry of charts (title, unit, series and where each value comes from);
:class:`PlotBuffer` keeps a fixed-size ring of samples (simulation time) and returns the window
in time order for viser's uPlot charts (``gui.add_uplot``, viser >= 1.0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from dil_app.runtime.live import LiveFrame
from dil_app.vehicle import layout as L

DEG = 180.0 / math.pi


def _out(index: int, factor: float = 1.0) -> Callable[[LiveFrame], float]:
    return lambda f: float(f.out[index]) * factor


def _ecu(name: str, factor: float = 1.0) -> Callable[[LiveFrame], float]:
    def get(f: LiveFrame) -> float:
        v = f.ecu.get(name) if f.ecu else None
        return math.nan if v is None else float(v) * factor
    return get


@dataclass(frozen=True)
class Series:
    """One line of a live plot: its label, colour and how to read its value from a frame."""

    label: str
    colour: str
    value: Callable[[LiveFrame], float]
    ecu: bool = False  # shown only while an ECU runs (frame.ecu carries the signal)


@dataclass(frozen=True)
class PlotSpec:
    """One live plot of the viewer: its key, title and lines."""

    key: str
    title: str
    series: tuple[Series, ...]


PLOTS: tuple[PlotSpec, ...] = (
    PlotSpec("beta", "body slip angle [deg]", (Series("beta", "#ff6b6b", _out(L.O_BETA, DEG)),)),
    PlotSpec("beta_rate", "slip angle velocity [deg/s]", (
        Series("true", "#ffa94d", _out(L.O_BETA_RATE, DEG)),
        Series("ECU estimate", "#74c0fc", _ecu("slip_rate_est", DEG), ecu=True),
    )),
    PlotSpec("yaw_rate", "yaw rate [deg/s]", (
        Series("yaw rate", "#69db7c", _out(L.O_YAW_RATE, DEG)),
        Series("reference", "#e599f7", _ecu("yaw_ref", DEG), ecu=True),
    )),
    PlotSpec("coupling", "coupling [MBengt]", (
        Series("command", "#ffd43b", _out(L.O_CPL_COMMAND)),
        Series("stiffness", "#868e96", _out(L.O_CPL_STIFFNESS)),
    )),
)


class PlotBuffer:
    """Ring buffer of (t, channels) samples at most every ``min_dt`` [s] of simulation time."""

    def __init__(self, n_channels: int, window_s: float = 10.0, min_dt: float = 0.02) -> None:
        self.window_s = float(window_s)
        self.min_dt = float(min_dt)
        self.capacity = int(math.ceil(window_s / min_dt)) + 8
        self._t = np.full(self.capacity, np.nan)
        self._v = np.full((self.capacity, n_channels), np.nan)
        self._n = 0  # samples ever written
        self._last_t = -math.inf

    def clear(self) -> None:
        """Drop every sample."""
        self._t[:] = np.nan
        self._v[:] = np.nan
        self._n = 0
        self._last_t = -math.inf

    def append(self, t: float, values) -> bool:
        """Store a sample; False if it came sooner than ``min_dt`` after the last one."""
        if t < self._last_t:  # time went back (a new session): start over
            self.clear()
        if t - self._last_t < self.min_dt:
            return False
        i = self._n % self.capacity
        self._t[i] = t
        self._v[i] = values
        self._n += 1
        self._last_t = t
        return True

    def window(self) -> tuple[np.ndarray, np.ndarray]:
        """(t - t_last, values) of the last ``window_s`` seconds, oldest first."""
        n = min(self._n, self.capacity)
        if n == 0:
            return np.zeros(0), np.zeros((0, self._v.shape[1]))
        start = (self._n - n) % self.capacity
        idx = (start + np.arange(n)) % self.capacity
        t, v = self._t[idx], self._v[idx]
        keep = t >= self._last_t - self.window_s
        return t[keep] - self._last_t, v[keep]


def frame_values(frame: LiveFrame) -> np.ndarray:
    """Every series' value of a frame, in PLOTS order (NaN where the ECU does not say)."""
    return np.array([s.value(frame) for p in PLOTS for s in p.series])


__all__ = ["PLOTS", "PlotSpec", "Series", "PlotBuffer", "frame_values"]
