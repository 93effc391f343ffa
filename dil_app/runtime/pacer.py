"""The real-time pacer: the only code in dil-app that reads a clock.

Absolute deadlines (python-can's ``broadcastmanager`` idea, STYLE.md 4): model step ``k`` of a
run simulates ``[k dt, (k + 1) dt]`` and is *due* at wall time ``t0 + (k + 1) dt``. The loop
runs the physics in blocks of ``n`` steps; a block starting at step ``k`` is *released* at
``t0 + k dt`` (the pacer sleeps until then, so the simulation never runs ahead of the wall by
more than one block) and, when its physics is done, the pacer compares the finish time with
every step's deadline: a step is **late** when the block finished more than ``tolerance``
after the step was due; its lateness is ``finish - due``. Nothing is re-based: a loop that
fell behind stays measured against the original ``t0``, runs its blocks back to back
(no sleeping) and every step it runs late is counted, until it has caught up. With
``drop_late`` a loop more than ``max_behind`` behind skips the schedule forward instead,
and counts every skipped step as **missed** (never silently). The one exception is a new
run (:meth:`Pacer.rebase`): after a pause, or when the car is put back on the start line for
the next lap (each autocross lap is a standing start), no step is due until the run is set
up, so its schedule starts then; those gaps are counted apart (``rebases``, ``longest_gap``).

Sleeping is hybrid: ``time.sleep`` until ``spin`` before the release, then a spin on
``perf_counter``, because ``time.sleep`` overshoots by 50-100 us on an idle Linux box and by
more under load. The spin costs CPU (0.5 ms of each 2 ms block is 25 % of a core); since a
block released up to ~0.8 ms late still finishes before its first step is due, 0.2 ms of
spin is enough with real-time scheduling (``WallClock(spin=...)`` to change it). CPU use is the process CPU time over wall time (of one core).

Real-time scheduling: a paced loop on a machine with other work (this one has 2 cores and
runs parameter sweeps and test suites) is woken late by the ordinary scheduler, by tens of
ms under a load of 7 (measured: 14 % of the steps late, worst 74 ms, in 10 s). The pacer
therefore asks the kernel for ``SCHED_FIFO`` (priority 10) for the loop's thread while it
runs (measured under the same load: 0.2 % late, worst 6 ms) and gives the old policy back
on :meth:`Pacer.close`. The adapters' Python threads (viser's server, the recorder's MDF
writer) share the GIL with the loop: CPython hands it over only every ``switch interval``
(5 ms by default), so the pacer sets it to 0.5 ms while it runs. Where that is not allowed (not root, no CAP_SYS_NICE) it says so in
``realtime`` and runs at normal priority. The loop sleeps ~90 % of each block, and the
kernel's RT throttling (95 %) keeps the rest of the system alive in any case; the viewer's
and the recorder's threads would be preempted by the other processes while holding the GIL
and so keep the loop waiting for it (priority inversion: measured 180 ms stalls with the
viewer's publish in a thread of normal priority); the pacer therefore puts every other
thread of the process at ``SCHED_FIFO`` one below the loop (it rescans once a second for
new ones): the loop still preempts them, nobody else does.

Every one of those requests is ``SCHED_FIFO | SCHED_RESET_ON_FORK``
(:func:`dil_app.proc.fifo_policy`): a process started from the loop's process while it runs
(the viewer's Chromium, a shell, a worker) starts at ``SCHED_OTHER``, never at the loop's
priority (issue 15: a Chromium started by the browser test ran at ``SCHED_FIFO 10`` for
10-20 minutes at full CPU). The kernel resets threads created by a raised thread as well,
so a thread started while the loop runs is at normal priority until the next rescan raises
it (at most a second: :meth:`Pacer.cpu_percent`).

Other systems: the request goes through :func:`dil_app.proc.host` (``Pacer(host=...)`` forces
one), which gives the equivalent where there is one: on Windows ``HIGH_PRIORITY_CLASS`` with
the loop's thread at ``THREAD_PRIORITY_TIME_CRITICAL``, and a 1 ms system timer
(``timeBeginPeriod(1)``) for the run (Python 3.10's ``time.sleep`` otherwise wakes on the
15.6 ms tick; 3.11 sleeps on a high-resolution timer, asked anyway as 3.10 is supported);
on macOS normal priority. Where the raised priority is refused or absent, ``notice`` is the
one line the application shows the driver ("real-time priority not available on this OS:
late steps likely (...)").

Unpaced runs use :class:`Unpaced`: the same calls, no sleeping and nothing counted late, so
the headless loop is the paced loop without its pacer (ARCHITECTURE.md, one loop).

Clocks are injected (:class:`WallClock` for the real thing, :class:`FakeClock` in tests), so
lateness accounting can be checked exactly.
"""

from __future__ import annotations

import bisect
import math
import sys
import time
from dataclasses import dataclass
from typing import Protocol

from dil_app import proc


class Clock(Protocol):
    """What the pacer reads of time: wall time, process CPU time, and a sleep to a wall time."""

    def now(self) -> float:
        """Monotonic wall time [s]."""
        ...

    def cpu(self) -> float:
        """Process CPU time [s]."""
        ...

    def sleep_until(self, t: float) -> None:
        """Return at (not before) wall time ``t`` [s]."""
        ...


class WallClock:
    """``perf_counter`` with a hybrid sleep: ``time.sleep`` to ``spin`` before, then spin."""

    real = True  # the pacer may ask for real-time scheduling for it

    def __init__(self, spin: float = 0.0002):
        self.spin = float(spin)  # [s] spin this long before a release (time.sleep overshoot)

    def now(self) -> float:
        """Return the monotonic wall time [s] (``time.perf_counter``)."""
        return time.perf_counter()

    def cpu(self) -> float:
        """Return the process CPU time [s]."""
        return time.process_time()

    def sleep_until(self, t: float) -> None:
        """Return at (not before) wall time ``t`` [s]: ``time.sleep`` until ``spin`` before it, then spin."""
        pc = time.perf_counter
        remaining = t - pc()
        if remaining > self.spin:
            time.sleep(remaining - self.spin)
        while pc() < t:
            pass


class FakeClock:
    """A clock tests drive: ``advance`` is work done, ``sleep_until`` jumps to the time."""

    def __init__(self, t: float = 0.0, cpu_share: float = 1.0):
        self.t = float(t)
        self.cpu_s = 0.0
        self.cpu_share = cpu_share  # fraction of advanced time counted as CPU

    def now(self) -> float:
        """Return the fake wall time [s]."""
        return self.t

    def cpu(self) -> float:
        """Return the fake process CPU time [s]."""
        return self.cpu_s

    def advance(self, dt: float) -> None:
        """Time spent working (a block's physics, an observer's stall)."""
        self.t += dt
        self.cpu_s += dt * self.cpu_share

    def sleep(self, dt: float) -> None:
        """Time spent blocked (counts no CPU): what a stalling observer's ``time.sleep`` does."""
        self.t += dt

    def sleep_until(self, t: float) -> None:
        """Jump to wall time ``t`` [s] (no CPU counted); never goes back."""
        self.t = max(self.t, t)


STALL_LOG = 5000  # stalls kept in the log (each: when, how late, how many steps)
LATE_BANDS_MS = (0.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)  # [ms] lower edges of the lateness bands


def _band(i: int) -> str:
    lo = LATE_BANDS_MS[i]
    return f"> {lo:g} ms" if i + 1 == len(LATE_BANDS_MS) else (
        f"tolerance-{LATE_BANDS_MS[i + 1]:g} ms" if i == 0 else f"{lo:g}-{LATE_BANDS_MS[i + 1]:g} ms")


@dataclass(frozen=True)
class PacerFigures:
    """What the pacer counted so far (a snapshot)."""

    wall_s: float  # [s] since start
    steps: int  # model steps run
    late_steps: int  # steps finished more than ``tolerance`` after they were due
    missed_steps: int  # steps the schedule skipped (drop_late)
    worst_late_ms: float  # [ms] worst lateness (finish - due) of any step, >= 0
    cpu_percent: float  # [%] of one core since start
    sleep_s: float  # [s] spent waiting for releases (the slack)
    paced: bool
    realtime: str = ""  # the scheduling the loop ran with ("SCHED_FIFO 10", "normal: ...")
    worst_at_s: float = 0.0  # [s] schedule time (step x dt) of the worst step
    stall_log: tuple[tuple[float, float, int], ...] = ()  # (start [s], worst lateness [ms], late steps) of the first stalls
    stalls: int = 0  # late episodes: runs of consecutive late blocks (one stall makes many late steps)
    late_histogram: tuple[tuple[str, int], ...] = ()  # late steps by lateness band ("1-2 ms", ...)
    rebases: int = 0  # runs whose schedule started afresh (after a pause, a new lap from the line)
    longest_gap_ms: float = 0.0  # [ms] the longest such gap past the old schedule (no step was due)


class Pacer:
    """Paces blocks of model steps against absolute deadlines ``t0 + (k + 1) dt``.

    Call :meth:`start` once, then for each block :meth:`release` (wait until it may run) and
    :meth:`finished` (account its steps' lateness) around the physics.
    """

    paced = True

    def __init__(self, dt: float = 0.001, *, clock: Clock | None = None, tolerance: float = 0.001,
                 max_behind: float = 0.050, drop_late: bool = False, realtime: bool = True,
                 rt_priority: int = 10, host: proc.Host | None = None):
        if dt <= 0.0:
            raise ValueError("pacer: dt must be > 0")
        self.dt = float(dt)  # [s] model step
        self.clock = clock if clock is not None else WallClock()
        self.tolerance = float(tolerance)  # [s] a step finished later than due + this is late
        self.max_behind = float(max_behind)  # [s] drop_late skips when this far behind
        self.drop_late = bool(drop_late)
        self.want_realtime = bool(realtime) and getattr(self.clock, "real", False)
        self.rt_priority = int(rt_priority)
        self.realtime = "normal"
        self.notice = ""  # one line for the user when the raised priority was not granted
        self.realtime_granted = False  # the OS raised the loop (SCHED_FIFO, HIGH_PRIORITY_CLASS) when it started
        self._host = host if host is not None else proc.host()  # the OS's facilities (tests force one)
        self._priority: proc.Priority | None = None
        self._timer: proc.TimerResolution | None = None
        self._old_switch: float | None = None
        self.t0 = math.nan
        self.t_start = math.nan  # wall time of start(): what wall_s and cpu_percent count from
        self.cpu0 = 0.0
        self.rebases = 0  # new runs whose schedule started afresh (pauses, the car back on the line)
        self.longest_gap = 0.0  # [s] the longest of those gaps past the old schedule (not lateness)
        self.offset = 0  # steps skipped so far: step k is due at t0 + (k + offset + 1) dt
        self.steps = 0
        self.late_steps = 0
        self.missed_steps = 0
        self.worst_late = 0.0  # [s]
        self.worst_at = 0
        self.stall_log: list[list[float]] = []  # [start (schedule time) [s], worst lateness [ms], late steps] per stall
        self._hist = [0] * len(LATE_BANDS_MS)  # late steps per lateness band
        self.stalls = 0
        self._was_late = False
        self.sleep_s = 0.0
        # the last second, for live figures
        self._win_t = 0.0
        self._win_cpu = 0.0
        self._cpu_percent = 0.0

    def start(self, first_step: int = 0) -> None:
        """Start the schedule: step ``first_step`` is released now."""
        if self.want_realtime and self._priority is None:
            self._enter_realtime()
        now = self.clock.now()
        self.t0 = now - first_step * self.dt
        self.t_start = now
        self.cpu0 = self.clock.cpu()
        self._win_t, self._win_cpu = now, self.cpu0

    def rebase(self, k: int) -> None:
        """A new run begins with step ``k`` (after a pause, or the car put back on the start line):
        its schedule starts now. No step was due in between, so the gap is not lateness; it is
        counted apart (``rebases``, ``longest_gap``: how far past step ``k``'s old release the
        work between the runs went). Wall time and CPU still count from :meth:`start`."""
        if math.isnan(self.t0):
            return  # not started yet: start() will begin the schedule
        now = self.clock.now()
        gap = now - self.release_time(k)
        self.rebases += 1
        if gap > self.longest_gap:
            self.longest_gap = gap
        self.t0 = now - (k + self.offset) * self.dt
        self._was_late = False

    def now(self) -> float:
        """Return the clock's wall time [s]."""
        return self.clock.now()

    def _enter_realtime(self) -> None:
        self._old_switch = sys.getswitchinterval()
        sys.setswitchinterval(0.0005)  # [s] the GIL comes back to the loop within 0.5 ms
        self._timer = self._host.fine_timer()  # Windows: a 1 ms tick for time.sleep; elsewhere nothing to do
        self._priority = self._host.realtime(self.rt_priority)  # see dil_app.proc: the equivalent per OS
        self.realtime = self._priority.text
        self.notice = self._priority.notice
        self.realtime_granted = self._priority.granted

    def close(self) -> None:
        """Give back the scheduling (and the timer resolution) the thread had before :meth:`start`."""
        if self._priority is not None:
            self._priority.close()
            self._priority = None
        if self._timer is not None:
            self._timer.close()
            self._timer = None
        if self._old_switch is not None:
            sys.setswitchinterval(self._old_switch)
            self._old_switch = None

    def release_time(self, k: int) -> float:
        """Wall time [s] at which the block starting at model step ``k`` may run."""
        return self.t0 + (k + self.offset) * self.dt

    def behind(self, k: int) -> float:
        """How far [s] the wall is past the release of step ``k`` (< 0: slack left)."""
        return self.clock.now() - self.release_time(k)

    def release(self, k: int) -> None:
        """Wait until the block starting at step ``k`` is due to run (return at once if late)."""
        if math.isnan(self.t0):
            self.start(k)
        now = self.clock.now()
        due = self.release_time(k)
        if now < due:
            self.clock.sleep_until(due)
            self.sleep_s += self.clock.now() - now
        elif self.drop_late and now - due > self.max_behind:
            # skip the schedule forward to now; every skipped step counted as missed
            skip = int((now - due) / self.dt + 1e-6)  # whole steps (the 1e-6 absorbs float error)
            self.offset += skip
            self.missed_steps += skip

    def finished(self, k: int, n: int) -> int:
        """Account the ``n`` steps ``k .. k+n-1`` whose block just finished; returns how many were late."""
        now = self.clock.now()
        late = 0
        base = now - self.t0 - (k + self.offset + 1) * self.dt  # lateness of step k
        if base > self.worst_late:
            self.worst_late = base  # the block's first step is its latest
            self.worst_at = k
        for j in range(n):
            lateness = base - j * self.dt
            if lateness > self.tolerance:
                late += 1
                self._hist[bisect.bisect_right(LATE_BANDS_MS, 1000.0 * lateness) - 1] += 1
        if late:
            if not self._was_late:
                self.stalls += 1
                if len(self.stall_log) < STALL_LOG:
                    self.stall_log.append([k * self.dt, 1000.0 * base, late])
            elif self.stalls <= STALL_LOG:  # this stall is the last one logged
                rec = self.stall_log[-1]
                rec[1] = max(rec[1], 1000.0 * base)
                rec[2] += late
        self._was_late = late > 0
        self.steps += n
        self.late_steps += late
        return late

    def cpu_percent(self) -> float:
        """[%] of one core over the last window (call about once a second)."""
        if self._priority is not None:
            self._priority.rescan()  # threads started since (a recorder's writer, a browser's session)
        now, cpu = self.clock.now(), self.clock.cpu()
        if now - self._win_t > 0.0:
            self._cpu_percent = 100.0 * (cpu - self._win_cpu) / (now - self._win_t)
        self._win_t, self._win_cpu = now, cpu
        return self._cpu_percent

    def figures(self) -> PacerFigures:
        """Return a snapshot of what the pacer counted so far."""
        now = self.clock.now()
        wall = now - self.t_start if not math.isnan(self.t_start) else 0.0
        cpu = 100.0 * (self.clock.cpu() - self.cpu0) / wall if wall > 0 else 0.0
        return PacerFigures(wall_s=wall, steps=self.steps, late_steps=self.late_steps,
                            missed_steps=self.missed_steps, worst_late_ms=1000.0 * self.worst_late,
                            cpu_percent=cpu, sleep_s=self.sleep_s, paced=self.paced,
                            realtime=self.realtime if self.paced else "unpaced", worst_at_s=self.worst_at * self.dt,
                            stall_log=tuple(tuple(r) for r in self.stall_log), stalls=self.stalls,
                            late_histogram=tuple((_band(i), c) for i, c in enumerate(self._hist) if c),
                            rebases=self.rebases, longest_gap_ms=1000.0 * max(self.longest_gap, 0.0))


class Unpaced(Pacer):
    """The same calls as :class:`Pacer`: no waiting, nothing late (headless, ``--unpaced``).

    Never real-time scheduling: an unpaced run has no deadline to keep, and at SCHED_FIFO a
    headless session (or a study's worker) would starve everything else on the machine, and
    hand the policy to any process it starts.
    """

    paced = False

    def __init__(self, dt: float = 0.001, **kw):
        kw["realtime"] = False
        super().__init__(dt, **kw)

    def release(self, k: int) -> None:
        """Start the run at step ``k`` if not started; never wait."""
        if math.isnan(self.t0):
            self.start(k)

    def behind(self, k: int) -> float:
        """Return -1 [s]: always slack, so observers are never deferred."""
        return -1.0  # always slack: observers never deferred

    def rebase(self, k: int) -> None:
        """Count a new run; nothing is scheduled, so there is no gap to measure."""
        self.rebases += 1  # nothing is scheduled, so there is no gap to measure

    def finished(self, k: int, n: int) -> int:
        """Count the ``n`` steps of the finished block; return 0 (none is ever late)."""
        self.steps += n
        return 0
