"""``dil replay LAP``: a recorded lap's driver inputs replayed, bit for bit or through a change.

``dil replay LAP [LAP2 ...] --view`` simulates nothing: it shows the recordings themselves in the
browser view, the others as ghosts (``dil view``, :mod:`dil_app.commands.view`).
"""

from __future__ import annotations

import argparse
import math
import time

from dil_app.commands.lap_text import fmt_time, lap_line
from dil_app.commands.options import controller_option
from dil_app.errors import DilError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``dil replay``."""
    parser.add_argument("lap", nargs="+", help="a lap file (lap_NN.mf4) or crash journal (lap_NN.partial); "
                                                "several only with --view (the others as ghosts)")
    parser.add_argument("--vehicle", default=None, help="vehicle file or shipped name (default: the recorded one)")
    parser.add_argument("--controller", default=None, type=controller_option,
                        help="replay through the ECU with this controller (ytc ydc ytdc svc ..., module:Class)")
    parser.add_argument("--trust-plugin", action="store_true",
                        help="rebuild the plug-in controller the recording names (it runs that file's code; "
                             "its source must have the recorded sha256)")
    parser.add_argument("--force", action="store_true",
                        help="replay with the recorded plug-in even if its source differs from the recorded sha256")
    parser.add_argument("--estimator", default=None, choices=("net", "oracle"),
                        help="slip estimator of the replay's ECU (default: the recorded one)")
    parser.add_argument("--coupling", type=float, default=None, metavar="MBENGT",
                        help="replay with this fixed Haldex command instead")
    parser.add_argument("--closed-loop", action="store_true",
                        help="rebuild the recorded ECU and run it in the loop (instead of the recorded command)")
    parser.add_argument("--record", default=None, metavar="DIR", help="record the replayed lap under DIR")
    parser.add_argument("--view", action="store_true",
                        help="show the recording itself in the browser view (play, pause, speed, scrub; "
                             "further laps as ghosts); nothing is simulated")
    from dil_app.commands.view import add_view_options

    add_view_options(parser)


def run(args: argparse.Namespace) -> int:
    """Replay a recorded lap's driver inputs; exact with the same car, or what a change does."""
    from dil_app.commands.stopping import StopOnSignal

    if args.view:
        return _view(args)
    if len(args.lap) > 1:
        raise DilError(f"replay: one lap at a time ({len(args.lap)} given); several only with --view")
    args.lap = args.lap[0]
    # one lap's replay takes well under a second: a signal lets it finish and its recording
    # close, then one line and exit 128 + signum
    with StopOnSignal("replay", where=args.record or None) as stop:
        stop.at = "after the lap"
        return _replay(args)


# the options that change the simulated replay: --view simulates nothing
_SIMULATION_ONLY = (("vehicle", None), ("controller", None), ("trust_plugin", False), ("force", False),
                    ("estimator", None), ("coupling", None), ("closed_loop", False), ("record", None))


def _view(args: argparse.Namespace) -> int:
    """``--view``: the recordings in the browser view (``dil view``)."""
    from dil_app.commands import view

    given = [f"--{k.replace('_', '-')}" for k, off in _SIMULATION_ONLY if getattr(args, k) != off]
    if given:
        raise DilError(f"replay --view shows the recording itself, nothing is simulated: {', '.join(given)} "
                       f"not used (leave out --view to replay the inputs)")
    args.laps = args.lap
    return view.run(args)


def _replay(args: argparse.Namespace) -> int:
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.record.recorder import Recorder, file_info, run_folder, run_metadata
    from dil_app.record.recording import RecordingError, read_lap
    from dil_app.runtime.replay import compare_outputs, recorded_coupling, replay, time_lap
    from dil_app.vehicle import layout as L
    from dil_app.vehicle.coupling_source import FixedCoupling
    from dil_app.vehicle.pack import Car

    lap = read_lap(args.lap)
    meta = lap.meta
    rveh = meta.get("vehicle") or {}
    vname = args.vehicle or rveh.get("path")
    if not vname:
        raise RecordingError(lap.path, "no vehicle recorded (metadata field vehicle.path)")
    vehicle = load_vehicle(vname)
    car = Car.from_vehicle(vehicle)
    same_vehicle = vehicle.sha256 == rveh.get("sha256")
    notes = []
    if not same_vehicle:
        notes.append(f"vehicle {vehicle.path} differs from the recorded one "
                     f"(sha256 {vehicle.sha256[:12]} vs {str(rveh.get('sha256'))[:12]})")
    rc = meta.get("coupling") or {}
    if args.controller and args.coupling is not None:
        raise DilError("--controller and --coupling: give one")
    controller, plugin_note = args.controller, None
    if args.coupling is not None:
        source, closed = FixedCoupling(args.coupling), True
    elif args.controller or args.estimator or args.closed_loop or not same_vehicle:
        controller = _plugin_to_rebuild(lap, rc, args)
        source = recorded_coupling(lap, car, controller=controller, estimator=args.estimator)
        closed = source is not None
        plugin_note = _plugin_note(rc, getattr(getattr(source, "config", None), "controller", None))
        if plugin_note:
            notes.append(plugin_note)
    else:
        source, closed = None, False
    same_source = (args.coupling is None and (controller in (None, rc.get("controller")))
                   and (args.estimator in (None, rc.get("estimator"))) and plugin_note is None)
    flying = meta.get("launch") == "flying"
    if flying and closed and rc.get("type") == "ecu":
        notes.append("a flying lap: the recorded ECU ran on from the lap before, the rebuilt one powers up "
                     "at the lap's start, so the replay is not the lap bit for bit (the open-loop replay is)")
        same_source = False
    if closed and rc.get("type") == "ecu" and same_source:
        for name, info in (rc.get("calibration_files") or {}).items():
            now = file_info((info or {}).get("path"))
            if info and now and now["sha256"] != info.get("sha256"):
                notes.append(f"ECU {name} calibration {info.get('path')} changed since the recording")
                same_source = False
    course = None
    rcourse = meta.get("course") or {}
    if rcourse.get("path"):
        from dil_app.config.course_file import load_course

        try:
            course = load_course(rcourse["path"])
        except DilError as e:
            notes.append(f"course not timed: {e}")
    print(f"replay {lap.path}: {rveh.get('name')} on {rcourse.get('name', meta.get('maneuver', '-'))}, "
          f"driver {meta.get('driver')}; {lap_line(meta)}")
    print(f"  vehicle  {vehicle.path}{' (the recorded file)' if same_vehicle else ''}")
    if flying:
        st = lap.summary.get("start") or {}
        print(f"  start    flying lap: from the state the lap before crossed the line in "
              f"(t = {float(lap.t[0]) if len(lap.t) else math.nan:.3f} s, "
              f"{3.6 * float(st.get('speed', math.nan)):.1f} km/h, gear {st.get('gear', '-')})")
    what = getattr(source, "config", None)
    if source is None:
        how = "recorded Haldex command, open loop"
    elif what is not None:
        how = f"ECU controller {what.controller} (estimator {what.estimator}, seed {what.seed}), closed loop"
    else:
        how = f"fixed {getattr(source, 'value', 0.0):g} MBengt, closed loop"
    print(f"  coupling {how}")
    for n in notes:
        print(f"  note: {n}")
    recorder = None
    if args.record:
        extra = {"replay_of": str(lap.path),
                 "initial_state_source": "recorded" if same_vehicle else "rebuilt"}
        if meta.get("maneuver"):
            extra["maneuver"] = meta["maneuver"]
        rmeta = run_metadata(car=car, course=course, coupling=source, driver="replay", kind="replay",
                             seed=meta.get("seed"), extra=extra)
        folder = run_folder(args.record, "replay", car, course, name=None if course else "lap")
        recorder = Recorder(folder, rmeta)
        from dil_app.runtime.replay import initial_state_for

        recorder.begin_lap(int(meta.get("number", 1)), initial_state=initial_state_for(lap, car))
    t0 = time.perf_counter()
    try:
        res = replay(lap, car, source, recorder=recorder)
    finally:
        getattr(source, "close", lambda: None)()
    wall = time.perf_counter() - t0
    rec_out = lap.outputs()
    cmp = compare_outputs(rec_out, lap.as_recorded(res.outputs))  # like with like: as the file keeps them
    cmp["identical"] = lap.reproduced_by(res.outputs, res.inputs)  # bit for bit: the rows' sha256
    print(f"  {len(res.outputs)} of {len(rec_out)} steps in {wall:.2f} s wall"
          + ("" if res.complete else f"; stopped: {res.message}"))
    start = meta.get("timer_start_t") if flying else None  # a flying lap's rows begin past its line
    tr = time_lap(course, car, rec_out, start=start) if course is not None else None
    tn = time_lap(course, car, res.outputs, start=start) if course is not None else None
    if recorder is not None:
        s = {"number": int(meta.get("number", 1)), "reason": "replay"}
        if tn is not None:
            s.update(time=tn.time, penalty=tn.penalty, valid=tn.valid, finished=tn.finished,
                     sectors=list(tn.sectors))
        path = recorder.end_lap(s)
        recorder.close()
        if recorder.error is not None:  # a write failed: one line naming the folder
            raise recorder.error
        print(f"  replayed lap -> {path}")
    if cmp["identical"]:
        print(f"  replayed outputs equal the recorded ones bit for bit "
              f"({L.O_SIZE} outputs x {cmp['rows']} steps)")
        return 0
    expect_exact = same_vehicle and same_source and res.complete
    print(f"  {'':18s} {'recorded':>10s} {'replayed':>10s}")
    if tr is not None and tn is not None:
        print(f"  {'lap time [s]':18s} {fmt_time(tr.time):>10s} {fmt_time(tn.time):>10s}"
              + (f"   ({tn.time - tr.time:+.3f} s)" if tr.finished and tn.finished else ""))
    pb = cmp.get("peak_beta_deg", (math.nan, math.nan))
    print(f"  {'peak |beta| [deg]':18s} {pb[0]:10.2f} {pb[1]:10.2f}")
    if cmp["rows"]:
        diffs = ", ".join(f"{k} {v:.3g} {u}" for k, (v, u) in cmp["channels"].items())
        print(f"  max |difference|: {diffs}")
        print(f"  first difference at t = {cmp['first_difference_s']:.3f} s; "
              f"final positions {cmp['end_distance_m']:.2f} m apart")
    if expect_exact:
        print("  NOT identical although vehicle, inputs and coupling source are the recorded ones")
        return 1
    return 0


def _same_plugin(given: str, recorded: str) -> bool:
    """Whether the plug-in given names the recorded one (the same spec, or the same file and class)."""
    if given == recorded:
        return True
    (gm, _, gc), (rm, _, rcls) = given.rpartition(":"), recorded.rpartition(":")
    if gc != rcls or not (gm.endswith(".py") and rm.endswith(".py")):
        return False
    from pathlib import Path

    return Path(gm).resolve() == Path(rm).resolve()


def _plugin_to_rebuild(lap, rc: dict, args: argparse.Namespace):
    """The controller a closed-loop replay rebuilds: a recording never runs code by itself.

    A lap made by a plug-in controller is rebuilt only when the user gives that plug-in on the
    command line (``--controller``) or trusts the recorded one (``--trust-plugin``), and its
    source file has the sha256 the recording keeps (``--force``: whatever it has now, noted).
    """
    from dil_app.config.controller_plugin import PluginController
    from dil_app.ecu.controllers import is_plugin_spec
    from dil_app.record.recording import RecordingError

    recorded = rc.get("controller") if rc.get("type") == "ecu" else None
    given = args.controller
    if not recorded or not is_plugin_spec(recorded) or (given is not None and not _same_plugin(given, recorded)):
        return given  # a built-in recording, or another controller the user chose
    sha = (rc.get("plugin") or {}).get("sha256")
    if given is None and not args.trust_plugin:
        raise RecordingError(lap.path, f"made by the plug-in controller {recorded} (sha256 {sha}): a recording "
                                       f"never runs code; give --controller {recorded} or --trust-plugin to "
                                       f"rebuild it, or replay without --closed-loop/--estimator/--vehicle")
    if sha is None and not args.force:
        raise RecordingError(lap.path, f"the recording keeps no sha256 of its plug-in controller {recorded}: "
                                       f"its source cannot be checked (--force runs it anyway)")
    return PluginController(given or recorded, expect_sha256=None if args.force else sha)


def _plugin_note(rc: dict, built) -> str | None:
    """A note when the plug-in rebuilt is not the source the recording names (``--force``)."""
    sha = (rc.get("plugin") or {}).get("sha256")
    now = getattr(built, "sha256", None)
    if rc.get("plugin") and now is not None and now != sha and _same_plugin(str(built), str(rc.get("controller"))):
        return f"plug-in {built} differs from the recorded one (sha256 {now[:12]} vs {str(sha)[:12]})"
    return None
