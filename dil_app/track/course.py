"""Courses: a start pose and a chain of straights and constant-radius turns (CarMaker-like).

:class:`Course` is built from typed values; the course file (``tracks/*.yaml``) is read
by :func:`dil_app.config.course_file.load_course`::

    name: FSAE autocross 2007
    start_pose: {x: 0.0, y: 0.0, heading: 0.0}   # m, m, rad (ISO 8855: x east, y north, ccw +)
    road: {width: 4.0, margin_width: 6.0, mu_road: 0.8, mu_margin: 0.7, mu_outside: 0.5}
    cones: {spacing: 5.0}                          # along both road edges; 0 = no cones
    # or cones where they stand (a cone map's, dil import-course), [x, y] m each:
    # cones: {spacing: 0, left: [[1.0, 2.1], ...], right: [...], orange: [...]}
    timing: {start_line: 0.3, finish_line: null, sectors: [400, 800]}
    segments:
      - straight: {length: 32}
      - turn_right: {radius: 20, angle: 80}      # radius m, angle deg
      - turn_left: {radius: 7.5, angle: 150}

Distances ``s`` run along the centreline from the start pose; lateral offsets ``d``
are positive to the left. Surfaces by ``|d|``: road up to width/2, then the
margin (``margin_width``), then outside. On an open course the road continues
straight for ``runoff`` metres beyond both ends (the car has to stop somewhere).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dil_app.errors import ConfigError
from dil_app.track import kernels as K

SEGMENT_KINDS = ("straight", "turn_left", "turn_right")
SURFACES = ("road", "margin", "outside")


# --------------------------------------------------------------------------- segments


@dataclass(frozen=True)
class Segment:
    """One piece of centreline: a straight, or a constant-radius turn to the left or right."""

    kind: str  # 'straight' | 'turn_left' | 'turn_right'
    length: float  # m (arc length for turns)
    radius: float = 0.0  # m, 0 for a straight
    angle: float = 0.0  # deg, 0 for a straight

    @property
    def curvature(self) -> float:
        """1/m, positive to the left."""
        if self.kind == "straight":
            return 0.0
        return (1.0 if self.kind == "turn_left" else -1.0) / self.radius


# --------------------------------------------------------------------------- course


EDGE_CONE = "edge"  # a cone the course file spaces along the road edges (or placed without a colour)
CONE_COLOURS = (EDGE_CONE, "blue", "yellow", "orange")  # a cone map's: blue left, yellow right, orange start/finish


class Course:
    """Loaded course geometry; immutable. See the module docstring for conventions."""

    __slots__ = ("name", "path", "segments", "road_width", "margin_width", "mu_road", "mu_margin",
                 "mu_outside", "start_pose", "length", "closed", "start_s", "finish_s", "sectors",
                 "cones", "cone_s", "cone_colours", "runoff", "description", "_arrs", "_frozen")

    #: half-width [m] of the local search window of ``project`` around ``s_hint``
    SEARCH_WINDOW = 15.0

    def __init__(self, segments, *, name="course", path="", road_width=4.0, margin_width=6.0,
                 mu_road=0.8, mu_margin=0.7, mu_outside=0.5, start_pose=(0.0, 0.0, 0.0),
                 closed=False, start_s=0.0, finish_s=None, sectors=(), cone_spacing=5.0,
                 cone_offset=0.0, runoff=50.0, allow_self_overlap=False, description="", placed_cones=None,
                 placed_colours=None):
        file = str(path) or name
        self.name = name
        self.path = str(path)
        self.description = description
        self.segments = tuple(segments)
        if not self.segments:
            raise ConfigError(file, "segments", "a course needs at least one segment")
        for i, sg in enumerate(self.segments):
            if sg.kind not in SEGMENT_KINDS:
                raise ConfigError(file, f"segments[{i}]", f"unknown segment type '{sg.kind}'")
            if not (sg.length > 0.0 and math.isfinite(sg.length)):
                raise ConfigError(file, f"segments[{i}]", f"length must be > 0 m, got {sg.length}")
            if sg.kind != "straight" and not sg.radius > 0.0:
                raise ConfigError(file, f"segments[{i}]", f"radius must be > 0 m, got {sg.radius}")
        self.road_width = float(road_width)
        self.margin_width = float(margin_width)
        self.mu_road, self.mu_margin, self.mu_outside = float(mu_road), float(mu_margin), float(mu_outside)
        self.start_pose = tuple(float(v) for v in start_pose)
        self.closed = bool(closed)
        self.runoff = 0.0 if self.closed else float(runoff)

        seg = np.zeros((len(self.segments), 6))
        x, y, h = self.start_pose
        s0 = 0.0
        for i, sg in enumerate(self.segments):
            seg[i] = (s0, sg.length, x, y, h, sg.curvature)
            x, y, h = K._seg_pose(seg, i, sg.length)
            s0 += sg.length
        self.length = s0
        info = np.array([s0, float(self.closed), self.road_width / 2, self.margin_width, self.runoff,
                         self.SEARCH_WINDOW])
        seg.setflags(write=False)
        info.setflags(write=False)
        self._arrs = (seg, info)

        if self.closed:
            x0, y0, h0 = self.start_pose
            gap = math.hypot(x - x0, y - y0)
            dh = (h - h0 + math.pi) % (2 * math.pi) - math.pi
            if gap > 0.5 or abs(dh) > math.radians(1.0):
                raise ConfigError(file, f"segments[{len(self.segments) - 1}]",
                                  f"closed course does not close: ends {gap:.2f} m and "
                                  f"{math.degrees(dh):.1f} deg from the start pose")
        if not allow_self_overlap:
            self._check_no_crossing(file)

        self.start_s = float(start_s)
        self.finish_s = float(self.length if finish_s is None else finish_s)
        if self.closed and finish_s is None:
            self.finish_s = self.start_s
        if not 0.0 <= self.start_s <= self.length:
            raise ConfigError(file, "timing.start_line", f"must lie on the course (0..{self.length:.1f} m)")
        if not 0.0 <= self.finish_s <= self.length:
            raise ConfigError(file, "timing.finish_line", f"must lie on the course (0..{self.length:.1f} m)")
        if not self.closed and self.finish_s <= self.start_s:
            raise ConfigError(file, "timing.finish_line", "must come after the start line on an open course")
        sec = tuple(float(v) for v in sectors)
        lap_end = self.finish_s if not self.closed else self.start_s + self.length
        for k, v in enumerate(sec):
            lo = sec[k - 1] if k else self.start_s
            if not lo < v < lap_end and not (self.closed and lo < v + self.length < lap_end):
                raise ConfigError(file, f"timing.sectors[{k}]",
                                  f"split at {v} m must lie between the start/previous split and the finish")
        self.sectors = sec

        if placed_cones is not None:  # where they stand (a cone map's); s by projection
            cones = np.array(placed_cones, dtype=float).reshape(-1, 2)
            colours = tuple(placed_colours) if placed_colours is not None else (EDGE_CONE,) * len(cones)
            if len(colours) != len(cones):
                raise ValueError(f"{len(colours)} cone colours for {len(cones)} placed cones")
            cone_s = self.project(cones[:, 0], cones[:, 1])[0] if len(cones) else np.zeros(0)
            cone_s = np.asarray(cone_s, dtype=float)
            order = np.argsort(cone_s, kind="stable")
            cones, cone_s = np.ascontiguousarray(cones[order]), np.ascontiguousarray(cone_s[order])
            colours = tuple(colours[i] for i in order)
        else:
            cones, cone_s = self._place_cones(float(cone_spacing), float(cone_offset))
            colours = (EDGE_CONE,) * len(cones)
        cones.setflags(write=False)
        cone_s.setflags(write=False)
        self.cones, self.cone_s = cones, cone_s
        self.cone_colours = colours  # one a cone, in the order of ``cones``: see CONE_COLOURS
        self._frozen = True

    def __setattr__(self, key, value):
        if getattr(self, "_frozen", False):
            raise AttributeError(f"Course is immutable (tried to set {key})")
        object.__setattr__(self, key, value)

    def __repr__(self) -> str:
        return (f"Course({self.name!r}, {len(self.segments)} segments, {self.length:.1f} m, "
                f"{'closed' if self.closed else 'open'}, {len(self.cones)} cones)")

    # ------------------------------------------------------------------ construction helpers

    def _polyline(self, ds: float = 0.5):
        """Centreline points (N, 2) sampled at <= ds, each with the index of its segment."""
        seg, _ = self._arrs
        pts, owner = [np.array(self.start_pose[:2])[None, :]], [np.array([0])]
        for i in range(seg.shape[0]):
            n = max(2, int(math.ceil(seg[i, 1] / ds)))
            u = np.linspace(0.0, seg[i, 1], n + 1)[1:]
            xy = np.array([K._seg_pose(seg, i, float(v))[:2] for v in u])
            pts.append(xy)
            owner.append(np.full(n, i))
        return np.concatenate(pts), np.concatenate(owner)

    def _check_no_crossing(self, file: str) -> None:
        pts, owner = self._polyline(0.5)
        if self.closed:  # the closing point coincides with the start by design
            pts, owner = pts[:-1], owner[:-1]
        i, j = K.crossings_kernel(np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]),
                                  owner.astype(np.int64), 0)
        if i >= 0:
            a, b = int(owner[i + 1]), int(owner[j + 1])
            xy = pts[j]
            raise ConfigError(file, f"segments[{b}]",
                              f"course crosses itself: segment {b} ({self.segments[b].kind}) crosses segment "
                              f"{a} ({self.segments[a].kind}) near x = {xy[0]:.1f} m, y = {xy[1]:.1f} m")

    def _place_cones(self, spacing: float, offset: float):
        if spacing <= 0.0:
            return np.zeros((0, 2)), np.zeros(0)
        seg, _ = self._arrs
        half = self.road_width / 2 + offset
        out, out_s = [], []
        for i in range(seg.shape[0]):
            L, k = seg[i, 1], seg[i, 5]
            for side in (1.0, -1.0):
                r_edge = 1.0 - side * half * k  # edge length / centreline length
                if r_edge <= 0.0:
                    continue  # edge degenerates (radius smaller than the half width)
                n = max(1, int(round(L * r_edge / spacing)))
                us = np.linspace(0.0, L, n + 1)
                last = i == seg.shape[0] - 1 and not self.closed
                for u in us if last else us[:-1]:  # segment ends belong to the next segment
                    x, y, h = K._seg_pose(seg, i, float(u))
                    out.append((x - side * half * math.sin(h), y + side * half * math.cos(h)))
                    out_s.append(seg[i, 0] + u)
        cones, cs = np.array(out), np.array(out_s)
        # drop cones standing on the road somewhere else (skidpad crossing, tight hairpins)
        # and duplicates (laps driven over each other)
        poly, _ = self._polyline(0.5)
        keep = np.ones(len(cones), bool)
        for n_, c in enumerate(cones):
            dist = np.hypot(poly[:, 0] - c[0], poly[:, 1] - c[1]).min()
            keep[n_] = dist >= half - 0.05
        cones, cs = cones[keep], cs[keep]
        _, first = np.unique(np.round(cones, 1), axis=0, return_index=True)
        first = np.sort(first)
        cones, cs = cones[first], cs[first]
        order = np.argsort(cs, kind="stable")
        return np.ascontiguousarray(cones[order]), np.ascontiguousarray(cs[order])

    # ------------------------------------------------------------------ queries

    @property
    def arrays(self):
        """The flat arrays ``(seg, info)`` the njit kernels take (see :mod:`dil_app.track.kernels`)."""
        return self._arrs

    # the compiled kernels, for drivers compiled with numba: kernel(course.arrays, ...)
    project_kernel = staticmethod(K.project_kernel)
    pose_kernel = staticmethod(K.pose_kernel)
    curvature_kernel = staticmethod(K.curvature_kernel)
    surface_kernel = staticmethod(K.surface_kernel)

    def pose(self, s):
        """(x, y, heading) at distance s [m]; s may be an array (then three arrays)."""
        if np.ndim(s) == 0:
            return K.pose_kernel(self._arrs, float(s))
        ss = np.asarray(s, dtype=float)
        out = K.pose_many(self._arrs, np.ascontiguousarray(ss.ravel()))
        return tuple(out[:, i].reshape(ss.shape) for i in range(3))

    def heading(self, s):
        """Centreline heading [rad] at distance s."""
        return self.pose(s)[2]

    def mu_at_offset(self, d: float) -> float:
        """Friction at lateral offset d [m] from the centreline (within the course's length)."""
        a = abs(float(d))
        half = self.road_width / 2
        return self.mu_road if a <= half else self.mu_margin if a <= half + self.margin_width else self.mu_outside

    def curvature(self, s):
        """Centreline curvature [1/m], positive to the left."""
        if np.ndim(s) == 0:
            return K.curvature_kernel(self._arrs, float(s))
        ss = np.asarray(s, dtype=float)
        return np.array([K.curvature_kernel(self._arrs, float(v)) for v in ss.ravel()]).reshape(ss.shape)

    def project(self, x, y, s_hint=None):
        """(s, d) of point (x, y): centreline distance and lateral offset (+ left).

        With ``s_hint`` a local search around it (use the previous step's s), without a
        global one. Arrays of points are projected one by one with the same hint.
        """
        h = math.nan if s_hint is None else float(s_hint)
        if np.ndim(x) == 0 and np.ndim(y) == 0:
            return K.project_kernel(self._arrs, float(x), float(y), h)
        xs, ys = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        s, d = K.project_many(self._arrs, np.ascontiguousarray(xs.ravel()), np.ascontiguousarray(ys.ravel()), h)
        return s.reshape(xs.shape), d.reshape(xs.shape)

    def surface_at(self, s: float, d: float) -> str:
        """Return 'road', 'margin' or 'outside' at centreline distance ``s`` and offset ``d`` [m]."""
        return SURFACES[K.surface_code(self._arrs[1], float(s), float(d))]

    def surface(self, x, y, s_hint=None) -> str:
        """'road', 'margin' or 'outside' for the point (x, y)."""
        h = math.nan if s_hint is None else float(s_hint)
        return SURFACES[K.surface_kernel(self._arrs, float(x), float(y), h)]

    def surface_mu(self, x, y, s_hint=None) -> float:
        """Friction coefficient of the surface under (x, y)."""
        h = math.nan if s_hint is None else float(s_hint)
        return (self.mu_road, self.mu_margin, self.mu_outside)[K.surface_kernel(self._arrs, float(x), float(y), h)]

    @property
    def mu_table(self) -> np.ndarray:
        """Friction by surface code (0 road, 1 margin, 2 outside), for compiled code."""
        return np.array([self.mu_road, self.mu_margin, self.mu_outside])

    def sample(self, ds: float = 0.5) -> dict[str, np.ndarray]:
        """Centreline and edges every <= ds metres (segment ends included), for the viewer and plots."""
        seg, _ = self._arrs
        parts = [np.linspace(seg[i, 0], seg[i, 0] + seg[i, 1], max(2, int(math.ceil(seg[i, 1] / ds))) + 1)[:-1]
                 for i in range(seg.shape[0])]
        s = np.concatenate(parts + [np.array([self.length])])
        x, y, h = self.pose(s)
        k = np.concatenate([np.full(len(p), seg[i, 5]) for i, p in enumerate(parts)] + [np.array([seg[-1, 5]])])
        nx, ny = -np.sin(h), np.cos(h)
        w, m = self.road_width / 2, self.road_width / 2 + self.margin_width

        def edge(off):
            return np.column_stack([x + off * nx, y + off * ny])

        return {"s": s, "x": x, "y": y, "heading": h, "curvature": k,
                "left_edge": edge(w), "right_edge": edge(-w),
                "left_margin": edge(m), "right_margin": edge(-m), "cones": self.cones}

    def bounding_box(self, include_margins: bool = False) -> tuple[float, float, float, float]:
        """Return (xmin, ymin, xmax, ymax) [m] of the road edges, or of the margins' outer edges."""
        smp = self.sample(1.0)
        keys = ("left_margin", "right_margin") if include_margins else ("left_edge", "right_edge")
        pts = np.concatenate([smp[k] for k in keys])
        return (float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()), float(pts[:, 1].max()))

    def segment_starts(self) -> np.ndarray:
        """Return the centreline distance [m] at which each segment starts."""
        return self._arrs[0][:, 0].copy()


__all__ = ["SEGMENT_KINDS", "SURFACES", "Course", "Segment"]
