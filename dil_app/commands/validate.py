"""``dil validate``: the thesis's chapter-5 claims scored on our car (``tracks/claims.yaml``)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import yaml

from dil_app.commands.outputs import add_force_option, check_output_folder
from dil_app.errors import DilError


def parse_setting(text: str) -> tuple[str, Any, tuple[str, ...]]:
    """``[VEHICLE,...:]PATH=VALUE`` -> (path, value, vehicles)."""
    if "=" not in text:
        raise DilError(f"--set: expected [VEHICLE:]PATH=VALUE, got {text!r}")
    left, value = text.split("=", 1)
    vehicles: tuple[str, ...] = ()
    if ":" in left:
        v, left = left.split(":", 1)
        vehicles = tuple(x.strip() for x in v.split(",") if x.strip())
    path = left.strip()
    if not path:
        raise DilError(f"--set: no parameter path in {text!r}")
    return path, yaml.safe_load(value), vehicles


def run(args: argparse.Namespace) -> int:
    """Score the thesis's chapter-5 claims on our car: maneuvers in a minute, --sessions for the autocross."""
    from dil_app.analysis import claims as C
    from dil_app.analysis import study as S
    from dil_app.analysis import validate as V

    if args.workers is not None and args.workers < 1:
        raise DilError(f"--workers: must be at least 1, got {args.workers}")
    claims = C.load_claims(args.claims)
    if args.only:
        want = {x.strip() for x in args.only.split(",") if x.strip()}
        unknown = want - {c.id for c in claims}
        if unknown:
            raise DilError(f"--only: unknown claim {sorted(unknown)[0]!r} (ids are in {args.claims or C.DEFAULT_CLAIMS})")
        claims = [c for c in claims if c.id in want]
    out = Path(args.out)
    if args.authority:
        overrides = tuple(parse_setting(s) for s in args.set or ())
        h, rows = V.authority(overrides=overrides)
        print("What a fixed Haldex command does (fs_racecar, the claims' windows): a controller can change "
              "the handling only over the commands where these change")
        print(V.format_table(h, rows))
        return 0
    if args.tornado is not None:
        guesses = V.load_sensitivity(args.tornado or None)
        check_output_folder(out, files=("tornado.txt", "tornado.json", "index.html"),  # before anything runs
                            inputs=(args.claims, args.tornado or None), force=args.force)
        base, rows = V.tornado([c for c in claims if not c.is_session], guesses, workers=args.workers)
        print()
        print(C.format_scorecard(base))
        print()
        h, r = V.tornado_rows(base, rows)
        print(V.format_table(h, r))
        out.mkdir(parents=True, exist_ok=True)
        hd, rd = V.tornado_detail(base, rows)
        (out / "tornado.txt").write_text(V.format_table(h, r) + "\n\n" + V.format_table(hd, rd) + "\n",
                                         encoding="utf-8")
        (out / "tornado.json").write_text(json.dumps(
            {"shipped": C.scores_json(base),
             "guesses": [{"path": t.guess.path, "low": t.guess.low, "high": t.guess.high,
                          "shipped": t.guess.shipped, "why": t.guess.why, "vehicles": list(t.guess.vehicles),
                          "at_low": C.scores_json(t.low), "at_high": C.scores_json(t.high)} for t in rows]},
            indent=1), encoding="utf-8")
        index = V.write_tornado_report(base, rows, out)
        print(f"\ntornado -> {index}, {out / 'tornado.txt'}, {out / 'tornado.json'}")
        return 0
    overrides = tuple(parse_setting(s) for s in args.set or ())

    def say(line: str) -> None:  # the study's first and last lines, and session laps only when asked
        if args.progress or line.startswith("study"):
            print(line, flush=True)

    if args.repeat is not None and not args.sessions:
        raise DilError("--repeat: repeats the learning sessions; add --sessions")
    # a bad --set says so first; then the scorecard's place, both before anything runs
    V.check_overrides(V.plan_for(claims, args.sessions, args.laps, overrides, args.repeat or 1).validate())
    check_output_folder(out, files=("scorecard.json",), inputs=(args.claims,), force=args.force)
    scores, res = V.run_validation(claims, sessions=args.sessions, laps=args.laps, workers=args.workers,
                                   overrides=overrides, repeats=args.repeat or 1, say=say)
    print()
    print(C.format_scorecard(scores))
    if res.repeats:
        from dil_app.analysis.report import text_table

        h, rows = S.noise_table(res)
        print()
        print(text_table(h, rows, f"The noise floor: best laps over {res.plan.repeats} sessions a configuration "
                                  "(the claims are scored on run 1)"))
    out.mkdir(parents=True, exist_ok=True)
    (out / "scorecard.json").write_text(json.dumps(
        {"overrides": [list(o[:2]) + [list(o[2])] for o in overrides], "sessions": bool(args.sessions),
         "claims": C.scores_json(scores)}, indent=1), encoding="utf-8")
    print(f"scorecard -> {out / 'scorecard.json'}")
    failed = [r for r in (*res.maneuvers.values(), *res.sessions.values()) if r.error]
    for r in failed:
        print(f"run failed: {r.job.name}: {r.error}")
    return 1 if failed else 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dil validate``."""
    parser.add_argument("--claims", default=None, help="claims file (default tracks/claims.yaml)")
    parser.add_argument("--only", default=None, help="comma list of claim ids to score")
    parser.add_argument("--sessions", action="store_true",
                        help="also run the autocross learning sessions of 5.1.4 (minutes)")
    parser.add_argument("--repeat", type=int, default=None, metavar="N",
                        help="with --sessions: drive each session N times, the autopilot's learning rate nudged "
                             "by 0.1 %% each, and table the spread of the best laps (the noise floor)")
    parser.add_argument("--laps", type=int, default=None,
                        help="learning laps per session (default the thesis's count, 52-55)")
    parser.add_argument("--workers", type=int, default=None, help="worker processes (default: the machine's cores)")
    parser.add_argument("--set", action="append", metavar="[VEHICLE:]PATH=VALUE",
                        help="change a parameter for this scorecard, e.g. tires.scaling.LMUY=0.65 or "
                             "fs_racecar:coupling.hydraulic_lag=0.1 or ecu.shaping.lag_weight=previous; driver.accel_max=4 "
                             "changes the maneuver driver, autopilot.learn_rate=0.1001 the sessions' (repeatable)")
    parser.add_argument("--tornado", nargs="?", const="", default=None, metavar="FILE",
                        help="sensitivity of every claim to each guessed parameter over its range "
                             "(default tracks/sensitivity.yaml)")
    parser.add_argument("--authority", action="store_true",
                        help="instead of the claims: each maneuver at fixed Haldex commands 0-5000 MBengt, to show "
                             "over which commands the coupling changes the car at all")
    parser.add_argument("--progress", action="store_true", help="a line per finished run (default: the first and last)")
    parser.add_argument("--out", default="runs/validate",
                        help="folder for scorecard.json / tornado files (replacing them needs --force)")
    add_force_option(parser)
