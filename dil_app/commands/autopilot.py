"""``dil autopilot``: a headless learning session, the autopilot driving laps and getting faster.

On a closed course the laps after the first are flying (one standing start, then laps timed line
to line, the car driving on: :mod:`dil_app.runtime.session`); ``--standing-laps`` starts every lap
from rest on the start line instead. The header says which, and so does each lap's recording
(``launch``) and the run's metadata (``laps``).
"""

from __future__ import annotations

import argparse
import math
import time

from dil_app.commands.options import (
    add_ecu_options,
    add_record_options,
    add_vehicle_option,
    default_coupling_source,
    record_folder,
)
from dil_app.commands.recorded_run import RecordedRun
from dil_app.commands.stopping import StopOnSignal
from dil_app.errors import DilError


# dil_app.driver.autopilot.LINES, spelled out so that parsing imports no numba (a test keeps them equal)
LINES = ("band", "min-curvature")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dil autopilot``."""
    add_vehicle_option(parser)
    parser.add_argument("--track", default="autocross_2007",
                        help="course file or shipped name (default: autocross_2007)")
    parser.add_argument("--laps", type=int, default=30, help="learning laps (default 30)")
    parser.add_argument("--coupling", type=float, default=None,
                        help="fixed Haldex command [MBengt] instead of a controller (default: none; with neither "
                             "this nor --controller the Haldex car drives with the shipped controller, ytdc, "
                             "as dil drive)")
    parser.add_argument("--line", default="band", choices=LINES,
                        help="the autopilot's path: band (its elastic band, the shortest path; default) or "
                             "min-curvature (the minimum-curvature line within the road)")
    add_standing_laps_option(parser)
    add_record_options(parser)
    add_ecu_options(parser)


def add_standing_laps_option(parser: argparse.ArgumentParser) -> None:
    """``--standing-laps`` (``dil autopilot``, ``dil evaluate-driver``)."""
    parser.add_argument("--standing-laps", action="store_true",
                        help="on a closed course, start every lap from rest on the start line (default: one "
                             "standing start, then flying laps timed line to line; an open course's laps "
                             "are always standing)")



def _line_extras(line: str) -> str:
    """What the line's own defaults add to the driving, for the header (nothing for the band)."""
    from dil_app.driver.autopilot import UNDERSTEER_LIFT, AutopilotParams

    if line != "min-curvature":
        return ""
    p = AutopilotParams(line=line)
    return (f", understeer lift {UNDERSTEER_LIFT[line]:g}, room learned per place "
            f"({p.room_step:g} m a step, up to {p.room_max:g} m)")

def run(args: argparse.Namespace) -> int:
    """Headless learning session: the autopilot drives laps of a course and gets faster."""
    from dil_app.config.course_file import load_course
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.record.recorder import run_metadata
    from dil_app.vehicle.pack import Car

    vehicle = load_vehicle(args.vehicle)
    course = load_course(args.track)
    if args.laps < 1:
        raise DilError("--laps: must be at least 1")
    car = Car.from_vehicle(vehicle)
    folder = record_folder(args, "autopilot", car, course)
    source, what = default_coupling_source(args, car, folder)  # neither named: the car's default (as dil drive)

    from dil_app.runtime.session import launch_mode

    mode = launch_mode(course, args.standing_laps)

    def meta() -> dict:
        return run_metadata(car=car, course=course, coupling=source, driver="autopilot", kind="session",
                            extra={"line": args.line, "laps": mode})

    # SIGINT, SIGTERM, SIGHUP: the lap in progress ends "interrupted" (within 10 s simulated, ~40 ms wall),
    # the recorder closes, one line and exit 128 + signum on leaving the outer block
    try:
        with StopOnSignal("autopilot session", where=folder) as stop:
            status = _session(args, car, course, source, folder, meta, what, stop, mode)
    finally:
        if hasattr(source, "summary_line"):  # the external ECU's latency, watchdog and bus load
            print(source.summary_line(), flush=True)
        source.close()
    return status


def _session(args, car, course, source, folder, meta, what, stop: StopOnSignal, mode: str) -> int:
    """The session inside the signal handlers; its exit status (1: no valid lap)."""
    from dil_app.driver.autopilot import AutopilotParams
    from dil_app.runtime.session import best_lap, learning_session

    vehicle = car.vehicle
    # every lap to MDF4 at the model rate, written by a background thread; on leaving, the
    # last lap's file is waited for and a lap cut short is kept, marked aborted; a failed
    # write stops the session at once (RecordedRun raises the recorder's one line)
    with RecordedRun(folder, meta, source=source, background=True) as rec:
        print(f"autopilot: {vehicle.params.name} on {course.name} ({course.length:.0f} m), "
              f"{args.laps} laps, line {args.line}{_line_extras(args.line)}, {mode}, {what}", flush=True)
        t0 = time.perf_counter()

        def on_lap(lap) -> None:
            if lap.finished:
                sectors = "  ".join(f"{x:6.2f}" for x in lap.sectors)
                flags = "" if lap.valid else "  INVALID"
                cones = f"  cones {lap.cones} (+{lap.penalty:.0f} s)" if lap.cones else ""
                fly = "  from rest" if mode == "flying laps" and lap.launch == "standing" else ""
                print(f"lap {lap.number:2d}  {lap.time:7.3f} s   sectors {sectors}   "
                      f"max slip {math.degrees(lap.max_beta):4.1f} deg{cones}{flags}{fly}"
                      f"   [{time.perf_counter() - t0:5.1f} s]", flush=True)
            else:
                print(f"lap {lap.number:2d}  DNF ({lap.reason})   [{time.perf_counter() - t0:5.1f} s]", flush=True)

        laps, _pilot = learning_session(car, course, args.laps, source, params=AutopilotParams(line=args.line),
                                        on_lap=on_lap, record=False, recorder=rec, stop=stop,
                                        standing=args.standing_laps)
        done = sum(1 for x in laps if x.reason != "interrupted")
        stop.kept = f"{done} completed lap{'s' if done != 1 else ''} kept"
        if laps and laps[-1].reason == "interrupted":
            stop.at = f"in lap {laps[-1].number} (kept as interrupted)"
        elif laps:
            stop.at = f"after lap {laps[-1].number}"
    best = best_lap(laps)
    wall = time.perf_counter() - t0
    if best is None:
        print(f"no valid lap in {len(laps)}; wall {wall:.1f} s")
        return 1
    first = laps[0]
    print(f"best lap {best.total:.3f} s on lap {best.number} (first {first.time:.3f} s); "
          f"{sum(x.time for x in laps if x.finished):.0f} s driven in {wall:.1f} s wall")
    if rec is not None:
        print(f"{len(rec.paths)} laps recorded (MDF4, 1 kHz; `dil compare`, `dil export --csv`) -> {rec.folder}/")
    return 0
