"""Lap timing: start / finish line crossings, sector splits, cone penalties, lap validity.

Rules (FSAE autocross / endurance style):

* a lap starts when the car's reference point crosses the start line (``course.start_s``)
  going forward and ends when it crosses the finish line (``course.finish_s``; on a closed
  course the start line again, which also starts the next lap). Crossing times are
  interpolated linearly between the two updates either side of the line.
* sector splits at ``course.sectors`` distances; ``LapRecord.sectors`` holds the sector
  durations (len(course.sectors) + 1 of them, summing to the lap time).
* a cone is hit when the car footprint (a rectangle ``track + tire_width`` wide and
  ``length`` long around the reference point) comes within ``cone_radius`` of a cone;
  each cone counts once per lap and adds ``cone_penalty`` (2 s) to the lap.
* a lap is invalid (FSAE: off course / DNF) if all four wheels are off the road at once.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from dil_app.track.course import Course


@dataclass(frozen=True)
class LapRecord:
    """One finished lap: times [s] line to line and per sector, cone penalty [s], validity, cones hit."""

    number: int
    time: float  # s, line to line
    penalty: float  # s, cones
    sectors: tuple[float, ...]  # s, sector durations
    valid: bool
    cones_hit: int
    time_with_penalty: float  # s


@dataclass(frozen=True)
class TimingEvent:
    """Something the timer saw (lap started or finished, sector split, cone hit, off or back on course)."""

    kind: str  # 'lap_started' | 'sector' | 'lap_finished' | 'cone_hit' | 'off_course' | 'back_on_course'
    t: float  # s, when it happened (line crossings interpolated)
    lap: int
    value: float | None = None  # lap time, split time, penalty
    index: int | None = None  # sector number or cone index
    message: str = ""


class LapTimer:
    """Times laps on ``course``; feed it every simulation (or display) step via :meth:`update`."""

    def __init__(self, course: Course, *, track: float = 1.2, tire_width: float = 0.2, length: float = 2.7,
                 ref_to_front: float | None = None, cone_radius: float = 0.15, cone_penalty: float = 2.0):
        self.course = course
        self.half_width = track / 2 + tire_width / 2
        self.front = length / 2 if ref_to_front is None else ref_to_front
        self.rear = length - self.front
        self.cone_radius = cone_radius
        self.cone_penalty = cone_penalty
        self._reach = math.hypot(max(self.front, self.rear), self.half_width) + cone_radius
        # cones sorted by their distance along the centreline: each update looks only at the
        # few within reach in s (a cone's s differs from the car's by at most the reach plus
        # the road's half width times the curvature's stretch; 3x the reach is ample)
        order = np.argsort(course.cone_s, kind="stable")
        self._cone_order_list = [int(i) for i in order]
        self._cone_s_list = [float(v) for v in np.asarray(course.cone_s)[order]]
        self._cone_xy = [(float(cx), float(cy)) for cx, cy in course.cones]
        self.reset()

    def reset(self) -> None:
        """Start over: no laps, no lap running."""
        self.laps: list[LapRecord] = []
        self._t_prev: float | None = None
        self._s_prev: float | None = None  # continuous (unwrapped on closed courses)
        self._t_now = 0.0
        self._running = False
        self._done = False  # open course: finished its run
        self._t_start = 0.0
        self._lap_no = 0
        self._next_sector = 0
        self._splits: list[float] = []
        self._cones_lap: set[int] = set()
        self._valid = True
        self._off = False

    # ------------------------------------------------------------------ state for the dashboard

    @property
    def running(self) -> bool:
        """Whether a lap is being timed."""
        return self._running

    @property
    def finished(self) -> bool:
        """An open course's run is over (its finish line crossed); a closed course never finishes."""
        return self._done

    @property
    def lap_number(self) -> int:
        """Number of the current (or last started) lap; 0 before the first."""
        return self._lap_no

    @property
    def current_lap_time(self) -> float | None:
        """Time [s] since the current lap started; None when no lap is running."""
        return self._t_now - self._t_start if self._running else None

    @property
    def lap_start_t(self) -> float | None:
        """[s] When the current lap started (the start line's crossing, interpolated); None when no lap is running."""
        return self._t_start if self._running else None

    def start_at(self, t: float) -> TimingEvent:
        """Time a lap already under way since ``t`` [s]: a flying lap's rows, which begin past its
        start line (the crossing was in the lap before); its sectors, cones and validity from
        the next update on. Only when no lap is running."""
        if self._running or self._done:
            raise ValueError("lap timer: a lap is already running (or the run is over)")
        return self._start(float(t))

    @property
    def current_penalty(self) -> float:
        """Cone penalty [s] of the current lap so far (0 when no lap is running)."""
        return self.cone_penalty * len(self._cones_lap) if self._running else 0.0

    @property
    def current_valid(self) -> bool:
        """Whether the current lap is still valid (all four wheels never off the road)."""
        return self._valid

    @property
    def current_splits(self) -> tuple[float, ...]:
        """Split times [s] of the current lap so far, from its start to each sector line crossed."""
        return tuple(self._splits)

    @property
    def last_lap(self) -> LapRecord | None:
        """The last finished lap, or None."""
        return self.laps[-1] if self.laps else None

    @property
    def best_lap(self) -> LapRecord | None:
        """The fastest valid lap by time with penalty, or None."""
        valid = [lap for lap in self.laps if lap.valid]
        return min(valid, key=lambda lap: lap.time_with_penalty) if valid else None

    # ------------------------------------------------------------------ update

    def update(self, t: float, s: float, d_wheels=None, x: float | None = None, y: float | None = None,
               heading: float | None = None) -> list[TimingEvent]:
        """Advance to time ``t`` with the car at centreline distance ``s``.

        ``d_wheels``: the four wheels' lateral offsets (4,) or positions (4, 2), order FL FR RL RR;
        ``x, y, heading``: the car reference point and yaw for the cone check (taken from the
        wheel positions, or the centreline pose at ``s`` and the mean wheel offset, when missing).
        """
        c = self.course
        events: list[TimingEvent] = []
        s = float(s)
        if c.closed and self._s_prev is not None:  # unwrap
            L = c.length
            base = self._s_prev - (self._s_prev % L)
            cand = base + (s % L)
            for k in (-L, 0.0, L):
                if abs(cand + k - self._s_prev) < L / 2:
                    cand += k
                    break
            s = cand
        t_prev, s_prev = self._t_prev, self._s_prev
        self._t_prev, self._s_prev, self._t_now = float(t), s, float(t)
        if s_prev is None:
            return events

        def t_at(line: float) -> float:
            if s == s_prev:
                return float(t)
            return t_prev + (line - s_prev) / (s - s_prev) * (t - t_prev)

        # line crossings, in the order the car meets them
        for line, kind, idx in self._lines_between(s_prev, s):
            tc = t_at(line)
            if kind == "sector" and self._running and idx == self._next_sector:
                split = tc - self._t_start
                prev = self._splits[-1] if self._splits else 0.0
                self._splits.append(split)
                self._next_sector += 1
                events.append(TimingEvent("sector", tc, self._lap_no, split, idx,
                                          f"sector {idx + 1}: {split - prev:.3f} s (split {split:.3f} s)"))
            elif kind == "finish" and self._running:
                events.append(self._finish(tc))
                if c.closed:
                    events.append(self._start(tc))
            elif kind == "start" and not self._running and not self._done:
                events.append(self._start(tc))

        if self._running:
            events.extend(self._check_cones(s, d_wheels, x, y, heading))
            events.extend(self._check_off(s, d_wheels))
        return events

    def _lines_between(self, s0: float, s1: float):
        """(distance, kind, index) of lines crossed going forward from s0 (excl.) to s1 (incl.)."""
        c = self.course
        if s1 <= s0:
            return []
        lines = [(c.start_s, "start", 0)] + [(v, "sector", k) for k, v in enumerate(c.sectors)]
        if not c.closed:
            lines.append((c.finish_s, "finish", 0))
        out = []
        if c.closed:
            L = c.length
            for v, kind, k in lines:
                n = math.ceil((s0 - v) / L)
                pos = v + n * L
                if pos == s0:
                    pos += L
                while pos <= s1:
                    if kind == "start":  # on a closed course the line both finishes and starts
                        out.append((pos, "finish", 0))
                        out.append((pos, "start", 0))
                    else:
                        out.append((pos, kind, k))
                    pos += L
        else:
            out = [(v, kind, k) for v, kind, k in lines if s0 < v <= s1]
        out.sort(key=lambda e: (e[0], e[1] != "finish"))
        return out

    def _start(self, tc: float) -> TimingEvent:
        self._running = True
        self._lap_no += 1
        self._t_start = tc
        self._next_sector = 0
        self._splits = []
        self._cones_lap = set()
        self._valid = not self._off  # starting a lap with all wheels off the road: invalid
        return TimingEvent("lap_started", tc, self._lap_no, None, None, f"lap {self._lap_no} started")

    def _finish(self, tc: float) -> TimingEvent:
        time = tc - self._t_start
        marks = [0.0, *self._splits, time]
        sectors = tuple(b - a for a, b in zip(marks, marks[1:]))
        if len(self._splits) != len(self.course.sectors):  # missed a split (cut the course)
            self._valid = False
        penalty = self.cone_penalty * len(self._cones_lap)
        rec = LapRecord(self._lap_no, time, penalty, sectors, self._valid, len(self._cones_lap), time + penalty)
        self.laps.append(rec)
        self._running = False
        if not self.course.closed:
            self._done = True
        msg = f"lap {rec.number}: {rec.time:.3f} s"
        if penalty:
            msg += f" + {penalty:.0f} s ({rec.cones_hit} cones) = {rec.time_with_penalty:.3f} s"
        if not rec.valid:
            msg += " (invalid: off course)"
        return TimingEvent("lap_finished", tc, rec.number, rec.time_with_penalty, None, msg)

    def _pose(self, s, d_wheels, x, y, heading):
        w = None if d_wheels is None else np.asarray(d_wheels, dtype=float)
        if w is not None and w.shape == (4, 2):
            if x is None or y is None:
                x, y = w.mean(axis=0)
            if heading is None:
                f, r = w[:2].mean(axis=0), w[2:].mean(axis=0)
                heading = math.atan2(f[1] - r[1], f[0] - r[0])
        if x is None or y is None or heading is None:
            cx, cy, ch = self.course.pose(s)
            off = float(w.mean()) if w is not None and w.shape == (4,) else 0.0
            if x is None or y is None:
                x, y = cx - off * math.sin(ch), cy + off * math.cos(ch)
            if heading is None:
                heading = ch
        return float(x), float(y), float(heading)

    def _check_cones(self, s, d_wheels, x, y, heading) -> list[TimingEvent]:
        if not self._cone_xy:
            return []
        x, y, h = self._pose(s, d_wheels, x, y, heading)
        c = self.course
        w = 3.0 * self._reach + c.road_width
        order = self._cone_order_list
        if c.closed:
            cand = order
        else:  # only the cones within reach along the course (plain Python: a handful per call)
            cand = order[bisect.bisect_left(self._cone_s_list, s - w):bisect.bisect_right(self._cone_s_list, s + w)]
        reach2 = self._reach ** 2
        events = []
        ch = sh = None
        for i in cand:
            cx, cy = self._cone_xy[i]
            dx = cx - x
            dy = cy - y
            if dx * dx + dy * dy > reach2 or i in self._cones_lap:
                continue
            if ch is None:
                ch, sh = math.cos(h), math.sin(h)
            lon = dx * ch + dy * sh
            lat = -dx * sh + dy * ch
            ex = max(-self.rear - lon, 0.0, lon - self.front)
            ey = max(abs(lat) - self.half_width, 0.0)
            if ex * ex + ey * ey <= self.cone_radius ** 2:
                self._cones_lap.add(i)
                events.append(TimingEvent("cone_hit", self._t_now, self._lap_no, self.cone_penalty, i,
                                          f"cone {i} hit: +{self.cone_penalty:.0f} s"))
        return events

    def _check_off(self, s, d_wheels) -> list[TimingEvent]:
        if d_wheels is None:
            return []
        w = np.asarray(d_wheels, dtype=float)
        c = self.course
        half = c.road_width / 2
        if w.shape == (4, 2):
            hint = s % c.length if c.closed else s
            d = np.array([c.project(px, py, hint)[1] for px, py in w])
            ss = np.array([c.project(px, py, hint)[0] for px, py in w])
            off_each = [c.surface_at(a, b) != "road" for a, b in zip(ss, d)]
        else:
            off_each = [abs(v) > half for v in w]
        off = all(off_each)
        events = []
        if off and not self._off:
            if self._valid:
                events.append(TimingEvent("off_course", self._t_now, self._lap_no, None, None,
                                          f"lap {self._lap_no}: all four wheels off the road, lap invalid"))
            else:
                events.append(TimingEvent("off_course", self._t_now, self._lap_no, None, None,
                                          f"lap {self._lap_no}: off the road again"))
            self._valid = False
        elif not off and self._off:
            events.append(TimingEvent("back_on_course", self._t_now, self._lap_no))
        self._off = off
        return events
