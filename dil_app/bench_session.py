"""Session benchmark: what a headless learning session costs beside the physics it runs.

``python -m dil_app.bench --session [--laps N]`` (or ``python -m dil_app.bench_session``)
drives N autocross learning laps four ways on one core and prints, for each, the
wall time per simulated millisecond, the real-time factor and the ratio to the physics
alone:

* **physics alone**: the car's compiled step over the inputs the session without the ECU
  recorded, lap by lap from the same initial states, outputs at 100 Hz (what the loop asks);
* **session, fixed command**: the autopilot, the loop, the lap timer, a fixed Haldex command
  (its recorder keeps a copy of each block's inputs for the replay, ~1 us a tick): the
  compiled block loop (:mod:`dil_app.runtime.fastloop`), fed to the recorder after each call;
* **session, fixed command, Python path**: the same ticking in Python (``Loop.tick``, the
  reference the compiled loop reproduces bit for bit);
* **session, YTDC** and **session, SVC (network)**: the same with the ECU in the loop, its
  tick compiled (:mod:`dil_app.ecu.kernel`, ``ecu.path == "compiled"``) and called inside the
  compiled block loop's ECU slot (one numba call for many 10 ms blocks, ``loop.path == "compiled"``);
* **..., Python path**: the same two on the reference paths (loop ticking in Python, the ECU on
  its Python objects, ``compiled=False``),
  the reference implementation the compiled tick reproduces bit for bit.

Then the ECU's own cost per 10 ms tick (``Ecu.tick`` and ``command_profile``, timed by
wrapping: a wrapped method sends the loop to its Python path, ``Loop.tick`` per block, so
these parts are those of that loop) for YTDC and SVC on both paths, and where a 10 ms tick goes in the sessions with
SVC: the physics block, the driver, the ECU (compiled: one kernel call for sensors, CAN
link, estimators, fault monitor, controller and output shaping, the path check around it,
the command profile; Python: each of those parts), the lap timer, and the rest of the loop,
timed by wrapping each part (the wrapping itself adds ~0.3 us a call, so the parts sum to a
little more than the untimed session). These are the figures issue 14 (the compiled tick)
is measured by. Timing only ever slows a run down: each figure is the best of ``--repeat``
runs.
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dil_app.config.course_file import load_course
from dil_app.config.vehicle_file import load_vehicle
from dil_app.vehicle.pack import Car


class _Capture:
    """A recorder (the Loop's recorder protocol) that counts the model steps run and, with
    ``keep``, keeps each lap's initial state and inputs (for the physics-alone replay)."""

    def __init__(self, keep: bool = False):
        self.keep = keep
        self.steps = 0
        self.laps: list[tuple[np.ndarray, list[np.ndarray]]] = []

    def begin_lap(self, number: int, initial_state=None, lap_meta=None) -> None:
        if self.keep:
            self.laps.append((initial_state.copy(), []))

    def add(self, outputs: np.ndarray, inputs: np.ndarray) -> None:
        self.steps += len(inputs)
        if self.keep:
            self.laps[-1][1].append(inputs.copy())

    def add_ecu(self, row) -> None:
        pass

    def end_lap(self, summary) -> None:
        pass


@dataclass
class Figure:
    """One way of driving the sessions, with its simulated and best wall time."""

    name: str
    sim_s: float  # [s] simulated
    wall_s: float  # [s] best wall time

    @property
    def us_per_ms(self) -> float:
        """Wall time [us] per simulated millisecond."""
        return 1e6 * self.wall_s / (1e3 * self.sim_s)

    @property
    def factor(self) -> float:
        """Real-time factor: simulated over wall time."""
        return self.sim_s / self.wall_s


def _source(car: Car, controller: str | None, estimator: str = "oracle", compiled: bool = True):
    from dil_app.vehicle.coupling_source import FixedCoupling

    if controller is None:
        return FixedCoupling(0.0)
    from dil_app.config.ecu_calibration import load_ecu
    from dil_app.ecu.ecu import EcuConfig

    return load_ecu(car, EcuConfig(controller=controller, estimator=estimator), compiled=compiled)


def _session(car: Car, course, laps: int, controller: str | None, estimator: str = "oracle",
             recorder=None, compiled: bool = True) -> tuple[float, float]:
    """(simulated s, wall s) of one learning session of ``laps`` laps (the recorder counts the
    steps: a lap that spins ends early); ``compiled=False``: the reference paths (every block
    ticks in Python, the ECU on its Python objects)."""
    from dil_app.runtime import fastloop
    from dil_app.runtime.session import learning_session

    rec = recorder if recorder is not None else _Capture()
    src = _source(car, controller, estimator, compiled)
    enabled = fastloop.ENABLED
    fastloop.ENABLED = enabled and compiled
    t0 = time.perf_counter()
    try:
        learning_session(car, course, laps, src, record=False, recorder=rec)
    finally:
        wall = time.perf_counter() - t0
        fastloop.ENABLED = enabled
    getattr(src, "close", lambda: None)()
    return rec.steps * car.dt, wall


def _physics(car: Car, cap: _Capture) -> tuple[float, float]:
    sim, wall = 0.0, 0.0
    for S0, blocks in cap.laps:
        U = np.vstack(blocks)
        S = S0.copy()
        t0 = time.perf_counter()
        car.run(S, U, every=10)
        wall += time.perf_counter() - t0
        sim += len(U) * car.dt
    return sim, wall


class _Timers:
    """Wall time per named part, by wrapping callables (the wrapper's own cost is counted)."""

    def __init__(self):
        self.t: dict[str, float] = defaultdict(float)
        self.n: dict[str, int] = defaultdict(int)

    def wrap(self, name: str, fn: Callable) -> Callable:
        t, n = self.t, self.n

        def timed(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                t[name] += time.perf_counter() - t0
                n[name] += 1
        return timed


KERNEL_PART = "ECU: compiled tick (one kernel call)"
PROFILE_PART = "ECU: command profile (25 ms delay)"


def _breakdown(car: Car, course, laps: int, controller: str, estimator: str,
               compiled: bool = True) -> tuple[dict[str, float], int, float]:
    """Seconds per part over one session with the ECU; (parts, ECU ticks, session wall)."""
    import dil_app.runtime.loop as LOOP
    from dil_app.ecu import kernel_host as kernel
    from dil_app.runtime.session import learning_session
    from dil_app.track import timing

    tm = _Timers()
    src = _source(car, controller, estimator, compiled)
    orig_run = car.run
    car.run = tm.wrap("physics (car.run)", orig_run)
    orig_reset = src.reset
    # the compiled path: the kernel call as one part (wrapped on the class: a method replaced on
    # a part's instance sends the ECU to the Python path)
    orig_ktick = kernel.EcuKernel.tick
    kernel.EcuKernel.tick = tm.wrap(KERNEL_PART, orig_ktick)

    def reset():  # the ECU makes its parts afresh each lap: wrap them each time (Python path)
        orig_reset()
        if compiled:
            return
        src.sensors.read = tm.wrap("ECU: sensors", src.sensors.read)
        for m in ("send_imu", "send_feedback", "receive_ecu", "send_command", "receive_coupling"):
            setattr(src.link, m, tm.wrap("ECU: CAN link", getattr(src.link, m)))
        src.estimator.update = tm.wrap("ECU: estimators (incl. slip network)", src.estimator.update)
        src.faults.update_readings = tm.wrap("ECU: fault monitor", src.faults.update_readings)
        src.faults.command = tm.wrap("ECU: fault monitor", src.faults.command)
        src.controller.command = tm.wrap("ECU: controller", src.controller.command)
        src.shaping.step = tm.wrap("ECU: output shaping", src.shaping.step)
    src.reset = reset
    src.tick = tm.wrap("ECU (all)", src.tick)
    src.command_profile = tm.wrap(PROFILE_PART, src.command_profile)
    orig_update = timing.LapTimer.update
    timing.LapTimer.update = tm.wrap("lap timer", orig_update)
    orig_loop_tick = LOOP.Loop.tick
    LOOP.Loop.tick = tm.wrap("loop tick (all)", orig_loop_tick)
    try:
        from dil_app.driver.autopilot import Autopilot
        orig_control = Autopilot.control
        Autopilot.control = tm.wrap("driver (autopilot)", orig_control)
        try:
            t0 = time.perf_counter()
            learning_session(car, course, laps, src, record=False)
            wall = time.perf_counter() - t0
        finally:
            Autopilot.control = orig_control
    finally:
        del car.run  # the instance attribute goes; the class's method shows through again
        kernel.EcuKernel.tick = orig_ktick
        timing.LapTimer.update = orig_update
        LOOP.Loop.tick = orig_loop_tick
        src.close()
    return dict(tm.t), tm.n["ECU (all)"], wall


def run(laps: int = 5, repeat: int = 2, vehicle: str | None = None, say: Callable[[str], None] = print,
        course: str = "autocross_2007") -> list[Figure]:
    """Time ``laps`` learning laps four ways, best of ``repeat``; print the figures and where a tick goes.

    Returns:
        The best figure of each way.
    """
    car = Car.from_vehicle(load_vehicle(vehicle))
    course = load_course(course)
    t0 = time.perf_counter()
    _session(car, course, 1, None)  # compiles (or loads) every kernel once
    _session(car, course, 1, "svc", "net")  # the ECU's imports, the network file, first calls
    say(f"warm-up (compile or cache load, first ECU): {time.perf_counter() - t0:.1f} s")
    best: dict[str, Figure] = {}

    def keep(name: str, sim: float, wall: float) -> None:
        if name not in best or wall < best[name].wall_s:
            best[name] = Figure(name, sim, wall)

    ecus = (("YTDC", "ytdc", "oracle"), ("SVC (network)", "svc", "net"))
    for _ in range(max(1, repeat)):
        cap = _Capture(keep=True)
        sim, wall = _session(car, course, laps, None, recorder=cap)
        sim_p, wall_p = _physics(car, cap)
        keep("physics alone", sim_p, wall_p)
        keep("session, fixed command", sim, wall)  # the laps the physics replays
        sim, wall = _session(car, course, laps, None, compiled=False)
        keep("session, fixed command, Python path", sim, wall)
        for compiled in (True, False):
            for label, ctl, est in ecus:
                sim, wall = _session(car, course, laps, ctl, est, compiled=compiled)
                keep(f"session, {label}" + ("" if compiled else ", Python path"), sim, wall)
    figs = list(best.values())
    from dil_app.runtime import fastloop

    say(f"blocks run so far: {fastloop.BLOCKS['compiled']} compiled, {fastloop.BLOCKS['python']} in Python "
        "(warm-up included)")
    phys = best["physics alone"]
    say(f"{laps} learning laps of {course.name} a run, best of {max(1, repeat)}, one core")
    say(f"{'':36s} {'us per sim ms':>14s} {'real-time':>10s} {'x physics':>10s}")
    for f in figs:
        say(f"{f.name:36s} {f.us_per_ms:14.2f} {f.factor:9.0f}x {f.us_per_ms / phys.us_per_ms:9.2f}x")
    say("the ECU's cost per 10 ms tick, Ecu.tick + command_profile (timed by wrapping, one session each)")
    say(f"  {'':20s} {'compiled':>10s} {'Python':>10s}")
    details = {}
    for label, ctl, est in ecus:
        us = []
        for compiled in (True, False):
            parts, ticks, wall = _breakdown(car, course, laps, ctl, est, compiled)
            us.append(1e6 * (parts.get("ECU (all)", 0.0) + parts.get(PROFILE_PART, 0.0)) / max(ticks, 1))
            if ctl == "svc":
                details[compiled] = (parts, ticks, wall)
        say(f"  {label:20s} {us[0]:8.1f} us {us[1]:8.1f} us")
    for compiled in (True, False):
        parts, ticks, wall = details[compiled]
        say(f"where a 10 ms tick goes, session with SVC (network), {'compiled' if compiled else 'Python'} ECU, "
            f"{ticks} ECU ticks, {wall:.2f} s wall (parts timed by wrapping)")
        for name in sorted(parts, key=lambda k: -parts[k]):
            say(f"  {name:40s} {1e6 * parts[name] / max(ticks, 1):8.1f} us")
        if KERNEL_PART in parts:
            around = parts.get("ECU (all)", 0.0) - parts[KERNEL_PART]
            say(f"  {'ECU: path check, noise refill, call':40s} {1e6 * around / max(ticks, 1):8.1f} us")
        rest = parts.get("loop tick (all)", 0.0) - sum(parts.get(k, 0.0) for k in
                                                     ("physics (car.run)", "driver (autopilot)", "ECU (all)",
                                                      "lap timer", PROFILE_PART))
        say(f"  {'rest of the loop tick (surface, bookkeeping)':40s} {1e6 * rest / max(ticks, 1):8.1f} us")
    return figs


def drive(seconds: float, controller: str | None, estimator: str = "net", vehicle: str | None = None,
          say: Callable[[str], None] = print, course: str = "autocross_2007") -> int:
    """One learning run of ``seconds`` simulated (its timeout) through the session path, nothing
    timed: a fixed amount of work to count instructions over, e.g. ``valgrind --tool=callgrind
    python -m dil_app.bench_session --drive 20 --controller svc`` (load-independent, unlike the
    wall-clock figures; A/B between commits). Returns the model steps run."""
    from dil_app.driver.autopilot import Autopilot, AutopilotParams
    from dil_app.runtime import fastloop
    from dil_app.runtime.session import drive_lap

    car = Car.from_vehicle(load_vehicle(vehicle))
    track = load_course(course)
    cap = _Capture()
    src = _source(car, controller, estimator)
    lap = drive_lap(car, track, Autopilot(car, track, AutopilotParams()), src, 1, seconds, record=False,
                    recorder=cap)
    getattr(src, "close", lambda: None)()
    say(f"{controller or 'fixed command'}: {cap.steps} steps, {lap.reason}, blocks {dict(fastloop.BLOCKS)}")
    return cap.steps


def main(argv: list[str] | None = None) -> int:
    """Run the session benchmark (``python -m dil_app.bench_session``); return the exit status."""
    ap = argparse.ArgumentParser(prog="python -m dil_app.bench_session", description=__doc__.splitlines()[0])
    ap.add_argument("--laps", type=int, default=5, help="learning laps a session (default 5)")
    ap.add_argument("--repeat", type=int, default=2, help="timed runs; the best is reported")
    ap.add_argument("--vehicle", default=None, help="vehicle file (default: the shipped AWD car)")
    ap.add_argument("--drive", type=float, default=None, metavar="SECONDS",
                    help="only drive one run of SECONDS simulated, untimed (for callgrind's instruction counts)")
    ap.add_argument("--controller", default="svc", help="with --drive: the ECU's controller, or 'fixed' (default svc)")
    ap.add_argument("--estimator", default="net", help="with --drive: oracle or net (default net)")
    args = ap.parse_args(argv)
    if args.drive is not None:
        drive(args.drive, None if args.controller == "fixed" else args.controller, args.estimator, args.vehicle)
        return 0
    run(args.laps, args.repeat, args.vehicle)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
