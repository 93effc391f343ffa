"""``dil import-course``: a course file from a cone map (CSV) or a GPS track (GPX).

The centreline is fitted with straights and arcs within ``--tolerance``
(:mod:`dil_app.config.course_import`); the file is written only where the house's output
rules allow (:mod:`dil_app.commands.outputs`: never over an input or without ``--force``
over an existing file; into the shipped ``tracks/`` only with ``--ship``).
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from dil_app.commands.outputs import add_force_option, check_output
from dil_app.errors import ConfigError, DilError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``dil import-course``."""
    parser.add_argument("file", help="a cone map (.csv: tag,x,y[,...]; blue left, yellow right, orange "
                                     "start/finish) or a GPS track (.gpx)")
    parser.add_argument("--out", required=True, help="the course file to write (.yaml)")
    parser.add_argument("--width", type=float, default=None,
                        help="road width [m]; needed for a GPX track; a cone map's default: as wide as its cones allow")
    parser.add_argument("--name", default=None, help="the course's name (default: the input file's stem)")
    parser.add_argument("--tolerance", type=float, default=0.10,
                        help="largest distance [m] of a centreline point from the fitted straights and arcs "
                             "(default 0.10)")
    parser.add_argument("--source", default="",
                        help="where the input comes from and its licence, written into the file's header")
    loop = parser.add_mutually_exclusive_group()
    loop.add_argument("--closed", dest="closed", action="store_const", const=True, default=None,
                      help="a GPX track is a lap (default: when it ends within a road width of its start)")
    loop.add_argument("--open", dest="closed", action="store_const", const=False, help="a GPX track is not a lap")
    parser.add_argument("--ship", action="store_true",
                        help="allow --out in the shipped tracks/ folder (with --force: over an existing course)")
    add_force_option(parser)


def run(args: argparse.Namespace) -> int:
    """Import the course, print what the fit measured, and write the file."""
    from dil_app.config.course_import import import_cone_map, import_gpx

    src = Path(args.file)
    kind = src.suffix.lower()
    if kind not in (".csv", ".gpx"):
        raise ConfigError(args.file, None, "must be a cone map (.csv) or a GPS track (.gpx)")
    if Path(args.out).suffix.lower() not in (".yaml", ".yml"):
        raise DilError(f"--out {args.out}: a course file ends in .yaml")
    if args.width is not None and not (math.isfinite(args.width) and 0.0 < args.width <= 1000.0):
        raise DilError(f"--width: must be a road width in (0, 1000] m, got {args.width}")
    out = check_output(args.out, inputs=(args.file,), force=args.force, ship=args.ship)
    if kind == ".csv":
        if args.closed is not None:
            raise DilError("--closed/--open: a cone map says itself whether it is a loop")
        imp = import_cone_map(src, tolerance=args.tolerance, width=args.width, name=args.name, source=args.source)
    else:
        if args.width is None:
            raise DilError("--width: a GPS track needs the road width [m] (the FS rules' minimum is 3 m)")
        imp = import_gpx(src, width=args.width, tolerance=args.tolerance, name=args.name, source=args.source,
                         closed=args.closed)
    c = imp.course
    n_st = sum(s.kind == "straight" for s in imp.fit.segments)
    print(f"{args.file}: {len(imp.points)} centreline points, {'closed' if c.closed else 'open'}, "
          f"{c.length:.1f} m")
    print(f"  fit: {len(c.segments)} segments ({n_st} straights, {len(c.segments) - n_st} arcs), "
          f"max deviation {imp.max_deviation:.3f} m (tolerance {args.tolerance:g} m), rms {imp.rms_deviation:.3f} m")
    print(f"  road {imp.width:.2f} m wide, {len(c.cones)} cones, start line at {c.start_s:.2f} m")
    for note in imp.notes:
        print(f"  note: {note}")
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(imp.text, encoding="utf-8")
    os.replace(tmp, out)
    print(f"  -> {out}")
    return 0
