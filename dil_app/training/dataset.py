"""Training data for the slip-angle-velocity network (thesis 3.6.6.2, appendix C.3.2).

The thesis trained its 7-20-20-1 network on "input data and simulated slip angle
velocity from corner exit, accelerating step-steer, and accelerating lane change
maneuvers ... each maneuver executed in both the left and right direction"
(3.6.6.2). :func:`make_training_data` does the same here: it drives the six shipped
maneuvers with the ECU in the loop and keeps, per 10 ms ECU tick,

* ``X`` -- the network's seven inputs :data:`~dil_app.ecu.estimators.NET_INPUTS` *as
  the ECU sees them* (the ECU's recorded signals: sensor readings after CAN,
  estimated speed and axle torques -- never the simulator's truth), and
* ``y`` -- the target: the simulator's true slip-angle velocity ``O_BETA_RATE``
  [rad/s] at the instant the ECU sampled (the output row whose time equals the
  tick's ``ecu_time``; the ECU of tick k reads the row the model produced at the
  end of tick k-1).

Recorded autopilot laps with the ECU in the loop (``dil autopilot --controller ...``
writes the ECU columns after the vehicle columns) can be added as more data
(:func:`dataset_from_laps`) -- the thesis had a commented-out autocross file in its
build script (C.3.3) but trained on the maneuvers only.

File format (numpy ``.npz``, loadable with ``allow_pickle=False``):

=========  =========  ==========================================================
``X``      (N, 7) f8  inputs in ``NET_INPUTS`` order, units in ``units``
``y``      (N,) f8    target O_BETA_RATE [rad/s]
``t``      (N,) f8    ECU time of the sample within its run [s]
``run``    (N,) i4    run index into ``runs``
``gear``   (N,) i4    gear engaged (the model's O_GEAR at the sample), for gear-change studies
``runs``   (R,) str   run names (``corner_exit_left``, ``lap:<folder>/lap_01``)
``inputs`` (7,) str   ``NET_INPUTS``
``units``  (7,) str   unit of each input
``meta``   () str     JSON: provenance (vehicle path and sha256, controller, seeds,
                      maneuvers, dil-app version, sample rate, command, ...)
=========  =========  ==========================================================

Start-up: the first :data:`STARTUP_DROP` (0.1 s) of every run is dropped. The
ECU's first tick has no output row to pair with (the driver's initial row), and for
the first ticks the toothed-wheel channels have no edge period yet (engine speed,
hence engine and rear-axle torque, reads wrong: -226 N m at 10 ms in a 40 km/h
rolling start) and the IMU frames are only arriving; from 0.1 s (the 100 ms
toothed-wheel timeout) every channel has real data.

Controller during collection: the thesis does not say which (its files are
``*_AWD.mat``); the default ``ytdc`` completes all six maneuvers with this model, so
the data covers each maneuver to its end. The slip estimator in the ECU is the
``oracle`` (no network exists yet; no data-collection controller uses it anyway
except ``svc``/``fuzzy``, for which the oracle is the ideal estimate).
"""

from __future__ import annotations

import hashlib
import json
import platform
import zipfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from dil_app import __version__, shipped
from dil_app.ecu.estimators import NET_INPUTS
from dil_app.errors import ConfigError

FORMAT = "dil-app slip-angle-velocity training data 1"
SAMPLE_RATE = 100.0  # [Hz] one sample per ECU tick
STARTUP_DROP = 0.1  # [s] dropped at the start of each run (see module docstring)
TRAINING_MANEUVERS = ("corner_exit_left", "corner_exit_right", "step_steer_left", "step_steer_right",
                      "lane_change_left", "lane_change_right")
# the ECU signal (dil_app.ecu.ecu.SIGNALS) that is each network input
ECU_SIGNAL = {"road_wheel_angle": "road_wheel_angle", "axle_torque_front": "axle_torque_front_est",
              "axle_torque_rear": "axle_torque_rear_est", "ax": "ax_meas", "ay": "ay_meas",
              "yaw_rate": "yaw_rate_meas", "speed": "speed_est"}
INPUT_UNITS = ("rad", "N m", "N m", "m/s^2", "m/s^2", "rad/s", "m/s")
TARGET = "beta_rate"  # O_BETA_RATE, rad/s
ARRAYS = ("X", "y", "t", "run", "gear", "runs", "inputs", "units", "meta")
_T_MATCH = 5e-4  # [s] an ECU tick and an output row pair when their times agree this closely


@dataclass(frozen=True, eq=False)
class DataSet:
    """Training samples, one per ECU tick; see the module docstring for each array."""

    X: np.ndarray
    y: np.ndarray
    t: np.ndarray
    run: np.ndarray
    gear: np.ndarray
    runs: tuple[str, ...]
    meta: dict[str, Any] = field(default_factory=dict)
    inputs: tuple[str, ...] = NET_INPUTS
    units: tuple[str, ...] = INPUT_UNITS

    def __len__(self) -> int:
        return len(self.y)

    def run_lengths(self) -> dict[str, int]:
        """Return the number of samples of each run, by run name."""
        counts = np.bincount(self.run, minlength=len(self.runs))
        return {name: int(n) for name, n in zip(self.runs, counts)}

    def of_run(self, name: str) -> DataSet:
        """The samples of one run (by name), as a one-run data set."""
        k = self.runs.index(name)
        m = self.run == k
        return DataSet(self.X[m], self.y[m], self.t[m], np.zeros(int(m.sum()), np.int32), self.gear[m],
                       (name,), dict(self.meta))

    def ranges(self) -> dict[str, tuple[float, float]]:
        """(min, max) of each input column."""
        return {n: (float(self.X[:, i].min()), float(self.X[:, i].max())) for i, n in enumerate(self.inputs)}


# ------------------------------------------------------------------------ pairing ECU ticks with truth

def _samples(o_time: np.ndarray, beta_rate: np.ndarray, gear: np.ndarray, ecu: np.ndarray,
             signals: Sequence[str]):
    """(X, y, t, gear) of one run from its output rows and ECU rows; start-up dropped.

    Each ECU tick is paired with the output row at its ``ecu_time`` (the row it read);
    ticks without one (the first) are dropped, as are those less than ``STARTUP_DROP`` after
    the ECU's first tick (its power-up: t = 0 in a maneuver, 1 ms in an autopilot lap).
    """
    col = {s: i for i, s in enumerate(signals)}
    te = ecu[:, col["ecu_time"]]
    t0 = float(te[0]) if len(te) else 0.0
    j = np.searchsorted(o_time, te)
    j = np.clip(j, 0, max(len(o_time) - 1, 0))
    jm = np.clip(j - 1, 0, max(len(o_time) - 1, 0))
    if len(o_time):
        j = np.where(np.abs(o_time[jm] - te) < np.abs(o_time[j] - te), jm, j)
        ok = np.abs(o_time[j] - te) < _T_MATCH
    else:
        ok = np.zeros(len(te), bool)
    ok &= te >= t0 + STARTUP_DROP - 1e-9
    X = np.column_stack([ecu[ok, col[ECU_SIGNAL[n]]] for n in NET_INPUTS]).astype(float)
    return X, beta_rate[j[ok]].astype(float), te[ok].astype(float), np.rint(gear[j[ok]]).astype(np.int32)


def _rel(path: str | Path) -> str:
    """A shipped file as the repository names it (``vehicles/...``), another relative to the cwd or in full."""
    name = shipped.relative(path)
    if not Path(name).is_absolute():
        return name
    try:
        return Path(name).relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return name


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _base_meta() -> dict[str, Any]:
    return {"format": FORMAT, "dil_app_version": __version__, "sample_rate_hz": SAMPLE_RATE,
            "target": f"{TARGET}: the simulator's true slip-angle velocity O_BETA_RATE [rad/s] at the ECU's "
                      "sample time (the output row whose time equals ecu_time)",
            "inputs_source": "the ECU's recorded signals: "
                             + ", ".join(f"{n} <- {ECU_SIGNAL[n]}" for n in NET_INPUTS),
            "startup_dropped_s": STARTUP_DROP,
            "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "numpy": np.__version__, "python": platform.python_version()}


# ------------------------------------------------------------------------ building

def _build(parts: list[tuple[str, np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
           meta: dict[str, Any]) -> DataSet:
    if parts:
        X = np.vstack([p[1] for p in parts])
        y, t, gear = (np.concatenate([p[k] for p in parts]) for k in (2, 3, 4))
        run = np.concatenate([np.full(len(p[2]), i, np.int32) for i, p in enumerate(parts)])
    else:
        X, y, t, gear, run = np.zeros((0, len(NET_INPUTS))), np.zeros(0), np.zeros(0), \
            np.zeros(0, np.int32), np.zeros(0, np.int32)
    return DataSet(X=X, y=y, t=t, run=run, gear=gear.astype(np.int32), runs=tuple(p[0] for p in parts),
                   meta=meta)


def make_training_data(vehicle=None, controller: str = "ytdc", seed: int = 0,
                       maneuvers: Iterable[str] = TRAINING_MANEUVERS, laps: Iterable[str | Path] = (),
                       *, command: str | None = None, progress=None) -> DataSet:
    """Drive ``maneuvers`` with the ECU (``controller``) in the loop and collect the samples.

    ``vehicle``: a loaded :class:`~dil_app.vehicle.params.Vehicle`, a vehicle file or
    shipped name (default ``fs_racecar``). Run ``i`` uses sensor-noise seed ``seed + i``.
    ``laps``: recorded autopilot lap CSV files with ECU columns, appended as more runs
    (checked before anything is simulated). ``progress(name, n)`` is called after each run.
    """
    from dil_app.config.ecu_calibration import load_ecu
    from dil_app.config.maneuver_file import load_maneuver
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.driver.maneuver_driver import run_maneuver
    from dil_app.ecu.ecu import SIGNALS, EcuConfig
    from dil_app.vehicle import layout as L
    from dil_app.vehicle.pack import Car
    from dil_app.vehicle.params import Vehicle

    lap_ds = dataset_from_laps(laps) if laps else None
    v = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
    names = list(maneuvers)
    loaded = [load_maneuver(n) for n in names]  # all validated before the first run
    car = Car.from_vehicle(v)
    parts = []
    runs_meta = []
    for i, (name, man) in enumerate(zip(names, loaded)):
        ecu = load_ecu(car, EcuConfig(controller=controller, estimator="oracle", seed=seed + i))
        try:
            r = run_maneuver(car, man, ecu)
        finally:
            ecu.close()
        if r.ecu is None or not len(r.rows):
            raise ConfigError(name, None, f"the run recorded no ECU signals ({r.status}: {r.message})")
        O = r.rows
        X, y, t, g = _samples(O[:, L.O_TIME], O[:, L.O_BETA_RATE], O[:, L.O_GEAR], r.ecu, SIGNALS)
        run_name = Path(name).stem if (name.endswith(".yaml") or "/" in name) else name
        parts.append((run_name, X, y, t, g))
        faults = int(np.count_nonzero(r.ecu[:, SIGNALS.index("faults")]))
        runs_meta.append({"name": run_name, "maneuver": name, "status": r.status, "message": r.message,
                          "end_time_s": round(r.end_time, 6), "ticks": len(r.ecu), "samples": len(y),
                          "sensor_seed": seed + i, "ticks_with_faults": faults})
        if progress is not None:
            progress(run_name, len(y))
    meta = _base_meta()
    meta.update({
        "source": "maneuvers",
        "vehicle": {"path": _rel(v.path), "name": v.params.name, "sha256": v.sha256},
        "controller": controller, "estimator": "oracle", "seed": seed, "maneuvers": runs_meta,
        "command": command or (f"make_training_data(vehicle={_rel(v.path)!r}, controller={controller!r}, "
                               f"seed={seed}, maneuvers={tuple(names)!r}, laps={tuple(map(str, laps))!r})"),
    })
    ds = _build(parts, meta)
    if lap_ds is not None:
        meta["laps"] = lap_ds.meta["laps"]
        ds = concat(ds, lap_ds, meta=meta)
    return ds


def dataset_from_laps(paths: Iterable[str | Path]) -> DataSet:
    """Samples from recorded autopilot lap CSV files that carry the ECU columns.

    Every file must hold ``time``, ``beta_rate``, ``gear`` and the ECU signals
    (``ecu_time``, ``speed_est``, ...): a lap recorded without ``--controller`` has
    none and is refused with a :class:`ConfigError` naming the file.
    """
    from dil_app.record.csv_writer import read_csv

    needed_ecu = ["ecu_time", *ECU_SIGNAL.values()]
    parts, laps_meta = [], []
    for p in map(Path, paths):
        if not p.is_file():
            raise ConfigError(str(p), None, "file not found")
        try:
            names, data = read_csv(p)
        except (ValueError, OSError, UnicodeDecodeError) as e:
            raise ConfigError(str(p), None, f"not a lap CSV file: {str(e).splitlines()[0][:120]}") from None
        missing_ecu = [c for c in needed_ecu if c not in names]
        if missing_ecu:
            raise ConfigError(str(p), None, "no ECU columns (" + ", ".join(missing_ecu[:3])
                              + ("..." if len(missing_ecu) > 3 else "")
                              + "): record the lap with the ECU in the loop (dil autopilot --controller ...)")
        missing = [c for c in ("time", "beta_rate", "gear") if c not in names]
        if missing:
            raise ConfigError(str(p), None, f"missing vehicle columns: {', '.join(missing)}")
        if data.shape[1] != len(names) or len(data) < 2:
            raise ConfigError(str(p), None,
                              f"{len(data)} rows of {data.shape[1]} values for {len(names)} columns")
        col = {n: i for i, n in enumerate(names)}
        first_ecu = names.index("ecu_time")
        ecu = data[:, first_ecu:]
        ecu_names = names[first_ecu:]
        X, y, t, g = _samples(data[:, col["time"]], data[:, col["beta_rate"]], data[:, col["gear"]],
                              ecu, ecu_names)
        name = f"lap:{p.resolve().parent.name}/{p.stem}"
        _check_finite(str(p), X, y, t)
        parts.append((name, X, y, t, g))
        laps_meta.append({"name": name, "path": _rel(p), "sha256": _sha256(p), "rows": int(len(data)),
                          "samples": int(len(y))})
    meta = _base_meta()
    meta.update({"source": "laps", "laps": laps_meta,
                 "note": "lap CSV files carry no vehicle provenance; see each lap's folder"})
    return _build(parts, meta)


def concat(*datasets: DataSet, meta: dict[str, Any] | None = None) -> DataSet:
    """One data set of all runs of ``datasets`` in order (run indices renumbered)."""
    if not datasets:
        raise ValueError("concat needs at least one data set")
    for d in datasets:
        if tuple(d.inputs) != NET_INPUTS:
            raise ValueError(f"data set inputs {d.inputs} are not {NET_INPUTS}")
    offsets = np.cumsum([0] + [len(d.runs) for d in datasets])
    if meta is None:
        meta = _base_meta()
        meta.update({"source": "concat", "parts": [d.meta for d in datasets]})
    return DataSet(X=np.vstack([d.X for d in datasets]), y=np.concatenate([d.y for d in datasets]),
                   t=np.concatenate([d.t for d in datasets]),
                   run=np.concatenate([d.run + o for d, o in zip(datasets, offsets)]).astype(np.int32),
                   gear=np.concatenate([d.gear for d in datasets]).astype(np.int32),
                   runs=tuple(r for d in datasets for r in d.runs), meta=meta)


# ------------------------------------------------------------------------ files

def save_dataset(ds: DataSet, path: str | Path) -> Path:
    """Write ``ds`` as a compressed ``.npz`` (exactly at ``path``; folders are created)."""
    path = Path(path)
    _validate(str(path), ds)
    arrays = {"X": np.asarray(ds.X, np.float64), "y": np.asarray(ds.y, np.float64),
              "t": np.asarray(ds.t, np.float64), "run": np.asarray(ds.run, np.int32),
              "gear": np.asarray(ds.gear, np.int32), "runs": np.array(list(ds.runs), dtype=str),
              "inputs": np.array(list(ds.inputs), dtype=str), "units": np.array(list(ds.units), dtype=str),
              "meta": np.array(json.dumps(ds.meta, sort_keys=True))}
    if not ds.runs:
        arrays["runs"] = np.zeros(0, dtype="<U1")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "wb") as f:  # a file object: numpy adds no ".npz" to the name
            np.savez_compressed(f, **arrays)
    except OSError as e:
        raise ConfigError(str(path), None, f"cannot write: {e.strerror}") from None
    return path


def load_dataset(path: str | Path) -> DataSet:
    """Read and check a training-data file; any problem is one :class:`ConfigError` naming it."""
    path = Path(path)
    f = str(path)
    if not path.is_file():
        raise ConfigError(f, None, "file not found")
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in ARRAYS if k not in z.files]
            if missing:
                raise ConfigError(f, None, f"missing arrays: {', '.join(missing)}")
            a = {k: z[k] for k in ARRAYS}
    except ConfigError:
        raise
    except (ValueError, OSError, zipfile.BadZipFile, EOFError) as e:
        raise ConfigError(f, None, f"not a training-data .npz file: {str(e).splitlines()[0][:120]}") from None
    for k in ("runs", "inputs", "units", "meta"):
        if a[k].dtype.kind != "U":
            raise ConfigError(f, k, f"must be text, not {a[k].dtype}")
    try:
        meta = json.loads(str(a["meta"]))
    except json.JSONDecodeError as e:
        raise ConfigError(f, "meta", f"not JSON: {e}") from None
    if not isinstance(meta, dict):
        raise ConfigError(f, "meta", "must be a JSON object")
    for k in ("X", "y", "t"):
        if a[k].dtype.kind not in "fiu":
            raise ConfigError(f, k, f"must be numbers, not {a[k].dtype}")
    for k in ("run", "gear"):
        if a[k].dtype.kind not in "iu":
            raise ConfigError(f, k, f"must be integers, not {a[k].dtype}")
    ds = DataSet(X=a["X"].astype(np.float64), y=a["y"].astype(np.float64), t=a["t"].astype(np.float64),
                 run=a["run"].astype(np.int32), gear=a["gear"].astype(np.int32),
                 runs=tuple(str(s) for s in np.atleast_1d(a["runs"])), meta=meta,
                 inputs=tuple(str(s) for s in np.atleast_1d(a["inputs"])),
                 units=tuple(str(s) for s in np.atleast_1d(a["units"])))
    _validate(f, ds)
    return ds


def _rows(n: int) -> str:
    return f"{n} row" + ("" if n == 1 else "s")


def _check_finite(f: str, X: np.ndarray, y: np.ndarray, t: np.ndarray) -> None:
    for name, a in (("X", X), ("y", y), ("t", t)):
        a2 = a.reshape(len(a), -1)
        nan = np.isnan(a2).any(axis=1)
        if nan.any():
            raise ConfigError(f, None, f"{name} has NaN in {_rows(int(nan.sum()))} "
                              f"(first at row {int(np.argmax(nan))})")
        inf = ~np.isfinite(a2).all(axis=1)
        if inf.any():
            raise ConfigError(f, None, f"{name} has infinite values in {_rows(int(inf.sum()))} "
                              f"(first at row {int(np.argmax(inf))})")


def _validate(f: str, ds: DataSet) -> None:
    if tuple(ds.inputs) != NET_INPUTS:
        raise ConfigError(f, "inputs",
                          f"wrong columns: {', '.join(ds.inputs)}; expected {', '.join(NET_INPUTS)}")
    if tuple(ds.units) != INPUT_UNITS:
        raise ConfigError(f, "units",
                          f"wrong units: {', '.join(ds.units)}; expected {', '.join(INPUT_UNITS)}")
    n = len(ds.y)
    if ds.X.ndim != 2 or ds.X.shape[1] != len(NET_INPUTS):
        raise ConfigError(f, "X", f"shape {ds.X.shape}, expected (N, {len(NET_INPUTS)})")
    for name in ("y", "t", "run", "gear"):
        a = getattr(ds, name)
        if a.ndim != 1:
            raise ConfigError(f, name, f"shape {a.shape}, expected (N,)")
    lengths = {"X": len(ds.X), "y": n, "t": len(ds.t), "run": len(ds.run), "gear": len(ds.gear)}
    if len(set(lengths.values())) != 1:
        raise ConfigError(f, None, "arrays of different lengths: "
                          + ", ".join(f"{k} {v}" for k, v in lengths.items()))
    _check_finite(f, ds.X, ds.y, ds.t)
    if n and (ds.run.min() < 0 or ds.run.max() >= len(ds.runs)):
        raise ConfigError(f, "run",
                          f"run indices {ds.run.min()}..{ds.run.max()} outside the {len(ds.runs)} runs")
    if n:
        same = ds.run[1:] == ds.run[:-1]
        back = np.flatnonzero(same & (np.diff(ds.t) <= 0.0))
        if len(back):
            raise ConfigError(f, "t", f"time does not increase within run {ds.runs[ds.run[back[0]]]!r} "
                              f"at row {int(back[0]) + 1}")


def describe(ds: DataSet) -> list[str]:
    """A few lines: samples per run, the range of each input and of the target."""
    lines = [f"{len(ds)} samples in {len(ds.runs)} runs at {ds.meta.get('sample_rate_hz', SAMPLE_RATE):g} Hz"]
    for name, n in ds.run_lengths().items():
        k = ds.runs.index(name)
        m = ds.run == k
        y = ds.y[m]
        span = f"t {ds.t[m].min():6.2f}..{ds.t[m].max():6.2f} s" if n else ""
        peak = f"peak |beta_rate| {np.abs(y).max():.3f} rad/s" if n else ""
        lines.append(f"  {name:44s} {n:6d}  {span}  {peak}")
    lines.append(f"  {'input':20s} {'unit':6s} {'min':>11s} {'max':>11s}")
    for (name, (lo, hi)), unit in zip(ds.ranges().items() if len(ds) else [], ds.units):
        lines.append(f"  {name:20s} {unit:6s} {lo:11.4f} {hi:11.4f}")
    if len(ds):
        lines.append(f"  {'target beta_rate':20s} {'rad/s':6s} {ds.y.min():11.4f} {ds.y.max():11.4f}")
    return lines


__all__ = ["DataSet", "TRAINING_MANEUVERS", "NET_INPUTS", "INPUT_UNITS", "ECU_SIGNAL", "STARTUP_DROP",
           "make_training_data", "save_dataset", "load_dataset", "dataset_from_laps", "concat", "describe"]
