"""A recorded autopilot lap, driven the way the session loop drives it (``runtime/session.drive_lap``),
with every model step and ECU tick handed to a :class:`~dil_app.record.recorder.Recorder`.

Shared by tests/record/test_recording.py, tests/runtime/test_replay.py and the killed-writer subprocess.
"""

from __future__ import annotations

import math

import numpy as np

from dil_app.driver.autopilot import Autopilot, AutopilotParams
from dil_app.track.timing import LapTimer
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import coupling_inputs

TICK = 10


def drive_recorded_lap(car, course, coupling, recorder, number: int, max_s: float,
                       pilot: Autopilot | None = None) -> dict:
    """One lap from standstill at the start (or ``max_s`` seconds); returns its summary."""
    pilot = pilot or Autopilot(car, course, AutopilotParams())
    x0, y0, h0 = course.start_pose
    S = car.initial_state(gear=1, x=float(x0), y=float(y0), yaw=float(h0))
    pilot.reset()
    coupling.reset()
    recorder.begin_lap(number, initial_state=S.copy())
    timer = LapTimer(course)
    U = car.inputs(TICK, mu=course.mu_road)
    block = car.run(S, U[:1], every=1)
    recorder.add(block, U[:1])
    out = block[-1]
    hx = [float(v) for v in car.P[L.P_HPX:L.P_HPX + 4]]
    hy = [float(v) for v in car.P[L.P_HPY:L.P_HPY + 4]]
    steps = (np.arange(TICK) + 1) * car.dt
    dt = TICK * car.dt
    finished, reason = False, "timeout"
    for _ in range(int(round(max_s / dt))):
        steer, thr, brk, clu, gear = pilot.control(out, dt)
        s, d = pilot.s, pilot.d
        dpsi = out[L.O_YAW] - course.heading(s)
        sp, cp = math.sin(dpsi), math.cos(dpsi)
        dw = [d + sp * hx[i] + cp * hy[i] for i in range(4)]
        U[:, L.U_STEER] = steer
        U[:, L.U_THROTTLE] = thr
        U[:, L.U_BRAKE] = brk
        U[:, L.U_CLUTCH] = clu
        U[:, L.U_GEAR] = gear
        for i in range(4):
            U[:, L.U_MU + i] = course.mu_at_offset(dw[i])
        U[:, L.U_CC_CMD] = coupling_inputs(coupling, float(out[L.O_TIME]), block, out[L.O_TIME] + steps)
        block = car.run(S, U, every=1)
        recorder.add(block, U)
        row = coupling.signal_row()
        if row is not None:
            recorder.add_ecu(row)
        out = block[-1]
        for ev in timer.update(float(out[L.O_TIME]), s, dw, float(out[L.O_X]), float(out[L.O_Y]),
                               float(out[L.O_YAW])):
            if ev.kind == "lap_finished":
                finished = True
        if finished:
            reason = "finished"
            break
    rec = timer.laps[-1] if timer.laps else None
    return {"number": number, "time": rec.time if (rec and finished) else math.nan,
            "penalty": rec.penalty if rec else 0.0, "valid": bool(rec.valid) if rec else False,
            "finished": finished, "sectors": list(rec.sectors) if rec else [],
            "cones": rec.cones_hit if rec else 0, "reason": reason}


def holds(lap, outputs) -> bool:
    """Whether a lap file read back holds ``outputs`` (n, O_SIZE) as a dil-lap/2 file keeps them.

    Every value at its stored samples in float32, interpolated between them
    (:meth:`~dil_app.record.recording.RecordedLap.as_recorded`); a journal's or a dil-lap/1
    file's rows are the full ones, so for those this is plain equality.
    """
    return bool(np.array_equal(lap.outputs(), lap.as_recorded(outputs)))


def same_rows(lap, rows) -> bool:
    """Whether a lap file read back is the rows ``rows`` (n, O_SIZE + U_SIZE): its inputs exactly, its
    outputs as the file keeps them (:func:`holds`), and the rows' sha256 the lap's own."""
    outs, ins = rows[:, :L.O_SIZE], rows[:, L.O_SIZE:]
    return bool(np.array_equal(lap.inputs(), ins) and holds(lap, outs) and lap.reproduced_by(outs, ins))
