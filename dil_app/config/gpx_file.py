"""Read a GPS track (GPX 1.0/1.1) and project it onto a local plane.

The points are the ``trkpt`` elements of the first track (all its segments in order; a file
without a track falls back to its first route's ``rtept``), each with ``lat`` and ``lon``
attributes in degrees (WGS 84). They are projected equirectangularly about their mean
latitude phi0 and longitude lambda0 onto an east-north plane (ISO 8855 x east, y north) [m],
with the WGS 84 ellipsoid's radii of curvature at phi0 (meridian M, prime vertical N)::

    x = N(phi0) cos(phi0) (lambda - lambda0),    y = M(phi0) (phi - phi0)

Its error: at phi0 the scale is exact both ways; d = 1 km north or south of it the east
scale is off by about tan(phi0) * d / R (1.6e-4 at 45 deg latitude, 2.7e-4 at 60 deg: 0.16 or
0.27 m over 1 km east-west) and the north scale by the change of M (under 1e-5), so within
the 2 km this reader accepts the course is right to about 0.3 m, well under a road's width.
(The sphere's mean radius instead would scale the course by up to 0.56 %.)
The file must not declare a DTD (no entities, no external references); its size is bounded
by the guarded read.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from dil_app.config.text_file import read_text
from dil_app.errors import ConfigError

WGS84_A = 6_378_137.0  # [m] WGS 84 semi-major axis
WGS84_E2 = 6.694379990141e-3  # [-] WGS 84 first eccentricity squared
#: largest extent [m] of a track projected this way (see the module docstring)
EXTENT_MAX = 2000.0


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def project(lat, lon, lat0: float, lon0: float) -> tuple[np.ndarray, np.ndarray]:
    """East and north [m] of (lat, lon) [deg] about (lat0, lon0), equirectangular (module docstring)."""
    phi0 = math.radians(lat0)
    w = 1.0 - WGS84_E2 * math.sin(phi0) ** 2
    M = WGS84_A * (1.0 - WGS84_E2) / w ** 1.5
    N = WGS84_A / math.sqrt(w)
    dlon = (np.asarray(lon, float) - lon0 + 180.0) % 360.0 - 180.0
    return N * math.cos(phi0) * np.radians(dlon), M * np.radians(np.asarray(lat, float) - lat0)


def unproject(x, y, lat0: float, lon0: float) -> tuple[np.ndarray, np.ndarray]:
    """The inverse of :func:`project`: (lat, lon) [deg] of east, north [m] about (lat0, lon0)."""
    phi0 = math.radians(lat0)
    w = 1.0 - WGS84_E2 * math.sin(phi0) ** 2
    M = WGS84_A * (1.0 - WGS84_E2) / w ** 1.5
    N = WGS84_A / math.sqrt(w)
    return lat0 + np.degrees(np.asarray(y, float) / M), lon0 + np.degrees(np.asarray(x, float) / (N * math.cos(phi0)))


def read_gpx(path: str | Path) -> tuple[np.ndarray, tuple[float, float]]:
    """The track's points projected to a local plane [m], and the origin (lat0, lon0) [deg].

    Args:
        path: The GPX file.

    Returns:
        ``(points (N, 2), (lat0, lon0))``; consecutive duplicates dropped.

    Raises:
        ConfigError: Not XML, a DTD, no track or route, a point without a numeric lat/lon or
            out of range (naming its line), fewer than 2 distinct points, or a track wider than
            :data:`EXTENT_MAX`.
    """
    file = str(path)
    text, _ = read_text(path)
    if re.search(r"<!DOCTYPE|<!ENTITY", text, re.IGNORECASE):
        raise ConfigError(file, None, "declares a DTD or entities; a GPX file needs none (refused)")
    try:
        parser = ET.XMLPullParser(events=("start",))
        parser.feed(text)
        parser.close()
        events = list(parser.read_events())
    except ET.ParseError as e:
        raise ConfigError(file, None, f"not XML: {e}") from None
    if not events or _local(events[0][1].tag) != "gpx":
        raise ConfigError(file, None, "not a GPX file (its root element is not <gpx>)")
    # the line of each point: the pull parser does not give it, so find the elements' lines
    lines = [m.start() for m in re.finditer(r"<(?:\w+:)?(?:trkpt|rtept)\b", text)]
    line_of = [text.count("\n", 0, i) + 1 for i in lines]
    root = events[0][1]
    pts_el = [el for el in root.iter() if _local(el.tag) == "trkpt"]
    trks = [el for el in root if _local(el.tag) == "trk"]
    if trks:  # the first track only
        first = trks[0]
        pts_el = [el for el in first.iter() if _local(el.tag) == "trkpt"]
    else:
        rtes = [el for el in root if _local(el.tag) == "rte"]
        pts_el = [el for el in rtes[0].iter() if _local(el.tag) == "rtept"] if rtes else []
    if not pts_el:
        raise ConfigError(file, None, "no track (<trk> with <trkpt lat lon>) or route (<rte> with <rtept>)")
    all_pts = [el for el in root.iter() if _local(el.tag) in ("trkpt", "rtept")]
    index = {id(el): k for k, el in enumerate(all_pts)}
    ll = []
    for el in pts_el:
        k = index[id(el)]
        where = f"line {line_of[k]}" if k < len(line_of) else "trkpt"
        vals = []
        for name, lim in (("lat", 90.0), ("lon", 180.0)):
            v = el.get(name)
            if v is None:
                raise ConfigError(file, where, f"<{_local(el.tag)}> has no {name} attribute")
            try:
                f = float(v)
            except ValueError:
                raise ConfigError(file, where, f"{name} must be a number [deg], got {v[:40]!r}") from None
            if not (math.isfinite(f) and -lim <= f <= lim):
                raise ConfigError(file, where, f"{name} must be within +-{lim:g} deg, got {v[:40]}")
            vals.append(f)
        ll.append(vals)
    a = np.array(ll)
    keep = np.ones(len(a), bool)
    keep[1:] = np.any(np.diff(a, axis=0) != 0.0, axis=1)
    a = a[keep]
    if len(a) < 2:
        raise ConfigError(file, None, f"{len(a)} distinct track point; a course needs a track of many")
    lat0 = float(a[:, 0].mean())
    lam = np.radians(a[:, 1])  # the circular mean: a track across the antimeridian stays whole
    lon0 = float(np.degrees(math.atan2(np.sin(lam).mean(), np.cos(lam).mean())))
    x, y = project(a[:, 0], a[:, 1], lat0, lon0)
    ext = max(np.ptp(x), np.ptp(y))
    if ext > EXTENT_MAX:
        raise ConfigError(file, None, f"the track spans {ext:.0f} m; the local projection is made for at most "
                                      f"{EXTENT_MAX:g} m")
    return np.column_stack([x, y]), (lat0, lon0)


__all__ = ["EXTENT_MAX", "project", "read_gpx", "unproject"]
