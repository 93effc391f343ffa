"""Read a cone map: a CSV of cone positions and colours, the layout FS driverless simulators use.

The EUFS simulator's track files (``eufs_tracks/csv/*.csv``, MIT licence) and others like them::

    tag,x,y,direction,x_variance,y_variance,xy_covariance
    blue,10.07,1.47,0,0.01,0.01,0.0
    yellow,10.07,-1.53,0,0.01,0.01,0.0
    big_orange,4.5,1.6,0,0.01,0.01,0.0
    car_start,0.0,0.0,0,0.01,0.01,0.0

``x``, ``y`` [m] in a local plane (ISO 8855: x east, y north, counter-clockwise positive);
the columns after ``y`` are optional and not used (a cone's heading and its position's
variances). Tags, by the FS driverless rules' cone colours: ``blue`` the left boundary,
``yellow`` the right one, ``orange`` and ``big_orange`` the start/finish area (either side),
``car_start`` the car's start position (at most one; its ``direction`` column, if given, the
heading [rad]). A header line is optional; blank lines and lines starting with ``#`` are skipped.
Every problem is one :class:`~dil_app.errors.ConfigError` naming the file and the line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dil_app.config.text_file import read_text
from dil_app.errors import ConfigError

#: tag -> role; the FS driverless rules' cone colours
TAGS = {"blue": "left", "yellow": "right", "orange": "orange", "big_orange": "orange", "car_start": "start"}
#: the fewest cones a side must have for a course (three make a curve, two only a line)
MIN_PER_SIDE = 3
#: farthest a cone may lie from the origin [m] (the course file's own limit)
_FAR = 1.0e5


@dataclass(frozen=True)
class ConeMap:
    """The cones of a map by role, each (N, 2) [m], with the CSV line of each cone."""

    path: str
    left: np.ndarray
    right: np.ndarray
    orange: np.ndarray
    left_lines: tuple[int, ...]
    right_lines: tuple[int, ...]
    orange_lines: tuple[int, ...]
    orange_tags: tuple[str, ...]
    car_start: tuple[float, float, float] | None  # x, y [m], heading [rad] (nan: not given)


def _number(text: str, file: str, line: int, column: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(file, f"line {line}", f"{column} must be a number, got {text.strip()[:40]!r}") from None
    if not math.isfinite(v) or abs(v) > _FAR:
        raise ConfigError(file, f"line {line}", f"{column} must be a finite number within +-{_FAR:g} m, got {text.strip()[:40]}")
    return v


def read_cone_map(path: str | Path) -> ConeMap:
    """Read a cone-map CSV.

    Args:
        path: The CSV file.

    Returns:
        Its cones by role.

    Raises:
        ConfigError: Not readable, an unknown tag, a value that is not a number, two car
            starts, or fewer than :data:`MIN_PER_SIDE` cones a side, naming the file and line.
    """
    file = str(path)
    text, _ = read_text(path)
    cones: dict[str, list[tuple[float, float]]] = {"left": [], "right": [], "orange": []}
    lines: dict[str, list[int]] = {"left": [], "right": [], "orange": []}
    orange_tags: list[str] = []
    start = None
    for n, raw in enumerate(text.splitlines(), start=1):
        row = raw.strip()
        if not row or row.startswith("#"):
            continue
        cells = [c.strip() for c in row.split(",")]
        tag = cells[0].lower()
        if tag == "tag":  # the header
            continue
        if tag not in TAGS:
            raise ConfigError(file, f"line {n}", f"unknown cone tag {cells[0][:40]!r}; known: {', '.join(TAGS)}")
        if len(cells) < 3:
            raise ConfigError(file, f"line {n}", f"needs tag,x,y; got {row[:60]!r}")
        x = _number(cells[1], file, n, "x")
        y = _number(cells[2], file, n, "y")
        role = TAGS[tag]
        if role == "start":
            if start is not None:
                raise ConfigError(file, f"line {n}", "a second car_start; a map has at most one")
            h = _number(cells[3], file, n, "direction") if len(cells) > 3 and cells[3] else math.nan
            start = (x, y, h)
            continue
        cones[role].append((x, y))
        lines[role].append(n)
        if role == "orange":
            orange_tags.append(tag)
    for role, colour in (("left", "blue"), ("right", "yellow")):
        if len(cones[role]) < MIN_PER_SIDE:
            raise ConfigError(file, None, f"{len(cones[role])} {colour} ({role}) cones; a course needs at least "
                                          f"{MIN_PER_SIDE} a side")

    def arr(role):
        return np.array(cones[role], float).reshape(-1, 2)

    return ConeMap(file, arr("left"), arr("right"), arr("orange"), tuple(lines["left"]), tuple(lines["right"]),
                   tuple(lines["orange"]), tuple(orange_tags), start)


__all__ = ["MIN_PER_SIDE", "TAGS", "ConeMap", "read_cone_map"]
