"""The one simulation loop: driver -> ECU -> vehicle -> observers, paced or not.

One *block* is ``block`` model steps of 1 ms (10 when the autopilot drives headless, 2 when
a person drives: the devices are polled every block). Each block:

1. the driver (a :class:`Driver`: autopilot, person, replay, script) reads the last output
   row and gives steering-wheel angle, throttle, brake, clutch and gear;
2. every ``ecu_steps`` steps (10 ms) the coupling source (fixed command, the ECU, a menu
   entry) ticks with the output rows of the period just run and gives the command for each
   step of the next period (:func:`~dil_app.vehicle.coupling_source.coupling_inputs`);
3. the surface under each tire is looked up, the inputs are held over the block's steps and
   ``car.run`` runs them (compiled);
4. the pacer accounts the block's lateness (paced runs only; :mod:`dil_app.runtime.pacer`);
5. the lap timer reads the new row, the recorder gets the block, and the observers run at
   their own periods reading the loop as a snapshot. Every observer call is timed; the
   *slack* observers (viewer, sound, force feedback) run only while the loop is not behind
   its schedule, so they can never make the physics late (they are deferred and counted).

Between blocks the loop applies the :mod:`~dil_app.runtime.live` commands: controller switch
(live: the new coupling source powers up at the current car state; the commands already in
flight to the coupling keep arriving for their transport delay; the Haldex's own state is
part of the car state and carries over untouched), gains, reset to the track, pause,
keyboard driving and shifts.

The loop calls every method of its driver (:class:`~dil_app.driver.base.Driver`) and of its
coupling source (:class:`~dil_app.vehicle.coupling_source.CouplingSource`) without asking what
they have: their base classes give the defaults.

Headless, when everything in the loop is built in (the autopilot, a fixed coupling command or
the ECU on its compiled tick, no pacer, no observers; a recorder is fed after each call),
:meth:`Loop.run_blocks` runs many blocks in one compiled call (:mod:`dil_app.runtime.fastloop`), bit for bit what ``tick`` does;
``loop.path`` says which path the next blocks take, ``tick`` stays the reference.

Laps. :meth:`Loop.begin_lap` starts a *standing* lap: the car at rest on the start line, a new
run (the driver reset, the coupling source / ECU powered up, a new lap timer, the car's time
from 0). On a closed course a lap can also be *flying* (:meth:`Loop.continue_lap`, what
``learning_session`` does after a finished lap): the car has crossed the line and the next lap
goes on from the same state, nothing reset but the lap's own bookkeeping (the rows kept,
off-road time, largest slip, the driver's observations): the car state, the driver's hands,
feet and gear, the coupling source (no power-up: its commands in flight keep arriving) and the
lap timer, which started the new lap at the crossing it interpolated, so a flying lap is timed
line to line. The car's time (``S_TIME``, the output rows' time, ``S_STEP``) *continues*
across a flying start: the ECU's clock, its transport delay and its filters run on the car's
time and must never see it go backwards (the ECU refuses a tick earlier than its last), and a
flying lap is one stretch of driving, not a new run; its recording starts at that time
(``t_start`` in its summary) from the state the car was in (``initial_state``), which ``dil
replay`` starts from.

``drive_lap`` and ``learning_session`` (:mod:`dil_app.runtime.session`) are this loop,
unpaced, with the autopilot; ``dil drive`` is this loop behind a :class:`~dil_app.runtime.pacer.Pacer`
with the devices, the viewer and the sound as observers (:class:`~dil_app.runtime.app.LiveApp`,
driven by :class:`~dil_app.driver.live.LiveDriver`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from dil_app.driver.base import Driver
from dil_app.errors import SimulationError
from dil_app.runtime.live import KeyDrive, LapClock, LoopStats, Pause, Reset, Shift, UiCommand
from dil_app.runtime.pacer import Pacer, Unpaced
from dil_app.track.timing import LapTimer
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import CouplingSource, coupling_inputs
from dil_app.vehicle.pack import Car

SPIN_BETA = 1.2  # [rad] body slip that, below SPIN_SPEED, ends a run as "spun" (autopilot sessions)
SPIN_SPEED = 3.0  # [m/s]
STOP_POLL_BLOCKS = 1000  # [blocks] between two asks of run_lap's stop: 10 s simulated headless, ~40 ms wall; one compiled call (fastloop.CHUNK_BLOCKS) each, as without a stop (200 blocks made the packing around each call cost ~5 % of a session)


class Observer(Protocol):
    """Reads the loop (a snapshot between blocks) every ``every`` model steps.

    ``slack`` observers (viewer, sound, force feedback) are deferred while the loop is behind
    its schedule; the others (timer, recorder, stats) always run.
    """

    name: str
    every: int
    slack: bool

    def __call__(self, loop: Loop) -> None:
        """Read the loop (a snapshot between blocks)."""
        ...


@dataclass
class LapResult:
    """One lap (a standing start from the start line, or flying: line to line) as the loop closed it."""

    number: int
    time: float  # [s] nan if not finished
    penalty: float  # [s] cones
    valid: bool
    finished: bool
    sectors: tuple[float, ...]
    cones: int
    off_road_s: float  # [s] time with any wheel off the road
    max_beta: float  # [rad]
    reason: str = ""
    outputs: np.ndarray | None = field(default=None, repr=False)
    ecu: np.ndarray | None = field(default=None, repr=False)  # ECU signals per tick (ecu.SIGNALS)
    driver: str = ""  # who drove it ("autopilot", "wheel: ...", "keyboard", "mixed")
    controller: str = ""  # the coupling source's name at the lap's end
    launch: str = "standing"  # "standing" (from rest on the start line) or "flying" (Loop.continue_lap)

    @property
    def total(self) -> float:
        """[s] Lap time with the cones' penalty."""
        return self.time + self.penalty

    def summary(self) -> dict[str, Any]:
        """Scalar fields (for the recorder, laps.csv, stats)."""
        return {"number": self.number, "time": self.time, "penalty": self.penalty, "total": self.total,
                "valid": self.valid, "finished": self.finished, "sectors": list(self.sectors),
                "cones": self.cones, "off_road_s": self.off_road_s, "max_beta": self.max_beta,
                "reason": self.reason, "driver": self.driver, "controller": self.controller}


@dataclass
class ObserverTiming:
    """Cost of one observer's calls [s], and how often it was deferred for lack of slack."""

    calls: int = 0
    total: float = 0.0
    worst: float = 0.0
    deferred: int = 0


class Loop:
    """One car on one course with one driver and one coupling source; see the module doc.

    Args:
        car: The compiled car.
        course: The course driven (its start pose, surface and timing lines).
        driver: Who drives.
        coupling: Where the Haldex command comes from.
        block: Model steps per block (the driver's period).
        ecu_steps: Model steps per coupling-source period (a whole number of blocks).
        pacer: Real-time pacing; None: unpaced.
        recorder: Gets every block and ECU tick (a :class:`~dil_app.record.recorder.Recorder`), or None.
        observers: Called between blocks at their own periods.
        keep_rows: Keep each lap's output rows, one per coupling period (and the ECU's), in its result.
        stop_spun: End a lap when the car spins (slow and sideways).
        coupling_name: The coupling source's name for the lap results and the recorder.
    """

    def __init__(self, car: Car, course, driver: Driver, coupling: CouplingSource, *, block: int = 10,
                 ecu_steps: int = 10, pacer: Pacer | None = None, recorder=None,
                 observers: Iterable[Observer] = (), keep_rows: bool = True, stop_spun: bool = True,
                 coupling_name: str = ""):
        if block < 1 or ecu_steps % block:
            raise ValueError(f"loop: the ECU period ({ecu_steps} steps) must be a whole number of blocks ({block})")
        self.car = car
        self.course = course
        self.driver = driver
        self.coupling = coupling
        self.coupling_name = coupling_name
        self.block = int(block)
        self.ecu_steps = int(ecu_steps)
        self.pacer = pacer if pacer is not None else Unpaced(car.dt)
        self._paced = self.pacer.paced
        self._run = car.run
        self.recorder = recorder
        self.observers: list[Observer] = list(observers)
        self.timings: dict[str, ObserverTiming] = {o.name: ObserverTiming() for o in self.observers}
        self.keep_rows = keep_rows
        self.stop_spun = stop_spun
        self.dt = car.dt  # [s] model step
        self.block_dt = self.block * car.dt  # [s] driver period
        self.k = 0  # model steps run since the loop started (the pacer's count; a standing lap restarts car time, a flying one continues it)
        self.paused = False
        self.message = ""
        self.lap_number = 0
        self.laps: list[LapResult] = []
        self.on_lap: Callable[[LapResult], None] | None = None
        self.on_command: Callable[[UiCommand], bool] | None = None  # the app's handler (menu, blind)
        self._hx = [float(v) for v in car.P[L.P_HPX:L.P_HPX + 4]]
        self._hy = [float(v) for v in car.P[L.P_HPY:L.P_HPY + 4]]
        self._road_half = course.road_width / 2
        self._U = car.inputs(self.block, mu=course.mu_road)
        self._u = np.zeros(L.U_SIZE)  # this block's inputs, held over its steps
        self._ecu_times = (np.arange(self.ecu_steps) + 1) * car.dt
        self._ecu_buf = np.zeros((self.ecu_steps, L.O_SIZE))
        self._handover: tuple[CouplingSource, float] | None = None  # (old source, until t [s]) after a switch
        self._pending: tuple[CouplingSource, str] | None = None
        self.in_lap = False
        self.launch = "standing"  # how the lap under way began (begin_lap / continue_lap)
        # headless blocks may run many at a time in the compiled block loop (runtime/fastloop.py)
        # when everything in the loop is built in; False keeps every block in tick() (the reference)
        self.allow_compiled = True

    # ------------------------------------------------------------------ laps
    def begin_lap(self, number: int | None = None) -> None:
        """Put the car at rest on the start line; a new run (driver and coupling source powered up)."""
        car, course = self.car, self.course
        self.lap_number = self.lap_number + 1 if number is None else int(number)
        x0, y0, h0 = course.start_pose
        self.S = car.initial_state(gear=1, x=float(x0), y=float(y0), yaw=float(h0))
        self.driver.reset()
        self._apply_pending()
        self._handover = None
        self.coupling.reset()  # the ECU powers up with the car at t = 0
        self.timer = LapTimer(course)
        self._timer_laps = 0  # the timer's records before this lap (a flying lap's timer goes on)
        self.launch = "standing"
        if self.recorder is not None:
            self.recorder.begin_lap(self.lap_number, initial_state=self.S.copy(),
                                    lap_meta={"controller": self.coupling_name, "launch": "standing"})
        U = car.inputs(1, mu=course.mu_road)
        self.block_out = car.run(self.S, U, every=1)  # one step gives a first output row
        if self.recorder is not None:
            self.recorder.add(self.block_out, U)
        self.out = self.block_out[-1]
        self._ecu_rows = self.block_out  # rows the ECU samples at its next tick
        self._ecu_fill = 0  # rows of the ECU buffer filled (blocks shorter than the ECU period)
        self._ecu_left = 0  # steps of the current ECU period still to run (0: tick now)
        self._cc: np.ndarray | float = 0.0
        self._new_lap_books()
        self.dw = [0.0, 0.0, 0.0, 0.0]
        self.s = self.d = 0.0
        # a new run from the line: no step was due while the last lap was closed and this one
        # set up (lap results, ECU power-up, journal, learning), so its schedule starts now;
        # the pacer counts the gap apart from lateness
        self.pacer.rebase(self.k)

    def _new_lap_books(self) -> None:
        """What each lap keeps of its own (either kind of start)."""
        self._rows: list[np.ndarray] = []
        self._ecu_list: list[np.ndarray] = []
        self.off_time = 0.0
        self.max_beta = 0.0
        self.reason = "timeout"
        self.finished = False
        self.tainted = ""  # why the lap cannot count ("reset to the track")
        self._drivers: set[str] = set()
        self.in_lap = True

    def can_fly(self) -> bool:
        """Whether the next lap can be flying: a closed course, the last lap ended on the line."""
        return (bool(self.course.closed) and not self.in_lap and bool(self.laps) and self.laps[-1].finished
                and self.laps[-1].number == self.lap_number)

    def continue_lap(self, number: int | None = None) -> None:
        """A flying lap (closed courses): the car goes on from the line it has just crossed.

        Nothing is reset but the lap's own bookkeeping: the car state (its time continues: see
        the module doc), the driver's hands, feet and gear (only :meth:`Driver.next_lap`: the
        autopilot's new observations), the coupling source (no power-up; its schedule and the
        commands in flight go on), the lap timer (it started this lap at the crossing it
        interpolated, so the lap is timed line to line) and the rows the ECU samples next. The
        recorder's lap starts from the state now (``initial_state``: what ``dil replay`` starts
        from) with ``launch: flying``, ``tick_first_rows: 0`` (the lap starts with a block and
        its ECU tick: no single first step) and ``timer_start_t``, the crossing's time [s].
        """
        if not self.can_fly():
            raise ValueError("loop: a flying lap follows only a lap finished on a closed course")
        self.lap_number = self.lap_number + 1 if number is None else int(number)
        # (a coupling switch asked for between laps stays pending: the next ECU tick makes it, the
        # new source powered up then and the old one's commands in flight kept, as within a lap)
        self.driver.next_lap()
        self._timer_laps = len(self.timer.laps)
        self.launch = "flying"
        if self.recorder is not None:
            self.recorder.begin_lap(self.lap_number, initial_state=self.S.copy(),
                                    lap_meta={"controller": self.coupling_name, "launch": "flying",
                                              "tick_first_rows": 0, "timer_start_t": self.timer.lap_start_t})
        self._new_lap_books()
        # the learning between the laps took wall time with no step due: as begin_lap
        self.pacer.rebase(self.k)

    def end_lap(self, reason: str | None = None) -> LapResult:
        """Close the lap being driven; returns (and keeps) its result."""
        if reason is not None:
            self.reason = reason
        timer = self.timer
        rec = timer.laps[-1] if len(timer.laps) > self._timer_laps else None  # this lap's (a flying timer goes on)
        finished = self.finished
        ecu = np.array(self._ecu_list) if self._ecu_list else None
        drivers = sorted(self._drivers)
        lap = LapResult(number=self.lap_number, time=rec.time if (rec and finished) else math.nan,
                        penalty=rec.penalty if rec else 0.0,
                        valid=bool(rec.valid) and not self.tainted if rec else False,
                        finished=finished, sectors=tuple(rec.sectors) if rec else (),
                        cones=rec.cones_hit if rec else 0, off_road_s=self.off_time, max_beta=self.max_beta,
                        reason=self.reason, outputs=np.array(self._rows) if self.keep_rows else None,
                        ecu=ecu, driver=drivers[0] if len(drivers) == 1 else "mixed" if drivers else "",
                        controller=self.coupling_name, launch=self.launch)
        self.in_lap = False
        self.laps.append(lap)
        if self.recorder is not None:
            self.recorder.end_lap(lap.summary())
        if self.on_lap is not None:
            durable = getattr(self.recorder, "durable", None)
            if durable is not None:  # reported once its end record is on disk (between runs: no step is due)
                durable(lap.number).result()
            self.on_lap(lap)
        return lap

    # ------------------------------------------------------------------ one block
    def tick(self) -> bool:
        """Run one block of physics and its observers; False when the lap has ended."""
        course = self.course
        n = self.block
        out = self.out
        driver = self.driver
        steer, thr, brk, clu, gear = driver.control(out, self.block_dt)
        s, d = driver.s, driver.d
        self._drivers.add(driver.name)
        dpsi = out[L.O_YAW] - course.heading(s)
        sp, cp = math.sin(dpsi), math.cos(dpsi)
        hx, hy = self._hx, self._hy
        dw = [d + sp * hx[0] + cp * hy[0], d + sp * hx[1] + cp * hy[1],
              d + sp * hx[2] + cp * hy[2], d + sp * hx[3] + cp * hy[3]]  # contact points' lateral offsets
        u = self._u
        u[L.U_STEER] = steer
        u[L.U_THROTTLE] = thr
        u[L.U_BRAKE] = brk
        u[L.U_CLUTCH] = clu
        u[L.U_GEAR] = gear
        mu = course.mu_at_offset
        u[L.U_MU] = mu(dw[0])
        u[L.U_MU + 1] = mu(dw[1])
        u[L.U_MU + 2] = mu(dw[2])
        u[L.U_MU + 3] = mu(dw[3])
        U = self._U
        U[:] = u
        if self._ecu_left == 0:
            self._ecu_tick(out)
        cc = self._cc
        if n == self.ecu_steps or not isinstance(cc, np.ndarray):
            U[:, L.U_CC_CMD] = cc
        else:
            j = self.ecu_steps - self._ecu_left
            U[:, L.U_CC_CMD] = cc[j:j + n]
        paced = self._paced
        if paced:
            self.pacer.release(self.k)
        try:
            block = self._run(self.S, U, 1)
        except SimulationError as e:
            self.k += n
            self.reason = str(e)
            return False
        if paced:
            self.pacer.finished(self.k, n)
        self.k += n
        self._ecu_left -= n
        self.block_out = block
        out = self.out = block[-1]
        if n == self.ecu_steps:
            self._ecu_rows = block
        else:
            f = self._ecu_fill
            self._ecu_buf[f:f + n] = block
            self._ecu_fill = f + n
            if self._ecu_left == 0:
                self._ecu_rows = self._ecu_buf
        if self._ecu_left == 0 and self.keep_rows:
            self._rows.append(out.copy())
            row = self.coupling.signal_row()
            if row is not None:
                self._ecu_list.append(row)
        if self.recorder is not None:
            self.recorder.add(block, U)  # it copies the rows into its own buffer
        self.s, self.d, self.dw = s, d, dw
        if max(abs(dw[0]), abs(dw[1]), abs(dw[2]), abs(dw[3])) > self._road_half:
            self.off_time += self.block_dt
            driver.note_off_road()
        beta = abs(out[L.O_BETA])
        if beta > self.max_beta:
            self.max_beta = beta
        for ev in self.timer.update(float(out[L.O_TIME]), s, dw, float(out[L.O_X]), float(out[L.O_Y]),
                                    float(out[L.O_YAW])):
            if ev.kind == "lap_finished":
                self.finished = True
            elif ev.kind == "cone_hit":
                driver.note_off_road()  # a cone is as bad as a wheel off: learn to stay clear
        if self.observers:
            self._observe()
        if self.finished:
            self.reason = "finished"
            return False
        if self.stop_spun and beta > SPIN_BETA and out[L.O_SPEED] < SPIN_SPEED:
            self.reason = "spun"
            return False
        return True

    def _ecu_tick(self, out: np.ndarray) -> None:
        """The coupling source's period: tick with the rows just run, command for the next steps."""
        t = float(out[L.O_TIME])
        rows = self._ecu_rows
        if self._pending is not None and self.in_lap:
            self._switch_now(t)
        cc = coupling_inputs(self.coupling, t, rows, t + self._ecu_times)
        if self._handover is not None:
            old, until = self._handover
            times = t + self._ecu_times
            if times[0] <= until:
                # commands the old source sent before the switch are still in flight (transport delay)
                cc = np.where(times < until, old.command_profile(times), cc)
            if times[-1] >= until:
                self._handover = None
                old.close()
        self._cc = cc
        self._ecu_left = self.ecu_steps
        self._ecu_fill = 0
        if self.recorder is not None:
            row = self.coupling.signal_row()
            if row is not None:
                self.recorder.add_ecu(row)

    # ------------------------------------------------------------------ observers
    def _observe(self) -> None:
        now = self.pacer.now
        k = self.k
        slack_ok = None
        for o in self.observers:
            if k % o.every >= self.block:
                continue
            tm = self.timings[o.name]
            if o.slack:
                if slack_ok is None:
                    slack_ok = self.pacer.behind(k) < 0.0
                if not slack_ok:
                    tm.deferred += 1
                    continue
            t0 = now()
            o(self)
            dt = now() - t0
            tm.calls += 1
            tm.total += dt
            if dt > tm.worst:
                tm.worst = dt

    # ------------------------------------------------------------------ live changes
    def switch_coupling(self, source: CouplingSource, name: str = "") -> None:
        """Use ``source`` from the next ECU period on (live; see the module doc)."""
        self._pending = (source, name)

    def _apply_pending(self) -> None:
        if self._pending is not None:
            old = self.coupling
            self.coupling, self.coupling_name = self._pending
            self._pending = None
            if old is not self.coupling:
                old.close()

    def _switch_now(self, t: float) -> None:
        old = self.coupling
        new, name = self._pending
        self._pending = None
        if new is old:
            return
        new.reset()  # powers up now, at the current car state
        self.coupling, self.coupling_name = new, name
        delay = float(old.transport_delay)
        if self._handover is not None:
            self._handover[0].close()
        self._handover = (old, t + delay + 1e-9) if delay > 0.0 else None
        if self._handover is None:
            old.close()

    def reset_to_track(self, nearest: bool = False) -> None:
        """Put the car at rest on the course: the start (a new lap) or the nearest centre-line point."""
        if not nearest:
            if self.in_lap:
                self.end_lap("reset")
            self.begin_lap()
            return
        s = min(max(self.s, 0.0), self.course.length)
        x, y, h = (float(np.asarray(v)) for v in self.course.pose(s))
        d = self.driver.line_offset(s)
        if d is not None:
            # on the driver's racing line: started off it, the autopilot would wait for the car to come back
            x, y = x - d * math.sin(h), y + d * math.cos(h)
        S = self.car.initial_state(gear=1, x=x, y=y, yaw=h)
        S[L.S_TIME] = self.S[L.S_TIME]
        S[L.S_STEP] = self.S[L.S_STEP]
        S[L.S_CC] = self.S[L.S_CC]
        self.S[:] = S
        self.driver.reset()
        self.driver.s = s
        self.tainted = "reset to the track"

    def apply(self, cmd: UiCommand) -> None:
        """Apply one command between blocks (the app's handler first: menu, blind comparison)."""
        if self.on_command is not None and self.on_command(cmd):
            return
        if isinstance(cmd, Pause):
            self.set_paused(cmd.paused)
        elif isinstance(cmd, Reset):
            self.reset_to_track(cmd.nearest)
        elif isinstance(cmd, (KeyDrive, Shift)):
            self.driver.command(cmd)

    def set_paused(self, paused: bool) -> None:
        """Stop or resume simulating (between blocks; the schedule restarts on resuming)."""
        if self.paused and not paused:
            self.pacer.rebase(self.k)  # a pause is not lateness: the schedule restarts now
        self.paused = bool(paused)

    # ------------------------------------------------------------------ running
    def warm_up(self, blocks: int = 10) -> None:
        """Run the first blocks off the clock (not counted by the pacer): the first ECU tick and
        the first calls load compiled code and caches (measured ~0.35 s once at the start)."""
        paced, self._paced = self._paced, False
        try:
            for _ in range(blocks):
                if not self.tick():
                    break
        finally:
            self._paced = paced

    def run_lap(self, timeout: float, number: int | None = None,
                stop: Callable[[], bool] | None = None, flying: bool = False) -> LapResult:
        """Unpaced or paced: one lap until the finish (or timeout, spin).

        ``flying``: the lap goes on from where the last one crossed the line
        (:meth:`continue_lap`; only when :meth:`can_fly`), else it starts from rest on the line.
        ``stop`` is asked every :data:`STOP_POLL_BLOCKS` blocks; when it says so the lap ends
        there as "interrupted" (a signal, a recording that stopped).
        """
        if flying:
            self.continue_lap(number)
        else:
            self.begin_lap(number)
        left = int(timeout / self.block_dt)
        if stop is None:
            self.run_blocks(left)
            return self.end_lap()
        while left > 0:
            k = min(left, STOP_POLL_BLOCKS)
            left -= k
            if not self.run_blocks(k):
                return self.end_lap()
            if left > 0 and stop():
                return self.end_lap("interrupted")
        return self.end_lap()

    def run_blocks(self, n: int) -> bool:
        """``n`` blocks as ``n`` calls of :meth:`tick` (fewer when the lap ends: then False), many
        at a time in the compiled block loop whenever :attr:`path` is "compiled"."""
        from dil_app.runtime import fastloop

        return fastloop.run_loop_blocks(self, n)

    @property
    def path(self) -> str:
        """"compiled" when the next blocks run in the compiled block loop, else "python"
        (:attr:`path_reason` says why)."""
        return "python" if self.path_reason else "compiled"

    @property
    def path_reason(self) -> str:
        """Why the next blocks tick in Python ("" on the compiled path)."""
        from dil_app.runtime import fastloop

        return fastloop.why_python(self)

    # ------------------------------------------------------------------ snapshot
    def lap_clock(self, best: float = math.nan, delta: float = math.nan) -> LapClock:
        """The lap being driven as the dashboard shows it (``best`` and ``delta`` [s] from the app)."""
        timer = self.timer
        last = self.laps[-1].total if self.laps and self.laps[-1].finished else math.nan
        cur = timer.current_lap_time
        return LapClock(number=self.lap_number, current_s=cur if cur is not None else 0.0, last_s=last,
                        best_s=best, delta_s=delta, distance_m=float(self.s),
                        valid=bool(timer.current_valid) and not self.tainted,
                        sectors=tuple(timer.current_splits))

    def stats(self, viewer_fps: float = 0.0, audio_underruns: int = 0, cpu: float | None = None) -> LoopStats:
        """The pacer's figures so far, with the app's (viewer rate, audio underruns, CPU)."""
        f = self.pacer.figures()
        return LoopStats(wall_s=f.wall_s, sim_s=self.k * self.dt, steps=self.k, late_steps=f.late_steps,
                         missed_steps=f.missed_steps, worst_late_ms=f.worst_late_ms, viewer_fps=viewer_fps,
                         audio_underruns=audio_underruns,
                         cpu_percent=f.cpu_percent if cpu is None else cpu, paced=f.paced)


# ============================================================================ observers


class _Every:
    """An observer from a function: ``fn(loop)`` every ``every`` steps."""

    def __init__(self, name: str, every: int, slack: bool, fn: Callable[[Loop], None]):
        self.name, self.every, self.slack, self.fn = name, max(int(every), 1), slack, fn

    def __call__(self, loop: Loop) -> None:
        self.fn(loop)


def observer(name: str, every: int, slack: bool, fn: Callable[[Loop], None]) -> Observer:
    """An :class:`Observer` calling ``fn(loop)`` every ``every`` model steps (``slack``: deferrable)."""
    return _Every(name, every, slack, fn)



__all__ = ["Driver", "LapResult", "Loop", "Observer", "ObserverTiming", "observer"]
