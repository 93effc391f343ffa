"""``dil evaluate-driver``: how close the learning autopilot gets to each car's QSS bound.

For each car and course: the QSS lap (the bound), the autopilot's first, 10th, 15th and best
lap of a learning session, the gap to the bound, cones and time off the road per lap after
lap 5, and whether the goal holds (:mod:`dil_app.analysis.driver_eval`). Sessions run in
parallel on ``--workers`` processes.
"""

from __future__ import annotations

import argparse
import time

from dil_app.commands.autopilot import LINES, add_standing_laps_option
from dil_app.commands.options import SHIPPED_VEHICLES
from dil_app.commands.stopping import StopOnSignal
from dil_app.errors import DilError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dil evaluate-driver``."""
    parser.add_argument("--vehicles", default=",".join(SHIPPED_VEHICLES),
                        help="comma list of vehicle files or shipped names (default: the three shipped)")
    parser.add_argument("--tracks", default="autocross_2007",
                        help="comma list of course files or shipped names (default: autocross_2007)")
    parser.add_argument("--laps", type=int, default=30, help="laps of each learning session (default 30)")
    parser.add_argument("--line", choices=LINES, default="band",
                        help="the line the autopilot drives: its elastic band (default) or the minimum-curvature line")
    parser.add_argument("--workers", type=int, default=2, help="sessions in parallel (default 2; 1: in this process)")
    parser.add_argument("--set", action="append", metavar="autopilot.FIELD=VALUE",
                        help="drive every session with this autopilot setting instead of its default, e.g. "
                             "autopilot.edge_margin=1.25 or autopilot.learn_rate=0.1001 (repeatable; the "
                             "fields are AutopilotParams', numbers only)")
    add_standing_laps_option(parser)


def _settings(texts: list[str] | None) -> tuple[tuple[str, float], ...]:
    """``--set autopilot.FIELD=VALUE`` -> ((FIELD, VALUE), ...), each checked (one line, exit 2, if not)."""
    from dil_app.analysis.study import autopilot_params
    from dil_app.commands.validate import parse_setting

    pairs = []
    for text in texts or ():
        path, value, vehicles = parse_setting(text)
        if vehicles or not path.startswith("autopilot."):
            raise DilError(f"--set: evaluate-driver takes autopilot.FIELD=VALUE settings only, got {text!r}")
        pairs.append((path, value))
    params = autopilot_params(tuple(pairs))  # unknown fields and non-numbers: one line naming the setting
    return tuple((p[len("autopilot."):], getattr(params, p[len("autopilot."):])) for p, _ in pairs)


def _names(text: str, what: str) -> list[str]:
    names = [t.strip() for t in text.split(",") if t.strip()]
    if not names:
        raise DilError(f"{what}: give at least one name")
    return names


def _init_worker(parent: int, by_main_thread: bool) -> None:
    """A pool worker: ordinary scheduling, gone when the command's process goes, deaf to SIGINT and
    SIGHUP (a terminal's Ctrl-C and hang-up reach the whole group; the command's process answers
    them and ends the pool with SIGTERM)."""
    import signal

    from dil_app.proc import child_start

    child_start(parent, by_main_thread)
    for sig in (signal.SIGINT, signal.SIGHUP):
        signal.signal(sig, signal.SIG_IGN)


def _run_jobs(jobs: list[tuple[str, str]], args: argparse.Namespace) -> list:
    """Each (vehicle, course) job's :class:`~dil_app.analysis.driver_eval.Evaluation`, in order."""
    from dil_app.analysis.driver_eval import evaluate

    if args.workers == 1 or len(jobs) == 1:
        return [evaluate(v, t, args.laps, args.line, args.settings, args.standing_laps) for v, t in jobs]
    import multiprocessing

    from dil_app.proc import child_args

    ctx = multiprocessing.get_context("spawn")
    pool = ctx.Pool(processes=min(args.workers, len(jobs)), initializer=_init_worker, initargs=child_args())
    try:
        pending = [pool.apply_async(evaluate, (v, t, args.laps, args.line, args.settings, args.standing_laps))
                   for v, t in jobs]
        rows = [r.get() for r in pending]
    except BaseException:
        pool.terminate()  # a signal or a failed job: end the running sessions, do not wait for them
        raise
    pool.close()
    pool.join()
    return rows


def run(args: argparse.Namespace) -> int:
    """Print the evaluation table; exit 0 (the goal's verdicts are in the table, not the status)."""
    from dil_app.analysis.driver_eval import table
    from dil_app.config.course_file import load_course
    from dil_app.config.vehicle_file import load_vehicle

    if args.laps < 1:
        raise DilError("--laps: must be at least 1")
    if args.workers < 1:
        raise DilError("--workers: must be at least 1")
    args.settings = _settings(args.set)
    vehicles = _names(args.vehicles, "--vehicles")
    tracks = _names(args.tracks, "--tracks")
    for v in vehicles:  # bad input stops here, in one line naming the file, before any worker starts
        load_vehicle(v)
    for t in tracks:
        load_course(t)
    jobs = [(v, t) for t in tracks for v in vehicles]
    print(f"evaluate-driver: {len(vehicles)} car(s) x {len(tracks)} course(s), {args.laps} laps each, "
          f"line {args.line}, {'standing laps on closed courses' if args.standing_laps else 'flying laps on closed courses'}, "
          f"{min(args.workers, len(jobs))} worker(s)"
          + "".join(f", autopilot.{k}={v:g}" for k, v in args.settings), flush=True)
    t0 = time.perf_counter()
    # SIGINT, SIGTERM, SIGHUP end it at once (nothing is written before the table): one line, 128 + signum;
    # the workers exit with this process
    with StopOnSignal("driver evaluation", polite=False):
        rows = _run_jobs(jobs, args)
    for line in table(rows):
        print(line)
    print(f"[{time.perf_counter() - t0:.1f} s wall]")
    return 0
