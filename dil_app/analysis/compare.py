"""Laps aligned by distance along the course, the delta-time trace, and the ``dil compare`` report.

Alignment (the pure part): each lap's reference point (x, y) is projected onto the course
centreline (:meth:`Course.project`, searched locally around the previous sample so a course
that passes near itself cannot make the distance jump), the distance is unwrapped on a closed
course and made monotone (a car rolling back does not go back in distance), and every lap is
resampled onto one common distance grid over the stretch all laps cover (from the start line,
or the latest first sample, to the finish line, or the earliest last sample). ``t_i(s)`` is the
time lap ``i`` took from the grid's start to distance ``s``, and the delta-time trace is
``delta_i(s) = t_i(s) - t_ref(s)``: positive where lap ``i`` is behind the reference.

Maneuver recordings (``meta["kind"] == "maneuver"``) have no course: they are aligned by the
distance travelled (the path length), and their channels are overlaid against time, the way
the thesis plots them, with the chapter-5 figures in a table.

Laps come as :class:`dil_app.record.recording.RecordedLap` (MDF4 files) or as the ``lap_NN.csv``
files of ``dil autopilot`` (no metadata: the course is named by the caller); anything with the
same fields (:class:`LapTrace`) will do. A file that cannot be read, is from another course or
lacks channels is skipped with a one-line reason, and the comparison goes on with the rest.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dil_app.errors import DilError

REQUIRED = ("x", "y")  # channels alignment cannot do without (besides time)
PROJECT_RATE = 100.0  # [Hz] positions are projected at this rate, distance interpolated in between


@dataclass(frozen=True)
class LapTrace:
    """One lap's time series: the fields of ``dil_app.record.recording.RecordedLap``."""

    path: Path
    meta: dict
    t: np.ndarray  # [s]
    channels: dict[str, np.ndarray]
    units: dict[str, str] = field(default_factory=dict)
    ecu_t: np.ndarray | None = None
    ecu: dict[str, np.ndarray] = field(default_factory=dict)


def label_of(lap: Any) -> str:
    """A short name for a lap in legends and tables."""
    meta = lap.meta or {}
    if meta.get("label"):
        return str(meta["label"])
    p = Path(lap.path)
    return f"{p.parent.name}/{p.stem}" if p.parent.name else p.stem


def is_maneuver(lap: Any) -> bool:
    """Return whether ``lap`` is a recorded maneuver (metadata ``kind`` is ``maneuver``)."""
    return str((lap.meta or {}).get("kind", "")) == "maneuver"


def channel(lap: Any, name: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(time, values) of a channel of the car's outputs or of the ECU; None if the lap lacks it."""
    if name in lap.channels:
        return np.asarray(lap.t, float), np.asarray(lap.channels[name], float)
    ecu = getattr(lap, "ecu", None) or {}
    if name in ecu and getattr(lap, "ecu_t", None) is not None:
        return np.asarray(lap.ecu_t, float), np.asarray(ecu[name], float)
    return None


# ----------------------------------------------------------------------------- alignment


def distance_along(course, t: np.ndarray, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Monotone distance along ``course`` [m] and lateral offset [m] (+ left) of each sample.

    Positions are projected at about :data:`PROJECT_RATE` (each search starting from the
    previous distance), the distance is interpolated in time in between.
    """
    t = np.asarray(t, float)
    n = len(t)
    if n == 0:
        return np.zeros(0), np.zeros(0)
    dt = float(np.median(np.diff(t))) if n > 1 else 1.0
    stride = max(1, round(1.0 / (PROJECT_RATE * dt))) if dt > 0 else 1
    idx = np.arange(0, n, stride)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    arrs = course.arrays
    sk = np.empty(len(idx))
    dk = np.empty(len(idx))
    hint = math.nan
    for j, i in enumerate(idx):
        sk[j], dk[j] = course.project_kernel(arrs, float(x[i]), float(y[i]), hint)
        hint = sk[j]
    if course.closed:  # unwrap the crossings of s = 0 / s = length
        jump = np.diff(sk)
        wrap = np.where(jump < -course.length / 2, course.length, np.where(jump > course.length / 2,
                                                                           -course.length, 0.0))
        sk = sk + np.concatenate([[0.0], np.cumsum(wrap)])
    sk = np.maximum.accumulate(sk)
    if len(idx) == n:
        return sk, dk
    return np.interp(t, t[idx], sk), np.interp(t, t[idx], dk)


def path_length(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Distance travelled [m] from the first sample (for maneuvers, which have no course)."""
    step = np.hypot(np.diff(x), np.diff(y))
    return np.concatenate([[0.0], np.cumsum(step)])


def time_at(s: np.ndarray, t: np.ndarray, s_query: np.ndarray | float) -> np.ndarray:
    """When a lap with monotone distance ``s`` (at times ``t``) passed ``s_query``.

    A standstill (a plateau of ``s``) counts from its end: the car passes a distance when it
    leaves it, not when it first arrives there.
    """
    s = np.asarray(s, float)
    keep = np.r_[np.diff(s) > 0.0, True]
    return np.interp(s_query, s[keep], np.asarray(t, float)[keep])


@dataclass
class Aligned:
    """Laps on one distance grid."""

    s: np.ndarray  # [m] the common grid (course distance, or distance travelled for maneuvers)
    laps: list  # LapTrace-like, in the order given
    labels: list[str]
    t_abs: list[np.ndarray]  # [s] each lap's own clock when it passed each grid distance
    ref: int  # index of the reference lap
    axis: str = "distance along the course"

    @property
    def t(self) -> list[np.ndarray]:
        """[s] each lap's time from the grid's first distance."""
        return [ta - ta[0] for ta in self.t_abs]

    @property
    def delta(self) -> list[np.ndarray]:
        """[s] ``t_i(s) - t_ref(s)``: positive where lap ``i`` is behind the reference."""
        tr = self.t[self.ref]
        return [ti - tr for ti in self.t]

    def values(self, i: int, name: str) -> np.ndarray | None:
        """Channel ``name`` of lap ``i`` resampled onto the grid (None if the lap lacks it)."""
        c = channel(self.laps[i], name)
        if c is None:
            return None
        return np.interp(self.t_abs[i], c[0], c[1])


def align(laps: Sequence[Any], course=None, ds: float = 1.0, ref: int = 0) -> Aligned:
    """Resample ``laps`` onto a common distance grid of step ``ds`` [m] (see the module docstring).

    With ``course`` None the laps are aligned by the distance travelled from their first sample.
    """
    if not laps:
        raise DilError("compare: no laps to align")
    if not 0 <= ref < len(laps):
        raise DilError(f"compare: reference lap {ref} out of range")
    if not ds > 0:
        raise DilError(f"--ds: must be > 0 m, got {ds}")
    dists = []
    for lap in laps:
        x, y = lap.channels["x"], lap.channels["y"]
        if course is None:
            dists.append(path_length(np.asarray(x, float), np.asarray(y, float)))
        else:
            dists.append(distance_along(course, lap.t, x, y)[0])
    lo = max(float(s[0]) for s in dists)
    hi = min(float(s[-1]) for s in dists)
    if course is not None:
        lo = max(lo, course.start_s)
        end = course.finish_s if not course.closed else course.start_s + course.length
        if end > course.start_s:
            hi = min(hi, end)
    if not hi > lo:
        raise DilError(f"compare: the laps share no stretch of {'the course' if course else 'distance'} "
                       f"(common range {lo:.1f}..{hi:.1f} m)")
    n = max(2, math.floor((hi - lo) / ds) + 1)
    grid = lo + ds * np.arange(n)
    if grid[-1] < hi - 1e-9:
        grid = np.append(grid, hi)
    t_abs = [time_at(s, lap.t, grid) for s, lap in zip(dists, laps)]
    axis = "distance along the course" if course is not None else "distance travelled"
    return Aligned(s=grid, laps=list(laps), labels=[label_of(x) for x in laps], t_abs=t_abs, ref=ref, axis=axis)


# ----------------------------------------------------------------------------- lap and sector times


@dataclass(frozen=True)
class LapTimes:
    """One lap's lap and sector times and its delta to the reference."""

    label: str
    time: float  # [s] lap time line to line (recorded timer if known, else from the trajectory)
    sectors: tuple[float, ...]  # [s]
    penalty: float  # [s] cones (recorded only)
    valid: bool | None  # None: not recorded
    delta: float  # [s] behind the reference at the end of the common stretch
    source: str  # "recorded" | "trajectory" | "incomplete"


def lap_times(al: Aligned, course) -> list[LapTimes]:
    """Lap and sector times of each lap: the recorded timer's where the metadata has them."""
    out = []
    lines = [course.start_s, *course.sectors, course.finish_s if not course.closed
             else course.start_s + course.length] if course is not None else []
    for i, lap in enumerate(al.laps):
        meta = lap.meta or {}
        d_end = float(al.delta[i][-1])
        if meta.get("time") is not None and math.isfinite(float(meta["time"])):
            out.append(LapTimes(al.labels[i], float(meta["time"]), tuple(float(v) for v in meta.get("sectors") or ()),
                                float(meta.get("penalty") or 0.0), bool(meta["valid"]) if "valid" in meta else None,
                                d_end, "recorded"))
            continue
        if lines and al.s[0] <= lines[0] + 1e-6 and al.s[-1] >= lines[-1] - 1e-6:
            ts = np.interp(lines, al.s, al.t_abs[i])
            out.append(LapTimes(al.labels[i], float(ts[-1] - ts[0]), tuple(float(v) for v in np.diff(ts)),
                                0.0, None, d_end, "trajectory"))
        else:
            out.append(LapTimes(al.labels[i], math.nan, (), 0.0, None, d_end, "incomplete"))
    return out


# ----------------------------------------------------------------------------- maneuver figures


@dataclass(frozen=True)
class ManeuverRow:
    """One maneuver run's figures for the comparison table."""

    label: str
    peak_beta: float  # [rad]
    peak_beta_rate: float  # [rad/s]
    yaw_rate_rise_time: float  # [s]
    yaw_rate_overshoot: float  # [%]
    peak_ay: float  # [m/s^2]
    lateral_deviation: float  # [m]


def _window(meta: dict, name: str) -> tuple[float, float] | None:
    w = meta.get(f"{name}_window")
    if isinstance(w, (list, tuple)) and len(w) == 2 and all(isinstance(v, (int, float)) for v in w):
        return float(w[0]), float(w[1])
    return None


def maneuver_row(lap: Any) -> ManeuverRow:
    """The chapter-5 figures of a recorded maneuver (windows from the metadata where recorded)."""
    from dil_app.driver import maneuver_metrics as MM

    nan = math.nan
    meta = lap.meta or {}
    figs = meta.get("figures")
    if isinstance(figs, dict):  # computed when the run was recorded
        return ManeuverRow(label_of(lap), *(float(nan if figs.get(k) is None else figs[k]) for k in
                                            ("peak_beta", "peak_beta_rate", "yaw_rate_rise_time",
                                             "yaw_rate_overshoot", "peak_ay", "lateral_deviation")))
    t = np.asarray(lap.t, float)
    ch = lap.channels

    def peak(name: str) -> float:
        return MM.peak_abs(t, np.asarray(ch[name], float))[0] if name in ch else nan

    rise = over = dev = nan
    resp = _window(meta, "response")
    if resp and "yaw_rate" in ch:
        sr = MM.step_response(t, np.asarray(ch["yaw_rate"], float), resp[0], resp[1])
        rise, over = sr.rise_time, sr.overshoot
    devw = _window(meta, "deviation")
    if devw and all(k in ch for k in ("x", "y", "yaw", "beta")):
        k = int(np.searchsorted(t, devw[0]))
        k = min(k, len(t) - 1)
        heading = float(ch["yaw"][k] + ch["beta"][k])
        dev = MM.lateral_deviation(t, np.asarray(ch["x"], float), np.asarray(ch["y"], float), heading, *devw)
    return ManeuverRow(label_of(lap), peak("beta"), peak("beta_rate"), rise, over, peak("ay"), dev)


# ----------------------------------------------------------------------------- reading laps


def _lap_number(path: Path) -> int | None:
    m = re.search(r"(\d+)$", path.stem)
    return int(m.group(1)) if m else None


def read_csv_lap(path: str | Path) -> LapTrace:
    """A ``lap_NN.csv`` of ``dil autopilot`` (header ``name [unit]``), as a :class:`LapTrace`."""
    p = Path(path)
    try:
        with open(p, encoding="utf-8") as f:
            header = f.readline().rstrip("\n").split(",")
            body = f.read()
    except UnicodeDecodeError:
        raise DilError(f"{p}: not a CSV text file") from None
    except OSError as e:
        raise DilError(f"{p}: cannot read ({e.strerror})") from None
    names = [h.split(" [")[0].strip() for h in header]
    units = {h.split(" [")[0].strip(): h.split(" [")[1].rstrip("]") if " [" in h else "" for h in header}
    if "time" not in names:
        raise DilError(f"{p}: not a dil-app lap recording (no 'time' column)")
    lines = body.splitlines()
    if body and not body.endswith("\n"):
        raise DilError(f"{p}: truncated (its last line is incomplete)")
    try:
        data = np.array([[float(v) for v in ln.split(",")] for ln in lines if ln.strip()], float)
    except ValueError as e:
        raise DilError(f"{p}: not a dil-app lap recording ({e})") from None
    if data.ndim != 2 or data.shape[0] < 2:
        raise DilError(f"{p}: truncated (fewer than two samples)")
    if data.shape[1] != len(names):
        raise DilError(f"{p}: truncated or foreign ({data.shape[1]} values per row, {len(names)} columns)")
    col = {n: data[:, i] for i, n in enumerate(names)}
    t = col.pop("time")
    meta = {"kind": "session", "number": _lap_number(p), "format": "csv"}
    return LapTrace(path=p, meta=meta, t=t, channels=col, units=units)


def _recording_module():
    try:
        from dil_app.record import recording
    except ImportError:
        return None
    return recording


def _meta_courses(meta: dict) -> set[str]:
    c = meta.get("course")
    names: set[str] = set()
    if isinstance(c, str):
        names.add(c)
    elif isinstance(c, dict):
        for k in ("id", "name", "path", "file", "stem"):
            if isinstance(c.get(k), str):
                names.add(c[k])
    for k in ("course_name", "course_path", "course_file"):
        if isinstance(meta.get(k), str):
            names.add(meta[k])
    return {Path(n).stem if n.endswith((".yaml", ".yml")) else n for n in names if n}


def course_ids(course) -> set[str]:
    """Return the names a recording may give ``course`` by: its name, its file path and the file's stem."""
    ids = {course.name}
    if course.path:
        ids |= {course.path, Path(course.path).stem}
    return ids


def check_lap(lap: Any, course) -> str | None:
    """Why ``lap`` cannot be compared on ``course`` (None if it can)."""
    missing = [c for c in REQUIRED if c not in lap.channels]
    if missing:
        return f"channels missing: {', '.join(missing)}"
    if len(lap.t) < 2 or not np.all(np.isfinite(lap.t)):
        return "no usable time channel"
    if course is None:
        return None
    rec = _meta_courses(lap.meta or {})
    if rec and not rec & course_ids(course):
        return f"recorded on course {min(rec)!r}, not {Path(course.path).stem or course.name!r}"
    s, d = distance_along(course, lap.t, lap.channels["x"], lap.channels["y"])
    far = float(np.median(np.abs(d)))
    limit = course.road_width / 2 + course.margin_width
    if far > limit:
        return (f"does not follow course {Path(course.path).stem or course.name!r} "
                f"(median {far:.1f} m from its centreline)")
    if s[-1] - s[0] < min(20.0, 0.05 * course.length):
        return f"covers only {s[-1] - s[0]:.1f} m of course {course.name!r}"
    return None


def expand(paths: Iterable[str | Path]) -> list[Path]:
    """Lap files from arguments: files as given, folders as their laps (``*.mf4``, ``lap_*.csv``)."""
    out: list[Path] = []
    for a in paths:
        p = Path(a)
        if p.is_dir():
            found = sorted(p.glob("*.mf4")) or sorted(p.glob("lap_*.csv")) or sorted(p.glob("*.csv"))
            out.extend(found or [p])
        else:
            out.append(p)
    return out


def read_one(path: Path) -> Any:
    """One lap file (MDF4 through the recording module, CSV here); DilError with one line if unreadable."""
    if path.is_dir():
        raise DilError(f"{path}: a folder with no lap files")
    if not path.exists():
        raise DilError(f"{path}: no such file")
    if path.suffix.lower() == ".csv":
        return read_csv_lap(path)
    rec = _recording_module()
    if rec is None:
        raise DilError(f"{path}: reading MDF4 recordings needs dil_app.record.recording (not installed)")
    return rec.read_lap(path)


def read_for_compare(paths: Iterable[str | Path], course=None) -> tuple[list[Any], list[tuple[Path, str]]]:
    """Read and check laps; returns (laps, skipped (path, reason)). Never raises for one bad file."""
    laps, skipped = [], []
    for p in expand(paths):
        try:
            lap = read_one(p)
        except DilError as e:
            msg = str(e)
            skipped.append((p, msg[len(str(p)) + 2:] if msg.startswith(f"{p}: ") else msg))
            continue
        except Exception as e:  # noqa: BLE001 - a foreign file may break any parser: skip it, say why
            skipped.append((p, f"unreadable ({type(e).__name__}: {' '.join(str(e).split())[:120]})"))
            continue
        why = check_lap(lap, None if is_maneuver(lap) else course)
        if why:
            skipped.append((p, why))
        else:
            laps.append(lap)
    return laps, skipped


def lap_course(laps: Sequence[Any]) -> str | None:
    """The course the first lap with metadata names, if any, in the form ``load_course`` takes.

    The recorded file if it is still there, else its id (the file's stem: a shipped course's
    name), else whatever name the metadata gives. (Not the shortest name: an imported course's
    display name, "EUFS small track", is as long as its id and is no course name.)
    """
    for lap in laps:
        meta = lap.meta or {}
        c = meta.get("course")
        if isinstance(c, dict):
            path = c.get("path")
            if isinstance(path, str) and path and Path(path).is_file():
                return path
            if isinstance(c.get("id"), str) and c["id"]:
                return str(c["id"])
        names = _meta_courses(meta)
        if names:
            return min(names, key=lambda n: (len(n), n))
    return None


# ----------------------------------------------------------------------------- the report

# (file name, title, [(channel, scale, legend suffix)], y label): the overlays of ``dil compare``
PLOTS: tuple[tuple[str, str, tuple[tuple[str, float, str], ...], str], ...] = (
    ("speed", "Speed", (("speed", 3.6, ""),), "speed [km/h]"),
    ("throttle_brake", "Throttle and brake", (("throttle", 1.0, " throttle"), ("brake", -1.0, " brake")),
     "throttle [-] (+), brake [-] (-)"),
    ("steering", "Steering-wheel angle", (("steer_wheel", 180.0 / math.pi, ""),), "steering wheel [deg]"),
    ("gear", "Gear", (("gear", 1.0, ""),), "gear [-]"),
    ("beta", "Body slip angle", (("beta", 1.0, ""),), "body slip angle [rad]"),
    ("beta_rate", "Slip-angle velocity", (("beta_rate", 1.0, ""),), "slip-angle velocity [rad/s]"),
    ("yaw_rate", "Yaw rate", (("yaw_rate", 1.0, ""),), "yaw rate [rad/s]"),
    ("ay", "Lateral acceleration", (("ay", 1.0, ""),), "lateral acceleration [m/s^2]"),
    ("ax", "Longitudinal acceleration", (("ax", 1.0, ""),), "longitudinal acceleration [m/s^2]"),
    ("cpl_command", "Coupling command", (("cpl_command", 1.0, ""),), "Haldex command [MBengt]"),
)


@dataclass
class Comparison:
    """Everything ``dil compare`` shows: the aligned laps and their tables."""

    aligned: Aligned
    course: Any  # Course, or None for maneuvers
    times: list[LapTimes]
    maneuvers: list[ManeuverRow]
    skipped: list[tuple[Path, str]]


def compare(laps: Sequence[Any], course, ref: int | None = None, ds: float = 1.0,
            skipped: list[tuple[Path, str]] | None = None) -> Comparison:
    """Align ``laps`` and compute the tables.

    ``ref``: index of the reference lap; None = the fastest lap with a known time among those of
    the first lap's kind. Course laps and maneuver recordings are not mixed: those of the other
    kind than the reference are skipped (and said so).
    """
    skipped = list(skipped or [])
    if not laps:
        raise DilError("compare: no laps to compare")
    man = is_maneuver(laps[0 if ref is None else ref])
    keep = []
    for lap in laps:
        if is_maneuver(lap) == man:
            keep.append(lap)
        else:
            skipped.append((Path(lap.path), "a maneuver recording, the reference is a course lap" if not man
                            else "a course lap, the reference is a maneuver recording"))
    use_course = None if man else course
    if ref is None:
        times = lap_times(align(keep, use_course, ds=ds), use_course)
        timed = [(x.time, i) for i, x in enumerate(times) if math.isfinite(x.time)]
        k = min(timed)[1] if timed else 0
    else:
        k = keep.index(laps[ref])
    al = align(keep, use_course, ds=ds, ref=k)
    times = lap_times(al, use_course)
    rows = [maneuver_row(lap) for lap in keep] if man else []
    return Comparison(aligned=al, course=use_course, times=times, maneuvers=rows, skipped=skipped)


def times_table(c: Comparison) -> tuple[list[str], list[list[Any]]]:
    """Return the headers and rows of the lap and sector times table."""
    nsec = max((len(x.sectors) for x in c.times), default=0)
    headers = ["lap", "lap time [s]"] + [f"S{k + 1} [s]" for k in range(nsec)] + \
              ["penalty [s]", "valid", "delta at end [s]", "timed from"]
    rows = []
    for i, x in enumerate(c.times):
        name = x.label + (" (ref)" if i == c.aligned.ref else "")
        secs = [x.sectors[k] if k < len(x.sectors) else math.nan for k in range(nsec)]
        rows.append([name, x.time, *secs, x.penalty, "–" if x.valid is None else ("yes" if x.valid else "no"),
                     f"{x.delta:+.3f}", x.source])
    return headers, rows


def maneuver_table(c: Comparison) -> tuple[list[str], list[list[Any]]]:
    """Return the headers and rows of the maneuver figures table."""
    headers = ["run", "peak beta [rad]", "peak dbeta/dt [rad/s]", "yaw-rate rise [s]", "overshoot [%]",
               "peak ay [m/s^2]", "lateral deviation [m]"]
    rows = [[r.label, r.peak_beta, r.peak_beta_rate, r.yaw_rate_rise_time, r.yaw_rate_overshoot, r.peak_ay,
             r.lateral_deviation] for r in c.maneuvers]
    return headers, rows


def _sectors(c: Comparison) -> list[tuple[str, float, float]]:
    """(name, from, to) [m] of the course's sectors on the grid's distance (the toolbar's zoom buttons)."""
    if c.course is None:
        return []
    co = c.course
    lines = [co.start_s, *co.sectors, co.finish_s if not co.closed else co.start_s + co.length]
    s0, s1 = float(c.aligned.s[0]), float(c.aligned.s[-1])
    out = []
    for k, (a, b) in enumerate(zip(lines[:-1], lines[1:])):
        a, b = max(a, s0), min(b, s1)
        if b > a:
            out.append((f"S{k + 1}", a, b))
    return out


def _time_grid(laps: Sequence[Any], step: float = 0.01) -> np.ndarray:
    """A common time grid [s] over every lap's own time (maneuvers are overlaid against time)."""
    t0 = min(float(lap.t[0]) for lap in laps)
    t1 = max(float(lap.t[-1]) for lap in laps)
    return t0 + step * np.arange(max(2, math.floor((t1 - t0) / step) + 1))


def charts(c: Comparison, png: bool = False) -> tuple[list, Any, list[str]]:
    """The interactive charts of the report (delta time, then :data:`PLOTS`), the track map and the plots left out.

    The track map is None for maneuvers; a plot none of the laps has a channel of is left out
    (its title in the third list).

    Course laps: every chart on the distance grid (decimated to at most
    :data:`dil_app.analysis.html_report.MAX_POINTS` points), one shared cursor and zoom, sector
    lines dashed. Maneuvers: the delta against the distance travelled, the channels against
    time on a common 10 ms grid, each with a cursor of its own axis.
    """
    from dil_app.analysis import html_report as H

    al = c.aligned
    keep = H.thin(len(al.s))
    s = al.s[keep]
    marks = [b for _n, _a, b in _sectors(c)[:-1]]
    dist = "lap" if c.course is not None else "dist"
    out = [H.Chart("Delta time to the reference", f"{al.axis} [m]", "delta time [s] (+ behind)", s,
                   [H.Series(al.labels[i], d[keep], H.color(i), width=1.0 if i == al.ref else 1.4)
                    for i, d in enumerate(al.delta)], sync=dist, marks=marks,
                   caption=f"t(s) - t_ref(s) against {al.axis}; above zero = behind {al.labels[al.ref]}",
                   png="delta_time.png" if png else "")]
    t_grid = None if c.course is not None else _time_grid(al.laps)
    absent = []
    for name, title, chans, ylabel in PLOTS:
        series, missing = [], []
        for i, lap in enumerate(al.laps):
            for ch, scale, suffix in chans:
                if c.course is not None:
                    v = al.values(i, ch)
                    v = None if v is None else v[keep]
                else:
                    tv = channel(lap, ch)
                    v = None if tv is None else H.on_grid(t_grid, *tv)
                if v is None:
                    missing.append(f"{al.labels[i]}: {ch}")
                    continue
                series.append(H.Series(al.labels[i] + suffix, scale * v, H.color(i), dash=scale < 0))
        if not series:
            absent.append(title)
            continue
        x = s if c.course is not None else t_grid
        out.append(H.Chart(title, f"{al.axis} [m]" if c.course is not None else "time [s]", ylabel, x, series,
                           sync=dist if c.course is not None else "time", marks=marks if c.course is not None else (),
                           caption="missing: " + ", ".join(missing) if missing else "",
                           png=f"{name}.png" if png else ""))
    if c.course is None:
        return out, None, absent
    smp = c.course.sample(1.0)
    laps = []
    for i, lap in enumerate(al.laps):
        v = al.values(i, "speed")
        speed = 3.6 * (v if v is not None else np.gradient(al.s, al.t_abs[i]))
        laps.append(H.MapLap(al.labels[i], al.values(i, "x")[keep], al.values(i, "y")[keep], al.delta[i][keep],
                             speed[keep], H.color(i)))
    first = next((i for i in range(len(laps)) if i != al.ref), al.ref)
    tmap = H.TrackMap(laps, [(smp[k][:, 0], smp[k][:, 1]) for k in ("left_edge", "right_edge")], sync=dist,
                      lap=first, caption="each lap's line on the course, coloured by its delta time to the reference "
                                         f"({al.labels[al.ref]}) or by its speed; the markers follow the cursor")
    return out, tmap, absent


def write_report(c: Comparison, out: str | Path, png: bool = False) -> Path:
    """The report in ``out``: one self-contained interactive ``index.html``; with ``png`` also the PNG figures.

    The page holds the lap and sector table, the delta-time chart, the track map and the
    overlaid channels (:func:`charts`), all zoomable with one linked cursor. ``png`` adds the
    matplotlib figures of the same plots (``delta_time.png``, ``path.png``, one per
    :data:`PLOTS`) beside it, for papers, each linked under its chart. Returns the ``index.html`` path.
    """
    from dil_app.analysis.report import Report

    al = c.aligned
    rep = Report(out, "dil compare: " + ", ".join(al.labels))
    where = (f"course {c.course.name} ({Path(c.course.path).name})" if c.course is not None
             else "maneuver runs (no course: aligned by distance travelled)")
    rep.text(f"{len(al.laps)} laps on {where}; reference {al.labels[al.ref]}; "
             f"common stretch {al.s[0]:.1f}..{al.s[-1]:.1f} m on a {al.s[1] - al.s[0]:.2f} m grid.")
    if c.skipped:
        rep.section("Skipped")
        rep.table(["file", "reason"], [[str(p), why] for p, why in c.skipped])
    rep.section("Lap and sector times")
    h, rows = times_table(c)
    rep.table(h, rows)
    if c.maneuvers:
        rep.section("Maneuver figures (thesis chapter 5)")
        h, rows = maneuver_table(c)
        rep.table(h, rows)

    chs, tmap, absent = charts(c, png)
    rep.section("Delta time and the track" if tmap is not None else "Delta time to the reference")
    rep.toolbar("lap" if c.course is not None else "dist", _sectors(c))
    rep.chart(chs[0])
    if tmap is not None:
        rep.track_map(tmap)
    rep.section("Channels" + (f" against {al.axis}" if c.course is not None else " against time"))
    if absent:
        rep.text("Not recorded in any of these laps: " + ", ".join(absent) + ".", note=True)
    if c.course is None:
        rep.toolbar("time")
    for ch in chs[1:]:
        rep.chart(ch)
    if png:
        _write_pngs(c, rep)
        rep.section("PNG figures (--png)")
        rep.links([p.name for p in rep.plots])
    return rep.write()


def _write_pngs(c: Comparison, rep) -> None:
    """The matplotlib figures of the report (``--png``), saved beside ``index.html``."""
    from dil_app.analysis.report import figure

    al = c.aligned
    fig, ax = figure(9, 3.5)
    for i, d in enumerate(al.delta):
        ax.plot(al.s, d, label=al.labels[i], lw=1.0 if i != al.ref else 0.8)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel(f"{al.axis} [m]")
    ax.set_ylabel("delta time [s] (+ behind)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    rep.save_png(fig, "delta_time")

    if c.course is not None:
        fig, ax = figure(6, 6)
        smp = c.course.sample(1.0)
        for k in ("left_edge", "right_edge"):
            ax.plot(smp[k][:, 0], smp[k][:, 1], color="0.6", lw=0.6)
        for i, lap in enumerate(al.laps):
            ax.plot(lap.channels["x"], lap.channels["y"], lw=0.8, label=al.labels[i])
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.legend(fontsize=7)
        rep.save_png(fig, "path")

    for name, title, chans, ylabel in PLOTS:
        fig, ax = figure(9, 3.2)
        for i, lap in enumerate(al.laps):
            for ch, scale, suffix in chans:
                if c.course is not None:
                    v = al.values(i, ch)
                    xs = al.s
                else:
                    tv = channel(lap, ch)
                    xs, v = (None, None) if tv is None else tv
                if v is None:
                    continue
                ax.plot(xs, scale * v, lw=0.9, label=al.labels[i] + suffix,
                        color=f"C{i % 10}", ls="-" if scale >= 0 else "--")
        ax.set_xlabel(f"{al.axis} [m]" if c.course is not None else "time [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=7)
        rep.save_png(fig, name)
