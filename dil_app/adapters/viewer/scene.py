"""Geometry of the browser view: course surfaces, cones, the car body and its wheels (pure numpy).

Nothing here imports viser: the functions build vertex/face arrays and poses that the
:class:`~dil_app.adapters.viewer.Viewer` hands to the browser, so they are tested without one.

Axes are ISO 8855 (x forward, y left, z up), the same as the model's world frame and viser's
default ``+z`` up. The ground is the plane z = 0 the tire model drives on. Quaternions are
``wxyz`` like viser's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dil_app.vehicle import layout as L

# --------------------------------------------------------------------------- colours (RGB 0..255)
# One colour per surface; the friction each stands for is printed in the view's legend.
COLOURS = {
    "road": (62, 64, 70),  # asphalt
    "margin": (160, 148, 122),  # dusty run-off, the lower-friction margin
    "outside": (86, 128, 64),  # grass beyond the margins
    "edge_line": (235, 235, 228),
    "start_line": (250, 250, 250),
    "finish_line": (20, 20, 20),
    "sector_line": (250, 200, 40),
    "cone": (255, 106, 0),  # a cone spaced along the edges (the 2007 course's traffic cones)
    "cone_blue": (22, 72, 200),  # a cone map's left edge (FS driverless convention)
    "cone_yellow": (250, 204, 20),  # its right edge
    "cone_orange": (255, 106, 0),  # its start and finish
    "body": (196, 24, 36),  # Gryphon Racing red
    "body_dark": (28, 28, 32),
    "tire": (24, 24, 26),
    "rim": (210, 170, 40),  # gold rims, the other Guelph colour
    "helmet": (245, 245, 245),
    "ghost": (90, 180, 255),
    "best_line": (90, 180, 255),
}

# heights [m] of the flat surfaces above the ground plane: stacked a few mm apart so the
# depth buffer never mixes them (visual only; the model's road is z = 0 everywhere)
Z_OUTSIDE = 0.0
Z_MARGIN = 0.006
Z_ROAD = 0.012
Z_LINES = 0.018

CONE_HEIGHT = 0.45  # [m] estimated: the common 18" traffic cone of FSAE autocross courses
CONE_BASE_RADIUS = 0.13  # [m] estimated, same cone


# --------------------------------------------------------------------------- course geometry


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh: ``vertices`` (N, 3) float32 [m], ``faces`` (M, 3) uint32."""

    vertices: np.ndarray
    faces: np.ndarray


def _strip(left: np.ndarray, right: np.ndarray, z: float) -> Mesh:
    """Triangles between two polylines of equal length (points (N, 2)), facing +z."""
    n = len(left)
    v = np.empty((2 * n, 3), np.float32)
    v[0::2, :2] = left
    v[1::2, :2] = right
    v[:, 2] = z
    i = np.arange(n - 1, dtype=np.uint32)
    a, b, c, d = 2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3  # left_i, right_i, left_i+1, right_i+1
    # counter-clockwise seen from above when the strip runs forward with left on the left
    faces = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])
    return Mesh(v, faces.astype(np.uint32))


def _merge(*meshes: Mesh) -> Mesh:
    verts, faces, off = [], [], 0
    for m in meshes:
        verts.append(m.vertices)
        faces.append(m.faces + off)
        off += len(m.vertices)
    return Mesh(np.concatenate(verts).astype(np.float32), np.concatenate(faces).astype(np.uint32))


def _offset(x: np.ndarray, y: np.ndarray, h: np.ndarray, k: np.ndarray, d: float) -> np.ndarray:
    """Points at lateral offset d [m] (+ left) of the centreline; on the inside of a turn the
    offset stops short of the centre of curvature (|d| < 0.97 R) so a wide margin never folds."""
    dd = np.full_like(x, d)
    inner = k * d > 0.0
    lim = 0.97 / np.maximum(np.abs(k), 1e-9)
    dd[inner] = np.sign(d) * np.minimum(abs(d), lim[inner])
    return np.column_stack([x - dd * np.sin(h), y + dd * np.cos(h)])


def course_samples(course, ds: float = 1.0) -> dict[str, np.ndarray]:
    """Centreline samples of the course incl. the open course's run-off straights."""
    smp = course.sample(ds)
    s, x, y, h, k = smp["s"], smp["x"], smp["y"], smp["heading"], smp["curvature"]
    runoff = float(getattr(course, "runoff", 0.0))
    if runoff > 0.0 and not course.closed:
        n = max(2, int(math.ceil(runoff / ds)))
        u = np.linspace(runoff, 0.0, n + 1)[:-1]  # before the start, far to near
        x0, y0, h0 = course.start_pose
        pre = (x0 - u * math.cos(h0), y0 - u * math.sin(h0), np.full(n, h0))
        u = np.linspace(0.0, runoff, n + 1)[1:]
        x1, y1, h1 = float(x[-1]), float(y[-1]), float(h[-1])
        post = (x1 + u * math.cos(h1), y1 + u * math.sin(h1), np.full(n, h1))
        s = np.concatenate([-u[::-1], s, s[-1] + u])
        x = np.concatenate([pre[0], x, post[0]])
        y = np.concatenate([pre[1], y, post[1]])
        h = np.concatenate([pre[2], h, post[2]])
        k = np.concatenate([np.zeros(n), k, np.zeros(n)])
    return {"s": s, "x": x, "y": y, "heading": h, "curvature": k}


@dataclass(frozen=True)
class CourseGeometry:
    """The course's meshes and geometry for the 3-D scene."""

    road: Mesh  # |d| <= road_width / 2
    margins: Mesh  # road_width / 2 < |d| <= road_width / 2 + margin_width, both sides
    edge_lines: Mesh  # white lines along both road edges
    start_line: Mesh
    finish_line: tuple[Mesh, Mesh] | None  # chequered (white, black); None = the start line
    sector_lines: Mesh | None
    cones: np.ndarray  # (N, 3) cone base positions [m]
    cone_colours: np.ndarray  # (N, 3) uint8 RGB of each cone (its course colour: COLOURS["cone_<colour>"])
    ground_centre: tuple[float, float]  # [m]
    ground_size: tuple[float, float]  # [m] x, y extent of the grass plane
    centreline: np.ndarray  # (N, 3) for a thin centre line / minimap


def _line_across(course, s: float, width: float, depth: float, z: float) -> Mesh:
    """A strip across the road at distance s: ``depth`` [m] along the course, ``width`` across."""
    x, y, h = course.pose(float(s))
    c, sn = math.cos(h), math.sin(h)
    fx, fy = c * depth / 2, sn * depth / 2
    lx, ly = -sn * width / 2, c * width / 2
    left = np.array([[x - fx + lx, y - fy + ly], [x + fx + lx, y + fy + ly]])
    right = np.array([[x - fx - lx, y - fy - ly], [x + fx - lx, y + fy - ly]])
    return _strip(left, right, z)


def _checkered(course, s: float, width: float, z: float, squares: int = 8) -> tuple[Mesh, Mesh]:
    """A two-row chequered flag line across the road at s: (white squares, black squares)."""
    x, y, h = course.pose(float(s))
    c, sn = math.cos(h), math.sin(h)
    q = width / squares
    white, black = [], []
    for row in range(2):
        for col in range(squares):
            u0 = (row - 1) * q  # along the course
            d0 = width / 2 - (col + 1) * q  # across, from the left edge
            pts_l = np.array([[x + u0 * c - (d0 + q) * sn, y + u0 * sn + (d0 + q) * c],
                              [x + (u0 + q) * c - (d0 + q) * sn, y + (u0 + q) * sn + (d0 + q) * c]])
            pts_r = np.array([[x + u0 * c - d0 * sn, y + u0 * sn + d0 * c],
                              [x + (u0 + q) * c - d0 * sn, y + (u0 + q) * sn + d0 * c]])
            (white if (row + col) % 2 == 0 else black).append(_strip(pts_l, pts_r, z))
    return _merge(*white), _merge(*black)


def course_geometry(course, ds: float = 1.0) -> CourseGeometry:
    """Meshes of a loaded :class:`~dil_app.track.course.Course` (road, margins, lines, cones)."""
    smp = course_samples(course, ds)
    x, y, h, k = smp["x"], smp["y"], smp["heading"], smp["curvature"]
    w = course.road_width / 2
    m = w + course.margin_width
    road = _strip(_offset(x, y, h, k, w), _offset(x, y, h, k, -w), Z_ROAD)
    parts = []
    if course.margin_width > 0.0:
        parts = [_strip(_offset(x, y, h, k, m), _offset(x, y, h, k, w), Z_MARGIN),
                 _strip(_offset(x, y, h, k, -w), _offset(x, y, h, k, -m), Z_MARGIN)]
    margins = _merge(*parts) if parts else Mesh(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint32))
    lw = 0.10  # [m] painted edge line width, estimated
    edge_lines = _merge(_strip(_offset(x, y, h, k, w), _offset(x, y, h, k, w - lw), Z_LINES),
                        _strip(_offset(x, y, h, k, -w + lw), _offset(x, y, h, k, -w), Z_LINES))
    start_line = _line_across(course, course.start_s, 2 * w, 0.30, Z_LINES)
    finish_line = finish_line_squares(course)
    sectors = [_line_across(course, s, 2 * w, 0.15, Z_LINES) for s in course.sectors]
    cones = np.zeros((len(course.cones), 3))
    if len(course.cones):
        cones[:, :2] = course.cones
    colours = np.array([COLOURS.get(f"cone_{c}", COLOURS["cone"]) for c in course.cone_colours],
                       dtype=np.uint8).reshape(-1, 3)
    pts = np.column_stack([x, y])
    lo, hi = pts.min(0) - (m + 60.0), pts.max(0) + (m + 60.0)
    return CourseGeometry(
        road=road, margins=margins, edge_lines=edge_lines, start_line=start_line,
        finish_line=finish_line, sector_lines=_merge(*sectors) if sectors else None, cones=cones,
        cone_colours=colours,
        ground_centre=(float((lo[0] + hi[0]) / 2), float((lo[1] + hi[1]) / 2)),
        ground_size=(float(hi[0] - lo[0]), float(hi[1] - lo[1])),
        centreline=np.column_stack([x, y, np.full_like(x, Z_LINES)]),
    )


def finish_line_squares(course) -> tuple[Mesh, Mesh] | None:
    """The chequered finish line as (white, black) meshes, or None if it is the start line."""
    if course.closed or abs(course.finish_s - course.start_s) <= 0.5:
        return None
    return _checkered(course, course.finish_s, course.road_width, Z_LINES)


def cone_mesh(height: float = CONE_HEIGHT, radius: float = CONE_BASE_RADIUS, sides: int = 12) -> Mesh:
    """A traffic cone standing on z = 0: square base plate and a truncated cone."""
    a = np.linspace(0.0, 2 * math.pi, sides, endpoint=False)
    r_top = 0.18 * radius
    base_z = 0.03
    v = [(0.0, 0.0, height)]
    v += [(radius * math.cos(t), radius * math.sin(t), base_z) for t in a]
    v += [(r_top * math.cos(t), r_top * math.sin(t), height * 0.97) for t in a]
    b = radius * 1.25  # base plate half-size
    v += [(-b, -b, 0.0), (b, -b, 0.0), (b, b, 0.0), (-b, b, 0.0),
          (-b, -b, base_z), (b, -b, base_z), (b, b, base_z), (-b, b, base_z)]
    f = []
    for i in range(sides):
        j = (i + 1) % sides
        lo_i, lo_j, hi_i, hi_j = 1 + i, 1 + j, 1 + sides + i, 1 + sides + j
        f += [(lo_i, lo_j, hi_j), (lo_i, hi_j, hi_i), (hi_i, hi_j, 0)]
    p = 1 + 2 * sides
    f += [(p + 4, p + 5, p + 6), (p + 4, p + 6, p + 7)]  # plate top
    for i in range(4):
        j = (i + 1) % 4
        f += [(p + i, p + j, p + 4 + j), (p + i, p + 4 + j, p + 4 + i)]
    return Mesh(np.array(v, np.float32), np.array(f, np.uint32))


# --------------------------------------------------------------------------- car geometry


@dataclass(frozen=True)
class CarGeometry:
    """What the view needs of a car, read from its packed parameters (``Car.P``).

    Positions are relative to the sprung body's CG (the model's O_X/O_Y/O_Z), body axes.
    """

    hardpoints: np.ndarray  # (4, 2) [m] wheel-centre x, y rel. CG, FL FR RL RR (vehicle geometry, thesis 4.2.5)
    h0: np.ndarray  # (4,) [m] wheel-centre height at design ride height (model P_H0)
    z0: float  # [m] CG height at design ride height (model P_Z0)
    wheel_radius: float  # [m] unloaded tire radius (.tir UNLOADED_RADIUS)
    wheel_width: float  # [m] 0.18: estimated from the 7.0" section of a 20.5x7.0-13 FSAE tire
    wheelbase: float  # [m]
    track_front: float  # [m]
    track_rear: float  # [m]

    @classmethod
    def from_car(cls, car) -> "CarGeometry":
        """Return the car's geometry from its packed parameters (hardpoints, ride heights, wheel size)."""
        P = car.P
        hp = np.column_stack([P[L.P_HPX:L.P_HPX + 4], P[L.P_HPY:L.P_HPY + 4]])
        return cls(hardpoints=hp.copy(), h0=np.array(P[L.P_H0:L.P_H0 + 4]), z0=float(P[L.P_Z0]),
                   wheel_radius=float(P[L.P_R0]), wheel_width=0.18, wheelbase=float(P[L.P_WHEELBASE]),
                   track_front=float(hp[0, 1] - hp[1, 1]), track_rear=float(hp[2, 1] - hp[3, 1]))

    @property
    def front_x(self) -> float:
        """[m] x of the front wheels' hardpoints relative to the CG."""
        return float(self.hardpoints[0, 0])

    @property
    def rear_x(self) -> float:
        """[m] x of the rear wheels' hardpoints relative to the CG."""
        return float(self.hardpoints[2, 0])

    @property
    def centre_y(self) -> float:
        """[m] car centre plane rel. CG (the CG sits slightly off centre)."""
        return float(self.hardpoints[:, 1].mean())


def quat_zyx(yaw: float, pitch: float = 0.0, roll: float = 0.0) -> np.ndarray:
    """Return the wxyz quaternion of R = Rz(yaw) Ry(pitch) Rx(roll) [rad] (ISO 8855 Euler)."""
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    return np.array([cy * cp * cr + sy * sp * sr, cy * cp * sr - sy * sp * cr,
                     cy * sp * cr + sy * cp * sr, sy * cp * cr - cy * sp * sr])


def rot_zyx(yaw: float, pitch: float = 0.0, roll: float = 0.0) -> np.ndarray:
    """The 3x3 matrix of :func:`quat_zyx` (the model's r00..r22)."""
    cps, sps = math.cos(yaw), math.sin(yaw)
    cth, sth = math.cos(pitch), math.sin(pitch)
    cph, sph = math.cos(roll), math.sin(roll)
    return np.array([[cps * cth, cps * sth * sph - sps * cph, cps * sth * cph + sps * sph],
                     [sps * cth, sps * sth * sph + cps * cph, sps * sth * cph - cps * sph],
                     [-sth, cth * sph, cth * cph]])


@dataclass(frozen=True)
class CarPose:
    """World poses of the body and the four wheels for one output row."""

    body_position: np.ndarray  # (3,) [m] sprung-body CG
    body_wxyz: np.ndarray  # (4,)
    wheel_positions: np.ndarray  # (4, 3) [m] wheel centres FL FR RL RR
    wheel_wxyz: np.ndarray  # (4, 4) yaw + steer (O_DELTA) + spin about the axle (+y)
    steer: np.ndarray  # (4,) [rad] road-wheel angles


def car_pose(out: np.ndarray, geom: CarGeometry, spin: np.ndarray | None = None) -> CarPose:
    """Poses from a model output row (layout O_*).

    The wheel carriers slide along world z below their hardpoints (as in the model), so a
    wheel centre's height is the hardpoint height plus the suspension compression O_TRAVEL:
    ``z_w = h0 + travel + (z_hp - z0)`` with ``z_hp = Z - sin(pitch) hx + cos(pitch) sin(roll) hy``.
    Wheels stay upright (camber is not drawn); they turn by yaw + O_DELTA and spin by ``spin``.
    """
    X, Y, Z = float(out[L.O_X]), float(out[L.O_Y]), float(out[L.O_Z])
    roll, pitch, yaw = float(out[L.O_ROLL]), float(out[L.O_PITCH]), float(out[L.O_YAW])
    R = rot_zyx(yaw, pitch, roll)
    hp = geom.hardpoints
    hp3 = np.column_stack([hp, np.zeros(4)])
    world = hp3 @ R.T + (X, Y, Z)
    travel = np.asarray(out[L.O_TRAVEL:L.O_TRAVEL + 4], float)
    z_hp = world[:, 2]
    wheel_pos = world.copy()
    wheel_pos[:, 2] = geom.h0 + travel + (z_hp - geom.z0)
    delta = np.asarray(out[L.O_DELTA:L.O_DELTA + 4], float)
    spin = np.zeros(4) if spin is None else np.asarray(spin, float)
    # q = qz(yaw + delta) * qy(spin): closed form of the product
    half_h = (yaw + delta) / 2
    half_s = spin / 2
    ch, sh, cs, ss = np.cos(half_h), np.sin(half_h), np.cos(half_s), np.sin(half_s)
    wq = np.column_stack([ch * cs, -sh * ss, ch * ss, sh * cs])
    return CarPose(np.array([X, Y, Z]), quat_zyx(yaw, pitch, roll), wheel_pos, wq, delta)


# --------------------------------------------------------------------------- car meshes


def _loft(sections: list[tuple[float, float, float, float, float]]) -> Mesh:
    """A closed body lofted through octagonal sections (x, y_centre, half_width, z_bottom, z_top)."""
    ring = []
    for x, yc, hw, zb, zt in sections:
        zm, hh = (zb + zt) / 2, (zt - zb) / 2
        c = 0.55  # chamfer fraction of the octagon corners
        pts = [(hw, -hh * c), (hw, hh * c), (hw * c, hh), (-hw * c, hh),
               (-hw, hh * c), (-hw, -hh * c), (-hw * c, -hh), (hw * c, -hh)]
        ring.append([(x, yc + py, zm + pz) for py, pz in pts])
    v = np.array([p for r in ring for p in r], np.float32)
    n, m = 8, len(ring)
    f = []
    for s in range(m - 1):
        for i in range(n):
            j = (i + 1) % n
            a, b, c_, d = s * n + i, s * n + j, (s + 1) * n + i, (s + 1) * n + j
            f += [(a, c_, d), (a, d, b)]
    for i in range(1, n - 1):  # end caps as fans
        f.append((0, i + 1, i))
        base = (m - 1) * n
        f.append((base, base + i, base + i + 1))
    return Mesh(v, np.array(f, np.uint32))


def _box(cx: float, cy: float, cz: float, dx: float, dy: float, dz: float) -> Mesh:
    sx, sy, sz = dx / 2, dy / 2, dz / 2
    v = np.array([[cx + a * sx, cy + b * sy, cz + c * sz] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)],
                 np.float32)
    f = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
         (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    return Mesh(v, np.array(f, np.uint32))


def car_meshes(geom: CarGeometry) -> dict[str, tuple[Mesh, tuple[int, int, int]]]:
    """A low-poly FSAE car in the CG-centred body frame: part name -> (mesh, colour).

    Proportions are estimated from a typical 2005 FSAE car (the thesis gives the wheelbase,
    the tracks and the CG; the body shape is not in it): a nose ahead of the front axle, a
    cockpit between the axles, side pods, the engine behind the driver, front and rear wings.
    """
    xf, xr, yc = geom.front_x, geom.rear_x, geom.centre_y
    zg = -geom.z0  # ground in the body frame at design ride height
    hw = 0.5 * min(geom.track_front, geom.track_rear)
    chassis = _loft([
        (xf + 0.75, yc, 0.10, zg + 0.12, zg + 0.30),  # nose tip
        (xf + 0.35, yc, 0.19, zg + 0.09, zg + 0.42),
        (xf - 0.05, yc, 0.25, zg + 0.07, zg + 0.52),  # front bulkhead, above the front axle
        (xf - 0.55, yc, 0.30, zg + 0.07, zg + 0.60),  # cockpit front
        (xr + 0.55, yc, 0.32, zg + 0.07, zg + 0.58),  # behind the seat
        (xr + 0.05, yc, 0.26, zg + 0.08, zg + 0.52),  # engine bay over the rear axle
        (xr - 0.30, yc, 0.16, zg + 0.12, zg + 0.40),  # tail
    ])
    pods = _merge(
        _loft([(xf - 0.45, yc + 0.40, 0.10, zg + 0.10, zg + 0.28), (xr + 0.50, yc + 0.40, 0.12, zg + 0.10, zg + 0.40),
               (xr + 0.20, yc + 0.38, 0.08, zg + 0.12, zg + 0.30)]),
        _loft([(xf - 0.45, yc - 0.40, 0.10, zg + 0.10, zg + 0.28), (xr + 0.50, yc - 0.40, 0.12, zg + 0.10, zg + 0.40),
               (xr + 0.20, yc - 0.38, 0.08, zg + 0.12, zg + 0.30)]),
    )
    cockpit = _box(xr + 0.95, yc, zg + 0.60, 0.75, 0.40, 0.04)  # the opening, seen from above
    hoop = _merge(_box(xr + 0.55, yc + 0.20, zg + 0.78, 0.05, 0.04, 0.40),
                  _box(xr + 0.55, yc - 0.20, zg + 0.78, 0.05, 0.04, 0.40),
                  _box(xr + 0.55, yc, zg + 0.98, 0.05, 0.44, 0.04))
    wings = _merge(
        _box(xf + 0.62, yc, zg + 0.10, 0.35, 2 * hw + 0.10, 0.02),  # front wing main plane
        _box(xf + 0.62, yc + hw + 0.05, zg + 0.16, 0.40, 0.02, 0.16),  # endplates
        _box(xf + 0.62, yc - hw - 0.05, zg + 0.16, 0.40, 0.02, 0.16),
        _box(xr - 0.35, yc, zg + 1.02, 0.40, 1.00, 0.03),  # rear wing
        _box(xr - 0.35, yc + 0.51, zg + 0.92, 0.45, 0.02, 0.30),
        _box(xr - 0.35, yc - 0.51, zg + 0.92, 0.45, 0.02, 0.30),
        _box(xr - 0.20, yc, zg + 0.72, 0.05, 0.05, 0.55),  # wing pylon
    )
    # suspension arms: thin boxes from the chassis to the design wheel centres
    arms = []
    for i in range(4):
        x, y = geom.hardpoints[i]
        zc = geom.h0[i] - geom.z0
        yin = yc + (0.24 if y > yc else -0.24)
        for dz in (-0.06, 0.06):
            arms.append(_box(x, (y + yin) / 2, zc + dz, 0.03, abs(y - yin), 0.02))
    helmet = _icosphere(0.14, (xr + 0.85, yc, zg + 0.86))
    return {
        "chassis": (chassis, COLOURS["body"]),
        "pods": (pods, COLOURS["body"]),
        "cockpit": (cockpit, COLOURS["body_dark"]),
        "hoop": (hoop, COLOURS["body_dark"]),
        "wings": (wings, COLOURS["body_dark"]),
        "arms": (_merge(*arms), (150, 150, 155)),
        "helmet": (helmet, COLOURS["helmet"]),
    }


def _icosphere(r: float, c: tuple[float, float, float]) -> Mesh:
    """A low-poly sphere (UV, 8 x 6) of radius r at c."""
    rings, segs = 6, 8
    v = [(c[0], c[1], c[2] + r)]
    for i in range(1, rings):
        th = math.pi * i / rings
        for j in range(segs):
            ph = 2 * math.pi * j / segs
            v.append((c[0] + r * math.sin(th) * math.cos(ph), c[1] + r * math.sin(th) * math.sin(ph),
                      c[2] + r * math.cos(th)))
    v.append((c[0], c[1], c[2] - r))
    f = []
    for j in range(segs):
        f.append((0, 1 + j, 1 + (j + 1) % segs))
    for i in range(rings - 2):
        for j in range(segs):
            a = 1 + i * segs + j
            b = 1 + i * segs + (j + 1) % segs
            f += [(a, a + segs, b + segs), (a, b + segs, b)]
    last = len(v) - 1
    base = 1 + (rings - 2) * segs
    for j in range(segs):
        f.append((last, base + (j + 1) % segs, base + j))
    return Mesh(np.array(v, np.float32), np.array(f, np.uint32))


def wheel_meshes(geom: CarGeometry, sides: int = 20) -> dict[str, tuple[Mesh, tuple[int, int, int]]]:
    """A wheel in its own frame (axle along y, centre at the origin): tire and a 5-spoke rim.

    The spokes make the spin visible; the tire is a closed cylinder.
    """
    r, w = geom.wheel_radius, geom.wheel_width
    a = np.linspace(0.0, 2 * math.pi, sides, endpoint=False)
    v = []
    for yy in (-w / 2, w / 2):
        v += [(r * math.cos(t), yy, r * math.sin(t)) for t in a]
    v += [(0.0, -w / 2, 0.0), (0.0, w / 2, 0.0)]
    f = []
    for i in range(sides):
        j = (i + 1) % sides
        f += [(i, j, sides + j), (i, sides + j, sides + i)]
        f += [(2 * sides, j, i), (2 * sides + 1, sides + i, sides + j)]
    tire = Mesh(np.array(v, np.float32), np.array(f, np.uint32))
    spokes = []
    for k in range(5):
        t = 2 * math.pi * k / 5
        cx, cz = 0.5 * 0.62 * r * math.cos(t), 0.5 * 0.62 * r * math.sin(t)
        for yy in (-w / 2 - 0.004, w / 2 + 0.004):
            b = _box(0.0, 0.0, 0.0, 0.62 * r, 0.008, 0.045)
            c, s = math.cos(-t), math.sin(-t)  # rotate the spoke about y to angle t
            rot = np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]], np.float32).T
            vv = b.vertices @ rot.T + np.array([cx, yy, cz], np.float32)
            spokes.append(Mesh(vv.astype(np.float32), b.faces))
    hub = _merge(_box(0.0, -w / 2 - 0.006, 0.0, 0.09, 0.012, 0.09), _box(0.0, w / 2 + 0.006, 0.0, 0.09, 0.012, 0.09))
    return {"tire": (tire, COLOURS["tire"]), "rim": (_merge(*spokes, hub), COLOURS["rim"])}


__all__ = ["COLOURS", "Mesh", "CourseGeometry", "course_geometry", "course_samples", "finish_line_squares",
           "cone_mesh", "CarGeometry", "CarPose", "car_pose", "car_meshes", "wheel_meshes", "quat_zyx", "rot_zyx"]
