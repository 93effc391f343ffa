"""``dil validate``: run what the claims need, score them, and the sensitivity (tornado) of each.

The runs are the study's (:mod:`dil_app.analysis.study`: same configurations, maneuvers and
process pool); only the maneuvers and configurations the claims name are run, and the
autocross sessions only when asked (they take minutes, the maneuvers seconds).

The tornado (:func:`tornado`) reruns the scorecard with one guessed parameter at a time set to
the low and to the high end of its plausible range (``tracks/sensitivity.yaml``, each range
with its source), and reports for every claim its first configuration's value at each end
and whether the verdict flips: which guess each claim depends on, measured.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dil_app import shipped
from dil_app.analysis import claims as C
from dil_app.analysis import study as S
from dil_app.errors import ConfigError

DEFAULT_SENSITIVITY = shipped.folder("tracks") / "sensitivity.yaml"


def plan_for(claims: Sequence[C.Claim], sessions: bool = False, laps: int | None = None,
             overrides: tuple = (), repeats: int = 1) -> S.StudyPlan:
    """The study plan that runs every maneuver and configuration ``claims`` need."""
    man = [c for c in claims if not c.is_session]
    ses = [c for c in claims if c.is_session] if sessions else []
    maneuvers = tuple(m for m in S.MANEUVERS if any(c.run == m for c in man))
    sides = tuple(s for s in S.SIDES if any(s in c.sides for c in man))
    mconf = tuple(k for k in S.CONFIGS if any(k in c.configs for c in man))
    sconf = tuple(k for k in S.SESSION_CONFIGS if any(k in c.configs for c in ses))
    return S.StudyPlan(maneuvers=maneuvers, sides=sides or S.SIDES, maneuver_configs=mconf,
                       session_configs=sconf, laps=laps, overrides=overrides, repeats=repeats)


def runs_of(res: S.StudyResult) -> dict[tuple[str, str], Any]:
    """The study's results as the scorer reads them: traces of maneuvers, lap lists of sessions."""
    out: dict[tuple[str, str], Any] = {}
    for (config, name), run in res.maneuvers.items():
        if run.error or run.result is None or len(run.result.rows) < 2:
            continue
        out[(config, name)] = C.trace_of(run.result)
    for config, run in res.sessions.items():
        if not run.error and run.laps:
            out[(config, C.SESSIONS[0])] = run.laps
    return out


def scorecard(res: S.StudyResult, claims: Sequence[C.Claim]) -> list[C.Score]:
    """Score ``claims`` on a study's results."""
    return C.score_all(claims, runs_of(res))


def check_overrides(plan: S.StudyPlan) -> None:
    """Build each configuration's car and ECU with the plan's overrides once, so that a bad
    ``--set`` is one error before anything runs (not one failed run per job)."""
    if not plan.overrides:
        return
    from dil_app.driver.maneuver_driver import DRIVER_DEFAULTS

    for p, _v, _only in plan.overrides:
        if p.startswith("driver.") and p[len("driver."):] not in DRIVER_DEFAULTS:
            raise ConfigError("--set", p, f"unknown maneuver-driver setting; known: {', '.join(DRIVER_DEFAULTS)}")
    S.autopilot_params(tuple((p, v) for p, v, _only in plan.overrides))  # a bad autopilot. setting
    for key in dict.fromkeys((*plan.maneuver_configs, *plan.session_configs)):
        over = plan.overrides_for(key)
        car = S.car_for(S.CONFIGS[key], over)
        getattr(S.coupling_for(S.CONFIGS[key], car, over), "close", lambda: None)()


def run_validation(claims: Sequence[C.Claim], *, sessions: bool = False, laps: int | None = None,
                   workers: int | None = None, overrides: tuple = (), repeats: int = 1,
                   say: Callable[[str], None] | None = print) -> tuple[list[C.Score], S.StudyResult]:
    """Run the study ``claims`` need and score them; return the scores and the study."""
    plan = plan_for(claims, sessions, laps, overrides, repeats).validate()
    check_overrides(plan)
    res = S.run_study(plan, workers=workers, say=say)
    return scorecard(res, claims), res


# ----------------------------------------------------------------------------- sensitivity


@dataclass(frozen=True)
class Guess:
    """A parameter we estimated, with its plausible range and why."""

    path: str  # vehicle-file path (``coupling.hydraulic_lag``) or ``ecu.`` calibration path
    low: Any
    high: Any
    shipped: Any
    why: str
    vehicles: tuple[str, ...] = ()  # the vehicle files it belongs to (empty: all)

    def overrides(self, value: Any) -> tuple[tuple[str, Any, tuple[str, ...]], ...]:
        """Return the plan overrides that set this guess to ``value``."""
        return ((self.path, value, self.vehicles),)


def load_sensitivity(path: str | Path | None = None) -> list[Guess]:
    """Read and check the guessed parameters' ranges (default ``tracks/sensitivity.yaml``)."""
    file, items = C.read_list(path if path is not None else DEFAULT_SENSITIVITY, "guesses")
    out = []
    for i, d in enumerate(items):
        where = f"guesses[{i}]"
        if not isinstance(d, dict):
            raise ConfigError(file, where, "each guess must be a mapping")
        for k in ("path", "low", "high", "shipped", "why"):
            if k not in d:
                raise ConfigError(file, f"{where}.{k}", "missing")
        vehicles = d.get("vehicles", [])
        if not isinstance(vehicles, list) or any(v not in {c.vehicle for c in S.CONFIGS.values()} for v in vehicles):
            raise ConfigError(file, f"{where}.vehicles", "must list shipped vehicle names (fs_racecar, ...)")
        num = all(isinstance(d[k], (int, float)) and not isinstance(d[k], bool) for k in ("low", "high", "shipped"))
        if num and not (d["low"] <= d["shipped"] <= d["high"]):
            raise ConfigError(file, f"{where}.shipped", f"{d['shipped']} is outside its range [{d['low']}, {d['high']}]")
        out.append(Guess(path=str(d["path"]), low=d["low"], high=d["high"], shipped=d["shipped"],
                         why=" ".join(str(d["why"]).split()), vehicles=tuple(vehicles)))
    return out


def primary(score: C.Score) -> float:
    """A claim's one number for the tornado: its first configuration's value, on its first side."""
    side = next(iter(score.values))
    return score.values[side].get(score.claim.configs[0], math.nan)


@dataclass
class TornadoRow:
    """The scorecard with one guess at the low and at the high end of its range."""

    guess: Guess
    low: list[C.Score]
    high: list[C.Score]


def tornado(claims: Sequence[C.Claim], guesses: Sequence[Guess], *, workers: int | None = None,
            say: Callable[[str], None] | None = print) -> tuple[list[C.Score], list[TornadoRow]]:
    """The scorecard as shipped, then with each guess at the low and the high end of its range."""
    base, _ = run_validation(claims, workers=workers, say=None)
    h, n, _ = C.tally(base)
    if say:
        say(f"tornado: as shipped {h} of {n} claims hold; {len(guesses)} guesses x 2 ends to run")
    out = []
    for g in guesses:
        lo, _ = run_validation(claims, workers=workers, overrides=g.overrides(g.low), say=None)
        hi, _ = run_validation(claims, workers=workers, overrides=g.overrides(g.high), say=None)
        out.append(TornadoRow(g, lo, hi))
        if say:
            say(f"  {g.path:34s} {g.low!s:>8} -> {C.tally(lo)[0]:2d} held | {g.high!s:>8} -> {C.tally(hi)[0]:2d} held")
    return base, out


def _flips(base: Sequence[C.Score], other: Sequence[C.Score]) -> list[str]:
    return [f"{b.claim.id} {b.word}->{o.word}" for b, o in zip(base, other) if b.holds != o.holds]


def tornado_rows(base: Sequence[C.Score], rows: Sequence[TornadoRow]) -> tuple[list[str], list[list[Any]]]:
    """One row per guess: claims held at each end, and the claims whose verdict flips."""
    headers = ["guess", "range (shipped)", "held low / shipped / high", "flips at low", "flips at high"]
    h0 = C.tally(base)[0]
    out = []
    for r in rows:
        out.append([r.guess.path, f"{r.guess.low} .. {r.guess.high} ({r.guess.shipped})",
                    f"{C.tally(r.low)[0]} / {h0} / {C.tally(r.high)[0]}",
                    ", ".join(_flips(base, r.low)) or "-", ", ".join(_flips(base, r.high)) or "-"])
    return headers, out


def tornado_detail(base: Sequence[C.Score], rows: Sequence[TornadoRow]) -> tuple[list[str], list[list[Any]]]:
    """One row per (claim, guess): the claim's primary value at each end, and the swing."""
    headers = ["claim", "guess", "low end", "shipped", "high end", "swing"]
    out = []
    for i, b in enumerate(base):
        v0 = primary(b)
        for r in rows:
            lo, hi = primary(r.low[i]), primary(r.high[i])
            swing = abs(hi - lo) if math.isfinite(lo) and math.isfinite(hi) else math.nan
            out.append([b.claim.id, r.guess.path, lo, v0, hi, swing])
    out.sort(key=lambda x: (x[0], -(x[5] if math.isfinite(x[5]) else -1.0)))
    return headers, out


def format_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """Return ``rows`` under ``headers`` as a text table (floats to 4 significant digits)."""
    def cell(v: Any) -> str:
        if isinstance(v, float):
            return "-" if not math.isfinite(v) else f"{v:.4g}"
        return str(v)

    cells = [[cell(v) for v in r] for r in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(headers)]
    line = "  ".join(h.ljust(w) for h, w in zip(headers, widths))
    return "\n".join([line, "-" * len(line)] + ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in cells])


# ----------------------------------------------------------------------------- coupling authority

# the window each maneuver's claims read (tracks/claims.yaml): event, length [s]
WINDOWS = {"corner_exit": ("exit", 3.0), "lane_change": ("sine", 3.0), "step_steer": ("step", 4.0)}
AUTHORITY_COMMANDS = (0.0, 30.0, 100.0, 300.0, 1000.0, 5000.0)  # [MBengt] 0 = open ... 5000 = the maximum (3.7)


def authority(maneuvers: Sequence[str] = ("corner_exit_left", "lane_change_left", "step_steer_left"),
              commands: Sequence[float] = AUTHORITY_COMMANDS, vehicle: str = "fs_racecar",
              overrides: tuple = ()) -> tuple[list[str], list[list[Any]]]:
    """What a fixed Haldex command does to the car in each maneuver: the range of command over
    which a controller can change the handling at all (the rest is open or locked alike)."""
    import numpy as np

    from dil_app.config.maneuver_file import load_maneuver
    from dil_app.driver.maneuver_driver import run_maneuver
    from dil_app.vehicle import layout as L
    from dil_app.vehicle.coupling_source import FixedCoupling

    cfg = next(c for c in S.CONFIGS.values() if c.vehicle == vehicle and c.controller)
    plan = S.StudyPlan(overrides=overrides)
    over = plan.overrides_for(cfg.key)
    car = S.car_for(cfg, over)
    driver = {p[len("driver."):]: v for p, v in over if p.startswith("driver.")}
    headers = ["maneuver", "command [MBengt]", "result", "peak |beta| [rad]", "peak |yaw rate| [rad/s]",
               "mean |coupling torque| [N m]", "front share of axle torque", "mean speed [km/h]"]
    out = []
    for name in maneuvers:
        m = load_maneuver(name)
        ev, length = WINDOWS[name.rsplit("_", 1)[0]]
        for cc in commands:
            r = run_maneuver(car, m, FixedCoupling(cc), driver=driver)
            R = r.rows
            t0 = r.event_times.get(ev, math.nan)
            sel = (R[:, L.O_TIME] >= t0) & (R[:, L.O_TIME] <= t0 + length)
            if not sel.any():
                out.append([name, cc, r.status] + [math.nan] * 5)
                continue
            tf, tr = R[sel, L.O_AXLE_TORQUE_F], R[sel, L.O_AXLE_TORQUE_R]
            tot = float(np.sum(np.abs(tf) + np.abs(tr)))
            out.append([name, cc, r.status, float(np.abs(R[sel, L.O_BETA]).max()),
                        float(np.abs(R[sel, L.O_YAW_RATE]).max()), float(np.abs(R[sel, L.O_CPL_TORQUE]).mean()),
                        float(np.sum(np.abs(tf)) / tot) if tot > 0 else math.nan,
                        float(R[sel, L.O_SPEED].mean() * 3.6)])
    return headers, out


def tornado_grid(base: Sequence[C.Score], rows: Sequence[TornadoRow]) -> tuple[list[str], list[list[str]]]:
    """Claims x guesses: the verdict at the low and the high end ("h" holds, "F" fails, "-" not
    judged), upper-case where it differs from the shipped verdict."""
    def mark(s: C.Score, b: C.Score) -> str:
        ch = {True: "h", False: "f", None: "-"}[s.holds]
        return ch.upper() if s.holds != b.holds else ch

    headers = ["claim", "shipped", *[r.guess.path for r in rows]]
    out = []
    for i, b in enumerate(base):
        out.append([b.claim.id, b.word, *[f"{mark(r.low[i], b)}/{mark(r.high[i], b)}" for r in rows]])
    return headers, out


def write_tornado_report(base: Sequence[C.Score], rows: Sequence[TornadoRow], out: str | Path) -> Path:
    """HTML report of a tornado: the shipped scorecard, the flips per guess, the claim x guess grid."""
    import numpy as np

    from dil_app.analysis.report import Report, figure

    rep = Report(out, "dil validate --tornado: which guessed parameter moves which claim")
    held, judged, _ = C.tally(base)
    rep.text(f"As shipped {held} of {judged} claims hold. Each guessed parameter of tracks/sensitivity.yaml "
             "was set to the low and to the high end of its plausible range, one at a time, and the "
             "claims scored again.")
    h, r = tornado_rows(base, rows)
    rep.section("Claims held at each end, and the verdicts that flip")
    rep.table(h, r)
    rep.section("The guesses and their ranges")
    rep.table(["guess", "vehicles", "low", "shipped", "high", "why"],
              [[t.guess.path, ", ".join(t.guess.vehicles) or "all", t.guess.low, t.guess.shipped, t.guess.high,
                t.guess.why] for t in rows])
    gh, grid = tornado_grid(base, rows)
    flips = np.array([[sum(ch.isupper() for ch in cell) for cell in g[2:]] for g in grid], float)
    fig, ax = figure(max(6.0, 0.55 * len(rows) + 3.0), max(4.0, 0.24 * len(grid) + 1.5))
    ax.imshow(flips, cmap="Reds", vmin=0, vmax=2, aspect="auto")
    ax.set_yticks(range(len(grid)), [f"{g[0]} ({g[1]})" for g in grid], fontsize=7)
    ax.set_xticks(range(len(rows)), [t.guess.path for t in rows], rotation=60, ha="right", fontsize=7)
    ax.grid(False)
    for i, g in enumerate(grid):
        for j, cell in enumerate(g[2:]):
            ax.text(j, i, cell, ha="center", va="center", fontsize=6)
    ax.set_title("verdict at low / high end (upper case: differs from shipped)", fontsize=9)
    rep.plot(fig, "tornado_grid", "Claims x guesses: h holds, f fails, upper case where the verdict flips")
    rep.section("Claim x guess, verdicts at the low / high end")
    rep.table(gh, grid)
    hd, rd = tornado_detail(base, rows)
    rep.section("Every claim's value at each end")
    rep.table(hd, rd, "The claim's first configuration on its first side")
    return rep.write()
