"""Read a course file (``tracks/*.yaml``) into a :class:`~dil_app.track.course.Course`.

The format (its fields and their units) is described in :mod:`dil_app.track.course`.
Every field is checked by the schema builder (:func:`dil_app.schema.build`); a bad field,
an unknown segment type or a course that crosses itself or does not close is one
:class:`~dil_app.errors.ConfigError` naming the file and the field (``segments[3]``).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dil_app import shipped
from dil_app.config.text_file import exists
from dil_app.config.yaml_file import read_yaml
from dil_app.errors import ConfigError
from dil_app.schema import build, quantity, shown
from dil_app.track.course import SEGMENT_KINDS, Course, Segment

TRACKS_DIR = shipped.folder("tracks")

#: Longest course accepted [m]: the Nordschleife is 20.8 km; the course is sampled every few
#: metres and its cones every ``spacing``, so a length of 1e9 m could not be allocated.
COURSE_LENGTH_MAX = 1.0e5
#: Farthest a pose may lie from the origin [m], as the longest course.
_FAR = COURSE_LENGTH_MAX
CONE_SPACING_MIN = 0.5  # [m]


# --------------------------------------------------------------------------- segments


@dataclass(frozen=True)
class _StraightSpec:
    length: float = quantity("m", gt=0.0, le=COURSE_LENGTH_MAX, doc="length of the straight")


@dataclass(frozen=True)
class _TurnSpec:
    # a skidpad's 9.125 m .. a fast motorway bend ~2 km; a radius of 1e9 m is not a turn
    radius: float = quantity("m", gt=0.0, ge=1.0, le=1.0e4, doc="centreline radius")
    angle: float = quantity("deg", gt=0.0, le=3600.0, doc="heading change")


class _SegmentEntry:
    """One entry of ``segments``: ``{straight: {length}}`` or ``{turn_left|turn_right: {radius, angle}}``."""

    @classmethod
    def from_config(cls, value: Any, file: str, path: str) -> Segment:
        """The :class:`Segment` of one list entry (the schema builder's tagged-union hook)."""
        if not isinstance(value, dict) or len(value) != 1:
            raise ConfigError(file, path, "must be one of straight: {length}, turn_left: {radius, angle}, "
                                          f"turn_right: {{radius, angle}}; got {shown(value)}")
        (kind, params), = value.items()
        if kind not in SEGMENT_KINDS:
            close = difflib.get_close_matches(str(kind), SEGMENT_KINDS, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise ConfigError(file, path, f"unknown segment type '{kind}'{hint}; known: {', '.join(SEGMENT_KINDS)}")
        sub = f"{path}.{kind}"
        if kind == "straight":
            spec = build(_StraightSpec, params, file, sub)
            return Segment("straight", spec.length)
        spec = build(_TurnSpec, params, file, sub)
        return Segment(kind, spec.radius * math.radians(spec.angle), spec.radius, spec.angle)


# --------------------------------------------------------------------------- file schema


@dataclass(frozen=True)
class _Pose:
    x: float = quantity("m", ge=-_FAR, le=_FAR, default=0.0)
    y: float = quantity("m", ge=-_FAR, le=_FAR, default=0.0)
    heading: float = quantity("rad", ge=-100.0, le=100.0, default=0.0, doc="+-16 turns; 0 = along +x")


@dataclass(frozen=True)
class _Road:
    # an FSAE autocross lane 3-5 m; the open test area is 400 m wide
    width: float = quantity("m", gt=0.0, le=1000.0, doc="road (lane) width")
    margin_width: float = quantity("m", ge=0.0, le=1000.0, default=6.0, doc="margin each side of the road")
    # friction: thesis 4.3.0.5 (0.8 on the course, 0.7 on the margins)
    mu_road: float = quantity("-", gt=0.0, le=2.0, default=0.8)
    mu_margin: float = quantity("-", gt=0.0, le=2.0, default=0.7)
    mu_outside: float = quantity("-", gt=0.0, le=2.0, default=0.5, doc="beyond the margin (grass)")


@dataclass(frozen=True)
class _Cones:
    # 3-5 m in the shipped courses; 0 = none; between 0 and CONE_SPACING_MIN a 100 km course
    # would be a million cones
    spacing: float = quantity("m", ge=0.0, le=1000.0, default=5.0, doc="along each road edge; 0 = no cones")
    offset: float = quantity("m", ge=0.0, le=100.0, default=0.0, doc="outside the road edge")
    # cones where they stand (a cone map's, `dil import-course`): [x, y] each, instead of cones
    # every `spacing` along the edges; by colour: blue left, yellow right, orange start/finish
    left: tuple[tuple[float, float], ...] = quantity("m", ge=-_FAR, le=_FAR, default=(), doc="placed left (blue) cones [x, y]")
    right: tuple[tuple[float, float], ...] = quantity("m", ge=-_FAR, le=_FAR, default=(), doc="placed right (yellow) cones [x, y]")
    orange: tuple[tuple[float, float], ...] = quantity("m", ge=-_FAR, le=_FAR, default=(), doc="placed start/finish (orange) cones [x, y]")

    @property
    def placed(self) -> tuple[tuple[float, float], ...]:
        """Every placed cone: left, right, orange."""
        return self.left + self.right + self.orange

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` on a cone spacing between 0 (no cones) and 0.5 m, or on
        placed cones beside a spacing (the one or the other).

        Args:
            file: Course file named in the error.
            path: Dotted path of this section in the file.
        """
        if 0.0 < self.spacing < CONE_SPACING_MIN:
            raise ConfigError(file, f"{path}.spacing", f"must be 0 (no cones) or >= {CONE_SPACING_MIN} m, "
                                                       f"got {self.spacing:g}")
        if self.placed and self.spacing != 0.0:
            raise ConfigError(file, f"{path}.spacing", "must be 0 with placed cones (left, right, orange): the "
                                                       "cones stand where they are placed, not every spacing")


@dataclass(frozen=True)
class _Timing:
    start_line: float = quantity("m", ge=0.0, le=COURSE_LENGTH_MAX, default=0.0)
    finish_line: float | None = quantity("m", gt=0.0, le=COURSE_LENGTH_MAX, default=None, doc="default: end of the course")
    sectors: tuple[float, ...] = quantity("m", gt=0.0, le=COURSE_LENGTH_MAX, default=(), doc="split distances")


@dataclass(frozen=True)
class _CourseFile:
    name: str
    segments: tuple[_SegmentEntry, ...]  # built as Segment objects by _SegmentEntry.from_config
    road: _Road
    start_pose: _Pose = field(default_factory=_Pose)
    cones: _Cones = field(default_factory=_Cones)
    timing: _Timing = field(default_factory=_Timing)
    closed: bool = False
    allow_self_overlap: bool = False  # skidpad: laps drive over each other by design
    runoff: float = quantity("m", ge=0.0, le=1.0e4, default=50.0, doc="road continues straight beyond open ends")
    description: str = ""


# --------------------------------------------------------------------------- loading


def resolve_course_path(path_or_name: str | Path) -> Path:
    """A course by path, or by name in the shipped ``tracks/`` folder (``autocross_2007``).

    Args:
        path_or_name: A file path, or the stem of a shipped course file.

    Returns:
        The path (not checked for existence).
    """
    p = Path(path_or_name)
    if p.suffix in (".yaml", ".yml") or exists(p):
        return p
    return TRACKS_DIR / f"{p.name}.yaml"


def shipped_courses() -> list[str]:
    """Names of the course files in ``tracks/`` (sorted): those with a top-level ``segments:`` (the
    folder also holds the claims and sensitivity files, which are not courses)."""
    def is_course(p) -> bool:
        return any(line.startswith("segments:") for line in p.read_text(encoding="utf-8").splitlines())

    return sorted(p.stem for p in TRACKS_DIR.glob("*.yaml") if is_course(p))


def load_course(path_or_name: str | Path) -> Course:
    """Load a course file, or a shipped course by name (``autocross_2007``, ``skidpad``, ...).

    Args:
        path_or_name: A course file, or the name of a shipped one.

    Returns:
        The course, its geometry checked (closes when closed, does not cross itself).

    Raises:
        ConfigError: No such course, or a bad field, naming the file and the field.
    """
    path = resolve_course_path(path_or_name)
    if not exists(path) and not Path(path_or_name).suffix:
        raise ConfigError(str(path_or_name), None,
                          f"no such course; shipped courses: {', '.join(shipped_courses())}")
    return course_from_mapping(read_yaml(path), str(path))


def course_from_mapping(data: Any, file: str) -> Course:
    """The course a course file's parsed YAML describes (what :func:`load_course` builds).

    Args:
        data: The parsed file.
        file: The file's name, for errors and ``Course.path``.

    Returns:
        The course, its geometry checked.

    Raises:
        ConfigError: A bad field, naming the file and the field.
    """
    if not isinstance(data, dict):
        raise ConfigError(file, None, "must be a mapping with name, road, segments, ...")
    if isinstance(data.get("segments"), list) and not data["segments"]:
        raise ConfigError(file, "segments", "a course needs at least one segment")
    cf: _CourseFile = build(_CourseFile, data, file)
    total = sum(sg.length for sg in cf.segments)
    if total > COURSE_LENGTH_MAX:
        raise ConfigError(file, "segments", f"the course is {total:.3g} m long; at most {COURSE_LENGTH_MAX:g} m")
    return Course(
        cf.segments, name=cf.name, path=file, road_width=cf.road.width, margin_width=cf.road.margin_width,
        mu_road=cf.road.mu_road, mu_margin=cf.road.mu_margin, mu_outside=cf.road.mu_outside,
        start_pose=(cf.start_pose.x, cf.start_pose.y, cf.start_pose.heading), closed=cf.closed,
        start_s=cf.timing.start_line, finish_s=cf.timing.finish_line, sectors=cf.timing.sectors,
        cone_spacing=cf.cones.spacing, cone_offset=cf.cones.offset, runoff=cf.runoff,
        placed_cones=cf.cones.placed or None,
        placed_colours=(("blue",) * len(cf.cones.left) + ("yellow",) * len(cf.cones.right)
                        + ("orange",) * len(cf.cones.orange)) if cf.cones.placed else None,
        allow_self_overlap=cf.allow_self_overlap, description=cf.description,
    )


__all__ = ["TRACKS_DIR", "course_from_mapping", "load_course", "resolve_course_path", "shipped_courses"]
