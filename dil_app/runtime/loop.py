"""The one simulation loop: driver -> ECU -> vehicle -> observers, paced or not.

One *block* is ``block`` model steps of 1 ms (10 when the autopilot drives headless, 2 when
a person drives: the devices are polled every block). Each block:

1. the driver (a :class:`Driver`: autopilot, person, replay, script) reads the last output
   row and gives steering-wheel angle, throttle, brake, clutch and gear;
2. every ``ecu_steps`` steps (10 ms) the coupling source (fixed command, the ECU, a menu
   entry) ticks with the output rows of the period just run and gives the command for each
   step of the next period (:func:`~dil_app.runtime.coupling_source.coupling_inputs`);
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

Headless, when everything in the loop is built in (the autopilot, a fixed coupling command,
no pacer, no observers; a recorder is fed after each call), :meth:`Loop.run_blocks` runs many
blocks in one compiled call (:mod:`dil_app.runtime.fastloop`), bit for bit what ``tick`` does;
``loop.path`` says which path the next blocks take, ``tick`` stays the reference.

``drive_lap`` and ``learning_session`` (:mod:`dil_app.runtime.session`) are this loop,
unpaced, with the autopilot; ``dil drive`` is this loop behind a :class:`~dil_app.runtime.pacer.Pacer`
with the devices, the viewer and the sound as observers.
"""

from __future__ import annotations

import gc
import math
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from dil_app.audio.synth import sound_cues
from dil_app.errors import DilError, SimulationError
from dil_app.runtime.blind import WheelRating
from dil_app.runtime.coupling_source import CouplingSource, coupling_inputs
from dil_app.runtime.live import (KeyDrive, LapClock, LiveFrame, LoopStats, Pause, Rate, Reset,
                                  SelectController, SetGain, Shift, UiCommand)
from dil_app.runtime.pacer import Pacer, Unpaced
from dil_app.track.timing import LapTimer
from dil_app.vehicle import layout as L
from dil_app.vehicle.pack import Car

SPIN_BETA = 1.2  # [rad] body slip that, below SPIN_SPEED, ends a run as "spun" (autopilot sessions)
SPIN_SPEED = 3.0  # [m/s]


class Driver(Protocol):
    """Anything that drives: gives the controls from the last output row each block.

    ``s`` and ``d`` are the car's distance along and offset from the course's centre line at
    the row last given to :meth:`control` (the driver projects it anyway; the loop uses it for
    the timer and the surface under the tires).
    """

    name: str
    s: float
    d: float

    def control(self, out: np.ndarray, dt: float) -> tuple[float, float, float, float, int]:
        """Steering-wheel angle [rad] (ISO, + left), throttle, brake, clutch [0..1], gear."""
        ...

    def reset(self) -> None:
        """A new run from standstill."""
        ...


class Observer(Protocol):
    """Reads the loop (a snapshot between blocks) every ``every`` model steps.

    ``slack`` observers (viewer, sound, force feedback) are deferred while the loop is behind
    its schedule; the others (timer, recorder, stats) always run.
    """

    name: str
    every: int
    slack: bool

    def __call__(self, loop: Loop) -> None: ...


@dataclass
class LapResult:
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

    @property
    def total(self) -> float:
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
    """One car on one course with one driver and one coupling source; see the module doc."""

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
        self.k = 0  # model steps run since the loop started (the pacer's count; laps restart car time)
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
        self._handover: tuple[Any, float] | None = None  # (old source, until t [s]) after a switch
        self._pending: tuple[Any, str] | None = None
        self.in_lap = False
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
        getattr(self.coupling, "reset", lambda: None)()  # the ECU powers up with the car at t = 0
        self._signal_row = getattr(self.coupling, "signal_row", None)
        self.timer = LapTimer(course)
        if self.recorder is not None:
            self.recorder.begin_lap(self.lap_number, initial_state=self.S.copy(),
                                    lap_meta={"controller": self.coupling_name})
        U = car.inputs(1, mu=course.mu_road)
        self.block_out = car.run(self.S, U, every=1)  # one step gives a first output row
        if self.recorder is not None:
            self.recorder.add(self.block_out, U)
        self.out = self.block_out[-1]
        self._ecu_rows = self.block_out  # rows the ECU samples at its next tick
        self._ecu_fill = 0  # rows of the ECU buffer filled (blocks shorter than the ECU period)
        self._ecu_left = 0  # steps of the current ECU period still to run (0: tick now)
        self._cc: np.ndarray | float = 0.0
        self._rows: list[np.ndarray] = []
        self._ecu_list: list[np.ndarray] = []
        self.off_time = 0.0
        self.max_beta = 0.0
        self.reason = "timeout"
        self.finished = False
        self.tainted = ""  # why the lap cannot count ("reset to the track")
        self._drivers: set[str] = set()
        self.in_lap = True
        self.dw = [0.0, 0.0, 0.0, 0.0]
        self.s = self.d = 0.0
        # a new run from the line: no step was due while the last lap was closed and this one
        # set up (lap results, ECU power-up, journal, learning), so its schedule starts now;
        # the pacer counts the gap apart from lateness
        self.pacer.rebase(self.k)

    def end_lap(self, reason: str | None = None) -> LapResult:
        """Close the lap being driven; returns (and keeps) its result."""
        if reason is not None:
            self.reason = reason
        timer = self.timer
        rec = timer.laps[-1] if timer.laps else None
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
                        controller=self.coupling_name)
        self.in_lap = False
        self.laps.append(lap)
        if self.recorder is not None:
            self.recorder.end_lap(lap.summary())
        if self.on_lap is not None:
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
            if self._signal_row is not None:
                self._ecu_list.append(self._signal_row())
        if self.recorder is not None:
            self.recorder.add(block, U)  # it copies the rows into its own buffer
        self.s, self.d, self.dw = s, d, dw
        if max(abs(dw[0]), abs(dw[1]), abs(dw[2]), abs(dw[3])) > self._road_half:
            self.off_time += self.block_dt
            note = getattr(driver, "note_off_road", None)
            if note is not None:
                note()
        beta = abs(out[L.O_BETA])
        if beta > self.max_beta:
            self.max_beta = beta
        for ev in self.timer.update(float(out[L.O_TIME]), s, dw, float(out[L.O_X]), float(out[L.O_Y]),
                                    float(out[L.O_YAW])):
            if ev.kind == "lap_finished":
                self.finished = True
            elif ev.kind == "cone_hit":
                note = getattr(driver, "note_off_road", None)
                if note is not None:
                    note()  # a cone is as bad as a wheel off: learn to stay clear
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
            prof = getattr(old, "command_profile", None)
            if prof is not None and times[0] <= until:
                # commands the old source sent before the switch are still in flight (transport delay)
                cc = np.where(times < until, prof(times), cc)
            if times[-1] >= until:
                self._handover = None
                getattr(old, "close", lambda: None)()
        self._cc = cc
        self._ecu_left = self.ecu_steps
        self._ecu_fill = 0
        if self.recorder is not None and self._signal_row is not None:
            self.recorder.add_ecu(self._signal_row())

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
    def switch_coupling(self, source, name: str = "") -> None:
        """Use ``source`` from the next ECU period on (live; see the module doc)."""
        self._pending = (source, name)

    def _apply_pending(self) -> None:
        if self._pending is not None:
            old = self.coupling
            self.coupling, self.coupling_name = self._pending
            self._pending = None
            if old is not self.coupling:
                getattr(old, "close", lambda: None)()

    def _switch_now(self, t: float) -> None:
        old = self.coupling
        new, name = self._pending
        self._pending = None
        if new is old:
            return
        getattr(new, "reset", lambda: None)()  # powers up now, at the current car state
        self.coupling, self.coupling_name = new, name
        self._signal_row = getattr(new, "signal_row", None)
        delay = _transport_delay(old)
        if self._handover is not None:
            getattr(self._handover[0], "close", lambda: None)()
        self._handover = (old, t + delay + 1e-9) if delay > 0.0 else None
        if self._handover is None:
            getattr(old, "close", lambda: None)()

    def reset_to_track(self, nearest: bool = False) -> None:
        """Put the car at rest on the course: the start (a new lap) or the nearest centre-line point."""
        if not nearest:
            if self.in_lap:
                self.end_lap("reset")
            self.begin_lap()
            return
        s = min(max(self.s, 0.0), self.course.length)
        x, y, h = (float(np.asarray(v)) for v in self.course.pose(s))
        pilot = getattr(self.driver, "autopilot", self.driver)
        grid, offset = getattr(pilot, "grid", None), getattr(pilot, "offset", None)
        if grid is not None and offset is not None:
            # on the autopilot's racing line: started off it, it would wait for the car to come back
            d = float(np.interp(s, grid, offset))
            x, y = x - d * math.sin(h), y + d * math.cos(h)
        S = self.car.initial_state(gear=1, x=x, y=y, yaw=h)
        S[L.S_TIME] = self.S[L.S_TIME]
        S[L.S_STEP] = self.S[L.S_STEP]
        S[L.S_CC] = self.S[L.S_CC]
        self.S[:] = S
        self.driver.reset()
        if hasattr(self.driver, "s"):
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
            take = getattr(self.driver, "command", None)
            if take is not None:
                take(cmd)

    def set_paused(self, paused: bool) -> None:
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

    def run_lap(self, timeout: float, number: int | None = None) -> LapResult:
        """Unpaced or paced: one run from the start line until the finish (or timeout, spin)."""
        self.begin_lap(number)
        self.run_blocks(int(timeout / self.block_dt))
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
        timer = self.timer
        last = self.laps[-1].total if self.laps and self.laps[-1].finished else math.nan
        cur = timer.current_lap_time
        return LapClock(number=self.lap_number, current_s=cur if cur is not None else 0.0, last_s=last,
                        best_s=best, delta_s=delta, distance_m=float(self.s),
                        valid=bool(timer.current_valid) and not self.tainted,
                        sectors=tuple(timer.current_splits))

    def stats(self, viewer_fps: float = 0.0, audio_underruns: int = 0, cpu: float | None = None) -> LoopStats:
        f = self.pacer.figures()
        return LoopStats(wall_s=f.wall_s, sim_s=self.k * self.dt, steps=self.k, late_steps=f.late_steps,
                         missed_steps=f.missed_steps, worst_late_ms=f.worst_late_ms, viewer_fps=viewer_fps,
                         audio_underruns=audio_underruns,
                         cpu_percent=f.cpu_percent if cpu is None else cpu, paced=f.paced)


def _transport_delay(source) -> float:
    """[s] how long commands a source sent stay in flight (the ECU's 25 ms; 0 for fixed commands)."""
    inner = getattr(source, "inner", source)
    shaping = getattr(inner, "shaping", None)
    return float(shaping.cal.delay) if shaping is not None else 0.0


# ============================================================================ live driving


class LiveDriver:
    """Who drives in ``dil drive``: a person at the wheel, the browser's keys, or the autopilot.

    * wheel connected and someone at it (``HumanControls.active``), or active within
      ``idle_s``: the person drives (:class:`~dil_app.driver.human.HumanDriver`);
    * the browser's keyboard/mouse driving (:class:`~dil_app.runtime.live.KeyDrive` active,
      or within ``idle_s``): the same human driver on the keys' controls;
    * a wheel unplugged while the person drove: the human driver's controlled stop (throttle
      off, steady brake to standstill) until it is plugged in again -- nobody else takes the
      car away from the driver;
    * otherwise the autopilot drives, so a fresh machine shows a car lapping the course.
    """

    def __init__(self, car, course, autopilot, *, wheel=None, human=None, idle_s: float = 8.0,
                 key_steer_rate: float = 6.0):
        self.car = car
        self.course = course
        self.autopilot = autopilot
        self.wheel = wheel
        self.human = human  # HumanDriver or None (then only the autopilot drives)
        self.idle_s = float(idle_s)  # [s] after the controls were let go the autopilot takes over
        self.steer_max = float(car.P[L.P_STEER_MAX])  # [rad] steering-wheel travel (+-100 deg)
        self.key_steer_rate = float(key_steer_rate)  # [rad/s] of the keyboard's steering
        self.key = KeyDrive(active=False)
        self.key_steer = 0.0
        self.actions: list[str] = []  # shifts for the human driver
        self.ui_actions: list[str] = []  # the wheel's other buttons: controller_next, reset, pause
        self.t = 0.0  # [s] time at the controls, counted by the calls' dt
        self.last_human = -math.inf
        self.last_key = -math.inf
        self.stopping = False  # the wheel vanished while a person drove
        self.hc = None
        self.mode = "autopilot"
        self.name = "autopilot"
        self.message = ""
        self.s = 0.0
        self.d = 0.0
        self.learn_lap = True  # the autopilot drove the whole lap (it learns from it)

    def reset(self) -> None:
        self.autopilot.reset()
        if self.human is not None:
            self.human.reset()
        self.s = self.d = 0.0
        self.key_steer = 0.0
        self.learn_lap = True

    def command(self, cmd) -> None:
        if isinstance(cmd, KeyDrive):
            self.key = cmd
            if cmd.active:
                self.last_key = self.t
        elif isinstance(cmd, Shift):
            self.actions.append("shift_up" if cmd.direction > 0 else "shift_down")

    def poll(self):
        """Read the wheel (every block): what the person at it does now."""
        hc = self.wheel.poll() if self.wheel is not None else None
        self.hc = hc
        if hc is not None and hc.actions:
            self.ui_actions.extend(a for a in hc.actions if a in ("controller_next", "reset", "pause"))
        if hc is not None:
            if hc.connected and hc.active:
                self.last_human = self.t
                self.stopping = False
            if not hc.connected and self.mode == "wheel":
                self.stopping = True
            if hc.connected and self.stopping:
                self.stopping = False
                self.last_human = self.t  # re-plugged: back to the person
        return hc

    def _choose(self, hc) -> str:
        if self.human is None:
            return "autopilot"
        if self.stopping:
            return "wheel"
        if hc is not None and hc.connected and self.t - self.last_human < self.idle_s:
            return "wheel"
        if self.t - self.last_key < self.idle_s and (self.key.active or self.mode == "keyboard"):
            return "keyboard"
        return "autopilot"

    def control(self, out: np.ndarray, dt: float):
        self.t += dt
        hc = self.hc if self.hc is not None else self.poll()
        self.hc = None
        mode = self._choose(hc)
        if mode != self.mode:
            if mode == "autopilot":  # take the car back where it is, in its gear
                self.autopilot.reset()
                self.autopilot.s = self.s
            elif self.human is not None and self.mode == "autopilot":
                self.human.reset()
                if hasattr(self.human, "gear"):  # take over in the gear the car is in
                    self.human.gear = max(int(out[L.O_GEAR]), 1)
            self.mode = mode
        if mode != "autopilot":
            self.learn_lap = False
        if mode == "autopilot":
            c = self.autopilot.control(out, dt)
            self.s, self.d = self.autopilot.s, self.autopilot.d
            self.name = "autopilot"
            self.message = ""
            return c
        s, d = self.course.project(out[L.O_X], out[L.O_Y], self.s)
        if self.course.closed:
            s %= self.course.length
        self.s, self.d = float(s), float(d)
        if mode == "keyboard":
            hc = self._key_controls(dt)
            if self.key.active:
                self.last_key = self.t
        elif self.actions and hc is not None:
            hc = _with_actions(hc, tuple(self.actions))
        self.actions.clear()
        self.name = "keyboard" if mode == "keyboard" else f"wheel: {hc.device}" if hc is not None else "wheel"
        self.message = "wheel unplugged: stopping" if self.stopping else ""
        return self.human.control(hc, out, dt)

    def _key_controls(self, dt: float):
        from dil_app.adapters.wheel import HumanControls

        k = self.key
        want = min(max(k.steer, -1.0), 1.0) * self.steer_max if k.active else 0.0
        step = self.key_steer_rate * dt
        self.key_steer += min(max(want - self.key_steer, -step), step)
        return HumanControls(connected=True, active=k.active, steer=self.key_steer,
                             throttle=k.throttle if k.active else 0.0, brake=k.brake if k.active else 0.0,
                             clutch=0.0, has_clutch=False, actions=tuple(self.actions), device="keyboard")


def _with_actions(hc, actions: tuple[str, ...]):
    import dataclasses

    return dataclasses.replace(hc, actions=tuple(hc.actions) + actions)


class _Every:
    """An observer from a function: ``fn(loop)`` every ``every`` steps."""

    def __init__(self, name: str, every: int, slack: bool, fn: Callable[[Loop], None]):
        self.name, self.every, self.slack, self.fn = name, max(int(every), 1), slack, fn

    def __call__(self, loop: Loop) -> None:
        self.fn(loop)


def observer(name: str, every: int, slack: bool, fn: Callable[[Loop], None]) -> Observer:
    return _Every(name, every, slack, fn)


class LiveApp:
    """``dil drive``: the loop, paced or not, with the people and the adapters around it.

    The adapters are optional and duck-typed to the contracts (``viewer``: publish, commands,
    set_ghost, ask_rating, set_controllers, close; ``sound``: update, underruns, close;
    ``ffb``: update, close). An adapter call that raises is reported once and the adapter
    dropped: a browser, a sound card or a wheel going away never ends the session.
    ``command_sources`` are extra callables returning queued UiCommands (tests, a terminal).
    """

    def __init__(self, loop: Loop, *, menu=None, controller: str | None = None, viewer=None, sound=None,
                 ffb=None, blind=None, command_sources: Iterable[Callable[[], list]] = (),
                 frame_hz: float = 50.0, ffb_hz: float = 100.0, command_hz: float = 100.0,
                 on_message: Callable[[str], None] | None = None, ask_terminal: Callable[[str], None] | None = None,
                 on_lap: Callable[[LapResult], None] | None = None, viewer_thread: bool = True):
        self.loop = loop
        self.menu = menu
        self.controller = controller or loop.coupling_name
        self.viewer = viewer
        self.sound = sound
        self.ffb = ffb
        self.blind = blind
        self.command_sources = list(command_sources)
        self.on_message = on_message or (lambda m: None)
        self.ask_terminal = ask_terminal
        self.on_lap = on_lap
        self.frames = RateMeter()
        self.frames_total = 0
        self.best: LapResult | None = None
        self._best_s: np.ndarray | None = None  # distance [m] per 100 Hz row of the best lap
        self._best_t: np.ndarray | None = None
        self._lap_s: list[float] = []
        self.adapter_errors: dict[str, str] = {}
        self._wheel_rating: WheelRating | None = None  # a stint being rated with the wheel's buttons
        self.stopped = ""
        self.cpu = 0.0
        self.stats_now = LoopStats(paced=loop.pacer.paced)
        dt = loop.dt
        self._cmd_every = max(int(round(1.0 / (command_hz * dt))), loop.block)
        self._cmd_next = 0
        obs = [observer("stats", int(round(1.0 / dt)), False, self._stats),
               observer("lap_trace", loop.ecu_steps, False, self._trace)]
        if viewer is not None:
            obs.append(observer("viewer", int(round(1.0 / (frame_hz * dt))), True, self._publish))
        if sound is not None:
            obs.append(observer("sound", loop.block, True, self._sound))
        if ffb is not None:
            obs.append(observer("ffb", int(round(1.0 / (ffb_hz * dt))), True, self._ffb))
        loop.observers.extend(obs)
        loop.timings.update({o.name: ObserverTiming() for o in obs})
        loop.on_command = self._command
        self._rev_limit = float(loop.car.P[L.P_REV_LIMIT]) * 60.0 / (2.0 * math.pi)  # [rpm]

    @property
    def wheel_rating(self) -> WheelRating | None:
        """The stint rating being set with the wheel's buttons, if one is asked for."""
        return self._wheel_rating

    # ------------------------------------------------------------------ adapters, guarded
    def _guard(self, name: str, fn: Callable[[], Any]) -> Any:
        try:
            return fn()
        except Exception as e:  # noqa: BLE001 - an adapter failing must not end the session
            msg = f"{name} off: {type(e).__name__}: {e}"
            self.adapter_errors[name] = msg
            self.on_message(msg)
            setattr(self, name, None)
            self.loop.observers = [o for o in self.loop.observers if o.name != name]
            return None

    def frame(self) -> LiveFrame:
        lp = self.loop
        out = lp.out
        ecu = {}
        inner = getattr(lp.coupling, "inner", lp.coupling)
        last = getattr(inner, "last", None)
        if isinstance(last, dict):
            ecu = dict(last)
        gains = self.menu.gain_dict(self.controller) if self.menu is not None and not self.blind else {}
        best = self.best.total if self.best is not None else math.nan
        delta = math.nan
        ghost = None
        cur = lp.timer.current_lap_time
        if self._best_s is not None and cur is not None:
            delta = cur - float(np.interp(lp.s, self._best_s, self._best_t))
            k = min(int(cur / (lp.ecu_steps * lp.dt)), len(self.best.outputs) - 1)
            g = self.best.outputs[k]
            ghost = (float(g[L.O_X]), float(g[L.O_Y]), float(g[L.O_YAW]))
        name = self.controller
        if self.blind is not None and self.blind.current is not None:
            name = self.blind.current.label
        msg = lp.message or getattr(lp.driver, "message", "")
        return LiveFrame(t=float(out[L.O_TIME]), out=out.copy(), driver=getattr(lp.driver, "name", ""),
                         controller=name, gains=gains, ecu=ecu, lap=lp.lap_clock(best, delta),
                         stats=self.stats_now, ghost=ghost, paused=lp.paused, message=msg)

    def _publish(self, lp: Loop) -> None:
        if self.viewer is None:
            return
        # inline, in the loop's slack: a publisher thread was tried and measured worse (a thread
        # of normal priority preempted while holding the GIL stalled the loop by up to 180 ms)
        f = self.frame()
        self._guard("viewer", lambda: self._publish_now(f))

    def _publish_now(self, frame: LiveFrame) -> None:
        self.viewer.publish(frame)
        self.frames.mark(self.loop.k)
        self.frames_total += 1

    def close(self) -> None:
        """Nothing of its own to release (the adapters are the caller's to close)."""

    def _sound(self, lp: Loop) -> None:
        out = lp.out
        # combined slip normalised by the tire's force peak (the preset's squeal threshold is in
        # those units); the limiter only with the throttle open
        rpm, load, limiter, _gear0, slip = sound_cues(out, self._rev_limit, self.sound.preset.tire)
        shifting = int(lp.S[L.S_GEAR]) != int(lp.S[L.S_GEAR_TARGET]) or float(lp.S[L.S_SHIFT_T]) > 0.0
        self._guard("sound", lambda: self.sound.update(rpm, load, limiter, shifting, slip))

    def _ffb(self, lp: Loop) -> None:
        self._guard("ffb", lambda: self.ffb.update(lp.out))

    def _trace(self, lp: Loop) -> None:
        self._lap_s.append(lp.s)

    def _stats(self, lp: Loop) -> None:
        self.cpu = lp.pacer.cpu_percent()
        under = int(getattr(self.sound, "underruns", 0)) if self.sound is not None else 0
        for adapter in (self.sound, self.ffb):  # the sound process, the wheel's force feedback: what changed
            poll = getattr(adapter, "poll_message", None)
            msg = poll() if poll is not None else None
            if msg:
                self.on_message(msg)
        self.stats_now = lp.stats(viewer_fps=self.frames.rate(lp.k, lp.dt), audio_underruns=under, cpu=self.cpu)

    # ------------------------------------------------------------------ commands
    def _command(self, cmd) -> bool:
        """The app's part of a command: controller menu, gains, blind ratings. True = handled."""
        lp = self.loop
        if isinstance(cmd, SelectController):
            if self.blind is not None or self.menu is None:
                return True  # blind: the order is the comparison's
            from dil_app.runtime.controllers_menu import resolve

            try:
                name = cmd.name if cmd.name in self.menu.names else resolve(cmd.name)
            except DilError as e:  # a bad name from a browser is a message, not the end
                self.on_message(str(e))
                return True
            self.select(name)
            return True
        if isinstance(cmd, SetGain):
            if self.menu is None or self.blind is not None:
                return True
            try:
                self.menu.set_gain(lp.coupling if hasattr(lp.coupling, "inner") else None, cmd.name, cmd.value)
            except DilError as e:
                self.on_message(str(e))
            return True
        if isinstance(cmd, Rate):
            if self.blind is not None and self.blind.awaiting:
                self._wheel_rating = None  # rated (in the browser, at the terminal or on the wheel)
                nxt = self.blind.rate(cmd)
                if nxt is None:
                    self.on_message(self.blind.reveal())
                    self.stopped = "blind comparison complete"
                else:
                    self._start_stint()
            return True
        return False

    def select(self, name: str) -> None:
        """Switch the coupling source live to menu entry ``name``."""
        if self.menu is None:
            return
        src = self.menu.make(name)
        self.loop.switch_coupling(src, src.name)
        self.controller = src.name
        self.on_message(f"controller: {src.name}" if self.blind is None else "controller changed")

    def _start_stint(self) -> None:
        st = self.blind.current
        self.select(st.controller)
        if self.viewer is not None:
            self._guard("viewer", lambda: self.viewer.set_controllers(self.blind.labels, st.label))
        lp = self.loop
        lp.set_paused(False)
        lp.message = f"blind comparison: stint {st.label} ({self.blind.stint_laps} laps)"
        self.on_message(lp.message)
        if lp.in_lap:
            lp.end_lap("stint change")
        lp.begin_lap()
        self._lap_s = []

    def _wheel_commands(self) -> list:
        """The wheel's buttons as commands (polled here too while paused, so 'pause' can resume)."""
        drv = self.loop.driver
        hc = None
        if self.loop.paused and getattr(drv, "wheel", None) is not None:
            hc = drv.poll()
            drv.hc = None  # (a stale reading must not drive the next block)
        wr = self._wheel_rating
        if wr is not None:
            # a stint waits for its rating: the wheel's buttons set it (shifts too: nothing drives)
            if getattr(drv, "ui_actions", None):
                drv.ui_actions.clear()
            if self.blind is None or not self.blind.awaiting:
                self._wheel_rating = None
                return []
            for a in (hc.actions if hc is not None else ()):
                rate = wr.press(a)
                if rate is not None:
                    self._wheel_rating = None
                    return [rate]
                self.loop.message = wr.prompt()
            return []
        acts = getattr(drv, "ui_actions", None)
        if not acts:
            return []
        cmds = []
        for a in acts:
            if a == "reset":
                cmds.append(Reset())
            elif a == "pause":
                cmds.append(Pause(not self.loop.paused))
            elif a == "controller_next" and self.menu is not None and self.blind is None:
                names = self.menu.names
                i = names.index(self.controller) if self.controller in names else -1
                cmds.append(SelectController(names[(i + 1) % len(names)]))
        acts.clear()
        return cmds

    def _poll_commands(self) -> None:
        lp = self.loop
        cmds: list = self._wheel_commands()
        if self.viewer is not None:
            got = self._guard("viewer", self.viewer.commands)
            if got:
                cmds.extend(got)
        for src in self.command_sources:
            cmds.extend(src() or ())
        for c in cmds:
            lp.apply(c)

    # ------------------------------------------------------------------ laps
    def _lap_done(self, lap: LapResult) -> None:
        lp = self.loop
        drv = lp.driver
        pilot = getattr(drv, "autopilot", None)
        if pilot is not None and getattr(drv, "learn_lap", False):
            pilot.learn(finished=lap.finished)
        if lap.finished and lap.valid and lap.outputs is not None and len(lap.outputs) > 1 and (
                self.best is None or lap.total < self.best.total):
            if self.best is not None:
                self.best.outputs = self.best.ecu = None
            self.best = lap
            s = np.maximum.accumulate(np.asarray(self._lap_s[:len(lap.outputs)], float))
            t = lap.outputs[:len(s), L.O_TIME] - lap.outputs[0, L.O_TIME]
            self._best_s, self._best_t = s, t
            o = lap.outputs
            if self.viewer is not None:
                self._guard("viewer", lambda: self.viewer.set_ghost(o[:, L.O_TIME] - o[0, L.O_TIME], o[:, L.O_X],
                                                                    o[:, L.O_Y], o[:, L.O_YAW]))
        self._lap_s = []
        if lap is not self.best:
            lap.outputs = None  # only the best lap's time series is kept (the ghost); the recorder has all
            lap.ecu = None
        if self.on_lap is not None:
            self.on_lap(lap)
        driven = not lap.reason.startswith(("stint change", "interrupted", "session ended", "reset"))
        if self.blind is not None and driven and self.blind.lap_done(lap.summary()):
            label = self.blind.current.label
            lp.set_paused(True)
            lp.message = f"stint {label} done: rate it (stability, turn-in, predictability, overall)"
            self.on_message(lp.message)
            if self.viewer is not None:
                self._guard("viewer", lambda: self.viewer.ask_rating(label))
            if self.ask_terminal is not None:
                self.ask_terminal(label)
            if getattr(lp.driver, "wheel", None) is not None:  # and with the wheel's buttons
                self._wheel_rating = WheelRating(label)
                lp.message = self._wheel_rating.prompt()

    # ------------------------------------------------------------------ running
    def run(self, laps: int | None = None, duration: float | None = None,
            stop: Callable[[], bool] | None = None) -> str:
        """Drive until ``laps`` laps are done, ``duration`` [s] simulated, ``stop()`` or a blind end.

        Returns why it ended. Ctrl-C (KeyboardInterrupt) is the caller's to catch: every lap
        completed before is kept in ``loop.laps`` (and recorded).
        """
        lp = self.loop
        pacer = lp.pacer
        lp.on_lap = self._lap_done
        timeout = max(60.0, 4.0 * lp.course.length / 8.0)
        limit_steps = int(round(duration / lp.dt)) if duration is not None else None
        if self.blind is not None:
            self._start_stint()
        elif not lp.in_lap:
            lp.begin_lap()
        lp.warm_up(blocks=500)  # first calls build caches and scenes, not on the clock (observers included)
        if not isinstance(pacer, Unpaced):
            # what exists now lives for the session: move it out of the collector's sight, so a
            # full collection (tens of ms over numba's and numpy's heaps) never lands on a step
            gc.collect()
            gc.freeze()
        pacer.start(lp.k)
        try:
            return self._drive(lp, pacer, laps, timeout, limit_steps, stop)
        finally:
            pacer.close()  # real-time scheduling is for the run only: never left to what follows

    def _drive(self, lp: Loop, pacer: Pacer, laps: int | None, timeout: float, limit_steps: int | None,
               stop: Callable[[], bool] | None) -> str:
        done_laps = 0
        while True:
            if lp.k >= self._cmd_next:
                self._cmd_next = lp.k + self._cmd_every
                self._poll_commands()
            if self.stopped:
                return self.stopped
            if stop is not None and stop():
                return "stopped"
            if lp.paused:
                # nothing simulated: keep the viewer and the commands alive at ~50 Hz
                now = pacer.now()
                if self.viewer is not None:
                    self._publish(lp)
                pacer.clock.sleep_until(now + 0.02)
                self._cmd_next = lp.k
                continue
            alive = lp.tick()
            if limit_steps is not None and lp.k >= limit_steps:
                if lp.in_lap and not alive:
                    lp.end_lap()
                return "duration"
            if not alive or lp.out[L.O_TIME] > timeout:
                lap = lp.end_lap()
                if lap.finished:
                    done_laps += 1
                if laps is not None and done_laps >= laps:
                    return "laps"
                if self.stopped:
                    return self.stopped
                lp.begin_lap()  # a new run from the start line (in blind mode it waits there for the rating)

    def summary(self) -> dict[str, Any]:
        """Everything counted, as plain values (stats.json)."""
        lp = self.loop
        f = lp.pacer.figures()
        laps = [lap.summary() for lap in lp.laps]
        best = self.best.summary() if self.best is not None else None
        return {
            "paced": f.paced, "realtime": f.realtime, "wall_s": f.wall_s, "sim_s": lp.k * lp.dt, "steps": lp.k,
            "paced_steps": f.steps,  # the steps run on the clock
            "warm_up_s": (lp.k - f.steps) * lp.dt if f.paced else 0.0,  # [s] simulated before the clock started
            "late_steps": f.late_steps, "missed_steps": f.missed_steps, "worst_late_ms": f.worst_late_ms,
            "late_fraction": f.late_steps / f.steps if f.steps else 0.0, "worst_at_s": f.worst_at_s,
            "stalls": f.stalls, "late_histogram": dict(f.late_histogram),
            "new_runs": f.rebases, "longest_between_runs_ms": f.longest_gap_ms,
            "stall_log": [[round(a, 3), round(b, 3), int(c)] for a, b, c in f.stall_log],
            "tolerance_ms": 1000.0 * lp.pacer.tolerance,
            "cpu_percent": f.cpu_percent, "sleep_s": f.sleep_s,
            "viewer_frames": self.frames_total, "viewer_fps": self.frames_total / f.wall_s if f.wall_s > 0 else 0.0,
            "viewer_clients": _safe(lambda: self.viewer.clients) if self.viewer is not None else 0,
            "audio_underruns": int(getattr(self.sound, "underruns", 0)) if self.sound is not None else 0,
            "block_steps": lp.block,
            "observers": {k: {"calls": v.calls, "mean_ms": 1000.0 * v.total / v.calls if v.calls else 0.0,
                              "worst_ms": 1000.0 * v.worst, "deferred": v.deferred} for k, v in lp.timings.items()},
            "adapter_errors": dict(self.adapter_errors),
            "laps_completed": sum(1 for lap in lp.laps if lap.finished),
            "best_lap": best, "laps": laps,
        }


def _safe(fn):
    try:
        return fn()
    except Exception:  # noqa: BLE001
        return 0




class RateMeter:
    """Events per second over the last second, from the loop's own step count (no clock)."""

    def __init__(self, window_steps: int = 1000):
        self.window = window_steps
        self.marks: deque[int] = deque()

    def mark(self, k: int) -> None:
        self.marks.append(k)
        while self.marks and self.marks[0] <= k - self.window:
            self.marks.popleft()

    def rate(self, k: int, dt: float) -> float:
        while self.marks and self.marks[0] <= k - self.window:
            self.marks.popleft()
        return len(self.marks) / (self.window * dt)


__all__ = ["Driver", "LapResult", "LiveDriver", "Loop", "Observer", "ObserverTiming", "RateMeter",
           "LiveFrame", "Rate", "SelectController", "SetGain"]
