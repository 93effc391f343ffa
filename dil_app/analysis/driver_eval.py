"""How close the learning autopilot gets to the car's limit: ``dil evaluate-driver``'s table.

For each car and course: the quasi-steady-state (QSS) lap time on the car's own g-g-v
envelope along the minimum-curvature line (:mod:`dil_app.analysis.laptime`, as ``dil laptime``
computes it: the bound), then a learning session of the autopilot (30 laps by default) with
the car's default coupling (:func:`default_coupling`): its first, 10th, 15th and best lap, the
gap of the best lap to the bound, cones and time off the road per lap after lap 5, and whether
the goal of issue 18 holds: the best lap by lap 15 within 4 % of the bound, no lap with time
off the road, no cone after lap 5.

The envelope a controller works in (:func:`bound_envelope`): the Haldex car's coupling can be
commanded anywhere from open to locked, so its bound takes, at each speed, the better of the
envelopes at 0 and 5000 MBengt (the ends of any controller's command, thesis 3.7); the passive
and RWD cars' couplings take no command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from dil_app.analysis import laptime as LT
from dil_app.analysis.laptime import GGV
from dil_app.vehicle import layout as L

HALDEX = 1  # P_CPL_TYPE of the Haldex coupling (dil_app/vehicle/layout.py)
LOCKED = 5000.0  # [MBengt] the largest command, thesis 3.7
DEFAULT_CONTROLLER = "ytdc"  # the shipped controller (dil drive's default)
LINE_ROOM = 0.3  # [m] the wheel centres' room to the road edge on the bound's line, as dil laptime's
GOAL_GAP = 4.0  # [%] the best lap by GOAL_LAP within this of the bound (issue 18)
GOAL_LAP = 15
CLEAN_AFTER = 5  # no cones after this lap (issue 18)


def has_haldex(car) -> bool:
    """The car's centre coupling is a Haldex (takes a command) rather than viscous or none."""
    return int(round(float(car.P[L.P_CPL_TYPE]))) == HALDEX


def default_coupling(car) -> tuple[str | None, str]:
    """The controller a command drives with when none is named, and why.

    The shipped car (a Haldex) drives with the shipped controller, YTDC, as ``dil drive`` does;
    a car whose coupling takes no command (passive viscous, RWD) gets none.
    """
    if has_haldex(car):
        return DEFAULT_CONTROLLER, "the default: the shipped controller, as dil drive"
    kind = "a viscous centre coupling" if int(round(float(car.P[L.P_CPL_TYPE]))) == 2 else "no centre coupling"
    return None, f"no controller: {kind}, nothing to command"


def best_of(a: GGV, b: GGV, source: str) -> GGV:
    """The envelope with, at each speed of ``a``'s grid, the larger of ``a``'s and ``b``'s limits."""
    v = a.speeds

    def up(x, y):
        return np.maximum(x, np.interp(v, b.speeds, y))

    return GGV(speeds=v, ay_left=up(a.ay_left, b.ay_left), ay_right=up(a.ay_right, b.ay_right),
               ax_drive=up(a.ax_drive, b.ax_drive), ax_brake=up(a.ax_brake, b.ax_brake),
               v_max=max(a.v_max, b.v_max), exponent=a.exponent,
               lock_limited=tuple(sorted(set(a.lock_limited) & set(b.lock_limited))), source=source, g=a.g)


def bound_envelope(car, mu: float) -> tuple[GGV, str]:
    """The envelope of the car under any controller: (GGV, a few words saying what it is)."""
    if not has_haldex(car):
        return LT.envelope(car, 0.0, mu), "no Haldex: its coupling takes no command"
    open_, locked = LT.envelope(car, 0.0, mu), LT.envelope(car, LOCKED, mu)
    what = f"Haldex: the better of {0:g} and {LOCKED:g} MBengt at each speed (any controller's range)"
    return best_of(open_, locked, f"{car.vehicle.params.name}: {what}"), what


def bound_line(course, car):
    """The minimum-curvature line the bound is driven on (``dil laptime``'s default line)."""
    from dil_app.track.racing_line import min_curvature_line

    g = car.vehicle.params.geometry
    margin = max(float(g.track_front), float(g.track_rear)) / 2.0 + LINE_ROOM
    return min_curvature_line(course, margin=margin, ds=1.0)


@dataclass(frozen=True)
class Evaluation:
    """One car on one course: the bound and what the autopilot made of it."""

    vehicle: str
    course: str
    coupling: str  # what drove the coupling
    line: str  # the autopilot's line
    bound: float  # [s] QSS lap on the minimum-curvature line
    times: tuple[float, ...]  # [s] each lap's time incl. cone penalties (nan: not finished)
    cones: tuple[int, ...]
    off_road: tuple[float, ...]  # [s] off the road per lap
    finished: tuple[bool, ...]
    valid: tuple[bool, ...]
    sector_gap: tuple[float, ...] = field(default=())  # [s] best lap's sectors minus the bound's
    laps: str = "standing laps"  # how the session's laps began (runtime.session.launch_mode)
    believed: tuple[float, float, float] = (math.nan, math.nan, math.nan)  # [-] the lateral grip the
    # driver believes at the end, over the envelope's (both at 15 m/s): 10th, 50th, 90th percentile of the bins

    def lap(self, n: int) -> float:
        """[s] lap ``n`` (1-based), nan when not driven or not finished."""
        return self.times[n - 1] if 0 < n <= len(self.times) else math.nan

    def best(self, upto: int | None = None) -> tuple[float, int]:
        """([s], lap number) of the fastest finished, valid lap (up to lap ``upto``); (nan, 0) if none."""
        ok = [(t, i + 1) for i, (t, f, v) in enumerate(zip(self.times, self.finished, self.valid))
              if f and v and (upto is None or i < upto)]
        return min(ok) if ok else (math.nan, 0)

    def gap(self, upto: int | None = None) -> float:
        """[%] of the best lap (up to ``upto``) over the bound."""
        return 100.0 * (self.best(upto)[0] / self.bound - 1.0)

    def after(self, values) -> float:
        """Mean per lap of ``values`` over the laps after :data:`CLEAN_AFTER` (nan if none)."""
        late = list(values)[CLEAN_AFTER:]
        return float(np.mean(late)) if late else math.nan

    @property
    def goal(self) -> dict[str, bool]:
        """The three parts of the goal, each True when it holds."""
        return {f"within {GOAL_GAP:g} % by lap {GOAL_LAP}": bool(self.gap(GOAL_LAP) <= GOAL_GAP),
                "no off-road lap": not any(t > 0.0 for t in self.off_road) and all(self.finished),
                f"no cones after lap {CLEAN_AFTER}": not any(self.cones[CLEAN_AFTER:])}


def evaluate(vehicle: str, course_name: str, laps: int, line: str = "band",
             settings: tuple[tuple[str, float], ...] = (), standing: bool = False) -> Evaluation:
    """Drive one learning session of ``laps`` laps and compute the bound (a worker's job).

    ``settings``: (``AutopilotParams`` field, value) pairs the session's driver takes instead of
    its defaults (``dil evaluate-driver --set autopilot.FIELD=VALUE``); ``standing``: every lap
    from rest on a closed course too (else flying laps after the first, as the QSS lap of a
    closed course is)."""
    from dil_app.config.course_file import load_course
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.driver.autopilot import AutopilotParams
    from dil_app.runtime.coupling_builder import build_coupling_source
    from dil_app.runtime.session import launch_mode, learning_session
    from dil_app.vehicle.pack import Car

    car = Car.from_vehicle(load_vehicle(vehicle))
    course = load_course(course_name)
    controller, why = default_coupling(car)
    source, what = build_coupling_source(car, controller=controller)
    ggv, _ = bound_envelope(car, course.mu_road)
    res = LT.lap(course, ggv, bound_line(course, car))
    params = replace(AutopilotParams(line=line), **dict(settings))
    done, pilot = learning_session(car, course, laps, source, params=params, record=False, standing=standing)
    times = tuple(x.total if x.finished else math.nan for x in done)
    ev = Evaluation(vehicle=car.vehicle.params.name, course=course.name,
                    coupling=f"{what}, {why}" if controller else why, line=line,
                    bound=float(res.lap_time), times=times, cones=tuple(x.cones for x in done),
                    off_road=tuple(float(x.off_road_s) for x in done), finished=tuple(x.finished for x in done),
                    valid=tuple(bool(x.valid) for x in done), laps=launch_mode(course, standing))
    env = float(np.mean([ggv.ay_max(15.0, 1.0), ggv.ay_max(15.0, -1.0)]))
    ratio = pilot.grip[:-1] * pilot.grip_estimate / env  # the last bin: past the finish
    ev = replace(ev, believed=tuple(float(x) for x in np.percentile(ratio, (10, 50, 90))))
    _, n = ev.best()
    if n and len(res.sectors) == len(done[n - 1].sectors):
        gaps = tuple(float(a - b) for a, b in zip(done[n - 1].sectors, res.sectors))
        ev = replace(ev, sector_gap=gaps)
    return ev


def table(rows: list[Evaluation]) -> list[str]:
    """The printed table: one line a car and course, then each one's goal and where the time goes."""
    head = (f"{'car':24s} {'course':22s} {'QSS':>7s} {'lap 1':>7s} {'lap 10':>7s} {'lap 15':>7s} "
            f"{'best':>7s} {'(lap)':>5s} {'gap %':>6s} {'cones/lap':>9s} {'off s/lap':>9s}  goal")
    out = [head, "-" * len(head)]
    for r in rows:
        best, n = r.best()
        ok = all(r.goal.values())
        out.append(f"{r.vehicle[:24]:24s} {r.course[:22]:22s} {r.bound:7.2f} {r.lap(1):7.2f} {r.lap(10):7.2f} "
                   f"{r.lap(15):7.2f} {best:7.2f} {n:5d} {r.gap():6.1f} {r.after(r.cones):9.2f} "
                   f"{r.after(r.off_road):9.2f}  {'holds' if ok else 'FAILS'}")
    out.append("")
    for r in rows:
        fails = [k for k, v in r.goal.items() if not v]
        out.append(f"{r.vehicle} on {r.course} ({r.coupling}; line {r.line}, {r.laps}): "
                   + ("goal holds" if not fails else "FAILS: " + ", ".join(fails))
                   + f"; best by lap {GOAL_LAP} {r.best(GOAL_LAP)[0]:.2f} s ({r.gap(GOAL_LAP):+.1f} %)"
                   + (("; best lap's sectors minus the bound's " + " ".join(f"{g:+.2f}" for g in r.sector_gap)
                       + " s") if r.sector_gap else "")
                   + "; lateral grip believed at the end / the envelope's: "
                   + "{:.2f} / {:.2f} / {:.2f} (10th / 50th / 90th percentile of the bins)".format(*r.believed))
    return out


__all__ = ["Evaluation", "best_of", "bound_envelope", "default_coupling", "evaluate", "has_haldex", "table"]
