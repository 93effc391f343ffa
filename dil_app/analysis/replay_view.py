"""Recorded laps played back in the browser view: the clock, the scrub and the ghosts (issue 17).

Pure: laps in, :class:`~dil_app.runtime.live.LiveFrame` values out; no clock is read and no
file is touched. The caller passes the wall time ``now`` [s] to every call, so the replay
position is a function of it: ``t = t_anchor + (now - now_anchor) * speed`` while playing,
``t_anchor`` while paused (a play, pause, speed change or scrub only moves the anchor). The
frame shown is the recorded sample at or before ``t`` (no interpolation: what the view shows
was recorded).

Two or more laps: the first is the lead; one of the others is the ghost, aligned by distance
along the course (:func:`dil_app.analysis.compare.distance_along`, the alignment of ``dil
compare``): at the lead's distance ``s`` the ghost is where its own lap was at ``s``, and the
dashboard's delta is the ghost's time into its lap at ``s`` minus the lead's (+ = the ghost is
behind). Maneuvers (no course) are aligned by the path length travelled.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from dil_app.analysis.compare import distance_along, label_of, path_length, time_at
from dil_app.errors import DilError
from dil_app.runtime.live import LapClock, LiveFrame, LoopStats
from dil_app.vehicle import layout as L

SPEEDS = (0.25, 0.5, 1.0, 2.0, 4.0)  # [-] replay speeds the view offers (issue 17: 0.25x-4x)
NO_GHOST = "(none)"


@dataclass
class ReplayClock:
    """Replay time [s] as a function of wall time [s]: play, pause, speed, seek (see the module doc)."""

    start: float  # [s] first replay time
    end: float  # [s] last replay time
    speed: float = 1.0  # [-] replay seconds per wall second
    playing: bool = False
    anchor_now: float = 0.0  # [s] wall time of the last anchor
    anchor_t: float = math.nan  # [s] replay time at the anchor (NaN: start)

    def __post_init__(self) -> None:
        """Start at the first replay time; check the range and the speed."""
        if not (math.isfinite(self.start) and math.isfinite(self.end) and self.end >= self.start):
            raise DilError(f"replay: the time range {self.start}..{self.end} s is empty or not finite")
        self.speed = self._checked(self.speed)
        if not math.isfinite(self.anchor_t):
            self.anchor_t = self.start

    @staticmethod
    def _checked(speed: float) -> float:
        speed = float(speed)
        if not (SPEEDS[0] <= speed <= SPEEDS[-1]):
            raise DilError(f"replay: speed {speed:g} is outside {SPEEDS[0]:g}..{SPEEDS[-1]:g} (--speed)")
        return speed

    def at(self, now: float) -> float:
        """Replay time [s] at wall time ``now`` [s], within [start, end]."""
        if not self.playing:
            return self.anchor_t
        return min(max(self.anchor_t + (float(now) - self.anchor_now) * self.speed, self.start), self.end)

    def _anchor(self, now: float, t: float) -> None:
        self.anchor_now = float(now)
        self.anchor_t = min(max(float(t), self.start), self.end)

    def play(self, now: float) -> None:
        """Play from where it is (from the start again once it has reached the end)."""
        t = self.at(now)
        self._anchor(now, self.start if t >= self.end else t)
        self.playing = True

    def pause(self, now: float) -> None:
        """Hold at the replay time of ``now``."""
        self._anchor(now, self.at(now))
        self.playing = False

    def set_speed(self, now: float, speed: float) -> None:
        """Go on at ``speed`` (replay seconds per wall second) from the replay time of ``now``."""
        speed = self._checked(speed)
        self._anchor(now, self.at(now))
        self.speed = speed

    def seek(self, now: float, t: float) -> None:
        """Jump to replay time ``t`` [s] (clamped to the range); playing or paused as before."""
        self._anchor(now, t)

    def ended(self, now: float) -> bool:
        """Whether playing has reached the end."""
        return self.playing and self.at(now) >= self.end


def _out_rows(lap: Any) -> np.ndarray:
    """The model-output rows (n, layout.O_SIZE) of a lap (a RecordedLap or a CSV LapTrace)."""
    n = len(lap.t)
    cols = [np.asarray(lap.channels[name], float) if name in lap.channels else np.zeros(n)
            for name, _u in L.output_columns()]
    return np.column_stack(cols)


@dataclass(frozen=True)
class ReplayLap:
    """One lap prepared for replay: times into the lap, output rows, distance, ECU signals."""

    label: str
    tau: np.ndarray  # [s] time into the lap of each sample (from 0)
    out: np.ndarray  # (n, layout.O_SIZE) output rows
    s: np.ndarray  # [m] monotone distance along the course (or path length) of each sample
    ecu_tau: np.ndarray | None  # [s] time into the lap of each ECU row
    ecu: dict[str, np.ndarray]
    number: int
    time_s: float  # [s] the lap's recorded time incl. penalties (NaN if not finished/known)
    valid: bool
    controller: str
    yaw: np.ndarray  # [rad] unwrapped yaw, for interpolating the ghost's heading

    @classmethod
    def of(cls, lap: Any, course=None) -> ReplayLap:
        """Prepare ``lap`` (RecordedLap or LapTrace); ``course`` None aligns by path length."""
        t = np.asarray(lap.t, float)
        if len(t) < 2:
            raise DilError(f"{lap.path}: fewer than two samples to replay")
        out = _out_rows(lap)
        x, y = out[:, L.O_X], out[:, L.O_Y]
        s = distance_along(course, t, x, y)[0] if course is not None else path_length(x, y)
        meta = lap.meta or {}
        summ = dict(meta.get("lap") or {})
        lt = summ.get("time", meta.get("time"))
        ecu_t = getattr(lap, "ecu_t", None)
        cpl = meta.get("coupling") or {}
        ctrl = str(cpl.get("controller") or cpl.get("type") or "")
        if cpl.get("type") == "fixed" and cpl.get("command") is not None:
            ctrl = f"fixed {float(cpl['command']):.0f} MBengt"
        return cls(label=label_of(lap), tau=t - t[0], out=out, s=s,
                   ecu_tau=None if ecu_t is None or not len(ecu_t) else np.asarray(ecu_t, float) - t[0],
                   ecu={k: np.asarray(v, float) for k, v in (getattr(lap, "ecu", None) or {}).items()},
                   number=int(summ.get("number", meta.get("number", 1)) or 1),
                   time_s=float(lt) if lt is not None else math.nan,
                   valid=bool(summ.get("valid", meta.get("valid", True))), controller=ctrl,
                   yaw=np.unwrap(out[:, L.O_YAW]))

    @property
    def duration(self) -> float:
        """[s] from the first sample to the last."""
        return float(self.tau[-1])

    @property
    def length(self) -> float:
        """[m] distance covered from the first sample to the last."""
        return float(self.s[-1] - self.s[0])

    def index(self, tau: float) -> int:
        """The sample at or before time ``tau`` [s] into the lap."""
        return int(np.clip(np.searchsorted(self.tau, tau, side="right") - 1, 0, len(self.tau) - 1))

    def time_at(self, s: float) -> float:
        """[s] into the lap when it passed distance ``s`` [m] (NaN outside the distance it covered)."""
        if not (self.s[0] <= s <= self.s[-1]):
            return math.nan
        return float(time_at(self.s, self.tau, s))

    def pose_at(self, tau: float) -> tuple[float, float, float]:
        """(x [m], y [m], yaw [rad]) interpolated at time ``tau`` [s] into the lap."""
        return (float(np.interp(tau, self.tau, self.out[:, L.O_X])), float(np.interp(tau, self.tau, self.out[:, L.O_Y])),
                float(np.interp(tau, self.tau, self.yaw)))

    def ecu_at(self, tau: float) -> dict[str, float]:
        """The ECU signals of the row at or before ``tau`` [s] (empty if no ECU ran)."""
        if self.ecu_tau is None or not self.ecu:
            return {}
        j = int(np.clip(np.searchsorted(self.ecu_tau, tau, side="right") - 1, 0, len(self.ecu_tau) - 1))
        return {k: float(v[j]) for k, v in self.ecu.items() if j < len(v)}


class ReplayPlayer:
    """Laps replayed against the wall clock: the first the lead, one other the ghost (module doc)."""

    def __init__(self, laps: Sequence[Any], course=None, *, speed: float = 1.0) -> None:
        """Prepare ``laps`` (the first is the lead) on ``course`` (None: maneuvers, by path length)."""
        if not laps:
            raise DilError("replay: no lap to show")
        self.laps = [lap if isinstance(lap, ReplayLap) else ReplayLap.of(lap, course) for lap in laps]
        labels = [lp.label for lp in self.laps]
        for i, lab in enumerate(labels):  # labels name the ghost in the menu: keep them distinct
            if labels.count(lab) > 1:
                self.laps[i] = _relabel(self.laps[i], f"{lab} #{i + 1}")
        self.lead = self.laps[0]
        self.ghost: ReplayLap | None = self.laps[1] if len(self.laps) > 1 else None
        self.clock = ReplayClock(0.0, self.lead.duration, speed)

    @property
    def ghost_names(self) -> list[str]:
        """The laps that may be the ghost, and :data:`NO_GHOST`."""
        return [lp.label for lp in self.laps[1:]] + [NO_GHOST]

    def select_ghost(self, name: str) -> None:
        """Make the lap labelled ``name`` the ghost (:data:`NO_GHOST`: none)."""
        if name == NO_GHOST:
            self.ghost = None
            return
        for lp in self.laps[1:]:
            if lp.label == name:
                self.ghost = lp
                return
        raise DilError(f"replay: no lap '{name}' to show as the ghost (known: {', '.join(self.ghost_names)})")

    def seek_time(self, now: float, tau: float) -> None:
        """Scrub to ``tau`` [s] into the lead lap."""
        self.clock.seek(now, tau)

    def seek_distance(self, now: float, d: float) -> None:
        """Scrub to where the lead lap was ``d`` [m] along from its first sample."""
        d = min(max(float(d), 0.0), self.lead.length)
        self.clock.seek(now, float(time_at(self.lead.s, self.lead.tau, self.lead.s[0] + d)))

    def ghost_at(self, s: float) -> tuple[tuple[float, float, float], float] | None:
        """The ghost's (x, y, yaw) and time into its lap [s] at distance ``s`` [m]; None if it has none there."""
        g = self.ghost
        if g is None:
            return None
        tg = g.time_at(s)
        if not math.isfinite(tg):
            return None
        return g.pose_at(tg), tg

    def frame(self, now: float) -> LiveFrame:
        """The frame to show at wall time ``now`` [s] (stops playing at the end of the lead lap)."""
        if self.clock.ended(now):
            self.clock.pause(now)
        tau = self.clock.at(now)
        lead = self.lead
        i = lead.index(tau)
        t_i = float(lead.tau[i])
        s = float(lead.s[i])
        g = self.ghost_at(s)
        ghost_pose, delta = (None, math.nan) if g is None else (g[0], g[1] - t_i)
        lap = LapClock(number=lead.number, current_s=t_i, last_s=lead.time_s,
                       best_s=self.ghost.time_s if self.ghost is not None else math.nan, delta_s=delta,
                       distance_m=s - float(lead.s[0]), valid=lead.valid,
                       delta_label="ghost - lead" if self.ghost is not None else "no ghost")
        speed = f"{self.clock.speed:g}x"
        msg = f"replay {speed}: {lead.label}" + (f" | ghost {self.ghost.label}" if self.ghost is not None else "")
        return LiveFrame(t=t_i, out=lead.out[i].copy(), driver=f"replay {speed}", controller=lead.controller,
                         ecu=lead.ecu_at(t_i), lap=lap, stats=LoopStats(sim_s=t_i, paced=False),
                         ghost=ghost_pose, paused=not self.clock.playing, message=msg)


def _relabel(lap: ReplayLap, label: str) -> ReplayLap:
    from dataclasses import replace

    return replace(lap, label=label)


__all__ = ["SPEEDS", "NO_GHOST", "ReplayClock", "ReplayLap", "ReplayPlayer"]
