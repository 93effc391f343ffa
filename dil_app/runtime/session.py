"""A headless, unpaced driving session: the autopilot learns a course lap by lap.

This is the loop of :mod:`dil_app.runtime.loop` without a pacer: one block is one
driver/ECU period (10 ms, ``TICK`` model steps); the last output row goes to the driver
and the coupling source, their inputs are held over the block's steps, the timer and the
surface lookup read the new row. ``dil drive`` runs the same loop behind a real-time pacer.

An autocross course does not close on itself: each lap is a run from a standing start on
the start line to the finish line, as IPG Driver's learning runs were. A closed course is
driven as a Formula Student trackdrive is: one standing start (lap 1, the out-lap, timed from
the start line's crossing after the launch), then *flying* laps timed line to line, each going
on from the state the last one crossed the line in (:meth:`Loop.continue_lap
<dil_app.runtime.loop.Loop.continue_lap>`: the car, the driver's hands, feet and gear, the ECU
without a power-up, the car's time continuing); the driver learns at the crossing
(:meth:`Autopilot.learn <dil_app.driver.autopilot.Autopilot.learn>` rebuilds its speed profile
between two blocks) without the car stopping. A lap that did not end on the line (a spin, a
timeout, a diverged model) is followed by a standing start again. ``standing=True`` starts
every lap from rest on a closed course too (the behaviour before flying laps).
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future
from pathlib import Path

import numpy as np

from dil_app.driver.autopilot import Autopilot, AutopilotParams
from dil_app.runtime.loop import LapResult, Loop
from dil_app.vehicle.coupling_source import CouplingSource, FixedCoupling
from dil_app.vehicle.pack import Car

TICK = 10  # model steps per driver/ECU period


def lap_timeout(course) -> float:
    """[s] a learning run that has not finished by then ends as a timeout."""
    return max(60.0, 4.0 * course.length / 8.0)


def drive_lap(car: Car, course, pilot: Autopilot, coupling: CouplingSource, number: int,
              timeout: float, record: bool = True, recorder=None) -> LapResult:
    """One run from standstill at the start of ``course`` until its finish line (or timeout)."""
    loop = Loop(car, course, pilot, coupling, block=TICK, ecu_steps=TICK, recorder=recorder,
                keep_rows=record)
    return loop.run_lap(timeout, number)


def learning_session(car: Car, course, laps: int, coupling: CouplingSource | None = None,
                     params: AutopilotParams | None = None,
                     on_lap: Callable[[LapResult], None] | None = None,
                     record: bool = True, recorder=None,
                     stop: Callable[[], bool] | None = None,
                     standing: bool = False) -> tuple[list[LapResult], Autopilot]:
    """Drive ``laps`` learning laps; returns every lap and the driver (what it learned).

    On a closed course the laps after a finished one are flying (see the module doc;
    ``LapResult.launch`` says which each was); ``standing``: every lap from rest on the start
    line (as on an open course, where it changes nothing).

    ``recorder`` (a :class:`dil_app.record.recorder.Recorder`, or None: nothing recorded)
    gets every block of every lap; the caller creates and closes it. A recorded lap is
    returned and given to ``on_lap`` only once it is durable (``recorder.durable``: its
    journal's end record fsync'd): the loop drives on meanwhile, and reports the laps that
    became durable between blocks and at the end.

    ``stop`` is asked between laps and every 10 s simulated within one
    (:data:`~dil_app.runtime.loop.STOP_POLL_BLOCKS`): when it says so, the lap in progress
    ends "interrupted" (reported, recorded as such) and the session ends there. A recorder
    whose write failed (its ``error`` set) ends the session the same way, and a lap it could
    not make durable is neither reported nor returned (nothing is reported done that is not on disk).
    """
    pilot = Autopilot(car, course, params or AutopilotParams())
    coupling = coupling or FixedCoupling(0.0)
    loop = Loop(car, course, pilot, coupling, block=TICK, ecu_steps=TICK, recorder=recorder,
                keep_rows=record)
    timeout = lap_timeout(course)
    durable = getattr(recorder, "durable", None)
    results: list[LapResult] = []
    waiting: list[tuple[LapResult, Future | None]] = []  # laps driven, not yet durable
    lost = [False]  # a lap's end record could not be written

    def report(wait: bool = False) -> None:
        while waiting and not lost[0]:
            lap, fut = waiting[0]
            if fut is not None and not (wait or fut.done()):
                return
            if fut is not None and not fut.result():
                lost[0] = True
                return
            waiting.pop(0)
            results.append(lap)
            if on_lap is not None:
                on_lap(lap)

    def asked() -> bool:
        report()
        return lost[0] or getattr(recorder, "error", None) is not None or (stop is not None and stop())

    poll = asked if (stop is not None or recorder is not None) else None
    try:
        for n in range(1, laps + 1):
            if poll is not None and poll():
                break
            lap = loop.run_lap(timeout, n, stop=poll, flying=not standing and loop.can_fly())
            waiting.append((lap, durable(n) if durable is not None else None))
            report()
            if lap.reason == "interrupted":
                break
            pilot.learn(finished=lap.finished)
    except BaseException:
        report()  # what is durable by now; interrupted at once: no waiting
        raise
    report(wait=True)
    return results, pilot


def best_lap(laps: list[LapResult]) -> LapResult | None:
    """Return the fastest finished, valid lap (by total time incl. penalties), or None."""
    ok = [lap for lap in laps if lap.finished and lap.valid]
    return min(ok, key=lambda lap: lap.total) if ok else None


def write_laps(laps: list[LapResult], folder: str | Path) -> list[Path]:
    """Each lap's 100 Hz time series as ``lap_NN.csv`` in ``folder``."""
    from dil_app.record.csv_writer import CsvWriter

    folder = Path(folder)
    paths = []
    for lap in laps:
        if lap.outputs is None:
            continue
        p = folder / f"lap_{lap.number:02d}.csv"
        extra = None
        data = lap.outputs
        if lap.ecu is not None:
            from dil_app.ecu.ecu import ecu_columns

            extra = ecu_columns()
            data = np.hstack([lap.outputs, lap.ecu])
        with CsvWriter(p, extra) as w:
            w.write(data)
        paths.append(p)
    return paths


def launch_mode(course, standing: bool = False) -> str:
    """What a learning session on ``course`` does between laps: "flying laps" or "standing laps"
    (an open course's are always standing; a closed one's unless ``standing``)."""
    return "flying laps" if course.closed and not standing else "standing laps"


__all__ = ["TICK", "LapResult", "best_lap", "drive_lap", "lap_timeout", "launch_mode", "learning_session",
           "write_laps"]
