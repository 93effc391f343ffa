"""``dil laptime``: the quasi-steady-state lap time of a car on a course, on its own g-g-v envelope.

The envelope comes from the car's model (:func:`dil_app.analysis.laptime.envelope`: ramp
steer, full-throttle and threshold-braking runs at a fixed Haldex command; without
``--coupling``, the Haldex car's is the better of the open and locked envelopes at each speed,
:func:`dil_app.analysis.driver_eval.bound_envelope`, as the autopilot now drives it with a
controller by default); the path is the
centreline or the minimum-curvature line (:mod:`dil_app.track.racing_line`) within the road
less the car's half-track and ``LINE_ROOM``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dil_app.commands.options import add_vehicle_option
from dil_app.commands.outputs import add_force_option, check_output, vehicle_inputs
from dil_app.errors import ConfigError, DilError

LINE_ROOM = 0.3  # [m] the wheel centres' distance from the road edge on the min-curvature line (chosen)
LINE_DS = 1.0  # [m] station spacing of the line and the speed profile
LINES = ("centre", "min-curvature", "autopilot")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dil laptime``."""
    add_vehicle_option(parser)
    parser.add_argument("--track", default="autocross_2007",
                        help="course file or shipped name (default: autocross_2007)")
    parser.add_argument("--line", choices=LINES, default="min-curvature",
                        help="the path: the centreline, the minimum-curvature line (default) or the "
                             "autopilot's own line (its elastic band, edge margin as it drives)")
    parser.add_argument("--coupling", type=float, default=None,
                        help="fixed Haldex command [MBengt] for the envelope (default: none; the Haldex car's "
                             "envelope is then the better of 0 and 5000 MBengt at each speed, the range any "
                             "controller, the default YTDC included, commands in: a bound for each; a controller "
                             "has no steady state of its own)")
    parser.add_argument("--csv", default=None, metavar="FILE", help="write the speed trace as CSV")
    parser.add_argument("--plot", default=None, metavar="FILE.png", help="write a plot of the lap")
    add_force_option(parser)


def _output(path: str, inputs: tuple[str, ...], what: str, force: bool, others=()) -> Path:
    """The output path (:func:`~dil_app.commands.outputs.check_output`), refused also when its folder does not exist."""
    out = check_output(path, inputs=inputs, force=force, what=what, others=others)
    if not out.parent.is_dir():
        raise ConfigError(path, None, f"{what}: folder {out.parent} does not exist")
    return out


def _autopilot_line(course):
    """The line the autopilot plans and drives (:func:`dil_app.driver.autopilot.racing_line`), its
    curvature smoothed over the same +-2 m as the autopilot smooths it."""
    import numpy as np

    from dil_app.driver.autopilot import AutopilotParams, racing_line
    from dil_app.track.racing_line import line_from_offsets, stations

    p = AutopilotParams()
    s = stations(course, p.ds)
    x, y, hd = (np.asarray(a, float) for a in course.pose(s))
    off = racing_line(x, y, hd, max(course.road_width / 2 - p.edge_margin, 0.0), course.closed)
    line = line_from_offsets(course, s, off, smooth=p.smooth)
    return line, f"the autopilot's line ({p.edge_margin:g} m from the road edges; {line.length:.1f} m)"


def run(args: argparse.Namespace) -> int:
    """Print the QSS lap time, sectors and envelope figures; optionally write the trace and a plot."""
    import numpy as np

    from dil_app.analysis.laptime import envelope, lap, plot
    from dil_app.config.course_file import load_course
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.track.racing_line import centre_line, min_curvature_line
    from dil_app.vehicle.pack import Car

    vehicle = load_vehicle(args.vehicle or "fs_racecar")
    course = load_course(args.track)
    if args.coupling is not None and (not np.isfinite(args.coupling) or args.coupling < 0.0):
        raise DilError(f"--coupling: must be a finite command >= 0 MBengt, got {args.coupling}")
    inputs = (*vehicle_inputs(vehicle), str(course.path))
    csv_path = _output(args.csv, inputs, "--csv", args.force) if args.csv else None
    png_path = _output(args.plot, inputs, "--plot", args.force, others=(csv_path,)) if args.plot else None
    if png_path is not None and png_path.suffix.lower() != ".png":
        raise ConfigError(args.plot, None, "--plot: must end in .png")
    car = Car.from_vehicle(vehicle)
    name = vehicle.params.name
    if args.coupling is None:
        from dil_app.analysis.driver_eval import bound_envelope

        ggv, coupling_what = bound_envelope(car, course.mu_road)
    else:
        ggv = envelope(car, coupling=args.coupling, mu=course.mu_road)
        coupling_what = f"Haldex command {args.coupling:g} MBengt"
    g = ggv.g
    if args.line == "centre":
        line = centre_line(course, LINE_DS)
        what = "the centreline"
    elif args.line == "autopilot":
        line, what = _autopilot_line(course)
    else:
        track = max(float(vehicle.params.geometry.track_front), float(vehicle.params.geometry.track_rear))
        margin = track / 2.0 + LINE_ROOM
        if margin >= course.road_width / 2.0:
            raise ConfigError(course.path or course.name, "road.width",
                              f"{course.road_width:g} m leaves no room for a line {margin:.2f} m from each edge")
        line = min_curvature_line(course, margin=margin, ds=LINE_DS)
        what = (f"the minimum-curvature line ({margin:.2f} m from the road edges: half-track "
                f"{track / 2:.2f} m + {LINE_ROOM:g} m; {line.length:.1f} m"
                f"{'' if line.converged else ', NOT converged'})")
    try:
        res = lap(course, ggv, line)
    except ValueError as e:  # e.g. an envelope with no drive at all: the car never moves
        raise DilError(f"{vehicle.path}: no lap on {course.name}: {e}") from None
    print(f"laptime: {name} on {course.name} ({course.length:.0f} m, road mu {course.mu_road:g}), "
          f"{coupling_what}, along {what}")
    print(f"envelope from the model (friction ellipse, exponent {ggv.exponent:g}; top speed "
          f"{ggv.v_max:.1f} m/s):")
    print(f"  {'v [m/s]':>8s} {'ay left [g]':>11s} {'ay right [g]':>12s} {'ax drive [g]':>12s} "
          f"{'braking [g]':>11s}")
    for v, al, ar, ad, ab in ggv.figures((10.0, 15.0, 20.0, 25.0, 30.0)):
        print(f"  {v:8.1f} {al / g:11.3f} {ar / g:12.3f} {ad / g:12.3f} {ab / g:11.3f}")
    if ggv.lock_limited:
        print("  (steering lock before the grip at " + ", ".join(f"{v:g}" for v in ggv.lock_limited)
              + " m/s: the grip of the next speed up taken there)")
    prof = res.profile
    print(f"QSS lap {res.lap_time:.3f} s   top speed {float(np.max(prof.v)) * 3.6:.1f} km/h   "
          f"slowest apex {float(np.min(prof.v[prof.s > 5.0])) * 3.6:.1f} km/h")
    if len(res.sectors) > 1:
        print("sectors " + "  ".join(f"{x:7.3f}" for x in res.sectors) + " s")
    if csv_path is not None:
        cols = np.column_stack([res.line.s, prof.s, res.time_at(res.line.s), prof.v, prof.ax, prof.ay,
                                prof.v_apex, res.line.offset, res.line.x, res.line.y, res.line.curvature])
        header = ("s_centre [m],s_line [m],time [s],speed [m/s],ax [m/s^2],ay [m/s^2],apex_speed [m/s],"
                  "offset [m],x [m],y [m],curvature [1/m]")
        try:
            np.savetxt(csv_path, cols, delimiter=",", fmt="%.9g", header=header, comments="")
        except OSError as e:
            raise ConfigError(str(csv_path), None, f"cannot write: {e.strerror}") from None
        print(f"speed trace ({len(cols)} rows) -> {csv_path}")
    if png_path is not None:
        fig = plot(res, ggv, course, title=f"{name} on {course.name}: QSS lap {res.lap_time:.3f} s")
        try:
            fig.savefig(png_path, dpi=100)
        except OSError as e:
            raise ConfigError(str(png_path), None, f"cannot write: {e.strerror}") from None
        print(f"plot -> {png_path}")
    return 0
