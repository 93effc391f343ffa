"""The thesis's chapter-5 findings as data, and the scorer that says which of them our car keeps.

A claim (one entry of ``tracks/claims.yaml``) names the run it is about (a maneuver of 4.3 on
both sides, or the autocross learning session), the configurations (the study's keys:
``rwd passive ytc ydc ytdc svc-net svc-oracle``), one metric and the relation the thesis
states: a bound, a value with a tolerance, an order of the configurations, which one is
least or greatest, a ratio or difference of two, or an outcome (loses control or not).

Everything here is pure: metrics are functions of a :class:`Trace` (time, a few signals,
the maneuver's event times, when control was lost) or of a session's lap list, so the scorer
is tested on synthetic traces; :func:`trace_of` turns a maneuver run into a trace. Running
what the claims need is :mod:`dil_app.analysis.validate`.

Metrics (``metric: {stat: ..., signal: ..., from: ..., to: ...}``) are a registry,
:data:`STATS`; relations (``holds: {...}``) another, :data:`RELATIONS`. Adding a claim is
adding data; adding a kind of metric or relation is one function each.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dil_app import shipped
from dil_app.driver import maneuver_metrics as MM
from dil_app.errors import ConfigError

DEFAULT_CLAIMS = shipped.folder("tracks") / "claims.yaml"
SIDES = ("left", "right")
SESSION_SIDE = "-"  # a session has no side
CONFIG_KEYS = ("rwd", "passive", "ytc", "ydc", "ytdc", "svc-net", "svc-oracle")  # dil_app.analysis.study
MANEUVERS = ("corner_exit", "lane_change", "step_steer")
SESSIONS = ("autocross",)


# ----------------------------------------------------------------------------- traces


@dataclass(frozen=True)
class Trace:
    """What a metric may read of one maneuver run (signals sampled at the driver rate).

    ``signals``: ``beta`` [rad], ``beta_rate`` [rad/s], ``yaw_rate`` [rad/s], ``ay`` [m/s^2],
    ``speed`` [m/s], ``command`` [MBengt] (the coupling command), ``x``, ``y`` [m], ``yaw`` [rad].
    ``lost_at`` [s] is when the car lost control (nan if it did not); ``status`` the run's.
    """

    t: np.ndarray
    signals: Mapping[str, np.ndarray]
    events: Mapping[str, float]
    lost_at: float = math.nan
    status: str = "completed"
    reason: str = ""


def trace_of(result) -> Trace:
    """The trace of a :class:`~dil_app.driver.maneuver_driver.ManeuverResult`."""
    from dil_app.vehicle import layout as L

    R = result.rows
    cmd = R[:, L.O_CPL_COMMAND]
    if result.ecu is not None and len(result.ecu) == len(R):
        from dil_app.ecu.ecu import SIGNALS

        cmd = result.ecu[:, SIGNALS.index("cmd_shaped")]
    f = result.figures
    lost = f.lost if f is not None else None
    lost_at = lost.time if lost is not None and lost.lost else math.nan
    if result.status == "diverged" and not math.isfinite(lost_at):
        lost_at = result.end_time
    cols = {"beta": L.O_BETA, "beta_rate": L.O_BETA_RATE, "yaw_rate": L.O_YAW_RATE, "ay": L.O_AY,
            "speed": L.O_SPEED, "x": L.O_X, "y": L.O_Y, "yaw": L.O_YAW}
    signals = {k: R[:, c] for k, c in cols.items()}
    signals["command"] = cmd
    return Trace(t=R[:, L.O_TIME], signals=signals, events=dict(result.event_times), lost_at=lost_at,
                 status=result.status, reason=(lost.reason if lost is not None and lost.lost else result.message))


# ----------------------------------------------------------------------------- claims

_TIME = re.compile(r"^\s*(?:(?P<ev>[A-Za-z_][A-Za-z0-9_]*)\s*)?(?:(?P<sign>[+-])?\s*(?P<num>\d+(?:\.\d*)?))?\s*$")


@dataclass(frozen=True)
class TimeRef:
    """A time in a run: an event's time plus an offset [s], or an absolute time (no event)."""

    event: str | None
    offset: float = 0.0

    def resolve(self, events: Mapping[str, float]) -> float:
        """Return the time [s] in a run with event times ``events`` (nan if the event did not occur)."""
        if self.event is None:
            return self.offset
        t = events.get(self.event)
        return math.nan if t is None else t + self.offset

    def __str__(self) -> str:
        if self.event is None:
            return f"{self.offset:g} s"
        return self.event + (f" {'+' if self.offset >= 0 else '-'} {abs(self.offset):g} s" if self.offset else "")


def parse_time(value: Any, file: str, path: str) -> TimeRef:
    """``exit``, ``exit + 3``, ``step - 0.5`` or a number of seconds."""
    if isinstance(value, bool):
        raise ConfigError(file, path, f"expected an event name or seconds, got {value!r}")
    if isinstance(value, (int, float)):
        return TimeRef(None, float(value))
    m = _TIME.match(str(value)) if isinstance(value, str) else None
    if not m or (m["ev"] is None and m["num"] is None) or (m["ev"] is None and m["sign"] == "-"):
        raise ConfigError(file, path, f"expected EVENT, EVENT + SECONDS or SECONDS, got {value!r}")
    off = float(m["num"]) if m["num"] else 0.0
    return TimeRef(m["ev"], -off if m["sign"] == "-" else off)


@dataclass(frozen=True)
class Metric:
    """What a claim measures: a statistic of a signal over a window of the run."""

    stat: str
    signal: str = ""
    start: TimeRef | None = None  # None: the start of the run
    end: TimeRef | None = None  # None: the end of the run
    unit: str = ""

    def describe(self) -> str:
        """Return the metric as text, e.g. ``peak(beta) over [exit, exit + 3 s]``."""
        w = ""
        if self.start or self.end:
            w = f" over [{self.start or 'start'}, {self.end or 'end'}]"
        return f"{self.stat}({self.signal})" + w if self.signal else self.stat + w


@dataclass(frozen=True)
class Claim:
    """One thesis claim (an entry of ``tracks/claims.yaml``): the run, configurations, metric and relation."""

    id: str
    section: str  # thesis section and page
    quote: str  # the thesis's words
    claim: str  # the claim in our words (one line)
    run: str  # a maneuver of MANEUVERS or a session of SESSIONS
    configs: tuple[str, ...]
    metric: Metric
    relation: dict[str, Any]
    sides: tuple[str, ...] = SIDES
    note: str = ""
    # why the claim fails on our car, as measured (with the command that measures it again);
    # shown when it fails. A diagnosis is data about the current model, not about the thesis.
    diagnosis: str = ""

    @property
    def is_session(self) -> bool:
        """Whether the claim is about a session (not a maneuver)."""
        return self.run in SESSIONS

    def run_names(self) -> list[str]:
        """The study's maneuver names (``corner_exit_left``, ...) or the session name."""
        return [self.run] if self.is_session else [f"{self.run}_{s}" for s in self.sides]


@dataclass(frozen=True)
class SignalInfo:
    """A trace signal's unit and what it is."""

    unit: str
    doc: str


SIGNALS = {
    "beta": SignalInfo("rad", "body slip angle"),
    "beta_rate": SignalInfo("rad/s", "slip-angle velocity"),
    "yaw_rate": SignalInfo("rad/s", "yaw rate"),
    "ay": SignalInfo("m/s^2", "lateral acceleration"),
    "speed": SignalInfo("m/s", "speed"),
    "command": SignalInfo("MBengt", "coupling command"),
}


# ----------------------------------------------------------------------------- metrics

def _window(tr: Trace, m: Metric) -> tuple[float, float] | None:
    t0 = m.start.resolve(tr.events) if m.start else float(tr.t[0])
    t1 = m.end.resolve(tr.events) if m.end else float(tr.t[-1])
    if not (math.isfinite(t0) and math.isfinite(t1)) or t1 <= t0:
        return None
    return t0, t1


def _masked(tr: Trace, m: Metric) -> tuple[np.ndarray, np.ndarray] | None:
    """Time and |signal| in the window; None when the window is missing or control was lost in it."""
    w = _window(tr, m)
    if w is None or (math.isfinite(tr.lost_at) and tr.lost_at <= w[1]):
        return None
    sel = (tr.t >= w[0]) & (tr.t <= w[1])
    if not sel.any():
        return None
    return tr.t[sel], np.abs(tr.signals[m.signal][sel])


def _stat(fn: Callable[[np.ndarray, np.ndarray], float]) -> Callable[[Trace, Metric], float]:
    def metric(tr: Trace, m: Metric) -> float:
        tw = _masked(tr, m)
        return math.nan if tw is None else float(fn(*tw))
    metric.__doc__ = fn.__doc__
    return metric


def _peak(t, y):
    """Largest |signal| in the window"""
    return np.max(y)


def _mean(t, y):
    """Mean |signal| over the window"""
    return np.mean(y)


def _end(t, y):
    """Mean |signal| over the last 0.25 s of the window"""
    return np.mean(y[t >= t[-1] - 0.25])


def _time_to_peak(t, y):
    """[s] from the window's start to the largest |signal|"""
    return t[int(np.argmax(y))] - t[0]


def _drop_after_peak(t, y):
    """Largest |signal| less the smallest |signal| after it, in the window (how far it falls back)"""
    k = int(np.argmax(y))
    return y[k] - np.min(y[k:])


def _rise_time(t, y):
    """[s] 10 %-90 % rise of |signal| toward its first peak in the window (not toward a settled
    value: in the accelerating maneuvers the yaw rate falls again as the speed grows, and 90 % of
    that late value is reached long before the response has risen)"""
    k = int(np.argmax(y))
    y0 = float(y[0])
    span = float(y[k]) - y0
    if span <= 0.0:
        return math.nan
    z = (y[:k + 1] - y0) / span
    return MM.crossing(t[:k + 1], z, 0.9) - MM.crossing(t[:k + 1], z, 0.1)


def _overshoot(t, y):
    """[%] of the settled |signal| (mean of the last 1 s) by which its peak exceeds it"""
    sr = MM.step_response(t, y, float(t[0]), float(t[-1]), settle=min(1.0, 0.5 * (t[-1] - t[0])))
    return sr.overshoot


def _oscillation(t, y):
    """How far |signal| swings back and forth after its peak: its total variation from the peak to
    the window's end less the net change (0 for a monotone rise-and-sag, > 0 when it oscillates)"""
    k = int(np.argmax(y))
    tail = y[k:]
    return float(np.sum(np.abs(np.diff(tail))) - abs(tail[-1] - tail[0])) if len(tail) > 1 else 0.0


def _lost_control(tr: Trace, m: Metric) -> float:
    """1 if the car lost control (spun, left the area or diverged) before the window's end, else 0"""
    w = _window(tr, m)
    end = w[1] if w is not None else float(tr.t[-1])
    return 1.0 if math.isfinite(tr.lost_at) and tr.lost_at <= end else 0.0


def _lateral_deviation(tr: Trace, m: Metric) -> float:
    """[m] largest sideways displacement from the course at the window's start, in the window"""
    w = _window(tr, m)
    if w is None or (math.isfinite(tr.lost_at) and tr.lost_at <= w[1]):
        return math.nan
    i = int(np.searchsorted(tr.t, w[0]))
    if i >= len(tr.t):
        return math.nan
    heading = float(tr.signals["yaw"][i] + tr.signals["beta"][i])
    return MM.lateral_deviation(tr.t, tr.signals["x"], tr.signals["y"], heading, w[0], w[1])


# maneuver metrics: name -> (function of a trace, needs a signal)
STATS: dict[str, tuple[Callable[[Trace, Metric], float], bool]] = {
    "peak": (_stat(_peak), True),
    "mean": (_stat(_mean), True),
    "end": (_stat(_end), True),
    "time_to_peak": (_stat(_time_to_peak), True),
    "drop_after_peak": (_stat(_drop_after_peak), True),
    "rise_time": (_stat(_rise_time), True),
    "overshoot": (_stat(_overshoot), True),
    "oscillation": (_stat(_oscillation), True),
    "lost_control": (_lost_control, False),
    "lateral_deviation": (_lateral_deviation, False),
}
STAT_UNITS = {"time_to_peak": "s", "rise_time": "s", "overshoot": "%", "lost_control": "",
              "lateral_deviation": "m", "best_lap": "s", "first_lap": "s", "laps_to_best": ""}


def _best(laps: Sequence[Mapping[str, Any]]) -> Mapping[str, Any] | None:
    ok = [x for x in laps if x.get("finished") and x.get("valid")]
    return min(ok, key=lambda x: x["total"]) if ok else None


def _best_lap(laps, m):
    """[s] the best valid lap (time + penalties)"""
    b = _best(laps)
    return math.nan if b is None else float(b["total"])


def _laps_to_best(laps, m):
    """[-] the lap number of the best valid lap (table 5.1's "training laps")"""
    b = _best(laps)
    return math.nan if b is None else float(b["number"])


def _first_lap(laps, m):
    """[s] the first lap (time + penalties); nan if it did not finish"""
    return float(laps[0]["total"]) if laps and laps[0].get("finished") else math.nan


SESSION_STATS: dict[str, Callable[[Sequence[Mapping[str, Any]], Metric], float]] = {
    "best_lap": _best_lap, "laps_to_best": _laps_to_best, "first_lap": _first_lap,
}


def evaluate(metric: Metric, run: Trace | Sequence[Mapping[str, Any]]) -> float:
    """The metric's value on one run (a maneuver trace or a session's laps); nan if undefined."""
    if metric.stat in SESSION_STATS:
        return SESSION_STATS[metric.stat](run, metric)  # type: ignore[arg-type]
    return STATS[metric.stat][0](run, metric)  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- relations

Values = dict[str, float]  # config -> value, for one side


@dataclass(frozen=True)
class Verdict:
    """Whether a relation holds (None: cannot be judged) and what was found."""

    holds: bool | None  # None: cannot be judged (a value is missing)
    detail: str


def _each(test: Callable[[float], bool], say: str) -> Callable[[Values, Sequence[str], dict], Verdict]:
    def rel(values: Values, configs: Sequence[str], spec: dict) -> Verdict:
        bad = [c for c in configs if not test(values[c], spec)]
        return Verdict(not bad, "all " + say.format(**spec) if not bad else
                       f"{', '.join(bad)} not {say.format(**spec)}")
    return rel


def _order(values: Values, configs: Sequence[str], spec: dict) -> Verdict:
    v = [values[c] for c in configs]
    inc = spec["order"] == "increasing"
    ok = all((b > a) if inc else (b < a) for a, b in zip(v, v[1:]))
    ours = sorted(configs, key=lambda c: values[c], reverse=not inc)
    return Verdict(ok, "order here: " + (" < " if inc else " > ").join(ours))


def _extreme(values: Values, configs: Sequence[str], spec: dict) -> Verdict:
    which = "least" if "least" in spec else "greatest"
    pick = (min if which == "least" else max)(configs, key=lambda c: values[c])
    return Verdict(pick == spec[which], f"{which} here: {pick}")


def _two(values: Values, configs: Sequence[str], spec: dict) -> Verdict:
    a, b = values[configs[0]], values[configs[1]]
    if "ratio_near" in spec:
        x, target, op = (a / b if b else math.inf), spec["ratio_near"], "/"
    else:
        x, target, op = a - b, spec["difference_near"], " - "
    ok = abs(x - target) <= spec["tol"]
    return Verdict(ok, f"{configs[0]}{op}{configs[1]} = {x:.3g} (thesis {target:g} +- {spec['tol']:g})")


def _within_pct(values: Values, configs: Sequence[str], spec: dict) -> Verdict:
    ref: dict = spec["within_pct_of"]
    off = {c: 100.0 * (values[c] - ref[c]) / ref[c] for c in configs}
    bad = [c for c in configs if abs(off[c]) > spec["pct"]]
    worst = max(configs, key=lambda c: abs(off[c]))
    return Verdict(not bad, f"worst {worst} {off[worst]:+.2f} %" + (f"; beyond {spec['pct']:g} %: {', '.join(bad)}"
                                                                    if bad else ""))


def _is(values: Values, configs: Sequence[str], spec: dict) -> Verdict:
    want = 1.0 if spec["is"] else 0.0
    bad = [c for c in configs if values[c] != want]
    return Verdict(not bad, "as stated" if not bad else f"not so for {', '.join(bad)}")


# relation name -> (function of one side's values, the keys its spec needs); every value is there
RELATIONS: dict[str, tuple[Callable[[Values, Sequence[str], dict], Verdict], tuple[str, ...]]] = {
    "is": (_is, ("is",)),
    "above": (_each(lambda v, s: v > s["above"], "above {above:g}"), ("above",)),
    "below": (_each(lambda v, s: v < s["below"], "below {below:g}"), ("below",)),
    "near": (_each(lambda v, s: abs(v - s["near"]) <= s["tol"], "within {near:g} +- {tol:g}"), ("near", "tol")),
    "order": (_order, ("order",)),
    "least": (_extreme, ("least",)),
    "greatest": (_extreme, ("greatest",)),
    "ratio_near": (_two, ("ratio_near", "tol")),
    "difference_near": (_two, ("difference_near", "tol")),
    "within_pct_of": (_within_pct, ("within_pct_of", "pct")),
}


def relation_kind(spec: Mapping[str, Any]) -> str | None:
    """Return the kind of relation ``spec`` states (a key of :data:`RELATIONS`), or None."""
    return next((k for k in RELATIONS if k in spec), None)


def judge(claim: Claim, values: Values) -> Verdict:
    """Does ``claim`` hold for one side's values (config -> metric value)?"""
    missing = [c for c in claim.configs if not math.isfinite(values.get(c, math.nan))]
    if missing:
        # the run gave no value (the car lost control in the window, or a window event never
        # came): the claim fails, since the thesis's car gave that value and ours did not
        return Verdict(False, f"no value for {', '.join(missing)}")
    kind = relation_kind(claim.relation)
    return RELATIONS[kind][0](values, claim.configs, claim.relation)


def thesis_says(claim: Claim) -> str:
    """The relation in a few words ("below 100", "ytdc > svc > passive", "loses control")."""
    r = claim.relation
    kind = relation_kind(r)
    unit = f" {claim.metric.unit}" if claim.metric.unit else ""
    if kind == "is":
        if claim.metric.stat == "lost_control":
            return "loses control" if r["is"] else "keeps control"
        return "yes" if r["is"] else "no"
    if kind in ("above", "below"):
        return f"{kind} {r[kind]:g}{unit}"
    if kind == "near":
        return f"{r['near']:g} +- {r['tol']:g}{unit}"
    if kind == "order":
        return (" < " if r["order"] == "increasing" else " > ").join(claim.configs)
    if kind in ("least", "greatest"):
        return f"{r[kind]} {kind}"
    if kind == "ratio_near":
        return f"{claim.configs[0]}/{claim.configs[1]} = {r['ratio_near']:g} +- {r['tol']:g}"
    if kind == "difference_near":
        return f"{claim.configs[0]} - {claim.configs[1]} = {r['difference_near']:g} +- {r['tol']:g}{unit}"
    if kind == "within_pct_of":
        return f"within {r['pct']:g} % of " + ", ".join(f"{c} {r['within_pct_of'][c]:g}" for c in claim.configs)
    return str(r)


# ----------------------------------------------------------------------------- loading

_CLAIM_KEYS = {"id", "section", "quote", "claim", "maneuver", "session", "configs", "metric", "holds", "sides",
               "note", "diagnosis"}
_METRIC_KEYS = {"stat", "signal", "from", "to"}


def _claim(d: Any, file: str, i: int, seen: set[str]) -> Claim:
    where = f"claims[{i}]"
    if not isinstance(d, dict):
        raise ConfigError(file, where, "each claim must be a mapping")
    extra = set(d) - _CLAIM_KEYS
    if extra:
        raise ConfigError(file, f"{where}.{sorted(extra)[0]}", f"unknown field; known: {', '.join(sorted(_CLAIM_KEYS))}")
    for k in ("id", "section", "quote", "claim", "configs", "metric", "holds"):
        if k not in d:
            raise ConfigError(file, f"{where}.{k}", "missing")
    cid = str(d["id"])
    where = f"claims[{cid}]"
    if cid in seen:
        raise ConfigError(file, f"{where}.id", "duplicate id")
    seen.add(cid)
    if ("maneuver" in d) == ("session" in d):
        raise ConfigError(file, where, "give exactly one of maneuver or session")
    run = str(d.get("maneuver") or d.get("session"))
    if "maneuver" in d and run not in MANEUVERS:
        raise ConfigError(file, f"{where}.maneuver", f"unknown maneuver {run!r}; known: {', '.join(MANEUVERS)}")
    if "session" in d and run not in SESSIONS:
        raise ConfigError(file, f"{where}.session", f"unknown session {run!r}; known: {', '.join(SESSIONS)}")
    configs = d["configs"]
    if not isinstance(configs, list) or not configs:
        raise ConfigError(file, f"{where}.configs", "must be a non-empty list")
    for c in configs:
        if c not in CONFIG_KEYS:
            raise ConfigError(file, f"{where}.configs", f"unknown configuration {c!r}; known: {', '.join(CONFIG_KEYS)}")
    sides: tuple[str, ...] = (SESSION_SIDE,) if "session" in d else tuple(d.get("sides", SIDES))
    if "session" not in d and (not sides or any(s not in SIDES for s in sides)):
        raise ConfigError(file, f"{where}.sides", "must list left and/or right")
    md = d["metric"]
    if not isinstance(md, dict) or "stat" not in md:
        raise ConfigError(file, f"{where}.metric", "must be a mapping with stat")
    if set(md) - _METRIC_KEYS:
        raise ConfigError(file, f"{where}.metric.{sorted(set(md) - _METRIC_KEYS)[0]}", "unknown field")
    stat = md["stat"]
    session = "session" in d
    known = SESSION_STATS if session else STATS
    if stat not in known:
        raise ConfigError(file, f"{where}.metric.stat", f"unknown stat {stat!r} for a "
                          f"{'session' if session else 'maneuver'}; known: {', '.join(known)}")
    signal = md.get("signal", "")
    if not session and STATS[stat][1]:
        if signal not in SIGNALS:
            raise ConfigError(file, f"{where}.metric.signal", f"unknown signal {signal!r}; known: {', '.join(SIGNALS)}")
    elif signal:
        raise ConfigError(file, f"{where}.metric.signal", f"stat {stat} takes no signal")
    start = parse_time(md["from"], file, f"{where}.metric.from") if "from" in md else None
    end = parse_time(md["to"], file, f"{where}.metric.to") if "to" in md else None
    unit = STAT_UNITS[stat] if stat in STAT_UNITS else SIGNALS[signal].unit
    rel = d["holds"]
    if not isinstance(rel, dict) or relation_kind(rel) is None:
        raise ConfigError(file, f"{where}.holds", f"must be a mapping with one of: {', '.join(RELATIONS)}")
    kind = relation_kind(rel)
    for k in RELATIONS[kind][1]:
        if k not in rel:
            raise ConfigError(file, f"{where}.holds.{k}", "missing")
    if kind == "order" and rel["order"] not in ("increasing", "decreasing"):
        raise ConfigError(file, f"{where}.holds.order", "must be increasing or decreasing")
    if kind in ("least", "greatest") and rel[kind] not in configs:
        raise ConfigError(file, f"{where}.holds.{kind}", f"{rel[kind]!r} is not among the claim's configs")
    if kind in ("order", "least", "greatest") and len(configs) < 2:
        raise ConfigError(file, f"{where}.configs", f"{kind} needs at least two configurations")
    if kind in ("ratio_near", "difference_near") and len(configs) != 2:
        raise ConfigError(file, f"{where}.configs", f"{kind} needs exactly two configurations")
    if kind == "within_pct_of":
        ref = rel["within_pct_of"]
        if not isinstance(ref, dict) or any(c not in ref for c in configs):
            raise ConfigError(file, f"{where}.holds.within_pct_of", "must give a value for each configuration")
    if kind == "is" and stat not in ("lost_control",):
        raise ConfigError(file, f"{where}.holds.is", "is: applies to lost_control only")
    return Claim(id=cid, section=str(d["section"]), quote=" ".join(str(d["quote"]).split()),
                 claim=" ".join(str(d["claim"]).split()), run=run, configs=tuple(configs),
                 metric=Metric(stat=stat, signal=signal, start=start, end=end, unit=unit),
                 relation=dict(rel), sides=sides, note=" ".join(str(d.get("note", "")).split()),
                 diagnosis=" ".join(str(d.get("diagnosis", "")).split()))


def read_list(path: str | Path, key: str) -> tuple[str, list]:
    """(file name, the list under ``key``) of a YAML data file; a one-line error otherwise."""
    from dil_app.config.yaml_file import read_yaml

    p = Path(path)
    data = read_yaml(p)
    if not isinstance(data, dict) or not isinstance(data.get(key), list):
        raise ConfigError(str(p), key, f"the file must hold a list under {key}:")
    return str(p), data[key]


def load_claims(path: str | Path | None = None) -> list[Claim]:
    """Read and check a claims file (default ``tracks/claims.yaml``)."""
    file, items = read_list(path if path is not None else DEFAULT_CLAIMS, "claims")
    seen: set[str] = set()
    return [_claim(d, file, i, seen) for i, d in enumerate(items)]


# ----------------------------------------------------------------------------- scoring


@dataclass
class Score:
    """A claim's values and verdicts on each side."""

    claim: Claim
    values: dict[str, Values]  # side -> config -> value
    verdicts: dict[str, Verdict]  # side -> verdict
    reasons: dict[str, dict[str, str]] = field(default_factory=dict)  # side -> config -> why no value

    @property
    def holds(self) -> bool | None:
        """True if it holds on every side, False if it fails on one, None if it was not run / judged."""
        v = [x.holds for x in self.verdicts.values()]
        if any(h is False for h in v):
            return False
        if not v or any(h is None for h in v):
            return None
        return True

    @property
    def word(self) -> str:
        """The verdict in a word: ``holds``, ``FAILS`` or ``not run``."""
        return {True: "holds", False: "FAILS", None: "not run"}[self.holds]


Runs = Mapping[tuple[str, str], Any]  # (config, run name) -> Trace | laps | None


def score(claim: Claim, runs: Runs) -> Score:
    """Judge ``claim`` on ``runs`` (keys ``(config, "corner_exit_left")`` or ``(config, "autocross")``)."""
    values: dict[str, Values] = {}
    verdicts: dict[str, Verdict] = {}
    reasons: dict[str, dict[str, str]] = {}
    for side, name in zip(claim.sides, claim.run_names()):
        vals: Values = {}
        why: dict[str, str] = {}
        for c in claim.configs:
            run = runs.get((c, name))
            if run is None:
                vals[c] = math.nan
                why[c] = "not run"
                continue
            vals[c] = evaluate(claim.metric, run)
            if not math.isfinite(vals[c]) and isinstance(run, Trace):
                why[c] = "lost control" if math.isfinite(run.lost_at) else "no value"
        values[side], reasons[side] = vals, why
        verdicts[side] = judge(claim, vals) if not any(r == "not run" for r in why.values()) else \
            Verdict(None, "not run")
    return Score(claim, values, verdicts, reasons)


def score_all(claims: Sequence[Claim], runs: Runs) -> list[Score]:
    """Score every claim of ``claims`` on ``runs``."""
    return [score(c, runs) for c in claims]


def tally(scores: Sequence[Score]) -> tuple[int, int, int]:
    """(held, judged, not run)."""
    held = sum(1 for s in scores if s.holds is True)
    judged = sum(1 for s in scores if s.holds is not None)
    return held, judged, len(scores) - judged


def _fmt(v: float, unit: str) -> str:
    if not math.isfinite(v):
        return "-"
    if unit == "" and float(v).is_integer():
        return f"{v:.0f}"
    return f"{v:.2f}" if abs(v) >= 10.0 else f"{v:.3g}"


def ours(s: Score) -> str:
    """Our values, per side and configuration, in a few words."""
    parts = []
    u = s.claim.metric.unit
    for side, vals in s.values.items():
        cells = []
        for c, v in vals.items():
            if s.claim.metric.stat == "lost_control":
                cell = "lost" if v == 1.0 else "kept" if v == 0.0 else "-"
            else:
                cell = _fmt(v, u)
                if not math.isfinite(v) and s.reasons.get(side, {}).get(c):
                    cell = s.reasons[side][c]
            cells.append(f"{c} {cell}")
        parts.append((f"{side[0].upper()}: " if side != SESSION_SIDE else "") + ", ".join(cells))
    return "; ".join(parts)


def rows(scores: Sequence[Score]) -> tuple[list[str], list[list[str]]]:
    """The scorecard as a table: one row per claim."""
    headers = ["claim", "section", "thesis", "ours", "verdict", "why it fails (measured)"]
    out = []
    for s in scores:
        detail = "; ".join(f"{k[0].upper() if k != SESSION_SIDE else ''}{': ' if k != SESSION_SIDE else ''}{v.detail}"
                           for k, v in s.verdicts.items())
        out.append([f"{s.claim.id}: {s.claim.claim}", s.claim.section, thesis_says(s.claim),
                    ours(s) + (f" ({detail})" if detail else ""), s.word,
                    s.claim.diagnosis if s.holds is False else ""])
    return headers, out


def format_scorecard(scores: Sequence[Score]) -> str:
    """The scorecard as text; the last line is ``claims held: N of M``."""
    lines = []
    for s in scores:
        lines.append(f"[{s.word:>7s}] {s.claim.id} ({s.claim.section}): {s.claim.claim}")
        lines.append(f"          thesis {thesis_says(s.claim)}; ours {ours(s)}  [{s.claim.metric.describe()}]")
        details = [f"{'' if side == SESSION_SIDE else side + ': '}{v.detail}" for side, v in s.verdicts.items()
                   if v.detail and v.holds is False]
        if details:
            lines.append(f"          {'; '.join(details)}")
        if s.holds is False and s.claim.diagnosis:
            lines.append(f"          why (measured): {s.claim.diagnosis}")
    held, judged, skipped = tally(scores)
    lines.append("")
    lines.append(f"claims held: {held} of {judged}" + (f" ({skipped} more not run)" if skipped else ""))
    return "\n".join(lines)


def scores_json(scores: Sequence[Score]) -> list[dict]:
    """The scorecard as plain data (for scorecard.json / tornado.json): no value is nan."""
    def num(v: float) -> float | None:
        return float(v) if math.isfinite(v) else None

    return [{"id": s.claim.id, "section": s.claim.section, "claim": s.claim.claim, "quote": s.claim.quote,
             "thesis": thesis_says(s.claim), "verdict": s.word,
             "values": {side: {c: num(v) for c, v in vals.items()} for side, vals in s.values.items()},
             "details": {side: v.detail for side, v in s.verdicts.items()},
             "diagnosis": s.claim.diagnosis if s.holds is False else ""} for s in scores]
