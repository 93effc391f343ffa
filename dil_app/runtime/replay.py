"""Replay a recorded lap's driver inputs through the simulation (``dil replay``).

A lap file holds every model step's input row (steering, pedals, clutch, gear, the Haldex
command and the road friction under each tire) and the state vector the lap started from.

* Open loop (no new coupling source): the recorded rows, Haldex command included, run again
  from the recorded initial state. Same vehicle file -> the same outputs bit for bit (the
  model is deterministic and the rows are stored as float64).
* Closed loop (a coupling source is given: the recorded ECU rebuilt, another controller, a
  fixed command, or the recorded source on another vehicle): the driver's rows stay, the
  Haldex column comes from the source, ticked on the recorded ECU schedule (each tick at its
  recorded ``ecu_time``, fed the output rows since the tick before, as the loop did). An ECU
  rebuilt with the recorded controller, calibration, estimator and seed reproduces the lap
  bit for bit too; another controller or vehicle shows what the change does under the same
  driver.

The driver is not closed-loop: the inputs are what the person or autopilot did on the
recorded lap, so a changed car may leave the road where the recorded one did not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dil_app.errors import SimulationError
from dil_app.record.recording import RecordedLap, RecordingError
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import CouplingSource, FixedCoupling, coupling_inputs
from dil_app.vehicle.pack import Car

ECU_PERIOD_S = 0.01  # [s] the driver/ECU tick (thesis 3.1: 100 Hz), used when no ECU ticks were recorded


@dataclass(frozen=True)
class ReplayResult:
    """The result of replaying a recorded lap's inputs."""

    outputs: np.ndarray  # (n, O_SIZE) model-rate output rows
    inputs: np.ndarray  # (n, U_SIZE) the input rows used (closed loop: the new Haldex column)
    ecu: np.ndarray | None  # (m, len(SIGNALS)) ECU rows per tick, if an ECU ran
    closed_loop: bool
    source: str  # what gave the Haldex command
    complete: bool  # every recorded input row ran (False: the model diverged)
    message: str = ""


def rest_row(S: np.ndarray) -> np.ndarray:
    """The output row a run shows before its first step: speed, engine rpm and gear of ``S``.

    The maneuver runner ticks its coupling source once with this row before the first block.
    """
    row = np.zeros(L.O_SIZE)
    row[L.O_SPEED] = S[L.S_U]
    row[L.O_ENGINE_RPM] = S[L.S_WE] * 60.0 / (2 * math.pi)
    row[L.O_GEAR] = S[L.S_GEAR]
    return row


def initial_state_for(lap: RecordedLap, car: Car) -> np.ndarray:
    """The state the lap started from: recorded exactly (same vehicle file) or rebuilt from its start pose.

    A flying lap (``launch: flying``, closed courses) starts where the lap before crossed the line,
    at speed: its recorded state; on another vehicle, that car at the recorded pose, speed and gear."""
    s = lap.summary
    S0 = s.get("initial_state")
    same = car.vehicle.sha256 == (lap.meta.get("vehicle") or {}).get("sha256")
    if S0 is not None and same and len(S0) == L.S_SIZE:
        return np.array(S0, dtype=float)
    start = s.get("start")
    if start is None:
        pose = (lap.meta.get("course") or {}).get("start_pose")
        if pose is None:
            raise RecordingError(lap.path, "no initial state recorded "
                                           "(lap summary without initial_state/start)")
        start = {"x": pose[0], "y": pose[1], "yaw": pose[2], "speed": 0.0, "gear": 1}
    return car.initial_state(speed=float(start["speed"]), gear=int(start["gear"]), x=float(start["x"]),
                             y=float(start["y"]), yaw=float(start["yaw"]))


def recorded_coupling(lap: RecordedLap, car: Car, controller: str | None = None,
                      estimator: str | None = None) -> CouplingSource | None:
    """The lap's coupling source rebuilt on ``car`` (an ECU with the recorded controller, estimator,
    seed and network; a fixed command), with ``controller``/``estimator`` replaced when given.
    None when the lap took its command from the input rows (``dil sim``) and nothing is replaced."""
    c = lap.meta.get("coupling") or {}
    if controller is None and c.get("type") != "ecu":
        if c.get("type") == "fixed":
            return FixedCoupling(float(c.get("command", 0.0)))
        return None
    from dil_app.config.ecu_calibration import load_ecu
    from dil_app.ecu.ecu import EcuConfig

    seed = c.get("seed", lap.meta.get("seed"))
    return load_ecu(car, EcuConfig(controller=controller or c.get("controller", "svc"),
                                   estimator=estimator or c.get("estimator", "oracle"),
                                   seed=int(seed) if seed is not None else 0,
                                   net_path=c.get("net_path")))


def tick_schedule(lap: RecordedLap, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(tick times [s], rows run before each tick) of the recorded lap.

    From the recorded ECU ticks when there are some; else one tick every 10 ms, the first
    after ``tick_first_rows`` steps (1: the session loop's first single step; 0: maneuvers).
    """
    t = lap.t
    if lap.ecu_t is not None and len(lap.ecu_t):
        times = np.asarray(lap.ecu_t, float)
        idx = np.searchsorted(t, times + dt / 2, side="right")
        return times, idx
    per = max(1, int(round(ECU_PERIOD_S / dt)))
    first = int(lap.meta.get("tick_first_rows", 1))
    idx = np.arange(first, len(t), per)
    times = np.array([t[i - 1] if i > 0 else 0.0 for i in idx])
    return times, idx


def replay(lap: RecordedLap, car: Car, coupling: CouplingSource | None = None, recorder=None) -> ReplayResult:
    """Run ``lap``'s inputs on ``car``; open loop if ``coupling`` is None, else closed loop through it.

    ``recorder``: a :class:`~dil_app.record.recorder.Recorder` with a lap begun receives the rows.
    """
    U = lap.inputs().copy()
    n = len(U)
    S = initial_state_for(lap, car)
    S0 = S.copy()
    dt = car.dt
    out = np.zeros((n, L.O_SIZE))
    ecu_rows: list[np.ndarray] = []
    complete, message = True, ""

    done = 0  # rows run so far

    def run(a: int, b: int) -> bool:
        nonlocal complete, message, done
        if b <= a:
            return complete
        try:
            out[a:b] = car.run(S, U[a:b], 1)
            got = b
        except SimulationError as e:
            got = a + len(e.outputs)
            out[a:got] = e.outputs
            complete, message = False, str(e)
        done = got
        if recorder is not None and got > a:
            recorder.add(out[a:got], U[a:got])
        return complete

    if coupling is None:
        for a in range(0, n, 1000):  # 1 s blocks: bounded work per call, the recorder fed as it goes
            if not run(a, min(n, a + 1000)):
                break
        return ReplayResult(out[:done], U[:done], None, False, "recorded Haldex command", complete, message)

    coupling.reset()  # the ECU powers up with the car at t = 0
    times, idx = tick_schedule(lap, dt)
    pos = int(idx[0]) if len(idx) else n
    ok = run(0, pos)  # the steps before the first tick keep their recorded command
    prev = 0
    for k in range(len(idx)):
        if not ok:
            break
        i = int(idx[k])
        end = int(idx[k + 1]) if k + 1 < len(idx) else n
        end = max(end, i)
        block = out[prev:i] if i > prev else rest_row(S0)[None, :]
        steps = (np.arange(end - i) + 1) * dt
        U[i:end, L.U_CC_CMD] = coupling_inputs(coupling, float(times[k]), block, float(times[k]) + steps)
        ok = run(i, end)
        row = coupling.signal_row()
        if row is not None:
            ecu_rows.append(row)
            if recorder is not None:
                recorder.add_ecu(row)
        prev = i
    return ReplayResult(out[:done], U[:done], np.array(ecu_rows) if ecu_rows else None, True,
                        _describe(coupling), complete, message)


def _describe(c: CouplingSource) -> str:
    d = c.describe()
    if d["type"] == "ecu":
        return f"ECU controller {d['controller']} (estimator {d['estimator']}, seed {d['seed']})"
    if d["type"] == "fixed":
        return f"fixed Haldex command {d['command']:g} MBengt"
    return type(c).__name__


# ------------------------------------------------------------------------------ comparison

@dataclass(frozen=True)
class LapTiming:
    """A run's lap time as the session loop would have timed it."""

    time: float  # [s] nan if the finish was not crossed
    penalty: float  # [s]
    valid: bool
    finished: bool
    sectors: tuple[float, ...]


def time_lap(course, car: Car, outputs: np.ndarray, every: int = 10, start: float | None = None) -> LapTiming:
    """Time a run's output rows on ``course`` the way the session loop does (every 10 ms).

    ``start`` [s]: a flying lap's start (its recorded ``timer_start_t``): its rows begin past the
    start line, crossed in the lap before, so the lap is timed from then to the next crossing.
    The loop's timer reads each block's last row with the distance the driver projected at the
    block's start, one block earlier, so its crossings come one block (``every`` steps) later
    than these rows' own: the start is taken back by that block, and the lap time is the loop's."""
    from dil_app.track.timing import LapTimer

    timer = LapTimer(course)
    if start is not None:
        timer.start_at(float(start) - every * car.dt)
    hx = [float(v) for v in car.P[L.P_HPX:L.P_HPX + 4]]
    hy = [float(v) for v in car.P[L.P_HPY:L.P_HPY + 4]]
    s_prev = None
    finished = False
    for row in outputs[every - 1::every]:
        x, y, yaw = float(row[L.O_X]), float(row[L.O_Y]), float(row[L.O_YAW])
        s, d = course.project(x, y, s_prev)
        s_prev = s
        dpsi = yaw - course.heading(s)
        sp, cp = math.sin(dpsi), math.cos(dpsi)
        dw = [d + sp * hx[i] + cp * hy[i] for i in range(4)]
        for ev in timer.update(float(row[L.O_TIME]), s, dw, x, y, yaw):
            if ev.kind == "lap_finished":
                finished = True
        if finished:
            break
    rec = timer.laps[-1] if timer.laps else None
    return LapTiming(time=rec.time if (rec and finished) else math.nan, penalty=rec.penalty if rec else 0.0,
                     valid=bool(rec.valid) if rec else False, finished=finished,
                     sectors=tuple(rec.sectors) if rec else ())


COMPARE_CHANNELS = (("speed", L.O_SPEED, 3.6, "km/h"), ("beta", L.O_BETA, 180 / math.pi, "deg"),
                    ("yaw_rate", L.O_YAW_RATE, 180 / math.pi, "deg/s"), ("ay", L.O_AY, 1.0, "m/s^2"),
                    ("cpl_command", L.O_CPL_COMMAND, 1.0, "MBengt"),
                    ("cpl_torque", L.O_CPL_TORQUE, 1.0, "N m"))


def compare_outputs(a: np.ndarray, b: np.ndarray) -> dict[str, object]:
    """How two output-row arrays differ over their common length."""
    n = min(len(a), len(b))
    same = len(a) == len(b) and np.array_equal(a, b)
    res: dict[str, object] = {"identical": bool(same), "rows": n, "rows_a": len(a), "rows_b": len(b)}
    if n:
        A, B = a[:n], b[:n]
        res["first_difference_s"] = (float(A[np.argmax(np.any(A != B, axis=1)), L.O_TIME])
                                     if np.any(A != B) else None)
        res["end_distance_m"] = float(math.hypot(A[-1, L.O_X] - B[-1, L.O_X], A[-1, L.O_Y] - B[-1, L.O_Y]))
        res["channels"] = {name: (float(np.max(np.abs(A[:, i] - B[:, i]))) * k, unit)
                           for name, i, k, unit in COMPARE_CHANNELS}
        res["peak_beta_deg"] = (float(np.max(np.abs(A[:, L.O_BETA]))) * 180 / math.pi,
                                float(np.max(np.abs(B[:, L.O_BETA]))) * 180 / math.pi)
    return res
