"""Courses from a cone map (CSV) or a GPS track (GPX): a centreline of straights and arcs, as course YAML.

:func:`import_cone_map` orders each side's cones (blue left, yellow right, orange at the
start/finish joined to the side they stand on), refuses boundaries that cross or swap sides,
takes the centreline between them (:func:`dil_app.track.fit.centreline_from_cones`) and fits
it (:func:`dil_app.track.fit.fit_arcs`); the cones are kept where they stand, so hitting one
counts. The road is as wide as the cones allow: twice the smallest distance of a cone's edge
from the fitted centreline (:data:`CONE_HALF_BASE` inside its centre), rounded down to 5 cm.

:func:`import_gpx` projects the track (:mod:`dil_app.config.gpx_file`), resamples it every
metre and fits it; the road is ``width`` wide with cones every 5 m along its edges.

Either way the result is checked as a course file is: its text is built into a
:class:`~dil_app.track.course.Course` exactly as :func:`~dil_app.config.course_file.load_course`
would read it, and the deviation printed is measured on that course, not on the fitter's chain.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dil_app.config.cone_map import ConeMap, read_cone_map
from dil_app.config.gpx_file import read_gpx
from dil_app.config.text_file import read_bytes
from dil_app.config.yaml_file import parse_yaml
from dil_app.errors import ConfigError
from dil_app.track import fit as F
from dil_app.track.course import Course

#: half the base of an FS small cone [m]: 228 mm square base (FS rules' cone drawing; the
#: EUFS simulator's model is the same size)
CONE_HALF_BASE = 0.114
#: the narrowest road dil-app calls an FS course [m]: the Formula Student rules' minimum track
#: width for the driverless autocross and trackdrive layouts (3 m)
FS_MIN_WIDTH = 3.0
#: friction, as the 2007 autocross (thesis 4.3.0.5: 0.8 on the course, 0.7 on the margins; grass 0.5 chosen)
ROAD = {"margin_width": 6.0, "mu_road": 0.8, "mu_margin": 0.7, "mu_outside": 0.5}
GPX_CONE_SPACING = 5.0  # [m] cones along a GPX course's edges, as the 2007 autocross
POINT_SPACING = 1.0  # [m] centreline points the fit is made to


@dataclass(frozen=True)
class Imported:
    """An imported course: its YAML text, the course it loads as, and what the import measured."""

    text: str
    course: Course
    fit: F.ArcFit
    points: np.ndarray  # the centreline points fitted [m]
    max_deviation: float  # [m] largest distance of a point from the course's centreline
    rms_deviation: float  # [m]
    width: float  # [m] road width
    notes: tuple[str, ...]  # what the user should know (a narrow road, cones over the edge, ...)


def _sha256(path: str | Path) -> str:
    return hashlib.sha256(read_bytes(path)).hexdigest()


# --------------------------------------------------------------------------- cone maps


def _join_orange(cm: ConeMap):
    """Orange cones joined to the side whose nearest cone is nearer; lines alongside."""
    left, right = list(map(tuple, cm.left)), list(map(tuple, cm.right))
    ll, rl = list(cm.left_lines), list(cm.right_lines)
    for c, line in zip(cm.orange, cm.orange_lines):
        dl = np.hypot(*(cm.left - c).T).min()
        dr = np.hypot(*(cm.right - c).T).min()
        if dl <= dr:
            left.append(tuple(c))
            ll.append(line)
        else:
            right.append(tuple(c))
            rl.append(line)
    return np.array(left), np.array(right), np.array(ll), np.array(rl)


def _start_point(cm: ConeMap) -> np.ndarray:
    if cm.car_start is not None:
        return np.array(cm.car_start[:2])
    if len(cm.orange):
        return cm.orange.mean(axis=0)
    return (cm.left[0] + cm.right[np.argmin(np.hypot(*(cm.right - cm.left[0]).T))]) / 2


def _closed(pts: np.ndarray) -> bool:
    steps = np.hypot(*np.diff(pts, axis=0).T)
    return bool(np.hypot(*(pts[-1] - pts[0])) <= 2.5 * np.median(steps))


def import_cone_map(path: str | Path, *, tolerance: float = 0.10, width: float | None = None,
                    name: str | None = None, source: str = "") -> Imported:
    """A course from a cone-map CSV (see :mod:`dil_app.config.cone_map`).

    Args:
        path: The CSV file.
        tolerance: Largest distance [m] of a centreline point from the fitted centreline.
        width: Road width [m]; default: as wide as the cones allow.
        name: The course's name; default: the file's stem.
        source: Where the map comes from and its licence, for the file's header.

    Returns:
        The course.

    Raises:
        ConfigError: As :func:`~dil_app.config.cone_map.read_cone_map`, or boundaries that
            cross or swap sides, or a centreline the tolerance cannot be fitted to.
    """
    file = str(path)
    cm = read_cone_map(path)
    left, right, llines, rlines = _join_orange(cm)
    start = _start_point(cm)
    nl = left[np.argmin(np.hypot(*(left - start).T))]
    nr = right[np.argmin(np.hypot(*(right - start).T))]
    n = nl - nr
    ahead = np.array([n[1], -n[0]])
    ol = F.order_cones(left, start, ahead)
    orr = F.order_cones(right, start, ahead)
    left, llines = left[ol], llines[ol]
    right, rlines = right[orr], rlines[orr]
    closed = _closed(left) and _closed(right)
    for side, pts, lines, colour in (("left", left, llines, "blue"), ("right", right, rlines, "yellow")):
        hit = F.segments_intersect(pts, pts, closed, closed, same=True)
        if hit is not None:
            i, j = hit
            raise ConfigError(file, f"line {lines[i]}", f"the {side} ({colour}) boundary crosses itself between "
                                                        f"the cones at lines {lines[i]} and {lines[j]}")
    hit = F.segments_intersect(left, right, closed, closed)
    if hit is not None:
        i, j = hit
        raise ConfigError(file, f"line {llines[i]}", f"the boundaries cross: blue (left) cones at lines {llines[i]}-"
                                                     f"{llines[(i + 1) % len(llines)]} and yellow (right) at lines "
                                                     f"{rlines[j]}-{rlines[(j + 1) % len(rlines)]}")
    pts, _, _ = F.centreline_from_cones(left, right, closed, POINT_SPACING)
    # the chain starts at the centreline point nearest the start
    k0 = int(np.argmin(np.hypot(*(pts - start).T)))
    pts = np.roll(pts, -k0, axis=0) if closed else pts[k0:]
    fit = _fit(file, pts, closed, tolerance)
    placed = {"left": cm.left, "right": cm.right, "orange": cm.orange}
    probe = _course(fit, 10.0, placed, closed, 0.3, file)
    d_all = {}
    for role, pts_r, lines in (("left", left, llines), ("right", right, rlines)):
        _, d = probe.project(pts_r[:, 0], pts_r[:, 1])
        d = np.atleast_1d(d)
        wrong = np.nonzero(d <= 0.0)[0] if role == "left" else np.nonzero(d >= 0.0)[0]
        if len(wrong):
            i = int(wrong[0])
            raise ConfigError(file, f"line {lines[i]}", f"cone at ({pts_r[i, 0]:.2f}, {pts_r[i, 1]:.2f}) m lies on the "
                                                        f"{'right' if role == 'left' else 'left'} of the centreline: "
                                                        f"the boundaries swap sides")
        d_all[role] = np.abs(d)
    room = min(d_all["left"].min(), d_all["right"].min()) - CONE_HALF_BASE
    notes = []
    auto = math.floor(2.0 * room / 0.05 + 1e-9) * 0.05
    if width is None:
        if auto <= 0.0:
            raise ConfigError(file, None, "no room between the cones for a road")
        width = auto
    elif width > 2.0 * room + 1e-9:
        over = int(np.count_nonzero(np.concatenate(list(d_all.values())) - CONE_HALF_BASE < width / 2))
        notes.append(f"--width {width:g} m puts the road edge over {over} cones (the cones allow {auto:.2f} m)")
    if width < FS_MIN_WIDTH:
        notes.append(f"the road is {width:.2f} m wide, under the FS rules' 3 m minimum track width")
    start_line = 0.3
    if len(cm.orange):
        s_or, _ = probe.project(cm.orange[:, 0], cm.orange[:, 1])
        s_or = np.atleast_1d(s_or)
        near = s_or[(s_or < 0.5 * probe.length)] if closed else s_or
        if len(near):
            start_line = max(0.3, float(np.mean(near)))
    course = _course(fit, width, placed, closed, start_line, file)
    header = [f"Imported by `dil import-course` from the cone map {Path(file).name} (sha256 {_sha256(path)[:16]}...)."]
    if source:
        header += _wrap(source)
    header += [f"{len(cm.left)} blue (left), {len(cm.right)} yellow (right), {len(cm.orange)} orange cones; "
               f"{'closed' if closed else 'open'}.",
               "The centreline: midpoints between the two sides' centripetal Catmull-Rom curves through their cones, "
               f"every {POINT_SPACING:g} m, fitted with straights and arcs (dil_app/track/fit.py).",
               f"Road width: {'as wide as the cones allow' if width == auto else 'given (--width)'}: {width:.2f} m "
               f"(cones allow 2 x (nearest cone centre {room + CONE_HALF_BASE:.3f} m - half cone base "
               f"{CONE_HALF_BASE} m) = {2 * room:.3f} m, rounded down to 5 cm).",
               "Friction as the 2007 autocross (thesis 4.3.0.5). The cones stand where the map has them."]
    return _finish(file, fit, pts, course, width, placed, closed, start_line, name or Path(file).stem,
                   header, notes, 0.0)


# --------------------------------------------------------------------------- GPX


def import_gpx(path: str | Path, *, width: float, tolerance: float = 0.10, name: str | None = None,
               source: str = "", closed: bool | None = None) -> Imported:
    """A course from a GPS track: its points as the centreline, ``width`` wide.

    Args:
        path: The GPX file.
        width: Road width [m].
        tolerance: Largest distance [m] of a (resampled) track point from the fitted centreline.
        name: The course's name; default: the file's stem.
        source: Where the track comes from and its licence, for the file's header.
        closed: A lap (True) or a stretch (False); default: closed when the track ends
            within a road width of its start.

    Returns:
        The course.

    Raises:
        ConfigError: As :func:`~dil_app.config.gpx_file.read_gpx`, or a track the tolerance
            cannot be fitted to.
    """
    file = str(path)
    raw, (lat0, lon0) = read_gpx(path)
    if closed is None:
        closed = bool(np.hypot(*(raw[-1] - raw[0])) <= width)
    pts = F.resample(raw, POINT_SPACING, closed)
    if closed and np.hypot(*(pts[-1] - pts[0])) < 0.5 * POINT_SPACING:
        pts = pts[:-1]
    fit = _fit(file, pts, closed, tolerance)
    notes = []
    if width < FS_MIN_WIDTH:
        notes.append(f"the road is {width:.2f} m wide, under the FS rules' 3 m minimum track width")
    course = _course(fit, width, None, closed, 0.3, file)
    header = [f"Imported by `dil import-course` from the GPS track {Path(file).name} (sha256 {_sha256(path)[:16]}...)."]
    if source:
        header += _wrap(source)
    header += [f"{len(raw)} track points, projected equirectangularly about lat {lat0:.6f}, lon {lon0:.6f} deg "
               "(WGS 84 radii of curvature there; dil_app/config/gpx_file.py gives its error), resampled every "
               f"{POINT_SPACING:g} m, fitted with straights and arcs (dil_app/track/fit.py). "
               f"{'Closed' if closed else 'Open'}; road {width:g} m wide (--width), cones every "
               f"{GPX_CONE_SPACING:g} m along its edges; friction as the 2007 autocross (thesis 4.3.0.5)."]
    return _finish(file, fit, pts, course, width, None, closed, 0.3, name or Path(file).stem, header, notes,
                   GPX_CONE_SPACING)


# --------------------------------------------------------------------------- shared


def _fit(file: str, pts: np.ndarray, closed: bool, tolerance: float) -> F.ArcFit:
    if not (math.isfinite(tolerance) and tolerance > 0.0):
        raise ConfigError(file, None, f"--tolerance must be a distance > 0 m, got {tolerance}")
    try:
        return F.fit_arcs(pts, closed=closed, tolerance=tolerance)
    except F.FitError as e:
        raise ConfigError(file, None, str(e)) from None


def _wrap(text: str, width: int = 96) -> list[str]:
    words, lines, cur = " ".join(text.split()).split(" "), [], ""
    for w in words:
        if cur and len(cur) + 1 + len(w) > width:
            lines.append(cur)
            cur = w
        else:
            cur = f"{cur} {w}".strip()
    return lines + ([cur] if cur else [])


def _segment_lines(fit: F.ArcFit) -> list[str]:
    out = []
    for sg in fit.segments:
        if sg.kind == "straight":
            out.append(f"  - straight: {{length: {sg.length:.4f}}}")
        else:
            out.append(f"  - {sg.kind}: {{radius: {sg.radius:.4f}, angle: {sg.angle:.5f}}}")
    return out


def _yaml(fit, width, placed, closed, start_line, name, header, notes, spacing, description) -> str:
    x, y, h = fit.start
    lines = ["# " + t if t else "#" for line in header for t in _wrap(line)]
    lines += [f"name: {_quote(name)}", f"description: {_quote(description)}",
              f"start_pose: {{x: {x:.4f}, y: {y:.4f}, heading: {h:.6f}}}",
              f"road: {{width: {width:.2f}, margin_width: {ROAD['margin_width']}, mu_road: {ROAD['mu_road']}, "
              f"mu_margin: {ROAD['mu_margin']}, mu_outside: {ROAD['mu_outside']}}}"]
    if placed is None:
        lines.append(f"cones: {{spacing: {spacing:g}}}")
    else:
        lines.append("cones:")
        lines.append("  spacing: 0")
        for role in ("left", "right", "orange"):
            pts = placed[role]
            if not len(pts):
                continue
            lines.append(f"  {role}:")
            lines += [f"    - [{px:.3f}, {py:.3f}]" for px, py in pts]
    lines += [f"timing: {{start_line: {start_line:.2f}}}", f"closed: {'true' if closed else 'false'}"]
    if not closed:
        lines.append("runoff: 50.0")
    lines.append("segments:")
    lines += _segment_lines(fit)
    return "\n".join(lines) + "\n"


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _course(fit, width, placed, closed, start_line, file, text=None) -> Course:
    """The course the YAML text loads as (the text made here when not given)."""
    from dil_app.config.course_file import course_from_mapping

    if text is None:
        text = _yaml(fit, width, placed, closed, start_line, "probe", [], [], GPX_CONE_SPACING, "")
    return course_from_mapping(parse_yaml(text, file), file)


def _finish(file, fit, pts, course_probe, width, placed, closed, start_line, name, header, notes, spacing):
    seg_desc = (f"{sum(s.kind == 'straight' for s in fit.segments)} straights, "
                f"{sum(s.kind != 'straight' for s in fit.segments)} arcs")
    # the deviation on the course as written (rounded numbers), not the fitter's chain
    s, d = course_probe.project(pts[:, 0], pts[:, 1])
    d = np.abs(np.atleast_1d(d))
    header = header + [f"Fit: {len(fit.segments)} segments ({seg_desc}), centreline {course_probe.length:.1f} m; "
                       f"the {len(pts)} points lie at most {d.max():.3f} m (rms {math.sqrt(np.mean(d ** 2)):.3f} m) "
                       f"from it."]
    description = f"imported from {Path(file).name}: {seg_desc}, road {width:.2f} m"
    text = _yaml(fit, width, placed, closed, start_line, name, header, notes, spacing, description)
    course = _course(fit, width, placed, closed, start_line, file, text)
    return Imported(text, course, fit, pts, float(d.max()), float(math.sqrt(np.mean(d ** 2))), float(width),
                    tuple(notes))


__all__ = ["CONE_HALF_BASE", "FS_MIN_WIDTH", "Imported", "import_cone_map", "import_gpx"]
