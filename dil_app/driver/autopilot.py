"""The learning autopilot: a virtual driver for any course, after IPG Driver (thesis 4.3.0.1, 4.3.0.5).

It knows only what the course file gives (centreline, road width) and what it
observes of the car while driving:

* a racing line inside the road, by iterative minimum-curvature smoothing of the
  centreline offset, kept ``edge_margin`` from the road edges;
* a speed profile along that line limited by the lateral and longitudinal
  acceleration it believes the car can use (friction ellipse), with forward
  (traction, engine force from the best-gear table) and backward (braking) passes;
* steering by pure pursuit on the line with a speed-proportional preview, plus a
  counter-steer term on body slip angle so a slide is caught rather than spun;
* the feet and gear hand of :mod:`dil_app.driver.longitudinal`, the profile a reaction time
  ahead as target and its slope as feed-forward, except that a car more than ``ff_band``
  below its target gets no deceleration fed forward (it drives on until it meets its
  braking curve instead of coasting behind it).

Learning: the believed grip is kept per 10 m bin of the course. It starts
cautious (``grip_start`` of an estimate from the tire file) and, after each lap,
every bin the car went through either gains or backs off (:meth:`Autopilot.learn`
states the rule): it gains in proportion to its margin to the slip and
off-line limits and backs off in proportion to how far beyond them it went (a
slide, running wide, a wheel off the road or a cone), with the bins before it
where braking must start. The lap time then falls lap by lap until it stops
improving, as IPG Driver's did (thesis table B.2, learn rate 0.1 in 4.3.0.5).

On the minimum-curvature line it also learns room per place (``room_step``): where a lap put a
wheel off the road, hit a cone or nearly did, the line is planned again keeping more margin from
the edges there (:meth:`Autopilot.learn_room`), as a driver who clipped a cone leaves more room
the next lap.

A slide is caught (counter-steer on the slip beyond the line's own, and a lift);
a car off its line, after a slide or launched beside it, steers back at no more
than ``rejoin_angle`` to it and a lift never asks for less than ``rejoin_speed``,
so it rejoins and launches from rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dil_app.driver.base import Driver
from dil_app.driver.longitudinal import Longitudinal, grip_estimate, longitudinal_for
from dil_app.track.timing import LapTimer
from dil_app.vehicle import layout as L
from dil_app.vehicle.pack import Car
from dil_app.vehicle.tire import mf_forces


@dataclass(frozen=True)
class AutopilotParams:
    """Tuning of the virtual driver (estimated; the same for every car and course)."""

    ds: float = 1.0  # [m] grid of the racing line and speed profile
    smooth: float = 2.0  # [m] half-width of the smoothing of the line's heading and curvature
    bin_length: float = 10.0  # [m] learning bins
    edge_margin: float = 1.05  # [m] line kept this far inside the road edge (half the car + room)
    grip_start: float = 0.70  # [-] first-lap grip as a fraction of the tire-file estimate
    grip_max: float = 1.25  # [-] never believe more than this fraction of the estimate
    learn_rate: float = 0.1  # [-] thesis 4.3.0.5: "typically ... 0.1"
    brake_fraction: float = 0.85  # [-] braking deceleration as a fraction of lateral grip
    feedforward_time: float = 0.08  # [s] preview of the path curvature (steering lag)
    lateral_gain: float = 2.5  # [m/s per m] Stanley gain on the lateral error
    countersteer: float = 0.5  # [-] road-wheel angle per rad of body slip beyond the line's
    steer_rate: float = 900.0  # [deg/s] steering-wheel rate limit of the hands
    speed_preview: float = 0.12  # [s] look ahead on the speed profile (reaction time)
    clean_error: float = 0.6  # [m] off-line error still counted as clean
    clean_beta: float = 0.05  # [rad] body slip beyond the line's own still counted as clean
    slide_beta: float = 0.12  # [rad] above this: lift, catch the slide; the bin was too fast
    bad_error: float = 0.9  # [m] off the line by this much: the bin was too fast
    wide_error: float = 0.7  # [m] off the line by this much: lift until the car is back on it
    v_max: float = 45.0  # [m/s] cap of the profile
    ff_band: float = 1.0  # [m/s] below the target by more, the profile's deceleration is not fed forward
    # (estimated, 0.5-2: measured, without it the car lagging its profile at the exits coasted on part throttle)
    rejoin_speed: float = 4.0  # [m/s] a lift asks for no less (estimated, 2-6: a brisk walk, enough to steer back)
    rejoin_angle: float = 0.5  # [rad] steepest approach to the line, ~29 deg (estimated, 0.3-0.8: no crossing it)
    line: str = "band"  # the path: "band" (its elastic band, below) or "min-curvature" (track.racing_line)
    understeer_lift: float | None = None  # [-] throttle taken off per unit of front slip angle (in peaks) beyond
    # understeer_slip: the fronts past their peak under power, ease off (0: off; None: the line's own, 15 on the
    # min-curvature line, measured faster on all four shipped courses, 0 on the band line, where it was measured
    # clean but slower: 65.28 s against 64.84 s on the 2007 autocross; see README)
    understeer_slip: float = 0.8  # [-] the front slip angle, as a fraction of the tire's peak slip, where it starts
    room_step: float = 0.15  # [m] min-curvature line: margin added, after a lap, in a bin where a wheel went off, a
    # cone was hit or nearly hit, and in its two neighbours (estimated 0.1-0.3: a fraction of the driver's tracking
    # error at the exits, whose 95th percentile grows to 0.2-0.5 m late in a session; 0: off; the band line ignores it)
    room_near: float = 0.05  # [m] a near miss: the lap timer's footprint came within this of a cone's body or of the
    # road edge (whichever is nearer), which also gets room but no speed cut (estimated
    # 0-0.1: measured, the cones hit on the autocross's min-curvature line were hit with 0.08-0.16 m between the
    # footprint and the edge, inside the 0.15 m cone radius the driver's room did not count)
    room_max: float = 0.6  # [m] most margin learned in any bin (estimated 0.3-0.8: the cones still hit on the
    # autocross late in a session were hit 0.5-0.8 m off the line; never less than 0.1 m of road either side of the
    # line is left, whatever the course's width)


def racing_line(x: np.ndarray, y: np.ndarray, heading: np.ndarray, half_width: float,
                closed: bool, iterations: int = 600, compiled: bool = True) -> np.ndarray:
    """Lateral offsets (+ left) of a short, smooth line inside ``+-half_width`` of the centreline.

    An elastic band: each point moves along its centreline normal toward the midpoint of
    its neighbours, clipped to the band. It converges to the shortest line through the
    course, which cuts to the inside at the apexes, the line that suits the tight, slow
    corners of an autocross. (A minimum-curvature line was tried: faster on the first laps,
    but its higher corner speeds ended learning sessions in slides more often.)

    ``compiled``: the band's iterations in :func:`~dil_app.driver.autopilot_kernel.racing_band`
    (the same arithmetic, bit for bit; False: the numpy loop below, the reference).
    """
    nx = -np.sin(heading)
    ny = np.cos(heading)
    if compiled:
        from dil_app.driver.autopilot_kernel import racing_band

        return racing_band(np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(y, dtype=float),
                           np.ascontiguousarray(nx), np.ascontiguousarray(ny), float(half_width), bool(closed),
                           int(iterations))
    n = np.zeros_like(x)
    for _ in range(iterations):
        px = x + n * nx
        py = y + n * ny
        if closed:
            mx = 0.5 * (np.roll(px, 1) + np.roll(px, -1))
            my = 0.5 * (np.roll(py, 1) + np.roll(py, -1))
        else:
            mx = px.copy()
            my = py.copy()
            mx[1:-1] = 0.5 * (px[:-2] + px[2:])
            my[1:-1] = 0.5 * (py[:-2] + py[2:])
        n = np.clip(n + 0.5 * ((mx - px) * nx + (my - py) * ny), -half_width, half_width)
        if not closed:
            n[0] = n[-1] = 0.0  # start and finish on the centreline
    return n


LINES = ("band", "min-curvature")  # AutopilotParams.line
UNDERSTEER_LIFT = {"band": 0.0, "min-curvature": 15.0}  # [-] each line's understeer_lift when it is not set


def planned_line(course, p: AutopilotParams, grid: np.ndarray, x: np.ndarray, y: np.ndarray,
                 heading: np.ndarray, half: float) -> tuple[np.ndarray, np.ndarray | None]:
    """Offsets [m] (+ left) of the line the autopilot drives at ``grid`` [m], ``half`` [m] either side at
    most, and the min-curvature line's offsets at its own stations (None for the band).

    ``p.line``: "band", the elastic band of :func:`racing_line` (shortest path); "min-curvature",
    :func:`dil_app.track.racing_line.min_curvature_line` with the same room from the road edges
    (``p.edge_margin``), interpolated from its stations onto the grid.
    """
    if p.line == "band":
        return racing_line(x, y, heading, max(half, 0.0), course.closed), None
    if p.line != "min-curvature":
        raise ValueError(f"autopilot line {p.line!r}: one of {', '.join(LINES)}")
    line = _min_curvature(course, p, p.edge_margin)
    return _on_grid(course, grid, line), line.offset


def _min_curvature(course, p: AutopilotParams, margin, start: np.ndarray | None = None):
    """The minimum-curvature line (:func:`dil_app.track.racing_line.min_curvature_line`) at the grid's spacing."""
    from dil_app.track.racing_line import min_curvature_line

    return min_curvature_line(course, margin=margin, ds=p.ds, start=start)


def _on_grid(course, grid: np.ndarray, line) -> np.ndarray:
    """A racing line's offsets [m] interpolated from its stations onto ``grid`` [m] (closed: wrapped)."""
    if course.closed:
        return np.interp(grid, np.append(line.s, course.length), np.append(line.offset, line.offset[0]))
    return np.interp(grid, line.s, line.offset)


def path_curvature(x: np.ndarray, y: np.ndarray, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """Arc length steps [m] and signed curvature [1/m] of a polyline (central differences)."""
    if closed:
        dx = (np.roll(x, -1) - np.roll(x, 1)) / 2
        dy = (np.roll(y, -1) - np.roll(y, 1)) / 2
        ddx = np.roll(x, -1) - 2 * x + np.roll(x, 1)
        ddy = np.roll(y, -1) - 2 * y + np.roll(y, 1)
    else:
        dx = np.gradient(x)
        dy = np.gradient(y)
        ddx = np.gradient(dx)
        ddy = np.gradient(dy)
    sp = np.hypot(dx, dy)
    kappa = (dx * ddy - dy * ddx) / np.maximum(sp, 1e-9) ** 3
    return sp, kappa


def _smooth(a: np.ndarray, half: float, closed: bool, period: float = 0.0) -> np.ndarray:
    """Moving average with a Hann window of half-width ``half`` samples (ends held; closed: wrapped).

    ``period``: what ``a`` gains over one lap of a closed course (an unwrapped heading: the line's
    whole turn, +-2 pi); the samples wrapped in from the other end are shifted by it."""
    k = max(int(round(half)), 1)
    w = np.hanning(2 * k + 3)[1:-1]
    w /= w.sum()
    if closed:
        ext = np.concatenate((a[-k:] - period, a, a[:k] + period))
    else:
        ext = np.concatenate((np.full(k, a[0]), a, np.full(k, a[-1])))
    return np.convolve(ext, w, mode="valid")


@dataclass
class LapObservation:
    """What the driver saw in each learning bin during one lap."""

    max_error: np.ndarray  # [m] farthest from the line
    max_beta: np.ndarray  # [rad] most body slip beyond the line's own
    off_road: np.ndarray  # a wheel off the road or a cone hit
    visited: np.ndarray
    min_room: np.ndarray  # [m] least room between the car's footprint and the road edge

    @classmethod
    def empty(cls, n: int) -> LapObservation:
        """Return an observation of ``n`` bins with nothing seen yet."""
        return cls(np.zeros(n), np.zeros(n), np.zeros(n, bool), np.zeros(n, bool), np.full(n, np.inf))


@dataclass
class Autopilot(Driver):
    """Virtual driver for one car on one course; keeps what it learned across laps."""

    name = "autopilot"  # (a class attribute, not a field: who drove a lap)

    car: Car
    course: object  # dil_app.track.course.Course
    params: AutopilotParams = field(default_factory=AutopilotParams)

    def __post_init__(self) -> None:
        p = self.params
        c = self.course
        self.grid = np.arange(0.0, c.length + 1e-9, p.ds)
        x, y, hd = (np.asarray(a, float) for a in c.pose(self.grid))
        half = c.road_width / 2 - p.edge_margin
        self.road_heading = np.asarray(hd, float)  # [rad] the centreline's heading on the grid
        self.road_x, self.road_y = x, y  # [m] the centreline's points on the grid
        offset, self._line_stations = planned_line(c, p, self.grid, x, y, hd, half)
        self._use_line(offset)
        self.half_road = c.road_width / 2  # [m]
        foot = LapTimer(c)  # the footprint by which the lap timer counts cones and wheels off
        self.reach_long = max(foot.front, foot.rear)  # [m]
        self.reach_half = foot.half_width  # [m]
        self.cone_radius = foot.cone_radius  # [m]
        # grip estimate from the tire file: peak friction at the static corner load on the road
        P = self.car.P
        self.grip_estimate = grip_estimate(self.car, c.mu_road)  # [m/s^2]
        T = self.car.T
        fz_f = P[L.P_F0] + P[L.P_MU] * P[L.P_G]
        fz_r = P[L.P_F0 + 2] + P[L.P_MU + 2] * P[L.P_G]
        self.front_stiffness = 2.0 * abs(mf_forces(T, fz_f, 0.0, 1e-3, 0.0, 10.0, 1.0)[5])  # [N/rad]
        self.rear_stiffness = 2.0 * abs(mf_forces(T, fz_r, 0.0, 1e-3, 0.0, 10.0, 1.0)[5])
        slips = np.linspace(0.005, 0.4, 80)  # [rad] the front tire's peak slip angle at its static load
        self.front_peak_slip = float(slips[np.argmax([abs(mf_forces(T, fz_f, 0.0, a, 0.0, 10.0, c.mu_road)[1])
                                                      for a in slips])])
        self.understeer_lift = (p.understeer_lift if p.understeer_lift is not None
                                 else UNDERSTEER_LIFT.get(p.line, 0.0))  # [-] what drives (the line's default)
        m = P[L.P_MH]
        self.front_share = m * fz_f / (fz_f + fz_r)  # [kg] mass carried by the front axle
        self.rear_share = m * fz_r / (fz_f + fz_r)
        self.nbins = int(math.ceil(c.length / p.bin_length)) + 1
        self.grip = np.full(self.nbins, p.grip_start)
        self.room = np.zeros(self.nbins)  # [m] margin learned per bin beyond edge_margin (room_step)
        self.cone_gap = self._cone_gaps()  # [m] per bin: the cones' bodies' least distance outside the road edge
        self.ceiling = np.full(self.nbins, p.grip_max)
        self.long: Longitudinal = longitudinal_for(self.car)
        self.wheelbase = float(P[L.P_WHEELBASE])
        self.front = float(P[L.P_HPX])  # [m] front axle ahead of the CG
        self.ratio = float(P[L.P_STEER_RATIO])
        self.steer_max = float(P[L.P_STEER_MAX])
        self.profile = self.speed_profile()
        self.reset()

    def _cone_gaps(self) -> np.ndarray:
        """[m] per bin, how far outside the road edge the nearest cone's body stands (its centre's
        offset less the road half-width and the cone radius; negative: it stands into the road by
        that much, as the cones on the edge of the 2007 autocross do by their radius; inf: no cone).
        A cone is counted in the bins within the footprint's reach of it along the course."""
        c = self.course
        gap = np.full(self.nbins, np.inf)
        cones = np.asarray(c.cones, float).reshape(-1, 2)
        if not len(cones):
            return gap
        s, d = c.project(cones[:, 0], cones[:, 1])
        s = np.asarray(s, float) % c.length if c.closed else np.asarray(s, float)
        outside = np.abs(np.asarray(d, float)) - self.half_road - self.cone_radius
        w = self.params.bin_length
        for lo in (-self.reach_long, 0.0, self.reach_long):  # the bins the footprint spans at the cone
            at = np.floor((s + lo) / w).astype(int)
            at = at % self.nbins if c.closed else np.clip(at, 0, self.nbins - 1)
            np.minimum.at(gap, at, outside)
        return gap

    # ------------------------------------------------------------------ planning
    def _use_line(self, offset: np.ndarray) -> None:
        """Drive the line of these offsets [m] on the grid: its points, curvature and heading."""
        p = self.params
        c = self.course
        self.offset = offset
        hd = self.road_heading
        self.line_x = self.road_x - offset * np.sin(hd)
        self.line_y = self.road_y + offset * np.cos(hd)
        self.step_len, kappa = path_curvature(self.line_x, self.line_y, c.closed)
        heading = np.unwrap(np.arctan2(np.gradient(self.line_y), np.gradient(self.line_x)))
        # where the band clips the line it has kinks one grid step apart; unsmoothed, their
        # curvature spikes make the steering feed-forward pulse at v / ds (a 9 Hz limit cycle
        # in the hairpins). Smooth heading and curvature over +-p.smooth metres.
        self.kappa = _smooth(kappa, p.smooth / p.ds, c.closed)
        # on a closed course the unwrapped heading ends a whole turn from where it starts: wrapped
        # in unshifted, the last samples' heading (~ start + 2 pi) was averaged into the first
        # ones' and theirs into the last (measured: 120 and 30 deg off at the seam's two grid
        # points either side on the three shipped closed courses, where the flying laps cross at speed)
        turn = 2 * math.pi * round((heading[-1] - heading[0]) / (2 * math.pi)) if c.closed else 0.0
        self.line_heading = _smooth(heading, p.smooth / p.ds, c.closed, turn)

    def learn_room(self, hit: np.ndarray) -> bool:
        """Keep ``room_step`` more margin from the road edges in each bin of ``hit`` (a wheel off, a cone
        hit, a near miss) and its two neighbours, up to ``room_max``, and plan the minimum-curvature
        line again.

        Returns whether the line changed (only the min-curvature line learns room: the band's
        line has one half-width). Margins per station are the bin's; the new line starts from
        the last line's offsets (a few linearisations: measured under 0.1 s on the autocross,
        ``fsds_training`` and ``eufs_small_track``, 0.4-3.4 s on ``oschersleben_c_course``'s 10 m
        wide road, whose first line takes 11 s). At least 0.1 m of road is left either
        side of the line, on any course width.
        """
        p = self.params
        if p.room_step <= 0.0 or p.line != "min-curvature" or not np.any(hit):
            return False
        c = self.course
        cap = min(p.room_max, c.road_width / 2 - p.edge_margin - 0.1)
        if cap <= 0.0:
            return False
        before = self.room.copy()
        for b in np.flatnonzero(hit):
            near = np.arange(b - 1, b + 2)
            near = near % self.nbins if c.closed else near[(near >= 0) & (near < self.nbins)]
            self.room[near] = np.minimum(self.room[near] + p.room_step, cap)
        if np.array_equal(before, self.room):
            return False
        from dil_app.track.racing_line import stations

        st = stations(c, p.ds)
        margin = p.edge_margin + self.room[np.minimum((st / p.bin_length).astype(int), self.nbins - 1)]
        line = _min_curvature(c, p, margin, start=self._line_stations)
        self._line_stations = line.offset
        self._use_line(_on_grid(c, self.grid, line))
        return True

    def speed_profile(self, compiled: bool = True) -> np.ndarray:
        """Speed [m/s] along the grid from the believed grip per bin.

        ``compiled``: the two passes in :func:`~dil_app.driver.autopilot_kernel.profile_passes`
        (the same arithmetic, bit for bit; False: the Python loops below, the reference)."""
        p = self.params
        bins = np.minimum((self.grid / p.bin_length).astype(int), self.nbins - 1)
        a_lat = self.grip[bins] * self.grip_estimate
        v = np.minimum(np.sqrt(a_lat / np.maximum(np.abs(self.kappa), 1e-6)), p.v_max)
        table = self.long.table
        mass = self.long.mass
        ds = self.step_len
        n = len(v)
        if compiled:
            from dil_app.driver.autopilot_kernel import profile_passes

            v = np.ascontiguousarray(v, dtype=float)
            profile_passes(v, np.ascontiguousarray(self.kappa, dtype=float), np.ascontiguousarray(a_lat, dtype=float),
                           np.ascontiguousarray(ds, dtype=float), np.ascontiguousarray(table.speeds, dtype=float),
                           np.ascontiguousarray(table.force, dtype=float), float(mass), float(p.brake_fraction),
                           bool(self.course.closed), 2.0)
            if not self.course.closed:
                v[0] = min(v[0], 1.0)  # standing start
            return v
        order = range(n - 1) if not self.course.closed else range(2 * n)
        for k in order:  # forward: traction and engine
            i, j = k % n, (k + 1) % n
            lat = v[i] ** 2 * abs(self.kappa[i]) / a_lat[i]
            a_x = a_lat[i] * math.sqrt(max(0.0, 1.0 - min(lat, 1.0) ** 2))
            f_eng = float(np.interp(v[i], table.speeds, table.force)) / mass
            v[j] = min(v[j], math.sqrt(v[i] ** 2 + 2.0 * min(a_x, f_eng) * ds[i]))
        for k in (range(n - 1, 0, -1) if not self.course.closed else range(2 * n, 0, -1)):  # backward: brakes
            j, i = k % n, (k - 1) % n
            lat = v[j] ** 2 * abs(self.kappa[j]) / a_lat[j]
            a_b = p.brake_fraction * a_lat[j] * math.sqrt(max(0.0, 1.0 - min(lat, 1.0) ** 2))
            v[i] = min(v[i], math.sqrt(v[j] ** 2 + 2.0 * a_b * ds[i]))
        if not self.course.closed:
            v[0] = min(v[0], 1.0)  # standing start
        return v

    def beta_kin(self, v: float, kappa: float) -> float:
        """Steady body slip angle [rad] of the line at speed ``v``: the counter-steer's zero.

        beta = b kappa - alpha_r (rear axle b behind the CG, alpha_r carrying the rear share).
        """
        b = -float(self.car.P[L.P_HPX + 2])
        return b * kappa - self.rear_share * v * v * kappa / self.rear_stiffness

    # ------------------------------------------------------------------ driving
    def reset(self) -> None:
        """Forget the hands' and feet's state (a new run from standstill); keep what was learned."""
        self.long = longitudinal_for(self.car)
        self.s = 0.0
        self.d = 0.0
        self.steer = 0.0
        self.obs = LapObservation.empty(self.nbins)

    def next_lap(self) -> None:
        """A flying lap (closed courses): keep the hands', feet's and gear's state and what was
        learned; only the new lap's observations start empty (the loop's hook, beside :meth:`reset`)."""
        self.obs = LapObservation.empty(self.nbins)

    def _at(self, arr: np.ndarray, s: float) -> float:
        """Linear interpolation of a grid array at distance ``s`` (held at the ends)."""
        f = min(max(s / self.params.ds, 0.0), len(arr) - 1.000001)
        k = int(f)
        return float(arr[k] + (f - k) * (arr[k + 1] - arr[k]))

    def control(self, out: np.ndarray, dt: float) -> tuple[float, float, float, float, int]:
        """Steering-wheel angle [rad], throttle, brake, clutch, gear from the last output row."""
        p = self.params
        c = self.course
        x, y, yaw = out[L.O_X], out[L.O_Y], out[L.O_YAW]
        v = out[L.O_SPEED]
        beta = out[L.O_BETA]
        s, d = c.project(x, y, self.s)
        if c.closed:
            s %= c.length
        self.s = float(s)
        self.d = float(d)
        # steering (Stanley-type, at the front axle): path-curvature feed-forward a moment
        # ahead, heading error to the line, lateral error through atan(k e / v), and
        # counter-steer on body slip so a slide is caught rather than spun
        xf = x + self.front * math.cos(yaw)
        yf = y + self.front * math.sin(yaw)
        sf, df = c.project(xf, yf, s + self.front)
        # the line between grid points is interpolated: stepping offsets or headings metre by
        # metre would pulse the steering at v / ds
        err = df - self._at(self.offset, sf)
        e_psi = (self._at(self.line_heading, sf) - yaw + math.pi) % (2 * math.pi) - math.pi
        kap = self._at(self.kappa, sf + p.feedforward_time * v)
        # the front tires must run at the slip angle that carries the front axle's share of the
        # lateral acceleration the line asks for (alpha_f = m_f v^2 kappa / C_f)
        alpha_ff = self.front_share * v * v * kap / self.front_stiffness
        # the approach to the line is capped: a car far off it (after a slide, launched beside
        # it) turns back at most ``rejoin_angle`` to it instead of across it
        approach = min(max(math.atan(p.lateral_gain * err / (v + 1.0)), -p.rejoin_angle), p.rejoin_angle)
        delta = (e_psi + alpha_ff - approach
                 + p.countersteer * (beta - self.beta_kin(v, kap)))
        want = min(max(delta * self.ratio, -self.steer_max), self.steer_max)
        rate = math.radians(p.steer_rate) * dt
        self.steer += min(max(want - self.steer, -rate), rate)
        # speed: the profile a reaction time ahead
        i = min(int((s + p.speed_preview * v) / p.ds), len(self.profile) - 1)
        v_target = float(self.profile[i])
        j = min(i + 1, len(self.profile) - 1)
        a_ff = (self.profile[j] ** 2 - self.profile[i] ** 2) / (2 * p.ds) if j > i else 0.0
        if v < v_target - p.ff_band:  # not on its braking curve yet: no deceleration fed forward
            a_ff = max(a_ff, 0.0)
        excess = abs(beta - self.beta_kin(v, kap))  # slip beyond the line's own
        if excess > p.slide_beta or abs(err) > p.wide_error:
            # catch the slide, or the car running wide: lift, but never below the rejoin speed,
            # so a car at rest or crawling off its line drives back to it and launches
            # (at the rejoin speed the target is that constant: no feed-forward from the profile)
            v_target = min(v_target, max(v * 0.9, p.rejoin_speed))
            a_ff = min(a_ff, 0.0) if v * 0.9 >= p.rejoin_speed else 0.0
        throttle, brake, clutch, gear = self.long.update(dt, v, v_target, a_ff, out[L.O_ENGINE_RPM],
                                                         int(out[L.O_GEAR]),
                                                         slip=float(out[L.O_KAPPA:L.O_KAPPA + 4].max()))
        # exit understeer: the fronts past ``understeer_slip`` of their peak slip angle (the mean of
        # the two), the throttle eases off in proportion (measured on the autocross's exits: full
        # throttle with the fronts at 1.1-1.2 peaks and the inner front spinning at 9-10 % slip,
        # the car 0.4 m wide of its line into the cones)
        if self.understeer_lift > 0.0:
            a_f = 0.5 * (abs(out[L.O_ALPHA]) + abs(out[L.O_ALPHA + 1])) / self.front_peak_slip
            if a_f > p.understeer_slip:
                throttle *= max(0.0, 1.0 - self.understeer_lift * (a_f - p.understeer_slip))
        # observation for learning
        b = min(int(s / p.bin_length), self.nbins - 1)
        i_line = min(int(s / p.ds), len(self.offset) - 1)
        err = abs(d - self.offset[i_line])
        o = self.obs
        o.visited[b] = True
        o.max_error[b] = max(o.max_error[b], err)
        o.max_beta[b] = max(o.max_beta[b], excess)
        # room left between the lap timer's footprint of the car and the road edge
        rel = (yaw - self.road_heading[i_line] + math.pi) % (2 * math.pi) - math.pi
        room = self.half_road - (abs(d) + self.reach_long * abs(math.sin(rel)) + self.reach_half * abs(math.cos(rel)))
        o.min_room[b] = min(o.min_room[b], room)
        return self.steer, throttle, brake, clutch, gear

    def note_off_road(self) -> None:
        """Called by the session when a wheel left the road or a cone was hit here."""
        b = min(int(self.s / self.params.bin_length), self.nbins - 1)
        self.obs.off_road[b] = True

    def line_offset(self, s: float) -> float:
        """[m] The racing line's offset from the centre line at ``s`` [m] (+ left)."""
        return float(np.interp(s, self.grid, self.offset))

    # ------------------------------------------------------------------ learning
    def margin(self) -> np.ndarray:
        """[-] How far each bin of the lap just driven stayed from its limit: 1 or more, clean; 0, at it; < 0, beyond.

        Two limits, whichever is nearer: the body slip beyond the line's own against
        ``slide_beta`` (where the hands catch a slide) and the distance from the line against
        ``bad_error`` (where the car has run wide), each scaled so that the "clean" values
        (``clean_beta``, ``clean_error``) give 1: ``m = min((slide_beta - beta) / (slide_beta -
        clean_beta), (bad_error - e) / (bad_error - clean_error))``, capped at 1. A wheel off the
        road or a cone hit in the bin makes it at most 0 (at the limit: it backs off).

        The room between the car's footprint and the road edge (``obs.min_room``) is observed
        but not a limit here: measured on the 2007 autocross, the tight hairpins (bins 9-11)
        leave 0.06-0.07 m at the slowest grip the driver believes (0.3), where the line itself
        leaves 0.22-0.25 m, so backing off there gains no room and only loses time.
        """
        p = self.params
        o = self.obs
        m_beta = (p.slide_beta - o.max_beta) / (p.slide_beta - p.clean_beta)
        m_err = (p.bad_error - o.max_error) / (p.bad_error - p.clean_error)
        m = np.minimum(np.minimum(m_beta, m_err), 1.0)
        m[o.off_road] = np.minimum(m[o.off_road], 0.0)
        return m

    def learn(self, finished: bool = True) -> None:
        """After a lap: every bin driven gains in proportion to its margin, or backs off in proportion to its excess.

        The rule, per bin b of the lap, with its margin m_b (:meth:`margin`: 1 clean, 0 at the
        slide or run-wide limit, negative beyond) and the learn rate r (0.1, thesis 4.3.0.5):

        * m_b > 0: the grip rises ``r * m_b`` of the way to the bin's ceiling (a clean bin at the
          full rate, a bin close to its limit by little: no bin sits still between "clean" and
          "slid");
        * m_b <= 0 (it slid, ran wide, put a wheel off or hit a cone; in an unfinished run, the
          last two bins reached): the grip falls by ``r * min(1 - m_b, 2)`` of itself (r at the
          limit, up to 2 r for a slide twice as far beyond), and so do the two bins before it,
          where the braking for it starts; their ceiling drops to 0.97 of the grip that failed,
          so the learning settles under the limit instead of oscillating around it.

        Bins not reached are left alone. The lap times then fall lap by lap and settle, as IPG
        Driver's did (thesis table B.2).

        On the min-curvature line with ``room_step`` > 0, the bins where a wheel went off or a cone
        was hit also get more room from the road edges (:meth:`learn_room`) before the profile is
        planned again: they back off and the line moves in there. So do the bins of a near miss
        (the footprint within ``room_near`` of a cone's body or of the road edge, whichever is
        nearer: :attr:`cone_gap`), which keep their speed: the line moves in before a cone is hit.
        """
        p = self.params
        o = self.obs
        m = self.margin()
        over = o.visited & (m <= 0.0)
        if not finished:  # the run ended in a spin: the last bins reached are where it went wrong
            last = int(np.nonzero(o.visited)[0].max()) if o.visited.any() else 0
            m[max(last - 1, 0):last + 1] = np.minimum(m[max(last - 1, 0):last + 1], 0.0)
            over[max(last - 1, 0):last + 1] = True
        cut = np.where(over, p.learn_rate * np.minimum(1.0 - m, 2.0), 0.0)
        own = cut.copy()
        for k in (1, 2):  # the two braking bins before a bin over its limit back off with it
            cut[:-k] = np.maximum(cut[:-k], own[k:])
        hit = cut > 0.0
        g = self.grip
        self.ceiling[hit] = np.minimum(self.ceiling[hit], 0.97 * g[hit])
        g[hit] *= 1.0 - cut[hit]
        up = o.visited & ~hit
        g[up] += p.learn_rate * m[up] * (self.ceiling[up] - g[up])
        np.clip(g, 0.3, p.grip_max, out=g)
        near = o.visited & (o.min_room + np.minimum(self.cone_gap, 0.0) < p.room_near)
        self.learn_room(o.visited & (o.off_road | near))
        self.profile = self.speed_profile()
