"""``dil study``: rerun the thesis's simulation study (chapter 5) and write one report."""

from __future__ import annotations

import argparse
from pathlib import Path

from dil_app.commands.outputs import add_force_option, check_output_folder
from dil_app.commands.stopping import StopOnSignal
from dil_app.errors import DilError, WorkerLost


def _names(value: str | None) -> tuple[str, ...] | None:
    if value is None:
        return None
    names = tuple(v.strip() for v in value.split(",") if v.strip())
    if not names:
        raise DilError(f"empty list {value!r}")
    return names


def run(args: argparse.Namespace) -> int:
    """The thesis's study: maneuvers of 4.3 and autocross learning for each configuration, one HTML report."""
    from dil_app.analysis import study as S

    if args.from_results:  # rebuild the report of an earlier study
        res = S.load_results(args.from_results)
        check_output_folder(args.out, files=("index.html",), inputs=(args.from_results,), force=args.force)
        print(S.format_tables(res))
        print(f"\nreport -> {S.write_report(res, args.out, png=args.png)} (from {args.from_results}; "
              f"study wall time {res.wall:.1f} s on {res.workers} workers)")
        return 0
    if args.workers is not None and args.workers < 1:
        raise DilError(f"--workers: must be at least 1, got {args.workers}")
    base = S.quick_plan(args.laps or 5) if args.quick else S.StudyPlan()
    configs = _names(args.configs)
    plan = S.plan_from(base, maneuvers=_names(args.maneuvers), sides=_names(args.sides),
                       maneuver_configs=configs, laps=args.laps, repeats=args.repeat,
                       session_configs=_names(args.session_configs) or (
                           tuple(c for c in configs if c in S.SESSION_CONFIGS) if configs else None))
    if args.no_sessions:
        plan = S.plan_from(plan, session_configs=())
    if args.no_maneuvers:
        plan = S.plan_from(plan, maneuvers=())
    if not plan.jobs():
        raise DilError("study: nothing to run (no maneuvers and no sessions selected)")
    check_output_folder(args.out, files=("index.html", "results.pkl"), force=args.force)  # before the runs
    # a signal: no run is started, the running ones finish; the study has no resume yet, so
    # nothing of it is written (one line, exit 128 + signum)
    with StopOnSignal("study") as stop:
        res = S.run_study(plan, workers=args.workers, stop=stop)
        if stop():
            done = len(res.maneuvers) + len(res.sessions) + sum(len(v) for v in res.repeats.values())
            stop.at = f"after {done} of {len(plan.jobs())} runs"
            stop.kept = "no report written (a study does not resume yet: run it again)"
            return 1
        if res.lost:  # a worker ended (SIGTERM): stopped there, as for a signal
            done = len(res.maneuvers) + len(res.sessions) + sum(len(v) for v in res.repeats.values())
            raise WorkerLost(f"study: {res.lost}: stopped after {done} of {len(plan.jobs())} runs; no report "
                             "written (a study does not resume yet: run it again)")
    print()
    print(S.format_tables(res))
    index = S.write_report(res, args.out, png=args.png)
    S.save_results(res, Path(args.out) / "results.pkl")
    failed = sum(1 for r in (*res.maneuvers.values(), *res.sessions.values()) if r.error)
    print(f"\nreport -> {index}; study wall time {res.wall:.1f} s on {res.workers} workers"
          + (f"; {failed} runs failed (listed in the report)" if failed else ""))
    return 1 if failed else 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dil study``."""
    parser.add_argument("--out", default="runs/study",
                        help="report folder (default runs/study; replacing a report there needs --force)")
    parser.add_argument("--png", action="store_true",
                        help="also write each figure as a PNG beside the report (matplotlib), for papers")
    add_force_option(parser)
    parser.add_argument("--workers", type=int, default=None, help="worker processes (default: the machine's cores)")
    parser.add_argument("--quick", action="store_true",
                        help="a small study: left side only, 5-lap sessions (or --laps)")
    parser.add_argument("--laps", type=int, default=None,
                        help="learning laps per session (default: the thesis's count, table B.2: 52-55)")
    parser.add_argument("--maneuvers", default=None, help="comma list of corner_exit, lane_change, step_steer")
    parser.add_argument("--sides", default=None, help="comma list of left, right")
    parser.add_argument("--configs", default=None,
                        help="comma list of rwd, passive, ytc, ydc, ytdc, svc-net, svc-oracle (default all)")
    parser.add_argument("--session-configs", default=None,
                        help="configurations of the learning sessions (default passive, rwd, ytdc, svc-net, svc-oracle)")
    parser.add_argument("--repeat", type=int, default=None, metavar="N",
                        help="drive each configuration's session N times, the autopilot's learning rate nudged by "
                             "0.1 %% each time, and table the spread of the best laps: the noise floor under a "
                             "lap-time difference (default 1)")
    parser.add_argument("--no-sessions", action="store_true", help="maneuvers only")
    parser.add_argument("--no-maneuvers", action="store_true", help="learning sessions only")
    parser.add_argument("--from-results", default=None, metavar="PKL",
                        help="rebuild the report from an earlier study's results.pkl instead of running")
