"""Parameter sweeps (``dil sweep FILE``): many runs of the car with parameters drawn or gridded.

After the thesis's CarMaker script (appendix C.1.2-C.1.3): 600 autocross runs with the body
mass drawn from N(207 kg, 25 kg), the driver re-learning the course each time, lap time and
the driver's learned lateral acceleration logged.

The sweep file (YAML)::

    name: mass sensitivity
    vehicle: fs_racecar          # base vehicle (path or shipped name)
    controller: null             # an ECU controller in the loop (svc, ytdc, ...) or null:
    coupling: 0.0                #   then this fixed Haldex command [MBengt]
    estimator: oracle            # slip-velocity estimator of the ECU (net | oracle)
    run:                         # what one run is: exactly one of
      session: {course: autocross_2007, laps: 30}   # an autopilot learning session, or
      # maneuver: step_steer_left                   # one scripted maneuver (thesis 4.3)
    parameters:                  # path in the vehicle file, or ecu.<section>.<field> in
      body.mass: {normal: {mean: 207.0, sd: 25.0}}  # vehicles/ecu/controllers.yaml
      tires.scaling.LMUY: {uniform: {low: 0.9, high: 1.1}}
      ecu.svc.gain: {list: [1000, 2500, 4000]}      # run i takes values[i % n]
      suspension.front.wheel_rate: {grid: [18000, 20700]}  # or {grid: {start, stop, num}}
    grid:                        # a grid over several parameters at once (same as a grid each)
      body.mass: [180, 207, 234]
    samples: 600                 # number of runs (default: the grid's size)
    seed: 207
    out: runs/sweeps/mass_sensitivity.csv   # default runs/sweeps/<file stem>.csv
    report: {x: body.mass, y: [best_lap, learned_ay]}   # scatter + fitted slope PNG

Design: all ``grid`` parameters form one full-factorial grid (declaration order, the last
varying fastest); run ``i`` takes grid point ``i % G``, list values ``values[i % n]``, and each
random parameter one draw from its own generator
``np.random.default_rng(SeedSequence([seed, i, crc32(path)]))``. A run's parameters therefore
depend only on the sweep seed, its index and the parameter's path: not on the process, the
order runs execute in, the number of samples or the other parameters. The simulation is
deterministic; the ECU's sensor-noise seed of run ``i`` (the ``seed`` column) is
``SeedSequence([seed, i]).generate_state(1)[0]``.

Reports of a session run: ``best_lap`` [s] (best valid lap incl. cone penalties),
``laps_to_best`` (its lap number), ``first_lap`` [s], ``valid_laps``, ``learned_ay`` [m/s^2]
and ``peak_ay`` [m/s^2]. ``learned_ay`` is our counterpart of CarMaker's
``Driver.Learn.ayMax``: the lateral acceleration the autopilot has learned to ask for in
the corners after the last lap, i.e. the mean over the course's corner bins (10 m bins
holding line curvature above 1/50 m) of believed grip fraction x the driver's grip estimate
from the tire file (``pilot.grip * pilot.grip_estimate``). ``peak_ay`` is the largest
measured |ay| on the best lap. A maneuver run reports its chapter 5 figures.

A run whose vehicle is invalid (a drawn value out of a field's range), whose model diverges,
which finds no valid lap, or which does not complete its maneuver is a row with status
``failed: <reason>``; the sweep goes on. The table (CSV) gets one row per run as it
arrives; on a restart the runs already in it are skipped (its ``.sweep.json`` side file
says which sweep wrote it); once every run is in, the table is rewritten sorted by index,
so the local pool and a Dask cluster give identical tables except ``wall_s`` and ``worker``.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import hashlib
import json
import math
import os
import socket
import time
import typing
import zlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dil_app import shipped
from dil_app.errors import ConfigError, DilError, WorkerLost

SESSION_COLUMNS = ("best_lap", "laps_to_best", "first_lap", "valid_laps", "learned_ay", "peak_ay")
MANEUVER_COLUMNS = ("outcome", "peak_beta", "peak_beta_rate", "yaw_rate_rise_time", "yaw_rate_overshoot",
                    "peak_ay", "settled_ay", "lateral_deviation", "lost_control")
UNITS = {"best_lap": "s", "first_lap": "s", "learned_ay": "m/s^2", "peak_ay": "m/s^2", "laps_to_best": "lap",
         "peak_beta": "rad", "peak_beta_rate": "rad/s", "yaw_rate_rise_time": "s", "yaw_rate_overshoot": "%",
         "settled_ay": "m/s^2", "lateral_deviation": "m", "valid_laps": "laps"}
CORNER_CURVATURE = 1.0 / 50.0  # [1/m] a learning bin with more line curvature than this is a corner


# ----------------------------------------------------------------------------- the file


@dataclass(frozen=True)
class Param:
    """One swept parameter: its path and distribution."""

    path: str  # body.mass, tires.scaling.LMUY, ecu.svc.gain
    dist: str  # normal | uniform | list | grid
    args: tuple[float, ...]  # (mean, sd) | (low, high) | values
    unit: str = ""

    @property
    def random(self) -> bool:
        """Whether the parameter is drawn at random (normal or uniform), not from a list or grid."""
        return self.dist in ("normal", "uniform")

    def central(self) -> float:
        """A representative value, used to validate the path before any run."""
        if self.dist == "normal":
            return self.args[0]
        if self.dist == "uniform":
            return 0.5 * (self.args[0] + self.args[1])
        return self.args[0]


@dataclass(frozen=True)
class Sweep:
    """A parameter sweep file, checked and resolved."""

    file: str
    name: str
    vehicle: str  # resolved path
    controller: str | None
    estimator: str
    coupling: float
    kind: str  # session | maneuver
    course: str | None  # resolved path (session)
    laps: int
    maneuver: str | None  # resolved path (maneuver)
    params: tuple[Param, ...]
    samples: int
    seed: int
    out: str
    report_x: str | None
    report_y: tuple[str, ...]

    @property
    def metrics(self) -> tuple[str, ...]:
        """The metric columns of the sweep's kind (session or maneuver)."""
        return SESSION_COLUMNS if self.kind == "session" else MANEUVER_COLUMNS

    @property
    def columns(self) -> tuple[str, ...]:
        """The results table's columns."""
        return ("index", "seed", *(p.path for p in self.params), "status", *self.metrics, "wall_s", "worker")

    def identity(self) -> str:
        """What makes two sweeps' runs the same (everything but the sample count and output)."""
        d = dataclasses.asdict(self)
        for k in ("samples", "out", "file", "report_x", "report_y", "name"):
            d.pop(k)
        for k in ("vehicle", "course"):  # the same sweep in another checkout or an installed package is the same
            if d[k]:
                d[k] = shipped.relative(d[k]) if shipped.is_shipped(d[k]) else d[k]
        return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:16]

    def with_samples(self, n: int) -> Sweep:
        """Return the sweep with ``n`` samples; DilError if ``n`` < 1."""
        if n < 1:
            raise DilError(f"--samples: must be at least 1, got {n}")
        return dataclasses.replace(self, samples=int(n))


def load_sweep(path: str | Path, *, trust_plugins: bool = False) -> Sweep:
    """Read and check a sweep file: format, distributions and every parameter path (nothing runs).

    A ``controller: x.py:Cls`` plug-in is refused, before anything is imported, unless the
    user trusts the file (``trust_plugins``, ``dil sweep --trust-plugins``): a data file
    names built-in controllers only.

    Args:
        path: A sweep file, or the name of a shipped one (``tracks/sweeps/<name>.yaml``).
        trust_plugins: The user trusts the file to run the plug-in controller it names.

    Returns:
        The sweep, every parameter path checked against the vehicle or calibration schema.

    Raises:
        ConfigError: A bad file or field (read by :func:`dil_app.config.sweep_file.load_sweep_file`),
            a parameter that is no vehicle or calibration number, a metric that is not reported,
            or an untrusted plug-in controller.
    """
    from dil_app.config.controller_plugin import refuse_untrusted, trusted_controller
    from dil_app.config.sweep_file import load_sweep_file

    sf = load_sweep_file(path)
    file, stem = sf.path, Path(sf.path).stem
    # a data file names built-in controllers only; its plug-in runs only if the user trusts the file
    controller = trusted_controller(sf.controller) if trust_plugins else sf.controller
    refuse_untrusted(controller, file)
    run = sf.run
    kind = run.kind
    params = [Param(k, d.dist, d.args) for k, d in (sf.parameters or {}).items()]
    params += [Param(k, "grid", v.values) for k, v in (sf.grid or {}).items()]
    names = [q.path for q in params]
    metrics = SESSION_COLUMNS if kind == "session" else MANEUVER_COLUMNS
    rx = sf.report.x if sf.report.x is not None else names[0]
    ry = (sf.report.y.names if sf.report.y is not None
          else ("best_lap", "learned_ay") if kind == "session" else ("peak_beta", "peak_ay"))
    for y in ry:
        if y not in metrics or y in ("outcome", "lost_control"):
            raise ConfigError(file, "report.y", f"{y!r} is not a reported number; known: {', '.join(metrics)}")
    samples = sf.samples if sf.samples is not None else grid_size(params)
    sweep = Sweep(file=file, name=str(sf.name if sf.name is not None else stem), vehicle=sf.vehicle,
                  controller=controller, estimator=sf.estimator, coupling=sf.coupling, kind=kind,
                  course=run.session.course if run.session else None, laps=run.session.laps if run.session else 0,
                  maneuver=run.maneuver, params=tuple(params), samples=int(samples), seed=int(sf.seed),
                  out=str(sf.out or f"runs/sweeps/{stem}.csv"), report_x=rx, report_y=tuple(ry))
    return validate(sweep)


# ----------------------------------------------------------------------------- validation


def _field_unit(cls: type, parts: list[str]) -> tuple[str | None, str]:
    """Walk dataclass ``cls`` along ``parts``: (error or None, unit of the leaf)."""
    for i, name in enumerate(parts):
        if not dataclasses.is_dataclass(cls) or hasattr(cls, "from_config"):
            return None, ""  # a tagged union (coupling models): load_vehicle checks the rest
        fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
        if name not in fields:
            return f"unknown field {name!r} in {'.'.join(parts[:i]) or 'the file'}; known: {', '.join(fields)}", ""
        tp = typing.get_type_hints(cls)[name]
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if typing.get_origin(tp) in (typing.Union, getattr(__import__("types"), "UnionType", None)) and len(args) == 1:
            tp = args[0]
        if i == len(parts) - 1:
            if tp not in (float, int):
                return f"{'.'.join(parts)} is not a number field", ""
            return None, fields[name].metadata.get("unit", "")
        cls = tp
    return "empty path", ""


def validate(sweep: Sweep) -> Sweep:
    """Check every parameter path against the vehicle or calibration schema (nothing runs).

    The vehicle is loaded once with every parameter at its representative value (normal mean,
    uniform midpoint, first list or grid value); values drawn later that leave a field's range
    make failed runs, not a failed sweep.
    """
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.ecu.controllers import ControllerCalibration
    from dil_app.vehicle.params import VehicleParams

    out = []
    for q in sweep.params:
        parts = q.path.split(".")
        is_ecu = parts[0] == "ecu"
        if is_ecu and sweep.controller is None:
            raise ConfigError(sweep.file, f"parameters.{q.path}", "an ecu.* parameter needs a controller in the loop")
        err, unit = _field_unit(ControllerCalibration if is_ecu else VehicleParams, parts[1:] if is_ecu else parts)
        if err:
            what = "controller calibration" if is_ecu else "vehicle"
            raise ConfigError(sweep.file, f"parameters.{q.path}", f"not a {what} parameter: {err}")
        out.append(dataclasses.replace(q, unit=unit))
    sweep = dataclasses.replace(sweep, params=tuple(out))
    values = {q.path: q.central() for q in sweep.params}
    try:
        load_vehicle(sweep.vehicle, vehicle_overrides(values))
        if sweep.controller is not None:
            from dil_app.ecu.controllers import make_controller

            make_controller(sweep.controller, calibration(values))
    except ConfigError as e:
        raise ConfigError(sweep.file, f"parameters ({e.file}: {e.field})" if e.field else "vehicle",
                          e.message) from None
    if sweep.kind == "session":
        from dil_app.config.course_file import load_course

        load_course(sweep.course)
    else:
        from dil_app.config.maneuver_file import load_maneuver

        load_maneuver(sweep.maneuver)
    return sweep


def _nest(path: str, value: float) -> dict[str, Any]:
    d: Any = value
    for k in reversed(path.split(".")):
        d = {k: d}
    return d


def vehicle_overrides(values: dict[str, float]) -> dict[str, Any]:
    """Return the non-``ecu.`` dotted values as a nested vehicle-file override."""
    from dil_app.schema import deep_merge

    over: dict[str, Any] = {}
    for k, v in values.items():
        if not k.startswith("ecu."):
            over = deep_merge(over, _nest(k, v))
    return over


def calibration(values: dict[str, float]):
    """The controller calibration of ``vehicles/ecu/controllers.yaml`` with the ``ecu.*`` values merged in."""
    from dil_app.config.ecu_calibration import load_controller_calibration
    from dil_app.schema import deep_merge

    over: dict[str, Any] = {}
    for k, v in values.items():
        if k.startswith("ecu."):
            over = deep_merge(over, _nest(k[4:], v))
    return load_controller_calibration(overrides=over)


# ----------------------------------------------------------------------------- sampling


def grid_size(params: Iterable[Param]) -> int:
    """Return the number of points of the grid parameters' product (1 without any)."""
    return int(np.prod([len(q.args) for q in params if q.dist == "grid"] or [1]))


def run_seed(seed: int, index: int) -> int:
    """Return the seed of run ``index`` of a sweep seeded ``seed``."""
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


def sample(sweep: Sweep, index: int) -> dict[str, float]:
    """The parameter values of run ``index``: a function of the seed, the index and each path only."""
    grid = [q for q in sweep.params if q.dist == "grid"]
    g = index % grid_size(grid)
    point = {}
    for q in reversed(grid):  # the last grid parameter varies fastest
        g, k = divmod(g, len(q.args))
        point[q.path] = q.args[k]
    values = {}
    for q in sweep.params:
        if q.dist == "grid":
            values[q.path] = float(point[q.path])
        elif q.dist == "list":
            values[q.path] = float(q.args[index % len(q.args)])
        else:
            rng = np.random.default_rng(np.random.SeedSequence([sweep.seed, index, zlib.crc32(q.path.encode())]))
            a, b = q.args
            values[q.path] = float(rng.normal(a, b) if q.dist == "normal" else rng.uniform(a, b))
    return values


# ----------------------------------------------------------------------------- one run


@functools.lru_cache(maxsize=8)
def _course(path: str):
    from dil_app.config.course_file import load_course

    return load_course(path)


@functools.lru_cache(maxsize=8)
def _maneuver(path: str):
    from dil_app.config.maneuver_file import load_maneuver

    return load_maneuver(path)


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except Exception:  # noqa: BLE001 - not in a Dask worker
        return f"{socket.gethostname()}:{os.getpid()}"


def _coupling(sweep: Sweep, car, values: dict[str, float], seed: int):
    from dil_app.vehicle.coupling_source import FixedCoupling

    if sweep.controller is None:
        return FixedCoupling(sweep.coupling)
    from dil_app.config.ecu_calibration import load_ecu
    from dil_app.ecu.ecu import EcuConfig

    # the ECU with this run's controller calibration (the ecu.* parameters)
    return load_ecu(car, EcuConfig(controller=sweep.controller, estimator=sweep.estimator, seed=seed),
                    controllers=calibration(values))


def learned_ay(pilot) -> float:
    """Mean believed lateral acceleration [m/s^2] over the corner bins (see the module docstring)."""
    p = pilot.params
    bins = np.minimum((pilot.grid / p.bin_length).astype(int), pilot.nbins - 1)
    corner = np.zeros(pilot.nbins, bool)
    np.logical_or.at(corner, bins, np.abs(pilot.kappa) > CORNER_CURVATURE)
    sel = corner if corner.any() else np.ones(pilot.nbins, bool)
    return float(np.mean(pilot.grip[sel]) * pilot.grip_estimate)


def _session(sweep: Sweep, car, source) -> tuple[str, dict[str, Any]]:
    from dil_app.runtime.session import best_lap, learning_session
    from dil_app.vehicle import layout as L

    peak: dict[int, float] = {}

    def on_lap(lap) -> None:  # keep the lap's peak |ay|, drop its time series
        if lap.outputs is not None and len(lap.outputs):
            peak[lap.number] = float(np.abs(lap.outputs[:, L.O_AY]).max())
        lap.outputs = None
        lap.ecu = None

    laps, pilot = learning_session(car, _course(sweep.course), sweep.laps, source, on_lap=on_lap, record=True)
    best = best_lap(laps)
    m = {"first_lap": laps[0].total if laps[0].finished else math.nan,
         "valid_laps": sum(1 for x in laps if x.finished and x.valid), "learned_ay": learned_ay(pilot)}
    if best is None:
        last = laps[-1]
        return f"failed: no valid lap in {len(laps)} (last lap: {last.reason})", m
    m.update(best_lap=best.total, laps_to_best=best.number, peak_ay=peak.get(best.number, math.nan))
    return "ok", m


def _maneuver_run(sweep: Sweep, car, source) -> tuple[str, dict[str, Any]]:
    from dil_app.driver.maneuver_driver import run_maneuver

    r = run_maneuver(car, _maneuver(sweep.maneuver), source)
    m: dict[str, Any] = {"outcome": r.status}
    f = r.figures
    if f is not None:
        m.update({k: getattr(f, k) for k in MANEUVER_COLUMNS if hasattr(f, k)})
        m["lost_control"] = bool(f.lost.lost)
    if r.completed:
        return "ok", m
    return f"failed: {r.status}" + (f" ({r.message})" if r.message else ""), m


def run_one(sweep: Sweep, index: int) -> dict[str, Any]:
    """Run ``index`` of ``sweep``; never raises: a failure is a row with its reason."""
    t0 = time.perf_counter()
    values = sample(sweep, index)
    seed = run_seed(sweep.seed, index)
    row: dict[str, Any] = {"index": index, "seed": seed, **values}
    source = None
    try:
        from dil_app.config.vehicle_file import load_vehicle
        from dil_app.vehicle.pack import Car

        car = Car.from_vehicle(load_vehicle(sweep.vehicle, vehicle_overrides(values)))
        source = _coupling(sweep, car, values, seed)
        status, m = (_session if sweep.kind == "session" else _maneuver_run)(sweep, car, source)
        row.update(m)
    except Exception as e:  # noqa: BLE001 - any failure of one run is that run's result
        status = f"failed: {type(e).__name__}: {e}"
    finally:
        if source is not None:
            getattr(source, "close", lambda: None)()
    row["status"] = " ".join(status.split())
    row["wall_s"] = round(time.perf_counter() - t0, 3)
    row["worker"] = _worker_name()
    return row


# ----------------------------------------------------------------------------- the table


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return "" if math.isnan(v) else repr(float(v))
    return str(v)


def read_table(path: str | Path) -> tuple[list[str], list[dict[str, str]]]:
    """Header and complete rows of a results table (a torn last line is dropped)."""
    p = Path(path)
    if not p.exists() or p.stat().st_size == 0:
        return [], []
    with p.open(newline="", encoding="utf-8") as f:
        text = f.read()
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines = lines[:-1]  # torn by an interruption mid-write
    reader = csv.reader(lines)
    header = next(reader, [])
    rows, seen = [], set()
    for r in reader:
        if len(r) != len(header):
            continue
        d = dict(zip(header, r))
        try:
            i = int(d["index"])
        except (KeyError, ValueError):
            continue
        if i not in seen:
            seen.add(i)
            rows.append(d)
    return header, rows


def _write_table(path: Path, columns: Iterable[str], rows: list[dict[str, Any]]) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    with tmp.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(list(columns))
        for r in rows:
            w.writerow([_cell(r.get(c)) for c in columns])
    os.replace(tmp, path)


def _meta_path(out: Path) -> Path:
    return out.with_name(out.name + ".sweep.json")


def prepare_table(sweep: Sweep, out: Path) -> set[int]:
    """Create or reopen the results table; returns the indices already in it."""
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = _meta_path(out)
    ident = sweep.identity()
    header, rows = read_table(out)
    if rows or header:
        if not meta.exists():  # never tell the user to delete rows nobody can tell are wrong
            raise DilError(f"{out} has no {meta.name} beside it, so which sweep wrote it is unknown: "
                           "rename it or pass --out elsewhere; its rows are kept")
        try:
            old = json.loads(meta.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            old = None
        if not isinstance(old, dict):
            raise DilError(f"{meta}: unreadable (not the JSON a sweep writes): rename {out.name} or pass --out "
                           "elsewhere; its rows are kept")
        if header != list(sweep.columns) or old.get("identity") != ident:
            raise DilError(f"{out}: written by another sweep (different parameters, seed or run): "
                           "rename it or pass --out elsewhere; its rows are kept")
    _write_table(out, sweep.columns, rows)  # drops a torn last line before appending
    meta.write_text(json.dumps({"identity": ident, "sweep": sweep.file, "name": sweep.name}, indent=1) + "\n")
    return {int(r["index"]) for r in rows}


# ----------------------------------------------------------------------------- executors


def _worker_init(parent: int, by_main_thread: bool) -> None:
    """A pool worker: ordinary scheduling, gone with the sweep's process; the terminal's signals
    (Ctrl-C, a hang-up: they reach the whole process group) are left to the sweep's process, which
    stops between runs, lets the runs already started finish and shuts the pool down; SIGTERM ends
    the worker cleanly (:func:`dil_app.proc.pool_worker_signals`; the sweep then stops, its rows kept)."""
    from dil_app.proc import child_start, pool_worker_signals

    child_start(parent, by_main_thread)
    pool_worker_signals()


def _local(sweep: Sweep, todo: list[int], workers: int, stop: Callable[[], bool] | None = None):
    """Results as they complete from a local process pool (or in this process for one worker).

    Once ``stop()`` says so no run is started; the runs already started finish and are given.
    """
    if workers <= 1:
        for i in todo:
            if stop is not None and stop():
                return
            yield run_one(sweep, i)
        return
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    from dil_app.proc import child_args, lost_workers, worker_job

    # each worker at ordinary scheduling, and gone when this process goes (kill -9 of dil sweep
    # left them running for good); submitted from the thread that made the pool (child_args)
    ex = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                             initializer=_worker_init, initargs=child_args())
    try:
        pending = {ex.submit(worker_job, run_one, sweep, i) for i in todo}
        processes = dict(getattr(ex, "_processes", None) or {})  # started by the submits (spawn)
        stopping = False
        while pending:
            done, pending = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
            lost = False
            for f in done:
                if f.cancelled():
                    continue
                try:
                    row = f.result()
                except BrokenProcessPool:  # a worker ended (SIGTERM): its run and the rest are not done
                    lost = True
                    continue
                yield row  # finished before the pool broke: written as any other
            if lost:
                raise WorkerLost(lost_workers(processes))
            if not stopping and stop is not None and stop():
                stopping = True
                for f in pending:
                    f.cancel()  # the ones not started; the running ones finish
                pending = {f for f in pending if not f.cancelled()}
    except BaseException:  # interrupted at once (a second signal), a worker lost or closed early: no run
        _kill_workers(ex)  # is waited for
        raise
    finally:
        ex.shutdown(wait=True, cancel_futures=True)


def _kill_workers(ex) -> None:
    """End a pool's workers now (they ignore the terminal's signals; their runs' rows are not written)."""
    for p in list((getattr(ex, "_processes", None) or {}).values()):
        p.kill()


def connect(address: str, timeout: float = 5.0):
    """A Dask client for the scheduler at ``address``; one-line error if it cannot be reached."""
    try:
        from distributed import Client
    except ImportError:
        raise DilError("--cluster needs dask.distributed: pip install 'dil-app[sweep]'") from None
    try:
        return Client(address, timeout=timeout, set_as_default=False)
    except Exception as e:  # noqa: BLE001 - OSError, TimeoutError, ValueError for a bad address
        msg = " ".join(str(e).split()) or type(e).__name__
        raise DilError(f"--cluster {address}: cannot reach a Dask scheduler there ({msg[:160]})") from None


def _dask(sweep: Sweep, todo: list[int], client, stop: Callable[[], bool] | None = None):
    from distributed import as_completed

    futures = {client.submit(run_one, sweep, i, pure=False): i for i in todo}
    try:
        for f in as_completed(list(futures), loop=client.loop):
            if stop is not None and stop():
                return  # the runs not yet given are cancelled below
            try:
                yield f.result()
            except Exception as e:  # noqa: BLE001 - the worker died under the run
                i = futures[f]
                yield {"index": i, "seed": run_seed(sweep.seed, i), **sample(sweep, i),
                       "status": f"failed: worker lost: {type(e).__name__}: {e}", "worker": "?"}
    finally:
        client.cancel(list(futures))


@dataclass
class SweepResult:
    """What a sweep run did: runs done, skipped and failed, wall time [s], whether the table is complete."""

    out: Path
    ran: int  # runs done by this call
    skipped: int  # runs already in the table
    failed: int  # of those run now
    wall: float  # [s]
    complete: bool
    lost: str = ""  # a worker process ended under a run (SIGTERM, ...): the sweep stopped there


def _eta(seconds: float) -> str:
    s = int(round(seconds))
    h, s = divmod(s, 3600)
    m, s = divmod(s, 60)
    return f"{h}h{m:02d}m" if h else f"{m}m{s:02d}s"


def run_sweep(sweep: Sweep, out: str | Path | None = None, *, workers: int | None = None,
              cluster: str | Any = None, progress: Callable[[str], None] | None = print,
              stop: Callable[[], bool] | None = None) -> SweepResult:
    """Run every run of ``sweep`` not already in the table ``out``, appending rows as they arrive.

    ``cluster``: None (local process pool of ``workers``, default the machine's cores), the
    address of a Dask scheduler, or a ``distributed.Client``. ``stop`` (a signal, say) is asked
    between runs: no run is started after it says so, the local runs already started finish
    and their rows are written; the table is left incomplete and the same call resumes it.
    """
    out = Path(out or sweep.out)
    client = own = None
    if cluster is not None:  # reach the cluster before anything runs
        client = connect(cluster) if isinstance(cluster, str) else cluster
        own = client if isinstance(cluster, str) else None
    done = prepare_table(sweep, out)
    todo = [i for i in range(sweep.samples) if i not in done]
    workers = workers or os.cpu_count() or 1
    say = progress or (lambda s: None)
    where = (f"Dask scheduler {client.scheduler.address}" if client is not None
             else f"{workers} local worker{'s' if workers > 1 else ''}")
    say(f"sweep {sweep.name}: {sweep.samples} runs ({len(done)} already in {out}, {len(todo)} to run) "
        f"on {where}")
    t0 = time.perf_counter()
    n = failed = 0
    results = (_dask(sweep, todo, client, stop) if client is not None
               else _local(sweep, todo, workers, stop))
    lost = ""
    try:
        with out.open("a", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            for row in results:
                w.writerow([_cell(row.get(c)) for c in sweep.columns])
                f.flush()
                n += 1
                ok = row["status"] == "ok"
                failed += not ok
                el = time.perf_counter() - t0
                rate = n / el * 60.0
                left = (len(todo) - n) * el / n
                first = sweep.metrics[0] if sweep.kind == "session" else "outcome"
                v = row.get(first)
                what = ((f"{first} {v:.3f}" if isinstance(v, float) else f"{first} {v}") if ok
                        else row["status"][:70])
                say(f"[{len(done) + n:4d}/{sweep.samples}] run {row['index']:4d} {what}  "
                    f"({rate:.1f} runs/min, {_eta(left)} left)")
    except WorkerLost as e:  # the rows written stay; the table is incomplete and resumes
        lost = str(e)
    finally:
        close = getattr(results, "close", None)
        if close:
            close()
        if own is not None:
            own.close()
    wall = time.perf_counter() - t0
    header, rows = read_table(out)
    complete = {int(r["index"]) for r in rows} >= set(range(sweep.samples))
    if complete:  # canonical order: identical tables whatever executed the runs
        rows.sort(key=lambda r: int(r["index"]))
        _write_table(out, header, rows)
    return SweepResult(out=out, ran=n, skipped=len(done), failed=failed, wall=wall, complete=complete, lost=lost)


# ----------------------------------------------------------------------------- report


@dataclass
class Fit:
    """A least-squares line of metric ``y`` against parameter ``x`` (``r``: the correlation coefficient)."""

    x: str
    y: str
    n: int
    slope: float
    stderr: float
    intercept: float
    r: float
    unit: str


def fits(sweep: Sweep, out: str | Path) -> list[Fit]:
    """Least-squares slopes of each report metric against the report parameter (ok runs only)."""
    _, rows = read_table(out)
    res = []
    for y in sweep.report_y:
        pts = [(float(r[sweep.report_x]), float(r[y])) for r in rows
               if r["status"] == "ok" and r.get(y) not in ("", None)]
        unit_x = next((q.unit for q in sweep.params if q.path == sweep.report_x), "")
        unit = f"{UNITS.get(y, '')}/{unit_x}" if unit_x else UNITS.get(y, "")
        if len(pts) < 3:
            res.append(Fit(sweep.report_x, y, len(pts), math.nan, math.nan, math.nan, math.nan, unit))
            continue
        x, v = np.array(pts).T
        A = np.vstack([x, np.ones_like(x)]).T
        (k, c), *_ = np.linalg.lstsq(A, v, rcond=None)
        resid = v - (k * x + c)
        sxx = float(np.sum((x - x.mean()) ** 2))
        se = math.sqrt(float(resid @ resid) / (len(x) - 2) / sxx) if sxx > 0 else math.nan
        r = float(np.corrcoef(x, v)[0, 1]) if sxx > 0 and np.std(v) > 0 else math.nan
        res.append(Fit(sweep.report_x, y, len(x), float(k), se, float(c), r, unit))
    return res


def plot(sweep: Sweep, out: str | Path, png: str | Path) -> Path:
    """Scatter of each report metric against the report parameter with its fitted line."""
    from dil_app.errors import require_extra

    require_extra("matplotlib", "dil sweep's plot", "plot").use("Agg")
    import matplotlib.pyplot as plt

    _, rows = read_table(out)
    fl = fits(sweep, out)
    unit_x = next((q.unit for q in sweep.params if q.path == sweep.report_x), "")
    fig, axes = plt.subplots(1, len(fl), figsize=(5.5 * len(fl), 4.2), squeeze=False)
    for ax, f in zip(axes[0], fl):
        pts = np.array([(float(r[f.x]), float(r[f.y])) for r in rows
                        if r["status"] == "ok" and r.get(f.y) not in ("", None)]).reshape(-1, 2)
        bad = [float(r[f.x]) for r in rows if r["status"] != "ok"]
        ax.plot(pts[:, 0], pts[:, 1], ".", alpha=0.6, label=f"{len(pts)} runs")
        if bad:
            ax.plot(bad, [np.nanmin(pts[:, 1]) if len(pts) else 0.0] * len(bad), "rx",
                    label=f"{len(bad)} failed")
        if math.isfinite(f.slope):
            xs = np.linspace(pts[:, 0].min(), pts[:, 0].max(), 2)
            ax.plot(xs, f.slope * xs + f.intercept, "k-",
                    label=f"slope {f.slope:.4g} ± {f.stderr:.2g} {f.unit} (r {f.r:.2f})")
        ax.set_xlabel(f"{f.x} [{unit_x}]" if unit_x else f.x)
        ax.set_ylabel(f"{f.y} [{UNITS.get(f.y, '-')}]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"{sweep.name}: {len(rows)} runs")
    fig.tight_layout()
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png
