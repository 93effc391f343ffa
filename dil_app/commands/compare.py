"""``dil compare LAP... [--ref LAP] [--png]``: laps aligned by distance, overlaid, with delta time, in an interactive HTML report."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dil_app.commands.outputs import add_force_option, check_output_folder
from dil_app.errors import DilError


def run(args: argparse.Namespace) -> int:
    """Align laps by distance along the course; an interactive HTML report (overlays, delta time, track map, sector times)."""
    from dil_app.analysis import compare as C
    from dil_app.analysis.report import text_table
    from dil_app.config.course_file import load_course

    paths = list(args.laps)
    ref_path = Path(args.ref) if args.ref else None
    if ref_path is not None and ref_path not in [Path(p) for p in C.expand(paths)]:
        paths.insert(0, str(ref_path))
    # the course: --track, else the one the recordings name, else the autocross (CSV laps carry none)
    course = load_course(args.track) if args.track else None
    if course is None:
        probe, _ = C.read_for_compare(paths, None)
        name = C.lap_course(probe)
        course = load_course(name if name else "autocross_2007")
    laps, skipped = C.read_for_compare(paths, course)
    for p, why in skipped:
        print(f"skipped {p}: {why}", file=sys.stderr)
    if not laps:
        raise DilError("compare: no lap could be read" + (f" ({len(skipped)} skipped)" if skipped else ""))
    check_output_folder(args.out, files=("index.html",), inputs=[*paths, args.track], force=args.force)
    ref = None  # the fastest lap is the reference
    if ref_path is not None:
        hits = [i for i, lap in enumerate(laps) if Path(lap.path) == ref_path]
        if not hits:
            raise DilError(f"--ref {ref_path}: was skipped, cannot be the reference")
        ref = hits[0]
    if len(laps) == 1:
        print(f"note: only one lap ({C.label_of(laps[0])}) to compare", file=sys.stderr)
    cmp = C.compare(laps, course, ref=ref, ds=args.ds, skipped=skipped)
    for p, why in cmp.skipped[len(skipped):]:
        print(f"skipped {p}: {why}", file=sys.stderr)
    h, rows = C.times_table(cmp)
    print(text_table(h, rows, title=f"laps on {cmp.course.name if cmp.course else 'maneuver runs'} "
                                    f"(reference {cmp.aligned.labels[cmp.aligned.ref]})"))
    if cmp.maneuvers:
        h, rows = C.maneuver_table(cmp)
        print()
        print(text_table(h, rows, title="maneuver figures"))
    index = C.write_report(cmp, args.out, png=args.png)
    print(f"report -> {index}" + (f" ({len(cmp.skipped)} file(s) skipped)" if cmp.skipped else ""))
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``dil compare``."""
    parser.add_argument("laps", nargs="+", metavar="LAP",
                        help="lap recordings (.mf4, or lap_NN.csv of dil autopilot), or folders of them")
    parser.add_argument("--ref", default=None, metavar="LAP", help="the reference lap (default: the fastest)")
    parser.add_argument("--track", default=None,
                        help="course the laps were driven on (default: from the recordings; CSV laps: "
                             "autocross_2007)")
    parser.add_argument("--ds", type=float, default=1.0, help="distance grid step [m] (default 1)")
    parser.add_argument("--out", default="runs/compare",
                        help="report folder (default runs/compare; replacing a report there needs --force)")
    parser.add_argument("--png", action="store_true",
                        help="also write each plot as a PNG beside the report (matplotlib), for papers")
    add_force_option(parser)
