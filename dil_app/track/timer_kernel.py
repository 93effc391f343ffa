"""The lap timer's update, compiled: :meth:`LapTimer.update` on flat arrays, for the compiled
block loop (:mod:`dil_app.runtime.fastloop`).

:class:`~dil_app.track.timing.LapTimer` stays the reference implementation. :func:`pack` reads
a timer into the arrays below and :func:`unpack` writes them back (finished laps become its
:class:`~dil_app.track.timing.LapRecord` objects), so a lap can be timed by either, block by
block. The kernel takes the call the loop makes: the four wheels' lateral offsets and the
car's reference point and yaw (``d_wheels`` of shape (4,) with ``x, y, heading`` given); the
arithmetic is the Python code's, in its order (line crossings interpolated, sectors as
differences of the splits, the cone footprint test, all wheels off the road).

Arrays (float64 unless said; indices are the named constants of this module):

* ``TP`` constants (``TP_*``): the timer's footprint and penalties, the course's lines;
  ``sectors`` the split distances [m];
* ``TS`` the state (``TS_*``), one slot per :class:`LapTimer` attribute; ``splits`` the
  current lap's split times [s] (``TS_NSPLITS`` of them); ``cones_lap`` (uint8, one per cone)
  the cones hit this lap, ``TS_NCONES`` of them;
* ``cones`` (n, 2) cone positions [m], ``cone_s`` their distances along the course sorted,
  ``cone_order`` (int64) the cone index of each sorted entry;
* ``recs`` (R, REC_SIZE) the laps finished (``REC_*``), ``rec_sectors`` (R, nsectors + 1)
  their sector durations, ``TS_NRECS`` rows used;
* ``ev`` (E, EV_SIZE) the events (``EV_*``, kinds ``K_*``), ``TS_NEV`` rows used; an update
  writes at most ``EV_PER_UPDATE`` rows (the caller keeps that much room).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from dil_app.pyfloat import pymax
from dil_app.track.timing import LapRecord, LapTimer, TimingEvent

# --- TP: constants
TP_HALF_WIDTH = 0  # [m] half the footprint's width (track / 2 + tire width / 2)
TP_FRONT = 1  # [m] footprint ahead of the reference point
TP_REAR = 2  # [m] behind it
TP_CONE_RADIUS2 = 3  # [m^2] cone radius squared (computed in Python, as LapTimer does)
TP_CONE_PENALTY = 4  # [s] per cone
TP_REACH = 5  # [m] LapTimer._reach
TP_REACH2 = 6  # [m^2] its square (computed in Python)
TP_CLOSED = 7  # 0/1
TP_LENGTH = 8  # [m] course length
TP_START_S = 9  # [m] start line
TP_FINISH_S = 10  # [m] finish line
TP_ROAD_WIDTH = 11  # [m]
TP_NSECTORS = 12  # [-] split lines
TP_SIZE = 13

# --- TS: state (LapTimer's attributes)
TS_HAS_PREV = 0  # 0/1: _t_prev / _s_prev are set (not None)
TS_T_PREV = 1  # [s]
TS_S_PREV = 2  # [m] unwrapped on a closed course
TS_T_NOW = 3  # [s]
TS_RUNNING = 4  # 0/1
TS_DONE = 5  # 0/1: an open course's run is over
TS_T_START = 6  # [s]
TS_LAP_NO = 7  # [-]
TS_NEXT_SECTOR = 8  # [-]
TS_NSPLITS = 9  # [-] entries of ``splits``
TS_NCONES = 10  # [-] cones hit this lap
TS_VALID = 11  # 0/1
TS_OFF = 12  # 0/1: all wheels off the road at the last update
TS_NRECS = 13  # [-] rows of ``recs`` written
TS_NEV = 14  # [-] rows of ``ev`` written
TS_SIZE = 15

# --- recs: laps finished
REC_NUMBER = 0
REC_TIME = 1  # [s] line to line
REC_PENALTY = 2  # [s]
REC_VALID = 3  # 0/1
REC_CONES = 4  # [-]
REC_TOTAL = 5  # [s] time + penalty
REC_NSECTORS = 6  # [-] sector durations in its row of rec_sectors (fewer than all: a split missed)
REC_SIZE = 7

# --- ev: events
EV_KIND = 0  # K_*
EV_T = 1  # [s]
EV_LAP = 2  # [-]
EV_VALUE = 3  # lap time with penalty, split [s], penalty [s]; nan: none
EV_INDEX = 4  # sector or cone index; -1: none
EV_AUX = 5  # sector: the previous split [s]; off course: 1 if the lap was valid before
EV_SIZE = 6
K_LAP_STARTED, K_SECTOR, K_LAP_FINISHED, K_CONE_HIT, K_OFF_COURSE, K_BACK_ON_COURSE = range(6)
KINDS = ("lap_started", "sector", "lap_finished", "cone_hit", "off_course", "back_on_course")

# line kinds of _lines_between
_LINE_START, _LINE_SECTOR, _LINE_FINISH = 0, 1, 2
MAX_LINES = 64  # line crossings one update can hold (a block moves well under a lap)
EV_PER_UPDATE = 2 * MAX_LINES + 4  # room an update needs: lines (a closed course's line: 2) + cones + off/on


@njit(cache=True)
def _event(ev, TS, kind, t, lap, value, index, aux):
    n = int(TS[TS_NEV])
    if n < ev.shape[0]:
        ev[n, EV_KIND] = kind
        ev[n, EV_T] = t
        ev[n, EV_LAP] = lap
        ev[n, EV_VALUE] = value
        ev[n, EV_INDEX] = index
        ev[n, EV_AUX] = aux
        TS[TS_NEV] = n + 1


@njit(cache=True)
def _start(TS, cones_lap, ev, tc):
    TS[TS_RUNNING] = 1.0
    TS[TS_LAP_NO] += 1.0
    TS[TS_T_START] = tc
    TS[TS_NEXT_SECTOR] = 0.0
    TS[TS_NSPLITS] = 0.0
    cones_lap[:] = 0
    TS[TS_NCONES] = 0.0
    TS[TS_VALID] = 0.0 if TS[TS_OFF] > 0.5 else 1.0
    _event(ev, TS, K_LAP_STARTED, tc, TS[TS_LAP_NO], math.nan, -1.0, 0.0)


@njit(cache=True)
def _finish(TP, TS, splits, recs, rec_sectors, ev, tc):
    time = tc - TS[TS_T_START]
    ns = int(TS[TS_NSPLITS])
    r = int(TS[TS_NRECS])
    prev = 0.0
    for k in range(ns + 1):
        mark = splits[k] if k < ns else time
        if r < recs.shape[0] and k < rec_sectors.shape[1]:
            rec_sectors[r, k] = mark - prev
        prev = mark
    if ns != int(TP[TP_NSECTORS]):
        TS[TS_VALID] = 0.0
    penalty = TP[TP_CONE_PENALTY] * int(TS[TS_NCONES])
    if r < recs.shape[0]:
        recs[r, REC_NUMBER] = TS[TS_LAP_NO]
        recs[r, REC_TIME] = time
        recs[r, REC_PENALTY] = penalty
        recs[r, REC_VALID] = TS[TS_VALID]
        recs[r, REC_CONES] = TS[TS_NCONES]
        recs[r, REC_TOTAL] = time + penalty
        recs[r, REC_NSECTORS] = min(ns + 1, rec_sectors.shape[1])
        TS[TS_NRECS] = r + 1
    TS[TS_RUNNING] = 0.0
    if TP[TP_CLOSED] < 0.5:
        TS[TS_DONE] = 1.0
    _event(ev, TS, K_LAP_FINISHED, tc, TS[TS_LAP_NO], time + penalty, -1.0, 0.0)


@njit(cache=True)
def _lines_between(TP, sectors, s0, s1, pos, kind, idx):
    """LapTimer._lines_between into (pos, kind, idx); returns how many, in the order the car
    meets them (a finish before anything else at the same distance, else in list order)."""
    if s1 <= s0:
        return 0
    nsec = sectors.shape[0]
    n = 0
    closed = TP[TP_CLOSED] > 0.5
    for m in range(nsec + 2):
        if m == 0:
            v, kd, k = TP[TP_START_S], _LINE_START, 0
        elif m <= nsec:
            v, kd, k = sectors[m - 1], _LINE_SECTOR, m - 1
        else:
            if closed:
                break
            v, kd, k = TP[TP_FINISH_S], _LINE_FINISH, 0
        if closed:
            L = TP[TP_LENGTH]
            c = math.ceil((s0 - v) / L)
            p = v + c * L
            if p == s0:
                p += L
            while p <= s1 and n < MAX_LINES - 1:
                if kd == _LINE_START:  # on a closed course the line both finishes and starts
                    pos[n], kind[n], idx[n] = p, _LINE_FINISH, 0
                    pos[n + 1], kind[n + 1], idx[n + 1] = p, _LINE_START, 0
                    n += 2
                else:
                    pos[n], kind[n], idx[n] = p, kd, k
                    n += 1
                p += L
        elif s0 < v <= s1 and n < MAX_LINES:
            pos[n], kind[n], idx[n] = v, kd, k
            n += 1
    # stable insertion sort by (distance, not a finish): list.sort's order
    for a in range(1, n):
        pa, ka, ia = pos[a], kind[a], idx[a]
        fa = 0 if ka == _LINE_FINISH else 1
        b = a - 1
        while b >= 0 and (pos[b] > pa or (pos[b] == pa and (0 if kind[b] == _LINE_FINISH else 1) > fa)):
            pos[b + 1], kind[b + 1], idx[b + 1] = pos[b], kind[b], idx[b]
            b -= 1
        pos[b + 1], kind[b + 1], idx[b + 1] = pa, ka, ia
    return n


@njit(cache=True)
def _search(a, v, right):
    """bisect.bisect_left (right=False) / bisect_right (right=True) of sorted ``a``."""
    lo, hi = 0, a.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if (a[mid] <= v) if right else (a[mid] < v):
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def _check_cones(TP, TS, cones, cone_s, cone_order, cones_lap, ev, s, x, y, h):
    nc = cones.shape[0]
    if nc == 0:
        return
    if TP[TP_CLOSED] > 0.5:
        lo, hi = 0, nc
    else:  # only the cones within reach along the course
        w = 3.0 * TP[TP_REACH] + TP[TP_ROAD_WIDTH]
        lo = _search(cone_s, s - w, False)
        hi = _search(cone_s, s + w, True)
    reach2 = TP[TP_REACH2]
    front = TP[TP_FRONT]
    rear = TP[TP_REAR]
    half = TP[TP_HALF_WIDTH]
    have_trig = False
    ch = 0.0
    sh = 0.0
    for m in range(lo, hi):
        i = cone_order[m]
        dx = cones[i, 0] - x
        dy = cones[i, 1] - y
        if dx * dx + dy * dy > reach2 or cones_lap[i] != 0:
            continue
        if not have_trig:
            ch = math.cos(h)
            sh = math.sin(h)
            have_trig = True
        lon = dx * ch + dy * sh
        lat = -dx * sh + dy * ch
        ex = pymax(pymax(-rear - lon, 0.0), lon - front)  # max(-rear - lon, 0.0, lon - front)
        ey = pymax(abs(lat) - half, 0.0)
        if ex * ex + ey * ey <= TP[TP_CONE_RADIUS2]:
            cones_lap[i] = 1
            TS[TS_NCONES] += 1.0
            _event(ev, TS, K_CONE_HIT, TS[TS_T_NOW], TS[TS_LAP_NO], TP[TP_CONE_PENALTY], float(i), 0.0)


@njit(cache=True)
def _check_off(TS, ev, half, dw):
    off = True
    for i in range(4):
        if not abs(dw[i]) > half:
            off = False
    was = TS[TS_OFF] > 0.5
    if off and not was:
        _event(ev, TS, K_OFF_COURSE, TS[TS_T_NOW], TS[TS_LAP_NO], math.nan, -1.0, TS[TS_VALID])
        TS[TS_VALID] = 0.0
    elif not off and was:
        _event(ev, TS, K_BACK_ON_COURSE, TS[TS_T_NOW], TS[TS_LAP_NO], math.nan, -1.0, 0.0)
    TS[TS_OFF] = 1.0 if off else 0.0


@njit(cache=True)
def update(TP, sectors, cones, cone_s, cone_order, TS, splits, cones_lap, recs, rec_sectors, ev,
           t, s, dw, x, y, h, lines):
    """LapTimer.update(t, s, dw, x, y, h); ``lines`` is scratch: a tuple of (MAX_LINES,) arrays
    (float64 distances, int64 kinds, int64 indices). Returns True when a lap finished."""
    if TP[TP_CLOSED] > 0.5 and TS[TS_HAS_PREV] > 0.5:  # unwrap
        L = TP[TP_LENGTH]
        sp = TS[TS_S_PREV]
        base = sp - (sp % L)
        cand = base + (s % L)
        for k in (-L, 0.0, L):
            if abs(cand + k - sp) < L / 2:
                cand += k
                break
        s = cand
    had = TS[TS_HAS_PREV] > 0.5
    t_prev = TS[TS_T_PREV]
    s_prev = TS[TS_S_PREV]
    TS[TS_HAS_PREV] = 1.0
    TS[TS_T_PREV] = t
    TS[TS_S_PREV] = s
    TS[TS_T_NOW] = t
    if not had:
        return False
    finished = False
    pos, kind, idx = lines
    n = _lines_between(TP, sectors, s_prev, s, pos, kind, idx)
    for m in range(n):
        line = pos[m]
        tc = t if s == s_prev else t_prev + (line - s_prev) / (s - s_prev) * (t - t_prev)
        kd = kind[m]
        running = TS[TS_RUNNING] > 0.5
        if kd == _LINE_SECTOR and running and idx[m] == int(TS[TS_NEXT_SECTOR]):
            split = tc - TS[TS_T_START]
            ns = int(TS[TS_NSPLITS])
            prev = splits[ns - 1] if ns > 0 else 0.0
            if ns < splits.shape[0]:
                splits[ns] = split
                TS[TS_NSPLITS] = ns + 1
            TS[TS_NEXT_SECTOR] += 1.0
            _event(ev, TS, K_SECTOR, tc, TS[TS_LAP_NO], split, float(idx[m]), prev)
        elif kd == _LINE_FINISH and running:
            _finish(TP, TS, splits, recs, rec_sectors, ev, tc)
            finished = True
            if TP[TP_CLOSED] > 0.5:
                _start(TS, cones_lap, ev, tc)
        elif kd == _LINE_START and not running and TS[TS_DONE] < 0.5:
            _start(TS, cones_lap, ev, tc)
    if TS[TS_RUNNING] > 0.5:
        _check_cones(TP, TS, cones, cone_s, cone_order, cones_lap, ev, s, x, y, h)
        _check_off(TS, ev, TP[TP_ROAD_WIDTH] / 2, dw)
    return finished


@njit(cache=True)
def update_many(TP, sectors, cones, cone_s, cone_order, TS, splits, cones_lap, recs, rec_sectors, ev,
                t, s, dw, x, y, h):
    """:func:`update` over rows (t[k], s[k], dw[k], x[k], y[k], h[k]) (for tests and replays)."""
    lines = (np.empty(MAX_LINES), np.empty(MAX_LINES, np.int64), np.empty(MAX_LINES, np.int64))
    for k in range(t.shape[0]):
        update(TP, sectors, cones, cone_s, cone_order, TS, splits, cones_lap, recs, rec_sectors, ev,
               t[k], s[k], dw[k], x[k], y[k], h[k], lines)


def scratch_lines() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return fresh scratch arrays for the ``lines`` argument of :func:`update` (``MAX_LINES`` each)."""
    return np.empty(MAX_LINES), np.empty(MAX_LINES, np.int64), np.empty(MAX_LINES, np.int64)


# ---------------------------------------------------------------------------- Python side
def compatible(timer) -> bool:
    """The timer is a plain :class:`LapTimer` whose update is the reference one (not wrapped)."""
    return (type(timer) is LapTimer
            and getattr(LapTimer.update, "__qualname__", "") == "LapTimer.update"
            and "update" not in vars(timer))


def constants(timer: LapTimer) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(TP, sectors, cones, cone_s, cone_order) of a timer on its course."""
    c = timer.course
    TP = np.zeros(TP_SIZE)
    TP[TP_HALF_WIDTH] = timer.half_width
    TP[TP_FRONT] = timer.front
    TP[TP_REAR] = timer.rear
    TP[TP_CONE_RADIUS2] = timer.cone_radius ** 2  # Python's float power (libm pow), as _check_cones
    TP[TP_CONE_PENALTY] = timer.cone_penalty
    TP[TP_REACH] = timer._reach
    TP[TP_REACH2] = timer._reach ** 2
    TP[TP_CLOSED] = 1.0 if c.closed else 0.0
    TP[TP_LENGTH] = c.length
    TP[TP_START_S] = c.start_s
    TP[TP_FINISH_S] = c.finish_s
    TP[TP_ROAD_WIDTH] = c.road_width
    TP[TP_NSECTORS] = len(c.sectors)
    cones = np.ascontiguousarray(np.asarray(timer._cone_xy, dtype=float).reshape(-1, 2))
    cone_s = np.ascontiguousarray(timer._cone_s_list, dtype=float)
    order = np.ascontiguousarray(timer._cone_order_list, dtype=np.int64)
    return TP, np.ascontiguousarray(c.sectors, dtype=float), cones, cone_s, order


def pack(timer: LapTimer, max_recs: int = 4, max_events: int = 256) -> dict[str, np.ndarray]:
    """The timer's state as arrays (TS, splits, cones_lap, recs, rec_sectors, ev), counts at zero."""
    TS = np.zeros(TS_SIZE)
    TS[TS_HAS_PREV] = 0.0 if timer._s_prev is None else 1.0
    TS[TS_T_PREV] = 0.0 if timer._t_prev is None else timer._t_prev
    TS[TS_S_PREV] = 0.0 if timer._s_prev is None else timer._s_prev
    TS[TS_T_NOW] = timer._t_now
    TS[TS_RUNNING] = float(timer._running)
    TS[TS_DONE] = float(timer._done)
    TS[TS_T_START] = timer._t_start
    TS[TS_LAP_NO] = timer._lap_no
    TS[TS_NEXT_SECTOR] = timer._next_sector
    nsec = len(timer.course.sectors)
    splits = np.zeros(max(nsec, len(timer._splits)) + 1)
    splits[:len(timer._splits)] = timer._splits
    TS[TS_NSPLITS] = len(timer._splits)
    cones_lap = np.zeros(len(timer._cone_xy), np.uint8)
    cones_lap[list(timer._cones_lap)] = 1
    TS[TS_NCONES] = len(timer._cones_lap)
    TS[TS_VALID] = float(timer._valid)
    TS[TS_OFF] = float(timer._off)
    return {"TS": TS, "splits": splits, "cones_lap": cones_lap, "recs": np.zeros((max_recs, REC_SIZE)),
            "rec_sectors": np.zeros((max_recs, nsec + 1)), "ev": np.zeros((max_events, EV_SIZE))}


def unpack(timer: LapTimer, a: dict[str, np.ndarray]) -> list[TimingEvent]:
    """Write the arrays back into ``timer`` (finished laps appended to ``timer.laps``); returns
    the events written, as the TimingEvents LapTimer.update would have returned."""
    TS = a["TS"]
    has = TS[TS_HAS_PREV] > 0.5
    timer._t_prev = float(TS[TS_T_PREV]) if has else None
    timer._s_prev = float(TS[TS_S_PREV]) if has else None
    timer._t_now = float(TS[TS_T_NOW])
    timer._running = bool(TS[TS_RUNNING] > 0.5)
    timer._done = bool(TS[TS_DONE] > 0.5)
    timer._t_start = float(TS[TS_T_START])
    timer._lap_no = int(TS[TS_LAP_NO])
    timer._next_sector = int(TS[TS_NEXT_SECTOR])
    timer._splits = [float(v) for v in a["splits"][:int(TS[TS_NSPLITS])]]
    timer._cones_lap = {int(i) for i in np.nonzero(a["cones_lap"])[0]}
    timer._valid = bool(TS[TS_VALID] > 0.5)
    timer._off = bool(TS[TS_OFF] > 0.5)
    recs, secs = a["recs"], a["rec_sectors"]
    for r in range(int(TS[TS_NRECS])):
        timer.laps.append(LapRecord(int(recs[r, REC_NUMBER]), float(recs[r, REC_TIME]), float(recs[r, REC_PENALTY]),
                                    tuple(float(v) for v in secs[r, :int(recs[r, REC_NSECTORS])]), bool(recs[r, REC_VALID] > 0.5),
                                    int(recs[r, REC_CONES]), float(recs[r, REC_TOTAL])))
    return events(timer, a["ev"][:int(TS[TS_NEV])], recs[:int(TS[TS_NRECS])])


def events(timer: LapTimer, ev: np.ndarray, recs: np.ndarray) -> list[TimingEvent]:
    """The event rows as :class:`TimingEvent` objects, with LapTimer's messages."""
    out = []
    r = 0
    for row in ev:
        kind = int(row[EV_KIND])
        t, lap = float(row[EV_T]), int(row[EV_LAP])
        if kind == K_LAP_STARTED:
            out.append(TimingEvent("lap_started", t, lap, None, None, f"lap {lap} started"))
        elif kind == K_SECTOR:
            idx, split, prev = int(row[EV_INDEX]), float(row[EV_VALUE]), float(row[EV_AUX])
            out.append(TimingEvent("sector", t, lap, split, idx,
                                   f"sector {idx + 1}: {split - prev:.3f} s (split {split:.3f} s)"))
        elif kind == K_LAP_FINISHED:
            rec = recs[r]
            r += 1
            time, penalty, total = float(rec[REC_TIME]), float(rec[REC_PENALTY]), float(rec[REC_TOTAL])
            msg = f"lap {lap}: {time:.3f} s"
            if penalty:
                msg += f" + {penalty:.0f} s ({int(rec[REC_CONES])} cones) = {total:.3f} s"
            if not rec[REC_VALID] > 0.5:
                msg += " (invalid: off course)"
            out.append(TimingEvent("lap_finished", t, lap, total, None, msg))
        elif kind == K_CONE_HIT:
            i, pen = int(row[EV_INDEX]), float(row[EV_VALUE])
            out.append(TimingEvent("cone_hit", t, lap, pen, i, f"cone {i} hit: +{pen:.0f} s"))
        elif kind == K_OFF_COURSE:
            msg = (f"lap {lap}: all four wheels off the road, lap invalid" if row[EV_AUX] > 0.5
                   else f"lap {lap}: off the road again")
            out.append(TimingEvent("off_course", t, lap, None, None, msg))
        else:
            out.append(TimingEvent("back_on_course", t, lap))
    return out
