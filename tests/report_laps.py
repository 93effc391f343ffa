"""Two synthetic laps with every channel ``dil compare`` plots, on a small course with sectors (report tests)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from dil_app.analysis import compare as C
from dil_app.track.course import Course, Segment

RATE = 100.0  # [Hz] the synthetic laps' sample rate


def course() -> Course:
    """40 m straight, a 180 deg left turn of radius 15 m, 40 m straight: 127.1 m, sectors at 40 and 87 m."""
    return Course([Segment("straight", 40.0), Segment("turn_left", 15.0 * math.pi, 15.0, 180.0),
                   Segment("straight", 40.0)], name="hairpin", sectors=(40.0, 87.0))


def lap(co: Course, v0: float, name: str) -> C.LapTrace:
    """A lap along the centreline at ``v0`` [m/s] slowed by 30 % in the turn, with every channel of :data:`C.PLOTS`."""
    end = co.length + 5.0
    t = np.arange(0.0, 4.0 * end / v0, 1.0 / RATE)
    s = np.zeros_like(t)
    for k in range(1, len(t)):
        turn = 40.0 < s[k - 1] < 40.0 + 15.0 * math.pi
        s[k] = s[k - 1] + (0.7 if turn else 1.0) * v0 / RATE
    keep = s <= end
    t, s = t[keep], s[keep]
    x, y, h = co.pose(s)
    v = np.gradient(s, t)
    turn = (s > 40.0) & (s < 40.0 + 15.0 * math.pi)
    ch = {"x": x, "y": y, "yaw": h, "speed": v, "throttle": np.where(turn, 0.3, 1.0),
          "brake": np.where((s > 30.0) & (s < 40.0), 0.6, 0.0), "steer_wheel": np.where(turn, 1.2, 0.0),
          "gear": np.where(v > 12.0, 3.0, 2.0), "beta": 0.02 * np.sin(s / 10.0), "beta_rate": 0.1 * np.cos(s / 10.0),
          "yaw_rate": np.gradient(h, t), "ay": np.where(turn, v ** 2 / 15.0, 0.0), "ax": np.gradient(v, t),
          "cpl_command": np.where(turn, 2500.0, 0.0)}
    return C.LapTrace(path=Path(f"/synthetic/{name}"), meta={"label": name}, t=t, channels=ch)


def comparison() -> C.Comparison:
    """Two laps of :func:`course` (14 and 12 m/s), the faster the reference."""
    co = course()
    return C.compare([lap(co, 14.0, "fast"), lap(co, 12.0, "slow")], co)
