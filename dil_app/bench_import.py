"""What `dil import-course` costs: the shipped GPX route imported as the shipped course was made.

``python -m dil_app.bench_import`` imports ``tracks/sources/oschersleben_ccourse-ONTRACK.gpx``
with ``--width 10 --tolerance 2.5`` (the command in ``tracks/oschersleben_c_course.yaml``'s
header), prints the wall and CPU time beside the load average (the machine is shared: a time
means nothing without it), the fit (segments, largest and rms deviation of the 1 m points from
the course as written) and the same figures of the shipped course, and whether the two courses'
segments are the same. ``--points N``: the route's first N points only (an open stretch), a
quicker case; ``--repeat N``: that many times, each timed.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from dil_app.config.course_file import TRACKS_DIR, load_course
from dil_app.config.course_import import POINT_SPACING, import_gpx
from dil_app.config.gpx_file import read_gpx
from dil_app.proc import load_average
from dil_app.track import fit as F

GPX = TRACKS_DIR / "sources" / "oschersleben_ccourse-ONTRACK.gpx"
SHIPPED = "oschersleben_c_course"
WIDTH, TOLERANCE = 10.0, 2.5  # as the shipped course's header says it was made


def _load() -> str:
    la = load_average()  # None where the OS keeps none (Windows)
    return "load %.2f %.2f %.2f" % la if la is not None else "load n/a"


def _deviation(course, pts):
    _, d = course.project(pts[:, 0], pts[:, 1])
    d = np.abs(np.atleast_1d(d))
    return float(d.max()), float(math.sqrt(np.mean(d ** 2)))


def _kinds(segments) -> str:
    n_st = sum(s.kind == "straight" for s in segments)
    return f"{len(segments)} segments ({n_st} straights, {len(segments) - n_st} arcs)"


def run(points: int | None = None, repeat: int = 1) -> None:
    """Import the route (all of it, or its first ``points`` points) ``repeat`` times and print the figures."""
    raw, _ = read_gpx(GPX)
    what = f"{GPX.name}, {len(raw)} points" if points is None else f"{GPX.name}, its first {points} points (open)"
    print(f"dil import-course {what}, --width {WIDTH:g} --tolerance {TOLERANCE:g}")
    for i in range(repeat):
        before = _load()
        t0, c0 = time.perf_counter(), time.process_time()
        if points is None:
            imp = import_gpx(GPX, width=WIDTH, tolerance=TOLERANCE)
            segs, dmax, drms = imp.course.segments, imp.max_deviation, imp.rms_deviation
        else:
            pts = F.resample(raw[:points], POINT_SPACING, False)
            fit = F.fit_arcs(pts, closed=False, tolerance=TOLERANCE)
            segs, dmax, drms = fit.segments, fit.max_deviation, fit.rms_deviation
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        print(f"  run {i + 1}: {wall:.1f} s wall, {cpu:.1f} CPU-s ({before} before, {_load()} after)")
    print(f"  fit: {_kinds(segs)}, max deviation {dmax:.3f} m, rms {drms:.3f} m")
    if points is None:
        shipped = load_course(SHIPPED)
        smax, srms = _deviation(shipped, imp.points)
        print(f"  shipped {SHIPPED}: {_kinds(shipped.segments)}, max deviation {smax:.3f} m, rms {srms:.3f} m")
        same_kinds = [s.kind for s in shipped.segments] == [s.kind for s in imp.course.segments]
        diffs = [(abs(a.length - b.length), abs(a.radius - b.radius)) for a, b in
                 zip(shipped.segments, imp.course.segments)] if same_kinds else []
        if same_kinds:
            dl = max(d[0] for d in diffs)
            dr = max(d[1] for d in diffs)
            print(f"  the same segment kinds in the same order; lengths differ by up to {dl:.3f} m, "
                  f"radii by up to {dr:.3f} m")
        else:
            print("  different segments: " + ", ".join(s.kind for s in imp.course.segments))


def main(argv: list[str] | None = None) -> int:
    """``python -m dil_app.bench_import [--points N] [--repeat N]``."""
    ap = argparse.ArgumentParser(prog="python -m dil_app.bench_import", description=__doc__.split("\n")[0])
    ap.add_argument("--points", type=int, default=None, help="the route's first N points only (open)")
    ap.add_argument("--repeat", type=int, default=1, help="imports to time (default 1)")
    args = ap.parse_args(argv)
    if args.points is not None and not 4 <= args.points:
        ap.error("--points must be at least 4")
    run(args.points, max(1, args.repeat))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
