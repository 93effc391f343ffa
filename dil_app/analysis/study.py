"""``dil study``: the thesis's simulation study (chapter 5) rerun on the current code, in one report.

What runs (thesis 4.3 and 5.1):

* the three maneuvers of 4.3 (corner exit, accelerating lane change, accelerating step steer),
  left and right, for every configuration of :data:`CONFIGS`: RWD (``fs_racecar_rwd``),
  passive viscous coupling (``fs_racecar_passive``), and the Haldex car (``fs_racecar``) with the
  ECU running YTC, YDC, YTDC, and SVC with the network estimate and with the oracle (the true
  slip-angle velocity);
* the autocross learning session for :data:`SESSION_CONFIGS` (passive, RWD, YTDC, SVC network
  and oracle), each as many laps as the thesis drove that configuration (table B.2: 52-55).

Every run is one job; jobs go to a local process pool (``spawn``: each worker loads the
compiled model from the on-disk cache), longest first, and report progress (laps of sessions
as they finish) through a queue. Each job returns small results: the maneuver's 100 Hz rows,
a session's lap summaries, the best lap's trace and the network's estimate over the held-out
autocross corner. :func:`write_report` redraws figures 5.1-5.10 and 5.12-5.15, the table 5.1
and B.2 equivalents, and the thesis's published numbers beside ours.
"""

from __future__ import annotations

import math
import os
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from dil_app.analysis import thesis_results as TR
from dil_app.errors import ConfigError, DilError
from dil_app.proc import (child_args, child_start, cpu_seconds, ignore_signals, load_average, lost_workers,
                          peak_memory, pool_worker_signals, stop_signals, worker_job)

# ----------------------------------------------------------------------------- configurations


@dataclass(frozen=True)
class Config:
    """One vehicle configuration of the study."""

    key: str
    label: str  # the thesis's legend where it has one
    vehicle: str  # shipped vehicle file
    controller: str | None = None  # ECU controller; None = fixed Haldex command (or no Haldex)
    estimator: str = "oracle"  # slip-angle-velocity estimator for the ECU: net | oracle
    short: str = ""

    @property
    def name(self) -> str:
        """The short name (the key when there is none)."""
        return self.short or self.key


CONFIGS: dict[str, Config] = {c.key: c for c in (
    Config("rwd", "Rear Wheel Drive Only", "fs_racecar_rwd", short="RWD"),
    Config("passive", "Passive Center Coupling", "fs_racecar_passive", short="passive"),
    Config("ytc", "Yaw Target Control", "fs_racecar", "ytc", short="YTC"),
    Config("ydc", "Yaw Damping Control", "fs_racecar", "ydc", short="YDC"),
    Config("ytdc", "Yaw Target & Damping Control", "fs_racecar", "ytdc", short="YTDC"),
    Config("svc-net", "Slip Velocity Control (network)", "fs_racecar", "svc", "net", short="SVC net"),
    Config("svc-oracle", "Slip Velocity Control (oracle)", "fs_racecar", "svc", "oracle", short="SVC oracle"),
)}
SESSION_CONFIGS = ("passive", "rwd", "ytdc", "svc-net", "svc-oracle")  # table 5.1's order (p. 79)
REPEAT_NUDGE = 1e-3  # [-] the autopilot's learning rate, relative, per repeat of a session
MANEUVERS = ("corner_exit", "lane_change", "step_steer")  # thesis 4.3.0.2-4.3.0.4
SIDES = ("left", "right")
COURSE = "autocross_2007"
COLORS = {"rwd": "tab:gray", "passive": "tab:blue", "ytc": "tab:olive", "ydc": "tab:brown",
          "ytdc": "tab:red", "svc-net": "tab:green", "svc-oracle": "tab:purple"}
STYLES = {"svc-oracle": "--"}

# [s] rough wall time per job, only for ordering the jobs and the time-left estimate
COST_MANEUVER = 0.4
COST_LAP = 0.5  # fixed Haldex command
COST_LAP_ECU = 1.0  # the ECU in the loop about doubles a lap's cost (the full study's sessions, 2026-12)


@dataclass(frozen=True)
class Job:
    """One run of the study: a maneuver or a learning session of one configuration."""

    kind: str  # "maneuver" | "session"
    config: str
    maneuver: str = ""  # e.g. "lane_change_left"
    laps: int = 0
    course: str = COURSE
    # parameter changes of this run: (path, value) pairs; a path under ``ecu.estimators.`` changes
    # the estimators (vehicles/ecu/sensors.yaml), under ``ecu.`` otherwise the controller
    # calibration (vehicles/ecu/controllers.yaml), under ``driver.`` the maneuver
    # driver (driver.maneuver_driver.DRIVER_DEFAULTS), under ``autopilot.`` the learning
    # driver of the sessions (driver.autopilot.AutopilotParams), any other the vehicle file
    overrides: tuple[tuple[str, Any], ...] = ()
    repeat: int = 0  # a session's repeat (0: the study's own; k > 0: the autopilot nudged, see StudyPlan.repeats)

    @property
    def name(self) -> str:
        """The job's name in progress lines and reports."""
        if self.kind == "session" and self.repeat:
            return f"autocross {CONFIGS[self.config].name} ({self.laps} laps, repeat {self.repeat})"
        return f"{self.maneuver} {CONFIGS[self.config].name}" if self.kind == "maneuver" else \
            f"autocross {CONFIGS[self.config].name} ({self.laps} laps)"

    @property
    def cost(self) -> float:
        """The job's estimated cost (relative units, for ordering and the time left)."""
        return COST_MANEUVER if self.kind == "maneuver" else self.lap_cost * self.laps

    @property
    def lap_cost(self) -> float:
        """The estimated cost of one session lap (more with the ECU in the loop)."""
        return COST_LAP_ECU if CONFIGS[self.config].controller else COST_LAP


@dataclass(frozen=True)
class StudyPlan:
    """What a study runs: which maneuvers, sides and configurations, session laps, overrides, repeats."""

    maneuvers: tuple[str, ...] = MANEUVERS
    sides: tuple[str, ...] = SIDES
    maneuver_configs: tuple[str, ...] = tuple(CONFIGS)
    session_configs: tuple[str, ...] = SESSION_CONFIGS
    laps: int | None = None  # None: each configuration the thesis's count (table B.2)
    course: str = COURSE
    # parameter changes for every run: (path, value, vehicles); ``vehicles`` empty = every
    # configuration's car, else only the configurations on those vehicle files
    overrides: tuple[tuple[str, Any, tuple[str, ...]], ...] = ()
    # sessions per configuration: repeat k > 0 runs the same car with the autopilot's learning
    # rate times (1 + REPEAT_NUDGE k), a change no driver could feel, so the spread of the best
    # laps is the noise floor under any lap-time difference between configurations
    repeats: int = 1

    def overrides_for(self, config: str) -> tuple[tuple[str, Any], ...]:
        """Return the plan's overrides that apply to configuration ``config``'s vehicle file."""
        v = CONFIGS[config].vehicle
        return tuple((p, x) for p, x, only in self.overrides if not only or v in only)

    def validate(self) -> StudyPlan:
        """Check the plan's names and counts; return the plan, or raise DilError."""
        for k in (*self.maneuver_configs, *self.session_configs):
            if k not in CONFIGS:
                raise DilError(f"--configs: unknown configuration {k!r}; known: {', '.join(CONFIGS)}")
        for m in self.maneuvers:
            if m not in MANEUVERS:
                raise DilError(f"--maneuvers: unknown maneuver {m!r}; known: {', '.join(MANEUVERS)}")
        for s in self.sides:
            if s not in SIDES:
                raise DilError(f"--sides: unknown side {s!r}; known: left, right")
        if self.laps is not None and self.laps < 1:
            raise DilError(f"--laps: must be at least 1, got {self.laps}")
        if not 1 <= self.repeats <= 20:
            raise DilError(f"--repeat: must be 1 to 20 sessions per configuration, got {self.repeats}")
        return self

    def session_laps(self, config: str) -> int:
        """Return the number of laps of ``config``'s session (the plan's, else the thesis's, else 30)."""
        return self.laps or TR.session_laps(config) or 30

    def repeat_overrides(self, config: str, k: int) -> tuple[tuple[str, Any], ...]:
        """Repeat ``k``'s overrides: the plan's, with the autopilot's learning rate nudged."""
        over = self.overrides_for(config)
        if k == 0:
            return over
        from dil_app.driver.autopilot import AutopilotParams

        base = dict(over).get("autopilot.learn_rate", AutopilotParams().learn_rate)
        rest = tuple(o for o in over if o[0] != "autopilot.learn_rate")
        return (*rest, ("autopilot.learn_rate", float(base) * (1.0 + REPEAT_NUDGE * k)))

    def jobs(self) -> list[Job]:
        """Return the plan's jobs, the most costly first."""
        out = [Job("session", c, laps=self.session_laps(c), course=self.course,
                   overrides=self.repeat_overrides(c, k), repeat=k)
               for c in self.session_configs for k in range(max(1, self.repeats))]
        out += [Job("maneuver", c, f"{m}_{s}", overrides=self.overrides_for(c)) for m in self.maneuvers
                for s in self.sides for c in self.maneuver_configs]
        return sorted(out, key=lambda j: -j.cost)  # longest first: the pool finishes together


def quick_plan(laps: int = 5) -> StudyPlan:
    """A small study: every maneuver and configuration to the left, sessions of ``laps`` laps."""
    return StudyPlan(sides=("left",), laps=laps)


# ----------------------------------------------------------------------------- one job (in a worker)


@dataclass
class ManeuverRun:
    """A maneuver job's result (or its error) and its wall time [s]."""

    job: Job
    result: Any  # driver.maneuver_driver.ManeuverResult (rows at 100 Hz, ECU rows, figures)
    wall: float
    error: str = ""


@dataclass
class SessionRun:
    """A session job's laps, best-lap traces (or its error) and its wall time [s]."""

    job: Job
    laps: list[dict]  # number, time, penalty, total, valid, finished, sectors, cones, reason
    best: dict | None  # the best lap's trace: t, x, y, speed, beta, ay (100 Hz)
    corner: dict | None  # the best lap over the held-out corner: t, est, truth (ECU with the network)
    wall: float
    error: str = ""

    def best_lap(self) -> dict | None:
        """Return the fastest finished, valid lap (by total time), or None."""
        ok = [x for x in self.laps if x["finished"] and x["valid"]]
        return min(ok, key=lambda x: x["total"]) if ok else None


def coupling_for(cfg: Config, car, overrides: tuple[tuple[str, Any], ...] = ()):
    """Return the coupling source of configuration ``cfg`` on ``car``, with the ``ecu.`` overrides."""
    from dil_app.vehicle.coupling_source import FixedCoupling

    if cfg.controller is None:
        return FixedCoupling(0.0)  # RWD has no coupling; the viscous coupling takes no command
    from dil_app.config.ecu_calibration import load_ecu, load_estimator_calibration
    from dil_app.ecu.ecu import EcuConfig

    est = {p[len("ecu.estimators."):]: v for p, v in overrides if p.startswith("ecu.estimators.")}
    ctl = {p: v for p, v in overrides if p.startswith("ecu.") and not p.startswith("ecu.estimators.")}
    estimators = controllers = None
    if est:  # the estimators: section of vehicles/ecu/sensors.yaml
        from dil_app.schema import build

        base = load_estimator_calibration()
        fields = {f: getattr(base, f) for f in base.__dataclass_fields__}
        estimators = build(type(base), {**fields, **est}, "--set", "ecu.estimators")
    if ctl:  # vehicles/ecu/controllers.yaml
        from dil_app.analysis.sweep import calibration

        controllers = calibration(ctl)
    return load_ecu(car, EcuConfig(controller=cfg.controller, estimator=cfg.estimator),
                    controllers=controllers, estimators=estimators)


def car_for(cfg: Config, overrides: tuple[tuple[str, Any], ...] = ()):
    """Return the car of configuration ``cfg`` with the vehicle-file overrides applied."""
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.vehicle.pack import Car

    over = None
    values = {p: v for p, v in overrides if not p.startswith(("ecu.", "driver.", "autopilot."))}
    if values:
        from dil_app.analysis.sweep import vehicle_overrides

        over = vehicle_overrides(values)
    return Car.from_vehicle(load_vehicle(cfg.vehicle, over))


def autopilot_params(overrides: tuple[tuple[str, Any], ...] = ()):
    """The sessions' learning driver with the ``autopilot.`` overrides (None: the defaults)."""
    from dil_app.driver.autopilot import AutopilotParams

    values = {p[len("autopilot."):]: v for p, v in overrides if p.startswith("autopilot.")}
    if not values:
        return None
    known = [f.name for f in fields(AutopilotParams)]
    for k, v in values.items():
        if k not in known:
            raise ConfigError("--set", f"autopilot.{k}", f"unknown autopilot setting; known: {', '.join(known)}")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError("--set", f"autopilot.{k}", f"must be a finite number, got {v!r}")
    return replace(AutopilotParams(), **{k: float(v) for k, v in values.items()})


def _run_maneuver(job: Job) -> ManeuverRun:
    from dil_app.config.maneuver_file import load_maneuver
    from dil_app.driver.maneuver_driver import run_maneuver

    cfg = CONFIGS[job.config]
    t0 = time.perf_counter()
    car = car_for(cfg, job.overrides)
    source = coupling_for(cfg, car, job.overrides)
    try:
        driver = {p[len("driver."):]: v for p, v in job.overrides if p.startswith("driver.")}
        result = run_maneuver(car, load_maneuver(job.maneuver), source, driver=driver)
    finally:
        getattr(source, "close", lambda: None)()
    return ManeuverRun(job, result, time.perf_counter() - t0)


def _run_session(job: Job, report: Callable[[tuple], None]) -> SessionRun:
    from dil_app.analysis.compare import distance_along
    from dil_app.analysis.estimator_eval import HELDOUT_CORNER
    from dil_app.config.course_file import load_course
    from dil_app.ecu.ecu import SIGNALS
    from dil_app.runtime.session import learning_session
    from dil_app.vehicle import layout as L

    cfg = CONFIGS[job.config]
    t0 = time.perf_counter()
    car = car_for(cfg, job.overrides)
    course = load_course(job.course)
    source = coupling_for(cfg, car, job.overrides)
    laps: list[dict] = []
    kept: dict[str, Any] = {"best": None, "corner": None, "total": math.inf}

    def on_lap(lap) -> None:
        total = lap.time + lap.penalty
        laps.append({"number": lap.number, "time": float(lap.time), "penalty": float(lap.penalty),
                     "total": float(total), "valid": bool(lap.valid), "finished": bool(lap.finished),
                     "sectors": [float(v) for v in lap.sectors], "cones": int(lap.cones),
                     "reason": str(lap.reason), "max_beta": float(lap.max_beta)})
        out = lap.outputs
        if lap.finished and lap.valid and total < kept["total"] and out is not None and len(out):
            kept["total"] = total
            kept["best"] = {"t": out[:, L.O_TIME].copy(), "x": out[:, L.O_X].copy(), "y": out[:, L.O_Y].copy(),
                            "speed": out[:, L.O_SPEED].copy(), "beta": out[:, L.O_BETA].copy(),
                            "ay": out[:, L.O_AY].copy(), "number": lap.number}
            if lap.ecu is not None and cfg.estimator == "net" and cfg.controller:
                s, _d = distance_along(course, out[:, L.O_TIME], out[:, L.O_X], out[:, L.O_Y])
                sel = (s >= HELDOUT_CORNER[0]) & (s <= HELDOUT_CORNER[1])
                if sel.any():
                    kept["corner"] = {"t": out[sel, L.O_TIME].copy(),
                                      "est": lap.ecu[sel, SIGNALS.index("slip_rate_est")].copy(),
                                      "truth": out[sel, L.O_BETA_RATE].copy(), "number": lap.number,
                                      "s": HELDOUT_CORNER}
        lap.outputs = None  # bounded memory: nothing else of the lap is kept
        lap.ecu = None
        report(("lap", job, lap.number, float(total) if lap.finished else math.nan))

    try:
        learning_session(car, course, job.laps, source, params=autopilot_params(job.overrides),
                         on_lap=on_lap, record=True)
    finally:
        getattr(source, "close", lambda: None)()
    return SessionRun(job, laps, kept["best"], kept["corner"], time.perf_counter() - t0)


_QUEUE = None  # the progress queue of this worker process (set by the pool initializer)


def _init_worker(queue, parent: int, by_main_thread: bool) -> None:
    """A pool worker: ordinary scheduling, gone with the study's process; the terminal's signals left
    to the study's process, SIGTERM ends the worker cleanly (:func:`dil_app.proc.pool_worker_signals`)."""
    global _QUEUE
    child_start(parent, by_main_thread)  # ordinary scheduling; exits when the study's process goes
    _QUEUE = queue
    pool_worker_signals()


def _init_manager(parent: int, by_main_thread: bool) -> None:
    """The progress manager: ordinary scheduling, gone with the study's process, deaf to the stop signals."""
    child_start(parent, by_main_thread)
    _ignore_stop_signals()


def _ignore_stop_signals() -> None:
    """The progress manager leaves the stop signals (SIGINT, SIGTERM, SIGHUP; Windows: SIGINT,
    SIGBREAK) to the study's process (Ctrl-C and a terminal's hang-up reach the whole process
    group): that one stops between runs and shuts its children down."""
    ignore_signals(stop_signals())


def run_job(job: Job) -> ManeuverRun | SessionRun:
    """Run one job; never raises: a failure is the job's result, with its reason."""
    def report(msg: tuple) -> None:
        if _QUEUE is not None:
            _QUEUE.put(msg)
        elif _LOCAL_REPORT is not None:
            _LOCAL_REPORT(msg)

    t0 = time.perf_counter()
    try:
        return _run_maneuver(job) if job.kind == "maneuver" else _run_session(job, report)
    except Exception as e:  # noqa: BLE001 - one failed run must not end the study
        msg = f"{type(e).__name__}: {' '.join(str(e).split())}"
        tb = traceback.extract_tb(e.__traceback__)
        if tb:
            msg += f" (at {Path(tb[-1].filename).name}:{tb[-1].lineno})"
        wall = time.perf_counter() - t0
        return ManeuverRun(job, None, wall, msg) if job.kind == "maneuver" else SessionRun(job, [], None, None,
                                                                                          wall, msg)


_LOCAL_REPORT: Callable[[tuple], None] | None = None


# ----------------------------------------------------------------------------- the study


@dataclass
class StudyResult:
    """Everything a study ran, with its wall time and machine figures."""

    plan: StudyPlan
    maneuvers: dict[tuple[str, str], ManeuverRun]  # (config, maneuver_side) -> run
    sessions: dict[str, SessionRun]
    wall: float  # [s]
    workers: int
    cpu: str = field(default_factory=lambda: f"{os.cpu_count()} cores")
    cpu_s: float = math.nan  # [s] CPU time of the study (all processes)
    load: str = ""  # the machine's load averages (1, 5, 15 min) when the study ended
    repeats: dict[str, list[SessionRun]] = field(default_factory=dict)  # config -> repeats 1.. (plan.repeats)
    lost: str = ""  # a worker process ended under a run (SIGTERM, ...): the study stopped there


def _clock(seconds: float) -> str:
    s = round(max(seconds, 0.0))
    return f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s"


class Progress:
    """Counts finished runs and laps and estimates the time left from the work done so far."""

    def __init__(self, jobs: Sequence[Job], say: Callable[[str], None]):
        self.total = sum(j.cost for j in jobs)
        self.runs = len(jobs)
        self.laps_total = sum(j.laps for j in jobs if j.kind == "session")
        self.done_cost = 0.0
        self.done_runs = 0
        self.laps = 0
        self.say = say
        self.t0 = time.perf_counter()

    def _line(self, what: str) -> None:
        el = time.perf_counter() - self.t0
        left = el * (self.total - self.done_cost) / self.done_cost if self.done_cost > 0 else math.nan
        eta = f"~{_clock(left)} left" if math.isfinite(left) else "estimating"
        self.say(f"[{_clock(el):>6s}] {self.done_runs}/{self.runs} runs, {self.laps}/{self.laps_total} laps, "
                 f"{eta} | {what}")

    def lap(self, job: Job, number: int, total: float) -> None:
        """Count a finished session lap and print it (lap 1, every 10th and the last)."""
        self.laps += 1
        self.done_cost += job.lap_cost
        if number == 1 or number % 10 == 0 or number == job.laps:
            t = f"{total:.3f} s" if math.isfinite(total) else "DNF"
            self._line(f"{job.name}: lap {number} {t}")

    def finished(self, run: ManeuverRun | SessionRun) -> None:
        """Count a finished run and print its result."""
        self.done_runs += 1
        job = run.job
        if job.kind == "maneuver":
            self.done_cost += job.cost
            what = f"failed: {run.error}" if run.error else run.result.status
        else:
            self.done_cost += max(job.cost - job.lap_cost * len(run.laps), 0.0)
            b = run.best_lap()
            what = f"failed: {run.error}" if run.error else (
                f"best {b['total']:.3f} s on lap {b['number']}" if b else "no valid lap")
        self._line(f"{job.name}: {what} ({run.wall:.1f} s)")


def run_study(plan: StudyPlan, workers: int | None = None,
              say: Callable[[str], None] | None = print,
              stop: Callable[[], bool] | None = None) -> StudyResult:
    """Run every job of ``plan`` over ``workers`` processes (default: the machine's cores).

    ``stop`` (a signal, say) is asked between runs: once it says so no run is started, the
    runs already started finish; the result then holds only the runs done.
    """
    global _LOCAL_REPORT
    plan.validate()
    jobs = plan.jobs()
    workers = max(1, min(workers or os.cpu_count() or 1, len(jobs)))
    out = say or (lambda s: None)
    prog = Progress(jobs, out)
    out(f"study: {len(jobs)} runs ({sum(j.kind == 'maneuver' for j in jobs)} maneuvers, "
        f"{sum(j.kind == 'session' for j in jobs)} learning sessions, {prog.laps_total} laps) "
        f"on {workers} worker{'s' if workers > 1 else ''}")
    results: list[ManeuverRun | SessionRun] = []

    def handle(msg: tuple) -> None:
        if msg[0] == "lap":
            prog.lap(msg[1], msg[2], msg[3])

    t0 = time.perf_counter()
    cpu0 = _cpu_seconds()
    lost = ""
    if workers == 1:
        _LOCAL_REPORT = handle
        try:
            for j in jobs:
                if stop is not None and stop():
                    break
                r = run_job(j)
                results.append(r)
                prog.finished(r)
        finally:
            _LOCAL_REPORT = None
    else:
        import multiprocessing
        import queue as Q
        from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
        from concurrent.futures.process import BrokenProcessPool

        from multiprocessing.managers import SyncManager

        ctx = multiprocessing.get_context("spawn")
        # the progress queue's manager and the pool's workers watch this process: kill -9 of
        # dil study left all of them (and multiprocessing's resource tracker) running for good;
        # they leave the stop signals to it
        manager = SyncManager(ctx=ctx)
        manager.start(_init_manager, child_args())
        try:
            queue = manager.Queue()
            with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                                     initargs=(queue, *child_args())) as ex:
                pending = {ex.submit(worker_job, run_job, j) for j in jobs}
                processes = dict(getattr(ex, "_processes", None) or {})  # started by the submits (spawn)
                stopping = False
                try:
                    while pending:
                        done, pending = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
                        while True:
                            try:
                                handle(queue.get_nowait())
                            except Q.Empty:
                                break
                        for f in done:
                            if f.cancelled():
                                continue
                            try:
                                r = f.result()
                            except BrokenProcessPool:  # a worker ended (SIGTERM): the runs not done stay so
                                lost = lost_workers(processes)
                                continue
                            results.append(r)
                            prog.finished(r)
                        if lost:
                            out(f"study stopped: {lost}")
                            break
                        if not stopping and stop is not None and stop():
                            stopping = True
                            for f in pending:
                                f.cancel()  # the ones not started; the running ones finish
                            pending = {f for f in pending if not f.cancelled()}
                except BaseException:  # interrupted at once (a second signal): no run is waited for
                    for p in list((getattr(ex, "_processes", None) or {}).values()):
                        p.kill()  # they ignore the terminal's signals
                    raise
        finally:
            manager.shutdown()
    wall = time.perf_counter() - t0
    cpu = _cpu_seconds() - cpu0
    man = {(r.job.config, r.job.maneuver): r for r in results if isinstance(r, ManeuverRun)}
    ses = {r.job.config: r for r in results if isinstance(r, SessionRun) and r.job.repeat == 0}
    reps: dict[str, list[SessionRun]] = {}
    for r in sorted((r for r in results if isinstance(r, SessionRun) and r.job.repeat), key=lambda r: r.job.repeat):
        reps.setdefault(r.job.config, []).append(r)
    out(f"study done: {len(results)} runs in {_clock(wall)} wall ({wall:.1f} s; {cpu:.0f} s CPU{_memory()})")
    return StudyResult(plan=plan, maneuvers=man, sessions=ses, wall=wall, workers=workers, cpu_s=cpu,
                       load=_load(), repeats=reps, lost=lost)


def _cpu_seconds() -> float:
    """[s] CPU time of this process and its finished children (the pool's workers, once shut down;
    on Windows, which keeps no children's times, this process only: :func:`dil_app.proc.cpu_seconds`)."""
    return cpu_seconds()[0]


# ----------------------------------------------------------------------------- figures of the runs


def _rows(run: ManeuverRun | None):
    return None if run is None or run.result is None or not len(run.result.rows) else run.result.rows


def peak_command(run: ManeuverRun) -> float:
    """[MBengt] the largest coupling command: the ECU's shaped command, else the model's input."""
    from dil_app.vehicle import layout as L

    r = run.result
    if r is None:
        return math.nan
    if r.ecu is not None and len(r.ecu):
        from dil_app.ecu.ecu import SIGNALS

        return float(np.max(r.ecu[:, SIGNALS.index("cmd_shaped")]))
    return float(np.max(r.rows[:, L.O_CPL_COMMAND])) if len(r.rows) else math.nan


def held_beta(run: ManeuverRun, after: tuple[float, float] = (0.5, 2.5)) -> float:
    """[rad] mean |body slip| from 0.5 s to 2.5 s after the corner exit's throttle ("exit") event."""
    from dil_app.vehicle import layout as L

    rows = _rows(run)
    t_exit = run.result.event_times.get("exit") if rows is not None else None
    if rows is None or t_exit is None:
        return math.nan
    t = rows[:, L.O_TIME]
    m = (t >= t_exit + after[0]) & (t <= t_exit + after[1])
    return float(np.mean(np.abs(rows[m, L.O_BETA]))) if m.any() else math.nan


def our_value(run: ManeuverRun | None, quantity: str) -> float | str:
    """Our figure for one of the thesis's quantities (see thesis_results.Published.quantity)."""
    if run is None:
        return math.nan
    if run.error:
        return "failed"
    if quantity == "outcome":
        return run.result.status
    if quantity == "peak_cpl_command":
        return peak_command(run)
    if quantity == "held_beta":
        return held_beta(run)
    f = run.result.figures
    return getattr(f, quantity) if f is not None else math.nan


def difference(thesis: TR.Published, ours: float | str, bound: str | None = None) -> str:
    """The difference stated plainly."""
    if thesis.quantity == "outcome":
        if not isinstance(ours, str):
            return "not run"
        ok = ours == "completed"
        return ("agrees: lost control here too" if not ok else "differs: our car completes it")
    if isinstance(ours, str) or not math.isfinite(ours):
        return "no figure (the run did not give one)"
    u = thesis.unit
    if bound == "at most":
        return f"within the bound ({ours:.0f} <= {thesis.value:.0f} {u})" if ours <= thesis.value else \
            f"exceeds the bound by {ours - thesis.value:.0f} {u}"
    if bound == "above":
        return f"as stated (above {thesis.value:.0f} {u})" if ours > thesis.value else \
            f"ours stays {thesis.value - ours:.0f} {u} below the thesis's {thesis.value:.0f} {u}"
    d = ours - thesis.value
    pct = 100.0 * d / thesis.value if thesis.value else math.nan
    word = "higher" if d > 0 else "lower"
    return f"{abs(d):.3g} {u} {word} ({pct:+.0f} %)"


# ----------------------------------------------------------------------------- tables


def maneuver_rows(res: StudyResult) -> tuple[list[str], list[list[Any]]]:
    """Return the headers and rows of the maneuver figures table, one row per maneuver and configuration."""
    headers = ["maneuver", "configuration", "result", "peak beta [rad]", "peak dbeta/dt [rad/s]",
               "yaw-rate rise [s]", "overshoot [%]", "peak ay [m/s^2]", "settled ay [m/s^2]",
               "lateral dev. [m]", "peak command [MBengt]"]
    rows = []
    for m in res.plan.maneuvers:
        for s in res.plan.sides:
            for c in res.plan.maneuver_configs:
                run = res.maneuvers.get((c, f"{m}_{s}"))
                if run is None:
                    continue
                if run.error or run.result.figures is None:
                    rows.append([f"{m}_{s}", CONFIGS[c].name, run.error[:60] or run.result.status]
                                + [math.nan] * 8)
                    continue
                f = run.result.figures
                rows.append([f"{m}_{s}", CONFIGS[c].name, run.result.status, f.peak_beta, f.peak_beta_rate,
                             f.yaw_rate_rise_time, f.yaw_rate_overshoot, f.peak_ay, f.settled_ay,
                             f.lateral_deviation, peak_command(run)])
    return headers, rows


def published_rows(res: StudyResult) -> tuple[list[str], list[list[Any]]]:
    """The thesis's maneuver numbers (5.1.1-5.1.3) beside ours, left and right, and the difference."""
    sides = res.plan.sides
    headers = ["maneuver", "configuration", "quantity", "thesis", *[f"ours {s}" for s in sides],
               f"difference ({sides[0]})", "thesis says (section, page)"]
    rows = []
    for p in TR.MANEUVER_NUMBERS:
        if p.maneuver not in res.plan.maneuvers:
            continue
        keys = [c for c in res.plan.maneuver_configs if TR.thesis_key(c) == p.config]
        for c in keys:
            ours = [our_value(res.maneuvers.get((c, f"{p.maneuver}_{s}")), p.quantity) for s in sides]
            thesis = "not able to perform" if p.quantity == "outcome" else \
                f"{TR.BOUNDS.get((p.config, p.quantity), '')} {p.value:g} {p.unit}".strip()
            cells = [o if isinstance(o, str) else (f"{o:.3f}" if math.isfinite(o) else "–") for o in ours]
            diff = difference(p, ours[0], TR.BOUNDS.get((p.config, p.quantity)))
            first = res.maneuvers.get((c, f"{p.maneuver}_{sides[0]}"))
            if p.quantity != "outcome" and first is not None and first.result is not None \
                    and first.result.status != "completed":
                diff = f"not comparable: our run {first.result.status}"
            rows.append([p.maneuver, CONFIGS[c].name, p.quantity, thesis, *cells, diff,
                         f"\"{p.quote}\" ({p.source})" + (f"; {p.note}" if p.note else "")])
    return headers, rows


def table_5_1(res: StudyResult) -> tuple[list[str], list[list[Any]]]:
    """Return the headers and rows of table 5.1: best lap times, the thesis's against ours."""
    headers = ["configuration", "thesis best [s]", "thesis laps", "ours best [s]", "ours laps",
               "difference [s]", "difference [%]", "thesis first [s]", "ours first [s]", "ours laps run"]
    rows = []
    for c in res.plan.session_configs:
        run = res.sessions.get(c)
        th = TR.TABLE_5_1.get(TR.thesis_key(c))
        if run is None:
            continue
        b = run.best_lap()
        first = run.laps[0]["total"] if run.laps and run.laps[0]["finished"] else math.nan
        ours = b["total"] if b else math.nan
        d = ours - th.time if th and b else math.nan
        rows.append([CONFIGS[c].label, th.time if th else math.nan, th.laps if th else "–",
                     ours, b["number"] if b else ("failed" if run.error else "no valid lap"),
                     f"{d:+.3f}" if math.isfinite(d) else "–",
                     f"{100 * d / th.time:+.2f}" if th and math.isfinite(d) else "–",
                     TR.FIRST_LAP if th else math.nan, first, len(run.laps)])
    return headers, rows


def noise_table(res: StudyResult) -> tuple[list[str], list[list[Any]]]:
    """Each configuration's best lap over its repeated sessions (``StudyPlan.repeats``): the runs,
    their mean and spread (max - min), and the laps each took to its best."""
    cfgs = [c for c in res.plan.session_configs if c in res.sessions and res.repeats.get(c)]
    n = max([1 + len(res.repeats[c]) for c in cfgs] + [1])
    headers = ["configuration", *[f"run {k + 1} [s]" for k in range(n)], "mean [s]", "spread [s]",
               "laps to best"]
    rows = []
    for c in cfgs:
        runs = [res.sessions[c], *res.repeats[c]]
        best = [r.best_lap() for r in runs]
        t = [b["total"] for b in best if b]
        cells = [f"{b['total']:.3f}" if b else "no valid lap" for b in best] + ["–"] * (n - len(best))
        rows.append([CONFIGS[c].label, *cells, f"{np.mean(t):.3f}" if t else "–",
                     f"{max(t) - min(t):.3f}" if len(t) > 1 else "–",
                     ", ".join(str(b["number"]) if b else "–" for b in best)])
    return headers, rows


def table_b2(res: StudyResult) -> tuple[list[str], list[list[Any]]]:
    """Return the headers and rows of table B.2: every lap's time, the thesis's against ours."""
    cfgs = [c for c in res.plan.session_configs if c in res.sessions]
    n = max([len(res.sessions[c].laps) for c in cfgs] + [0])  # the laps we drove (the thesis's count by default)
    headers = ["lap"] + [h for c in cfgs for h in (f"{CONFIGS[c].name} thesis", f"{CONFIGS[c].name} ours")]
    rows = []
    for k in range(n):
        row: list[Any] = [k + 1]
        for c in cfgs:
            th = TR.TABLE_B2.get(TR.thesis_key(c), ())
            laps = res.sessions[c].laps
            row.append(th[k] if k < len(th) else math.nan)
            if k < len(laps):
                x = laps[k]
                row.append(f"{x['total']:.3f}" + ("" if x["valid"] else " (invalid)") if x["finished"] else "DNF")
            else:
                row.append(math.nan)
        rows.append(row)
    return headers, rows


# ----------------------------------------------------------------------------- the figures


@dataclass(frozen=True)
class FigureSpec:
    """One of the thesis's chapter-5 figures, redrawn from our runs."""

    number: str  # "5.1"
    maneuver: str  # corner_exit | lane_change | step_steer | autocross
    title: str
    quantity: str  # key of QUANTITIES, or "lateral" / "estimate"
    configs: tuple[str, ...]  # whose runs it overlays (those the study ran)
    window: tuple[float, float]  # [s] the thesis's time axis
    anchor: tuple[str, float] | None = None  # (our event, its time on the thesis's axis): shifts the window
    ylabel: str = ""


ALL = ("rwd", "passive", "ytdc", "svc-net", "svc-oracle")
FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec("5.1", "corner_exit", "Corner exit maneuver - slip angle", "beta", ALL, (0.0, 7.0),
               ylabel="Slip Angle (rad)"),
    FigureSpec("5.2", "corner_exit", "Corner exit maneuver - slip angle velocity", "beta_rate", ALL, (3.5, 7.5),
               ylabel="Slip Angle Velocity (rad/s)"),
    FigureSpec("5.3", "lane_change", "Accelerating lane change - slip angle", "beta", ALL, (4.0, 7.5),
               ("sine", 4.5), "Slip Angle (rad)"),
    FigureSpec("5.4", "lane_change", "Accelerating lane change - slip angle velocity", "beta_rate", ALL,
               (4.0, 7.5), ("sine", 4.5), "Slip Angle Velocity (rad/s)"),
    FigureSpec("5.5", "lane_change", "Accelerating lane change - yaw rate", "yaw_rate", ALL, (4.0, 7.5),
               ("sine", 4.5), "Yaw Rate (rad/s)"),
    FigureSpec("5.6", "lane_change", "Accelerating lane change - lateral deviation", "lateral", ALL, (4.0, 7.5),
               ("sine", 4.5), "Lateral Deviation (m)"),
    FigureSpec("5.7", "lane_change", "Accelerating lane change - center coupling stiffness command", "command",
               ("ytc", "ydc", "ytdc", "svc-net", "svc-oracle"), (4.0, 7.5), ("sine", 4.5),
               "Center Coupling Stiffness Command (MBengt)"),
    FigureSpec("5.8", "step_steer", "Accelerating step steer - slip angle", "beta", ALL, (3.0, 7.5),
               ylabel="Slip Angle (rad)"),
    FigureSpec("5.9", "step_steer", "Accelerating step steer - yaw rate", "yaw_rate", ALL, (3.0, 7.5),
               ylabel="Yaw Rate (rad/s)"),
    FigureSpec("5.10", "step_steer", "Accelerating step steer - lateral acceleration", "ay", ALL, (3.0, 7.5),
               ylabel="Acceleration (m/s2)"),
    FigureSpec("5.12", "corner_exit", "Simulated and estimated slip angle velocity, corner exit", "estimate",
               ("svc-net",), (0.0, 9.0), ylabel="Slip Angle Velocity (rad/s)"),
    FigureSpec("5.13", "step_steer", "Simulated and estimated slip angle velocity, accelerating step steer",
               "estimate", ("svc-net",), (2.0, 10.0), ylabel="Slip Angle Velocity (rad/s)"),
    FigureSpec("5.14", "lane_change", "Simulated and estimated slip angle velocity, accelerating lane change",
               "estimate", ("svc-net",), (3.0, 8.0), ("sine", 4.5), "Slip Angle Velocity (rad/s)"),
    FigureSpec("5.15", "autocross", "Simulated and estimated slip angle velocity, autocross turn", "estimate",
               ("svc-net",), (0.0, 0.0), ylabel="Slip Angle Velocity (rad/s)"),
)


def _series(run: ManeuverRun, quantity: str) -> tuple[np.ndarray, np.ndarray]:
    from dil_app.vehicle import layout as L

    rows = run.result.rows
    t = rows[:, L.O_TIME]
    if quantity == "command":
        if run.result.ecu is not None and len(run.result.ecu):
            from dil_app.ecu.ecu import SIGNALS

            return run.result.ecu[:, 0], run.result.ecu[:, SIGNALS.index("cmd_shaped")]
        return t, rows[:, L.O_CPL_COMMAND]
    col = {"beta": L.O_BETA, "beta_rate": L.O_BETA_RATE, "yaw_rate": L.O_YAW_RATE, "ay": L.O_AY}[quantity]
    return t, rows[:, col]


def _lateral(run: ManeuverRun, side: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Time, position along the heading at the sine's start [m] and lateral deviation [m] (figure 5.6)."""
    from dil_app.vehicle import layout as L

    rows = run.result.rows
    t = rows[:, L.O_TIME]
    t_sine = run.result.event_times.get("sine", 0.0)
    k = min(int(np.searchsorted(t, t_sine)), len(t) - 1)
    h = float(rows[k, L.O_YAW] + rows[k, L.O_BETA])
    dx, dy = rows[:, L.O_X] - rows[k, L.O_X], rows[:, L.O_Y] - rows[k, L.O_Y]
    along = math.cos(h) * dx + math.sin(h) * dy + float(np.hypot(rows[k, L.O_X], rows[k, L.O_Y]))
    lat = (-math.sin(h) * dx + math.cos(h) * dy) * (1.0 if side == "left" else -1.0)
    return t, along, lat


def _window(spec: FigureSpec, runs: list[ManeuverRun]) -> tuple[float, float]:
    t0, t1 = spec.window
    if spec.anchor is None:
        return t0, t1
    label, at = spec.anchor
    times = [r.result.event_times[label] for r in runs if label in r.result.event_times]
    if not times:
        return t0, t1
    return min(times) - (at - t0), max(times) + (t1 - at)


def figure_list(res: StudyResult) -> list[tuple[FigureSpec, str]]:
    """The (figure, side) pairs this study can draw: a maneuver figure needs at least one of its runs."""
    out = []
    for spec in FIGURES:
        if spec.maneuver == "autocross":
            if any(res.sessions.get(c) and res.sessions[c].corner for c in spec.configs):
                out.append((spec, ""))
            continue
        if spec.maneuver not in res.plan.maneuvers:
            continue
        for side in res.plan.sides:
            if any(_rows(res.maneuvers.get((c, f"{spec.maneuver}_{side}"))) is not None for c in spec.configs):
                out.append((spec, side))
    return out


def draw(spec: FigureSpec, side: str, res: StudyResult):
    """The matplotlib figure of ``spec`` for one side."""
    from dil_app.analysis.report import figure

    fig, ax = figure(7.5, 4.0)
    if spec.maneuver == "autocross":
        c = next(c for c in spec.configs if res.sessions.get(c) and res.sessions[c].corner)
        k = res.sessions[c].corner
        ax.plot(k["t"], k["truth"], color="black", lw=1.3, label="Slip Angle Velocity")
        ax.plot(k["t"], k["est"], color="tab:red", lw=1.0, label="Slip Angle Velocity Estimate")
        ax.set_title(f"Figure {spec.number}: {spec.title}\n({CONFIGS[c].name}, lap {k['number']}, "
                     f"s {k['s'][0]:.0f}-{k['s'][1]:.0f} m)", fontsize=9)
        ax.set_xlabel("Time (s)")
    else:
        runs = [(c, res.maneuvers[(c, f"{spec.maneuver}_{side}")]) for c in spec.configs
                if _rows(res.maneuvers.get((c, f"{spec.maneuver}_{side}"))) is not None]
        t0, t1 = _window(spec, [r for _c, r in runs])
        if spec.quantity == "estimate":
            from dil_app.analysis.estimator_eval import series

            c, run = runs[0]
            if run.result.ecu is not None:
                t, est, truth, _g = series(run.result.rows, run.result.ecu)
                m = (t >= t0) & (t <= t1)
                ax.plot(t[m], truth[m], color="black", lw=1.3, label="Slip Angle Velocity")
                ax.plot(t[m], est[m], color="tab:red", lw=1.0, label="Slip Angle Velocity Estimate")
        else:
            spans = []  # value ranges of the runs that stayed in control: the axis the thesis would draw
            for c, run in runs:
                status = "" if run.result.status == "completed" else f" ({run.result.status})"
                kw = {"color": COLORS.get(c), "ls": STYLES.get(c, "-"), "lw": 1.1,
                      "label": CONFIGS[c].label + status}
                if spec.quantity == "lateral":
                    t, along, lat = _lateral(run, side)
                    m = (t >= t0) & (t <= t1)
                    ax.plot(along[m], lat[m], **kw)
                else:
                    t, y = _series(run, spec.quantity)
                    m = (t >= t0) & (t <= t1)
                    ax.plot(t[m], y[m], **kw)
                    if not status and m.any():
                        spans.append((float(np.min(y[m])), float(np.max(y[m]))))
            if spans and len(spans) < len(runs):  # a run that spun would flatten the others to a line
                lo, hi = min(a for a, _b in spans), max(b for _a, b in spans)
                pad = 0.25 * (hi - lo) or 0.1
                ax.set_ylim(lo - pad, hi + pad)
        ax.set_xlabel("Position (m)" if spec.quantity == "lateral" else "Time (s)")
        ax.set_title(f"Figure {spec.number}: {spec.title} ({side})", fontsize=9)
    ax.set_ylabel(spec.ylabel)
    ax.grid(alpha=0.3)
    if ax.lines:
        ax.legend(fontsize=7)
    return fig


def _progression_figure(res: StudyResult):
    from dil_app.analysis.report import figure

    fig, ax = figure(8, 4.5)
    for c in res.plan.session_configs:
        run = res.sessions.get(c)
        if run is None or not run.laps:
            continue
        n = [x["number"] for x in run.laps if x["finished"]]
        v = [x["total"] for x in run.laps if x["finished"]]
        ax.plot(n, v, color=COLORS.get(c), ls=STYLES.get(c, "-"), marker=".", lw=1.0, label=f"{CONFIGS[c].name} ours")
        th = TR.TABLE_B2.get(TR.thesis_key(c))
        if th and c != "svc-oracle":
            ax.plot(range(1, len(th) + 1), th, color=COLORS.get(c), ls=":", lw=1.0,
                    label=f"{CONFIGS[c].name} thesis (B.2)")
    ax.set_xlabel("lap")
    ax.set_ylabel("lap time incl. penalties [s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("Autocross learning: lap-time progression (ours solid, thesis table B.2 dotted)", fontsize=9)
    return fig


def _aligned_best_laps(res: StudyResult):
    """(course, configurations with a best lap, their best laps aligned by distance, index of the fastest)."""
    from dil_app.analysis.compare import LapTrace, align
    from dil_app.config.course_file import load_course

    course = load_course(res.plan.course)
    cfgs = [c for c in res.plan.session_configs if res.sessions.get(c) and res.sessions[c].best]
    laps = [LapTrace(Path(c), {"label": CONFIGS[c].name}, res.sessions[c].best["t"],
                     {k: res.sessions[c].best[k] for k in ("x", "y", "speed", "beta", "ay")}) for c in cfgs]
    totals = [res.sessions[c].best_lap()["total"] for c in cfgs]
    ref = int(np.argmin(totals))
    return course, cfgs, align(laps, course, ds=1.0, ref=ref), ref


def _best_laps_figure(res: StudyResult):
    """Delta time of each configuration's best lap against the fastest, aligned by distance."""
    from dil_app.analysis.report import figure

    course, cfgs, al, ref = _aligned_best_laps(res)
    fig, (a1, a2) = figure(9, 5.5, rows=2)
    for i, c in enumerate(cfgs):
        kw = {"color": COLORS.get(c), "ls": STYLES.get(c, "-"), "lw": 1.0}
        a1.plot(al.s, al.delta[i], label=f"{CONFIGS[c].name} (lap {res.sessions[c].best['number']})", **kw)
        a2.plot(al.s, 3.6 * al.values(i, "speed"), **kw)
    a1.set_ylabel(f"delta to {CONFIGS[cfgs[ref]].name} [s]")
    a1.legend(fontsize=7)
    a1.grid(alpha=0.3)
    a2.set_ylabel("speed [km/h]")
    a2.set_xlabel("distance along the course [m]")
    a2.grid(alpha=0.3)
    a1.set_title("Best laps aligned by distance (dil compare's alignment)", fontsize=9)
    return fig


# ----------------------------------------------------------------------------- the interactive charts

# matplotlib's "tab:" colours as the page's CSS colours, so the charts and the --png figures agree
HEX = {"tab:gray": "#7f7f7f", "tab:blue": "#1f77b4", "tab:olive": "#bcbd22", "tab:brown": "#8c564b",
       "tab:red": "#d62728", "tab:green": "#2ca02c", "tab:purple": "#9467bd"}
STEP = 0.01  # [s] the charts' common time grid (the runs' rows are at 100 Hz)


def _hex(c: str) -> str:
    return HEX.get(COLORS.get(c, ""), "#333333")


def _figure_name(spec: FigureSpec, side: str) -> str:
    return f"fig_{spec.number.replace('.', '_')}" + (f"_{side}" if side else "")


def chart_of(spec: FigureSpec, side: str, res: StudyResult, png: bool = False):
    """The interactive chart of ``spec`` for one side: what :func:`draw` draws, on one x grid.

    The runs of a maneuver share a time grid (:data:`STEP`) over the thesis's window; its
    charts share a cursor (``sync`` = the maneuver and side). Figure 5.6 (lateral deviation
    against position) has an axis of its own, as does figure 5.15 (the autocross corner).
    None if there is nothing to draw.
    """
    from dil_app.analysis import html_report as H

    title = f"Figure {spec.number}: {spec.title}" + (f" ({side})" if side else "")
    name = _figure_name(spec, side) + ".png" if png else ""
    truth_est = ("Slip Angle Velocity", "Slip Angle Velocity Estimate")
    if spec.maneuver == "autocross":
        c = next(c for c in spec.configs if res.sessions.get(c) and res.sessions[c].corner)
        k = res.sessions[c].corner
        t = np.asarray(k["t"], float)
        return H.Chart(title, "Time (s)", spec.ylabel, t,
                       [H.Series(truth_est[0], np.asarray(k["truth"], float), "#000000", width=1.6),
                        H.Series(truth_est[1], np.asarray(k["est"], float), "#d62728")],
                       sync="autocross_corner", png=name,
                       caption=f"{CONFIGS[c].name}, lap {k['number']}, s {k['s'][0]:.0f}-{k['s'][1]:.0f} m")
    runs = [(c, res.maneuvers[(c, f"{spec.maneuver}_{side}")]) for c in spec.configs
            if _rows(res.maneuvers.get((c, f"{spec.maneuver}_{side}"))) is not None]
    if not runs:
        return None
    t0, t1 = _window(spec, [r for _c, r in runs])
    grid = t0 + STEP * np.arange(max(2, math.floor((t1 - t0) / STEP + 1e-9) + 1))
    sync = f"{spec.maneuver}_{side}"
    if spec.quantity == "estimate":
        from dil_app.analysis.estimator_eval import series

        _c, run = runs[0]
        if run.result.ecu is None:
            return None
        t, est, truth, _g = series(run.result.rows, run.result.ecu)
        return H.Chart(title, "Time (s)", spec.ylabel, grid,
                       [H.Series(truth_est[0], H.on_grid(grid, t, truth), "#000000", width=1.6),
                        H.Series(truth_est[1], H.on_grid(grid, t, est), "#d62728")], sync=sync, png=name)
    lines, spans = [], []
    xs = None
    if spec.quantity == "lateral":  # against the position along the sine's start heading, on a 0.05 m grid
        paths = []
        for c, run in runs:
            t, along, lat = _lateral(run, side)
            m = (t >= t0) & (t <= t1)
            paths.append((c, run, along[m], lat[m]))
        lo = min((float(a[0]) for _c, _r, a, _l in paths if len(a)), default=0.0)
        hi = max((float(a[-1]) for _c, _r, a, _l in paths if len(a)), default=1.0)
        xs = lo + 0.05 * np.arange(max(2, math.floor((hi - lo) / 0.05) + 1))
        for c, run, a, lat in paths:
            order = np.argsort(a, kind="stable")
            lines.append((c, run, H.on_grid(xs, a[order], lat[order])))
        sync = f"{spec.maneuver}_{side}_position"
    else:
        xs = grid
        for c, run in runs:
            t, y = _series(run, spec.quantity)
            v = H.on_grid(grid, t, y)
            lines.append((c, run, v))
            if run.result.status == "completed" and np.isfinite(v).any():
                spans.append((float(np.nanmin(v)), float(np.nanmax(v))))
    y_range = None
    if spans and len(spans) < len(runs):  # a run that spun would flatten the others to a line
        lo, hi = min(a for a, _b in spans), max(b for _a, b in spans)
        pad = 0.25 * (hi - lo) or 0.1
        y_range = (lo - pad, hi + pad)
    series = [H.Series(CONFIGS[c].label + ("" if run.result.status == "completed" else f" ({run.result.status})"),
                       v, _hex(c), dash=STYLES.get(c) == "--") for c, run, v in lines]
    return H.Chart(title, "Position (m)" if spec.quantity == "lateral" else "Time (s)", spec.ylabel, xs, series,
                   sync=sync, y_range=y_range, png=name)


def _progression_chart(res: StudyResult, png: bool = False):
    from dil_app.analysis import html_report as H

    cfgs = [c for c in res.plan.session_configs if res.sessions.get(c) and res.sessions[c].laps]
    n = max([len(res.sessions[c].laps) for c in cfgs] + [len(TR.TABLE_B2.get(TR.thesis_key(c)) or ()) for c in cfgs])
    laps = np.arange(1, n + 1, dtype=float)
    series = []
    for c in cfgs:
        v = np.full(n, np.nan)
        for x in res.sessions[c].laps:
            if x["finished"] and 1 <= x["number"] <= n:
                v[x["number"] - 1] = x["total"]
        series.append(H.Series(f"{CONFIGS[c].name} ours", v, _hex(c), dash=STYLES.get(c) == "--"))
        th = TR.TABLE_B2.get(TR.thesis_key(c))
        if th and c != "svc-oracle":
            w = np.full(n, np.nan)
            w[:len(th)] = th
            series.append(H.Series(f"{CONFIGS[c].name} thesis (B.2)", w, _hex(c), dash=True, width=1.0))
    return H.Chart("Autocross learning: lap-time progression (ours solid, thesis table B.2 dashed)", "lap",
                   "lap time incl. penalties [s]", laps, series, sync="laps", height=300,
                   png="lap_progression.png" if png else "")


def _best_laps_charts(res: StudyResult, png: bool = False) -> list:
    """Delta time and speed of each configuration's best lap against the fastest, by distance (two linked charts)."""
    from dil_app.analysis import html_report as H

    course, cfgs, al, ref = _aligned_best_laps(res)
    keep = H.thin(len(al.s))
    labels = [f"{CONFIGS[c].name} (lap {res.sessions[c].best['number']})" for c in cfgs]
    x = al.s[keep]
    return [H.Chart("Best laps aligned by distance: delta time", "distance along the course [m]",
                    f"delta to {CONFIGS[cfgs[ref]].name} [s]", x,
                    [H.Series(lb, al.delta[i][keep], _hex(c), dash=STYLES.get(c) == "--")
                     for i, (c, lb) in enumerate(zip(cfgs, labels))], sync="best", marks=course.sectors,
                    png="best_laps_delta.png" if png else ""),
            H.Chart("Best laps aligned by distance: speed", "distance along the course [m]", "speed [km/h]", x,
                    [H.Series(lb, 3.6 * al.values(i, "speed")[keep], _hex(c), dash=STYLES.get(c) == "--")
                     for i, (c, lb) in enumerate(zip(cfgs, labels))], sync="best", marks=course.sectors)]


# ----------------------------------------------------------------------------- the report


def _memory() -> str:
    """"; peak memory N MB" of this process and its largest finished worker, where the OS says ("" where not)."""
    me, kid = peak_memory(), peak_memory(children=True)
    if me is None:
        return ""
    return f"; peak memory {me / 2**20:.0f} MiB" + (f", largest worker {kid / 2**20:.0f} MiB" if kid else "")


def _load() -> str:
    """The load averages as text; "n/a" where the OS keeps none (Windows)."""
    la = load_average()
    return " ".join(f"{x:.1f}" for x in la) if la is not None else "n/a"


def write_report(res: StudyResult, out: str | Path, png: bool = False) -> Path:
    """The study's report in ``out``: one self-contained interactive ``index.html``; returns its path.

    Every figure is an interactive chart (zoom, pan, a cursor linked across the figures of
    one maneuver and side: :mod:`dil_app.analysis.html_report`); ``png`` also writes each
    figure as a PNG beside it (matplotlib, the thesis's look, for papers), linked under its chart.
    """
    from dil_app import __version__
    from dil_app.analysis.report import Report

    rep = Report(out, "dil study: thesis chapter 5 on the current code")
    plan = res.plan
    rep.text(f"dil-app {__version__}; {len(res.maneuvers)} maneuver runs ({', '.join(plan.maneuvers)}; "
             f"{', '.join(plan.sides)}) and {len(res.sessions)} autocross learning sessions on {plan.course}; "
             f"{res.workers} worker processes on {res.cpu}; wall time {res.wall:.1f} s"
             + (f", CPU time {getattr(res, 'cpu_s', math.nan):.0f} s" if math.isfinite(getattr(res, "cpu_s", math.nan))
                else "") + f"; the machine's load averages (1/5/15 min) as it ended: {getattr(res, 'load', '') or 'n/a'}.")
    rep.text("Configurations: " + "; ".join(
        f"{c.name} = {c.vehicle}" + (f" with the ECU running {c.controller} (estimator {c.estimator})"
                                     if c.controller else " (fixed Haldex command 0 / no Haldex)")
        for c in CONFIGS.values() if c.key in (*plan.maneuver_configs, *plan.session_configs)), note=True)
    failed = [r for r in (*res.maneuvers.values(), *res.sessions.values()) if r.error]
    if failed:
        rep.section("Runs that failed")
        rep.table(["run", "reason"], [[r.job.name, r.error] for r in failed])

    scores = claim_scores(res)
    if scores:
        from dil_app.analysis import claims as C

        held, judged, skipped = C.tally(scores)
        rep.section(f"The thesis's claims: {held} of {judged} hold" + (f" ({skipped} not run)" if skipped else ""))
        h, rows = C.rows(scores)
        rep.table(h, rows, "Each checkable finding of chapter 5 (tracks/claims.yaml), the thesis's relation "
                           "and our values (L/R: left/right runs); `dil validate` scores the same claims")

    if res.sessions:
        rep.section("Autocross: table 5.1 equivalent")
        h, rows = table_5_1(res)
        rep.table(h, rows, "Fastest lap and the lap it came on, ours beside the thesis's (table 5.1, p. 79; "
                           f"first lap {TR.FIRST_LAP} s, {TR.FIRST_LAP_SOURCE})")
        rep.text("Difference = ours - thesis. Laps run: the thesis's count for each configuration "
                 "(table B.2) unless the study was run with --laps.", note=True)
        if res.repeats:
            h, rows = noise_table(res)
            rep.table(h, rows, f"The noise floor: each configuration's best lap over {res.plan.repeats} sessions "
                               f"that differ only by the autopilot's learning rate, nudged by "
                               f"{100 * REPEAT_NUDGE:g} % each (run 1 is the one above). A lap-time difference "
                               "between configurations smaller than the spread is not resolved by one session.")
        if any(r.laps for r in res.sessions.values()):
            rep.chart(_progression_chart(res, png))
            if png:
                rep.save_png(_progression_figure(res), "lap_progression")
        if sum(1 for c in res.sessions.values() if c.best) >= 1:
            rep.toolbar("best")
            for ch in _best_laps_charts(res, png):
                rep.chart(ch)
            if png:
                rep.save_png(_best_laps_figure(res), "best_laps_delta")

    if res.maneuvers:
        rep.section("Maneuvers: the thesis's numbers beside ours (5.1.1-5.1.3)")
        h, rows = published_rows(res)
        rep.table(h, rows)
        rep.section("Maneuver figures of every run")
        h, rows = maneuver_rows(res)
        rep.table(h, rows)

    figs = figure_list(res)
    if figs:
        rep.section("Figures 5.1-5.10 and 5.12-5.15, redrawn")
        rep.text("Time axes are the thesis's; for the lane change the axis is anchored at the sine's start, "
                 "4.5 s as in the thesis (our maneuver file now starts it there too). "
                 "Dashed: SVC with the oracle estimate.", note=True)
        rep.text("Drag across a chart to zoom; the wheel zooms, shift + drag or shift + wheel pans, a double "
                 "click shows all. The cursor is shared by the figures of one maneuver and side.", note=True)
        group = None
        order = {m: k for k, m in enumerate((*MANEUVERS, "autocross"))}  # grouped by maneuver and side
        for spec, side in sorted(figs, key=lambda f: (order.get(f[0].maneuver, 9), f[1])):
            ch = chart_of(spec, side, res, png)
            if ch is None:
                continue
            note = TR.ESTIMATOR_NOTES.get(spec.maneuver) if spec.quantity == "estimate" else None
            if note:
                ch.caption = (ch.caption + ". " if ch.caption else "") + f"Thesis ({note[0]}): {note[1]}."
            if (spec.maneuver, side) != group:
                group = (spec.maneuver, side)
                rep.section(f"{spec.maneuver.replace('_', ' ')}" + (f", {side}" if side else ""), level=3)
                rep.toolbar(ch.sync)
            rep.chart(ch)
            if png:
                rep.save_png(draw(spec, side, res), _figure_name(spec, side))
    if png and rep.plots:
        rep.section("PNG figures (--png)")
        rep.links([p.name for p in rep.plots])

    if res.sessions:
        rep.section("Lap-time progression: table B.2 equivalent")
        h, rows = table_b2(res)
        rep.table(h, rows, "Every lap of each session (lap time incl. cone penalties), thesis beside ours")
    return rep.write()


def claim_scores(res: StudyResult) -> list:
    """The shipped claims (tracks/claims.yaml) scored on this study's runs; [] if it ran none they need."""
    from dil_app.analysis import claims as C
    from dil_app.analysis.validate import scorecard

    scores = scorecard(res, C.load_claims())
    return scores if any(s.holds is not None for s in scores) else []


def format_tables(res: StudyResult) -> str:
    """The study's tables as text for the terminal."""
    from dil_app.analysis import claims as C
    from dil_app.analysis.report import text_table

    parts = []
    if res.sessions:
        h, rows = table_5_1(res)
        parts.append(text_table(h, rows, "Autocross, table 5.1 equivalent (thesis beside ours)"))
    if res.maneuvers:
        h, rows = published_rows(res)
        parts.append(text_table(h[:-1], [r[:-1] for r in rows], "Maneuvers: the thesis's numbers (5.1.1-5.1.3) "
                                                                "beside ours"))
        h, rows = maneuver_rows(res)
        parts.append(text_table(h, rows, "Maneuver figures"))
    if res.repeats:
        h, rows = noise_table(res)
        parts.append(text_table(h, rows, f"The noise floor: each configuration's best lap over {res.plan.repeats} "
                                         f"sessions, the autopilot's learning rate nudged by "
                                         f"{100 * REPEAT_NUDGE:g} % each"))
    if res.sessions:
        h, rows = table_b2(res)
        parts.append(text_table(h, rows, "Lap-time progression, table B.2 equivalent"))
    scores = claim_scores(res)
    if scores:
        parts.append("The thesis's claims (tracks/claims.yaml)\n" + C.format_scorecard(scores))
    return "\n\n".join(parts)


def save_results(res: StudyResult, path: str | Path) -> Path:
    """Pickle the study's results (so the report can be rebuilt without rerunning: ``--from-results``)."""
    import pickle

    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "wb") as f:
        pickle.dump(res, f, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(tmp, path)
    return path


def load_results(path: str | Path) -> StudyResult:
    """Return the study results pickled at ``path``; DilError if it is not a results file."""
    import pickle

    try:
        with open(path, "rb") as f:
            res = pickle.load(f)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError) as e:
        raise DilError(f"{path}: not a study results file ({type(e).__name__})") from None
    if not isinstance(res, StudyResult):
        raise DilError(f"{path}: not a study results file")
    return res


def plan_from(base: StudyPlan, **kw: Any) -> StudyPlan:
    """``base`` with the given fields replaced (None values ignored), validated."""
    return replace(base, **{k: v for k, v in kw.items() if v is not None}).validate()
